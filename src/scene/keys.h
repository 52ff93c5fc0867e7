/* The scene format, one row per key: the parser, `crater check`, the defaults and the
 * key reference docs/scene-keys.md all come from this table.
 *
 * KEY(field, "yaml.path", type, numeric default, text default, min, max, bed, "unit", "meaning")
 *   type: REAL (double), INT (int64), BOOL, TEXT (string), PATH (string, resolved against
 *   the scene file's folder), ENUM (int; the text default and CRATER_ENUM_<field> list the
 *   choices). min/max bound REAL and INT values (inclusive).
 *   bed: whether the key defines the settled bed, so that beds are cached by these keys'
 *   values (crater_scene_bed_key): 0 no; BED(n) yes, as the n-th line of the bed's key text;
 *   BED_GRADED(n) only when particles.psd is not mono (monodisperse beds kept the key text
 *   they had before graded beds). The key text names a cached bed (beds/bed-HASH.state): a
 *   place never changes, or every cached bed stops matching. A bed-defining PATH key adds the
 *   FNV-1a 64 of its file's bytes on the line after its own.
 *
 * Keys that go beyond the paper's model are marked "(crater)" in their meaning. */
#ifndef CRATER_SCENE_KEYS_H
#define CRATER_SCENE_KEYS_H

#define CRATER_INF 1e300

/* the bed column's marks (see above); BED(n) > 0, BED_GRADED(n) < 0 */
#define BED(n) (n)
#define BED_GRADED(n) (-(n))

#define CRATER_SCENE_KEYS(KEY) \
  KEY(name,                      "name",                       TEXT, 0,      "",          0, 0, 0,             "", "run name; default: the scene file's stem") \
  KEY(seed,                      "seed",                       INT,  1,      "",          0, 4294967295.0, BED(1),        "", "seeds every random stream") \
  KEY(gravity,                   "gravity",                    REAL, 9.8,    "",          0, 1000, BED(2),        "m/s^2", "gravitational acceleration (downwards)") \
  KEY(container_diameter,        "container.diameter",         REAL, 3.5,    "",          1e-3, 1e4, BED(3),        "m", "cylinder diameter") \
  KEY(container_height,          "container.height",           REAL, 3.5,    "",          1e-3, 1e4, BED(4),        "m", "cylinder height") \
  KEY(container_kn,              "container.kn",               REAL, 1e8,    "",          1e-6, 1e15, BED(5),        "N/m", "particle-wall mean normal stiffness k_m") \
  KEY(container_ks,              "container.ks",               REAL, 1e8,    "",          0, 1e15, BED(6),        "N/m", "particle-wall shear stiffness") \
  KEY(container_friction,        "container.friction",         REAL, 0.5,    "",          0, 100, BED(7),        "", "particle-wall friction coefficient") \
  KEY(container_young,           "container.young",            REAL, 200e9,  "",          1, 1e15, 0,             "Pa", "wall Young's modulus (breakage criterion)") \
  KEY(container_poisson,         "container.poisson",          REAL, 0.3,    "",          -1, 0.5, 0,             "", "wall Poisson's ratio (breakage criterion)") \
  KEY(particles_count,           "particles.count",            INT,  73318,  "",          1, 100000000, BED(8),        "", "number of spheres generated (ignored with particles.file)") \
  KEY(particles_file,            "particles.file",             PATH, 0,      "",          0, 0, BED(9),        "", "CSV x,y,z,r[,vx,vy,vz,wx,wy,wz] to start from instead of generating a packing") \
  KEY(particles_radius,          "particles.radius",           REAL, 0.04,   "",          1e-6, 100, BED(10),       "m", "sphere radius of generated grains") \
  KEY(particles_psd,             "particles.psd",              ENUM, 0,      "mono",      0, 0, BED_GRADED(11), "", "(crater) grading of generated grains: mono (every radius particles.radius) or uniform (mass passing linear in diameter, from 2 radius_min to 2 radius)") \
  KEY(particles_radius_min,      "particles.radius_min",       REAL, 0,      "",          0, 100, BED_GRADED(12), "m", "(crater) smallest radius of a graded bed (particles.psd: uniform); 0: half of particles.radius") \
  KEY(particles_density,         "particles.density",          REAL, 2600,   "",          1e-3, 1e6, BED(13),       "kg/m^3", "grain density") \
  KEY(particles_kn,              "particles.kn",               REAL, 5e6,    "",          1e-6, 1e15, BED(14),       "N/m", "particle-particle mean normal stiffness k_m") \
  KEY(particles_ks,              "particles.ks",               REAL, 5e6,    "",          0, 1e15, BED(15),       "N/m", "particle-particle shear stiffness k_s") \
  KEY(particles_rh,              "particles.rh",               REAL, 0.5,    "",          1e-6, 1, BED(16),       "", "hysteresis ratio R_h = k_load/k_unload (1 = elastic); all contact types") \
  KEY(particles_friction,        "particles.friction",         REAL, 0.5,    "",          0, 100, BED(17),       "", "particle-particle friction coefficient") \
  KEY(particles_rolling_friction,"particles.rolling_friction", REAL, 0,      "",          0, 10, BED(18),       "", "(crater) rolling resistance mu_r (0: none): moment capped at mu_r R F_n, stiffness k_s R^2; all contact types") \
  KEY(particles_damping,         "particles.damping",          REAL, 0.7,    "",          0, 0.999, BED(19),       "", "local damping coefficient alpha") \
  KEY(particles_young,           "particles.young",            REAL, 70e9,   "",          1, 1e15, 0,             "Pa", "grain Young's modulus (breakage criterion only)") \
  KEY(particles_poisson,         "particles.poisson",          REAL, 0.3,    "",          -1, 0.5, 0,             "", "grain Poisson's ratio (breakage criterion only)") \
  KEY(settle_ratio,              "settle.ratio",               REAL, 1e-4,   "",          0, 1, BED(21),       "", "settled when mean unbalanced force / mean contact force falls below this") \
  KEY(settle_damping,            "settle.damping",             REAL, 0.1,    "",          -1, 0.999, BED(20),       "", "(crater) local damping while the bed settles (-1: particles.damping); at 0.7 a bed creeps and never meets settle.ratio") \
  KEY(settle_max_time,           "settle.max_time",            REAL, 5.0,    "",          0, 1e6, BED(22),       "s", "settling time limit; 0 skips settling") \
  KEY(hammer_diameter,           "hammer.diameter",            REAL, 0.5,    "",          1e-3, 1e3, 0,             "m", "hammer cylinder diameter") \
  KEY(hammer_height,             "hammer.height",              REAL, 0.2,    "",          1e-3, 1e3, 0,             "m", "hammer cylinder height") \
  KEY(hammer_density,            "hammer.density",             REAL, 7800,   "",          1e-3, 1e6, 0,             "kg/m^3", "hammer density (mass and inertia of the solid cylinder)") \
  KEY(hammer_spheres,            "hammer.spheres",             INT,  88,     "",          1, 100000, 0,             "", "pebbles in the hammer clump") \
  KEY(hammer_kn,                 "hammer.kn",                  REAL, 5e6,    "",          1e-6, 1e15, 0,             "N/m", "hammer-particle mean normal stiffness k_m") \
  KEY(hammer_ks,                 "hammer.ks",                  REAL, 5e6,    "",          0, 1e15, 0,             "N/m", "hammer-particle shear stiffness") \
  KEY(hammer_friction,           "hammer.friction",            REAL, 0.5,    "",          0, 100, 0,             "", "hammer-particle friction coefficient") \
  KEY(hammer_guided,             "hammer.guided",              BOOL, 1,      "",          0, 1, 0,             "", "(crater) true: the hammer only moves vertically, as if guided by the crane; false: a free 6-DOF rigid body") \
  KEY(hammer_damping,            "hammer.damping",             REAL, 0.0,    "",          0, 0.999, 0,             "", "local damping of the hammer") \
  KEY(hammer_young,              "hammer.young",               REAL, 200e9,  "",          1, 1e15, 0,             "Pa", "hammer Young's modulus (breakage criterion)") \
  KEY(hammer_poisson,            "hammer.poisson",             REAL, 0.3,    "",          -1, 0.5, 0,             "", "hammer Poisson's ratio (breakage criterion)") \
  KEY(tamping_drop_height,       "tamping.drop_height",        REAL, 10.0,   "",          0, 1e4, 0,             "m", "drop height H; impact speed sqrt(2 g H)") \
  KEY(tamping_blows,             "tamping.blows",              INT,  10,     "",          0, 100000, 0,             "", "number of blows; 0 runs without a hammer") \
  KEY(tamping_rest_speed,        "tamping.rest_speed",         REAL, 0.01,   "",          0, 1e3, 0,             "m/s", "hammer at rest below this speed") \
  KEY(tamping_rest_time,         "tamping.rest_time",          REAL, 0.02,   "",          0, 1e3, 0,             "s", "for this long") \
  KEY(tamping_max_blow_time,     "tamping.max_blow_time",      REAL, 1.5,    "",          1e-6, 1e4, 0,             "s", "a blow ends after this at the latest") \
  KEY(tamping_gap,               "tamping.gap",                REAL, 0.002,  "",          0, 10, 0,             "m", "(crater) the hammer is placed this far above the highest grain under its footprint") \
  KEY(tamping_lift_time,         "tamping.lift_time",          REAL, 2.0,    "",          0, 1e4, 0,             "s", "(crater) between blows, with the hammer lifted, the bed settles until no grain is in flight where the hammer will stand and the floor under it has moved less than rest_speed * rest_time over rest_time, or this long at most") \
  KEY(breakage_enabled,          "breakage.enabled",           BOOL, 1,      "",          0, 1, 0,             "", "particles break into fragments") \
  KEY(breakage_sigma_lim0,       "breakage.sigma_lim0",        REAL, 3e9,    "",          1, 1e15, 0,             "Pa", "limit strength at d0") \
  KEY(breakage_d0,               "breakage.d0",                REAL, 0.002,  "",          1e-9, 100, 0,             "m", "reference diameter of the size effect") \
  KEY(breakage_m,                "breakage.m",                 REAL, 10,     "",          0.1, 1000, 0,             "", "Weibull modulus") \
  KEY(breakage_scatter,          "breakage.scatter",           BOOL, 0,      "",          0, 1, 0,             "", "(crater) per-particle Weibull strength scatter from the seeded stream") \
  KEY(breakage_interval,         "breakage.interval",          REAL, 0.003,  "",          1e-9, 1e6, 0,             "s", "simulated time between breakage checks") \
  KEY(breakage_min_diameter,     "breakage.min_diameter",      REAL, 0.015,  "",          1e-9, 100, 0,             "m", "comminution limit: no fragment is smaller") \
  KEY(breakage_dispersal,        "breakage.dispersal",         ENUM, 0,      "bulking",   0, 0, 0,             "", "bulking, relaxed or raw: how the overlapping fragments of a break are let apart") \
  KEY(breakage_relax_time,       "breakage.relax_time",        REAL, 0.003,  "",          0, 1e3, 0,             "s", "decay time of sibling overlap (relaxed)") \
  KEY(breakage_bulk_force,       "breakage.bulk_force",        REAL, 0.1,    "",          0, 1, 0,             "", "(crater) most a sibling pair pushes while bulking, as a fraction of its F_lim") \
  KEY(breakage_relax_force,      "breakage.relax_force",       REAL, 0.02,    "",          0, 1, 0,             "", "(crater) most a sibling pair pushes while relaxing, as a fraction of its F_lim") \
  KEY(breakage_measure_diameter, "breakage.measure.diameter",  REAL, 0.7,    "",          1e-6, 1e4, 0,             "m", "PSD/Br measurement cylinder diameter") \
  KEY(breakage_measure_height,   "breakage.measure.height",    REAL, 0.5,    "",          1e-6, 1e4, 0,             "m", "PSD/Br measurement cylinder height") \
  KEY(breakage_fractal_dimension,"breakage.fractal_dimension", REAL, 2.5,    "",          0, 2.999, 0,             "", "fractal dimension alpha of the ultimate PSD") \
  KEY(time_safety,               "time.safety",                REAL, 0.4,    "",          1e-6, 0.8, BED(23),       "", "dt = safety * min sqrt(m/k)") \
  KEY(time_levels,               "time.levels",                INT,  0,      "",          0, 4, 0,             "", "(crater) multi-rate stepping: fragments sub-step at their own stable step, down to dt / 2^levels, while the bed keeps its step; 0: one dt for all") \
  KEY(time_duration,             "time.duration",              REAL, 0,      "",          0, 1e6, 0,             "s", "with blows 0: simulated seconds to run after settling") \
  KEY(output_every,              "output.every",               REAL, 0.005,  "",          1e-9, 1e6, 0,             "s", "simulated time between output steps (frames, snapshots)") \
  KEY(output_series_every,       "output.series_every",        REAL, 0.0005, "",          1e-9, 1e6, 0,             "s", "simulated time between time-series rows") \
  KEY(output_snapshot_every,     "output.snapshot_every",      REAL, 0.25,   "",          1e-9, 1e6, 0,             "s", "simulated time between snapshots (a multiple of output.every)") \
  KEY(output_impact_time,        "output.impact_time",         REAL, 0.25,   "",          0, 1e6, 0,             "s", "(crater) time after each release with an output step every output.every") \
  KEY(output_settle_every,       "output.settle_every",        REAL, 0.05,   "",          1e-9, 1e6, 0,             "s", "(crater) time between output steps later in a blow, while the hammer settles (a multiple of output.every)") \
  KEY(output_impact_every,       "output.impact_every",        REAL, 0,      "",          0, 1e6, 0,             "s", "(crater) slow motion of each strike: from the blow's first hammer contact until the hammer first stops, an output step (with a snapshot) every this long, on top of the regular ones; 0: none") \
  KEY(output_impact_frames,      "output.impact_frames",       INT,  0,      "",          0, 100000, 0,             "", "(crater) slow motion of each strike keyed to the hammer's deceleration: an output step (with a snapshot) each time the hammer has lost another 1/N of its speed at first contact, so the strike shows in at least N of them; 0: none") \
  KEY(output_contacts,           "output.contacts",            BOOL, 1,      "",          0, 1, 0,             "", "(crater) write snapshots/contacts_NNNNNN.vtp (the contact network: grain ids, force, overlap) beside each snapshot") \
  KEY(output_pieces,             "output.pieces",              BOOL, 0,      "",          0, 1, 0,             "", "(crater) snapshots and contacts in parallel pieces: under mpirun each rank writes its own grains (snapshot_NNNNNN_K.vtp), listed by snapshot_NNNNNN.pvtp, which ParaView opens as one, and no rank gathers the bed for a snapshot; one piece in one process") \
  KEY(output_frames,             "output.frames",              BOOL, 1,      "",          0, 1, 0,             "", "write frames/frame_NNNNNN.png") \
  KEY(output_movie,              "output.movie",               BOOL, 1,      "",          0, 1, 0,             "", "write movie.mp4") \
  KEY(output_snapshots,          "output.snapshots",           BOOL, 1,      "",          0, 1, 0,             "", "write VTK snapshots") \
  KEY(render_width,              "render.width",               INT,  1280,   "",          16, 8192, 0,             "px", "frame width (even)") \
  KEY(render_height,             "render.height",              INT,  720,    "",          16, 8192, 0,             "px", "frame height (even)") \
  KEY(render_fps,                "render.fps",                 INT,  30,     "",          1, 240, 0,             "1/s", "movie frame rate") \
  KEY(render_color,              "render.color",               ENUM, 0,      "generation", 0, 0, 0,             "", "generation, stress, criticality, speed or displacement") \
  KEY(render_show,               "render.show",                ENUM, 0,      "all",       0, 0, 0,             "", "(crater) all, or fragments: intact grains drawn faint") \
  KEY(render_chains,             "render.chains",              BOOL, 0,      "",          0, 1, 0,             "", "(crater) draw the force chains: a cylinder between the centres of every two grains in contact, width and colour by normal force, the grains faint") \
  KEY(render_cut,                "render.cut",                 BOOL, 1,      "",          0, 1, 0,             "", "cut away the near half through the hammer axis") \
  KEY(render_cut_angle,          "render.cut_angle",           REAL, 0,      "",          -360, 360, 0,             "deg", "(crater) rotation of the cut plane about the axis, from facing the camera") \
  KEY(render_camera_azimuth,     "render.camera.azimuth",      REAL, 30,     "",          -360, 360, 0,             "deg", "camera azimuth") \
  KEY(render_camera_elevation,   "render.camera.elevation",    REAL, 15,     "",          -90, 90, 0,             "deg", "camera elevation") \
  KEY(render_camera_distance,    "render.camera.distance",     REAL, 6,      "",          1e-3, 1e5, 0,             "m", "camera distance from the target")

/* Choices of the ENUM keys, in value order (the first is the default). */
#define CRATER_ENUM_breakage_dispersal "bulking", "relaxed", "raw"
#define CRATER_ENUM_particles_psd "mono", "uniform"
#define CRATER_ENUM_render_color "generation", "stress", "criticality", "speed", "displacement"
#define CRATER_ENUM_render_show "all", "fragments"

enum { PSD_MONO = 0, PSD_UNIFORM = 1 };
enum { DISPERSAL_BULKING = 0, DISPERSAL_RELAXED = 1, DISPERSAL_RAW = 2 };
enum { COLOR_GENERATION = 0, COLOR_STRESS, COLOR_CRITICALITY, COLOR_SPEED, COLOR_DISPLACEMENT };
enum { SHOW_ALL = 0, SHOW_FRAGMENTS = 1 };

#endif
