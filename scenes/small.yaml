# A small bed for tests and quick looks: 2000 grains, about 0.8 m deep, in a 1.2 m cylinder.
container:
  diameter: 1.2
  height: 2.0
particles:
  count: 2000
settle:
  max_time: 5.0   # the key's default: cut at 2.5 s, the top layer was still loose and blow 1 hit it
tamping:
  drop_height: 4.0
  blows: 3
  max_blow_time: 0.5
breakage:
  enabled: false
output:
  every: 0.01
  snapshot_every: 0.05
render:
  width: 480
  height: 270
