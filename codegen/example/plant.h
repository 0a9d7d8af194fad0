/* A simple quadrotor model for the example and the benchmarks: the plant (31)-(34) of the
 * paper without disturbances, diagonal inertia, explicit Euler.  Header-only (static functions). */
#ifndef FXT_EXAMPLE_PLANT_H
#define FXT_EXAMPLE_PLANT_H

#include <math.h>

#include "fxt.h"

#if FXT_REAL_IS_FLOAT
#define SQRT sqrtf
#else
#define SQRT sqrt
#endif

typedef struct {
    fxt_real p[3], v[3], q[4], w[3];
} body;

/* v = R(q) e3 for a unit quaternion q = (eta, eps) */
static void body_z(const fxt_real q[4], fxt_real z[3])
{
    z[0] = 2 * (q[1] * q[3] + q[0] * q[2]);
    z[1] = 2 * (q[2] * q[3] - q[0] * q[1]);
    z[2] = q[0] * q[0] - q[1] * q[1] - q[2] * q[2] + q[3] * q[3];
}

static void plant_euler(body *b, const fxt_quav_params *P, const fxt_quav_command *u, fxt_real h)
{
    fxt_real z[3], qd[4], n, Jw[3], wd[3];
    const fxt_real J[3] = {P->inertia[0], P->inertia[4], P->inertia[8]};
    int i;
    body_z(b->q, z);
    for (i = 0; i < 3; ++i) {
        b->p[i] += h * b->v[i];
        b->v[i] += h * (u->thrust / P->mass * z[i] - (i == 2 ? P->gravity : 0));
    }
    /* q' = 1/2 q * (0, w) */
    qd[0] = -(b->q[1] * b->w[0] + b->q[2] * b->w[1] + b->q[3] * b->w[2]) / 2;
    qd[1] = (b->q[0] * b->w[0] + b->q[2] * b->w[2] - b->q[3] * b->w[1]) / 2;
    qd[2] = (b->q[0] * b->w[1] + b->q[3] * b->w[0] - b->q[1] * b->w[2]) / 2;
    qd[3] = (b->q[0] * b->w[2] + b->q[1] * b->w[1] - b->q[2] * b->w[0]) / 2;
    for (i = 0; i < 4; ++i) {
        b->q[i] += h * qd[i];
    }
    n = SQRT(b->q[0] * b->q[0] + b->q[1] * b->q[1] + b->q[2] * b->q[2] + b->q[3] * b->q[3]);
    for (i = 0; i < 4; ++i) {
        b->q[i] /= n;
    }
    /* J w' = tau - w x (J w) */
    for (i = 0; i < 3; ++i) {
        Jw[i] = J[i] * b->w[i];
    }
    wd[0] = (u->torque[0] - (b->w[1] * Jw[2] - b->w[2] * Jw[1])) / J[0];
    wd[1] = (u->torque[1] - (b->w[2] * Jw[0] - b->w[0] * Jw[2])) / J[1];
    wd[2] = (u->torque[2] - (b->w[0] * Jw[1] - b->w[1] * Jw[0])) / J[2];
    for (i = 0; i < 3; ++i) {
        b->w[i] += h * wd[i];
    }
}

/* the measurement a perfect sensor gives for body b */
static void plant_measure(const body *b, fxt_quav_measurement *y)
{
    int i;
    for (i = 0; i < 3; ++i) {
        y->p[i] = b->p[i];
        y->v[i] = b->v[i];
        y->omega[i] = b->w[i];
    }
    for (i = 0; i < 4; ++i) {
        y->q[i] = b->q[i];
    }
}

#endif
