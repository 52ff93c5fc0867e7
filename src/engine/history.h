/* Contact history by particle id. Before the pair list is built again, or grains are replaced,
 * the pairs that have a history are taken out of the list while its dense indices still name
 * the right grains (crater_history_capture); the build then finds each new pair's history by
 * mapping its two ids to the old indices: history follows the pair of particles, whatever their
 * dense indices have become. */
#ifndef CRATER_ENGINE_HISTORY_H
#define CRATER_ENGINE_HISTORY_H

#include "engine/state.h"

/* Captures the history of state->pairs into state->history. */
void crater_history_capture(crater_state *state);

/* The captured entry of the pair of particles with ids a and b (in either order), or -1. */
int64_t crater_history_find(const crater_history *h, int64_t a, int64_t b);

/* Entries captured (0: none, or nothing captured). */
static inline int64_t crater_history_count(const crater_history *h) { return h->start ? h->start[h->particles] : 0; }

#endif
