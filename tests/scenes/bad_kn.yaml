# particles.kn is given a word instead of a number (line 6), for test_scene_check_cli.
container:
  diameter: 3.5
particles:
  radius: 0.04
  kn: stiff
