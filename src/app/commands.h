/* One function per subcommand; main.c dispatches. Each returns the exit status:
 * 0 success, 1 runtime failure, 2 bad input or usage. */
#ifndef CRATER_COMMANDS_H
#define CRATER_COMMANDS_H

int cmd_run(int argc, char **argv);
int cmd_check(int argc, char **argv);
int cmd_render(int argc, char **argv);
int cmd_imgdiff(int argc, char **argv);
int cmd_bench(int argc, char **argv);
int cmd_study(int argc, char **argv);
int cmd_view(int argc, char **argv);

#endif
