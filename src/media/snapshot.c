#include "media/snapshot.h"

#include <stdlib.h>
#include <string.h>

#include "util/util.h"

void crater_snapshot_alloc(crater_snapshot *s, int64_t count) {
  size_t n = (size_t)(count > 0 ? count : 0);
  s->count = count;
  s->id = crater_calloc(n, sizeof *s->id);
  s->parent = crater_calloc(n, sizeof *s->parent);
  s->generation = crater_calloc(n, sizeof *s->generation);
  s->position = crater_calloc(3 * n, sizeof *s->position);
  s->radius = crater_calloc(n, sizeof *s->radius);
  s->velocity = crater_calloc(3 * n, sizeof *s->velocity);
  s->stress = crater_calloc(n, sizeof *s->stress);
  s->criticality = crater_calloc(n, sizeof *s->criticality);
  s->displacement = crater_calloc(3 * n, sizeof *s->displacement);
  /* no contacts until crater_snapshot_alloc_contacts (callers may pass a struct never zeroed) */
  s->contact_count = 0;
  s->contact_id = s->contact_index = NULL;
  s->contact_force = s->contact_normal = s->contact_overlap = NULL;
}

void crater_snapshot_free(crater_snapshot *s) {
  free(s->id);
  free(s->parent);
  free(s->generation);
  free(s->position);
  free(s->radius);
  free(s->velocity);
  free(s->stress);
  free(s->criticality);
  free(s->displacement);
  free(s->contact_id);
  free(s->contact_index);
  free(s->contact_force);
  free(s->contact_normal);
  free(s->contact_overlap);
  memset(s, 0, sizeof *s);
}

void crater_snapshot_alloc_contacts(crater_snapshot *s, int64_t count) {
  size_t n = (size_t)(count > 0 ? count : 0);
  free(s->contact_id);
  free(s->contact_index);
  free(s->contact_force);
  free(s->contact_normal);
  free(s->contact_overlap);
  s->contact_count = count > 0 ? count : 0;
  s->contact_id = crater_calloc(2 * n, sizeof *s->contact_id);
  s->contact_index = crater_calloc(2 * n, sizeof *s->contact_index);
  s->contact_force = crater_calloc(3 * n, sizeof *s->contact_force);
  s->contact_normal = crater_calloc(n, sizeof *s->contact_normal);
  s->contact_overlap = crater_calloc(n, sizeof *s->contact_overlap);
}
