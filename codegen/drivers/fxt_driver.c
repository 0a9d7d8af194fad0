/* Test driver for the generated C code: reads records, calls the generated functions, prints
 * the results.  The same source runs on the host (optionally with -fsanitize=address,undefined)
 * and on QEMU mps2-an386 (newlib + semihosting, which also gives it argv and file I/O).
 *
 *   fxt_driver [FILE]      read records from FILE, or from stdin if FILE is absent or "-"
 *
 * Numbers are exchanged as the hexadecimal bit patterns of fxt_real (8 hex digits for float,
 * 16 for double), so nothing is lost in decimal conversion and no floating-point printf is
 * needed on the target.  One record per line, whitespace separated:
 *
 *   0|1|2  x lam            CasADi-convention kernel fxt_tau|fxt_phi|fxt_h  -> status y
 *   3|4|5  x lam            wrapper fxt_tau_eval|fxt_phi_eval|fxt_h_eval    -> status y
 *   6  params[P] state[S] setpoint[R] meas[M] dt   fxt_quav_step -> status state[S] command[C]
 *   7  params[P]            fxt_quav_reset         -> status state[S]
 *   8                       fxt_quav_init          -> status params[P] state[S]
 *   9  params[P] command[C] fxt_quav_mix (scenarios with rotors only) -> status rotor_command[RC]
 *
 * For every record one output line "status v0 v1 ...".  Exit status 0, or 1 on a malformed
 * record.
 */
#include <stdio.h>
#include <string.h>

#include "fxt.h"

#if FXT_REAL_IS_FLOAT
typedef unsigned long fxt_bits; /* at least 32 bits */
#define FXT_HEX_DIGITS 8
#else
typedef unsigned long long fxt_bits;
#define FXT_HEX_DIGITS 16
#endif

static FILE *in;

static int read_word(fxt_bits *out)
{
    int c;
    int n = 0;
    fxt_bits v = 0;
    do {
        c = fgetc(in);
    } while (c == ' ' || c == '\t' || c == '\r' || c == '\n');
    if (c == EOF) {
        return 0;
    }
    while (c != EOF && c != ' ' && c != '\t' && c != '\r' && c != '\n') {
        int d;
        if (c >= '0' && c <= '9') {
            d = c - '0';
        } else if (c >= 'a' && c <= 'f') {
            d = c - 'a' + 10;
        } else if (c >= 'A' && c <= 'F') {
            d = c - 'A' + 10;
        } else {
            return -1;
        }
        v = (v << 4) | (fxt_bits)d;
        ++n;
        c = fgetc(in);
    }
    if (n == 0 || n > FXT_HEX_DIGITS) {
        return -1;
    }
    *out = v;
    return 1;
}

static int read_real(fxt_real *x)
{
    fxt_bits b;
    if (read_word(&b) != 1) {
        return 0;
    }
    memcpy(x, &b, sizeof *x);
    return 1;
}

static int read_reals(fxt_real *v, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (!read_real(&v[i])) {
            return 0;
        }
    }
    return 1;
}

static void put_real(fxt_real x)
{
    fxt_bits b = 0;
    memcpy(&b, &x, sizeof x);
#if FXT_REAL_IS_FLOAT
    printf(" %08lx", b);
#else
    printf(" %08lx%08lx", (unsigned long)(b >> 32), (unsigned long)(b & 0xFFFFFFFFul));
#endif
}

static void put_reals(const fxt_real *v, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        put_real(v[i]);
    }
}

typedef int (*kernel_fn)(const fxt_real **, fxt_real **, fxt_int *, fxt_real *, int);
typedef int (*eval_fn)(fxt_real, fxt_real, fxt_real *);

int main(int argc, char **argv)
{
    static const kernel_fn kernels[3] = {fxt_tau, fxt_phi, fxt_h};
    static const eval_fn evals[3] = {fxt_tau_eval, fxt_phi_eval, fxt_h_eval};
    fxt_bits op;
    int r;
    in = stdin;
    if (argc > 1 && strcmp(argv[1], "-") != 0) {
        in = fopen(argv[1], "r");
        if (in == NULL) {
            printf("cannot open %s\n", argv[1]);
            return 1;
        }
    }
    while ((r = read_word(&op)) == 1) {
        if (op <= 2) {
            fxt_real x, lam, y = 0;
            const fxt_real *arg[fxt_tau_SZ_ARG];
            fxt_real *res[fxt_tau_SZ_RES];
            fxt_int iw[1];
            fxt_real w[1];
            int st;
            if (!read_real(&x) || !read_real(&lam)) {
                return 1;
            }
            arg[0] = &x;
            arg[1] = &lam;
            res[0] = &y;
            st = kernels[op](arg, res, iw, w, 0);
            printf("%d", st);
            put_real(y);
        } else if (op <= 5) {
            fxt_real x, lam, y = 0;
            int st;
            if (!read_real(&x) || !read_real(&lam)) {
                return 1;
            }
            st = evals[op - 3](x, lam, &y);
            printf("%d", st);
            put_real(y);
        } else if (op == 6) {
            fxt_real v[FXT_QUAV_PARAMS_N + FXT_QUAV_STATE_N + FXT_QUAV_SETPOINT_N + FXT_QUAV_MEASUREMENT_N];
            fxt_real dt, o[FXT_QUAV_STATE_N + FXT_QUAV_COMMAND_N];
            fxt_quav_params p;
            fxt_quav_state x;
            fxt_quav_setpoint sp;
            fxt_quav_measurement y;
            fxt_quav_command u;
            int st;
            if (!read_reals(v, (int)(sizeof v / sizeof v[0])) || !read_real(&dt)) {
                return 1;
            }
            fxt_quav_params_unpack(v, &p);
            fxt_quav_state_unpack(v + FXT_QUAV_PARAMS_N, &x);
            fxt_quav_setpoint_unpack(v + FXT_QUAV_PARAMS_N + FXT_QUAV_STATE_N, &sp);
            fxt_quav_measurement_unpack(v + FXT_QUAV_PARAMS_N + FXT_QUAV_STATE_N + FXT_QUAV_SETPOINT_N, &y);
            memset(&u, 0xA5, sizeof u); /* garbage: every member must be written */
            st = fxt_quav_step(&p, &x, &sp, &y, dt, &u);
            fxt_quav_state_pack(&x, o);
            fxt_quav_command_pack(&u, o + FXT_QUAV_STATE_N);
            printf("%d", st);
            put_reals(o, (int)(sizeof o / sizeof o[0]));
        } else if (op == 7) {
            fxt_real v[FXT_QUAV_PARAMS_N], o[FXT_QUAV_STATE_N];
            fxt_quav_params p;
            fxt_quav_state x;
            int st;
            if (!read_reals(v, FXT_QUAV_PARAMS_N)) {
                return 1;
            }
            fxt_quav_params_unpack(v, &p);
            memset(&x, 0, sizeof x);
            st = fxt_quav_reset(&p, &x);
            fxt_quav_state_pack(&x, o);
            printf("%d", st);
            put_reals(o, FXT_QUAV_STATE_N);
        } else if (op == 8) {
            fxt_real v[FXT_QUAV_PARAMS_N], o[FXT_QUAV_STATE_N];
            fxt_quav_params p;
            fxt_quav_state x;
            int st = fxt_quav_init(&p, &x);
            fxt_quav_params_pack(&p, v);
            fxt_quav_state_pack(&x, o);
            printf("%d", st);
            put_reals(v, FXT_QUAV_PARAMS_N);
            put_reals(o, FXT_QUAV_STATE_N);
#ifdef FXT_QUAV_ROTOR_COMMAND_N
        } else if (op == 9) {
            fxt_real v[FXT_QUAV_PARAMS_N + FXT_QUAV_COMMAND_N], o[FXT_QUAV_ROTOR_COMMAND_N];
            fxt_quav_params p;
            fxt_quav_command c;
            fxt_quav_rotor_command rc;
            int st;
            if (!read_reals(v, (int)(sizeof v / sizeof v[0]))) {
                return 1;
            }
            fxt_quav_params_unpack(v, &p);
            fxt_quav_command_unpack(v + FXT_QUAV_PARAMS_N, &c);
            memset(&rc, 0xA5, sizeof rc); /* garbage: every member must be written */
            st = fxt_quav_mix(&p, &c, &rc);
            fxt_quav_rotor_command_pack(&rc, o);
            printf("%d", st);
            put_reals(o, FXT_QUAV_ROTOR_COMMAND_N);
#endif
        } else {
            printf("bad op\n");
            return 1;
        }
        printf("\n");
        fflush(stdout);
    }
    return r < 0 ? 1 : 0;
}
