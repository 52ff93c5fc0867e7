# One output step of a tiled bed of a million grains (tests/bench/tile_bed.py), to measure
# what rank 0 holds when it writes a split run's snapshot and draws its frame
# (tests/bench/README.md, "An output step of a million grains"). Give the bed:
#   python3 tests/bench/tile_bed.py 1000000 out/bed-1m.csv
#   crater run tests/bench/frame_1m.yaml --set particles.file=out/bed-1m.csv -o out/frame-1m
container:            # tile_bed.py's cylinder for 1,000,000 grains
  diameter: 12.6214
  height: 8.53193
settle:
  max_time: 0         # the tiled bed as it is: only the output step is measured
tamping:
  blows: 0
time:
  duration: 0.0002    # a few steps: the first output step and the last
output:
  every: 0.001
render:
  width: 1280
  height: 720
