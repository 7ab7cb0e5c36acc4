# The lab's pipeline, from the recordings in data/raw (a lab's `dvc add data/raw`, or the virtual
# experiment of virtual/dvc.yaml, which DVC joins into the same graph; deleting virtual/ leaves
# this whole). Each stage is a notebook that papermill runs in its own process (engine
# `inprocess`); -p gives its output paths (run by hand, it writes into scratch/). The stage
# `code` hashes, per notebook, the library modules it imports and the engine
# (data/code/lab/<notebook>.txt): an edit to a module re-runs exactly the stages that run it.
vars:
  - papermill: >-
      mkdir -p reports/notebooks && python -m granular_impact.pipeline.warm_start papermill
      --engine inprocess --log-level WARNING
      --no-progress-bar --cwd notebooks -k granular-impact
stages:
  code:
    # The modules after the folders: the stages `site`, `params` and `plot_data` run them.
    cmd: >-
      python -m granular_impact.pipeline.code_deps notebooks data/code/lab
      granular_impact.manuscript.site granular_impact.pipeline.cli
      granular_impact.manuscript.plot_data
    deps: [src/granular_impact, notebooks]
    outs: [data/code/lab]
  # The stages' own checks of params.yaml, before any of them runs: DVC empties a stage's
  # outputs before its command, so a stage that refused its params would leave them gone. The
  # stamp names the file, not its values: an edited knob re-runs this check and the stages
  # that read the knob, not the others. (virtual/dvc.yaml checks its file with this one.)
  params:
    cmd: python -m granular_impact.pipeline.cli check-params params.yaml --stamp reports/params/lab.txt
    deps: [params.yaml, data/code/lab/cli.txt]
    outs:
      - reports/params/lab.txt: {cache: false}
  track:
    cmd: >-
      ${papermill} notebooks/track.ipynb reports/notebooks/track.ipynb
      -p tracks_dir ../data/tracks
    deps: [reports/params/lab.txt, notebooks/track.ipynb, data/code/lab/track.txt, data/raw]
    params: [tracking]
    outs: [data/tracks, reports/notebooks/track.ipynb]
  kinematics:
    cmd: >-
      ${papermill} notebooks/kinematics.ipynb reports/notebooks/kinematics.ipynb
      -p kinematics_dir ../data/kinematics
    deps: [reports/params/lab.txt, notebooks/kinematics.ipynb, data/code/lab/kinematics.txt,
      data/raw/runs.csv, data/tracks]
    params: [smoothing, constants.g_m_s2]
    outs: [data/kinematics, reports/notebooks/kinematics.ipynb]
  drag:
    cmd: >-
      ${papermill} notebooks/drag.ipynb reports/notebooks/drag.ipynb -p drag_dir ../data/drag
    deps: [reports/params/lab.txt, notebooks/drag.ipynb, data/code/lab/drag.txt, data/raw/runs.csv,
      data/kinematics]
    params: [drag]
    outs: [data/drag, reports/notebooks/drag.ipynb]
  collapse:
    cmd: >-
      ${papermill} notebooks/collapse.ipynb reports/notebooks/collapse.ipynb
      -p collapse_dir ../data/collapse -p report_path ../reports/stages/collapse.json
      -p tables_dir ../reports/tables
    deps: [reports/params/lab.txt, notebooks/collapse.ipynb, data/code/lab/collapse.txt,
      data/raw/runs.csv, data/kinematics,
      data/drag]
    params: [collapse, constants.g_m_s2]
    outs:
      - data/collapse
      - reports/notebooks/collapse.ipynb
      - reports/stages/collapse.json: {cache: false}
      - reports/tables/fits.csv: {cache: false}
      - reports/tables/stops.csv: {cache: false}
  # The columns the plots below draw, in small files git tracks: DVC's cache, which holds the
  # stages' outputs, is not in a fresh clone (granular_impact.manuscript.plot_data).
  plot_data:
    cmd: >-
      python -m granular_impact.manuscript.plot_data data/collapse/tip.csv
      reports/plots/collapse/tip.csv slope h_plateau_kg_m h_scaled_1_plus_s2_kg_m
      h_scaled_with_tip_kg_m
    deps: [data/code/lab/plot_data.txt, data/collapse/tip.csv]
    outs:
      - reports/plots/collapse/tip.csv: {cache: false}
  # One stage per figure, so that each re-runs only on what it draws. (DVC's foreach cannot
  # give its items dependency lists of different lengths, and the figures read different data.)
  figure_1:
    cmd: ${papermill} notebooks/figure_1.ipynb reports/notebooks/figure_1.ipynb -p output ../paper/figures/fig1.pdf
    deps: [reports/params/lab.txt, notebooks/figure_1.ipynb, data/code/lab/figure_1.txt,
      data/raw/runs.csv]
    params: [collapse.shape_target, collapse.shape_width_cm, collapse.width_slope,
      collapse.width_target]
    outs: [paper/figures/fig1.pdf, reports/notebooks/figure_1.ipynb]
  figure_2:
    cmd: ${papermill} notebooks/figure_2.ipynb reports/notebooks/figure_2.ipynb -p output ../paper/figures/fig2.pdf
    deps: [notebooks/figure_2.ipynb, data/code/lab/figure_2.txt, data/raw/runs.csv, data/kinematics]
    outs: [paper/figures/fig2.pdf, reports/notebooks/figure_2.ipynb]
  figure_3:
    cmd: ${papermill} notebooks/figure_3.ipynb reports/notebooks/figure_3.ipynb -p output ../paper/figures/fig3.pdf
    deps: [reports/params/lab.txt, notebooks/figure_3.ipynb, data/code/lab/figure_3.txt,
      data/raw/runs.csv, data/raw/accel,
      data/kinematics]
    params: [constants.g_m_s2]
    outs: [paper/figures/fig3.pdf, reports/notebooks/figure_3.ipynb]
  figure_4:
    cmd: ${papermill} notebooks/figure_4.ipynb reports/notebooks/figure_4.ipynb -p output ../paper/figures/fig4.pdf
    deps: [reports/params/lab.txt, notebooks/figure_4.ipynb, data/code/lab/figure_4.txt,
      data/raw/runs.csv, data/kinematics,
      data/collapse/fits.csv]
    params: [collapse.shape_target, collapse.shape_width_cm, figures.trajectory_height_cm,
      constants.g_m_s2]
    outs: [paper/figures/fig4.pdf, reports/notebooks/figure_4.ipynb]
  figure_5:
    cmd: ${papermill} notebooks/figure_5.ipynb reports/notebooks/figure_5.ipynb -p output ../paper/figures/fig5.pdf
    deps: [reports/params/lab.txt, notebooks/figure_5.ipynb, data/code/lab/figure_5.txt,
      data/raw/runs.csv,
      data/kinematics/summary.csv, data/drag]
    params: [drag.kp_cutoff, figures.pairs_target, figures.pairs_slope, figures.pairs_width_cm]
    outs: [paper/figures/fig5.pdf, reports/notebooks/figure_5.ipynb]
  figure_6:
    cmd: ${papermill} notebooks/figure_6.ipynb reports/notebooks/figure_6.ipynb -p output ../paper/figures/fig6.pdf
    deps: [reports/params/lab.txt, notebooks/figure_6.ipynb, data/code/lab/figure_6.txt,
      data/raw/runs.csv, data/drag,
      data/collapse/tip.csv, reports/stages]
    params: [collapse.shape_target, collapse.shape_width_cm]
    outs: [paper/figures/fig6.pdf, reports/notebooks/figure_6.ipynb]
  figure_7:
    cmd: ${papermill} notebooks/figure_7.ipynb reports/notebooks/figure_7.ipynb -p output ../paper/figures/fig7.pdf
    deps: [reports/params/lab.txt, notebooks/figure_7.ipynb, data/code/lab/figure_7.txt,
      data/raw/runs.csv, data/drag]
    params: [collapse.width_target, collapse.width_slope]
    outs: [paper/figures/fig7.pdf, reports/notebooks/figure_7.ipynb]
  figure_8:
    cmd: ${papermill} notebooks/figure_8.ipynb reports/notebooks/figure_8.ipynb -p output ../paper/figures/fig8.pdf
    deps: [reports/params/lab.txt, notebooks/figure_8.ipynb, data/code/lab/figure_8.txt,
      data/raw/runs.csv,
      data/kinematics/summary.csv, data/collapse/fits.csv]
    params: [collapse.density_slope, collapse.density_width_cm, collapse.plateau_energy_j,
      constants.g_m_s2]
    outs: [paper/figures/fig8.pdf, reports/notebooks/figure_8.ipynb]
  figure_9:
    cmd: ${papermill} notebooks/figure_9.ipynb reports/notebooks/figure_9.ipynb -p output ../paper/figures/fig9.pdf
    deps: [reports/params/lab.txt, notebooks/figure_9.ipynb, data/code/lab/figure_9.txt,
      data/raw/runs.csv, data/drag]
    params: [collapse.density_slope, collapse.density_width_cm]
    outs: [paper/figures/fig9.pdf, reports/notebooks/figure_9.ipynb]
  manuscript:
    cmd: >-
      ${papermill} notebooks/manuscript.ipynb reports/notebooks/manuscript.ipynb
      -p paper_dir ../paper -p summary_path ../metrics/summary.json
    # reports/stages and paper/figures hold what the virtual checks write, where they run: the
    # text quotes them (and carries the validation appendix) only if they exist.
    deps: [reports/params/lab.txt, notebooks/manuscript.ipynb, data/code/lab/manuscript.txt,
      paper/main.tex,
      paper/references.bib, paper/figures, data/raw/runs.csv, data/kinematics/summary.csv,
      data/drag/summary.csv, data/collapse/fits.csv, data/collapse/tip.csv, reports/stages]
    params: [smoothing.width_fraction, smoothing.stop_fit_s, smoothing.max_gap_frames, drag, collapse]
    outs: [paper/values.tex, paper/provenance.tex, paper/main.pdf, reports/notebooks/manuscript.ipynb]
    metrics:
      - metrics/summary.json: {cache: false}
  # The reviewer's edition (granular_impact.manuscript.site): a page per figure of the text, every
  # executed notebook as HTML, the metrics and the plots. reports/notebooks and paper/figures are
  # folders, as for the manuscript, so that the virtual stages' notebooks and figures are
  # dependencies where they exist; reports/plots holds the data of both plots sections. The
  # pages quote the locks' input hashes, the code manifests' too: hence all of data/code (the
  # site's own manifest, data/code/lab/site.txt, among them), which a manifest edit that leaves
  # a figure's bytes unchanged still reaches.
  site:
    cmd: python -m granular_impact.manuscript.site --out site
    deps: [data/code, paper/main.pdf, paper/main.tex, paper/values.tex,
      paper/figures, reports/notebooks, metrics/summary.json, reports/tables/stops.csv,
      reports/plots, .dvc/plots]
    outs: [site]

# `dvc plots show` / `dvc plots diff` between experiments (files git tracks: stage plot_data, and
# reports/tables/stops.csv of collapse); the templates in .dvc/plots/ are DVC's
# own `scatter` with the y scale reversed (a depth points down) and coloured by target and slope
# (the `target_slope` column of reports/tables/stops.csv).
plots:
  - stopping_depth:
      title: "Stopping depth against impact energy, by target, cone slope and width"
      template: depth_scatter_grouped
      x: K_i_J
      x_label: "K_i (J)"
      y_label: "z_stop, downward (cm)"
      y:
        reports/tables/stops.csv: z_stop_cm
  - shape_collapse:
      title: "Plateau drag against cone slope: raw, / (1 + s^2), with the tip term"
      template: marked_linear
      x: slope
      x_label: "cone slope s"
      y_label: "h (kg/m)"
      y:
        reports/plots/collapse/tip.csv: [h_plateau_kg_m, h_scaled_1_plus_s2_kg_m,
          h_scaled_with_tip_kg_m]
