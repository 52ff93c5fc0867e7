/* Measures computed on demand from the current state, not in the hot loop: contact statistics,
 * the bed's surface, per-grain stress and criticality, the loaded contacts. They read the state
 * only. */
#ifndef CRATER_ENGINE_MEASURE_H
#define CRATER_ENGINE_MEASURE_H

#include "engine/state.h"

typedef struct crater_contact_stats {
  int64_t contacts;            /* particle-particle contacts with overlap > 0 */
  int64_t wall_contacts;
  double mean_contact_force;   /* mean normal force over all contacts, N */
  double mean_unbalanced_force;/* mean |f| over particles (contacts + walls + gravity), N */
  double contacts_per_particle;/* 2 * contacts / particles (particle-particle only) */
} crater_contact_stats;

void crater_contact_stats_compute(const crater_state *state, const crater_model *model,
                                  crater_contact_stats *out);

/* The lens volume of every pair of overlapping sibling fragments over the volume of all
 * fragments: 0 when fragments have parted, 0.50 for four fragments just born. */
double crater_sibling_overlap(const crater_state *state);

/* The bed's surface height (m): the mean over columns of 4 grain radii square, away from the
 * wall, of the highest grain top in each; and its bulk porosity 1 - V_grains / (pi R^2 height). */
void crater_bed_surface(const crater_state *state, const crater_model *model, double *height, double *porosity);

/* Per-particle mean stress p (Pa, compression positive: p = (1/(3V)) sum_c r_c F_n,c, the
 * trace of (1/V) sum_c f_c (x) (x_c - x_p) with f_c the force the grain exerts at its contact
 * point) and criticality (max over contacts of F_n / F_lim, docs/model.md §11), from the current
 * positions and contact history. Either output may be NULL. */
void crater_particle_measures(const crater_state *state, const crater_model *model, double *stress,
                              double *criticality);

/* The grain-grain contacts that carry a force now, for the force-chain outputs: for each, the
 * two grains' dense indices (index[2k] = a, index[2k + 1] = b, id[a] < id[b]), the force on a
 * from b (N: the normal force from the current positions and the contact's history, as
 * crater_particle_measures computes it, plus the tangential spring's force of the last step),
 * its normal part |F_n| (N) and the overlap r_a + r_b - |x_b - x_a| (m). Pairs whose overlap is
 * within a relaxing sibling pair's reference overlap push not at all and are left out. Only
 * the pairs whose lower grain (by dense index) is one of lo .. hi - 1: all of them for 0 ..
 * count, a rank's share for its own grains (the list is grouped by lower grain, so the
 * ranks' shares one after the other are the one-process list). Reads the state only; the
 * arrays must hold state->pairs.count contacts (x2 for index, x3 for force). Returns the
 * number of contacts written. */
int64_t crater_pair_contacts(const crater_state *state, const crater_model *model, int64_t lo, int64_t hi, int64_t *index,
                             double *force, double *normal_force, double *overlap);

#endif
