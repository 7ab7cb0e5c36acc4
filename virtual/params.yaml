# The virtual experiment's knobs: the campaign it performs (synthesize, campaigns), the intruder
# and the beds, the force law, the run-to-run scatter, the camera and the scene it films, the
# accelerometer; and the grids of the numerics report. Its stages (virtual/dvc.yaml) also read
# the lab's params.yaml: constants, and the analysis settings the checks re-run.

synthesize:
  campaign: paper          # which entry of `campaigns` the virtual experiment performs: paper | small
  bed: default             # which entry of `beds` the targets are made of
  seed: 20261214           # master seed; each run derives its own stream from it and its run id
  fluctuations: true       # sporadic-collision fluctuations of the drag along depth
  scatter: true            # run-to-run scatter: packing density, release height, tilt
  workers: 2               # worker processes for the independent runs (1 = in-process)

campaigns:
  # Each series is the cross product of its targets, widths, slopes and release heights.
  # A run requested by several series is performed once and lists all of them.
  paper:
    shape:
      targets:
      - sand
      widths_cm:
      - 3.8
      slopes:
      - 0.0
      - 0.2
      - 0.5
      - 1.0
      - 1.4
      - 1.7
      - 2.1
      heights_cm:
      - 6
      - 10
      - 16
      - 25
      - 40
      - 60
      - 90
      - 140
      - 200
    width:
      targets:
      - sand
      widths_cm:
      - 2.2
      - 3.0
      - 3.8
      slopes:
      - 1.0
      heights_cm:
      - 6
      - 10
      - 16
      - 25
      - 40
      - 60
      - 90
      - 140
      - 200
    target:
      targets:
      - sand
      - couscous
      widths_cm:
      - 3.8
      slopes:
      - 0.0
      heights_cm:
      - 6
      - 10
      - 16
      - 25
      - 40
      - 60
      - 90
      - 140
      - 200
    repeatability:
      targets:
      - couscous
      widths_cm:
      - 3.8
      slopes:
      - 1.0
      heights_cm:
      - 40
      repeats: 5
    accelerometer:
      targets:
      - couscous
      widths_cm:
      - 3.8
      slopes:
      - 2.1
      heights_cm:
      - 60
      accelerometer: true
    # Repeats of the two highest drops of every intruder of the three families: the runs that
    # reach deepest, so that each curve reaches the K_p cutoff and the shape series shares depths
    # beyond its longest tip; and each group's own scatter.
    deep_shape:
      targets:
      - sand
      widths_cm:
      - 3.8
      slopes:
      - 0.0
      - 0.2
      - 0.5
      - 1.0
      - 1.4
      - 1.7
      - 2.1
      heights_cm:
      - 140
      - 200
      repeats: 3
    deep_width:
      targets:
      - sand
      widths_cm:
      - 2.2
      - 3.0
      slopes:
      - 1.0
      heights_cm:
      - 140
      - 200
      repeats: 3
    deep_target:
      targets:
      - couscous
      widths_cm:
      - 3.8
      slopes:
      - 0.0
      heights_cm:
      - 140
      - 200
      repeats: 3
    # Two more repeats of the flat cylinder's two highest drops in sand: with three its K_p curve
    # ends at K_p = 0.069 +- 0.020 (the band reaching its value, 50 replayed campaigns), with five
    # at 0.057 +- 0.012, most at the reference's cutoff 0.05. Its trend and density collapse gain.
    cutoff:
      targets:
      - sand
      widths_cm:
      - 3.8
      slopes:
      - 0.0
      heights_cm:
      - 140
      - 200
      repeats: 5
  small:  # just enough for every figure: two drops per intruder, so each has a pair
    shape:
      targets:
      - sand
      widths_cm:
      - 3.8
      slopes:
      - 0.0
      - 2.1
      heights_cm:
      - 16
      - 90
    width:
      targets:
      - sand
      widths_cm:
      - 2.2
      - 3.8
      slopes:
      - 1.0
      heights_cm:
      - 16
      - 90
    target:
      targets:
      - couscous
      widths_cm:
      - 3.8
      slopes:
      - 0.0
      heights_cm:
      - 16
      - 90
    repeatability:
      targets:
      - couscous
      widths_cm:
      - 3.8
      slopes:
      - 1.0
      heights_cm:
      - 40
      repeats: 2
    accelerometer:
      targets:
      - couscous
      widths_cm:
      - 3.8
      slopes:
      - 2.1
      heights_cm:
      - 40
      accelerometer: true

intruder:
  mass_kg: 0.101           # all intruders share this mass (the cone is hollowed to match)
  rod_width_cm: 0.20       # tracking rod on top of the intruder, seen from the side
  marker_height_cm: 0.40   # bright band painted on the dark rod; the tracked feature
  body_height_cm: 2.5      # the cylinder above the cone, seen dark against the backlight (0: none)
  band_clearance_cm: 0.5   # the band sits this far above the body and above the bed at the deepest stop

targets:
  # bearing_factor: N in f = N rho_g g lambda (1 - exp(-z/lambda)) (1 + mu s) w_eff^2; a punch's
  # bearing capacity grows steeply with the friction angle, higher for the rough, elongated grains
  sand:
    grain_density_g_cm3: 2.1
    grain_diameter_mm: 0.3
    bearing_factor: 4.8
  couscous:
    grain_density_g_cm3: 1.2
    grain_diameter_mm: 2.0
    bearing_factor: 6.0

physics:
  drag_coefficient: 0.80       # C in h = C rho_g w_eff^2 / (1 + s^2): collisions normal to the cone face
  tip_coefficient: 0.045       # C_tip in the tip term C_tip rho_g w_eff^2 (1 - exp(-2 s))...
  tip_min_slope: 1.0           # ...carried by cones sharper than this only (the reference's assumption)
  static_saturation_cm: 6.0    # lambda of f (targets' bearing_factor): below a few lambda the static pressure saturates (arching)
  cone_friction: 0.6           # mu: Coulomb friction on a cone face
  fluctuation_amplitude: 0.25  # relative std of the collisional drag along depth (log-normal field)
  correlation_grains: 10       # correlation length of the fluctuations, in grain diameters
  reference_width_cm: 3.8      # every bed of `beds` has the default bed's force law at this width...
  reference_density_g_cm3: 2.1 # ...and this grain density (the flat cylinder in sand)
  container_depth_cm: 30.0     # an intruder tip reaching this depth meets the floor
  floor_stiffness_n_m: 1.0e7   # very stiff floor contact
  floor_damping_n_s_m: 200.0   # energy lost in the floor contact
  integrator: RK45             # see reports/stages/numerics.json for its work-precision
  rtol: 1.0e-8
  atol_m: 1.0e-12

beds:
  # The scalings the paper tests, as exponents of the force law: h grows as w^b / (1 + s^q), h and
  # f as rho_g^a. `default` is the collisional model (the hypotheses); each other bed breaks one
  # of them, so that the analysis, blind to the bed, can be seen to reject it.
  default:
    width_exponent: 2.0    # b
    shape_exponent: 2.0    # q
    density_exponent: 1.0  # a
  width_w1.5:
    width_exponent: 1.5
    shape_exponent: 2.0
    density_exponent: 1.0
  shape_1_plus_s:
    width_exponent: 2.0
    shape_exponent: 1.0
    density_exponent: 1.0
  density_rho1.5:
    width_exponent: 2.0
    shape_exponent: 2.0
    density_exponent: 1.5

scatter:
  packing_rel: 0.01        # relative std of the bed density from run to run
  height_cm: 0.2           # std of the release height
  tilt_deg: 1.0            # std of the rod tilt seen by the camera
  surface_cm: 0.01         # std of the bed level from drop to drop (the contact still has its own)

camera:
  frame_rate_hz: 30000
  cm_per_px: 0.04
  shutter_s: 2.0e-5        # exposure shorter than the frame: motion blur of v times this
  bit_depth: 12            # 8 or 12 (12 is written packed, as Photron cameras do)
  # The intruder's tip crossing a light gate triggers the camera, as in a lab: the frames before
  # impact vary with the speed. The operator sets one record length per framing (intruder and
  # target), long enough for its slowest drop, from trial drops.
  trigger_gate_cm: 1.0     # the gate's beam this far above the bed surface
  pretrigger_s: 0.001      # recorded before the trigger
  min_record_s: 0.05       # recorded after the trigger: at least this...
  rest_after_stop_s: 0.01  # ...and this long after the framing's latest stop...
  record_step_s: 0.005     # ...rounded up to whole steps...
  max_record_s: 0.5        # ...but never longer than this
  roi_width_px: 64         # region of interest, centred on the rod
  roi_margin_px: 8         # rows kept above the band's highest position
  bed_rows_px: 8           # rows of bed kept below its surface
  calibration_frames: 64   # length of the still of the intruder resting on the bed (contact)
  psf_sigma_px: 0.7        # optical blur (Gaussian) including the pixel aperture
  background_level: 0.80   # backlit background, fraction of full scale
  rod_level: 0.12          # dark rod
  marker_level: 0.65       # bright marker band
  electrons_per_level: 20000  # photo-electrons at full scale (shot noise)
  read_noise_levels: 0.004    # read noise, fraction of full scale
  flicker_rel: 0.02        # mains-driven lights: relative amplitude of the brightness ripple...
  flicker_hz: 100.0        # ...at twice the mains frequency
  vignetting: 0.05         # relative brightness lost at the corner of the region farthest from the axis
  prnu_rel: 0.005          # fixed-pattern noise left after the camera's shading correction: std of pixel gains
  hot_pixels: 4            # pixels stuck near full scale

scene:
  # What surrounds the rod in the region of interest; a zero switches an effect off.
  bed_level: 0.35          # grains seen from the side, fraction of full scale...
  bed_texture_rel: 0.3     # ...with this relative texture at the grain size
  wall_width_px: 6         # container wall at the left edge of the region (0: not in view)
  wall_level: 0.25
  rim_height_px: 40        # the wall stands this far above the bed surface
  body_level: 0.10         # the intruder's body, dark against the backlight
  ejecta_count: 10         # grains thrown up at impact that fly through the region
  ejecta_speed_rel: 0.3    # their launch speed, as a fraction of the impact speed (at most)
  ejecta_spread_s: 0.005   # launch times after impact
  shake_px: 0.1            # the camera rings after the impact: amplitude of the image shift...
  shake_hz: 60.0           # ...its frequency (the tripod on the lab floor)...
  shake_decay_s: 0.01      # ...and decay time

accelerometer:
  full_scale_g: 200.0      # ADXL377 range
  bandwidth_hz: 200.0      # one-pole low-pass set by the output capacitor
  sample_rate_hz: 500.0
  noise_density_g_rthz: 0.0027
  adc_bits: 12

numerics:
  # Work-precision of the forward model (cost: force-law evaluations; the default of `physics`
  # must be on this grid: atol_m = rtol * 1e-4)
  methods:
  - RK45
  - DOP853
  - Radau
  - BDF
  - LSODA
  rtols:
  - 1.0e-4
  - 1.0e-5
  - 1.0e-6
  - 1.0e-7
  - 1.0e-8
  - 1.0e-9
  - 1.0e-10
  reference_method: LSODA      # reference of the full model (ODEPACK: apart from the RK family)
  reference_rtol: 1.0e-12
  max_evaluations: 5000        # a method's tighter rtols are skipped once one costs more
  # Per campaign (the one synthesize.campaign names is used; loading checks that its runs and
  # groups are in it). Full-model drops, the second meets the floor; the first's video and
  # track also feed the stability cases, so the stability stage lists the videos.
  runs:
    paper:
    - sand_s0_w3.8_h200_1
    - sand_s1_w2.2_h200_1
    small:
    - sand_s0_w3.8_h90_1
    - sand_s1_w2.2_h90_1
  groups:  # error of the analysis chain against the truth: the intruders and targets re-analysed
    paper:
    - sand_s0_w3.8
    - sand_s2.1_w3.8
    small:
    - sand_s0_w3.8
  width_fractions:  # to 0.12: at 0.14 the analysis refuses the h = 6 cm run (smoothing reach)
  - 0.005
  - 0.01
  - 0.015
  - 0.02
  - 0.025
  - 0.035
  - 0.05
  - 0.07
  - 0.1
  - 0.12
  decimations:                 # keep every n-th frame: 30000, 15000, 7500 frames/s
  - 1
  - 2
  - 4
  subsets: 12                  # random subsets of runs per number of runs
  seed: 6

ensemble:
  # Campaigns of the selected campaign's design (other seeds) replayed through the analysis
  # without video (checks.replay), per bed; the first bed is the reference, whose scalings are
  # the hypotheses. Its spread is each headline number's error; the other beds show which wrong
  # scalings the analysis rejects.
  campaigns:
    paper:
      default: 50
      width_w1.5: 20
      shape_1_plus_s: 20
      density_rho1.5: 20
    small:
      default: 4
      width_w1.5: 2
      shape_1_plus_s: 2
      density_rho1.5: 2
  first_seed: 1
  tracker_noise_px: 0.007    # white noise per frame: validation.json's tracking.rms_px_median (0.0068)
  tracker_offset_px: 0.03    # a track against its contact still: validation's still error (<= 0.031)
  workers: 2
