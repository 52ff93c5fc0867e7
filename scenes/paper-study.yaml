# The published grid of the paper (docs/paper-study.md): drop heights 2, 4, 6, 8, 10 m, each with and
# without particle breakage, 10 blows, all ten runs from one settled bed of 73,318 grains.
# A scene file cannot hold the varied keys, so the grid is given on the command line:
#
#   crater study scenes/paper-study.yaml \
#       --vary tamping.drop_height=2,4,6,8,10 --vary breakage.enabled=true,false -j 2
#
# Results in out/paper-study-study/ (report.html, study.csv, br_fit.csv, plots/, one folder per
# run). Interrupted? Run the same command again: finished runs are skipped and the others
# resume from their checkpoints. Add --no-render to skip frames and movies (much faster).
#
# Every other key is the paper's model, as in crater's defaults (`crater check` prints them
# all); the ones that define the study are repeated here so the file reads on its own.
name: paper-study
container:
  diameter: 3.5
  height: 3.5
particles:
  count: 73318
  radius: 0.04
  density: 2600
  kn: 5.0e+6
  ks: 5.0e+6
  rh: 0.5
  friction: 0.5
  damping: 0.7
hammer:
  diameter: 0.5
  height: 0.2
  density: 7800
  spheres: 88
tamping:
  drop_height: 10.0   # varied: 2, 4, 6, 8, 10
  blows: 10
breakage:
  enabled: true       # varied: true, false
  sigma_lim0: 3.0e+9
  d0: 0.002
  m: 10
  interval: 0.003
  min_diameter: 0.015
time:
  levels: 3           # multi-rate stepping: fragments sub-step, the bed keeps its step (docs/model.md §4)
