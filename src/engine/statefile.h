/* State files: beds and checkpoints, one versioned binary format with a checksum. */
#ifndef CRATER_ENGINE_STATEFILE_H
#define CRATER_ENGINE_STATEFILE_H

#include <stddef.h>

#include "engine/state.h"

/* Saves everything that determines the future of the run (particles, contact history, the
 * pair list in its order, energy sums, time), atomically, with a checksum; `tag` is free
 * text stored with it (the bed-defining scene keys, for the bed cache). */
int crater_state_save(const crater_state *state, const char *path, const char *tag,
                      const void *extra, size_t extra_size, crater_error *err);
/* Loads a state file; *tag_out (malloc'd) receives the tag, *extra_out/extra_size the extra
 * block, when not NULL. */
int crater_state_load(crater_state *state, const crater_model *model, const char *path,
                      char **tag_out, void **extra_out, size_t *extra_size, crater_error *err);

#endif
