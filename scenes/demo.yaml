# The README's demo: the paper's physics (SPEC §2 defaults: grains, contacts, hammer, breakage)
# in a smaller container, about 3,500 grains, three blows from 10 m. It runs start to finish in
# a few minutes on 2 cores and writes a movie, frames, snapshots and time series to out/demo.
#
# The hammer is guided (vertical motion only): a free hammer tips in its own crater (on the
# paper's 3.5 m bed without breakage it tumbled past 30 degrees by the fourth blow).
container:
  diameter: 1.6
  height: 2.0
particles:
  count: 3500
settle:
  max_time: 2.5
hammer:
  guided: true
tamping:
  drop_height: 10.0
  blows: 3
  # the impact is over in 50 ms; after 0.3 s the hammer only creeps (about 1 cm more by
  # 0.6 s), and fragments at the walls hold the time step at 3.6e-6 s
  max_blow_time: 0.3
output:
  every: 0.01
  snapshot_every: 0.05
render:
  width: 960
  height: 540
  fps: 30
