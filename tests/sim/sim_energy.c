/* Energy balance of the mechanical chain: the work of the motor's air-gap torque equals the change
 * of kinetic and strain energy plus what the dampers dissipate (plus, with contact, what goes
 * through the wheels to the rail). Runs: (a) no contact, field-oriented motor, demand ramp and an
 * initial axle twist so that every element works; (b) the seed's contact with wheel-load
 * variation. Tolerance: 0.1 % of the motor work. */
#include "check.h"
#include "sim_common.h"
#include "torsio/drive.h"

static void balance(const torsio_sim_result *r, const char *what)
{
    const torsio_sim_energy *e = &r->energy;
    double out = e->stored_end - e->stored_start + e->dissipated + e->contact;
    printf("%s: motor work %.6g J, stored %+.6g J, dissipated %.6g J, contact %.6g J, "
           "residual %.3g %%\n",
           what, e->work_motor, e->stored_end - e->stored_start, e->dissipated, e->contact,
           100.0 * (e->work_motor - out) / e->work_motor);
    CHECK(fabs(e->work_motor - out) <= 1e-3 * fabs(e->work_motor), "%s: %.6g J in, %.6g J out",
          what, e->work_motor, out);
    CHECK(e->dissipated > 0.0, "%s: nothing dissipated", what);
}

int main(void)
{
    torsio_drive d;
    torsio_drive_default(&d);
    torsio_scenario sc;
    bare_scenario(&sc, 8000.0, 3.0);
    sc.M_start = 2000.0;
    sc.motor = TORSIO_SIM_MOTOR_FOC;
    sc.axle_twist0 = 5e-4;
    sc.energy = 1;
    torsio_sim_result *r = run_or_die(&d, &sc);
    balance(r, "no contact");
    CHECK(r->energy.contact == 0.0, "contact work without contact: %g", r->energy.contact);
    torsio_sim_result_free(r);

    torsio_scenario_default(&sc);
    sc.duration = 3.0;
    sc.energy = 1;
    r = run_or_die(&d, &sc);
    balance(r, "seed contact");
    torsio_sim_result_free(r);
    return check_report();
}
