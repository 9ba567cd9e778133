/* The version-neutral core of every native FMU (Co-Simulation and Model Exchange), written once.
 *
 * The model file (models/<stem>.c) implements the model API of model.h; this file implements, over
 * it, every rule of an FMU that the FMI 2.0 and FMI 3.0 adapters share (instance.h): the
 * call-sequence state machine (each function lists the phases it is allowed in; any other call gets
 * MODEL_ERROR and a logged message), argument checks, the variable table (start values, the allowed
 * range of each parameter, the inputs that must be finite), logging, FMU state get/set/serialize (a
 * validated byte layout of what defines the state, so a restored run repeats bit for bit and an edited
 * state is refused), the Co-Simulation step checks, and Model Exchange.  Messages name the FMI function
 * the host called and use its standard's words (ModelWords), given by the adapter.
 *
 * Bad values never reach the model and never change anything:
 *   - a set of a parameter outside its range, an unknown choice, a non-finite input, or a variable
 *     that cannot be set now: MODEL_ERROR, logged with the variable's name, the value and what is
 *     allowed; no value of that call is set;
 *   - an FMU state with any invalid field: MODEL_ERROR naming the field, the instance's state unchanged;
 *   - outputs that are not finite: MODEL_ERROR from the getter (never NaN or inf with MODEL_OK);
 *   - relations between parameters (model_check): MODEL_ERROR when Initialization Mode is to end, which
 *     leaves the instance in Initialization Mode so that valid values can be set;
 *   - a step with a bad time or step size, or a step the model refuses: MODEL_DISCARD with state,
 *     time and outputs unchanged; the instance stays at its last communication point, where a next
 *     step may continue (the state a restored FMU state would give).
 * Nothing here exits or aborts the host process.
 */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "instance.h"
#define MODEL_CORE_TABLES
#include "config.h" /* its second part: VARIABLES, model_nominals, DERIVATIVE_VRS */

#define ALL_PHASES INSTANCE_ALL_PHASES
/* Tolerance of a communication point against the expected time, relative to the step size (as the
 * pythonfmu slaves, slave_support.TIME_TOLERANCE). */
#define TIME_TOLERANCE 1e-6

/* ------------------------------------------------------------------ logging */
static int has_choice(const char *choices, const char *value) {
    size_t n = strlen(value);
    const char *p = choices;
    while (p && *p) {
        const char *end = strchr(p, '|');
        size_t len = end ? (size_t)(end - p) : strlen(p);
        if (len == n && strncmp(p, value, n) == 0) return 1;
        p = end ? end + 1 : NULL;
    }
    return 0;
}

/* "'a', 'b', 'c'" from "a|b|c" */
static const char *choice_list(const char *choices, char *buf, size_t size) {
    size_t j = 0;
    buf[0] = '\0';
    for (const char *p = choices; *p && j + 6 < size; p++) {
        if (p == choices) buf[j++] = '\'';
        if (*p == '|') {
            buf[j++] = '\'', buf[j++] = ',', buf[j++] = ' ', buf[j++] = '\'';
        } else {
            buf[j++] = *p;
        }
    }
    if (j > 0) buf[j++] = '\'';
    buf[j] = '\0';
    return buf;
}

static const char *category(ModelStatus status) {
    return status >= MODEL_ERROR ? "logStatusError" : status == MODEL_WARNING ? "logStatusWarning" : "logAll";
}

/* "<model> (<instance>): <message>" to the host through the adapter's emit. */
static void vlog(const ModelLogger *logger, int logging_on, const char *name, ModelStatus status,
                 const char *format, va_list ap) {
    char text[1024];
    if (!logger || !logger->emit || !logger->host_logger) return;
    if (status < MODEL_ERROR && !logging_on) return;
    int n = snprintf(text, sizeof text, "%s (%s): ", MODEL_NAME, name);
    if (n >= 0 && (size_t)n < sizeof text) vsnprintf(text + n, sizeof text - (size_t)n, format, ap);
    logger->emit(logger->host_logger, logger->host_env, name, status, category(status), text);
}

void model_log(ModelInstance *m, ModelStatus status, const char *format, ...) {
    va_list ap;
    va_start(ap, format);
    vlog(&m->logger, m->logging_on, m->instance_name, status, format, ap);
    va_end(ap);
}

void instance_log_before(const ModelLogger *logger, const char *instance_name, const char *format, ...) {
    va_list ap;
    va_start(ap, format);
    vlog(logger, 1, instance_name ? instance_name : "?", MODEL_ERROR, format, ap);
    va_end(ap);
}

int model_is(const ModelInstance *m, ValueReference vr, const char *choice) {
    return strcmp(m->v.s[vr], choice) == 0;
}

double model_softplus(double z) { return (z > 0.0 ? z : 0.0) + log1p(exp(-fabs(z))); }

double model_logistic(double z) {
    if (z >= 0.0) return 1.0 / (1.0 + exp(-z));
    double e = exp(z);
    return e / (1.0 + e);
}

long model_substeps(double dt, double max_step, long max_substeps) {
    double n = ceil(dt / max_step * (1.0 - 1e-9));
    if (!(n <= (double)max_substeps)) return 0;
    return n < 1.0 ? 1 : (long)n;
}

/* The step (t, dt) called by the host is refused; the instance stays at t_stay. */
static ModelStatus refuse_step(ModelInstance *m, double t, double dt, double t_stay, const char *format, va_list ap) {
    char reason[768];
    vsnprintf(reason, sizeof reason, format, ap);
    model_error(m, "%s(%.17g, %.17g) refused (%s); state, time and outputs stay at t = %.17g s: %s",
                m->words->do_step, t, dt, m->words->status[MODEL_DISCARD], t_stay, reason);
    return MODEL_DISCARD;
}

ModelStatus model_refuse_step(ModelInstance *m, double t, double dt, const char *format, ...) {
    va_list ap;
    va_start(ap, format);
    refuse_step(m, t, dt, t, format, ap);
    va_end(ap);
    return MODEL_DISCARD;
}

/* As model_refuse_step, for the core's own checks of a step called at t while the instance is at t_now. */
static ModelStatus refuse_call(ModelInstance *m, double t, double dt, double t_now, const char *format, ...) {
    va_list ap;
    va_start(ap, format);
    refuse_step(m, t, dt, t_now, format, ap);
    va_end(ap);
    return MODEL_DISCARD;
}

long model_step_substeps(ModelInstance *m, double t, double dt, double max_step) {
    long n = model_substeps(dt, max_step, MODEL_MAX_SUBSTEPS);
    if (n == 0)
        model_refuse_step(m, t, dt, "communication step size %.17g s needs more than %ld substeps of internal_step = "
                          "%.17g s; use shorter steps or a larger internal_step", dt, MODEL_MAX_SUBSTEPS, max_step);
    return n;
}

/* ------------------------------------------------------------------ the Co-Simulation stepper */
int model_same_step(double dt, double last) { return fabs(dt - last) <= MODEL_SAME_STEP * last; }

void model_rk4(ModelRhs f, const void *ctx, int n, double *y, long n_sub, double h) {
    double k1[MODEL_RK4_MAX], k2[MODEL_RK4_MAX], k3[MODEL_RK4_MAX], k4[MODEL_RK4_MAX], tmp[MODEL_RK4_MAX];
    if (n > MODEL_RK4_MAX) return;  /* a model error: the states stay */
    for (long j = 0; j < n_sub; j++) {
        double tj = (double)j * h;  /* the hold's argument, from the start of the step */
        f(ctx, tj + 0.0, y, k1);
        for (int i = 0; i < n; i++) tmp[i] = y[i] + 0.5 * h * k1[i];
        f(ctx, tj + 0.5 * h, tmp, k2);
        for (int i = 0; i < n; i++) tmp[i] = y[i] + 0.5 * h * k2[i];
        f(ctx, tj + 0.5 * h, tmp, k3);
        for (int i = 0; i < n; i++) tmp[i] = y[i] + h * k3[i];
        f(ctx, tj + h, tmp, k4);
        for (int i = 0; i < n; i++) y[i] = y[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

static void compose_step_map(const ModelInstance *m, ModelAdvance advance, int rows, int cols, long n_sub, double h,
                             double *G) {
    double z[MODEL_RK4_MAX], y[MODEL_RK4_MAX];
    for (int c = 0; c < cols && cols <= MODEL_RK4_MAX; c++) {
        memset(z, 0, sizeof z);
        z[c] = 1.0;
        advance(m, z, y, n_sub, h);
        for (int i = 0; i < rows; i++) G[i * cols + c] = y[i];
    }
}

const double *model_step_map(const ModelInstance *m, ModelAdvance advance, int rows, int cols, double dt, long n_sub,
                             const double *cache, double cache_dt, double *scratch) {
    if (model_same_step(dt, cache_dt)) return cache;
    compose_step_map(m, advance, rows, cols, n_sub, dt / (double)n_sub, scratch);
    return scratch;
}

void model_keep_step_map(const double *used, const double *scratch, double *cache, double *cache_dt, double dt,
                         int rows, int cols) {
    if (used != scratch) return;
    memcpy(cache, scratch, sizeof *cache * (size_t)rows * (size_t)cols);
    *cache_dt = dt;
}

ModelStatus model_restore_step_map(ModelInstance *m, ModelAdvance advance, int rows, int cols, double dt,
                                  double max_step, int linear, double *cache, double *cache_dt) {
    long n_sub = dt > 0.0 ? model_substeps(dt, max_step, MODEL_MAX_SUBSTEPS) : 0;
    if (dt != 0.0 && (!linear || n_sub == 0)) {
        model_error(m, "FMU state: field 'G_dt' (the step size of the cached step map) = %.17g s is invalid: "
                    "allowed is 0%s", dt, linear ? " or a step size > 0 s of at most the substep limit of "
                    "internal_step" : " (the configuration is not linear: no step map)");
        return MODEL_ERROR;
    }
    if (dt != 0.0) compose_step_map(m, advance, rows, cols, n_sub, dt / (double)n_sub, cache);
    *cache_dt = dt;
    return MODEL_OK;
}

/* ------------------------------------------------------------------ call-sequence checks */
/* The name of phase p in the instance's standard. */
static const char *phase_name(const ModelInstance *m, Phase p) {
    for (int bit = 0; bit < 9; bit++)
        if ((unsigned)p == 1u << bit) return m->words->phase[bit];
    return "an unknown phase";
}

/* 1 if function `name` may be called now (the phases in `allowed`); otherwise logs and returns 0. */
static int allowed(ModelInstance *m, const char *name, unsigned allowed_phases) {
    if (!m) return 0;
    if (m->v.phase & allowed_phases) return 1;
    model_error(m, "%s is not allowed in %s (see the %s standard's state machine)", name,
                phase_name(m, m->v.phase), m->words->standard);
    return 0;
}

int instance_allowed(ModelInstance *m, const char *fn, unsigned phases) { return allowed(m, fn, phases); }

ModelStatus instance_refuse(ModelInstance *m, const char *fn, const char *why) {
    if (m) model_error(m, "%s: %s", fn, why);
    return MODEL_ERROR;
}

#define NEED_ARRAY(m, name, ptr, n)                                            \
    if ((n) > 0 && !(ptr)) {                                                   \
        model_error((m), "%s: a NULL array for %zu values", name, (size_t)(n)); \
        return MODEL_ERROR;                                                      \
    }

#define GET_MASK (PHASE_INITIALIZATION | PHASE_EVENT | PHASE_CONTINUOUS_TIME | PHASE_STEP_COMPLETE | \
                  PHASE_STEP_FAILED | PHASE_TERMINATED | PHASE_ERROR)
#define FIXED_SET_MASK (PHASE_INSTANTIATED | PHASE_INITIALIZATION)
#define INPUT_SET_MASK (PHASE_INSTANTIATED | PHASE_INITIALIZATION | PHASE_EVENT | PHASE_CONTINUOUS_TIME | \
                        PHASE_STEP_COMPLETE)
#define STATE_MASK (PHASE_INSTANTIATED | PHASE_INITIALIZATION | PHASE_EVENT | PHASE_CONTINUOUS_TIME | \
                    PHASE_STEP_COMPLETE | PHASE_STEP_FAILED | PHASE_TERMINATED | PHASE_ERROR)

/* ------------------------------------------------------------------ variables */
static void set_start_values(ModelInstance *m) {
    memset(&m->v, 0, sizeof m->v);
    m->v.phase = PHASE_INSTANTIATED;
    for (ValueReference vr = 0; vr < NV; vr++) {
        const VariableInfo *info = &VARIABLES[vr];
        if (info->type == 'r') m->v.r[vr] = info->start;
        else if (info->type == 'i' || info->type == 'b') m->v.i[vr] = (int)info->start;
        else if (info->type == 's' && info->start_string)
            snprintf(m->v.s[vr], STRING_MAX, "%s", info->start_string);
    }
}

static const char *type_name(char type) {
    switch (type) {
    case 'r': return "Real";
    case 'i': return "Integer";
    case 'b': return "Boolean";
    case 's': return "String";
    }
    return "unused";
}

static const VariableInfo *variable(ModelInstance *m, const char *fn, ValueReference vr, char type) {
    if (vr >= NV || VARIABLES[vr].type != type) {
        model_error(m, "%s: value reference %u is not a %s variable of this FMU", fn, vr, type_name(type));
        return NULL;
    }
    return &VARIABLES[vr];
}

/* What is wrong with `value` for numeric variable `info`, written into `why`; 0 if it is allowed. */
static int numeric_problem(const VariableInfo *info, double value, char *why, size_t size) {
    int ok = 1;
    if (isnan(value) || (isinf(value) && !info->allow_inf)) ok = 0;
    if (info->has_min && (info->min_inclusive ? !(value >= info->min) : !(value > info->min))) ok = 0;
    if (info->has_max && !(value <= info->max)) ok = 0;
    if (ok) return 0;
    int n = snprintf(why, size, "a finite number");
    if (info->allow_inf) n += snprintf(why + n, size - (size_t)n, " or inf");
    if (info->has_min)
        n += snprintf(why + n, size - (size_t)n, " %s %.10g", info->min_inclusive ? ">=" : ">", info->min);
    if (info->has_max) snprintf(why + n, size - (size_t)n, "%s <= %.10g", info->has_min ? " and" : "", info->max);
    return 1;
}

/* May variable `info` be set now?  Logs and returns 0 if not. */
static int settable(ModelInstance *m, const char *fn, const VariableInfo *info) {
    if (info->causality == 'i') return allowed(m, fn, INPUT_SET_MASK);
    if (info->causality == 'p' && info->variability == 'f') {
        if (m->v.phase & FIXED_SET_MASK) return 1;
        model_error(m, "%s: parameter '%s' is fixed: it can be set only before %s", fn, info->name,
                    m->words->exit_initialization);
        return 0;
    }
    if (info->causality == 'p' && info->variability == 't') return allowed(m, fn, INPUT_SET_MASK);
    model_error(m, "%s: '%s' is %s, which cannot be set", fn, info->name,
                info->causality == 'o' ? "an output" : "a local variable");
    return 0;
}

static void changed(ModelInstance *m, ValueReference vr, const VariableInfo *info) {
    m->v.outputs_valid = 0;
    if (info->causality == 'i') model_input_changed(m, vr);
}

/* Every parameter against its range (the values set are checked when set; start values of a design
 * variant are checked here), then the model's relations. */
static ModelStatus check_parameters(ModelInstance *m) {
    ModelStatus status = MODEL_OK;
    char why[256];
    for (ValueReference vr = 0; vr < NV; vr++) {
        const VariableInfo *info = &VARIABLES[vr];
        if (info->causality != 'p') continue;
        if ((info->type == 'r' || info->type == 'i') &&
            numeric_problem(info, info->type == 'r' ? m->v.r[vr] : (double)m->v.i[vr], why, sizeof why)) {
            model_error(m, "parameter '%s' = %.17g%s%s is invalid: allowed is %s", info->name,
                        info->type == 'r' ? m->v.r[vr] : (double)m->v.i[vr], *info->unit ? " " : "",
                        info->unit, why);
            status = MODEL_ERROR;
        } else if (info->type == 's' && info->choices && !has_choice(info->choices, m->v.s[vr])) {
            char list[512];
            model_error(m, "parameter '%s' = '%s' is invalid: allowed is one of %s", info->name, m->v.s[vr],
                        choice_list(info->choices, list, sizeof list));
            status = MODEL_ERROR;
        }
    }
    return status == MODEL_OK ? model_check(m) : status;
}

/* After model_outputs: MODEL_OK (outputs valid) if every output is finite; else MODEL_ERROR, logged with the
 * first output that is not (no NaN or inf is ever returned with MODEL_OK). */
static ModelStatus finite_outputs(ModelInstance *m, const char *what) {
    for (ValueReference vr = 0; vr < NV; vr++)
        if (VARIABLES[vr].type == 'r' && VARIABLES[vr].causality == 'o' && !isfinite(m->v.r[vr])) {
            model_error(m, "%s are not finite at t = %.17g s (output '%s' = %.17g): refused (%s); check the "
                        "parameters, inputs and states", what, m->v.time, VARIABLES[vr].name, m->v.r[vr],
                        m->words->status[MODEL_ERROR]);
            m->v.outputs_valid = 0;
            return MODEL_ERROR;
        }
    m->v.outputs_valid = 1;
    return MODEL_OK;
}

/* Outputs (and the state variables' and derivatives' values) up to date in m->v.r. */
static ModelStatus update_outputs(ModelInstance *m) {
    if (m->v.outputs_valid) return MODEL_OK;
    if (!m->v.started) {  /* Initialization Mode: the outputs of the initial state, from a scratch copy */
        ModelInstance *tmp = (ModelInstance *)malloc(sizeof *tmp);
        if (!tmp) {
            model_error(m, "out of memory");
            return MODEL_ERROR;
        }
        memcpy(tmp, m, sizeof *tmp);
        tmp->cache = NULL;  /* the copy's own derived data, released below */
        ModelStatus status = check_parameters(tmp);
        if (status == MODEL_OK) status = model_initialize(tmp);
        if (status == MODEL_OK) model_outputs(tmp);
        if (status == MODEL_OK)
            for (ValueReference vr = 0; vr < NV; vr++)
                if (VARIABLES[vr].causality == 'o' || VARIABLES[vr].causality == 'l') m->v.r[vr] = tmp->v.r[vr];
#ifdef MODEL_HAS_CACHE
        model_free_cache(tmp);
#endif
        free(tmp);
        return status == MODEL_OK ? finite_outputs(m, "the initial outputs") : status;
    }
    model_outputs(m);
#if NX > 0
    double dx[NX];
    if (model_derivatives(m, m->v.x, dx) == MODEL_OK)
        for (int k = 0; k < NX; k++) m->v.r[DERIVATIVE_VRS[k]] = dx[k];
#endif
    return finite_outputs(m, "the outputs");
}

/* ------------------------------------------------------------------ instances and the phases */
ModelInstance *instance_new(const char *fn, const char *name, ModelInterface type, const char *token,
                            const char *token_word, const ModelLogger *logger, const ModelWords *words,
                            int logging_on) {
    if (!name || !*name) {
        instance_log_before(logger, name, "%s: the instance name must not be empty", fn);
        return NULL;
    }
    if (!token || strcmp(token, MODEL_GUID) != 0) {
        instance_log_before(logger, name, "%s: %s '%s' is not this FMU's '%s'", fn, token_word,
                            token ? token : "(null)", MODEL_GUID);
        return NULL;
    }
    ModelInstance *m = (ModelInstance *)calloc(1, sizeof *m);
    char *copy = (char *)malloc(strlen(name) + 1);
    if (!m || !copy) {
        free(m);
        free(copy);
        instance_log_before(logger, name, "%s: out of memory", fn);
        return NULL;
    }
    strcpy(copy, name);
    m->instance_name = copy;
    m->type = type;
    if (logger) m->logger = *logger;  /* the host's callback and environment, kept as given */
    m->words = words;
    m->logging_on = logging_on ? 1 : 0;
    set_start_values(m);
    return m;
}

void instance_free(ModelInstance *m) {
    if (!m) return;
#ifdef MODEL_HAS_CACHE
    model_free_cache(m);
#endif
    free(m->instance_name);
    free(m);
}

ModelStatus instance_set_debug_logging(ModelInstance *m, const char *fn, int on, size_t n,
                                       const char *const categories[]) {
    if (!allowed(m, fn, ALL_PHASES & ~PHASE_FATAL)) return MODEL_ERROR;
    NEED_ARRAY(m, fn, categories, n);
    for (size_t k = 0; k < n; k++)
        if (!categories[k] || (strcmp(categories[k], "logStatusError") && strcmp(categories[k], "logStatusWarning") &&
                               strcmp(categories[k], "logAll"))) {
            model_error(m, "%s: unknown log category '%s' (allowed: logStatusError, logStatusWarning, logAll)", fn,
                        categories[k] ? categories[k] : "(null)");
            return MODEL_ERROR;
        }
    m->logging_on = on ? 1 : 0;
    return MODEL_OK;
}

ModelStatus instance_setup(ModelInstance *m, const char *fn, double start, int stop_defined, double stop) {
    if (!allowed(m, fn, PHASE_INSTANTIATED)) return MODEL_ERROR;
    if (!(fabs(start) <= MODEL_TIME_MAX) || (stop_defined && !(stop >= start))) {
        model_error(m, "%s: start time %.17g s and stop time %.17g s are invalid: allowed is a start time with "
                    "|startTime| <= %.10g s and a stop time >= it", fn, start, stop, MODEL_TIME_MAX);
        return MODEL_ERROR;
    }
    m->v.time = start;
    return MODEL_OK;
}

ModelStatus instance_enter_initialization(ModelInstance *m, const char *fn) {
    if (!allowed(m, fn, PHASE_INSTANTIATED)) return MODEL_ERROR;
    m->v.phase = PHASE_INITIALIZATION;
    m->v.outputs_valid = 0;
    return MODEL_OK;
}

ModelStatus instance_exit_initialization(ModelInstance *m, const char *fn) {
    if (!allowed(m, fn, PHASE_INITIALIZATION)) return MODEL_ERROR;
    ModelStatus status = check_parameters(m);
    if (status == MODEL_OK) status = model_initialize(m);
    if (status != MODEL_OK) {
        model_error(m, "%s failed: set valid parameters and call it again", fn);
        return MODEL_ERROR;
    }
    m->v.started = 1;
    m->v.outputs_valid = 0;
    m->v.phase = m->type == MODEL_COSIMULATION ? PHASE_STEP_COMPLETE : PHASE_EVENT;
    return MODEL_OK;
}

ModelStatus instance_terminate(ModelInstance *m, const char *fn) {
    if (!allowed(m, fn, PHASE_EVENT | PHASE_CONTINUOUS_TIME | PHASE_STEP_COMPLETE | PHASE_STEP_FAILED))
        return MODEL_ERROR;
    m->v.phase = PHASE_TERMINATED;
    return MODEL_OK;
}

ModelStatus instance_reset(ModelInstance *m, const char *fn) {
    if (!allowed(m, fn, ALL_PHASES & ~PHASE_FATAL)) return MODEL_ERROR;
    set_start_values(m);
    return MODEL_OK;
}

/* ------------------------------------------------------------------ get and set */
/* 1 if the n value references are variables of `type` and the arrays are there; else logs and returns 0. */
static int variables_of(ModelInstance *m, const char *fn, char type, const ValueReference vr[], size_t n,
                        const void *values) {
    if (n > 0 && (!vr || !values)) {
        model_error(m, "%s: a NULL array for %zu values", fn, n);
        return 0;
    }
    for (size_t k = 0; k < n; k++)
        if (!variable(m, fn, vr[k], type)) return 0;
    return 1;
}

ModelStatus instance_get_real(ModelInstance *m, const char *fn, const ValueReference vr[], size_t n, double out[]) {
    if (!allowed(m, fn, GET_MASK) || !variables_of(m, fn, 'r', vr, n, out)) return MODEL_ERROR;
    ModelStatus status = update_outputs(m);
    if (status != MODEL_OK) return status;
    for (size_t k = 0; k < n; k++) out[k] = m->v.r[vr[k]];
    return MODEL_OK;
}

ModelStatus instance_get_int(ModelInstance *m, const char *fn, char type, const ValueReference vr[], size_t n,
                             int out[]) {
    if (!allowed(m, fn, GET_MASK) || !variables_of(m, fn, type, vr, n, out)) return MODEL_ERROR;
    for (size_t k = 0; k < n; k++) out[k] = m->v.i[vr[k]];
    return MODEL_OK;
}

ModelStatus instance_get_string(ModelInstance *m, const char *fn, const ValueReference vr[], size_t n,
                                const char *out[]) {
    if (!allowed(m, fn, GET_MASK) || !variables_of(m, fn, 's', vr, n, out)) return MODEL_ERROR;
    for (size_t k = 0; k < n; k++) out[k] = m->v.s[vr[k]];
    return MODEL_OK;
}

/* The problem of setting value k (of `type`) now, logged; 0 if there is none. */
static int set_problem(ModelInstance *m, const char *fn, char type, ValueReference vr, const double *real,
                       const int *integer, const char *text) {
    char why[256];
    const VariableInfo *info = variable(m, fn, vr, type);
    if (!info || !settable(m, fn, info)) return 1;
    if (type == 'r' && numeric_problem(info, *real, why, sizeof why)) {
        model_error(m, "%s '%s' = %.17g%s%s is invalid: allowed is %s; the value %.17g is kept",
                    info->causality == 'i' ? "input" : "parameter", info->name, *real, *info->unit ? " " : "",
                    info->unit, why, m->v.r[vr]);
        return 1;
    }
    if (type == 'i' && numeric_problem(info, (double)*integer, why, sizeof why)) {
        model_error(m, "parameter '%s' = %d is invalid: allowed is an integer%s; the value %d is kept", info->name,
                    *integer, why + strlen("a finite number"), m->v.i[vr]);
        return 1;
    }
    if (type == 's' && (!text || strlen(text) >= STRING_MAX || (info->choices && !has_choice(info->choices, text)))) {
        char list[512];
        model_error(m, "parameter '%s' = '%.200s' is invalid: allowed is %s%s; the value '%s' is kept", info->name,
                    text ? text : "(null)", info->choices ? "one of " : "a string shorter than 256 bytes",
                    info->choices ? choice_list(info->choices, list, sizeof list) : "", m->v.s[vr]);
        return 1;
    }
    return 0;
}

/* One setter for every type: each value checked first (a refused call changes nothing), then written. */
static ModelStatus set_values(ModelInstance *m, const char *fn, char type, const ValueReference vr[], size_t n,
                              const double real[], const int integer[], const char *const text[]) {
    const void *values = type == 'r' ? (const void *)real : type == 's' ? (const void *)text : (const void *)integer;
    if (!allowed(m, fn, INPUT_SET_MASK)) return MODEL_ERROR;
    NEED_ARRAY(m, fn, vr, n);
    NEED_ARRAY(m, fn, values, n);
    int refused = 0;
    for (size_t k = 0; k < n; k++)
        refused |= set_problem(m, fn, type, vr[k], real ? real + k : NULL, integer ? integer + k : NULL,
                               text ? text[k] : NULL);
    if (refused) {
        if (n > 1)
            model_error(m, "%s: none of the %zu values is set (a call with a refused value changes nothing)", fn, n);
        return MODEL_ERROR;
    }
    for (size_t k = 0; k < n; k++) {
        if (type == 'r') m->v.r[vr[k]] = real[k];
        else if (type == 's') snprintf(m->v.s[vr[k]], STRING_MAX, "%s", text[k]);
        else m->v.i[vr[k]] = type == 'b' ? (integer[k] ? 1 : 0) : integer[k];
        changed(m, vr[k], &VARIABLES[vr[k]]);
    }
    return MODEL_OK;
}

ModelStatus instance_set_real(ModelInstance *m, const char *fn, const ValueReference vr[], size_t n,
                              const double value[]) {
    return set_values(m, fn, 'r', vr, n, value, NULL, NULL);
}

ModelStatus instance_set_int(ModelInstance *m, const char *fn, char type, const ValueReference vr[], size_t n,
                             const int value[]) {
    return set_values(m, fn, type, vr, n, NULL, value, NULL);
}

ModelStatus instance_set_string(ModelInstance *m, const char *fn, const ValueReference vr[], size_t n,
                                const char *const value[]) {
    return set_values(m, fn, 's', vr, n, NULL, NULL, value);
}

/* ------------------------------------------------------------------ FMU state */
/* An FMU state, in memory (the get-state functions) and serialized, is one byte string: untrusted input when
 * it comes back (a host stores it on disk).  Layout (native byte order, no padding):
 *
 *   header   u32 magic "FMU2", u32 format version, u32 size in bytes, u32 checksum (FNV-1a of the
 *            payload), char GUID[64] (NUL padded)
 *   payload  i32 interface (ModelInterface), i32 phase, f64 time,
 *            per parameter and input in value-reference order: f64 (Real), i32 (Integer, Boolean),
 *            u32 length + char[STRING_MAX] (String: the bytes, a NUL at `length`, zeros after it),
 *            f64 x[NX] (continuous states), f64 extra[MODEL_STATE_EXTRA] (model_save_extra)
 *
 * Outputs, ModelData and caches are derived data: never stored, re-derived on restore by
 * model_initialize on a scratch instance.  Restoring validates every field as the setters do, and the
 * instance changes only when all of them are valid (state_read). */
#define STATE_MAGIC 0x464d5532u /* "FMU2" */
#define STATE_VERSION 2u
#define STATE_GUID_BYTES 64
#define STATE_HEADER_BYTES (4 * 4 + STATE_GUID_BYTES)
#define EXTRA_ALLOC (MODEL_STATE_EXTRA > 0 ? MODEL_STATE_EXTRA : 1)
#define STARTED_PHASES (PHASE_EVENT | PHASE_CONTINUOUS_TIME | PHASE_STEP_COMPLETE | PHASE_STEP_FAILED | \
                        PHASE_TERMINATED | PHASE_ERROR)

static uint32_t fnv1a(const unsigned char *p, size_t n) {
    uint32_t h = 2166136261u;
    for (size_t k = 0; k < n; k++) h = (h ^ p[k]) * 16777619u;
    return h;
}

static void put(unsigned char *out, size_t *at, const void *value, size_t n) {
    if (out) memcpy(out + *at, value, n);
    *at += n;
}

static int stored(const VariableInfo *info) {
    return info->type && (info->causality == 'p' || info->causality == 'i');
}

/* Write the state of m into out (NULL: count only); returns its size in bytes. */
static size_t state_write(const ModelInstance *m, unsigned char *out) {
    size_t at = STATE_HEADER_BYTES;
    int32_t type = (int32_t)m->type, phase = (int32_t)m->v.phase;
    put(out, &at, &type, 4);
    put(out, &at, &phase, 4);
    put(out, &at, &m->v.time, 8);
    for (ValueReference vr = 0; vr < NV; vr++) {
        const VariableInfo *info = &VARIABLES[vr];
        if (!stored(info)) continue;
        if (info->type == 'r') {
            put(out, &at, &m->v.r[vr], 8);
        } else if (info->type == 'i' || info->type == 'b') {
            int32_t i = (int32_t)m->v.i[vr];
            put(out, &at, &i, 4);
        } else {
            char text[STRING_MAX] = {0};
            uint32_t n = 0;
            while (n < STRING_MAX - 1 && m->v.s[vr][n]) n++;
            memcpy(text, m->v.s[vr], n);
            put(out, &at, &n, 4);
            put(out, &at, text, STRING_MAX);
        }
    }
    put(out, &at, m->v.x, 8 * (size_t)NX);
    double extra[EXTRA_ALLOC] = {0.0};
#if MODEL_STATE_EXTRA > 0
    if (out && m->v.started) model_save_extra(m, extra);
#endif
    put(out, &at, extra, 8 * (size_t)MODEL_STATE_EXTRA);
    if (out) {
        uint32_t head[4] = {STATE_MAGIC, STATE_VERSION, (uint32_t)at, 0u};
        char guid[STATE_GUID_BYTES] = {0};
        head[3] = fnv1a(out + STATE_HEADER_BYTES, at - STATE_HEADER_BYTES);
        strncpy(guid, MODEL_GUID, sizeof guid - 1);
        memcpy(out, head, sizeof head);
        memcpy(out + sizeof head, guid, sizeof guid);
    }
    return at;
}

static size_t state_size(void) {
    static size_t size = 0;  /* the same for every instance of this FMU (a benign race: same value) */
    if (!size) {
        ModelInstance probe;
        memset(&probe, 0, sizeof probe);
        size = state_write(&probe, NULL);
    }
    return size;
}

static void take(const unsigned char *bytes, size_t *at, void *value, size_t n) {
    memcpy(value, bytes + *at, n);
    *at += n;
}

static const char *interface_name(int32_t type) {
    return type == MODEL_COSIMULATION ? "Co-Simulation" : type == MODEL_EXCHANGE ? "Model Exchange" : "unknown";
}

/* 1 if phase is one a state of an instance of interface `type` can be in. */
static int valid_phase(int32_t phase, ModelInterface type) {
    unsigned p = (unsigned)phase;
    if (phase <= 0 || !(p & STATE_MASK) || (p & (p - 1))) return 0;  /* exactly one phase bit, a storable one */
    if (type == MODEL_COSIMULATION) return !(p & (PHASE_EVENT | PHASE_CONTINUOUS_TIME));
    return !(p & (PHASE_STEP_COMPLETE | PHASE_STEP_FAILED));
}

/* Validate the serialized state `bytes` for instance m field by field, as the setters check values,
 * on a scratch copy of m that re-derives everything else; with `apply`, commit it to m.  On any
 * problem log it (naming the field) and return MODEL_ERROR with m unchanged. */
static ModelStatus state_read(ModelInstance *m, const char *fn, const unsigned char *bytes, size_t size, int apply) {
    size_t need = state_size(), at = STATE_HEADER_BYTES;
    uint32_t head[4];
    char guid[STATE_GUID_BYTES] = {0}, why[256];
    if (!bytes || size != need) {
        model_error(m, "%s: %zu bytes are not an FMU state of this FMU (%zu bytes); the instance keeps its state",
                    fn, bytes ? size : (size_t)0, need);
        return MODEL_ERROR;
    }
    memcpy(head, bytes, sizeof head);
    strncpy(guid, MODEL_GUID, sizeof guid - 1);
    if (head[0] != STATE_MAGIC || head[2] != need || memcmp(bytes + sizeof head, guid, sizeof guid) != 0) {
        model_error(m, "%s: not an FMU state of this FMU (%s): its magic number, size or GUID differ; the "
                    "instance keeps its state", fn, MODEL_GUID);
        return MODEL_ERROR;
    }
    if (head[1] != STATE_VERSION) {
        model_error(m, "%s: field 'version' = %u is invalid: this FMU reads FMU state format %u; the instance "
                    "keeps its state", fn, head[1], STATE_VERSION);
        return MODEL_ERROR;
    }
    if (fnv1a(bytes + STATE_HEADER_BYTES, need - STATE_HEADER_BYTES) != head[3]) {
        model_error(m, "%s: field 'checksum' does not match the state's bytes: the state is corrupted; the "
                    "instance keeps its state", fn);
        return MODEL_ERROR;
    }
    int32_t type, phase;
    double time;
    take(bytes, &at, &type, 4);
    take(bytes, &at, &phase, 4);
    take(bytes, &at, &time, 8);
    if (type != (int32_t)m->type) {
        model_error(m, "%s: field 'interface' = %d is invalid: the state is of an instance of interface %s, this "
                    "instance is %s; the instance keeps its state", fn, (int)type, interface_name(type),
                    interface_name(m->type));
        return MODEL_ERROR;
    }
    if (!valid_phase(phase, m->type)) {
        model_error(m, "%s: field 'phase' = %d is invalid: allowed is one phase of a %s instance; the instance "
                    "keeps its state", fn, (int)phase, interface_name(m->type));
        return MODEL_ERROR;
    }
    if (!(isfinite(time) && fabs(time) <= MODEL_TIME_MAX)) {
        model_error(m, "%s: field 'time' = %.17g s is invalid: allowed is a finite number with |time| <= %.10g s; "
                    "the instance keeps its state", fn, time, MODEL_TIME_MAX);
        return MODEL_ERROR;
    }
    ModelInstance *tmp = (ModelInstance *)malloc(sizeof *tmp);
    if (!tmp) {
        model_error(m, "%s: out of memory", fn);
        return MODEL_ERROR;
    }
    memcpy(tmp, m, sizeof *tmp);
    tmp->cache = NULL;  /* the scratch copy's own derived data */
    set_start_values(tmp);
    tmp->v.phase = (Phase)phase;
    tmp->v.time = time;
    int started = ((unsigned)phase & STARTED_PHASES) != 0;
    ModelStatus status = MODEL_OK;
    for (ValueReference vr = 0; vr < NV; vr++) {
        const VariableInfo *info = &VARIABLES[vr];
        if (!stored(info)) continue;
        if (info->type == 'r') {
            double value;
            take(bytes, &at, &value, 8);
            if (numeric_problem(info, value, why, sizeof why)) {
                model_error(m, "%s: field '%s' = %.17g%s%s is invalid: allowed is %s", fn, info->name, value,
                            *info->unit ? " " : "", info->unit, why);
                status = MODEL_ERROR;
            } else {
                tmp->v.r[vr] = value;
            }
        } else if (info->type == 'i' || info->type == 'b') {
            int32_t value;
            take(bytes, &at, &value, 4);
            int bad = info->type == 'b' ? (value != 0 && value != 1)
                                        : numeric_problem(info, (double)value, why, sizeof why);
            if (bad) {
                model_error(m, "%s: field '%s' = %d is invalid: allowed is %s", fn, info->name, (int)value,
                            info->type == 'b' ? "0 or 1" : why);
                status = MODEL_ERROR;
            } else {
                tmp->v.i[vr] = (int)value;
            }
        } else {
            uint32_t n;
            char text[STRING_MAX];
            take(bytes, &at, &n, 4);
            take(bytes, &at, text, STRING_MAX);
            int ok = n < STRING_MAX && memchr(text, '\0', n) == NULL;
            for (size_t k = n; ok && k < STRING_MAX; k++) ok = text[k] == '\0';  /* NUL at n, zeros after */
            if (!ok) {
                model_error(m, "%s: field '%s' is invalid: allowed is a string of its stated length (%u) < %d bytes "
                            "with a terminating NUL and zeros after it", fn, info->name, n, STRING_MAX);
                status = MODEL_ERROR;
            } else if (info->choices && !has_choice(info->choices, text)) {
                char list[512];
                model_error(m, "%s: field '%s' = '%s' is invalid: allowed is one of %s", fn, info->name, text,
                            choice_list(info->choices, list, sizeof list));
                status = MODEL_ERROR;
            } else {
                memcpy(tmp->v.s[vr], text, STRING_MAX);
            }
        }
    }
    double x[NX_ALLOC] = {0.0}, extra[EXTRA_ALLOC] = {0.0};
    take(bytes, &at, x, 8 * (size_t)NX);
    take(bytes, &at, extra, 8 * (size_t)MODEL_STATE_EXTRA);
    for (int k = 0; k < NX + MODEL_STATE_EXTRA; k++) {
        double value = k < NX ? x[k] : extra[k - NX];
        if (!isfinite(value) || (!started && value != 0.0)) {
            model_error(m, "%s: field '%s[%d]' = %.17g is invalid: allowed is a finite number%s", fn,
                        k < NX ? "x" : "extra", k < NX ? k : k - NX, value,
                        started ? "" : " (0 before initialisation)");
            status = MODEL_ERROR;
        }
    }
    if (status == MODEL_OK && started) {
        status = check_parameters(tmp);  /* the ranges again, and the model's relations */
        if (status == MODEL_OK) status = model_initialize(tmp);  /* re-derive ModelData and caches */
        if (status == MODEL_OK) memcpy(tmp->v.x, x, sizeof x);
#if MODEL_STATE_EXTRA > 0
        if (status == MODEL_OK) status = model_restore_extra(tmp, extra);
#endif
    }
    tmp->v.started = started;
    tmp->v.outputs_valid = 0;
    if (status == MODEL_OK && apply) {
#ifdef MODEL_HAS_CACHE
        model_free_cache(m);
#endif
        m->v = tmp->v;
        m->cache = tmp->cache;
        tmp->cache = NULL;
    }
    if (status != MODEL_OK)
        model_error(m, "%s: the FMU state is refused (see above); the instance keeps its state", fn);
#ifdef MODEL_HAS_CACHE
    model_free_cache(tmp);
#endif
    free(tmp);
    return status == MODEL_OK ? MODEL_OK : MODEL_ERROR;
}

/* 1 if `state` is an FMU state made by this FMU's get-state or deserialize (its header; the payload was
 * validated when it was made); otherwise logs and returns 0. */
static int own_state(ModelInstance *m, const char *fn, const void *state) {
    uint32_t head[3];
    if (state) memcpy(head, state, sizeof head);
    if (!state || head[0] != STATE_MAGIC || head[2] != state_size()) {
        model_error(m, "%s: not an FMU state of this FMU (%s)", fn, MODEL_GUID);
        return 0;
    }
    return 1;
}

ModelStatus instance_get_state(ModelInstance *m, const char *fn, void **state) {
    if (!allowed(m, fn, STATE_MASK)) return MODEL_ERROR;
    NEED_ARRAY(m, fn, state, 1);
    unsigned char *blob = (unsigned char *)*state;
    if (blob && !own_state(m, fn, blob)) return MODEL_ERROR;
    if (!blob) blob = (unsigned char *)calloc(1, state_size());
    if (!blob) {
        model_error(m, "%s: out of memory", fn);
        return MODEL_ERROR;
    }
    state_write(m, blob);
    *state = blob;
    return MODEL_OK;
}

ModelStatus instance_set_state(ModelInstance *m, const char *fn, const void *state) {
    if (!allowed(m, fn, STATE_MASK) || !own_state(m, fn, state)) return MODEL_ERROR;
    return state_read(m, fn, (const unsigned char *)state, state_size(), 1);
}

ModelStatus instance_free_state(ModelInstance *m, const char *fn, void **state) {
    if (!allowed(m, fn, ALL_PHASES & ~PHASE_FATAL)) return MODEL_ERROR;
    if (state) {
        free(*state);
        *state = NULL;
    }
    return MODEL_OK;
}

ModelStatus instance_state_size(ModelInstance *m, const char *fn, const void *state, size_t *size) {
    if (!allowed(m, fn, ALL_PHASES & ~PHASE_FATAL)) return MODEL_ERROR;
    NEED_ARRAY(m, fn, size, 1);
    if (!own_state(m, fn, state)) return MODEL_ERROR;
    *size = state_size();
    return MODEL_OK;
}

ModelStatus instance_serialize(ModelInstance *m, const char *fn, const void *state, unsigned char bytes[],
                               size_t size) {
    if (!allowed(m, fn, ALL_PHASES & ~PHASE_FATAL) || !own_state(m, fn, state)) return MODEL_ERROR;
    if (!bytes || size < state_size()) {
        model_error(m, "%s: buffer of %zu bytes is too small: %zu needed", fn, size, state_size());
        return MODEL_ERROR;
    }
    memcpy(bytes, state, state_size());
    return MODEL_OK;
}

ModelStatus instance_deserialize(ModelInstance *m, const char *fn, const unsigned char bytes[], size_t size,
                                 void **state) {
    if (!allowed(m, fn, ALL_PHASES & ~PHASE_FATAL)) return MODEL_ERROR;
    NEED_ARRAY(m, fn, state, 1);
    if (*state && !own_state(m, fn, *state)) return MODEL_ERROR;
    /* validated now (not applied), so that a bad state is refused here and a set gets a good one */
    if (state_read(m, fn, bytes, size, 0) != MODEL_OK) return MODEL_ERROR;
    unsigned char *blob = (unsigned char *)(*state ? *state : malloc(state_size()));
    if (!blob) {
        model_error(m, "%s: out of memory", fn);
        return MODEL_ERROR;
    }
    memcpy(blob, bytes, state_size());
    *state = blob;
    return MODEL_OK;
}

/* ------------------------------------------------------------------ Co-Simulation */
ModelStatus instance_do_step(ModelInstance *m, const char *fn, double t, double h) {
    if (!allowed(m, fn, PHASE_STEP_COMPLETE)) return MODEL_ERROR;
    if (m->type != MODEL_COSIMULATION) {
        model_error(m, "%s is a Co-Simulation function; this instance is Model Exchange", fn);
        return MODEL_ERROR;
    }
    double t_now = m->v.time, tol = TIME_TOLERANCE * h + 1e-12 * fabs(t_now);
    if (!(isfinite(h) && h > 0.0))
        return refuse_call(m, t, h, t_now, "communication step size %.17g s is invalid: allowed is a finite number > "
                           "0 s", h);
    if (!(fabs(t - t_now) <= tol))
        return refuse_call(m, t, h, t_now, "currentCommunicationPoint %.17g s does not follow the last communication "
                           "point: expected %.17g s (tolerance %.3g s)", t, t_now, tol);
    if (!(fabs(t_now + h) <= MODEL_TIME_MAX))
        return refuse_call(m, t, h, t_now, "the step would end at %.17g s, beyond |time| <= %.10g s", t_now + h,
                           MODEL_TIME_MAX);
    ModelStatus status = model_do_step(m, t_now, h);
    if (status != MODEL_OK) return status > MODEL_DISCARD ? MODEL_ERROR : MODEL_DISCARD;
    m->v.time = t + h;
    m->v.outputs_valid = 0;
    return MODEL_OK;
}

/* ------------------------------------------------------------------ Model Exchange */
/* 1 if the Model Exchange function fn may be called now (one of `phases`) on this instance and, for a
 * function with an array of the continuous states (`array`), if its n values (at p) match the NX states;
 * otherwise logs and returns 0. */
static int me_allowed(ModelInstance *m, const char *fn, unsigned phases, int array, size_t n, const void *p) {
    if (!allowed(m, fn, phases)) return 0;
    if (m->type != MODEL_EXCHANGE) {
        model_error(m, "%s is a Model Exchange function; this instance is Co-Simulation", fn);
        return 0;
    }
    if (!array || (n == (size_t)NX && (n == 0 || p))) return 1;
    model_error(m, "%s: an array of %zu values, this FMU has %d continuous states", fn, n, NX);
    return 0;
}
#define NO_ARRAY 0, 0, NULL

#define ME_PHASES (PHASE_EVENT | PHASE_CONTINUOUS_TIME | PHASE_TERMINATED | PHASE_ERROR)

ModelStatus instance_enter_event_mode(ModelInstance *m, const char *fn) {
    if (!me_allowed(m, fn, PHASE_EVENT | PHASE_CONTINUOUS_TIME, NO_ARRAY)) return MODEL_ERROR;
    m->v.phase = PHASE_EVENT;
    return MODEL_OK;
}

ModelStatus instance_update_discrete_states(ModelInstance *m, const char *fn) {
    if (!me_allowed(m, fn, PHASE_EVENT, NO_ARRAY)) return MODEL_ERROR;
    return MODEL_OK;
}

ModelStatus instance_enter_continuous_time_mode(ModelInstance *m, const char *fn) {
    if (!me_allowed(m, fn, PHASE_EVENT, NO_ARRAY)) return MODEL_ERROR;
    m->v.phase = PHASE_CONTINUOUS_TIME;
    return MODEL_OK;
}

ModelStatus instance_completed_integrator_step(ModelInstance *m, const char *fn) {
    if (!me_allowed(m, fn, PHASE_CONTINUOUS_TIME, NO_ARRAY)) return MODEL_ERROR;
#ifdef MODEL_HAS_COMPLETED_STEP
    model_completed_integrator_step(m);
#endif
    return MODEL_OK;
}

ModelStatus instance_set_time(ModelInstance *m, const char *fn, double time) {
    if (!me_allowed(m, fn, PHASE_EVENT | PHASE_CONTINUOUS_TIME, NO_ARRAY)) return MODEL_ERROR;
    if (!(fabs(time) <= MODEL_TIME_MAX)) {
        model_error(m, "%s: time %.17g s is invalid: allowed is a finite number with |time| <= %.10g s", fn, time,
                    MODEL_TIME_MAX);
        return MODEL_ERROR;
    }
    m->v.time = time;
    m->v.outputs_valid = 0;
    return MODEL_OK;
}

ModelStatus instance_set_states(ModelInstance *m, const char *fn, const double x[], size_t n) {
    if (!me_allowed(m, fn, PHASE_CONTINUOUS_TIME, 1, n, x)) return MODEL_ERROR;
    for (size_t k = 0; k < n; k++)
        if (!isfinite(x[k])) {
            model_error(m, "%s: state %zu = %.17g is invalid: allowed is a finite number; the states are kept", fn, k,
                        x[k]);
            return MODEL_ERROR;
        }
    for (size_t k = 0; k < n; k++) m->v.x[k] = x[k];
    m->v.outputs_valid = 0;
    return MODEL_OK;
}

ModelStatus instance_get_derivatives(ModelInstance *m, const char *fn, double dx[], size_t n) {
    if (!me_allowed(m, fn, ME_PHASES, 1, n, dx)) return MODEL_ERROR;
#if NX > 0
    return model_derivatives(m, m->v.x, dx);
#else
    return MODEL_OK;
#endif
}

ModelStatus instance_get_event_indicators(ModelInstance *m, const char *fn, size_t n) {
    if (!me_allowed(m, fn, ME_PHASES, NO_ARRAY)) return MODEL_ERROR;
    if (n != 0) {
        model_error(m, "%s: %zu indicators asked, this FMU has none", fn, n);
        return MODEL_ERROR;
    }
    return MODEL_OK;
}

ModelStatus instance_get_states(ModelInstance *m, const char *fn, double x[], size_t n) {
    if (!me_allowed(m, fn, ME_PHASES, 1, n, x)) return MODEL_ERROR;
    for (size_t k = 0; k < n; k++) x[k] = m->v.x[k];
    return MODEL_OK;
}

ModelStatus instance_get_nominals(ModelInstance *m, const char *fn, double x[], size_t n) {
    if (!me_allowed(m, fn, PHASE_INSTANTIATED | ME_PHASES, 1, n, x)) return MODEL_ERROR;
    for (size_t k = 0; k < n; k++) x[k] = model_nominals[k];
    return MODEL_OK;
}
