/* One figure style across the commands: the shared slip/torsion colours (cli/util.h:
 * TORSIO_COLOR_SLIP #d62728, TORSIO_COLOR_TORSION #1f5fbf) in `torsio plot`, `torsio detect --plot`
 * and `torsio modes --plot`, and legends (keys) right of the plotting area, never over the data:
 * the panels end at 0.80 of the page width (cli/plot.c), so every key entry must start beyond it.
 * Checked on the SVG gnuplot writes (colours as "rgb(R, G, B)", text placed by translate(x,y)). */
#include "check.h"
#include "cli_common.h"

static char svg[1 << 22];

/* The SVG's page width from its header, 0 if not found. */
static double page_width(void)
{
    const char *w = strstr(svg, "width=\"");
    return w ? atof(w + 7) : 0.0;
}

/* x of the text element showing label (a key entry), -1 if absent. */
static double key_x(const char *label)
{
    char needle[200];
    snprintf(needle, sizeof needle, ">%s</tspan>", label);
    const char *hit = strstr(svg, needle);
    if (!hit)
        return -1.0;
    const char *t = NULL;
    for (const char *p = svg; (p = strstr(p, "translate(")) && p < hit; p++)
        t = p;
    return t ? atof(t + 10) : -1.0;
}

static void load(const char *name) { cli_slurp(name, svg, sizeof svg); }

static void keys_outside(const char *fig, const char *const *labels, int n)
{
    double w = page_width();
    CHECK(w > 100.0, "%s: page width %g", fig, w);
    for (int k = 0; k < n; k++) {
        double x = key_x(labels[k]);
        CHECK(x > 0.80 * w, "%s: key entry '%s' at x %.1f, inside the panels (right edge %.1f)",
              fig, labels[k], x, 0.80 * w);
    }
}

int main(void)
{
    if (cli_mkdir("figstyle") != 0)
        return 1;
    const char *slip = "rgb(214,  39,  40)", *torsion = "rgb( 31,  95, 191)";
    int rc = cli_exec(NULL, "sim --level 0.25 --duration 11 --seed 1 -o p.flac");
    CHECK(rc == 0, "sim: %s", cli_errtxt);

    rc = cli_exec(NULL, "plot p.flac -o p.svg");
    CHECK(rc == 0, "plot: %s", cli_errtxt);
    load("p.svg");
    CHECK(strstr(svg, slip) != NULL, "plot: the slip label is not in the shared slip colour");
    CHECK(strstr(svg, torsion) != NULL, "plot: the torsion label is not in the shared colour");
    static const char *const plot_keys[] = {"slip label", "torsion label"};
    keys_outside("plot", plot_keys, 2);

    rc = cli_exec(NULL, "detect p.flac --plot d.svg --quiet");
    CHECK(rc == 0, "detect --plot: %s", cli_errtxt);
    load("d.svg");
    CHECK(strstr(svg, slip) != NULL, "detect --plot: no shared slip colour");
    CHECK(strstr(svg, torsion) != NULL, "detect --plot: no shared torsion colour");
    static const char *const detect_keys[] = {"torsion flag", "slip label (top)",
                                              "torsion label (top)"};
    keys_outside("detect --plot", detect_keys, 3);

    rc = cli_exec(NULL, "modes --sweep damping --plot m.svg");
    CHECK(rc == 0, "modes --plot: %s", cli_errtxt);
    load("m.svg");
    CHECK(strstr(svg, torsion) != NULL,
          "modes --plot: the wheelset mode not in the torsion colour");

    cli_rmdir();
    return check_report();
}
