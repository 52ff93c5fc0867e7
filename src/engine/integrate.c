/* Per-particle stages: wall contacts, gravity, local damping, and the leapfrog update (docs/model.md §3):
 *   v(n+1/2) = v(n-1/2) + dt (F(n) + F_damp) / m,   x(n+1) = x(n) + dt v(n+1/2),
 * where F_damp,i = -alpha |F_i| sign(v_i(n-1/2)) for each degree of freedom (PFC's local
 * damping), the same for moments with omega.
 *
 * Energies use leapfrog's own measures, which close the balance exactly for linear springs:
 * kinetic energy at step n is 1/2 m v(n-1/2).v(n+1/2), and a force F(n) does work
 * F(n).(v(n-1/2) + v(n+1/2))/2 dt over the step around n. */
#include "engine/integrate.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

#include <omp.h>

#include "engine/contact.h"
#include "engine/forces.h"
#include "engine/multirate.h"
#include "engine/simd.h"
#include "engine/threads.h"
#include "engine/walls.h"

/* Contact with a static wall: n from the particle to the wall, overlap > 0; roll is the
 * rolling moment's history, NULL without rolling resistance. */
__attribute__((always_inline)) static inline void wall_contact(const crater_contact_law *law, const double n[3], double overlap,
                                double r, const double v[3], const double w[3], double dt,
                                double *shear, double *roll, double *dmax, double f[3], double t[3],
                                crater_contact_energy *e) {
  double rn[3] = {r * n[0], r * n[1], r * n[2]}, spin[3];
  crater_cross(w, rn, spin);
  double vrel[3] = {-v[0] - spin[0], -v[1] - spin[1], -v[2] - spin[2]};
  double force[3], moment[3], rolling[3] = {0, 0, 0};
  if (roll) {
    double wrel[3] = {-w[0], -w[1], -w[2]};
    crater_contact_force_rolling(law, n, overlap, vrel, wrel, r, dt, shear, roll, dmax, force, rolling, e);
  } else {
    crater_contact_force(law, n, overlap, vrel, dt, shear, dmax, force, e);
  }
  crater_cross(n, force, moment);
  f[0] += force[0], f[1] += force[1], f[2] += force[2];
  t[0] += r * moment[0], t[1] += r * moment[1], t[2] += r * moment[2];
  if (roll) t[0] += rolling[0], t[1] += rolling[1], t[2] += rolling[2];
}

/* What one grain's step adds to its block's sums. */
typedef struct grain_sums {
  crater_contact_energy e;
  double kinetic, potential, damping;
} grain_sums;

/* The region no grain leaves in a sound run (crater_guard_check reports the first that does):
 * through the wall or the platen by more than a diameter of the largest grain, or a thousand
 * container sizes up; NaN positions fail the same test. */
typedef struct region {
  double out_rho2, out_low, out_far;
} region;

/* The tests for wall work, grain_walls' and walls_due's: a grain of radius r at x, rho2 from the
 * axis, touches the platen, touches the cylinder wall of radius R (rho > R - r without the
 * root), is inside the region. */
static inline int touches_platen(const double x[3], double r) { return x[2] < r; }
static inline int touches_cylinder(double R, double r, double rho2) { return (rho2 > (R - r) * (R - r)) & (rho2 > 0.0); }
static inline int region_holds(const region *in, const double x[3], double rho2) {
  const double far = in->out_far; /* (& not &&: every value read, which keeps walls_due's loop in vector registers) */
  return (rho2 <= in->out_rho2) & (x[2] >= in->out_low) & (x[2] <= far) & (fabs(x[0]) <= far) & (fabs(x[1]) <= far);
}

/* One grain's wall contacts over its step dt, and whether it is inside. multirate (the grain
 * steps at a finer level, or was kicked): the contacts' increments from its mean motion over
 * its step. inside (not NULL): *outside becomes i if the grain is out of it and no grain was
 * before. cylinder_e (not NULL): the cylinder wall's energy terms go there instead of e,
 * apart from the platen's. */
__attribute__((always_inline)) static inline void grain_walls(crater_state *state, const crater_model *model,
                                                              int64_t i, double dt, int multirate,
                                                              crater_contact_energy *e, const region *inside,
                                                              double *outside, crater_contact_energy *cylinder_e) {
  crater_particles *p = &state->particles;
  const double R = model->container_radius;
  const int platen = model->walls & CRATER_WALL_PLATEN, cylinder = model->walls & CRATER_WALL_CYLINDER;
  const int rolling = model->wall_law.roll_friction > 0.0;
  /* f and t are added to where they are: copies of the three in and out went through the
   * stack, and a 16-byte load of three 8-byte stores missed store forwarding (a tenth
   * of this loop's time) */
  double *x = &p->x[3 * i], *f = &p->f[3 * i], *t = &p->t[3 * i];
  const double *vw = &p->v[3 * i], *ww = &p->w[3 * i];
  double mean_motion[6];
  if (multirate && crater_levels_mean_motion(state, i, p->level[i], mean_motion, mean_motion + 3))
    vw = mean_motion, ww = mean_motion + 3;
  double r = p->radius[i];
  if (platen && touches_platen(x, r)) {
    static const double down[3] = {0.0, 0.0, -1.0};
    wall_contact(&model->wall_law, down, crater_platen_overlap(x, r), r, vw, ww, dt, &p->platen_shear[3 * i],
                 rolling ? &p->platen_roll[3 * i] : NULL, &p->platen_dmax[i], f, t, e);
  } else if (p->platen_dmax[i] != 0.0) {
    p->platen_dmax[i] = 0.0;
    memset(&p->platen_shear[3 * i], 0, 3 * sizeof(double));
    if (p->platen_roll) memset(&p->platen_roll[3 * i], 0, 3 * sizeof(double));
  }
  double rho2 = crater_axis_distance2(x);
  if (inside && !region_holds(inside, x, rho2) && *outside < 0.0) *outside = (double)i;
  if (cylinder && touches_cylinder(R, r, rho2)) {
    double rho = sqrt(rho2), out[3];
    crater_cylinder_normal(x, rho, out);
    wall_contact(&model->wall_law, out, crater_cylinder_overlap(R, rho, r), r, vw, ww, dt, &p->cylinder_shear[3 * i],
                 rolling ? &p->cylinder_roll[3 * i] : NULL, &p->cylinder_dmax[i], f, t, cylinder_e ? cylinder_e : e);
  } else if (p->cylinder_dmax[i] != 0.0) {
    p->cylinder_dmax[i] = 0.0;
    memset(&p->cylinder_shear[3 * i], 0, 3 * sizeof(double));
    if (p->cylinder_roll) memset(&p->cylinder_roll[3 * i], 0, 3 * sizeof(double));
  }
}

/* One degree of freedom's damped leapfrog: velocity u under force q (mean force mean) and inverse
 * inertia inv over dt; *work and *ke get its terms. */
__attribute__((always_inline)) static inline double axis_step(double *u, double q, double mean, double inv, double inertia,
                                                              double dt, double alpha, double *work, double *ke) {
  double qd = crater_local_damping_of(q, mean, *u, alpha);
  double u_old = *u, u_new = u_old + dt * qd * inv;
  *work += (qd - q) * 0.5 * (u_old + u_new);
  *ke += u_old * u_new * inertia;
  return *u = u_new;
}

/* Grain i's motion over its step dt, its walls' forces added: gravity, local damping, leapfrog.
 * The damping acts on the mean force of its step: its force, plus (extra not NULL, multi-rate)
 * the kicks' impulse since its last step over dt: extra[0], extra[step], ... extra[5 step],
 * force then torque; x then holds the end of
 * its flight. terms gets its kinetic energy's twice (ke), the damping's power over dt (work)
 * and m g.x before the move (gravity). Returns the squared drift from x_build of the new x.
 * Written for a loop over grains to make in vector registers: no branch, and the three axes
 * written out (a loop over them inside keeps the loop over grains scalar). */
__attribute__((always_inline)) static inline double grain_motion(crater_particles *p, int64_t i, double dt,
                                                                 const double g[3], double alpha, const double *extra,
                                                                 int64_t step, double terms[3]) {
  double *x = &p->x[3 * i], *v = &p->v[3 * i], *w = &p->w[3 * i], *f = &p->f[3 * i], *t = &p->t[3 * i];
  double m = p->mass[i], r = p->radius[i];
  double f0 = f[0] + m * g[0], f1 = f[1] + m * g[1], f2 = f[2] + m * g[2];
  f[0] = f0, f[1] = f1, f[2] = f2;
  double t0 = t[0], t1 = t[1], t2 = t[2];
  double inv_m = p->inv_mass[i], inv_i = p->inv_inertia[i];
  double inertia = 0.4 * m * r * r;
  double ke = 0.0, work = 0.0;
  /* (the order of the terms: each axis's translation, then its rotation) */
  double v0 = axis_step(&v[0], f0, extra ? f0 + extra[0] : f0, inv_m, m, dt, alpha, &work, &ke);
  axis_step(&w[0], t0, extra ? t0 + extra[3 * step] : t0, inv_i, inertia, dt, alpha, &work, &ke);
  double v1 = axis_step(&v[1], f1, extra ? f1 + extra[step] : f1, inv_m, m, dt, alpha, &work, &ke);
  axis_step(&w[1], t1, extra ? t1 + extra[4 * step] : t1, inv_i, inertia, dt, alpha, &work, &ke);
  double v2 = axis_step(&v[2], f2, extra ? f2 + extra[2 * step] : f2, inv_m, m, dt, alpha, &work, &ke);
  axis_step(&w[2], t2, extra ? t2 + extra[5 * step] : t2, inv_i, inertia, dt, alpha, &work, &ke);
  double x0 = x[0], x1 = x[1], x2 = x[2];
  terms[0] = ke, terms[1] = work, terms[2] = m * (g[0] * x0 + g[1] * x1 + g[2] * x2);
  x0 += dt * v0, x1 += dt * v1, x2 += dt * v2;
  x[0] = x0, x[1] = x1, x[2] = x2;
  const double *xb = &p->x_build[3 * i];
  double d0 = x0 - xb[0], d1 = x1 - xb[1], d2 = x2 - xb[2];
  return d0 * d0 + d1 * d1 + d2 * d2; /* crater_drift2 */
}

/* The kicks' impulse of multi-rate grain i over its step dt, for grain_motion's extra (extra[c
 * step]); the impulse starts again from zero. */
static inline void grain_impulse(crater_particles *p, int64_t i, double dt, double *extra, int64_t step) {
  double *impulse = &p->impulse[6 * i], inv_dt = 1.0 / dt;
  for (int c = 0; c < 6; c++) extra[c * step] = impulse[c] * inv_dt;
  memset(impulse, 0, 6 * sizeof(double));
}

/* The motion of grains begin .. begin + count - 1 (count <= CRATER_SUB_BLOCK), in one loop:
 * multi-rate (dts not NULL) at their dts[j], their extra by column (extra[c CRATER_SUB_BLOCK +
 * j]); single-rate at dt. terms[j]: grain_motion's terms, then the squared drift. */
CRATER_SIMD_CLONES __attribute__((noinline)) static void motion_run(crater_particles *p, int64_t begin, int count,
                                                                    const double *dts, double dt, const double g[3],
                                                                    double alpha, const double *extra,
                                                                    double (*terms)[4]) {
  if (dts) {
#pragma omp simd
    for (int j = 0; j < count; j++)
      terms[j][3] = grain_motion(p, begin + j, dts[j], g, alpha, &extra[j], CRATER_SUB_BLOCK, terms[j]);
  } else {
#pragma omp simd
    for (int j = 0; j < count; j++) terms[j][3] = grain_motion(p, begin + j, dt, g, alpha, NULL, 0, terms[j]);
  }
}

/* A multi-rate grain's whole step of dt at a later sub-step, walls and motion (grain_walls,
 * grain_motion), its dissipated terms added to acc (the stored ones are measured at sub-step
 * 0). Returns the squared drift. */
static inline double grain_substep(crater_state *state, const crater_model *model, int64_t i, double dt,
                                   grain_sums *acc, crater_contact_energy *cylinder_e) {
  crater_particles *p = &state->particles;
  grain_walls(state, model, i, dt, 1, &acc->e, NULL, NULL, cylinder_e);
  double extra[6], terms[3];
  grain_impulse(p, i, dt, extra, 1);
  double d2 = grain_motion(p, i, dt, model->gravity_vector, model->damping, extra, 1, terms);
  acc->damping -= terms[1] * dt;
  return d2;
}

enum { BLOCK_TERMS = 8 }; /* a block's sums: elastic, hysteresis, friction, kinetic, potential, damping, drift, outside */

/* The grains of begin .. begin + count - 1 (count <= CRATER_SUB_BLOCK) that grain_walls has
 * work for, as bits of due: touching the platen or the cylinder, holding a history of either
 * to end, or (inside not NULL) outside the region. The rest, most of a bed, skip it: its tests,
 * grain by grain, were half of integration's time once the motion was vectorised, the
 * branches on them mispredicted where wall grains and inner grains alternate. */
CRATER_SIMD_CLONES __attribute__((noinline)) static void walls_due(const crater_particles *p,
                                                                   const crater_model *model, int64_t begin,
                                                                   int count, const region *inside,
                                                                   uint64_t due[CRATER_SUB_BLOCK / 64]) {
  const double R = model->container_radius;
  const int platen = (model->walls & CRATER_WALL_PLATEN) != 0, cylinder = (model->walls & CRATER_WALL_CYLINDER) != 0;
  const region everywhere = {INFINITY, -INFINITY, INFINITY}, *in = inside ? inside : &everywhere;
  const double *xs = p->x, *radius = p->radius, *platen_dmax = p->platen_dmax, *cylinder_dmax = p->cylinder_dmax;
  double flag[CRATER_SUB_BLOCK];
#pragma omp simd
  for (int j = 0; j < count; j++) {
    const int64_t i = begin + j;
    const double *x = &xs[3 * i];
    const double r = radius[i], rho2 = crater_axis_distance2(x);
    const double out = region_holds(in, x, rho2) ? 0.0 : 1.0; /* (NaN positions too) */
    const double on_platen = platen & touches_platen(x, r) ? 1.0 : 0.0;
    const double on_cylinder = cylinder & touches_cylinder(R, r, rho2) ? 1.0 : 0.0;
    const double held = (platen_dmax[i] != 0.0 ? 1.0 : 0.0) + (cylinder_dmax[i] != 0.0 ? 1.0 : 0.0);
    flag[j] = on_platen + on_cylinder + held + (inside ? out : 0.0);
  }
  for (int w = 0; w < CRATER_SUB_BLOCK / 64; w++) due[w] = 0;
  for (int j = 0; j < count; j++) due[j >> 6] |= (uint64_t)(flag[j] != 0.0) << (j & 63);
}

/* Sub-block sb of the own grains (one-process index sb * CRATER_SUB_BLOCK ...), its sums into s:
 * the walls grain after grain (few grains touch one), the motion of all of them in one loop
 * over grains that the compiler makes in vector registers, then the terms added in grain order. */
__attribute__((always_inline)) static inline void integrate_sub_block(crater_state *state, const crater_model *model,
                                                                      const int multirate, int64_t sb,
                                                                      const region *inside, double *s) {
  crater_particles *p = &state->particles;
  const crater_levels *lv = &state->levels;
  const double dt = state->dt, alpha = model->damping, *g = model->gravity_vector;
  const int64_t SB = CRATER_SUB_BLOCK, lo = crater_own_lo(state), hi = crater_own_hi(state);
  const int64_t shift = crater_block_shift(state);
  grain_sums acc = {{0, 0, 0}, 0.0, 0.0, 0.0};
  double drift2 = 0.0, outside = -1.0;
  int64_t begin = sb * SB - shift > lo ? sb * SB - shift : lo, end = (sb + 1) * SB - shift < hi ? (sb + 1) * SB - shift : hi;
  const int count = end > begin ? (int)(end - begin) : 0;
  /* A sub-block without a grain of a finer level or kicked (most of a bed: the fragments sit
   * together, sorted by cell) steps single-rate: dt and a zero extra are what a coarse grain
   * gets multi-rate, and the mean force plus zero has the force's size (the same damping). */
  unsigned char fine_any = 0;
  if (multirate)
    for (int j = 0; j < count; j++) fine_any |= p->level[begin + j] | p->kickable[begin + j];
  const int mr = multirate && fine_any;
  /* each grain's dt, its mean force's extra (zero but for a multi-rate grain), its terms */
  double dts[CRATER_SUB_BLOCK], extra[6][CRATER_SUB_BLOCK], terms[CRATER_SUB_BLOCK][4]; /* (extra by column) */
  if (mr)
    for (int j = 0; j < count; j++) {
      const int64_t i = begin + j;
      const int fine = p->level[i] | p->kickable[i];
      dts[j] = fine ? lv->dt[p->level[i]] : dt;
      if (fine) grain_impulse(p, i, dts[j], &extra[0][j], CRATER_SUB_BLOCK);
      else /* (f + 0 has f's size: the same damping) */
        for (int c = 0; c < 6; c++) extra[c][j] = 0.0;
    }
  uint64_t due[CRATER_SUB_BLOCK / 64];
  walls_due(p, model, begin, count, inside, due);
  for (int w = 0; w < CRATER_SUB_BLOCK / 64; w++)
    for (uint64_t bits = due[w]; bits; bits &= bits - 1) {
      const int j = 64 * w + __builtin_ctzll(bits);
      const int64_t i = begin + j;
      const int fine = mr && (p->level[i] | p->kickable[i]);
      grain_walls(state, model, i, mr ? dts[j] : dt, fine, &acc.e, inside, &outside, NULL);
    }
  motion_run(p, begin, count, mr ? dts : NULL, dt, g, alpha, mr ? &extra[0][0] : NULL, terms);
  for (int j = 0; j < count; j++) {
    acc.kinetic += 0.5 * terms[j][0];
    acc.damping -= terms[j][1] * (mr ? dts[j] : dt);
    acc.potential -= terms[j][2];
    if (terms[j][3] > drift2) drift2 = terms[j][3];
  }
  s[0] = acc.e.elastic, s[1] = acc.e.hysteresis, s[2] = acc.e.friction;
  s[3] = acc.kinetic, s[4] = acc.potential, s[5] = acc.damping, s[6] = drift2, s[7] = outside;
}

/* The integration plan for the step's force plan: its cuts, balanced by time on a whole bed. */
static crater_integrate_plan *integrate_plan_of(crater_state *state, const crater_force_plan *pl) {
  crater_integrate_plan *ip = &state->integrate_plan;
  const int ranges = pl->threads;
  const int64_t n = state->particles.count;
  if (ranges > ip->capacity) {
    ip->capacity = ranges;
    ip->cut = crater_realloc(ip->cut, (size_t)(ranges + 1) * sizeof(int64_t));
    ip->old_cut = crater_realloc(ip->old_cut, (size_t)(ranges + 1) * sizeof(int64_t));
    ip->seconds = crater_realloc(ip->seconds, (size_t)ranges * sizeof(double));
    ip->ranges = 0;
  }
  /* a split bed takes its ranges' cuts as they are (made again with each force plan) */
  if (state->domain.ops || ip->ranges != ranges || ip->particles != n) {
    memcpy(ip->cut, pl->cut, (size_t)(ranges + 1) * sizeof(int64_t));
    ip->ranges = ranges, ip->particles = n;
    memset(ip->seconds, 0, (size_t)ranges * sizeof(double));
    ip->steps = 0;
  } else if (ip->steps >= CRATER_BALANCE_STEPS) {
    crater_cuts_balance(ip->cut, ip->old_cut, ip->seconds, ranges, n, CRATER_SUB_BLOCK);
    memset(ip->seconds, 0, (size_t)ranges * sizeof(double));
    ip->steps = 0;
  }
  return ip;
}

/* Every grain, in fixed sub-blocks. multirate (a constant of each instance): the grains of a
 * finer level, or kicked, step at their level (sub-step 0 of a multi-rate step); the
 * single-rate instance is the plain loop. */
__attribute__((always_inline)) static inline void integrate_all(crater_state *state, const crater_model *model,
                                                                const int multirate) {
  const double R = model->container_radius;
  const int platen = model->walls & CRATER_WALL_PLATEN, cylinder = model->walls & CRATER_WALL_CYLINDER;
  /* the own grains (all of them unless the bed is split) in blocks of the one-process index,
   * each of PER sub-blocks */
  const int64_t B = CRATER_PARTICLE_BLOCK, SB = CRATER_SUB_BLOCK, PER = B / SB;
  const int64_t lo = crater_own_lo(state), hi = crater_own_hi(state), shift = crater_block_shift(state);
  const int64_t first = (lo + shift) / B, blocks = (hi + shift + B - 1) / B;
  const int64_t sub_first = first * PER, sub_end = blocks * PER;
  enum { TERMS = BLOCK_TERMS };
  const double out_margin = 2.0 * state->max_radius;
  region inside;
  inside.out_rho2 = cylinder ? (R + out_margin) * (R + out_margin) : INFINITY;
  inside.out_low = platen ? -out_margin : -INFINITY;
  inside.out_far = 1000.0 * (R + model->container_height + out_margin);
  /* the blocks' rows (all blocks up to the last own one), then the own sub-blocks' */
  crater_block_sums_reserve(state, (blocks > 0 ? blocks : 1) + (sub_end - sub_first), TERMS);
  double *sums = state->block_sums, *sub = sums + TERMS * (blocks > 0 ? blocks : 1); /* sub-block sub_first first */

  /* Each range's thread takes its sub-blocks (crater_integrate_plan): they start where the
   * force stage's ranges are, so that a grain's force, written there, and its motion, read
   * there next step, stay in that core's cache. Handed out as threads got free, half the
   * grains went to the other core, and two threads integrated the paper's blow only 1.2 times
   * as fast as one, against 1.8 for its pairs. Without a plan made for these pairs (a stage
   * that integrates without the pair stage) they are handed out so. Each sub-block's sums
   * have their own slot, so the results do not depend on which thread took it. */
  const crater_force_plan *pl = crater_force_plan_of_step(state);
  crater_integrate_plan *ip = pl ? integrate_plan_of(state, pl) : NULL;
  const int workers = crater_threads_for(hi - lo);
#pragma omp parallel num_threads(workers) if (workers > 1)
  {
    const int id = omp_get_thread_num(), nt = omp_get_num_threads();
    if (ip) {
      int t = 0, timed = -1; /* timed: the range whose run of sub-blocks is on the clock */
      double start = 0.0;
      for (int64_t sb = sub_first; sb < sub_end; sb++) {
        const int64_t at = sb * SB - shift > lo ? sb * SB - shift : lo; /* the sub-block's first grain */
        while (t < ip->ranges - 1 && at >= ip->cut[t + 1]) t++;
        if (t % nt != id) continue;
        if (t != timed) {
          double now = omp_get_wtime();
          if (timed >= 0) ip->seconds[timed] += now - start;
          timed = t, start = now;
        }
        integrate_sub_block(state, model, multirate, sb, &inside, &sub[TERMS * (sb - sub_first)]);
      }
      if (timed >= 0) ip->seconds[timed] += omp_get_wtime() - start;
    } else {
#pragma omp for schedule(dynamic, 8)
      for (int64_t sb = sub_first; sb < sub_end; sb++)
        integrate_sub_block(state, model, multirate, sb, &inside, &sub[TERMS * (sb - sub_first)]);
    }
  }
  if (ip) ip->steps++;
  /* each block's row from its sub-blocks in order: the sums added, the largest drift, the
   * first grain out */
  for (int64_t blk = first; blk < blocks; blk++) {
    double *row = &sums[TERMS * blk];
    const double *s = &sub[TERMS * (blk * PER - sub_first)];
    memcpy(row, s, TERMS * sizeof(double));
    for (int64_t m = 1; m < PER; m++) {
      s += TERMS;
      for (int k = 0; k < 6; k++) row[k] += s[k];
      if (s[6] > row[6]) row[6] = s[6];
      if (row[7] < 0.0) row[7] = s[7];
    }
  }

  double total[TERMS] = {0};
  double drift2 = 0.0;
  const crater_domain *d = &state->domain;
  state->outside = -1; /* the first grain out here, named in the guard's message */
  for (int64_t blk = first; blk < blocks && state->outside < 0; blk++)
    if (sums[TERMS * blk + 7] >= 0.0) state->outside = (int64_t)sums[TERMS * blk + 7];
  if (d->ops) { /* every rank's blocks in block order; the largest drift; a grain out anywhere */
    d->ops->block_totals(d, sums + TERMS * first, blocks - first, TERMS, 6, total);
    drift2 = total[6];
    if (state->outside < 0 && total[7] >= 0.0) state->outside = CRATER_OUTSIDE_ELSEWHERE;
  } else {
    for (int64_t blk = first; blk < blocks; blk++) {
      for (int k = 0; k < 6; k++) total[k] += sums[TERMS * blk + k];
      if (sums[TERMS * blk + 6] > drift2) drift2 = sums[TERMS * blk + 6];
    }
  }
  state->max_drift2 = drift2;
  state->step_energy[TERM_ELASTIC] += total[0];
  state->step_energy[TERM_HYSTERESIS] += total[1];
  state->step_energy[TERM_FRICTION] += total[2];
  state->step_energy[TERM_KINETIC] = total[3];
  state->step_energy[TERM_POTENTIAL] = total[4];
  state->step_energy[TERM_DAMPING] = total[5];
}

void crater_integrate(crater_state *state, const crater_model *model) {
  if (state->levels.active) integrate_all(state, model, 1);
  else integrate_all(state, model, 0);
}

void crater_integrate_substep(crater_state *state, const crater_model *model) {
  const crater_levels *lv = &state->levels;
  const int64_t due = lv->grains_from[lv->due];
  grain_sums acc = {{0, 0, 0}, 0.0, 0.0, 0.0};
  double drift2 = state->max_drift2;
  /* Each grain's terms apart, the platen's (and the damping) and the cylinder's: one process
   * adds them to the sums in that order, grain after grain; a split bed gives them as two rows
   * a grain, summed in the one-process order over the ranks. Each wall adds at most one term,
   * and a term added to +0 is itself, so the sums are the ones made in place. */
  const crater_domain *d = &state->domain;
  const int split = d->ops != NULL; /* (rows may be NULL on a rank with no grain due) */
  double *rows = split ? crater_levels_sum_rows(&state->levels, 2 * due) : NULL;
  for (int64_t m = 0; m < due; m++) {
    int64_t i = lv->grains[m];
    grain_sums own = {{0, 0, 0}, 0.0, 0.0, 0.0};
    crater_contact_energy cylinder = {0, 0, 0};
    double d2 = grain_substep(state, model, i, lv->dt[state->particles.level[i]], &own, &cylinder);
    if (d2 > drift2) drift2 = d2;
    if (!split) {
      acc.e.hysteresis += own.e.hysteresis, acc.e.friction += own.e.friction;
      acc.e.hysteresis += cylinder.hysteresis, acc.e.friction += cylinder.friction;
      acc.damping += own.damping;
      continue;
    }
    double *row = &rows[8 * m], level = (double)state->particles.level[i];
    row[0] = level, row[1] = own.e.hysteresis, row[2] = own.e.friction, row[3] = own.damping;
    row[4] = level, row[5] = cylinder.hysteresis, row[6] = cylinder.friction, row[7] = 0.0;
  }
  if (split) {
    double sums[3];
    crater_levels_list_sums(state, rows, 2 * due, sums);
    acc.e.hysteresis = sums[0], acc.e.friction = sums[1], acc.damping = sums[2];
    drift2 = d->ops->max(d, drift2);
  }
  state->max_drift2 = drift2;
  state->step_energy[TERM_HYSTERESIS] += acc.e.hysteresis;
  state->step_energy[TERM_FRICTION] += acc.e.friction;
  state->step_energy[TERM_DAMPING] += acc.damping;
}
