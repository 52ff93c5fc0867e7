# The MPI study test's scene (tests/mpi.cmake): a bed too small to mean anything physically
# (200 grains, settled for 0.5 s, short blows, no breakage), so that a study of three runs
# costs a few CPU seconds and the test can run it five times.
#   mpirun --oversubscribe -np 2 crater study tests/scenes/study-mpi.yaml \
#          --vary tamping.drop_height=1,2,3 --threads 1 --no-render -o DIR
name: study-mpi
container:
  diameter: 0.9
  height: 1.2
particles:
  count: 200
settle:
  max_time: 0.5
tamping:
  drop_height: 1.0
  blows: 3
  max_blow_time: 0.08
  lift_time: 0.2
breakage:
  enabled: false
output:
  every: 0.01
  snapshot_every: 0.05
  snapshots: false
render:
  width: 320
  height: 180
