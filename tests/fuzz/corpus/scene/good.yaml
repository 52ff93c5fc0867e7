# A scene that sets a few keys in every style the format allows.
name: good-scene
seed: 42
gravity: 9.81
container: {diameter: 3.0, height: 2.5}
particles:
  count: 5000
  radius: 0.05          # m
  kn: 1e7
  ks: 5.0e6
  rh: 1                 # an int for a real key
breakage:
  enabled: false
  dispersal: raw
  measure:
    diameter: 0.6
render:
  width: 640
  height: 360
  color: stress
  camera:
    azimuth: -45.5
    distance: 7
