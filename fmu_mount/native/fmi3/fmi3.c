/* The FMI 3.0 adapter of the native FMUs: every fmi3 function over the version-neutral core
 * (../core/instance.h), as the FMI 2.0 adapter (../fmi2/fmi2.c) is.  See docs/fmi3.md.
 *
 * Nothing here knows a model, and no rule of the core is written again: the variable handling, range
 * checks, errors, call-sequence checks, FMU states and the Co-Simulation stepper are the core's, so both
 * versions of an FMU give the same numbers and refuse the same calls.  What FMI 3.0 adds is handled here:
 *
 * - the independent variable `time` (value reference FMI3_VR_TIME, read only);
 * - array variables (FMI3_ARRAYS, generated: one FMI 3.0 value reference standing for a list of
 *   scalar value references, e.g. channel_area -> channel[1..4].area);
 * - Int32 and Boolean (fmi3Boolean is a bool, the core's Boolean an int) and the nValues argument;
 * - fmi3EnterInitializationMode = the core's setup + enter initialization; fmi3DoStep's extra results;
 * - the log callback (environment, status, category, message) and the words of FMI 3.0's messages;
 * - the variable dependencies of the model structure (FMI3_DEPENDENCIES, generated);
 * - refusals, with a logged message, of what these FMUs do not offer: event mode in Co-Simulation,
 *   Scheduled Execution, clocks, configuration mode, directional derivatives, types without variables.
 *
 * fmi3_config.h (generated from the variable table by fmu_mount/build/fmi3.py) defines FMI3_VR_TIME,
 * FMI3_NZ and the tables used below; config.h (via model.h) MODEL_GUID and NX.
 */
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "instance.h"
#include "fmi3_config.h"

/* the core's values are the standard's: a status passes unchanged */
typedef char status_values_are_fmi3s[(MODEL_DISCARD == (int)fmi3Discard && MODEL_FATAL == (int)fmi3Fatal) ? 1 : -1];

static const ModelWords WORDS = {
    "FMI 3.0",
    {"fmi3OK", "fmi3Warning", "fmi3Discard", "fmi3Error", "fmi3Fatal"},
    {"Instantiated", "Initialization Mode", "Event Mode", "Continuous-Time Mode", "Step Mode",
     "Step Mode after a discarded step", "Terminated", "Error", "Fatal"},
    "fmi3ExitInitializationMode",
    "fmi3DoStep",
};

#define M ((ModelInstance *)instance)
#define S(call) ((fmi3Status)(call))
#define CHECK_INSTANCE(function) \
    if (!instance) return fmi3Error; \
    (void)function

static void emit(ModelHostFunction host_logger, void *host_env, const char *instance_name, ModelStatus status,
                 const char *category, const char *message) {
    (void)instance_name;
    ((fmi3LogMessageCallback)host_logger)((fmi3InstanceEnvironment)host_env, (fmi3Status)status, category, message);
}

static fmi3Status refuse(fmi3Instance instance, const char *function, const char *why) {
    return S(instance_refuse(M, function, why));
}

static fmi3Status worst(fmi3Status a, fmi3Status b) { return a > b ? a : b; }

/* ------------------------------------------------------------------ value references */
/* The scalars an FMI 3.0 value reference stands for: the array's elements, or itself. */
static size_t scalars_of(fmi3ValueReference vr, const ValueReference **list, ValueReference *self) {
#if FMI3_N_ARRAYS > 0
    size_t a;
    for (a = 0; a < FMI3_N_ARRAYS; a++) {
        if (FMI3_ARRAYS[a].vr == vr) {
            *list = FMI3_ARRAY_ELEMENTS + FMI3_ARRAYS[a].first;
            return FMI3_ARRAYS[a].size;
        }
    }
#endif
    *self = vr;
    *list = self;
    return 1;
}

/* Number of values the value references hold; 0 and an error logged if it is not nValues. */
static int count_values(fmi3Instance instance, const char *function, const fmi3ValueReference vr[],
                        size_t nvr, const void *values, size_t nValues) {
    size_t i, n = 0;
    const ValueReference *list;
    ValueReference self;
    if (nvr > 0 && (!vr || !values)) {
        model_error(M, "%s: valueReferences[] or values[] is NULL", function);
        return 0;
    }
    for (i = 0; i < nvr; i++) n += scalars_of(vr[i], &list, &self);
    if (n != nValues) {
        model_error(M, "%s: nValues = %zu, but the %zu value references hold %zu values", function, nValues, nvr, n);
        return 0;
    }
    return 1;
}

/* One getter over the core's, value reference by value reference (arrays expanded): T is the core's
 * element type, CALL(list, n, buf) the core's getter, CONV converts an element out, ON_TIME is the
 * statement for the value reference of time. */
#define FORWARD_GET(function, T, CALL, CONV, ON_TIME)                                              \
    {                                                                                              \
        size_t i, k = 0, j;                                                                        \
        fmi3Status status = fmi3OK;                                                                \
        CHECK_INSTANCE(function);                                                                  \
        if (!count_values(instance, function, vr, nvr, values, nValues)) return fmi3Error;         \
        for (i = 0; i < nvr; i++) {                                                                \
            const ValueReference *list;                                                            \
            ValueReference self;                                                                   \
            T buf[FMI3_MAX_ARRAY];                                                                 \
            size_t n;                                                                              \
            if (vr[i] == FMI3_VR_TIME) {                                                           \
                ON_TIME;                                                                           \
            }                                                                                      \
            n = scalars_of(vr[i], &list, &self);                                                   \
            status = worst(status, S(CALL));                                                       \
            if (status >= fmi3Error) return status;                                                \
            for (j = 0; j < n; j++) values[k + j] = CONV(buf[j]);                                  \
            k += n;                                                                                \
        }                                                                                          \
        return status;                                                                             \
    }
/* One setter over the core's in one call: every value reference expanded (arrays to their elements)
 * into one list, so that the core checks every value before it writes any (a refused call changes
 * nothing, an array included).  CONV converts an element to T, the core's element type. */
#define FORWARD_SET(function, T, CALL, CONV)                                                       \
    {                                                                                              \
        size_t i, k = 0, j;                                                                        \
        fmi3Status status;                                                                         \
        ValueReference *vrs;                                                                       \
        T *buf;                                                                                    \
        CHECK_INSTANCE(function);                                                                  \
        if (!count_values(instance, function, vr, nvr, values, nValues)) return fmi3Error;         \
        for (i = 0; i < nvr; i++)                                                                  \
            if (vr[i] == FMI3_VR_TIME) return refuse(instance, function, TIME_NOT_SETTABLE(function)); \
        vrs = (ValueReference *)malloc((nValues ? nValues : 1) * sizeof *vrs);                     \
        buf = (T *)malloc((nValues ? nValues : 1) * sizeof *buf);                                  \
        if (!vrs || !buf) {                                                                        \
            free(vrs);                                                                             \
            free(buf);                                                                             \
            return refuse(instance, function, "out of memory");                                    \
        }                                                                                          \
        for (i = 0; i < nvr; i++) {                                                                \
            const ValueReference *list;                                                            \
            ValueReference self;                                                                   \
            size_t n = scalars_of(vr[i], &list, &self);                                            \
            for (j = 0; j < n; j++, k++) {                                                         \
                vrs[k] = list[j];                                                                  \
                buf[k] = CONV(values[k]);                                                          \
            }                                                                                      \
        }                                                                                          \
        status = S(CALL);                                                                          \
        free(vrs);                                                                                 \
        free(buf);                                                                                 \
        return status;                                                                             \
    }
#define TIME_NOT_SETTABLE(function)                                                                \
    (strcmp(function, "fmi3SetFloat64") == 0 ? "time is the independent variable: it cannot be set " \
     "(fmi3SetTime in Model Exchange)" : "the value reference of time is a Float64")
#define SAME(a) (a)
#define AS_FMI3_BOOLEAN(a) ((a) ? fmi3True : fmi3False)
#define AS_INT_BOOLEAN(a) ((a) ? 1 : 0)

/* ------------------------------------------------------------------ common functions */
const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    CHECK_INSTANCE("fmi3SetDebugLogging");
    return S(instance_set_debug_logging(M, "fmi3SetDebugLogging", loggingOn, nCategories, categories));
}

/* The logger of an instance from the host's callback (NULL: none). */
static ModelLogger logger_of(fmi3InstanceEnvironment env, fmi3LogMessageCallback logMessage) {
    ModelLogger logger = {emit, (ModelHostFunction)logMessage, env};
    return logger;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    ModelLogger logger = logger_of(instanceEnvironment, logMessage);
    (void)visible, (void)resourcePath;
    return instance_new("fmi3InstantiateModelExchange", instanceName, MODEL_EXCHANGE, instantiationToken,
                        "instantiation token", &logger, &WORDS, loggingOn);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    ModelLogger logger = logger_of(instanceEnvironment, logMessage);
    (void)visible, (void)resourcePath;
    (void)earlyReturnAllowed; /* a step never returns early */
    (void)requiredIntermediateVariables, (void)intermediateUpdate;
    if (eventModeUsed) {
        instance_log_before(&logger, instanceName, "fmi3InstantiateCoSimulation: eventModeUsed = true, but "
                            "this FMU has no event mode (hasEventMode=\"false\")");
        return NULL;
    }
    if (nRequiredIntermediateVariables > 0) {
        instance_log_before(&logger, instanceName, "fmi3InstantiateCoSimulation: %zu intermediate variables "
                            "required, but this FMU provides no intermediate update", nRequiredIntermediateVariables);
        return NULL;
    }
    return instance_new("fmi3InstantiateCoSimulation", instanceName, MODEL_COSIMULATION, instantiationToken,
                        "instantiation token", &logger, &WORDS, loggingOn);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible,
                                               fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    ModelLogger logger = logger_of(instanceEnvironment, logMessage);
    (void)instantiationToken, (void)resourcePath, (void)visible, (void)loggingOn;
    (void)clockUpdate, (void)lockPreemption, (void)unlockPreemption;
    instance_log_before(&logger, instanceName, "fmi3InstantiateScheduledExecution: this FMU offers Model "
                        "Exchange and Co-Simulation only");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) { instance_free(M); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    fmi3Status status;
    (void)toleranceDefined, (void)tolerance;
    CHECK_INSTANCE("fmi3EnterInitializationMode");
    status = S(instance_setup(M, "fmi3EnterInitializationMode", startTime, stopTimeDefined, stopTime));
    if (status >= fmi3Error) return status;
    return worst(status, S(instance_enter_initialization(M, "fmi3EnterInitializationMode")));
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    CHECK_INSTANCE("fmi3ExitInitializationMode");
    return S(instance_exit_initialization(M, "fmi3ExitInitializationMode"));
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    CHECK_INSTANCE("fmi3EnterEventMode");
    if (M->type == MODEL_COSIMULATION)
        return refuse(instance, "fmi3EnterEventMode", "this Co-Simulation FMU has no event mode");
    return S(instance_enter_event_mode(M, "fmi3EnterEventMode"));
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    CHECK_INSTANCE("fmi3Terminate");
    return S(instance_terminate(M, "fmi3Terminate"));
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    CHECK_INSTANCE("fmi3Reset");
    return S(instance_reset(M, "fmi3Reset"));
}

/* ------------------------------------------------------------------ getting and setting values */
#define NOT_TIME(function) return refuse(instance, function, "the value reference of time is a Float64")

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 values[], size_t nValues)
    FORWARD_GET("fmi3GetFloat64", double, instance_get_real(M, "fmi3GetFloat64", list, n, buf), SAME,
                { values[k++] = M->v.time; continue; })

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues)
    FORWARD_SET("fmi3SetFloat64", double, instance_set_real(M, "fmi3SetFloat64", vrs, nValues, buf), SAME)

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 values[],
                        size_t nValues)
    FORWARD_GET("fmi3GetInt32", int, instance_get_int(M, "fmi3GetInt32", 'i', list, n, buf), SAME,
                NOT_TIME("fmi3GetInt32"))

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Int32 values[], size_t nValues)
    FORWARD_SET("fmi3SetInt32", int, instance_set_int(M, "fmi3SetInt32", 'i', vrs, nValues, buf), SAME)

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Boolean values[], size_t nValues)
    FORWARD_GET("fmi3GetBoolean", int, instance_get_int(M, "fmi3GetBoolean", 'b', list, n, buf), AS_FMI3_BOOLEAN,
                NOT_TIME("fmi3GetBoolean"))

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Boolean values[], size_t nValues)
    FORWARD_SET("fmi3SetBoolean", int, instance_set_int(M, "fmi3SetBoolean", 'b', vrs, nValues, buf),
                AS_INT_BOOLEAN)

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3String values[],
                         size_t nValues)
    FORWARD_GET("fmi3GetString", const char *, instance_get_string(M, "fmi3GetString", list, n, buf), SAME,
                NOT_TIME("fmi3GetString"))

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const fmi3String values[], size_t nValues)
    FORWARD_SET("fmi3SetString", const char *, instance_set_string(M, "fmi3SetString", vrs, nValues, buf), SAME)

/* Types these FMUs have no variable of: only the empty call succeeds. */
#define NO_VARIABLES(function, type)                                                                   \
    {                                                                                                  \
        (void)values;                                                                                  \
        (void)nValues;                                                                                 \
        CHECK_INSTANCE(function);                                                                      \
        if (nvr == 0) return fmi3OK;                                                                   \
        model_error(M, "%s: value reference %u: this FMU has no %s variable", function,          \
             (unsigned)(vr ? vr[0] : 0), type);                                                        \
        return fmi3Error;                                                                              \
    }
#define NO_TYPE(T, Get, Set)                                                                           \
    fmi3Status fmi3##Get##T(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,        \
                            fmi3##T values[], size_t nValues) NO_VARIABLES("fmi3" #Get #T, #T)         \
    fmi3Status fmi3##Set##T(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,        \
                            const fmi3##T values[], size_t nValues) NO_VARIABLES("fmi3" #Set #T, #T)
NO_TYPE(Float32, Get, Set)
NO_TYPE(Int8, Get, Set)
NO_TYPE(UInt8, Get, Set)
NO_TYPE(Int16, Get, Set)
NO_TYPE(UInt16, Get, Set)
NO_TYPE(UInt32, Get, Set)
NO_TYPE(Int64, Get, Set)
NO_TYPE(UInt64, Get, Set)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, size_t valueSizes[],
                         fmi3Binary values[], size_t nValues) {
    (void)valueSizes;
    NO_VARIABLES("fmi3GetBinary", "Binary")
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues) {
    (void)valueSizes;
    NO_VARIABLES("fmi3SetBinary", "Binary")
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[]) {
    size_t nValues = nvr;
    NO_VARIABLES("fmi3GetClock", "Clock")
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Clock values[]) {
    size_t nValues = nvr;
    NO_VARIABLES("fmi3SetClock", "Clock")
}

/* ------------------------------------------------------------------ variable dependencies */
static const Fmi3Dependent *find_dependent(fmi3ValueReference vr) {
#if FMI3_N_DEPENDENTS > 0
    size_t i;
    for (i = 0; i < FMI3_N_DEPENDENTS; i++)
        if (FMI3_DEPENDENTS[i].vr == vr) return &FMI3_DEPENDENTS[i];
#else
    (void)vr;
#endif
    return NULL;
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    const Fmi3Dependent *d = find_dependent(valueReference);
    CHECK_INSTANCE("fmi3GetNumberOfVariableDependencies");
    if (!nDependencies) return refuse(instance, "fmi3GetNumberOfVariableDependencies", "nDependencies is NULL");
    if (!d) {
        model_error(M, "fmi3GetNumberOfVariableDependencies: value reference %u is not an output, "
                           "a state derivative or an initial unknown", (unsigned)valueReference);
        return fmi3Error;
    }
    *nDependencies = d->n;
    return fmi3OK;
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[], size_t nDependencies) {
    const Fmi3Dependent *d = find_dependent(dependent);
    size_t i;
    CHECK_INSTANCE("fmi3GetVariableDependencies");
    if (!d || nDependencies != d->n) {
        model_error(M, "fmi3GetVariableDependencies: value reference %u has %zu dependencies, "
                           "nDependencies = %zu", (unsigned)dependent, d ? d->n : (size_t)0, nDependencies);
        return fmi3Error;
    }
    if (nDependencies > 0 && (!elementIndicesOfDependent || !independents || !elementIndicesOfIndependents ||
                              !dependencyKinds))
        return refuse(instance, "fmi3GetVariableDependencies", "an output array is NULL");
    for (i = 0; i < d->n; i++) {
        elementIndicesOfDependent[i] = 0; /* every dependent is a scalar */
        independents[i] = FMI3_INDEPENDENTS[d->first + i];
        elementIndicesOfIndependents[i] = 0;
        dependencyKinds[i] = (fmi3DependencyKind)FMI3_KINDS[d->first + i];
    }
    return fmi3OK;
}

/* ------------------------------------------------------------------ FMU state */
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    CHECK_INSTANCE("fmi3GetFMUState");
    return S(instance_get_state(M, "fmi3GetFMUState", FMUState));
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    CHECK_INSTANCE("fmi3SetFMUState");
    return S(instance_set_state(M, "fmi3SetFMUState", FMUState));
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    CHECK_INSTANCE("fmi3FreeFMUState");
    return S(instance_free_state(M, "fmi3FreeFMUState", FMUState));
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    CHECK_INSTANCE("fmi3SerializedFMUStateSize");
    return S(instance_state_size(M, "fmi3SerializedFMUStateSize", FMUState, size));
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size) {
    CHECK_INSTANCE("fmi3SerializeFMUState");
    return S(instance_serialize(M, "fmi3SerializeFMUState", FMUState, serializedState, size));
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
    CHECK_INSTANCE("fmi3DeserializeFMUState");
    return S(instance_deserialize(M, "fmi3DeserializeFMUState", serializedState, size, FMUState));
}

/* ------------------------------------------------------------------ not offered */
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[], size_t nKnowns,
                                        const fmi3Float64 seed[], size_t nSeed, fmi3Float64 sensitivity[],
                                        size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    (void)sensitivity; (void)nSensitivity;
    CHECK_INSTANCE("fmi3GetDirectionalDerivative");
    return refuse(instance, "fmi3GetDirectionalDerivative", "not provided (providesDirectionalDerivatives=\"false\")");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    (void)sensitivity; (void)nSensitivity;
    CHECK_INSTANCE("fmi3GetAdjointDerivative");
    return refuse(instance, "fmi3GetAdjointDerivative", "not provided (providesAdjointDerivatives=\"false\")");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    CHECK_INSTANCE("fmi3EnterConfigurationMode");
    return refuse(instance, "fmi3EnterConfigurationMode", "this FMU has no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    CHECK_INSTANCE("fmi3ExitConfigurationMode");
    return refuse(instance, "fmi3ExitConfigurationMode", "this FMU has no structural parameters");
}

#define NO_CLOCKS(function) \
    CHECK_INSTANCE(function); \
    return refuse(instance, function, "this FMU has no clocks")

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                  fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[]) {
    (void)vr; (void)nvr; (void)intervals; (void)qualifiers;
    NO_CLOCKS("fmi3GetIntervalDecimal");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                   fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions; (void)qualifiers;
    NO_CLOCKS("fmi3GetIntervalFraction");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               fmi3Float64 shifts[]) {
    (void)vr; (void)nvr; (void)shifts;
    NO_CLOCKS("fmi3GetShiftDecimal");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    NO_CLOCKS("fmi3GetShiftFraction");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                  const fmi3Float64 intervals[]) {
    (void)vr; (void)nvr; (void)intervals;
    NO_CLOCKS("fmi3SetIntervalDecimal");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    NO_CLOCKS("fmi3SetIntervalFraction");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               const fmi3Float64 shifts[]) {
    (void)vr; (void)nvr; (void)shifts;
    NO_CLOCKS("fmi3SetShiftDecimal");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    NO_CLOCKS("fmi3SetShiftFraction");
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    (void)clockReference; (void)activationTime;
    NO_CLOCKS("fmi3ActivateModelPartition");
}

/* ------------------------------------------------------------------ discrete states (Model Exchange) */
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    CHECK_INSTANCE("fmi3EvaluateDiscreteStates");
    return M->type == MODEL_COSIMULATION
               ? refuse(instance, "fmi3EvaluateDiscreteStates", "this Co-Simulation FMU has no event mode")
               : fmi3OK; /* there are no discrete states to evaluate */
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    fmi3Status status;
    CHECK_INSTANCE("fmi3UpdateDiscreteStates");
    if (M->type == MODEL_COSIMULATION)
        return refuse(instance, "fmi3UpdateDiscreteStates", "this Co-Simulation FMU has no event mode");
    if (!discreteStatesNeedUpdate || !terminateSimulation || !nominalsOfContinuousStatesChanged ||
        !valuesOfContinuousStatesChanged || !nextEventTimeDefined || !nextEventTime)
        return refuse(instance, "fmi3UpdateDiscreteStates", "an output argument is NULL");
    status = S(instance_update_discrete_states(M, "fmi3UpdateDiscreteStates"));
    /* no discrete states, events or changes */
    *discreteStatesNeedUpdate = *terminateSimulation = *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = *nextEventTimeDefined = fmi3False;
    *nextEventTime = 0.0;
    return status;
}

/* ------------------------------------------------------------------ Model Exchange */
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    CHECK_INSTANCE("fmi3EnterContinuousTimeMode");
    return S(instance_enter_continuous_time_mode(M, "fmi3EnterContinuousTimeMode"));
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    fmi3Status status;
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK_INSTANCE("fmi3CompletedIntegratorStep");
    if (!enterEventMode || !terminateSimulation)
        return refuse(instance, "fmi3CompletedIntegratorStep", "an output argument is NULL");
    status = S(instance_completed_integrator_step(M, "fmi3CompletedIntegratorStep"));
    *enterEventMode = fmi3False;
    *terminateSimulation = fmi3False;
    return status;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    CHECK_INSTANCE("fmi3SetTime");
    return S(instance_set_time(M, "fmi3SetTime", time));
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    CHECK_INSTANCE("fmi3SetContinuousStates");
    return S(instance_set_states(M, "fmi3SetContinuousStates", continuousStates, nContinuousStates));
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    CHECK_INSTANCE("fmi3GetContinuousStateDerivatives");
    return S(instance_get_derivatives(M, "fmi3GetContinuousStateDerivatives", derivatives, nContinuousStates));
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators) {
    (void)eventIndicators;
    CHECK_INSTANCE("fmi3GetEventIndicators");
    return S(instance_get_event_indicators(M, "fmi3GetEventIndicators", nEventIndicators));
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    CHECK_INSTANCE("fmi3GetContinuousStates");
    return S(instance_get_states(M, "fmi3GetContinuousStates", continuousStates, nContinuousStates));
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates) {
    CHECK_INSTANCE("fmi3GetNominalsOfContinuousStates");
    return S(instance_get_nominals(M, "fmi3GetNominalsOfContinuousStates", nominals, nContinuousStates));
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    CHECK_INSTANCE("fmi3GetNumberOfEventIndicators");
    if (!nEventIndicators) return refuse(instance, "fmi3GetNumberOfEventIndicators", "nEventIndicators is NULL");
    *nEventIndicators = FMI3_NZ;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    CHECK_INSTANCE("fmi3GetNumberOfContinuousStates");
    if (!nContinuousStates) return refuse(instance, "fmi3GetNumberOfContinuousStates", "nContinuousStates is NULL");
    *nContinuousStates = NX;
    return fmi3OK;
}

/* ------------------------------------------------------------------ Co-Simulation */
fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    CHECK_INSTANCE("fmi3EnterStepMode");
    return refuse(instance, "fmi3EnterStepMode", "this FMU has no event mode: it is in Step Mode after "
                                                 "fmi3ExitInitializationMode");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues) {
    (void)vr; (void)orders; (void)values; (void)nValues;
    CHECK_INSTANCE("fmi3GetOutputDerivatives");
    if (nvr == 0) return fmi3OK;
    return refuse(instance, "fmi3GetOutputDerivatives", "not provided (maxOutputDerivativeOrder = 0); the rates "
                                                        "are outputs of their own (F_rate, hdot)");
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime) {
    fmi3Status status;
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK_INSTANCE("fmi3DoStep");
    if (!eventHandlingNeeded || !terminateSimulation || !earlyReturn || !lastSuccessfulTime)
        return refuse(instance, "fmi3DoStep", "an output argument is NULL");
    status = S(instance_do_step(M, "fmi3DoStep", currentCommunicationPoint, communicationStepSize));
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = M->v.time; /* a refused step leaves the time where it was */
    return status;
}
