/* Placeholder until the simulator lands: the subcommands say so and fail. */
#include "commands.h"
#include "util.h"

static int missing(const char *name)
{
    torsio_err(name, "not built yet in this version");
    return 1;
}
int torsio_cmd_sim(int argc, char **argv)
{
    (void)argc;
    return missing(argv[0]);
}
int torsio_cmd_plot(int argc, char **argv)
{
    (void)argc;
    return missing(argv[0]);
}
int torsio_cmd_demo(int argc, char **argv)
{
    (void)argc;
    return missing(argv[0]);
}
