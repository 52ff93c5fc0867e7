/* Multi-rate stepping (time.levels > 0, docs/model.md §4): each grain steps at its own stable
 * step instead of the bed's smallest. The levels (crater_levels, state.h), the clock of the
 * sub-steps, and what the stages need to step a grain or a contact at its level: where a grain
 * is at a sub-step, its mean motion over a contact's interval, and the kicks.
 *
 * A step of dt is cut into 2^top sub-steps. A grain of level L steps (walls, gravity, local
 * damping, leapfrog) every 2^(top - L) of them with dt / 2^L; between its own steps it flies
 * on at its velocity, and x holds the end of that flight. A pair steps at the finer level of
 * its two grains, with that level's dt for its tangential and rolling springs; the hammer
 * every sub-step, its contacts with a grain at the grain's level.
 *
 * The hard decision is what a contact does to its coarser grain between that grain's own
 * steps. It gives the impulse at once, at the end of the sub-step (a kick), and the grain flies
 * on with its new velocity; so each contact is a plain leapfrog on both its bodies at its own
 * rate, and momentum is conserved at every sub-step. Keeping the impulse back for the coarse
 * grain's own step delays the reaction by half that step, which acts as negative damping on a
 * heavy grain resting on light ones (test_engine_multirate's stack grew from 0.6 mJ to 600 J in
 * 125 s that way). A kick inside the interval of a coarser contact changes the grain's velocity
 * there, so that contact's tangential increment (velocity times its dt) would miss part of the
 * contact point's real displacement: a bed at rest then fed its springs noise (10 J/s on
 * tiny.yaml, booked as friction). The kicks' moments (kick_moment) give those increments the
 * grain's mean motion over the interval instead. The grain's local damping acts on the mean
 * force of its own step: its forces plus the impulses it was kicked with since its last step
 * over its dt.
 *
 * Time is counted on a clock of 2^CRATER_MAX_LEVELS ticks a step, so that an interval of
 * level L is 2^(CRATER_MAX_LEVELS - L) ticks whatever the step's finest level: the kicks of the
 * last interval of one step are found by the first sub-step of the next even when the levels
 * were made again in between. */
#ifndef CRATER_ENGINE_MULTIRATE_H
#define CRATER_ENGINE_MULTIRATE_H

#include "engine/state.h"

#define CRATER_CLOCK_STEP ((int64_t)1 << CRATER_MAX_LEVELS) /* clock ticks in a step */

/* The levels, made from where the grains are now:
 *   dt = min(the single-rate step of the generation-0 grains, the finest grain's step * 2^levels),
 * so a bed without fragments steps as it does single-rate, and fragments no longer set the
 * bed's step; each grain the coarsest level whose step is within its own safety sqrt(m / k_max)
 * (k_max as crater_stable_dt takes it); the lists of the fine pairs and grains; the slow paths'
 * flags. Sets state->dt. */
void crater_levels_make(crater_state *state, const crater_model *model);
/* The step's call, after its neighbour update and at its end: the levels made again when the
 * pair list was built or updated since they were made (single-rate takes dt then), the lists
 * alone when the list changed otherwise (a load). */
void crater_levels_refresh(crater_state *state, const crater_model *model);
/* The pair list changed inside a step (crater_levels_fly_on): its lists and flags again; the
 * grains keep their levels and the step its dt. */
void crater_levels_relist(crater_state *state);
/* After a load: the levels and flags are the file's, the lists to be made. */
void crater_levels_loaded(crater_state *state);

/* The clock now: the step's start plus the sub-steps stepped. */
static inline int64_t crater_levels_clock(const crater_state *state) {
  return state->step * CRATER_CLOCK_STEP + ((int64_t)state->levels.sub << (CRATER_MAX_LEVELS - state->levels.top));
}

/* Sub-steps from now to the end of grain i's flight (0 when it steps now). */
static inline int crater_levels_ahead(const crater_state *state, int64_t i) {
  const crater_levels *lv = &state->levels;
  int stride = 1 << (lv->top - state->particles.level[i]), into = lv->sub & (stride - 1);
  return into ? stride - into : 0;
}

/* Where grain i is at this sub-step: x itself when it steps now, else x moved back along v. */
static inline const double *crater_levels_position(const crater_state *state, int64_t i, double buf[3]) {
  const double *x = &state->particles.x[3 * i];
  int ahead = crater_levels_ahead(state, i);
  if (ahead == 0) return x;
  double lag = (double)ahead * state->levels.dt[state->levels.top];
  const double *v = &state->particles.v[3 * i];
  buf[0] = x[0] - lag * v[0], buf[1] = x[1] - lag * v[1], buf[2] = x[2] - lag * v[2];
  return buf;
}

/* The velocity and spin of grain i for the tangential and rolling increments of a contact of
 * `level` evaluated now: its mean over the contact's interval that just ended, when kicks
 * changed them inside it. Returns 0 when v and w serve. */
static inline int crater_levels_mean_motion(const crater_state *state, int64_t i, int level, double v_out[3],
                                            double w_out[3]) {
  if (level >= CRATER_MAX_LEVELS) return 0; /* an interval of one tick holds no kick inside it */
  const crater_particles *p = &state->particles;
  int64_t length = CRATER_CLOCK_STEP >> level;
  if (p->kick_epoch[CRATER_MAX_LEVELS * i + level] != crater_levels_clock(state) - length + 1) return 0;
  const double *c = &p->kick_moment[6 * (CRATER_MAX_LEVELS * i + level)], *v = &p->v[3 * i], *w = &p->w[3 * i];
  for (int k = 0; k < 3; k++) v_out[k] = v[k] - c[k], w_out[k] = w[k] - c[3 + k];
  return 1;
}

/* 2^-d for a difference of levels d, 0 <= d <= CRATER_MAX_LEVELS: exact, and a load rather than
 * a division in the loops that share a contact's force among its grains. */
static inline double crater_level_share(int d) {
  static const double share[] = {1.0, 0.5, 0.25, 0.125, 0.0625, 0.03125, 0.015625, 0.0078125, 0.00390625};
  _Static_assert(sizeof share / sizeof share[0] > CRATER_MAX_LEVELS, "a share for every difference of levels");
  return share[d];
}

/* A contact of `level` evaluated now gives grain i the force f and moment t. A grain that steps
 * now takes them into its force as their share of its own step, 2^-(level - its level); a grain
 * off its step gets the impulse over the contact's dt as a kick at the end of the sub-step. */
static inline void crater_levels_receive(crater_state *state, int64_t i, const double f[3], const double t[3],
                                         int level) {
  crater_levels *lv = &state->levels;
  crater_particles *p = &state->particles;
  if (crater_is_ghost(state, i)) return; /* a split bed: its own rank gives it the contact */
  int li = p->level[i];
  if (li >= lv->due) {
    double w = crater_level_share(level - li);
    double *fi = &p->f[3 * i], *ti = &p->t[3 * i];
    fi[0] += w * f[0], fi[1] += w * f[1], fi[2] += w * f[2];
    ti[0] += w * t[0], ti[1] += w * t[1], ti[2] += w * t[2];
    return;
  }
  double dt = lv->dt[level], *q = &lv->kick[6 * i];
  q[0] += dt * f[0], q[1] += dt * f[1], q[2] += dt * f[2];
  q[3] += dt * t[0], q[4] += dt * t[1], q[5] += dt * t[2];
  if (!lv->kick_on[i]) lv->kick_on[i] = 1, lv->kicked[lv->kicked_count++] = i;
}

/* The sub-step's kicks, once every contact of it was evaluated (so that none saw another's):
 * velocity, the end of the flight, the impulse for the damping and the moments for the mean
 * motion; max_drift2 grows with the moved ends (this rank's, on a split bed). */
void crater_levels_apply_kicks(crater_state *state);

/* A sub-step's serial sum of three energy terms over a fine list on a split bed: this rank's
 * rows (the list's level, then the three terms), in its list's order, finest level first; the
 * sums every rank gets are those of the one-process loop over the whole list, which takes each
 * level's items rank after rank. Collective. */
void crater_levels_list_sums(const crater_state *state, const double *rows, int64_t count, double sums[3]);
/* Room for `count` such rows (kept from sub-step to sub-step). */
double *crater_levels_sum_rows(crater_levels *lv, int64_t count);

/* A pair-list update inside a step needs every grain where it is now: bring_to_now moves each
 * x from the end of its flight back to this sub-step, fly_on forward again after the update
 * (and sets max_drift2 from the ends of the flights). */
void crater_levels_bring_to_now(crater_state *state);
void crater_levels_fly_on(crater_state *state);

#endif
