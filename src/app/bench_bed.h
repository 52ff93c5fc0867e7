/* The benchmark's default bed, shipped in the binary (bench_bed.c describes the format). */
#ifndef CRATER_APP_BENCH_BED_H
#define CRATER_APP_BENCH_BED_H

#include <stddef.h>
#include <stdint.h>

#include "engine/engine.h"
#include "scene/scene.h"

/* the shipped bed (src/app/bench_bed.bin, embedded by the build) */
extern const unsigned char crater_bench_bed[];
extern const size_t crater_bench_bed_size;

/* Writes state's grains (one radius) as a bench bed for the bench key hashed to key_hash. */
int bench_bed_write(const crater_state *state, uint64_t key_hash, const char *path, crater_error *err);
/* Reads a bench bed into a packing; fails (code 1) when it belongs to another key. */
int bench_bed_read(const unsigned char *data, size_t size, uint64_t key_hash, crater_packing *out,
                   crater_error *err);

#endif
