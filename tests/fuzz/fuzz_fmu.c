/* Hostile-input harness of the native FMUs (issue 21): FMI 2.0 (FMI_VERSION 2) or FMI 3.0 (3) call
 * scripts of one model, with serialize-mutate-deserialize and set-state operations.
 *
 * Built by tests/fuzz/harness.py from the FMU's own sources (the core, instance.c, is #included, so the
 * harness can recompute a state's checksum with the core's own function and read its variable table;
 * the FMI adapter is compiled beside it, as in the FMU):
 *   - with clang -fsanitize=fuzzer,address,undefined (-DFUZZ_LIBFUZZER): a libFuzzer target, `make fuzz`;
 *   - with gcc or clang -fsanitize=address,undefined: a program,
 *       fuzz_fmu run FILE...        replay scripts (the seed corpus, a crash file),
 *       fuzz_fmu mutate SEED N      N hostile edits of real states (every configuration, CS and ME):
 *                                   values at random offsets, truncations, broken strings,
 *       fuzz_fmu script SEED N      N random call scripts,
 *     which tests/fuzz/test_sanitized.py runs in the test suite.
 * Every problem the sanitizers see aborts; so does a broken promise of the FMU (CHECK): an output
 * read with OK that is not finite, a refused call (step, set, state) that changed the serialized state.
 */
#include "instance.c" /* the core, as in the FMU */
#if FMI_VERSION == 3
#include "fmi3Functions.h"
#include "fmi3_config.h"
#else
#include "fmi2Functions.h"
#endif

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define CHECK(cond, what)                                                                    \
    do {                                                                                     \
        if (!(cond)) {                                                                       \
            fprintf(stderr, "fuzz_fmu: broken promise at line %d: %s\n", __LINE__, what);    \
            abort();                                                                         \
        }                                                                                    \
    } while (0)

/* ------------------------------------------------------------------ input bytes */
typedef struct {
    const uint8_t *p;
    size_t n, at;
} Bytes;

static unsigned byte(Bytes *b) { return b->at < b->n ? b->p[b->at++] : 0u; }

static uint32_t u32(Bytes *b) {
    uint32_t v = 0;
    for (int k = 0; k < 4; k++) v = (v << 8) | byte(b);
    return v;
}

static const double HOSTILE[] = {0.0, -0.0, 1.0, -1.0, 1e-3, 1e-4, 0.1, 2.2e-308, 5e-324, 1e308, -1e308,
                                 1e300, 1e9, 1e10, 100.0, 1e6, 2147483648.0, 9.3e18, 1.8446744073709552e19};

static double number(Bytes *b) {
    unsigned k = byte(b);
    if (k < 200) return HOSTILE[k % (sizeof HOSTILE / sizeof HOSTILE[0])];
    if (k < 210) return k & 1 ? NAN : (k & 2 ? INFINITY : -INFINITY);
    uint64_t bits = ((uint64_t)u32(b) << 32) | u32(b);
    double v;
    memcpy(&v, &bits, sizeof v);
    return v;
}

static int32_t integer(Bytes *b) {
    static const int32_t I[] = {0, 1, 2, 3, 4, 5, -1, 1000, 2147483647, -2147483647 - 1, 65536};
    unsigned k = byte(b);
    return k < 200 ? I[k % (sizeof I / sizeof I[0])] : (int32_t)u32(b);
}

/* ------------------------------------------------------------------ the FMI calls of one version */
static int quiet = 1;
static unsigned long accepted, refused;  /* restored states (mutate) */

#if FMI_VERSION == 3
typedef fmi3Instance Instance;
typedef fmi3Status Status;
#define OK fmi3OK
#define DISCARD fmi3Discard

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)env, (void)category;
    CHECK(message && strlen(message) < 4096, "a log message");
    if (!quiet) fprintf(stderr, "[%d] %s\n", (int)status, message);
}

static Instance instantiate(int cs) {
    return cs ? fmi3InstantiateCoSimulation("fuzz", MODEL_GUID, NULL, fmi3False, fmi3False, fmi3False, fmi3False,
                                            NULL, 0, NULL, logger3, NULL)
              : fmi3InstantiateModelExchange("fuzz", MODEL_GUID, NULL, fmi3False, fmi3False, NULL, logger3);
}
static void free_instance(Instance c) { fmi3FreeInstance(c); }
static Status enter_init(Instance c, double t0) {
    return fmi3EnterInitializationMode(c, fmi3False, 0.0, t0, fmi3False, 0.0);
}
static Status exit_init(Instance c) { return fmi3ExitInitializationMode(c); }
static Status set_real(Instance c, const unsigned *vr, size_t n, const double *v) {
    return fmi3SetFloat64(c, (const fmi3ValueReference *)vr, n, v, n);
}
static Status get_real(Instance c, const unsigned *vr, size_t n, double *v) {
    return fmi3GetFloat64(c, (const fmi3ValueReference *)vr, n, v, n);
}
static Status set_int(Instance c, unsigned vr, int32_t v) {
    fmi3ValueReference r = vr;
    return fmi3SetInt32(c, &r, 1, &v, 1);
}
static Status set_string(Instance c, unsigned vr, const char *v) {
    fmi3ValueReference r = vr;
    return fmi3SetString(c, &r, 1, &v, 1);
}
static Status do_step(Instance c, double t, double h) {
    fmi3Boolean a, b, e;
    double last;
    return fmi3DoStep(c, t, h, fmi3False, &a, &b, &e, &last);
}
static Status get_state(Instance c, void **s) { return fmi3GetFMUState(c, s); }
static Status set_state(Instance c, void *s) { return fmi3SetFMUState(c, s); }
static Status free_state(Instance c, void **s) { return fmi3FreeFMUState(c, s); }
static Status state_bytes(Instance c, void *s, size_t *n) { return fmi3SerializedFMUStateSize(c, s, n); }
static Status serialize(Instance c, void *s, uint8_t *bytes, size_t n) { return fmi3SerializeFMUState(c, s, bytes, n); }
static Status deserialize(Instance c, const uint8_t *bytes, size_t n, void **s) {
    return fmi3DeserializeFMUState(c, bytes, n, s);
}
static Status set_time(Instance c, double t) { return fmi3SetTime(c, t); }
static Status set_states(Instance c, const double *x, size_t n) { return fmi3SetContinuousStates(c, x, n); }
static Status get_derivatives(Instance c, double *dx, size_t n) { return fmi3GetContinuousStateDerivatives(c, dx, n); }
static Status continuous_mode(Instance c) {
    fmi3Boolean a, b, d, e, f;
    double t;
    fmi3UpdateDiscreteStates(c, &a, &b, &d, &e, &f, &t);
    return fmi3EnterContinuousTimeMode(c);
}
static Status reset(Instance c) { return fmi3Reset(c); }
static double now(Instance c) {
    fmi3ValueReference r = FMI3_VR_TIME;
    double t = 0.0;
    fmi3GetFloat64(c, &r, 1, &t, 1);
    return t;
}
static Status terminate(Instance c) { return fmi3Terminate(c); }
/* an FMI 3.0 array set (channel_area ...) of values */
static Status set_array(Instance c, Bytes *b) {
#if FMI3_N_ARRAYS > 0
    const Fmi3Array *a = &FMI3_ARRAYS[byte(b) % FMI3_N_ARRAYS];
    double v[FMI3_MAX_ARRAY];
    for (size_t k = 0; k < a->size; k++) v[k] = number(b);
    return fmi3SetFloat64(c, &a->vr, 1, v, a->size);
#else
    (void)c, (void)b;
    return OK;
#endif
}
#else
typedef fmi2Component Instance;
typedef fmi2Status Status;
#define OK fmi2OK
#define DISCARD fmi2Discard

static void logger2(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                 fmi2String message, ...) {
    char text[4096];
    va_list ap;
    (void)env, (void)name, (void)category;
    va_start(ap, message);
    vsnprintf(text, sizeof text, message, ap);  /* as a host does: the message is a printf format */
    va_end(ap);
    if (!quiet) fprintf(stderr, "[%d] %s\n", (int)status, text);
}
static const fmi2CallbackFunctions CALLBACKS = {logger2, calloc, free, NULL, NULL};

static Instance instantiate(int cs) {
    return fmi2Instantiate("fuzz", cs ? fmi2CoSimulation : fmi2ModelExchange, MODEL_GUID, NULL, &CALLBACKS,
                           fmi2False, fmi2False);
}
static void free_instance(Instance c) { fmi2FreeInstance(c); }
static Status enter_init(Instance c, double t0) {
    Status s = fmi2SetupExperiment(c, fmi2False, 0.0, t0, fmi2False, 0.0);
    return s == OK ? fmi2EnterInitializationMode(c) : s;
}
static Status exit_init(Instance c) { return fmi2ExitInitializationMode(c); }
static Status set_real(Instance c, const unsigned *vr, size_t n, const double *v) {
    return fmi2SetReal(c, (const fmi2ValueReference *)vr, n, v);
}
static Status get_real(Instance c, const unsigned *vr, size_t n, double *v) {
    return fmi2GetReal(c, (const fmi2ValueReference *)vr, n, v);
}
static Status set_int(Instance c, unsigned vr, int32_t v) {
    fmi2ValueReference r = vr;
    fmi2Integer i = v;
    return fmi2SetInteger(c, &r, 1, &i);
}
static Status set_string(Instance c, unsigned vr, const char *v) {
    fmi2ValueReference r = vr;
    return fmi2SetString(c, &r, 1, &v);
}
static Status do_step(Instance c, double t, double h) { return fmi2DoStep(c, t, h, fmi2False); }
static Status get_state(Instance c, void **s) { return fmi2GetFMUstate(c, s); }
static Status set_state(Instance c, void *s) { return fmi2SetFMUstate(c, s); }
static Status free_state(Instance c, void **s) { return fmi2FreeFMUstate(c, s); }
static Status state_bytes(Instance c, void *s, size_t *n) { return fmi2SerializedFMUstateSize(c, s, n); }
static Status serialize(Instance c, void *s, uint8_t *bytes, size_t n) {
    return fmi2SerializeFMUstate(c, s, (fmi2Byte *)bytes, n);
}
static Status deserialize(Instance c, const uint8_t *bytes, size_t n, void **s) {
    return fmi2DeSerializeFMUstate(c, (const fmi2Byte *)bytes, n, s);
}
static Status set_time(Instance c, double t) { return fmi2SetTime(c, t); }
static Status set_states(Instance c, const double *x, size_t n) { return fmi2SetContinuousStates(c, x, n); }
static Status get_derivatives(Instance c, double *dx, size_t n) { return fmi2GetDerivatives(c, dx, n); }
static Status continuous_mode(Instance c) {
    fmi2EventInfo info;
    fmi2NewDiscreteStates(c, &info);
    return fmi2EnterContinuousTimeMode(c);
}
static Status reset(Instance c) { return fmi2Reset(c); }
static double now(Instance c) { return ((ModelInstance *)c)->v.time; }
static Status terminate(Instance c) { return fmi2Terminate(c); }
static Status set_array(Instance c, Bytes *b) { /* FMI 2.0: the scalars of one call */
    unsigned vr[4];
    double v[4];
    size_t n = 1 + byte(b) % 4;
    for (size_t k = 0; k < n; k++) vr[k] = byte(b) % NV, v[k] = number(b);
    return set_real(c, vr, n, v);
}
#endif

/* ------------------------------------------------------------------ promises */
/* The instance's current FMU state, serialized, into a malloc'ed buffer (*n bytes); NULL if refused. */
static uint8_t *snapshot(Instance c, size_t *n) {
    void *s = NULL;
    uint8_t *bytes = NULL;
    *n = 0;
    if (get_state(c, &s) == OK && state_bytes(c, s, n) == OK && (bytes = (uint8_t *)malloc(*n)) != NULL &&
        serialize(c, s, bytes, *n) != OK) {
        free(bytes);
        bytes = NULL;
    }
    if (s) free_state(c, &s);
    return bytes;
}

/* A refused call changed nothing: the serialized state before (`before`, n bytes) equals the one now. */
static void unchanged(Instance c, const uint8_t *before, size_t n, const char *what) {
    size_t m;
    uint8_t *after = snapshot(c, &m);
    if (before && after) CHECK(m == n && memcmp(before, after, n) == 0, what);
    free(after);
}

/* Read every Real; with OK, every output must be finite. */
static void read_all(Instance c) {
    unsigned vr[NV];
    double v[NV];
    size_t n = 0;
    for (unsigned k = 0; k < NV; k++)
        if (VARIABLES[k].type == 'r') vr[n++] = k;
    if (get_real(c, vr, n, v) == OK)
        for (size_t k = 0; k < n; k++)
            CHECK(VARIABLES[vr[k]].causality != 'o' || isfinite(v[k]), "an output read with OK is finite");
}

/* Recompute the checksum of a serialized state (the plumbing's function), so that an edit reaches the
 * field validation behind it. */
static void fix_checksum(uint8_t *bytes, size_t n) {
    if (n < STATE_HEADER_BYTES) return;
    uint32_t sum = fnv1a(bytes + STATE_HEADER_BYTES, n - STATE_HEADER_BYTES);
    memcpy(bytes + 12, &sum, 4);
}

/* Deserialize `bytes` and set the state; a refusal leaves the instance's state as it was; an accepted
 * state steps (or gives derivatives) and is read without breaking a promise. */
static void restore(Instance c, int cs, const uint8_t *bytes, size_t n, double h) {
    size_t n0;
    uint8_t *before = snapshot(c, &n0);
    void *s = NULL;
    Status st = deserialize(c, bytes, n, &s);
    if (st == OK) st = set_state(c, s);
    if (st != OK) unchanged(c, before, n0, "a refused FMU state leaves the instance's state as it was");
    if (s) free_state(c, &s);
    free(before);
    if (st == OK) accepted++;
    else refused++;
    if (st != OK) return;
    read_all(c);
    if (cs) {
        double t = now(c);
        uint8_t *b2 = snapshot(c, &n0);
        if (do_step(c, t, h) != OK) unchanged(c, b2, n0, "a refused step keeps the state bit for bit");
        free(b2);
    } else {
        double dx[NX_ALLOC];
        get_derivatives(c, dx, NX);
    }
    read_all(c);
    /* an accepted state serializes again into a state the FMU accepts */
    size_t m;
    uint8_t *again = snapshot(c, &m);
    if (again) {
        void *s2 = NULL;
        CHECK(deserialize(c, again, m, &s2) == OK, "a state the FMU wrote deserializes");
        free_state(c, &s2);
        free(again);
    }
}

/* ------------------------------------------------------------------ configurations */
/* Set parameter `name` (a Real, Integer or String variable of the table) if the model has it. */
static void set_named(Instance c, const char *name, const char *text, double value) {
    for (unsigned vr = 0; vr < NV; vr++) {
        if (!VARIABLES[vr].name || strcmp(VARIABLES[vr].name, name) != 0) continue;
        if (VARIABLES[vr].type == 's') set_string(c, vr, text);
        else if (VARIABLES[vr].type == 'i') set_int(c, vr, (int32_t)value);
        else set_real(c, &vr, 1, &value);
    }
}

/* Configuration k (of N_CONFIGS) of the model: the decoupler modes, cavitation, losses, channels of the
 * mount; the start modes of the car; the road classes and bands of the road; the powertrain's mount
 * slots in use and hydraulic z axes (names another model does not have are skipped). */
#define N_CONFIGS 6
static void configure(Instance c, unsigned k) {
    static const char *const DECOUPLER[] = {"off", "linear", "limited"};
    k %= N_CONFIGS;
    set_named(c, "decoupler_mode", DECOUPLER[k % 3], 0.0);
    set_named(c, "n_channels", NULL, 1 + k % 4);
    if (k >= 3) set_named(c, "cavitation", "on", 0.0);
    if (k == 4) set_named(c, "channel_loss_coefficient", NULL, 1.5);
    if (k & 1) set_named(c, "initial_state", "equilibrium", 0.0);
    if (k & 1) set_named(c, "start", "rest", 0.0);
    if (k == 2) set_named(c, "road_class", "H", 0.0), set_named(c, "length", NULL, 80.0);
    if (k == 5) set_named(c, "n_min", NULL, 0.05), set_named(c, "n_max", NULL, 1.0);
    set_named(c, "n_mounts", NULL, 1 + (k + 3) % 4);  /* the powertrain: 1-4 slots, hydraulic z axes */
    if (k & 1) set_named(c, "mount[1].hydraulic", NULL, 1.0);
    if (k >= 3) set_named(c, "mount[2].hydraulic", NULL, 1.0), set_named(c, "mount[4].hydraulic", NULL, 1.0);
    if (k == 2) set_named(c, "inertia_xy", NULL, 0.3), set_named(c, "mount[3].k_z", NULL, 0.0);
}

/* A started instance (interface cs, configuration k), at time t0 after `steps` steps of h with inputs set. */
static Instance started(int cs, unsigned k, double t0, int steps, double h) {
    Instance c = instantiate(cs);
    if (!c) return NULL;
    configure(c, k);
    enter_init(c, t0);
    set_named(c, "x", NULL, 1e-4);
    if (exit_init(c) != OK) return c;
    if (!cs) continuous_mode(c);
    double t = t0;
    for (int j = 0; j < steps; j++) {
        set_named(c, "v", NULL, 1e-3 * j);
        set_named(c, "F", NULL, 10.0 * j);
        set_named(c, "h", NULL, 1e-3);
        set_named(c, "mount[1].F", NULL, 50.0 * j), set_named(c, "mount[2].F_rate", NULL, 1e3 * j);
        if (cs && do_step(c, t, h) == OK) t += h;
        if (!cs) set_time(c, t += h);
    }
    return c;
}

/* ------------------------------------------------------------------ a call script */
static void run_script(const uint8_t *data, size_t size) {
    Bytes b = {data, size, 0};
    unsigned head = byte(&b);
    int cs = !(head & 1);
    Instance c = instantiate(cs);
    if (!c) return;
    configure(c, head >> 1);
    double t = 0.0;
    void *saved = NULL;
    int ops = 0;
    while (b.at < b.n && ops++ < 64) {
        unsigned op = byte(&b) % 16;
        size_t n0;
        uint8_t *before = (op == 2 || op == 3 || op == 4) ? snapshot(c, &n0) : NULL;
        switch (op) {
        case 0: t = number(&b); enter_init(c, t); break;
        case 1: if (exit_init(c) == OK && !cs) continuous_mode(c); break;
        case 2: {  /* one Real: a refused set changes nothing */
            unsigned vr = byte(&b) % NV;
            double v = number(&b);
            if (VARIABLES[vr].type == 'r' && set_real(c, &vr, 1, &v) != OK) unchanged(c, before, n0, "a refused set");
            break;
        }
        case 3: {  /* several values at once (FMI 3.0: an array): refused means none set */
            if (set_array(c, &b) != OK) unchanged(c, before, n0, "a refused array set changes nothing");
            break;
        }
        case 4: {  /* a step (a refused one keeps the state bit for bit) */
            double h = number(&b);
            if (byte(&b) & 1) h = 1e-3;
            if (do_step(c, t, h) == OK) t += h;
            else unchanged(c, before, n0, "a refused step keeps the state bit for bit");
            break;
        }
        case 5: read_all(c); break;
        case 6: if (saved) free_state(c, &saved); get_state(c, &saved); break;
        case 7: if (saved && set_state(c, saved) == OK) t = now(c); break;
        case 8: {  /* serialize, edit, deserialize, set */
            size_t n;
            uint8_t *bytes = snapshot(c, &n);
            if (!bytes) break;
            int edits = 1 + byte(&b) % 4;
            for (int e = 0; e < edits; e++) {
                size_t at = (size_t)u32(&b) % n;
                double v = number(&b);
                int32_t i = integer(&b);
                switch (byte(&b) % 4) {
                case 0: if (at + 8 <= n) memcpy(bytes + at, &v, 8); break;
                case 1: if (at + 4 <= n) memcpy(bytes + at, &i, 4); break;
                case 2: bytes[at] = (uint8_t)byte(&b); break;
                default: memset(bytes + at, 'A', n - at < 300 ? n - at : 300); break;  /* no NUL */
                }
            }
            if (byte(&b) % 4) fix_checksum(bytes, n);
            size_t len = byte(&b) % 8 == 0 ? (size_t)u32(&b) % (n + 16) : n;
            uint8_t *copy = (uint8_t *)malloc(len ? len : 1);
            if (copy) {
                memcpy(copy, bytes, len < n ? len : n);
                if (len > n) memset(copy + n, 0, len - n);
                restore(c, cs, copy, len, 1e-3);
                t = now(c);
            }
            free(copy);
            free(bytes);
            break;
        }
        case 9: { double v = number(&b); if (set_time(c, v) == OK) t = v; break; }
        case 10: {
            double x[NX_ALLOC], dx[NX_ALLOC];
            for (int k = 0; k < NX; k++) x[k] = number(&b);
            set_states(c, x, NX);
            get_derivatives(c, dx, NX);
            break;
        }
        case 11: { unsigned vr = byte(&b) % NV; set_int(c, vr, integer(&b)); break; }
        case 12: {
            unsigned vr = byte(&b) % NV;
            char text[300];
            size_t n = byte(&b) % sizeof text;
            memset(text, 'a' + (int)(byte(&b) % 26), n);
            text[n] = '\0';
            if (byte(&b) & 1) set_string(c, vr, text);
            else set_named(c, VARIABLES[vr].name ? VARIABLES[vr].name : "", byte(&b) & 1 ? "on" : "limited", 0.0);
            break;
        }
        case 13: if (byte(&b) % 8 == 0) { reset(c); t = 0.0; } break;
        case 14: if (byte(&b) % 8 == 0) terminate(c); break;
        default: { unsigned k = byte(&b); configure(c, k); break; }
        }
        free(before);
    }
    if (saved) free_state(c, &saved);
    free_instance(c);
}

/* ------------------------------------------------------------------ hostile edits of real states */
static uint64_t rng = 88172645463325252ull;
static uint64_t next(void) {
    rng ^= rng << 13, rng ^= rng >> 7, rng ^= rng << 17;
    return rng;
}

static void mutate(unsigned long iterations) {
    static const double V[] = {NAN, INFINITY, -INFINITY, 1e308, -1e308, 0.0, -1.0, 2.2e-308, 1e300, 4.5e15,
                               9.3e18, -9.3e18, 2147483648.0, 1e9, 1e10};
    static const int32_t I[] = {0, -1, 5, 1000, 2147483647, -2147483647 - 1, 1 << 30, 255, 64, 65};
    unsigned long done = 0;
    for (unsigned long round = 0; done < iterations; round++) {
        int cs = round & 1;
        Instance c = started(cs, (unsigned)(round / 2), round % 3 == 0 ? 0.0 : 1.5, 3 + (int)(round % 5), 1e-3);
        if (!c) continue;
        size_t n;
        uint8_t *real = snapshot(c, &n);
        for (int j = 0; real && j < 200 && done < iterations; j++, done++) {
            uint8_t *bytes = (uint8_t *)malloc(n + 16);
            memcpy(bytes, real, n);
            memset(bytes + n, 0, 16);
            size_t len = n;
            int edits = 1 + (int)(next() % 3);
            for (int e = 0; e < edits; e++) {
                size_t at = STATE_HEADER_BYTES + (size_t)(next() % (n - STATE_HEADER_BYTES));
                switch (next() % 6) {
                case 0: case 1: if (at + 8 <= n) memcpy(bytes + at, &V[next() % 15], 8); break;
                case 2: if (at + 4 <= n) memcpy(bytes + at, &I[next() % 10], 4); break;
                case 3: bytes[at] = (uint8_t)next(); break;
                case 4: memset(bytes + at, 'A', n - at < 300 ? n - at : 300); break;
                default: at &= ~(size_t)7; if (at + 8 <= n) memcpy(bytes + at, &V[next() % 15], 8); break;
                }
            }
            if (next() % 8) fix_checksum(bytes, n);
            if (next() % 10 == 0) len = (size_t)(next() % (n + 16));  /* truncated or too long */
            restore(c, cs, bytes, len, next() % 2 ? 1e-3 : 0.1);
            free(bytes);
        }
        free(real);
        free_instance(c);
    }
}

static void scripts(unsigned long count) {
    uint8_t data[512];
    for (unsigned long k = 0; k < count; k++) {
        size_t n = 16 + (size_t)(next() % (sizeof data - 16));
        for (size_t j = 0; j < n; j++) data[j] = (uint8_t)next();
        data[1] = 1;  /* often initialise early: exit_init */
        run_script(data, n);
    }
}

#ifdef FUZZ_LIBFUZZER
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    run_script(data, size);
    return 0;
}
#else
int main(int argc, char **argv) {
    if (getenv("FUZZ_VERBOSE")) quiet = 0;
    if (argc >= 3 && strcmp(argv[1], "run") == 0) {
        for (int k = 2; k < argc; k++) {
            FILE *f = fopen(argv[k], "rb");
            uint8_t data[1 << 16];
            size_t n = f ? fread(data, 1, sizeof data, f) : 0;
            if (f) fclose(f);
            run_script(data, n);
        }
        return 0;
    }
    if (argc == 4 && (strcmp(argv[1], "mutate") == 0 || strcmp(argv[1], "script") == 0)) {
        rng ^= strtoull(argv[2], NULL, 10) * 0x9e3779b97f4a7c15ull;
        unsigned long n = strtoul(argv[3], NULL, 10);
        if (argv[1][0] == 'm') mutate(n);
        else scripts(n);
        printf("%s %lu: no finding (%lu edited states accepted, %lu refused)\n", argv[1], n, accepted, refused);
        return 0;
    }
    fprintf(stderr, "usage: %s run FILE... | mutate SEED N | script SEED N\n", argv[0]);
    return 2;
}
#endif
