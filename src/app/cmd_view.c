/* crater view DIR [--port P] [--bind ADDR]: serve a run to a browser until interrupted. */
#define _POSIX_C_SOURCE 200809L
#include <signal.h>
#include <stdio.h>
#include <string.h>

#include "app/cli.h"
#include "app/commands.h"
#ifdef CRATER_HAVE_VIEW
#include "view/viewer.h"
#endif

static void usage(FILE *out) {
  fprintf(out,
          "usage: crater view DIR [--port P] [--bind ADDR] [--log]\n\n"
          "Serves the run directory DIR (finished or still running) to a browser: orbit and zoom\n"
          "the bed, scrub and play through the output steps, colour by generation, stress,\n"
          "criticality, speed or displacement, cut the bed open, show only fragments, click a\n"
          "particle for its data, and see the crater depth and impact stress plots.\n"
          "DIR is only read, never written.\n\n"
          "  --port P     TCP port (default 8080; 0 picks any free port)\n"
          "  --bind ADDR  numeric address to listen on (default 127.0.0.1: this machine only;\n"
          "               0.0.0.0 or :: open it to the network: anyone who reaches it sees the run)\n"
          "  --log        one line per request on stderr\n\n"
          "Prints the URL to open, then serves until Ctrl-C.\n");
}

int cmd_view(int argc, char **argv) {
  const char *dir = NULL, *bind = "127.0.0.1";
  int64_t port = 8080;
  int log = 0;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
      usage(stdout);
      return 0;
    } else if (!strcmp(a, "--port")) {
      const char *v = cli_value("view", argc, argv, &i);
      if (!v || cli_int("view", "--port", v, 0, 65535, &port) != 0) return 2;
    } else if (!strcmp(a, "--bind")) {
      if (!(bind = cli_value("view", argc, argv, &i))) return 2;
    } else if (!strcmp(a, "--log")) {
      log = 1;
    } else if (a[0] == '-' && a[1]) {
      fprintf(stderr, "crater view: unknown option '%s' (crater view --help lists them)\n", a);
      return 2;
    } else if (dir) {
      fprintf(stderr, "crater view: one run directory only ('%s' and '%s')\n", dir, a);
      return 2;
    } else {
      dir = a;
    }
  }
  if (!dir) {
    usage(stderr);
    return 2;
  }
#ifndef CRATER_HAVE_VIEW
  (void)bind;
  (void)log;
  fprintf(stderr, "crater view: this build has no renderer (OSMesa was not found)\n");
  return 1;
#else
  /* wait for Ctrl-C or a stop signal in this thread; the server's threads never see them */
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &stop_signals, NULL);
  signal(SIGPIPE, SIG_IGN);

  crater_viewer_options opt = crater_viewer_default_options();
  opt.dir = dir;
  opt.bind = bind;
  opt.port = (int)port;
  opt.log = log;
  crater_error err = {0};
  crater_viewer *v = crater_viewer_start(&opt, &err);
  if (!v) {
    fprintf(stderr, "crater view: %s\n", err.msg);
    return err.code == 2 ? 2 : 1;
  }
  printf("crater view: serving %s at %s\n", dir, crater_viewer_url(v));
  if (strcmp(bind, "127.0.0.1") && strcmp(bind, "::1") && strncmp(bind, "127.", 4))
    printf("crater view: listening on %s: other machines can reach it\n", bind);
  printf("crater view: Ctrl-C stops\n");
  fflush(stdout);
  int sig = 0;
  sigwait(&stop_signals, &sig);
  crater_viewer_stop(v);
  fprintf(stderr, "crater view: stopped\n");
  return 0;
#endif
}
