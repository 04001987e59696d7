/* Placeholder until the accuracy/latency bench lands: the subcommand says so and fails. */
#include "commands.h"
#include "util.h"

int torsio_cmd_bench(int argc, char **argv)
{
    (void)argc;
    torsio_err(argv[0], "not built yet in this version");
    return 1;
}
