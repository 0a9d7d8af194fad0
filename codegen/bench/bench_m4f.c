/* Cortex-M4F benchmark, run on QEMU mps2-an386 (see bench.py):
 *   bench_m4f N   records a closed-loop flight of FXT_BENCH_LEN steps (common.h), replays the
 *                 first half, measures the stack over 16 steps, then runs
 *                 N (<= FXT_BENCH_LEN/2 - 16) more steps between
 *                 fxt_bench_mark_begin() and fxt_bench_mark_end()
 *                 (bench.py counts the instructions executed in between, one log line per
 *                 instruction).  The stack high-water mark is found by painting the free
 *                 stack with a pattern.  Prints "stack_bytes <n>" and "status <s>". */
#ifndef FXT_BENCH_LEN
#define FXT_BENCH_LEN 80 /* short: everything QEMU executes is logged */
#endif
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "common.h"

void fxt_bench_mark_begin(void) __attribute__((noinline));
void fxt_bench_mark_end(void) __attribute__((noinline));
void fxt_bench_mark_begin(void) { __asm__ volatile(""); }
void fxt_bench_mark_end(void) { __asm__ volatile(""); }

#define PATTERN 0xC5A5C5A5u
#define PROBE_WORDS 2048u /* 8 KiB of stack below the probe's frame are painted */

static uint32_t *current_sp(void)
{
    uint32_t *sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    return sp;
}

#define PROBE_STEPS 16

/* Fill the free stack below this frame, run PROBE_STEPS steps, find the deepest word written.
 * (The stack is where newlib's crt0 put it, from the semihosting HEAPINFO call, at the top of
 * RAM.)  Returns the bytes used below this function's stack pointer. */
static unsigned long __attribute__((noinline)) stack_probe(fxt_bench *b, long k)
{
    volatile uint32_t *top = current_sp() - 16; /* leave this function's own frame alone */
    volatile uint32_t *bottom = top - PROBE_WORDS;
    volatile uint32_t *w;
    uint32_t *sp_before;
    long i;
    for (w = bottom; w < top; ++w) {
        *w = PATTERN;
    }
    sp_before = current_sp();
    for (i = 0; i < PROBE_STEPS; ++i) {
        (void)fxt_bench_step(b, k + i);
    }
    for (w = bottom; w < top && *w == PATTERN; ++w) {
    }
    if (w == bottom) {
        return 0; /* the whole window was used: no answer */
    }
    return (unsigned long)((uintptr_t)sp_before - (uintptr_t)w);
}

int main(int argc, char **argv)
{
    static fxt_bench b; /* large: not on the stack */
    long n = argc > 1 ? atol(argv[1]) : 10;
    long k;
    int status = fxt_bench_setup(&b);
    unsigned long stack;
    /* replay the first half uncounted (transient), count steps in the second half */
    for (k = 0; k < FXT_BENCH_LEN / 2; ++k) {
        status |= fxt_bench_step(&b, k);
    }
    stack = stack_probe(&b, k);
    k += PROBE_STEPS;
    if (n > FXT_BENCH_LEN / 2 - PROBE_STEPS) {
        n = FXT_BENCH_LEN / 2 - PROBE_STEPS;
    }
    fxt_bench_mark_begin();
    for (; n > 0; --n, ++k) {
        status |= fxt_bench_step(&b, k);
    }
    fxt_bench_mark_end();
    printf("stack_bytes %lu\nstatus %d\n", stack, status);
    return status;
}
