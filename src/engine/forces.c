/* Pair forces. The pair list is cut into fixed blocks of CRATER_PAIR_BLOCK pairs; each block
 * is computed by one thread in pair order and keeps its own energy partial sums.
 *
 * With one thread the forces are added straight into the particles (in pair order). With
 * several, each pair's force is stored and crater_integrate gathers every particle's pairs
 * in pair order: the same additions in the same order, so the results are bit-identical. */
#include <math.h>
#include <string.h>

#include "engine/contact.h"
#include "engine/engine.h"
#include "engine/internal.h"

/* Force on a from b for pair k; returns 1 when in contact. */
__attribute__((always_inline)) static inline int pair_contact(const crater_particles *p, const crater_contact_law *law, double dt,
                               int64_t ia, int64_t ib, double *shear, double *dmax, double offset,
                               double offset_drop, double force[3], double moment[3],
                               crater_contact_energy *e, double *injected) {
  const double *xa = &p->x[3 * ia], *xb = &p->x[3 * ib];
  double d[3] = {xb[0] - xa[0], xb[1] - xa[1], xb[2] - xa[2]};
  double dist2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
  double ra = p->radius[ia], rb = p->radius[ib];
  double reach = ra + rb;
  if (dist2 >= reach * reach) {
    if (*dmax != 0.0) { /* the pair separated: its history ends */
      *dmax = 0.0;
      shear[0] = shear[1] = shear[2] = 0.0;
    }
    return 0;
  }
  double dist = sqrt(dist2);
  double inv = 1.0 / dist;
  double n[3] = {d[0] * inv, d[1] * inv, d[2] * inv};
  /* relaxing siblings push on each other only past their shrinking reference overlap */
  double overlap = reach - dist - offset;
  if (overlap <= 0.0) {
    *dmax = 0.0;
    shear[0] = shear[1] = shear[2] = 0.0;
    return 0;
  }
  /* contact-point velocity of b relative to a: v_b + w_b x (-r_b n) - v_a - w_a x (r_a n) */
  const double *va = &p->v[3 * ia], *vb = &p->v[3 * ib], *wa = &p->w[3 * ia], *wb = &p->w[3 * ib];
  double wsum[3] = {ra * wa[0] + rb * wb[0], ra * wa[1] + rb * wb[1], ra * wa[2] + rb * wb[2]};
  double spin[3];
  crater_cross(wsum, n, spin);
  double vrel[3] = {vb[0] - va[0] - spin[0], vb[1] - va[1] - spin[1], vb[2] - va[2] - spin[2]};
  double fn = crater_contact_force(law, n, overlap, vrel, dt, shear, dmax, force, e);
  /* the reference shrank by offset_drop at fixed positions: work put into the spring */
  *injected += fn * offset_drop;
  crater_cross(n, force, moment);
  return 1;
}

void crater_pair_forces(crater_state *state, const crater_model *model) {
  crater_particles *p = &state->particles;
  crater_pairs *pr = &state->pairs;
  const crater_contact_law *law = &model->particle_law;
  const double dt = state->dt;
  const int64_t npairs = pr->count;
  const int64_t blocks = (npairs + CRATER_PAIR_BLOCK - 1) / CRATER_PAIR_BLOCK;
  enum { TERMS = 4 };
  crater_block_sums_reserve(state, blocks > 0 ? blocks : 1, TERMS);
  /* only relaxing siblings have a reference overlap; without any, the loop skips the reads */
  const double *offsets = pr->relaxing ? pr->offset : NULL, *drops = pr->offset_drop;
  double *sums = state->block_sums;
  const int threads = crater_threads_for(p->count);

  if (threads == 1) {
    memset(p->f, 0, (size_t)p->count * 3 * sizeof(double));
    memset(p->t, 0, (size_t)p->count * 3 * sizeof(double));
    for (int64_t blk = 0; blk < blocks; blk++) {
      crater_contact_energy e = {0, 0, 0};
      double injected = 0.0;
      int64_t end = (blk + 1) * CRATER_PAIR_BLOCK < npairs ? (blk + 1) * CRATER_PAIR_BLOCK : npairs;
      for (int64_t k = blk * CRATER_PAIR_BLOCK; k < end; k++) {
        int64_t ia = pr->a[k], ib = pr->b[k];
        double force[3], moment[3];
        double off = offsets ? offsets[k] : 0.0, drop = offsets ? drops[k] : 0.0;
        if (!pair_contact(p, law, dt, ia, ib, &pr->shear[3 * k], &pr->dmax[k], off, drop, force, moment, &e, &injected))
          continue;
        double ra = p->radius[ia], rb = p->radius[ib];
        double *fa = &p->f[3 * ia], *fb = &p->f[3 * ib], *ta = &p->t[3 * ia], *tb = &p->t[3 * ib];
        fa[0] += force[0], fa[1] += force[1], fa[2] += force[2];
        fb[0] -= force[0], fb[1] -= force[1], fb[2] -= force[2];
        ta[0] += ra * moment[0], ta[1] += ra * moment[1], ta[2] += ra * moment[2];
        tb[0] += rb * moment[0], tb[1] += rb * moment[1], tb[2] += rb * moment[2];
      }
      double *sb = &sums[TERMS * blk];
      sb[0] = e.elastic, sb[1] = e.hysteresis, sb[2] = e.friction, sb[3] = injected;
    }
  } else {
#pragma omp parallel for schedule(static) num_threads(threads)
    for (int64_t blk = 0; blk < blocks; blk++) {
      crater_contact_energy e = {0, 0, 0};
      double injected = 0.0;
      int64_t end = (blk + 1) * CRATER_PAIR_BLOCK < npairs ? (blk + 1) * CRATER_PAIR_BLOCK : npairs;
      for (int64_t k = blk * CRATER_PAIR_BLOCK; k < end; k++) {
        double *force = &pr->force[3 * k], *moment = &pr->moment[3 * k];
        double off = offsets ? offsets[k] : 0.0, drop = offsets ? drops[k] : 0.0;
        if (!pair_contact(p, law, dt, pr->a[k], pr->b[k], &pr->shear[3 * k], &pr->dmax[k], off, drop, force, moment,
                          &e, &injected))
          force[0] = force[1] = force[2] = moment[0] = moment[1] = moment[2] = 0.0;
      }
      double *sb = &sums[TERMS * blk];
      sb[0] = e.elastic, sb[1] = e.hysteresis, sb[2] = e.friction, sb[3] = injected;
    }
  }
  double elastic = 0.0, hysteresis = 0.0, friction = 0.0, injected = 0.0;
  for (int64_t blk = 0; blk < blocks; blk++) {
    elastic += sums[TERMS * blk + 0];
    hysteresis += sums[TERMS * blk + 1];
    friction += sums[TERMS * blk + 2];
    injected += sums[TERMS * blk + 3];
  }
  state->step_energy[TERM_ELASTIC] = elastic;
  state->step_energy[TERM_HYSTERESIS] = hysteresis;
  state->step_energy[TERM_FRICTION] = friction;
  state->step_energy[TERM_INJECTED] = injected;
}
