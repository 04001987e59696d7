/* A drive whose hollow-shaft mode lies close above the wheelset mode (docs/model.md §6.1): the
 * default drive with a heavy hollow shaft (J_HS 40 kg m^2) on stiff clutches (3.2 MN m/rad) and a
 * stiffer axle (12 MN m/rad), 59.1 / 70.3 Hz with new wheels; wear moves the wheelset frequency
 * into the hollow-shaft mode (an avoided crossing near wear 0.19). Header only. */
#ifndef TORSIO_TEST_DRIVE_VEER_H
#define TORSIO_TEST_DRIVE_VEER_H

#include "torsio/drive.h"

static inline void drive_veer(double wear, torsio_drive *d)
{
    torsio_drive n;
    torsio_drive_default(&n);
    n.J_HS = 40.0;
    n.c_Cr = n.c_Cl = 3.2e6;
    n.c_S = 1.2e7;
    torsio_drive_at_wear(&n, wear, d);
}

#endif
