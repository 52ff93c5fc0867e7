/* crater study over MPI: the messages between rank 0 and the other ranks. This is the only
 * file that includes mpi.h; built without MPI (CRATER_MPI=OFF, or no MPI found) it says that
 * the study has one rank, and the rest does nothing.
 *
 * Rank 0 plans, settles the beds, hands out runs and gathers (pool.c, study.c); every rank,
 * rank 0 included, runs its runs as child processes (`crater run`), N at a time (-j N). The
 * other ranks only start children and say when they end, so the wire is small:
 *
 *   0 -> rank   SLOTS {jobs, threads}   run up to JOBS runs at a time, THREADS each (0: your share)
 *   rank -> 0   READY {run, status, flags, threads}
 *                                        one per slot: the run that slot ran has ended (RUN,
 *                                        its waitpid STATUS; -1: none yet) and, with
 *                                        STUDY_WANTS_WORK, the slot asks for the next
 *   0 -> rank   WORK "RUN\0LOG\0ARG0\0ARG1\0..."   the answer to a request: run RUN (argv
 *                                        without --threads, which the rank adds) into LOG
 *   0 -> rank   NO_WORK                  the other answer: nothing left, the slot closes
 *   0 -> rank   INTERRUPT                stop your runs (SIGTERM), as rank 0 stops its own
 *   0 -> rank   END                      leave (every slot is closed, or was never opened)
 *
 * Every request is answered exactly once, and a slot that reports without asking (after an
 * interruption) closes; a rank leaves only on END, which rank 0 sends once every slot is
 * closed, so no message is left unreceived at MPI_Finalize (an INTERRUPT that crosses a
 * slot's last report is read, and ignored, before the END behind it). Nobody blocks in a
 * receive: OpenMPI's blocking receive spins on a core, which is the core a run should have,
 * so both sides poll (MPI_Iprobe) between naps, as the pool already polls waitpid. */
#define _POSIX_C_SOURCE 200809L /* stpcpy */
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "study/study_internal.h"

#ifdef CRATER_HAVE_MPI
#include <mpi.h>
#endif

enum { TAG_SLOTS = 1, TAG_READY, TAG_WORK, TAG_NO_WORK, TAG_INTERRUPT, TAG_END };

static struct {
  int launched;           /* started by an MPI launcher, and MPI initialised */
  int rank, size;
  int cores;              /* what this rank may use (study_rank_cores) */
  /* rank 0's books */
  int opened;             /* SLOTS sent */
  int *open;              /* (size) slots of each rank not closed yet */
  int *idle, nidle;       /* ranks (one entry per slot) whose request waits for an answer */
  int *idle_threads;      /* (size) the threads each rank gives a run */
  int interrupted;
} world = {.size = 1};

int crater_study_mpi_built(void) {
#ifdef CRATER_HAVE_MPI
  return 1;
#else
  return 0;
#endif
}

int crater_study_world_begin(int *argc, char ***argv, crater_study_world *out, crater_error *err) {
  int size = 1;
  int rank = crater_launcher_rank(&size);
  memset(out, 0, sizeof *out);
  out->size = 1;
  long online = sysconf(_SC_NPROCESSORS_ONLN);
  world.cores = online < 1 ? 1 : (int)online;
  if (rank < 0) return 0; /* one host: as crater study has always run */
#ifdef CRATER_HAVE_MPI
  (void)err; /* MPI's own errors abort the job (MPI_ERRORS_ARE_FATAL) */
  MPI_Init(argc, argv);
  MPI_Comm_rank(MPI_COMM_WORLD, &world.rank);
  MPI_Comm_size(MPI_COMM_WORLD, &world.size);
  MPI_Comm host;
  int ranks_here = 1;
  if (MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &host) == MPI_SUCCESS) {
    MPI_Comm_size(host, &ranks_here);
    MPI_Comm_free(&host);
  }
  world.cores = crater_rank_cores(ranks_here);
  world.launched = 1;
  out->mpi = 1;
  out->rank = world.rank;
  out->size = world.size;
  return 0;
#else
  (void)argc;
  (void)argv;
  out->rank = rank;
  out->size = size;
  if (size == 1) return 0; /* mpirun -np 1: one process, a one-host study */
  return crater_fail(err, 2,
                     "started by an MPI launcher as rank %d%s, but this crater was built without MPI (CRATER_MPI=OFF, "
                     "or CMake found no MPI): run crater study without mpirun, or rebuild with -DCRATER_MPI=ON",
                     rank, size > 1 ? " of several" : "");
#endif
}

void crater_study_world_end(void) {
#ifdef CRATER_HAVE_MPI
  if (!world.launched) return;
  if (world.rank == 0) study_ranks_release();
  free(world.open);
  free(world.idle);
  free(world.idle_threads);
  world.open = world.idle = world.idle_threads = NULL;
  MPI_Finalize();
  world.launched = 0;
#endif
}

int study_ranks(void) { return world.launched ? world.size : 1; }

int study_rank_cores(void) { return world.cores; }

/* ---------------------------------------------------------------- rank 0 */

#ifdef CRATER_HAVE_MPI

void study_ranks_open(int jobs, int threads) {
  if (study_ranks() < 2 || world.opened) return;
  world.opened = 1;
  world.open = crater_calloc((size_t)world.size, sizeof(int));
  world.idle = crater_calloc((size_t)world.size * (size_t)jobs, sizeof(int));
  world.idle_threads = crater_calloc((size_t)world.size, sizeof(int));
  int slots[2] = {jobs, threads};
  for (int rank = 1; rank < world.size; rank++) {
    world.open[rank] = jobs;
    MPI_Send(slots, 2, MPI_INT, rank, TAG_SLOTS, MPI_COMM_WORLD);
  }
}

int study_ranks_collect(study_rank_report *rep) {
  if (!world.opened) return 0;
  for (;;) {
    int arrived = 0;
    MPI_Status status;
    MPI_Iprobe(MPI_ANY_SOURCE, TAG_READY, MPI_COMM_WORLD, &arrived, &status);
    if (!arrived) return 0;
    int msg[4];
    MPI_Recv(msg, 4, MPI_INT, status.MPI_SOURCE, TAG_READY, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    int rank = status.MPI_SOURCE;
    world.idle_threads[rank] = msg[3];
    if (msg[2] & STUDY_WANTS_WORK) world.idle[world.nidle++] = rank;
    else world.open[rank]--;
    if (msg[0] < 0) continue; /* a first request: nothing ended */
    rep->rank = rank;
    rep->run = msg[0];
    rep->status = msg[1];
    rep->flags = msg[2];
    rep->threads = msg[3];
    return 1;
  }
}

int study_ranks_idle(int *threads) {
  if (!world.nidle) return 0;
  int rank = world.idle[0];
  memmove(world.idle, world.idle + 1, (size_t)--world.nidle * sizeof(int));
  *threads = world.idle_threads[rank];
  return rank;
}

void study_ranks_give(int rank, int run, const char *log, const arg_list *args) {
  char head[32];
  sfmt(head, sizeof head, "%d", run);
  size_t n = strlen(head) + 1 + strlen(log) + 1;
  for (size_t k = 0; k < args->count; k++) n += strlen(args->data[k]) + 1;
  char *buf = crater_alloc(n), *at = buf;
  at = stpcpy(at, head) + 1;
  at = stpcpy(at, log) + 1;
  for (size_t k = 0; k < args->count; k++) at = stpcpy(at, args->data[k]) + 1;
  MPI_Send(buf, (int)n, MPI_CHAR, rank, TAG_WORK, MPI_COMM_WORLD);
  free(buf);
}

void study_ranks_interrupt(void) {
  if (!world.opened || world.interrupted) return;
  world.interrupted = 1;
  for (int rank = 1; rank < world.size; rank++)
    if (world.open[rank] > 0) MPI_Send(NULL, 0, MPI_INT, rank, TAG_INTERRUPT, MPI_COMM_WORLD);
}

void study_ranks_release(void) {
  if (study_ranks() < 2 || world.opened < 0) return;
  /* called when no run is out: every slot's request is answered "nothing left"; a study
   * that ended before handing out a run (an error, or nothing to do) opened none */
  while (world.opened) {
    int threads, rank;
    while ((rank = study_ranks_idle(&threads)) > 0) {
      MPI_Send(NULL, 0, MPI_INT, rank, TAG_NO_WORK, MPI_COMM_WORLD);
      world.open[rank]--;
    }
    int open = 0;
    for (int r = 1; r < world.size; r++) open += world.open[r];
    if (!open) break;
    study_rank_report rep;
    while (study_ranks_collect(&rep)) {
    } /* a late report would be a run still out: it cannot be, see pool.c */
    study_nap(0.05);
  }
  world.opened = -1;
  for (int rank = 1; rank < world.size; rank++) MPI_Send(NULL, 0, MPI_INT, rank, TAG_END, MPI_COMM_WORLD);
}

/* ---------------------------------------------------------------- the other ranks */

int study_order_next(study_order *o) {
  memset(o, 0, sizeof *o);
  int arrived = 0;
  MPI_Status status;
  MPI_Iprobe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &arrived, &status);
  if (!arrived) return 0;
  int count = 0;
  MPI_Get_count(&status, MPI_CHAR, &count);
  o->kind = status.MPI_TAG;
  if (o->kind == TAG_SLOTS) {
    int slots[2];
    MPI_Recv(slots, 2, MPI_INT, 0, TAG_SLOTS, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    o->jobs = slots[0];
    o->threads = slots[1];
    o->kind = STUDY_ORDER_SLOTS;
    return 1;
  }
  if (o->kind != TAG_WORK) {
    MPI_Recv(NULL, 0, MPI_INT, 0, o->kind, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    o->kind = o->kind == TAG_NO_WORK ? STUDY_ORDER_NO_WORK : o->kind == TAG_INTERRUPT ? STUDY_ORDER_INTERRUPT : STUDY_ORDER_END;
    return 1;
  }
  char *buf = crater_alloc((size_t)count + 1);
  MPI_Recv(buf, count, MPI_CHAR, 0, TAG_WORK, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  buf[count] = 0;
  o->kind = STUDY_ORDER_WORK;
  o->run = atoi(buf);
  const char *at = buf + strlen(buf) + 1, *end = buf + count;
  o->log = crater_strdup(at < end ? at : "");
  for (at += strlen(at) + 1; at < end; at += strlen(at) + 1) crater_array_push(o->args, crater_strdup(at));
  free(buf);
  return 1;
}

void study_report(int run, int status, int flags, int threads) {
  int msg[4] = {run, status, flags, threads};
  MPI_Send(msg, 4, MPI_INT, 0, TAG_READY, MPI_COMM_WORLD);
}

#else /* one host: no other rank to talk to */

void study_ranks_open(int jobs, int threads) { (void)jobs, (void)threads; }
int study_ranks_collect(study_rank_report *rep) { return (void)rep, 0; }
int study_ranks_idle(int *threads) { return (void)threads, 0; }
void study_ranks_give(int rank, int run, const char *log, const arg_list *args) { (void)rank, (void)run, (void)log, (void)args; }
void study_ranks_interrupt(void) {}
void study_ranks_release(void) {}
int study_order_next(study_order *o) { return (void)o, 0; }
void study_report(int run, int status, int flags, int threads) { (void)run, (void)status, (void)flags, (void)threads; }

#endif
