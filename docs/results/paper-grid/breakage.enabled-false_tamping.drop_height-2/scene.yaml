# crater scene, fully resolved: every key with its value (SI units).
# Loading this file gives the same scene; `crater check --keys` lists the keys.
# from: scenes/paper-study.yaml
name: paper-study                       # run name; default: the scene file's stem
seed: 1                                 # seeds every random stream
gravity: 9.8                            # m/s^2: gravitational acceleration (downwards)
container:
  diameter: 3.5                         # m: cylinder diameter
  height: 3.5                           # m: cylinder height
  kn: 100000000                         # N/m: particle-wall mean normal stiffness k_m
  ks: 100000000                         # N/m: particle-wall shear stiffness
  friction: 0.5                         # particle-wall friction coefficient
  young: 200000000000                   # Pa: wall Young's modulus (breakage criterion)
  poisson: 0.3                          # wall Poisson's ratio (breakage criterion)
particles:
  count: 73318                          # number of spheres generated (ignored with particles.file)
  file: ""                              # CSV x,y,z,r[,vx,vy,vz,wx,wy,wz] to start from instead of generating a packing
  radius: 0.04                          # m: sphere radius of generated grains
  psd: mono                             # (crater) grading of generated grains: mono (every radius particles.radius) or uniform (mass passing linear in diameter, from 2 radius_min to 2 radius)
  radius_min: 0                         # m: (crater) smallest radius of a graded bed (particles.psd: uniform); 0: half of particles.radius
  density: 2600                         # kg/m^3: grain density
  kn: 5000000                           # N/m: particle-particle mean normal stiffness k_m
  ks: 5000000                           # N/m: particle-particle shear stiffness k_s
  rh: 0.5                               # hysteresis ratio R_h = k_load/k_unload (1 = elastic); all contact types
  friction: 0.5                         # particle-particle friction coefficient
  rolling_friction: 0                   # (crater) rolling resistance mu_r (0: none): moment capped at mu_r R F_n, stiffness k_s R^2; all contact types
  damping: 0.7                          # local damping coefficient alpha
  young: 70000000000                    # Pa: grain Young's modulus (breakage criterion only)
  poisson: 0.3                          # grain Poisson's ratio (breakage criterion only)
settle:
  ratio: 0.0001                         # settled when mean unbalanced force / mean contact force falls below this
  damping: 0.1                          # (crater) local damping while the bed settles (-1: particles.damping); at 0.7 a bed creeps and never meets settle.ratio
  max_time: 5                           # s: settling time limit; 0 skips settling
hammer:
  diameter: 0.5                         # m: hammer cylinder diameter
  height: 0.2                           # m: hammer cylinder height
  density: 7800                         # kg/m^3: hammer density (mass and inertia of the solid cylinder)
  spheres: 88                           # pebbles in the hammer clump
  kn: 5000000                           # N/m: hammer-particle mean normal stiffness k_m
  ks: 5000000                           # N/m: hammer-particle shear stiffness
  friction: 0.5                         # hammer-particle friction coefficient
  guided: true                          # (crater) true: the hammer only moves vertically, as if guided by the crane; false: a free 6-DOF rigid body
  damping: 0                            # local damping of the hammer
  young: 200000000000                   # Pa: hammer Young's modulus (breakage criterion)
  poisson: 0.3                          # hammer Poisson's ratio (breakage criterion)
tamping:
  drop_height: 2                        # m: drop height H; impact speed sqrt(2 g H)
  blows: 10                             # number of blows; 0 runs without a hammer
  rest_speed: 0.01                      # m/s: hammer at rest below this speed
  rest_time: 0.02                       # s: for this long
  max_blow_time: 1.5                    # s: a blow ends after this at the latest
  gap: 0.002                            # m: (crater) the hammer is placed this far above the highest grain under its footprint
  lift_time: 2                          # s: (crater) between blows, with the hammer lifted, the bed settles until no grain is in flight where the hammer will stand and the floor under it has moved less than rest_speed * rest_time over rest_time, or this long at most
breakage:
  enabled: false                        # particles break into fragments
  sigma_lim0: 3000000000                # Pa: limit strength at d0
  d0: 0.002                             # m: reference diameter of the size effect
  m: 10                                 # Weibull modulus
  scatter: false                        # (crater) per-particle Weibull strength scatter from the seeded stream
  interval: 0.003                       # s: simulated time between breakage checks
  min_diameter: 0.015                   # m: comminution limit: no fragment is smaller
  dispersal: bulking                    # bulking, relaxed or raw: how the overlapping fragments of a break are let apart
  relax_time: 0.003                     # s: decay time of sibling overlap (relaxed)
  bulk_force: 0.1                       # (crater) most a sibling pair pushes while bulking, as a fraction of its F_lim
  relax_force: 0.02                     # (crater) most a sibling pair pushes while relaxing, as a fraction of its F_lim
  measure:
    diameter: 0.7                       # m: PSD/Br measurement cylinder diameter
    height: 0.5                         # m: PSD/Br measurement cylinder height
  fractal_dimension: 2.5                # fractal dimension alpha of the ultimate PSD
time:
  safety: 0.4                           # dt = safety * min sqrt(m/k)
  levels: 3                             # (crater) multi-rate stepping: fragments sub-step at their own stable step, down to dt / 2^levels, while the bed keeps its step; 0: one dt for all
  duration: 0                           # s: with blows 0: simulated seconds to run after settling
output:
  every: 0.005                          # s: simulated time between output steps (frames, snapshots)
  series_every: 0.0005                  # s: simulated time between time-series rows
  snapshot_every: 0.25                  # s: simulated time between snapshots (a multiple of output.every)
  impact_time: 0.25                     # s: (crater) time after each release with an output step every output.every
  settle_every: 0.05                    # s: (crater) time between output steps later in a blow, while the hammer settles (a multiple of output.every)
  impact_every: 0                       # s: (crater) slow motion of each strike: from the blow's first hammer contact until the hammer first stops, an output step (with a snapshot) every this long, on top of the regular ones; 0: none
  impact_frames: 0                      # (crater) slow motion of each strike keyed to the hammer's deceleration: an output step (with a snapshot) each time the hammer has lost another 1/N of its speed at first contact, so the strike shows in at least N of them; 0: none
  contacts: false                       # (crater) write snapshots/contacts_NNNNNN.vtp (the contact network: grain ids, force, overlap) beside each snapshot
  frames: true                          # write frames/frame_NNNNNN.png
  movie: true                           # write movie.mp4
  snapshots: true                       # write VTK snapshots
render:
  width: 1280                           # px: frame width (even)
  height: 720                           # px: frame height (even)
  fps: 30                               # 1/s: movie frame rate
  color: generation                     # generation, stress, criticality, speed or displacement
  show: all                             # (crater) all, or fragments: intact grains drawn faint
  chains: false                         # (crater) draw the force chains: a cylinder between the centres of every two grains in contact, width and colour by normal force, the grains faint
  cut: true                             # cut away the near half through the hammer axis
  cut_angle: 0                          # deg: (crater) rotation of the cut plane about the axis, from facing the camera
  camera:
    azimuth: 30                         # deg: camera azimuth
    elevation: 15                       # deg: camera elevation
    distance: 6                         # m: camera distance from the target
