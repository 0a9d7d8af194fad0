/* Check of the float kernels' exp, expm1 and log (fxtsym/codegen/fmath.py) against the double C library.
 *
 *   fxt_fmath_check scan FUNCTION STRIDE   every STRIDE-th float bit pattern (1: every float) of the
 *                                          function's domain; prints "max_ulp E at X count N"
 *   fxt_fmath_check eval FILE              one hex bit pattern per line; prints the three results' bits
 *
 * Built with -DFXT_FMATH_SOURCE="path/fxt_fmath.c" (the rendered template).  The error is in units in
 * the last place of the exact result (double libm's value, itself within 2^-29 float ulp of it). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include FXT_FMATH_SOURCE

static float from_bits(uint32_t u)
{
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

static uint32_t to_bits(float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

/* the ulp of a float whose exact value is y (normal: 2^(e - 23); below FLT_MIN: 2^-149) */
static double ulp_of(double y)
{
    int e;
    y = fabs(y);
    if (y < 1.1754943508222875e-38) {
        return ldexp(1.0, -149);
    }
    (void)frexp(y, &e);
    return ldexp(1.0, e - 24);
}

int main(int argc, char **argv)
{
    if (argc == 4 && strcmp(argv[1], "scan") == 0) {
        const char *fn = argv[2];
        unsigned long stride = strtoul(argv[3], NULL, 10);
        uint64_t b;
        double worst = 0.0;
        float worst_x = 0.0F;
        unsigned long n = 0;
        for (b = 0; b <= 0xFFFFFFFFu; b += stride) {
            float x = from_bits((uint32_t)b), y;
            double ref;
            if (x != x) {
                continue;
            }
            if (strcmp(fn, "exp") == 0) {
                if (!(x >= -104.0F && x <= 88.72F)) continue;
                y = fxt__expf(x);
                ref = exp((double)x);
            } else if (strcmp(fn, "expm1") == 0) {
                if (!(x >= -20.0F && x <= 88.0F)) continue;
                y = fxt__expm1f(x);
                ref = expm1((double)x);
            } else {
                if (!(x >= 1.1754943508222875e-38F && x <= 3.4028234663852886e38F)) continue;
                y = fxt__logf(x);
                ref = log((double)x);
            }
            if (ref > 3.4028234663852886e38 || ref < -3.4028234663852886e38) {
                continue; /* beyond FLT_MAX: overflow to inf is right */
            }
            ++n;
            {
                double err = fabs((double)y - ref) / ulp_of(ref);
                if (!(err <= worst)) {
                    worst = err;
                    worst_x = x;
                }
            }
        }
        printf("max_ulp %.6f at %.9g count %lu\n", worst, (double)worst_x, n);
        return 0;
    }
    if (argc == 3 && strcmp(argv[1], "eval") == 0) {
        FILE *fh = fopen(argv[2], "r");
        unsigned long u;
        if (fh == NULL) {
            return 2;
        }
        while (fscanf(fh, "%lx", &u) == 1) {
            float x = from_bits((uint32_t)u);
            printf("%08lx %08lx %08lx\n", (unsigned long)to_bits(fxt__expf(x)), (unsigned long)to_bits(fxt__expm1f(x)),
                   (unsigned long)to_bits(fxt__logf(x)));
        }
        fclose(fh);
        return 0;
    }
    fprintf(stderr, "usage: fxt_fmath_check scan exp|expm1|log STRIDE | eval FILE\n");
    return 2;
}
