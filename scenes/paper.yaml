# The published model (crater's defaults; docs/paper-study.md): 73,318 spheres of r = 0.04 m in a 3.5 m x 3.5 m
# cylinder, the 0.5 m x 0.2 m, 306.3 kg hammer of 88 pebbles dropped 10 times from 10 m, with
# particle breakage. Every key below is at its default; they are written out so the file reads
# as the paper's parameter table.
name: paper
seed: 1
gravity: 9.8
container:
  diameter: 3.5
  height: 3.5
  kn: 1.0e8
  ks: 1.0e8
  friction: 0.5
particles:
  count: 73318
  radius: 0.04
  density: 2600
  kn: 5.0e6
  ks: 5.0e6
  rh: 0.5
  friction: 0.5
  damping: 0.7
  young: 70.0e9
  poisson: 0.3
settle:
  ratio: 1.0e-4
  max_time: 5.0
hammer:
  diameter: 0.5
  height: 0.2
  density: 7800
  spheres: 88
  kn: 5.0e6
  ks: 5.0e6
  friction: 0.5
  damping: 0.0
tamping:
  drop_height: 10.0
  blows: 10
breakage:
  enabled: true
  sigma_lim0: 3.0e9
  d0: 0.002
  m: 10
  interval: 0.003
  min_diameter: 0.015
time:
  safety: 0.4
