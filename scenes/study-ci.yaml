# The reduced study of the CI test (tests/study.cmake): the tiny bed, 2 blows, short blows.
#   crater study scenes/study-ci.yaml --vary tamping.drop_height=1,2 \
#                --vary breakage.enabled=true,false -j 2 --no-render
name: study-ci
container:
  diameter: 1.2
  height: 1.5
particles:
  count: 800
settle:
  max_time: 1.0
tamping:
  drop_height: 2.0
  blows: 2
  max_blow_time: 0.2
breakage:
  enabled: true
  # one generation at most (fragments of 0.0504 m are below 0.05 * 4^(1/3) = 0.079 m), so a
  # bed that breaks everywhere grows to 3200 spheres at worst and the test stays short
  min_diameter: 0.05
output:
  every: 0.01
  snapshot_every: 0.05
  # snapshots on, contacts off: the report's "breakage concentrates under the impact point"
  # reads each breakage run's last snapshot
  contacts: false
render:
  width: 320
  height: 180
