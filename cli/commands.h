/* The torsio subcommands. Each takes the arguments after "torsio" (argv[0] is the subcommand's
 * name) and returns the process exit status: 0 success, 1 failure of the work, 2 usage error. */
#ifndef TORSIO_COMMANDS_H
#define TORSIO_COMMANDS_H

int torsio_cmd_modes(int argc, char **argv);   /* cli/cmd_modes.c */
int torsio_cmd_detect(int argc, char **argv);  /* cli/cmd_detect.c */
int torsio_cmd_sim(int argc, char **argv);     /* cli/cmd_sim.c */
int torsio_cmd_plot(int argc, char **argv);    /* cli/cmd_plot.c */
int torsio_cmd_demo(int argc, char **argv);    /* cli/cmd_demo.c */
int torsio_cmd_bench(int argc, char **argv);   /* cli/cmd_bench.c */
int torsio_cmd_dataset(int argc, char **argv); /* cli/cmd_dataset.c */
int torsio_cmd_export(int argc, char **argv);  /* cli/cmd_export.c */

#endif
