/* The dynamic state: everything a step changes, grouped by the stage that writes it, each
 * array with its shape (as MuJoCo's mjdata.h). Hot data (what every step reads and writes)
 * is kept apart from cold (lineage, outputs) and from the stages' scratch.
 *
 * Per-particle and per-pair arrays are each listed once, in a field table
 * (crater_particle_fields, crater_pair_fields): growing, removing, moving, reordering,
 * freeing, saving and loading walk the table, so a new field is added in one place. */
#ifndef CRATER_ENGINE_STATE_H
#define CRATER_ENGINE_STATE_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "engine/model.h"

/* ---------------------------------------------------------------- field tables */

/* What a pair field is to the pair list (particle fields are all CRATER_FIELD_PLAIN). */
typedef enum crater_field_kind {
  CRATER_FIELD_PLAIN,   /* a particle's */
  CRATER_FIELD_SPARSE,  /* a particle's, zero for nearly every grain: a state file holds only its
                         * non-zero elements, and only a file that has some (statefile.c) */
  CRATER_FIELD_PAIR,    /* which two grains (a, b): set by whoever makes the pair */
  CRATER_FIELD_HISTORY, /* contact history: follows the pair of grains (by id) across a build */
  CRATER_FIELD_STEP     /* this step's only: zero after a build */
} crater_field_kind;

/* Arrays only some models need, held once a model that needs them steps the state (or loads
 * it), NULL otherwise and saved as zeros: a field's held_with, a table's held. */
enum {
  CRATER_HOLD_ROLLING = 1, /* rolling resistance: the rolling moments' history */
  CRATER_HOLD_LEVELS = 2   /* multi-rate stepping: the levels and the kicks */
};

/* One array of a table: where its pointer sits in the owning struct, and the bytes one
 * element takes in it. */
typedef struct crater_field {
  const char *name;
  size_t offset;          /* of the array's pointer in crater_particles or crater_pairs */
  size_t element_size;
  unsigned since;         /* the first state-file version that holds it; 0: never saved */
  crater_field_kind kind;
  unsigned held_with;     /* 0: always held; else the CRATER_HOLD_ bit of the models that need it
                           * (crater_state_hold) */
} crater_field;

/* The array field f of owner (a crater_particles or a crater_pairs). */
static inline void **crater_field_data(void *owner, const crater_field *f) {
  return (void **)((char *)owner + f->offset);
}

/* The tables (state.c), the pairs' in state-file order. */
extern const crater_field crater_particle_fields[];
extern const int crater_particle_field_count;
extern const crater_field crater_pair_fields[];
extern const int crater_pair_field_count;

/* ---------------------------------------------------------------- particles */

/* Particles: dense struct-of-arrays; index i is dense and changes when particles are
 * reordered or removed, id is stable. */
typedef struct crater_particles {
  int64_t count, capacity;
  unsigned held;        /* the CRATER_HOLD_ bits whose arrays are held */

  /* integrated every step (hot) */
  double *x;            /* (count x 3) position at step n, m */
  double *v;            /* (count x 3) velocity at n - 1/2 before the step, n + 1/2 after */
  double *w;            /* (count x 3) angular velocity, same staggering, rad/s */
  double *f;            /* (count x 3) force at step n: contacts + walls + gravity, N */
  double *t;            /* (count x 3) torque at step n, N m */
  double *radius;       /* (count) m */
  double *mass;         /* (count) kg */
  double *inv_mass;     /* (count) 1/kg */
  double *inv_inertia;  /* (count) 1/(kg m^2), sphere: 1 / (2/5 m r^2) */

  /* wall contact history: tangential force on the particle and maximum overlap */
  double *platen_shear;    /* (count x 3) */
  double *platen_dmax;     /* (count) */
  double *cylinder_shear;  /* (count x 3) */
  double *cylinder_dmax;   /* (count) */
  double *platen_roll;     /* (count x 3) rolling moment on the particle (CRATER_HOLD_ROLLING: NULL without) */
  double *cylinder_roll;   /* (count x 3) (CRATER_HOLD_ROLLING) */

  /* lineage and outputs (cold) */
  int64_t *id;          /* (count) stable id */
  int64_t *parent;      /* (count) parent id, -1 for an original grain */
  int32_t *generation;  /* (count) 0 original, +1 per breakage */
  double *birth_time;   /* (count) s */
  double *x_ref;        /* (count x 3) reference position for displacement output */
  double *strength;     /* (count) factor on sigma_lim: 1, or a Weibull draw with scatter */

  /* neighbour-list bookkeeping */
  double *x_build;      /* (count x 3) position at the last pair-list build */

  /* multi-rate stepping (multirate.c; CRATER_HOLD_LEVELS: NULL in a single-rate run) */
  uint8_t *level;       /* (count) the grain steps dt / 2^level (made with the levels) */
  uint8_t *kickable;    /* (count) 1: a finer pair may kick it between its own steps, or one did in
                         * the step before (made with the levels) */
  double *impulse;      /* (count x 6) impulse and angular impulse of the kicks since the grain's own
                         * last step, for its local damping, N s and N m s */
  double *kick_moment;  /* (count x CRATER_MAX_LEVELS x 6) per level L: the kicks' dv (t_kick - t_0) /
                         * (dt / 2^L) over L's interval that began at t_0, m/s and rad/s */
  int64_t *kick_epoch;  /* (count x CRATER_MAX_LEVELS) the clock at which that interval began, + 1 (0:
                         * never kicked) */

  /* id -> dense index (-1 when the id is gone) */
  int64_t *index_of_id; /* (next_id) */
  int64_t next_id, id_capacity;
} crater_particles;

/* ---------------------------------------------------------------- pairs (neighbor.c, forces.c) */

/* Candidate contacts between particles (half list: each pair once, the lower id first), with
 * the contact history that must persist while the pair stays in contact. Written by the
 * neighbour stage at a build, by the force stage (history) and the relaxation (offset) every
 * step. */
typedef struct crater_pairs {
  int64_t count, capacity;
  unsigned held;        /* the CRATER_HOLD_ bits whose arrays are held */
  int32_t *a, *b;       /* (count) dense indices, id[a] < id[b] */
  double *shear;        /* (count x 3) tangential force on a, N (history) */
  double *dmax;         /* (count) maximum overlap since the contact began, m (history) */
  double *roll;         /* (count x 3) rolling moment on a, N m (history; CRATER_HOLD_ROLLING: NULL without) */
  /* the relaxation's (relax.c): the reference overlap a pair subtracts from its overlap
   * (sibling fragments, and fragments that took one over from their parent; history: it only
   * ever shrinks), and how much it shrank at this step; 0 for every other pair */
  double *offset;       /* (count) m */
  double *offset_drop;  /* (count) m */
  int64_t version;      /* changes whenever the list does (a build, a local update, a load):
                         * what is made from the list (the force plan) says which version */
} crater_pairs;

/* The relaxing pairs, an index into the pair list (relax.c): the pairs with a reference
 * overlap, found after every change of the list; the force stage reads their offsets by a
 * cursor instead of beside every pair. */
typedef struct crater_relax {
  int64_t count;        /* relaxing pairs; 0: the force loop ignores offset */
  int64_t *pairs;       /* (count) their pair indices, in pair order */
  double *slack;        /* (count) the elastic overlap at the pair's push cap, m */
  int64_t capacity;
  int64_t *range_live;  /* (ranges) relaxing pairs that stay live, per range of this step */
  int64_t *scan_start;  /* (threads + 1) scratch of the scan */
  int range_capacity, scan_capacity;
} crater_relax;

/* The force stage's plan for `threads` threads (forces.c; 0: to be made), made for one
 * version of the pair list: particle ranges cut[t] .. cut[t+1] and their first pairs
 * cut_pair[t], and the pairs that reach from one range into a later one ("crossing"),
 * computed first, their force stored. Scratch: results do not depend on it. */
typedef struct crater_force_plan {
  int threads;             /* its ranges */
  int64_t pairs_version;   /* crater_pairs.version it was made for */
  int64_t *cut, *cut_pair; /* (threads + 1) */
  /* the cuts' balance: they are kept across plans for the same threads and particle count,
   * and moved now and then so that each range takes the same time (results do not depend
   * on where the cuts are) */
  int cut_threads;
  int64_t cut_particles;
  double *range_seconds;   /* (cut_threads) wall time of each range since the cuts were set */
  int64_t range_steps;     /* steps measured */
  int64_t *old_cut;        /* (cut_threads + 1) scratch of the balancing */
  int range_capacity;      /* of cut, cut_pair, range_seconds, old_cut */
  int64_t crossing, cross_capacity;
  int64_t *cross;          /* (crossing) pair indices, in pair order */
  double *cross_fm;        /* (crossing x 9) force on a, n x force (torque on a or b: r * it), rolling moment on a */
  double *cross_e;         /* (crossing x 4) the pair's energy terms of the step */
  unsigned char *cross_on; /* (crossing) 1 when in contact */
  double *job_seconds;     /* (ranges x (jobs + 1)) thread time of this step's jobs and pairs, per range */
  int job_capacity;
  /* each range's incoming pairs are in once incoming_done[range] holds this step's epoch: the
   * ranges before it wait for that, not for every range, when they reach a pair into it */
  int64_t epoch, *incoming_done; /* (range_capacity) */
} crater_force_plan;

/* Which thread integrates which grains (integrate.c): range t of the force plan's ranges
 * integrates the sub-blocks (CRATER_SUB_BLOCK grains) that start in [cut[t], cut[t + 1]) on
 * range t's thread. The cuts start where the force stage's are, so that a grain's force and its
 * motion stay in one core's cache, and on a whole bed they are then moved now and then so that
 * each range's integration takes the same time (the grains at a wall take longer). */
typedef struct crater_integrate_plan {
  int ranges;
  int64_t particles;       /* the grain count the cuts are for */
  int64_t *cut, *old_cut;  /* (ranges + 1) */
  double *seconds;         /* (ranges) wall time of each range since the cuts were set */
  int64_t steps;           /* steps measured */
  int capacity;
} crater_integrate_plan;

/* ---------------------------------------------------------------- neighbour search (grid.c, neighbor.c) */

/* The cell grid used to build the pair list; the hammer's search reads it. */
typedef struct crater_grid {
  double origin[3], cell_size;
  int64_t dims[3], ncells, ncells_capacity;
  int64_t *cell_start;     /* (ncells + 1) */
  int64_t *cell_fill;      /* (ncells) scratch of the counting sort */
  int64_t *cell_particles; /* (particles) dense indices sorted by cell */
  int64_t *cell_of;        /* (particles) scratch */
  int64_t particles_capacity;
} crater_grid;

/* Contact history by particle id (history.c), taken from the pair list while its dense indices
 * are valid, handed back by the next build: the pairs that have a history, grouped by their
 * lower dense index then (a CSR over the old indices, in pair order within a group), and the
 * id -> old index map of that moment. */
typedef struct crater_history {
  int64_t particles;    /* old particle count */
  int64_t *start;       /* (particles + 1) */
  crater_pairs entry;   /* (start[particles]) the pairs' fields, copied through the table */
  int64_t *other;       /* (start[particles]) the old index of each pair's upper particle */
  int64_t ids;          /* next_id then */
  int64_t *old_index;   /* (ids): old index of each id, or -1 */
  int64_t start_capacity, other_capacity, id_capacity;
} crater_history;

/* Candidate pairs one thread found (neighbor.c, scratch). */
typedef struct crater_pair_buffer {
  int32_t *a, *b;
  int64_t count, capacity;
} crater_pair_buffer;

/* The neighbour stage's scratch, kept from build to build (neighbor.c). */
typedef struct crater_neighbor_scratch {
  crater_pair_buffer *found;  /* (found_threads) a build's candidates, per thread */
  int found_threads;
  char *permute;              /* reordering particles: one field at a time */
  size_t permute_bytes;
  /* a local update's: the moved grains, a flag per grain, and their pairs before and after */
  int64_t *moved;
  unsigned char *flag;
  int64_t moved_capacity, flag_capacity;
  struct crater_local_pair *old, *fresh;
  int64_t old_capacity, fresh_capacity;
  crater_pairs before;        /* the moved grains' pairs before the update, copied through the table */
} crater_neighbor_scratch;

/* ---------------------------------------------------------------- energy and profile */

/* Energy bookkeeping (docs/model.md §12), J. The balance:
 *   energy in  = E0 + work of gravity + injected,
 *   accounted  = kinetic + elastic + dissipated (damping + hysteresis + friction),
 *   residual   = energy in - accounted. */
typedef struct crater_energy {
  double kinetic;            /* at step n: 1/2 m v(n-1/2).v(n+1/2) + rotation (leapfrog's own measure) */
  double potential;          /* m g z of every body, relative to z = 0 */
  double elastic;            /* stored in contact springs, normal + tangential */
  double damping;            /* dissipated by local damping, cumulative */
  double hysteresis;         /* dissipated by the hysteretic normal law, cumulative */
  double friction;           /* dissipated by Coulomb sliding, cumulative */
  double injected;           /* put in by fragment creation, cumulative */
  double hammer_work;        /* put in by placing and releasing the hammer, cumulative */
  double initial;            /* kinetic + potential + elastic when bookkeeping started */
} crater_energy;

/* Energy terms of a step, summed over blocks (state->step_energy). */
enum { TERM_ELASTIC, TERM_HYSTERESIS, TERM_FRICTION, TERM_KINETIC, TERM_POTENTIAL, TERM_DAMPING,
       TERM_INJECTED, CRATER_BLOCK_TERMS };

/* Time spent in each stage, wall seconds, cumulative (step.c books them). */
typedef struct crater_profile {
  double neighbor;      /* the neighbour update */
  double relax;         /* the relaxation of sibling references */
  double pairs;         /* pair forces */
  double hammer;        /* the hammer: its contact search, contacts and motion */
  double integrate;     /* walls, gravity, damping, leapfrog */
  double total;         /* the whole step */
  double breakage;      /* wall s in breakage checks and replacements */
  double outputs;       /* wall s writing outputs (set by the run) */
  int64_t rebuilds;     /* full pair-list builds */
  int64_t local_updates; /* pair lists patched for a few moved grains (neighbor.c) */
  int64_t split_steps;  /* steps whose pair forces were split between threads */
  int64_t substeps;     /* multi-rate sub-steps after the first of a step */
  int64_t substep_updates; /* multi-rate pair-list updates inside a step */
} crater_profile;

/* ---------------------------------------------------------------- multi-rate stepping (multirate.c) */

struct crater_state;

/* The levels of multi-rate stepping (model->levels > 0, docs/model.md §4): a step of dt is cut
 * into 2^top sub-steps of dt / 2^top; a grain of level L steps every 2^(top - L) of them with
 * dt / 2^L, a pair at the finer level of its two grains, the hammer every sub-step. Made after
 * every build or update of the pair list (crater_levels_make); what a step writes between its
 * sub-steps is the kicks' scratch. */
typedef struct crater_levels {
  int active;              /* this step has sub-steps, or kicks of the step before to honour */
  int top;                 /* the finest level of the step (0: every grain steps dt) */
  int sub;                 /* the sub-step being stepped, 0 .. 2^top - 1 (0 between steps) */
  int due;                 /* the levels >= due step at this sub-step */
  double dt[CRATER_MAX_LEVELS + 1]; /* dt / 2^L, s */
  int64_t pairs_version;   /* the pair list's version the lists were made for; -1: never made */
  int64_t list_updates;    /* builds + local updates of the pair list when the levels were made */
  int64_t updates;         /* grain updates in a step: the sum over grains of 2^level */
  int64_t carried;         /* grains kicked in the step before, at the last making */
  /* the force loops' slow path: (pairs) 0 for a pair of two level-0 grains neither of which is
   * kickable (the single-rate path), else 0x80 | the pair's level */
  uint8_t *pair_level;
  uint64_t *slow_bits;     /* (pairs / 64 + 2 words) bit k % 64 of word k / 64: pair_level[k] != 0 */
  /* the pairs and grains of level >= 1, finest first, in pair or dense order within a level;
   * pairs[0 .. pairs_from[L]) have level >= L, and so for grains */
  int64_t *pairs, *pair_relax; /* pair_relax: each one's place in relax.pairs, -1 if not relaxing */
  int64_t pairs_from[CRATER_MAX_LEVELS + 2];
  int64_t *grains;
  int64_t grains_from[CRATER_MAX_LEVELS + 2];
  /* a sub-step's kicks: impulses for the grains off their own step, applied once every contact
   * of the sub-step is evaluated */
  double *kick;            /* (particles x 6) N s, N m s; zero but for the kicked grains */
  int64_t *kicked;         /* (kicked_count) those grains, in the order of their first kick */
  uint8_t *kick_on;        /* (particles) 1 for the grains in kicked */
  int64_t kicked_count;
  double *pair_terms;      /* (fine pairs x 13) a sub-step's pair forces and energies, then applied in order */
  double *sum_rows;        /* a split bed's sub-step energy rows (crater_levels_list_sums) */
  int64_t sum_row_capacity;
  int64_t (*list_counts)[CRATER_MAX_LEVELS + 2]; /* (list_count_threads) making the lists: each thread's pairs per level */
  int list_count_threads;
  /* for tests: called after every sub-step of a step that has several (NULL: none) */
  void (*observe)(const struct crater_state *state, void *user);
  void *observe_user;
  int64_t particle_capacity, pair_capacity, fine_pair_capacity, fine_grain_capacity;
} crater_levels;

/* ---------------------------------------------------------------- the hammer (hammer.c) */

/* A particle-pebble contact of the hammer, with its history. */
typedef struct crater_hammer_contact {
  int64_t particle_id;
  int32_t pebble;
  double shear[3];  /* tangential force on the particle, N */
  double dmax;      /* m */
  double roll[3];   /* rolling moment on the particle, N m */
} crater_hammer_contact;

typedef CRATER_ARRAY(crater_hammer_contact) crater_hammer_contact_list;

/* What a contact with a grain gives the hammer (hammer.c), kept until every contact is known
 * and then added in the one-process order: by pebble, then the grain's cell, then its dense
 * index in the one-process run (the search's order). A bed split over ranks gathers every
 * rank's shares and sorts them by that key. */
typedef struct crater_hammer_share {
  int64_t key[3];            /* pebble, cell, global index */
  double force[3];           /* on the grain; the hammer takes the reaction */
  double rolling[3];         /* the rolling moment on the grain */
  double moment[3];          /* the reaction's moment about the hammer's centre */
  double elastic, hysteresis, friction; /* the contact's energy terms, J */
} crater_hammer_share;
typedef CRATER_ARRAY(crater_hammer_share) crater_hammer_share_list;

/* A touching (particle, pebble) pair the search found. */
typedef struct crater_hammer_touch {
  int64_t particle;
  int pebble;
} crater_hammer_touch;

typedef CRATER_ARRAY(crater_hammer_touch) crater_hammer_touch_list;

/* The hammer's motion: leapfrog like the particles, with the angular momentum in the world
 * frame and the orientation as a unit quaternion. */
typedef struct crater_hammer {
  int active;              /* in the container (during a blow) */
  double x[3];             /* centre of mass at step n, m */
  double v[3];             /* velocity at n - 1/2 (n + 1/2 after the step), m/s */
  double q[4];             /* orientation at n, body to world, (w, x, y, z) */
  double angular_momentum[3]; /* world frame, at n - 1/2, kg m^2/s */
  double w[3];             /* angular velocity at n - 1/2, world frame, rad/s */
  double f[3], t[3];       /* force and torque about the centre of mass at step n (with gravity) */
  double particle_force_z; /* vertical force from particles on the pebbles at step n, N */
  double *pebble_x;        /* (pebbles x 3) world positions at step n */
  crater_hammer_contact_list contacts;      /* this step's, in a fixed order */
  crater_hammer_contact_list contacts_prev; /* last step's, for the history */
  crater_hammer_share_list shares;          /* scratch: this step's, for the hammer's side */
  double *wall_shear;      /* (pebbles x 6) platen then cylinder tangential force */
  double *wall_dmax;       /* (pebbles x 2) */
  double elastic;          /* energy stored in its contacts at step n, J */
  void *lookup;            /* scratch: last step's contacts by (particle id, pebble), reused */
  size_t lookup_capacity;  /* slots */
  crater_hammer_touch_list *found; /* scratch: this step's touching pairs, a list per run of pebbles */
  int found_parts;         /* runs searched this step (0: not searched yet) */
  int found_capacity;      /* lists allocated */
  /* multi-rate: the (particle, pebble) pairs within a margin of touching at the step's first
   * search, a list per run of pebbles, in its order; the later sub-steps test only these */
  crater_hammer_touch_list *near;
  double *near_pebble_x;   /* (pebbles x 3) where the pebbles were at that search */
  int near_parts;          /* lists of them */
  int near_valid;          /* 0: search the grid again */
  double impulse_z;        /* multi-rate: particle_force_z times each sub-step's dt, summed over the step */
} crater_hammer;

/* ---------------------------------------------------------------- a bed split over ranks */

struct crater_domain_ops;

/* One bed split over ranks (docs/design/one-bed-over-ranks.md). Each rank holds, in the
 * one-process dense order, the ghosts below its range, its own grains (dense indices
 * own_lo .. own_hi - 1) and the ghosts above; gidx[i] is grain i's dense index in the
 * one-process run. Reductions that must give the one-process bits, the rearrangement at a
 * full build and the ghosts' exchange go through ops. ops NULL: this process holds the whole
 * bed (own_lo = 0, own_hi = count, no ghosts), and nothing below changes. */
typedef struct crater_domain {
  const struct crater_domain_ops *ops;
  void *comm;            /* the ops' own */
  int64_t own_lo, own_hi;
  int64_t shift;         /* gidx of an own grain minus its dense index: the blocks of the
                          * reductions are (i + shift) / block */
  int64_t *gidx;         /* (count) */
  int64_t gidx_capacity;
} crater_domain;

/* What a ghosts' update carries: x, v, w; the kicks' epochs and moments; level and kickable. */
enum { CRATER_GHOSTS_MOTION = 1, CRATER_GHOSTS_KICKS = 2, CRATER_GHOSTS_LEVELS = 4 };

typedef struct crater_domain_ops {
  double (*max)(const crater_domain *d, double x);
  double (*min)(const crater_domain *d, double x);
  int64_t (*sum)(const crater_domain *d, int64_t x);
  /* every rank's own blocks' sums (`count` blocks of `terms` doubles here), added in block
   * order into total (terms); for columns max_from .. terms - 1 the largest instead of the
   * sum (max_from = terms: none) */
  void (*block_totals)(const crater_domain *d, const double *sums, int64_t count, int terms, int max_from,
                       double *total);
  /* at a full build, before binning: capture the history, replay the one-process reorder
   * when it is due (reorder set), move grains to their new ranks and take the ghosts; the
   * history is then the one the build reads */
  void (*rearrange)(struct crater_state *state, const crater_model *model, int reorder);
  /* before a local update of the pair list: the ghosts around the grains that moved more than
   * `limit` (the update bins them where they are now); the arrays may grow */
  void (*widen)(struct crater_state *state, const crater_model *model, double limit);
  /* the ghosts' fields from their ranks (what: CRATER_GHOSTS_*): their motion after every
   * integrate, with multi-rate the kicks too after every sub-step and the levels when made */
  void (*ghosts)(struct crater_state *state, unsigned what);
  /* every rank's rows (count of row_size bytes here) in rank order, *total of them, in a
   * buffer the ops keep until the next gather: the hammer's contacts, to be added in the
   * one-process order */
  void *(*gather)(const crater_domain *d, const void *rows, int64_t count, size_t row_size, int64_t *total);
  /* a serial sum over every grain or pair in the one-process order, as a chain: before a rank
   * adds its own (phase 0), sums (n doubles) become the running sums of the ranks before it
   * (rank 0 keeps its start); after (phase 1), every rank holds the totals */
  void (*chain)(const crater_domain *d, double *sums, int n, int phase);
} crater_domain_ops;

/* ---------------------------------------------------------------- the state */

typedef struct crater_state {
  crater_particles particles;
  crater_pairs pairs;
  crater_relax relax;
  crater_force_plan plan;
  crater_integrate_plan integrate_plan;
  crater_grid grid;
  crater_history history;
  crater_neighbor_scratch neighbor;
  crater_energy energy;
  crater_profile profile;
  crater_hammer hammer;
  crater_levels levels;
  crater_domain domain;
  int64_t hammer_pebbles;  /* size of the hammer's arrays (0 until it is first placed) */

  double time;           /* simulated, s */
  int64_t step;          /* steps taken */
  double dt;             /* current time step, s */
  int need_rebuild;      /* particle set changed */
  double max_drift2;     /* largest squared displacement since the last pair-list build */
  int energy_started;    /* 0 until the first step after crater_energy_reset */
  double step_energy[8]; /* this step's energy terms (TERM_*) */
  double max_radius;     /* of the current particle set */
  int64_t particle_steps; /* grain updates the last step made (its particles, or with multi-rate
                          * the sum of their sub-steps) */

  /* per-block partial sums (fixed block size, so sums do not depend on thread count) */
  double *block_sums;    /* (blocks x terms) */
  int64_t block_capacity;

  /* the sanity checks of every step (crater_guard_check) */
  int64_t outside;       /* first grain the last integrate found out of the container, or -1;
                          * CRATER_OUTSIDE_ELSEWHERE: one of another rank's */
  double guard_dt_start; /* dt when the energy balance started (0: unknown, after a load) */

  /* runtime warnings (the library never exits): NaN, runaway overlap, a failed sanity
   * check (crater_guard_check) */
  char warning[256];
} crater_state;

/* This rank's own grains, own_lo .. own_hi - 1 (every grain when the bed is not split), and
 * the shift from dense index to the one-process index by which the reductions' blocks go. */
static inline int64_t crater_own_lo(const crater_state *s) { return s->domain.ops ? s->domain.own_lo : 0; }
static inline int64_t crater_own_hi(const crater_state *s) { return s->domain.ops ? s->domain.own_hi : s->particles.count; }
static inline int64_t crater_block_shift(const crater_state *s) { return s->domain.ops ? s->domain.shift : 0; }
/* 1 when dense index i is a ghost (another rank's grain) here. */
static inline int crater_is_ghost(const crater_state *s, int64_t i) {
  return s->domain.ops && (i < s->domain.own_lo || i >= s->domain.own_hi);
}

#define CRATER_OUTSIDE_ELSEWHERE (-2)

/* Fixed block sizes of the deterministic reductions. */
#define CRATER_PARTICLE_BLOCK 1024
/* the per-grain sums' smaller blocks, CRATER_PARTICLE_BLOCK / CRATER_SUB_BLOCK to a block: a
 * block's sum is its sub-blocks' sums in order, so that threads can divide the grains finer
 * than the blocks the ranks exchange */
#define CRATER_SUB_BLOCK 128
#define CRATER_PAIR_BLOCK 2048

/* ---------------------------------------------------------------- lifecycle and storage */

void crater_state_init(crater_state *state);
void crater_state_free(crater_state *state);

/* 1 when the model has rolling resistance (any of its contact laws). */
int crater_model_rolling(const crater_model *model);
/* The CRATER_HOLD_ bits of the arrays the model needs: rolling resistance, multi-rate stepping. */
unsigned crater_model_holds(const crater_model *model);
/* Makes the state hold the arrays of the `bits` (zero), from now on; they are left out until a
 * model that needs them steps the state: the rolling moments are a sixth of a grain's memory,
 * the multi-rate kicks more than half of it. */
void crater_state_hold(crater_state *state, unsigned bits);

/* Appends a particle at rest; returns its dense index. Sets need_rebuild. */
int64_t crater_particle_add(crater_state *state, const crater_model *model, const double x[3],
                            double radius);
/* Removes by dense index (swap with the last), keeping the id map right. */
void crater_particle_remove(crater_state *state, int64_t index);

void crater_particles_reserve(crater_particles *p, int64_t capacity);
/* Gives back the room of a table far larger than its grains (a rank's part of a split bed
 * after the whole was loaded): capacity count + count / 4 once it exceeds count + count / 2. */
void crater_particles_fit(crater_particles *p);
/* Applies a permutation: new index k holds the particle that was at order[k]. */
void crater_particles_permute(crater_state *state, const int64_t *order);

void crater_pairs_reserve(crater_pairs *pr, int64_t capacity);
void crater_pairs_free(crater_pairs *pr);
/* Every field of pair j of src into pair i of dst (dst and src may be the same list). */
void crater_pairs_copy(crater_pairs *dst, int64_t i, const crater_pairs *src, int64_t j);
/* Pairs from .. from + count - 1 of the list to to .. to + count - 1, every field at once (the
 * ranges may overlap): crater_pairs_copy for each, in a pass over each array. */
void crater_pairs_move(crater_pairs *pr, int64_t to, int64_t from, int64_t count);
/* Pair i of dst takes the history of pair j of src, and starts this step afresh (a and b are
 * the caller's); crater_pairs_clear_history gives it none. */
void crater_pairs_take_history(crater_pairs *dst, int64_t i, const crater_pairs *src, int64_t j);
void crater_pairs_clear_history(crater_pairs *pr, int64_t i);

/* Room for blocks x terms per-block partial sums. */
void crater_block_sums_reserve(crater_state *state, int64_t blocks, int terms);

/* ---------------------------------------------------------------- read off the state */

/* Geometric overlap r_a + r_b - |x_b - x_a| of two particles (before any reference overlap). */
/* The squared distance grain i has moved since the pair list was built (x against x_build). */
static inline double crater_drift2(const crater_particles *p, int64_t i) {
  const double *x = &p->x[3 * i], *xb = &p->x_build[3 * i];
  double dx = x[0] - xb[0], dy = x[1] - xb[1], dz = x[2] - xb[2];
  return dx * dx + dy * dy + dz * dz;
}

/* A pair's lower and upper dense index (the list is sorted by the lower). */
static inline int32_t crater_pair_lo(const crater_pairs *pr, int64_t k) { return pr->a[k] < pr->b[k] ? pr->a[k] : pr->b[k]; }
static inline int32_t crater_pair_hi(const crater_pairs *pr, int64_t k) { return pr->a[k] < pr->b[k] ? pr->b[k] : pr->a[k]; }

static inline double crater_pair_overlap(const crater_particles *p, int64_t a, int64_t b) {
  const double *xa = &p->x[3 * a], *xb = &p->x[3 * b];
  double dx = xb[0] - xa[0], dy = xb[1] - xa[1], dz = xb[2] - xa[2];
  return p->radius[a] + p->radius[b] - sqrt(dx * dx + dy * dy + dz * dz);
}

/* Overlap of particle i with pebble q of the hammer (at the pebbles' current positions). */
static inline double crater_pebble_overlap(const crater_state *state, const crater_model *model, int q, int64_t i) {
  const double *px = &state->hammer.pebble_x[3 * q], *xi = &state->particles.x[3 * i];
  double dx = px[0] - xi[0], dy = px[1] - xi[1], dz = px[2] - xi[2];
  return state->particles.radius[i] + model->hammer.pebble_radius - sqrt(dx * dx + dy * dy + dz * dz);
}

/* A fragment born at time t (a break replaces grains between steps, at one instant). */
static inline int crater_born_at(const crater_particles *p, int64_t i, double t) {
  return p->generation[i] > 0 && p->birth_time[i] == t;
}

/* Two fragments of the same break: same parent, born in the same instant. */
static inline int crater_siblings(const crater_particles *p, int64_t a, int64_t b) {
  return p->generation[a] > 0 && p->parent[a] == p->parent[b] && p->birth_time[a] == p->birth_time[b];
}

#endif
