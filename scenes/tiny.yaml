# A tiny bed for tests: about 800 grains in a 1.2 m cylinder, two blows from 2 m.
container:
  diameter: 1.2
  height: 1.5
particles:
  count: 800
settle:
  max_time: 1.5
tamping:
  drop_height: 2.0
  blows: 2
  max_blow_time: 0.4
breakage:
  enabled: false
output:
  every: 0.01
  snapshot_every: 0.05
render:
  width: 320
  height: 180
