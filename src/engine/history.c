/* The captured history is a CSR over the old dense indices: the pairs that have a history
 * grouped by their lower index (in pair order within a group), with the id -> old index map
 * of that moment. A new pair finds its history by mapping its ids to old indices and scanning
 * the few old pairs of the lower one: no hashing, and the scans walk memory in about the order
 * of the new list, which is the old one's unless particles were reordered. */
#include "engine/history.h"

#include <string.h>

/* a contact (dmax) or a relaxing reference (offset) */
static int has_history(const crater_pairs *pr, int64_t k) { return pr->dmax[k] > 0.0 || pr->offset[k] > 0.0; }

void crater_history_capture(crater_state *state) {
  const crater_particles *p = &state->particles;
  const crater_pairs *pr = &state->pairs;
  crater_history *h = &state->history;
  const int64_t n = p->count;
  h->particles = n;
  if (n + 2 > h->start_capacity) {
    h->start_capacity = 2 * (n + 2);
    h->start = crater_realloc(h->start, (size_t)h->start_capacity * sizeof(int64_t));
  }
  memset(h->start, 0, ((size_t)n + 2) * sizeof(int64_t));
  /* a counting sort by lower index (stable: pair order within a group) */
  for (int64_t k = 0; k < pr->count; k++)
    if (has_history(pr, k)) h->start[crater_pair_lo(pr, k) + 2]++;
  for (int64_t i = 0; i < n; i++) h->start[i + 2] += h->start[i + 1];
  int64_t entries = h->start[n + 1];
  crater_pairs_reserve(&h->entry, entries + 1);
  if (entries + 1 > h->other_capacity) {
    h->other_capacity = 2 * (entries + 1);
    h->other = crater_realloc(h->other, (size_t)h->other_capacity * sizeof(int64_t));
  }
  int64_t *fill = h->start + 1; /* fill[lo] runs from start[lo] to start[lo + 1] */
  for (int64_t k = 0; k < pr->count; k++) {
    if (!has_history(pr, k)) continue;
    int64_t lo = crater_pair_lo(pr, k);
    int64_t e = fill[lo]++;
    crater_pairs_copy(&h->entry, e, pr, k);
    h->other[e] = crater_pair_hi(pr, k);
  }
  h->entry.count = entries;
  h->ids = p->next_id;
  if (p->next_id + 1 > h->id_capacity) {
    h->id_capacity = 2 * (p->next_id + 1);
    h->old_index = crater_realloc(h->old_index, (size_t)h->id_capacity * sizeof(int64_t));
  }
  memcpy(h->old_index, p->index_of_id, (size_t)p->next_id * sizeof(int64_t));
}

int64_t crater_history_find(const crater_history *h, int64_t a, int64_t b) {
  if (a >= h->ids || b >= h->ids) return -1;
  int64_t oa = h->old_index[a], ob = h->old_index[b];
  if (oa < 0 || ob < 0) return -1;
  int64_t lo = oa < ob ? oa : ob, hi = oa < ob ? ob : oa;
  for (int64_t k = h->start[lo]; k < h->start[lo + 1]; k++)
    if (h->other[k] == hi) return k;
  return -1;
}
