/* A snapshot is what an output step knows of the state, in plain arrays with no engine or GL
 * types: the VTK writer saves it, the VTK reader loads it back for `crater render`, and the
 * renderer draws it. Data flow of an output step: engine state -> crater_snapshot ->
 * {snapshots/NNN.vtp, renderer -> RGBA frame -> PNG, movie}. */
#ifndef CRATER_SNAPSHOT_H
#define CRATER_SNAPSHOT_H

#include <stdint.h>

typedef struct crater_snapshot {
  /* step */
  int64_t step;            /* output step number (frame index) */
  double time;             /* simulated time, s */
  int blow, blows;         /* blow k (1-based, 0 before the first) of N */
  double drop_height;      /* m */
  double crater_depth;     /* m */
  double br;               /* relative breakage so far (0 without breakage) */
  int64_t n_fragments;     /* particles with generation > 0 */

  /* container: cylinder standing on the platen z = 0 */
  double container_diameter, container_height;

  /* hammer: solid cylinder, axis along the body z axis */
  int hammer_present;
  double hammer_center[3]; /* centre of mass = centre of the cylinder, m */
  double hammer_quat[4];   /* orientation w, x, y, z (body to world) */
  double hammer_diameter, hammer_height;
  double hammer_rim;       /* radius of its rounded edge: the pebbles' (0: sharp) */
  double hammer_axis_xy[2];/* where the hammer falls (the cut plane passes through it) */

  /* particles (count) */
  int64_t count;
  int64_t *id;             /* (count) stable ids */
  int64_t *parent;         /* (count) parent id, -1 for an original grain */
  int32_t *generation;     /* (count) 0 original, k for the k-th breakage */
  double *position;        /* (count x 3) m */
  double *radius;          /* (count) m */
  double *velocity;        /* (count x 3) m/s */
  double *stress;          /* (count) mean stress p = tr(sigma)/3, Pa (compression > 0) */
  double *criticality;     /* (count) max over contacts of F/F_lim (0 when unbreakable) */
  double *displacement;    /* (count x 3) m, from the position at the start of tamping */

  /* grain-grain contacts carrying a force (contact_count; 0 when not loaded) */
  int64_t contact_count;
  int64_t *contact_id;     /* (contact_count x 2) ids of the two grains, the lower first */
  int64_t *contact_index;  /* (contact_count x 2) their indices in the particle arrays above */
  double *contact_force;   /* (contact_count x 3) force on the first grain from the second, N */
  double *contact_normal;  /* (contact_count) normal force |F_n|, N */
  double *contact_overlap; /* (contact_count) r_a + r_b - distance, m */
} crater_snapshot;

/* Allocates the particle arrays for count particles (zeroed), with no contacts (the contact
 * fields are set empty, not freed: free a used snapshot first); frees them. */
void crater_snapshot_alloc(crater_snapshot *s, int64_t count);
void crater_snapshot_free(crater_snapshot *s);
/* (Re)allocates the contact arrays for count contacts (zeroed), freeing earlier ones. */
void crater_snapshot_alloc_contacts(crater_snapshot *s, int64_t count);

#endif
