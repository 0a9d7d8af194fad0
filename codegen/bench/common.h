/* Shared set-up of the benchmarks: representative inputs.
 *
 * fxt_bench_setup records FXT_BENCH_LEN measurements of a closed-loop flight (the example's
 * model, plant.h: 0.47 m initial error converging to hover at the control rate, i.e. the
 * transient and the sliding regime) and fxt_bench_step replays them into the controller,
 * so that only fxt_quav_step is timed/counted.  (A constant measurement would drive the
 * controller into an unrepresentative wound-up state full of subnormal numbers, which are
 * ~100x slower on x86.)  The controller is reset at the start of every replay pass. */
#ifndef FXT_BENCH_COMMON_H
#define FXT_BENCH_COMMON_H

#include <string.h>

#include "fxt.h"
#include "../example/plant.h"

#ifndef FXT_BENCH_LEN
#define FXT_BENCH_LEN 2000
#endif

/* FXT_BENCH_EDIT: a parameter (k_eps) is edited before every step, alternating between its value and 0.1%
 * more, so that every step checks the parameters in full (the worst case of the run-time check) */
/* FXT_BENCH_MIX: each step is fxt_quav_step followed by the mixer fxt_quav_mix (scenarios with rotors) */
#if defined(FXT_BENCH_MIX) && !defined(FXT_QUAV_ROTOR_COMMAND_N)
#error "FXT_BENCH_MIX needs a generation with rotors (fxt_quav_mix)"
#endif

typedef struct {
    fxt_quav_params p;
    fxt_quav_state x;
    fxt_quav_setpoint r;
    fxt_quav_command u;
#ifdef FXT_BENCH_MIX
    fxt_quav_rotor_command rc;
#endif
    fxt_real dt;
#ifdef FXT_BENCH_EDIT
    fxt_real k_eps[2];
#endif
    fxt_quav_measurement y[FXT_BENCH_LEN];
} fxt_bench;

static int fxt_bench_setup(fxt_bench *b)
{
    body pl;
    long k;
    int s, status;
    memset(b, 0, sizeof *b);
    memset(&pl, 0, sizeof pl);
    pl.p[0] = (fxt_real)0.3;
    pl.p[1] = (fxt_real)-0.3;
    pl.p[2] = (fxt_real)0.2;
    pl.q[0] = (fxt_real)1;
    b->dt = (fxt_real)1 / FXT_QUAV_CONTROL_RATE_HZ;
    status = fxt_quav_init(&b->p, &b->x);
    for (k = 0; k < FXT_BENCH_LEN && status == FXT_OK; ++k) {
        plant_measure(&pl, &b->y[k]);
        status = fxt_quav_step(&b->p, &b->x, &b->r, &b->y[k], b->dt, &b->u);
        for (s = 0; s < 10; ++s) {
            plant_euler(&pl, &b->p, &b->u, b->dt / (fxt_real)10);
        }
    }
    if (status == FXT_OK) {
        status = fxt_quav_reset(&b->p, &b->x);
    }
#ifdef FXT_BENCH_EDIT
    b->k_eps[0] = b->p.k_eps;
    b->k_eps[1] = b->p.k_eps * (fxt_real)1.001;
#endif
    return status;
}

/* step k of the replay (k = 0, 1, 2, ...) */
static int fxt_bench_step(fxt_bench *b, long k)
{
    long i = k % FXT_BENCH_LEN;
    if (i == 0 && k > 0) {
        (void)fxt_quav_reset(&b->p, &b->x);
    }
#ifdef FXT_BENCH_EDIT
    b->p.k_eps = b->k_eps[k & 1];
#endif
#ifdef FXT_BENCH_MIX
    return fxt_quav_step(&b->p, &b->x, &b->r, &b->y[i], b->dt, &b->u) | fxt_quav_mix(&b->p, &b->u, &b->rc);
#else
    return fxt_quav_step(&b->p, &b->x, &b->r, &b->y[i], b->dt, &b->u);
#endif
}

#endif
