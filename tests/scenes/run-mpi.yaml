# The bed of test_run_mpi: 4,000 grains, so that 2 and 3 ranks each own a part of it (a
# rank's range is cut at a multiple of 1,024 grains: scenes/tiny.yaml's 800 would all fall to
# the last rank), and two short blows from 2 m.
container:
  diameter: 2.6
  height: 1.5
particles:
  count: 4000
settle:
  max_time: 0.8
tamping:
  drop_height: 2.0
  blows: 2
  max_blow_time: 0.2
breakage:
  enabled: false
output:
  every: 0.01
  snapshot_every: 0.05
  contacts: true
render:
  width: 320
  height: 180
