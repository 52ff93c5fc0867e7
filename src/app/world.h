/* How a command's process runs: alone, or as one rank of a bed split over the ranks of an MPI
 * launch (crater bench, crater run under mpirun). */
#ifndef CRATER_APP_WORLD_H
#define CRATER_APP_WORLD_H

typedef struct cli_world {
  int split;         /* 1: started by an MPI launcher, MPI initialised, the bed split over the ranks */
  int rank, ranks;
} cli_world;

/* Starts MPI under a launcher (a build with MPI). Returns 0, or 2 with a message naming the
 * command when started by one with several ranks but built without MPI. */
int cli_world_begin(cli_world *w, const char *command);
/* Every rank's exit status becomes the worst of them, and MPI ends. */
int cli_world_end(const cli_world *w, int status);
/* The threads a rank steps with when --threads does not say: its share of its host's cores
 * (0 alone: all of them). */
int cli_world_threads(const cli_world *w);

#endif
