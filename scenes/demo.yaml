# The README's demo: the paper's physics (crater's defaults: grains, contacts, hammer, breakage)
# in a smaller container, about 3,500 grains, three blows from 10 m. It runs start to finish in
# about ten minutes on 2 cores and writes a movie, frames, snapshots and time series to out/demo.
#
# The hammer is guided (vertical motion only, the default): a free hammer (hammer.guided: false)
# tips in its own crater. Between blows it is lifted, the bed comes to rest, and it is set down
# again 2 mm above the crater floor.
container:
  diameter: 1.6
  height: 2.0
particles:
  count: 3500
settle:
  max_time: 4.0   # meets settle.ratio (1e-4) at about 2.8 s
tamping:
  drop_height: 10.0
  blows: 3
  # the strike is over in 25 ms; after 0.3 s the hammer only creeps (1.4 cm/s, slowing),
  # and fragments at the walls hold the time step at 3.6e-6 s
  max_blow_time: 0.3
output:
  every: 0.01
  snapshot_every: 0.05
  # slow motion of each strike: from the first contact until the hammer stops going down
  # (about 50 ms), an output step each time the hammer has lost another 1/30 of its speed,
  # so the crater forms over 30 frames, densest where the hammer decelerates hardest
  impact_frames: 30
render:
  width: 960
  height: 540
  fps: 30
