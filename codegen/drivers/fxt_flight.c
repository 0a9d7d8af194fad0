/* Long-flight driver for the generated C code: a closed-loop flight of N control periods, with the
 * controller's state printed at checkpoints.  Host only: the vehicle is integrated in double
 * precision whatever the precision of the library, so that a float and a double build fly the same
 * vehicle and differ only by their controller.
 *
 *   fxt_flight N K RATE     N steps at RATE Hz (dt = (fxt_real)(1.0 / RATE)), K checkpoints (K divides N)
 *
 * The vehicle: the plant (31)-(34) of the paper without disturbances (the mass, gravity and the
 * diagonal of the inertia of the scenario's parameters), explicit Euler with 10 substeps per
 * period, the command held over the period.  The reference: p_d = (0.4 sin(2 pi tau/3),
 * 0.6 sin(2 pi tau/6), 0.4) m (the lemniscate of the paper's Section IV at a constant height) with
 * its exact v_d and a_d, psi_d = 0, tau = k / RATE computed afresh at every step (not accumulated).
 * The vehicle starts on the reference, level and at rest.
 *
 * Output: for k = 0, N/K, 2N/K, ..., N one line
 *     "0 <state[S]> <command[C]> <p[3]> <max_err>"
 * with the controller state after k steps, the command of the k-th step (zeros at k = 0), the
 * vehicle position after k periods and the largest position error |p - p_d| at the control
 * instants since the previous checkpoint, all printed with %.17g (a float converted to double
 * first: every value reads back exactly).  Exit status 0; 1 on a bad argument or a step that did
 * not return FXT_OK.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fxt.h"

typedef struct {
    double p[3], v[3], q[4], w[3];
} vehicle;

static void reference(double tau, fxt_quav_setpoint *r, double p[3])
{
    const double pi = 3.14159265358979323846;
    const double w0 = 2 * pi / 3, w1 = 2 * pi / 6;
    p[0] = 0.4 * sin(w0 * tau);
    p[1] = 0.6 * sin(w1 * tau);
    p[2] = 0.4;
    r->p_d[0] = (fxt_real)p[0];
    r->p_d[1] = (fxt_real)p[1];
    r->p_d[2] = (fxt_real)p[2];
    r->v_d[0] = (fxt_real)(0.4 * w0 * cos(w0 * tau));
    r->v_d[1] = (fxt_real)(0.6 * w1 * cos(w1 * tau));
    r->v_d[2] = (fxt_real)0;
    r->a_d[0] = (fxt_real)(-0.4 * w0 * w0 * sin(w0 * tau));
    r->a_d[1] = (fxt_real)(-0.6 * w1 * w1 * sin(w1 * tau));
    r->a_d[2] = (fxt_real)0;
    r->psi_d = (fxt_real)0;
    r->psi_d_dot = (fxt_real)0;
}

/* one explicit Euler step of (31)-(34) for thrust f along body z and body torque tq */
static void euler(vehicle *b, double m, double g, const double J[3], double f, const double tq[3], double h)
{
    double z[3], qd[4], n, Jw[3];
    const double *q = b->q, *w = b->w;
    int i;
    z[0] = 2 * (q[1] * q[3] + q[0] * q[2]);
    z[1] = 2 * (q[2] * q[3] - q[0] * q[1]);
    z[2] = q[0] * q[0] - q[1] * q[1] - q[2] * q[2] + q[3] * q[3];
    for (i = 0; i < 3; ++i) {
        b->p[i] += h * b->v[i];
        b->v[i] += h * (f / m * z[i] - (i == 2 ? g : 0));
        Jw[i] = J[i] * w[i];
    }
    qd[0] = -(q[1] * w[0] + q[2] * w[1] + q[3] * w[2]) / 2;
    qd[1] = (q[0] * w[0] + q[2] * w[2] - q[3] * w[1]) / 2;
    qd[2] = (q[0] * w[1] + q[3] * w[0] - q[1] * w[2]) / 2;
    qd[3] = (q[0] * w[2] + q[1] * w[1] - q[2] * w[0]) / 2;
    b->w[0] += h * (tq[0] - (w[1] * Jw[2] - w[2] * Jw[1])) / J[0];
    b->w[1] += h * (tq[1] - (w[2] * Jw[0] - w[0] * Jw[2])) / J[1];
    b->w[2] += h * (tq[2] - (w[0] * Jw[1] - w[1] * Jw[0])) / J[2];
    for (i = 0; i < 4; ++i) {
        b->q[i] += h * qd[i];
    }
    n = sqrt(b->q[0] * b->q[0] + b->q[1] * b->q[1] + b->q[2] * b->q[2] + b->q[3] * b->q[3]);
    for (i = 0; i < 4; ++i) {
        b->q[i] /= n;
    }
}

static void put_reals(const fxt_real *v, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        printf(" %.17g", (double)v[i]);
    }
}

int main(int argc, char **argv)
{
    const int substeps = 10;
    fxt_quav_params prm;
    fxt_quav_state x;
    fxt_quav_setpoint r;
    fxt_quav_measurement y;
    fxt_quav_command u;
    fxt_real s[FXT_QUAV_STATE_N], c[FXT_QUAV_COMMAND_N];
    vehicle b;
    double pd[3], J[3], tq[3], err_max = 0, rate, m, g;
    long n, every, k;
    fxt_real dt;
    int kk, i, j;
    if (argc != 4 || (n = atol(argv[1])) < 1 || (kk = atoi(argv[2])) < 1 || n % kk != 0 ||
        !((rate = atof(argv[3])) > 0)) {
        printf("usage: fxt_flight N K RATE (K divides N)\n");
        return 1;
    }
    every = n / kk;
    dt = (fxt_real)(1.0 / rate);
    if (fxt_quav_init(&prm, &x) != FXT_OK) {
        printf("init failed\n");
        return 1;
    }
    m = prm.mass;
    g = prm.gravity;
    J[0] = prm.inertia[0];
    J[1] = prm.inertia[4];
    J[2] = prm.inertia[8];
    memset(&u, 0, sizeof u);
    memset(&b, 0, sizeof b);
    reference(0.0, &r, b.p);
    b.v[0] = r.v_d[0];
    b.v[1] = r.v_d[1];
    b.q[0] = 1;
    for (k = 0; k <= n; ++k) {
        double tau = (double)k / rate, e = 0;
        reference(tau, &r, pd);
        for (i = 0; i < 3; ++i) {
            e += (b.p[i] - pd[i]) * (b.p[i] - pd[i]);
        }
        err_max = sqrt(e) > err_max ? sqrt(e) : err_max;
        if (k % every == 0) {
            fxt_quav_state_pack(&x, s);
            fxt_quav_command_pack(&u, c);
            printf("0");
            put_reals(s, FXT_QUAV_STATE_N);
            put_reals(c, FXT_QUAV_COMMAND_N);
            printf(" %.17g %.17g %.17g %.17g\n", b.p[0], b.p[1], b.p[2], err_max);
            err_max = 0;
        }
        if (k == n) {
            break;
        }
        for (i = 0; i < 3; ++i) {
            y.p[i] = (fxt_real)b.p[i];
            y.v[i] = (fxt_real)b.v[i];
            y.omega[i] = (fxt_real)b.w[i];
        }
        for (i = 0; i < 4; ++i) {
            y.q[i] = (fxt_real)b.q[i];
        }
        if (fxt_quav_step(&prm, &x, &r, &y, dt, &u) != FXT_OK) {
            printf("step %ld failed\n", k);
            return 1;
        }
        for (i = 0; i < 3; ++i) {
            tq[i] = u.torque[i];
        }
        for (j = 0; j < substeps; ++j) {
            euler(&b, m, g, J, u.thrust, tq, 1.0 / rate / substeps);
        }
    }
    return 0;
}
