/* -j N on the commands that run simulations in parallel (demo, plot --family): the results do
 * not depend on N (the demo's report is identical apart from wall-clock times), and a bad N is a
 * usage error. */
#define _POSIX_C_SOURCE 200809L
#include "check.h"
#include "cli_common.h"

/* The report without the wall-clock columns ("sim time", "in X s of integration"). */
static void strip_times(char *s)
{
    static char in[1 << 17];
    snprintf(in, sizeof in, "%s", s);
    char *out = s, *save = NULL;
    for (char *line = strtok_r(in, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
        char buf[1024];
        snprintf(buf, sizeof buf, "%s", line);
        char *t = strstr(buf, "s simulated in");
        if (t)
            *t = '\0';
        /* table rows end in the run's wall time */
        size_t n = strlen(buf);
        if (n > 6 && (buf[0] == '0' || buf[0] == '1') && buf[1] == '.') {
            char *sp = strrchr(buf, ' ');
            if (sp)
                *sp = '\0';
        }
        out += sprintf(out, "%s\n", buf);
    }
}

int main(void)
{
    if (cli_mkdir("jobs") != 0)
        return 1;
    static char one[1 << 17];
    int rc = cli_exec(NULL, "demo --no-plots -j 1");
    CHECK(rc == 0, "demo -j 1: %s", cli_errtxt);
    snprintf(one, sizeof one, "%s", cli_out);
    strip_times(one);
    rc = cli_exec(NULL, "demo --no-plots --jobs=3");
    CHECK(rc == 0, "demo -j 3: %s", cli_errtxt);
    strip_times(cli_out);
    CHECK(strcmp(one, cli_out) == 0 && strlen(one) > 500, "demo -j 1 and -j 3 differ:\n%s\n---\n%s",
          one, cli_out);
    CHECK(!cli_errtxt[0] || !strstr(cli_errtxt, "ETA"), "a progress bar off a terminal: %s",
          cli_errtxt);
    CHECK(cli_exec(NULL, "demo -j 0") == 2 && strstr(cli_errtxt, "-j"), "-j 0: %s", cli_errtxt);
    CHECK(cli_exec(NULL, "demo -j 2x") == 2, "-j 2x");
    CHECK(cli_exec(NULL, "plot --family -j -1 -o f.png") == 2, "plot -j -1");
    CHECK(cli_exec(NULL, "plot --family -j1 --seed 2 -o f1.png") == 0, "plot -j1: %s", cli_errtxt);
    cli_rmdir();
    return check_report();
}
