# The lab's knobs, grouped by the stage that reads them: tracking, smoothing (kinematics), drag,
# collapse, figures; and the constants every room shares. The virtual experiment's are in
# virtual/params.yaml. Each stage checks the sections it reads when it loads them (an unknown
# key or a bad value stops it with the file and the dotted key); `granular-impact check-params`
# checks every section of both files at once.

constants:
  g_m_s2: 9.81             # gravity, read by the analysis and the virtual experiment alike

tracking:
  workers: 2               # local worker processes, one video each
  scheduler_address: ''    # a running Dask scheduler (e.g. tcp://10.0.0.5:8786); "" = local processes
  method:
    chunk_frames: 512          # frames read per block (memory map)
    lost_correlation: 0.6      # normalised match below this: the marker is lost in that frame
    template_step_px: 0.0625   # grid of the super-resolved marker template
    cutoff_cycles_per_px: 0.75 # template band limit: sheds the one-pixel bias of self-calibration
    rounds: 1                  # template rebuild and least-squares refinement passes
    max_step_px: 12            # fastest the marker moves between frames (12 px: 14 m/s here)
    max_residual_ratio: 2.5    # a frame fitting this much worse than the frames around it is crossed (lost)
    resume_tolerance_px: 3.0   # frames resuming after a gap farther than this from where the motion leads stay lost

smoothing:
  width_fraction: 0.025    # Gaussian window (+-3 sigma) for v(t), a(t), as a fraction of the record
  fit_frames: 24           # frames on each side in the impact and stop fits of the raw track
  max_gap_frames: 40       # lost frames bridged by interpolation (0: a track with gaps is refused)
  resume_tolerance_cm: 0.12  # a bridged gap resuming farther than this from where the motion leads: a splice, refused
  stop_fit_s: 0.01         # approach to rest (before the stop) used by the stop fit
  workers: 2               # processes over the runs (1 = in-process); the results do not depend on it

drag:
  dz_cm: 0.02              # step of the common depth grid of K(z)
  kp_cutoff: 0.05          # K_p below this is not used: ln K_p amplifies its noise
  min_relative_dk: 0.2     # pairs whose K_i differ by less than this fraction of their mean are dropped
  h_smoothing_cm: 0.3      # Gaussian sigma of the derivative that turns int h dz into h(z)
  taper_cm: 0.5            # a run fades out of the fit over this depth before its stop (no jumps in int h dz)
  min_runs: 4              # int h dz and h(z) end where fewer runs than this remain (a smaller group: where one leaves)
  max_band_fraction: 1.0   # ... or where the 2-sigma band of int h dz exceeds this fraction of it (1: reaches zero)

collapse:
  shape_target: sand       # the shape family: every slope in this target at this width
  shape_width_cm: 3.8
  width_target: sand       # the width family: every width in this target at this slope
  width_slope: 1.0
  density_slope: 0.0       # the density family: every target at this slope and width
  density_width_cm: 3.8
  plateau_energy_j: 0.5    # rho_g^(1/2) t_stop is compared above this K_i
  tip_slope: 1.0           # cones sharper than this get a tip term in the shape collapse
  min_energy_ratio: 2.0    # eq. 3/4 are fitted only where the largest K_i is at least this times the smallest

figures:
  trajectory_height_cm: 90  # figure 4 (a, b): the cones' drops from this release height
  pairs_target: sand        # figure 5: the intruder whose pairs are shown
  pairs_slope: 0.0
  pairs_width_cm: 3.8
