/* Host benchmark: nanoseconds per fxt_quav_step, over FXT_BENCH_ROUNDS rounds of STEPS steps.
 *   bench_host [STEPS]     prints "ns_per_step <best round>" and "round_ns <each round>..." */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "common.h"

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

#ifndef FXT_BENCH_ROUNDS
#define FXT_BENCH_ROUNDS 7
#endif

int main(int argc, char **argv)
{
    static fxt_bench b; /* large: not on the stack */
    long n = argc > 1 ? atol(argv[1]) : 200000;
    long k;
    int round, status = fxt_bench_setup(&b);
    double best = 1e300, rounds[FXT_BENCH_ROUNDS];
    volatile fxt_real sink = 0;
    for (round = 0; round < FXT_BENCH_ROUNDS && status == FXT_OK; ++round) {
        double t0 = now_ns(), dt;
        for (k = 0; k < n; ++k) {
            status |= fxt_bench_step(&b, k);
        }
        dt = (now_ns() - t0) / (double)n;
        rounds[round] = dt;
        if (dt < best) {
            best = dt;
        }
        sink += b.u.thrust;
    }
    if (status != FXT_OK) {
        printf("status %d\n", status);
        return 1;
    }
    printf("ns_per_step %.1f\nround_ns", best);
    for (round = 0; round < FXT_BENCH_ROUNDS; ++round) {
        printf(" %.2f", rounds[round]);
    }
    printf("\n");
    return 0;
}
