/* Small shared pieces: error text, growable arrays, seeded random streams, wall clock,
 * exact number printing and atomic file writes. Nothing here exits the process. */
#ifndef CRATER_UTIL_H
#define CRATER_UTIL_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#define CRATER_PI 3.14159265358979323846

/* ---- errors: the library returns text, the command line decides what to do ---- */
typedef struct crater_error {
  int code;        /* 0 none, 1 runtime failure, 2 bad input (mirrors the exit status) */
  char msg[1024];
} crater_error;

/* Sets the message (printf-style) and code; returns -1 so callers can `return crater_fail(...)`. */
int crater_fail(crater_error *err, int code, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* ---- memory ---- */
void *crater_alloc(size_t bytes);                 /* aborts only on out-of-memory */
void *crater_realloc(void *p, size_t bytes);
void *crater_calloc(size_t n, size_t size);
char *crater_strdup(const char *s);

/* ---- random streams: xoshiro256** seeded through splitmix64 ----
 * Every consumer gets its own stream from (seed, stream id), so adding a consumer never
 * shifts another's numbers. */
typedef struct crater_rng { uint64_t s[4]; } crater_rng;
enum { RNG_STREAM_PACKING = 1, RNG_STREAM_BREAKAGE = 2, RNG_STREAM_STRENGTH = 3, RNG_STREAM_GRADING = 4 };
void crater_rng_init(crater_rng *rng, uint64_t seed, uint64_t stream);
uint64_t crater_rng_next(crater_rng *rng);
double crater_rng_uniform(crater_rng *rng);       /* [0, 1) with 53 random bits */

/* ---- time ---- */
double crater_wall_seconds(void);                 /* monotonic */

/* ---- MPI launchers ----
 * The rank an MPI launcher gave this process, from its environment, before MPI is
 * initialised: OpenMPI's mpirun, a PMIx launcher (srun --mpi=pmix), MPICH's Hydra or Slurm's
 * PMI2; *size is the job's ranks (0: not said; PMIx says it only through its library).
 * -1 and *size 1: not started by one. */
int crater_launcher_rank(int *size);
/* The cores a rank may use: OMP_NUM_THREADS when set (mpirun -x OMP_NUM_THREADS=4), else the
 * cores mpirun bound it to when fewer than the host's, else the host's cores shared among
 * the ranks_here ranks on it. */
int crater_rank_cores(int ranks_here);

/* FNV-1a 64 of n bytes, going on from h (CRATER_FNV64_BASIS to start): state-file checksums,
 * the names of settled beds, the scene a checkpoint belongs to */
#define CRATER_FNV64_BASIS 0xcbf29ce484222325ull
uint64_t crater_fnv64(uint64_t h, const void *data, size_t n);

/* ---- numbers that read back exactly: the shortest %.{15,16,17}g that round-trips ---- */
char *crater_fmt_double(char buf[32], double x);

/* ---- atomic files: write to a temporary beside the target, then rename over it ---- */
typedef struct crater_afile {
  FILE *fp;
  char path[4096];
  char tmp[4096];
} crater_afile;
int crater_afile_open(crater_afile *f, const char *path, crater_error *err);
int crater_afile_commit(crater_afile *f, crater_error *err); /* flush, fsync, rename */
void crater_afile_abort(crater_afile *f);
/* The temporary a writer of path fills before renaming it into place: PATH.tmp.PID (atomic
 * files, the movie, the plots all name theirs so). */
char *crater_temp_path(char *buf, size_t n, const char *path);
/* Removes the temporaries a killed writer left in dir (NAME.tmp.PID); they are never
 * outputs. Returns how many were removed. */
int crater_temp_clean(const char *dir);

/* ---- whole files ---- */
/* Reads a file into a NUL-terminated buffer (malloc'd); NULL when it cannot be read. */
char *crater_read_file(const char *path, size_t *length);

/* ---- memory ---- */
/* The bytes this process may still take: the kernel's MemAvailable, or less when its cgroup
 * has a limit (v2 memory.max, v1 memory.limit_in_bytes, less what the group uses: batch
 * schedulers set them); the environment variable CRATER_MEMORY_AVAILABLE (bytes) says it
 * instead, for limits crater cannot see. -1 when none can be read. */
int64_t crater_memory_available(void);

/* ---- CSV ---- */
/* Writes s as one CSV field, quoted (with doubled quotes) only when it holds , " or a newline. */
void crater_csv_text(FILE *fp, const char *s);

/* ---- paths ---- */
int crater_mkdir_p(const char *path, crater_error *err);
int crater_file_exists(const char *path);
/* 1 when the folder holds nothing (or does not exist). */
int crater_dir_is_empty(const char *path);
/* Joins dir and rel unless rel is absolute. */
void crater_path_join(char *out, size_t n, const char *dir, const char *rel);
/* Folder part of a path ("." when there is none). */
void crater_path_dirname(char *out, size_t n, const char *path);

/* ---- growable arrays of any type: CRATER_ARRAY(double) a = {0}; crater_array_push(a, x); ---- */
#define CRATER_ARRAY(T) struct { T *data; size_t count, capacity; }
#define crater_array_reserve(a, n)                                                        \
  do {                                                                                    \
    if ((n) > (a).capacity) {                                                             \
      size_t cap_ = (a).capacity ? (a).capacity : 16;                                     \
      while (cap_ < (n)) cap_ *= 2;                                                       \
      (a).data = crater_realloc((a).data, cap_ * sizeof *(a).data);                      \
      (a).capacity = cap_;                                                                \
    }                                                                                     \
  } while (0)
#define crater_array_push(a, x)                                                           \
  do {                                                                                    \
    crater_array_reserve(a, (a).count + 1);                                               \
    (a).data[(a).count++] = (x);                                                          \
  } while (0)
#define crater_array_free(a) do { free((a).data); (a).data = NULL; (a).count = (a).capacity = 0; } while (0)

#endif
