/* Consumer of the installed library: the embedded drive's wheelset mode, printed and checked. */
#include <math.h>
#include <stdio.h>
#include <torsio/modes.h>

int main(void)
{
    torsio_drive d;
    torsio_drive_default(&d);
    torsio_modes m;
    if (torsio_modes_compute(&d, NULL, &m, NULL, 0) != 0 || m.wheelset < 0)
        return 1;
    double f = m.mode[m.wheelset].freq;
    printf("torsio %s consumer: wheelset mode %.2f Hz\n", TORSIO_VERSION_STRING, f);
    return fabs(f - 52.9) < 0.6 ? 0 : 1;
}
