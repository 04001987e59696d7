/* The progress bar (cli/progress.h): silent when its stream is not a terminal (a file, a pipe:
 * CI logs stay clean) and for the first second; on a terminal (a pseudo-terminal here) it draws
 * the count, the rate and the ETA in place and clears its line at the end; the text format gives
 * the right rate and ETA. */
#define _XOPEN_SOURCE 700
#include "check.h"
#include "progress.h"

#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static void sleep_s(double s)
{
    struct timespec ts = {(time_t)s, (long)((s - (double)(time_t)s) * 1e9)};
    nanosleep(&ts, NULL);
}

int main(void)
{
    char line[256];
    torsio_progress_format(line, sizeof line, "demo", "runs", 3, 12, 6.0);
    CHECK(strstr(line, "3/12 runs") && strstr(line, "0.5 runs/s") && strstr(line, "ETA 18 s"),
          "format: %s", line);
    CHECK(strstr(line, "[########......................]") != NULL, "bar 3/12 of 30: %s", line);
    torsio_progress_format(line, sizeof line, "x", "traces", 10, 1000, 5.0);
    CHECK(strstr(line, "ETA 8 min 15 s") != NULL, "minutes: %s", line);
    torsio_progress_format(line, sizeof line, "x", "traces", 0, 10, 1.0);
    CHECK(strstr(line, "ETA ?") != NULL, "no rate yet: %s", line);

    /* Not a terminal: nothing written, even after the delay. */
    FILE *f = tmpfile();
    torsio_progress p;
    torsio_progress_start(&p, f, "t", "items", 4, 0);
    p.delay = 0.0;
    for (int k = 0; k < 4; k++)
        torsio_progress_add(&p, 1);
    torsio_progress_end(&p);
    fflush(f);
    CHECK(ftell(f) == 0, "wrote %ld bytes to a file", ftell(f));
    fclose(f);

    /* A pseudo-terminal. */
    int master = posix_openpt(O_RDWR | O_NOCTTY);
    if (master < 0 || grantpt(master) != 0 || unlockpt(master) != 0) {
        printf("no pseudo-terminal here: terminal checks skipped\n");
        return check_report();
    }
    int slave = open(ptsname(master), O_RDWR | O_NOCTTY);
    FILE *tty = fdopen(slave, "w");
    CHECK(tty && isatty(slave), "pty slave is a terminal");
    fcntl(master, F_SETFL, O_NONBLOCK);

    /* Quiet on a terminal, and silent during the first second. */
    torsio_progress_start(&p, tty, "t", "items", 4, 1);
    p.delay = 0.0;
    torsio_progress_add(&p, 1);
    torsio_progress_end(&p);
    torsio_progress_start(&p, tty, "t", "items", 4, 0);
    torsio_progress_add(&p, 1); /* within the first second */
    torsio_progress_end(&p);
    char buf[4096];
    ssize_t n = read(master, buf, sizeof buf);
    CHECK(n <= 0, "quiet or early bar wrote %zd bytes", n);

    torsio_progress_start(&p, tty, "sim", "runs", 4, 0);
    p.delay = 0.05;
    sleep_s(0.1);
    torsio_progress_add(&p, 1);
    sleep_s(0.15);
    torsio_progress_add(&p, 1);
    torsio_progress_end(&p);
    sleep_s(0.05);
    n = read(master, buf, sizeof buf - 1);
    buf[n > 0 ? n : 0] = '\0';
    CHECK(n > 0 && strstr(buf, "sim [") && strstr(buf, "2/4 runs") && strstr(buf, "runs/s") &&
              strstr(buf, "ETA"),
          "terminal bar: %zd bytes: %s", n, buf);
    CHECK(n > 4 && strcmp(buf + n - 4, "\r\033[K") == 0, "the bar's line is cleared at the end");
    fclose(tty);
    close(master);
    return check_report();
}
