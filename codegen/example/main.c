/* Example: fly the generated controller against a simple quadrotor model.
 *
 * Builds against either generated/double or generated/float (same API, fxt_real is the
 * type), on the host or on the Cortex-M4F (QEMU mps2-an386); see codegen/Makefile.
 *
 * The model (plant.h) is the plant (31)-(34) of the paper without disturbances, diagonal
 * inertia, integrated with explicit Euler substeps.  The vehicle starts 0.5 m off the setpoint; the
 * program prints the position error (in mm, as integers: no floating-point printf needed on
 * the target) and exits 0 if the error has shrunk below 5 cm after 4 s.
 */
#include <stdio.h>
#include <string.h>

#include "fxt.h"

#include "plant.h"

static long millimetres(fxt_real x)
{
    return (long)(x * 1000);
}

int main(void)
{
    fxt_quav_params params;
    fxt_quav_state state;
    fxt_quav_setpoint sp;
    fxt_quav_measurement y;
    fxt_quav_command u;
    body b;
    const fxt_real dt = 1 / FXT_QUAV_CONTROL_RATE_HZ; /* s */
    const int substeps = 10;
    const long steps = (long)(4 * FXT_QUAV_CONTROL_RATE_HZ); /* 4 s */
    long k;
    int s, status;
    fxt_real err = 0;

    status = fxt_quav_init(&params, &state);
    if (status != FXT_OK) {
        printf("fxt_quav_init failed: %d\n", status);
        return 1;
    }
    memset(&sp, 0, sizeof sp); /* hover at the origin, yaw 0 */
    memset(&b, 0, sizeof b);
    b.p[0] = (fxt_real)0.3;
    b.p[1] = (fxt_real)-0.3;
    b.p[2] = (fxt_real)0.2;
    b.q[0] = 1;
    printf("fxt example (%s, scenario %s): t_ms  error_mm  thrust_mN  status\n", FXT_PRECISION, FXT_SCENARIO);
    for (k = 0; k <= steps; ++k) {
        plant_measure(&b, &y);
        status = fxt_quav_step(&params, &state, &sp, &y, dt, &u);
        err = SQRT(u.e_p[0] * u.e_p[0] + u.e_p[1] * u.e_p[1] + u.e_p[2] * u.e_p[2]);
        if (k % 500 == 0 || status != FXT_OK) {
            printf("%6ld %9ld %10ld %7d\n", k, millimetres(err), millimetres(u.thrust), status);
        }
        if (status != FXT_OK) {
            return 1;
        }
        for (s = 0; s < substeps; ++s) {
            plant_euler(&b, &params, &u, dt / (fxt_real)substeps);
        }
    }
    printf("final position error %ld mm: %s\n", millimetres(err), err < (fxt_real)0.05 ? "OK" : "NOT CONVERGED");
    return err < (fxt_real)0.05 ? 0 : 2;
}
