/* The model API of the native FMUs: what one model file implements over the version-neutral core
 * (instance.c), and what the core offers it.  See docs/native.md.
 *
 * Nothing here is of an FMI version: the types are the core's own (ModelStatus, ValueReference,
 * ModelInterface, the logger), and the FMI 2.0 and FMI 3.0 adapters (fmi2/fmi2.c, fmi3/fmi3.c) map the
 * standard's calls onto the core's functions (instance.h).  The numeric values of ModelStatus and
 * ModelInterface are those of fmi2Status/fmi3Status and fmi2Type, so an FMU state is the same bytes
 * in both versions and a status passes through an adapter unchanged.
 *
 * A model is two hand-written files, models/<stem>.h (its ModelData struct, plain data: no
 * pointers; and MODEL_STATE_EXTRA, see below) and models/<stem>.c (the functions below), plus
 * config.h, which the builder generates from the model's variable table
 * (fmu_mount/fmus/variables.py): MODEL_IDENTIFIER, MODEL_GUID, NV (value references 0..NV-1),
 * NX (continuous states of Model Exchange), one VR_<name> per variable ("channel[1].area" ->
 * VR_channel_1_area), the start values and the allowed range of every parameter.
 *
 * Values live in the instance, indexed by value reference: m->r[vr] (Real), m->i[vr] (Integer and
 * Boolean), m->s[vr] (String, at most STRING_MAX - 1 bytes).  The core writes the start values,
 * applies the setters (refusing a value outside its variable's range, a non-finite input, and calls out
 * of sequence), checks every parameter against its range when initialisation ends, and answers the
 * getters from these arrays after model_outputs.  A model reads its parameters and inputs there and
 * writes its outputs there.
 *
 * Call order: model_check and model_initialize when Initialization Mode is left (and model_check alone
 * when an output is read in Initialization Mode); model_outputs whenever outputs are read after a
 * change (m->outputs_valid is cleared by every set, step and state change); model_do_step in
 * Co-Simulation; model_derivatives in Model Exchange (and by a Co-Simulation stepper, if it likes).
 */
#ifndef FMU_MOUNT_MODEL_H
#define FMU_MOUNT_MODEL_H

#include <stddef.h>

#define STRING_MAX 256

/* The status of a call, as FMI's (ModelStatus and fmi3Status have these values). */
typedef enum { MODEL_OK = 0, MODEL_WARNING = 1, MODEL_DISCARD = 2, MODEL_ERROR = 3, MODEL_FATAL = 4 } ModelStatus;
/* The interface of an instance (the values of fmi2Type; stored in an FMU state). */
typedef enum { MODEL_EXCHANGE = 0, MODEL_COSIMULATION = 1 } ModelInterface;
typedef unsigned int ValueReference;

/* One row of the generated variable table (config.h, VARIABLES[vr]; type 0 for an unused value
 * reference).  The bounds are the physics Spec's: FMI's min attribute is inclusive, a Spec's minimum
 * may be exclusive (min_inclusive = 0). */
typedef struct {
    const char *name;
    char type;         /* 'r' Real, 'i' Integer, 'b' Boolean, 's' String */
    char causality;    /* 'p' parameter, 'i' input, 'o' output, 'l' local */
    char variability;  /* 'f' fixed, 't' tunable, 'c' continuous, 'd' discrete */
    const char *unit;  /* "" for none */
    double start;      /* Real, Integer, Boolean start */
    const char *start_string;
    int has_min, min_inclusive, has_max, allow_inf;
    double min, max;
    const char *choices;  /* String: the allowed values separated by '|', or NULL for any */
} VariableInfo;

#include "config.h" /* generated: identifiers, value references, NV, NX, the model's ModelData header */

#if NX > 0
#define NX_ALLOC NX
#else
#define NX_ALLOC 1
#endif

typedef enum {
    PHASE_INSTANTIATED = 1 << 0,
    PHASE_INITIALIZATION = 1 << 1,
    PHASE_EVENT = 1 << 2,            /* ME */
    PHASE_CONTINUOUS_TIME = 1 << 3,  /* ME */
    PHASE_STEP_COMPLETE = 1 << 4,    /* CS */
    PHASE_STEP_FAILED = 1 << 5,      /* CS: after a step returned MODEL_DISCARD; state unchanged */
    PHASE_TERMINATED = 1 << 6,
    PHASE_ERROR = 1 << 7,
    PHASE_FATAL = 1 << 8
} Phase;

/* The instance's data.  An FMU state stores the phase, the time, the parameters and inputs, x and the
 * model's extra state (see instance.c, "FMU state"); everything else is derived from them. */
typedef struct {
    Phase phase;
    double time;
    double r[NV];
    int i[NV];
    char s[NV][STRING_MAX];
    double x[NX_ALLOC];          /* continuous states (ME: set by the host; CS: the stepper's) */
    int outputs_valid;
    int started;                 /* model_initialize has run */
    ModelData d;                 /* the model's own persistent data (models/<stem>.h) */
} InstanceData;

/* How an adapter hands a formatted message to its host: `host_logger` and `host_env` are the host's
 * callback and environment as the adapter was given them (the function pointer stored as a generic one,
 * cast back by the adapter's own `emit`). */
typedef void (*ModelHostFunction)(void);
typedef void (*ModelEmit)(ModelHostFunction host_logger, void *host_env, const char *instance_name,
                          ModelStatus status, const char *category, const char *message);
typedef struct {
    ModelEmit emit;
    ModelHostFunction host_logger;  /* NULL: no logger, nothing is logged */
    void *host_env;
} ModelLogger;

/* The words of one FMI version in the core's messages: the adapter's, never rewritten afterwards. */
typedef struct {
    const char *standard;         /* "FMI 2.0" */
    const char *status[5];        /* the status names by ModelStatus: "fmi2OK" ... */
    const char *phase[9];         /* the phase names by bit of Phase */
    const char *exit_initialization; /* the function that ends Initialization Mode */
    const char *do_step;          /* the Co-Simulation step function */
} ModelWords;

typedef struct {
    InstanceData v;
    ModelInterface type;
    char *instance_name;
    ModelLogger logger;
    const ModelWords *words;
    int logging_on;
    /* Derived data a model keeps outside the FMU state (e.g. RoadProfile's harmonics), rebuilt from
     * the state when missing or stale; NULL at instantiation.  A model that uses it defines
     * MODEL_HAS_CACHE in its header and implements model_free_cache, which the core calls from
     * instance_free and for its scratch copies (which start with cache = NULL). */
    void *cache;
} ModelInstance;

/* ---- implemented by each model file ---------------------------------------------------- */

/* Relations between parameters that one variable's range cannot state (each range is checked by the
 * plumbing first).  Log every problem with model_error (name, value, what is allowed) and return
 * MODEL_ERROR; MODEL_OK when the parameters are valid. */
ModelStatus model_check(ModelInstance *m);

/* When Initialization Mode ends, after model_check: the initial state (m->v.x) and ModelData from
 * the parameters and the inputs set in Initialization Mode. */
ModelStatus model_initialize(ModelInstance *m);

/* The outputs (m->v.r[VR_...]) from the state, the inputs and ModelData, at time m->v.time.
 * Before initialisation (reading an output in Initialization Mode) the core calls
 * model_initialize on a scratch copy first. */
void model_outputs(ModelInstance *m);

/* Model Exchange: dx = f(x) for the states x at time m->v.time and the current inputs.  Return
 * MODEL_DISCARD (and log) if the derivatives are not finite. */
ModelStatus model_derivatives(ModelInstance *m, const double *x, double *dx);

/* Co-Simulation: advance from m->v.time = t over h > 0 (t and h already checked by the core:
 * finite, h > 0, t the current time, no pending bad input).  On success write the new state and
 * return MODEL_OK (the core sets the time).  On failure (a result that would not be finite, too
 * many substeps ...) log with model_error and return MODEL_DISCARD leaving everything unchanged. */
ModelStatus model_do_step(ModelInstance *m, double t, double h);

/* Co-Simulation: input vr was set (after the core stored it in m->v.r / m->v.i); a model with an
 * input hold resets it here.  Also called for inputs set in Initialization Mode. */
void model_input_changed(ModelInstance *m, ValueReference vr);

/* The model's own state beyond the variables and m->v.x (the values of ModelData that are not derived
 * from the parameters: an input hold, the step size of a cached step map, a time grid), as
 * MODEL_STATE_EXTRA doubles, defined in the model's header (0, the default: none).  An FMU state stores
 * them; restoring one calls model_initialize on a scratch instance (which re-derives ModelData from the
 * restored parameters), sets m->v.x, then model_restore_extra, which validates each value (log the
 * problem naming it with model_error and return MODEL_ERROR) and sets it (re-deriving what depends on it).
 * Every value the core passes is finite. */
#ifndef MODEL_STATE_EXTRA
#define MODEL_STATE_EXTRA 0
#endif
#if MODEL_STATE_EXTRA > 0
void model_save_extra(const ModelInstance *m, double extra[MODEL_STATE_EXTRA]);
ModelStatus model_restore_extra(ModelInstance *m, const double extra[MODEL_STATE_EXTRA]);
#endif

#ifdef MODEL_HAS_CACHE
/* Release m->cache (and set it to NULL). */
void model_free_cache(ModelInstance *m);
#endif

#ifdef MODEL_HAS_COMPLETED_STEP
/* Model Exchange: the host accepted the states m->v.x at m->v.time (the completed integrator step).  A model that
 * follows its run (a running minimum, a warning once per instance) updates ModelData here, as model_do_step does
 * at a communication point.  Only with MODEL_HAS_COMPLETED_STEP defined in the model's header. */
void model_completed_integrator_step(ModelInstance *m);
#endif

/* Nominal value of each continuous state (Model Exchange), from the variable table. */
extern const double model_nominals[NX_ALLOC];

/* ---- offered by the core ------------------------------------------------------------- */

/* Log a message (printf format) with the given status; the instance name is prepended.  Errors are
 * always passed to the host's logger; other statuses only when logging is on.  The category is
 * logStatusError (MODEL_ERROR, MODEL_FATAL), logStatusWarning (MODEL_WARNING) or logAll. */
void model_log(ModelInstance *m, ModelStatus status, const char *format, ...);
#define model_error(m, ...) model_log((m), MODEL_ERROR, __VA_ARGS__)

/* The current value of a string parameter compared with a choice: 1 if equal. */
int model_is(const ModelInstance *m, ValueReference vr, const char *choice);

/* log(1 + exp(z)) without overflow, and its derivative 1/(1 + exp(-z)) (the smooth limits). */
double model_softplus(double z);
double model_logistic(double z);

/* Number of equal substeps no longer than max_step covering dt (as physics.integrators.substeps,
 * with its relative slack of 1e-9), or 0 if more than max_substeps would be needed. */
long model_substeps(double dt, double max_step, long max_substeps);

/* model_substeps for the step of model_do_step(m, t, dt) with at most MODEL_MAX_SUBSTEPS (config.h, from
 * the variable table's MAX_SUBSTEPS, as the pythonfmu slaves'); 0 after logging why the step is refused
 * (return MODEL_DISCARD then). */
long model_step_substeps(ModelInstance *m, double t, double dt, double max_step);

/* ---- the fixed-step stepper of Co-Simulation, written once (as Reference-FMUs' cosimulation.c) ---- */

/* A step within this relative distance of the previous one is the same step (slave_support.SAME_STEP):
 * a master's k*dt grid gives steps that differ in the last bits. */
#define MODEL_SAME_STEP 1e-9
/* 1 if step dt is the step `last` (> 0) to MODEL_SAME_STEP; 0 for last = 0 (no step yet). */
int model_same_step(double dt, double last);

/* dy = f(y) at tau (s from the start of the communication step: the input hold's argument). */
typedef void (*ModelRhs)(const void *ctx, double tau, const double *y, double *dy);
#define MODEL_RK4_MAX 32 /* states of model_rk4, entries of a step map's z */
/* n_sub classical RK4 substeps of h from y (n <= MODEL_RK4_MAX states), in place; substep j starts at
 * tau = j h (physics.integrators.rk4_step, the slaves' steppers: the same operations in the same order). */
void model_rk4(ModelRhs f, const void *ctx, int n, double *y, long n_sub, double h);

/* A linear model's step: y_new = G z, z = [y; inputs] (rows states, cols entries of z, <= MODEL_RK4_MAX):
 * `advance` applies the n_sub substeps of h to z (its state part, with z's inputs), writing the states. */
typedef void (*ModelAdvance)(const ModelInstance *m, const double *z, double *y, long n_sub, double h);
/* G (row-major, rows x cols) of the step dt: `cache` if dt is model_same_step of cache_dt, else composed
 * into `scratch` (column c: advance of the unit vector e_c).  After the step succeeds, model_keep_step_map
 * commits a composed one into the cache: a refused step changes nothing. */
const double *model_step_map(const ModelInstance *m, ModelAdvance advance, int rows, int cols, double dt, long n_sub,
                             const double *cache, double cache_dt, double *scratch);
void model_keep_step_map(const double *used, const double *scratch, double *cache, double *cache_dt, double dt,
                         int rows, int cols);
/* For model_restore_extra: the cache (G of rows x cols, *cache_dt) for the stored step size dt (0: none),
 * refused (MODEL_ERROR, logged naming the field) unless dt is 0 or a step of at most MODEL_MAX_SUBSTEPS
 * substeps of max_step and the model is linear (`linear`). */
ModelStatus model_restore_step_map(ModelInstance *m, ModelAdvance advance, int rows, int cols, double dt,
                                  double max_step, int linear, double *cache, double *cache_dt);

/* For model_do_step: log why the step (t, dt) is refused (the standard prefix, then the printf
 * format's text) and return MODEL_DISCARD. */
ModelStatus model_refuse_step(ModelInstance *m, double t, double dt, const char *format, ...);

#endif
