# The sensitivity bed of the paper study: about 20,000 grains of the paper's size and
# contacts in a 2.4 m cylinder (a bed about 1.9 m deep; the hammer's diameter a fifth of the
# container's, as on the paper's 3.5 m bed, where it is a seventh), the paper's hammer from
# 10 m, 10 blows. It shows which model choices set the sign and size of the breakage effect:
#
#   crater study scenes/sensitivity.yaml --vary breakage.enabled=true,false -j 2
#   crater study scenes/sensitivity.yaml --vary breakage.dispersal=bulking,relaxed,raw -j 2
#   crater study scenes/sensitivity.yaml --vary breakage.bulk_force=0.05,0.1,0.2 -j 2
#   crater study scenes/sensitivity.yaml --vary particles.kn=2.5e6 ... (the series reading)
name: sensitivity
container:
  diameter: 2.4
  height: 2.5
particles:
  count: 20000
tamping:
  drop_height: 10.0
  blows: 10
time:
  levels: 3        # multi-rate stepping, as the paper study
