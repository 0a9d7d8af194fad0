/* Test driver of the Crazyflie out-of-tree controller app (`fxtsym generate --target crazyflie`), built
 * against fxtsym's minimal firmware headers (fxtsym.codegen.crazyflie.stub_headers) and run on QEMU
 * mps2-an386 (Cortex-M4F) or the host.  It plays the firmware: calls the app's entry points with the
 * state, sensors and setpoint of each record and prints what the app wrote.  It also stands in for the
 * firmware's PID controller (controllerPid*: counts the calls and writes a marker command).
 *
 * Records (whitespace separated; floats as 8 hex digits of their bits, integers in hex), one per line:
 *
 *   0                          controllerOutOfTreeInit, then controllerOutOfTreeTest -> "test"
 *   1 tick  state[16] sensors[6] setpoint[16] velocity_body mode[7]
 *                              controllerOutOfTree -> one line, below
 *   2                          the PARAM table: "group.name=type:value" per entry
 *   3 index value              write PARAM entry `index` (in table order, groups counted) -> "ok"
 *
 *   state    = attitude roll pitch yaw (deg), attitudeQuaternion x y z w, position xyz, velocity xyz, acc xyz (G)
 *   sensors  = acc xyz (G), gyro xyz (deg/s)
 *   setpoint = attitude rpy (deg), attitudeRate rpy (deg/s), thrust, position xyz, velocity xyz, acceleration xyz
 *   mode     = x y z roll pitch yaw quat (stab_mode_t)
 *
 * Output of record 1: "pid_calls controlMode thrustSi torqueX torqueY torqueZ" then every LOG entry as
 * "group.name=type:value" (value: float bits, or the integer, in hex).
 */
#include <stdio.h>
#include <string.h>

#include "controller.h"
#include "controller_pid.h"
#include "log.h"
#include "param.h"
#include "stabilizer_types.h"

extern const struct param_s __start_fxt_stub_params[], __stop_fxt_stub_params[];
extern const struct log_s __start_fxt_stub_logs[], __stop_fxt_stub_logs[];

static unsigned long pid_calls;

void controllerPidInit(void)
{
}

bool controllerPidTest(void)
{
    return true;
}

void controllerPid(control_t *control, const setpoint_t *setpoint, const sensorData_t *sensors, const state_t *state,
                   const stabilizerStep_t stabilizerStep)
{
    (void)setpoint;
    (void)sensors;
    (void)state;
    (void)stabilizerStep;
    ++pid_calls;
    control->controlMode = controlModeLegacy;
    control->thrust = 1234.0F;
    control->roll = 1;
    control->pitch = 2;
    control->yaw = 3;
}

static FILE *in;

static int read_word(unsigned long *out)
{
    int c, n = 0;
    unsigned long v = 0;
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
        } else {
            return -1;
        }
        v = (v << 4) | (unsigned long)d;
        ++n;
        c = fgetc(in);
    }
    if (n == 0 || n > 8) {
        return -1;
    }
    *out = v;
    return 1;
}

static float read_float(int *ok)
{
    unsigned long b = 0;
    unsigned int u;
    float x;
    if (read_word(&b) != 1) {
        *ok = 0;
    }
    u = (unsigned int)b;
    memcpy(&x, &u, sizeof x);
    return x;
}

static unsigned long read_int(int *ok)
{
    unsigned long v = 0;
    if (read_word(&v) != 1) {
        *ok = 0;
    }
    return v;
}

static void put_float(float x)
{
    unsigned int u;
    memcpy(&u, &x, sizeof u);
    printf("%08x", u);
}

static void put_value(int is_float, int is_u8, const void *address)
{
    if (is_float) {
        float x;
        memcpy(&x, address, sizeof x);
        printf("f:");
        put_float(x);
    } else if (is_u8) {
        printf("u:%x", (unsigned int)*(const uint8_t *)address);
    } else { /* 16 bits */
        uint16_t v;
        memcpy(&v, address, sizeof v);
        printf("u:%x", (unsigned int)v);
    }
}

#define WALK(TYPE, START, STOP, GROUPFLAG, BODY)                                          \
    do {                                                                                  \
        const TYPE *e;                                                                    \
        const char *group = "";                                                           \
        int index = 0;                                                                    \
        for (e = (START); e < (STOP); ++e) {                                              \
            if (e->type & (GROUPFLAG)) {                                                  \
                group = e->name;                                                          \
                continue;                                                                 \
            }                                                                             \
            BODY;                                                                         \
            ++index;                                                                      \
        }                                                                                 \
        (void)group;                                                                      \
        (void)index;                                                                      \
    } while (0)

int main(int argc, char **argv)
{
    unsigned long op;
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
        int ok = 1;
        if (op == 0) {
            controllerOutOfTreeInit();
            printf("test %d", controllerOutOfTreeTest() ? 1 : 0);
        } else if (op == 1) {
            static control_t control;
            state_t st;
            sensorData_t se;
            setpoint_t sp;
            stabilizerStep_t tick;
            memset(&st, 0, sizeof st);
            memset(&se, 0, sizeof se);
            memset(&sp, 0, sizeof sp);
            tick = (stabilizerStep_t)read_int(&ok);
            st.attitude.roll = read_float(&ok);
            st.attitude.pitch = read_float(&ok);
            st.attitude.yaw = read_float(&ok);
            st.attitudeQuaternion.x = read_float(&ok);
            st.attitudeQuaternion.y = read_float(&ok);
            st.attitudeQuaternion.z = read_float(&ok);
            st.attitudeQuaternion.w = read_float(&ok);
            st.position.x = read_float(&ok);
            st.position.y = read_float(&ok);
            st.position.z = read_float(&ok);
            st.velocity.x = read_float(&ok);
            st.velocity.y = read_float(&ok);
            st.velocity.z = read_float(&ok);
            st.acc.x = read_float(&ok);
            st.acc.y = read_float(&ok);
            st.acc.z = read_float(&ok);
            se.acc.x = read_float(&ok);
            se.acc.y = read_float(&ok);
            se.acc.z = read_float(&ok);
            se.gyro.x = read_float(&ok);
            se.gyro.y = read_float(&ok);
            se.gyro.z = read_float(&ok);
            sp.attitude.roll = read_float(&ok);
            sp.attitude.pitch = read_float(&ok);
            sp.attitude.yaw = read_float(&ok);
            sp.attitudeRate.roll = read_float(&ok);
            sp.attitudeRate.pitch = read_float(&ok);
            sp.attitudeRate.yaw = read_float(&ok);
            sp.thrust = read_float(&ok);
            sp.position.x = read_float(&ok);
            sp.position.y = read_float(&ok);
            sp.position.z = read_float(&ok);
            sp.velocity.x = read_float(&ok);
            sp.velocity.y = read_float(&ok);
            sp.velocity.z = read_float(&ok);
            sp.acceleration.x = read_float(&ok);
            sp.acceleration.y = read_float(&ok);
            sp.acceleration.z = read_float(&ok);
            sp.velocity_body = read_int(&ok) != 0;
            sp.mode.x = (stab_mode_t)read_int(&ok);
            sp.mode.y = (stab_mode_t)read_int(&ok);
            sp.mode.z = (stab_mode_t)read_int(&ok);
            sp.mode.roll = (stab_mode_t)read_int(&ok);
            sp.mode.pitch = (stab_mode_t)read_int(&ok);
            sp.mode.yaw = (stab_mode_t)read_int(&ok);
            sp.mode.quat = (stab_mode_t)read_int(&ok);
            if (!ok) {
                return 1;
            }
            controllerOutOfTree(&control, &sp, &se, &st, tick);
            printf("%lx %x ", pid_calls, (unsigned int)control.controlMode);
            put_float(control.thrustSi);
            printf(" ");
            put_float(control.torqueX);
            printf(" ");
            put_float(control.torqueY);
            printf(" ");
            put_float(control.torqueZ);
            WALK(struct log_s, __start_fxt_stub_logs, __stop_fxt_stub_logs, LOG_GROUP, {
                printf(" %s.%s=", group, e->name);
                put_value(e->type == LOG_FLOAT, e->type == LOG_UINT8, e->address);
            });
        } else if (op == 2) {
            printf("params");
            WALK(struct param_s, __start_fxt_stub_params, __stop_fxt_stub_params, PARAM_GROUP, {
                printf(" %s.%s=", group, e->name);
                put_value(e->type == PARAM_FLOAT, e->type == PARAM_UINT8, e->address);
            });
        } else if (op == 3) {
            unsigned long want = read_int(&ok);
            unsigned long bits = read_int(&ok);
            int done = 0;
            if (!ok) {
                return 1;
            }
            WALK(struct param_s, __start_fxt_stub_params, __stop_fxt_stub_params, PARAM_GROUP, {
                if ((unsigned long)index == want) {
                    if (e->type == PARAM_FLOAT) {
                        unsigned int u = (unsigned int)bits;
                        memcpy(e->address, &u, sizeof u);
                    } else {
                        uint16_t v = (uint16_t)bits;
                        memcpy(e->address, &v, sizeof v);
                    }
                    done = 1;
                }
            });
            printf(done ? "ok" : "no such parameter");
        } else {
            printf("bad op\n");
            return 1;
        }
        printf("\n");
        fflush(stdout);
    }
    return r < 0 ? 1 : 0;
}
