/* Placeholder until the streaming detector's command lands: it says so and fails. */
#include "commands.h"
#include "util.h"

int torsio_cmd_detect(int argc, char **argv)
{
    (void)argc;
    torsio_err(argv[0], "not built yet in this version");
    return 1;
}
