/* The FMI 2.0 adapter of the native FMUs: every fmi2* function over the version-neutral core
 * (../core/instance.h), which holds every rule (state machine, checks, logging, FMU state, the
 * Co-Simulation step, Model Exchange).  What is FMI 2.0's own is here: its types, its printf-like logger
 * (a message is passed with every '%' doubled, as hosts format it), the words of its messages, the
 * fmi2Get*Status queries and the refusals of what these FMUs do not offer.
 */
#include <string.h>

#include "fmi2Functions.h"
#include "instance.h"

/* the core's values are the standard's: a status and an interface pass unchanged */
typedef char status_values_are_fmi2s[(MODEL_DISCARD == (int)fmi2Discard && MODEL_FATAL == (int)fmi2Fatal &&
                                      MODEL_COSIMULATION == (int)fmi2CoSimulation) ? 1 : -1];

static const ModelWords WORDS = {
    "FMI 2.0",
    {"fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal"},
    {"Instantiated", "Initialization Mode", "Event Mode", "Continuous-Time Mode", "Step Complete", "Step Failed",
     "Terminated", "Error", "Fatal"},
    "fmi2ExitInitializationMode",
    "fmi2DoStep",
};

#define M ((ModelInstance *)c)
#define S(call) ((fmi2Status)(call))

static void emit(ModelHostFunction host_logger, void *host_env, const char *instance_name, ModelStatus status,
                 const char *category, const char *message) {
    char escaped[2 * 1024 + 1];
    size_t j = 0;
    for (size_t k = 0; message[k] && j + 2 < sizeof escaped; k++) {
        if (message[k] == '%') escaped[j++] = '%';
        escaped[j++] = message[k];
    }
    escaped[j] = '\0';
    ((fmi2CallbackLogger)host_logger)((fmi2ComponentEnvironment)host_env, instance_name, (fmi2Status)status, category,
                                      escaped);
}

/* ------------------------------------------------------------------ common functions */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    return S(instance_set_debug_logging(M, "fmi2SetDebugLogging", loggingOn, nCategories, categories));
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    ModelLogger logger = {emit, NULL, NULL};
    (void)fmuResourceLocation;
    (void)visible;
    if (functions && functions->logger) {  /* the standard lets the host free its struct after this call */
        logger.host_logger = (ModelHostFunction)functions->logger;
        logger.host_env = functions->componentEnvironment;
    }
    if (fmuType != fmi2CoSimulation && fmuType != fmi2ModelExchange) {
        instance_log_before(&logger, instanceName, "fmi2Instantiate: unknown fmuType %d", (int)fmuType);
        return NULL;
    }
    return instance_new("fmi2Instantiate", instanceName, (ModelInterface)fmuType, fmuGUID, "GUID", &logger, &WORDS,
                        loggingOn);
}

void fmi2FreeInstance(fmi2Component c) { instance_free(M); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined, (void)tolerance;
    return S(instance_setup(M, "fmi2SetupExperiment", startTime, stopTimeDefined, stopTime));
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    return S(instance_enter_initialization(M, "fmi2EnterInitializationMode"));
}
fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    return S(instance_exit_initialization(M, "fmi2ExitInitializationMode"));
}
fmi2Status fmi2Terminate(fmi2Component c) { return S(instance_terminate(M, "fmi2Terminate")); }
fmi2Status fmi2Reset(fmi2Component c) { return S(instance_reset(M, "fmi2Reset")); }

/* ------------------------------------------------------------------ get and set */
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    return S(instance_get_real(M, "fmi2GetReal", vr, nvr, value));
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    return S(instance_get_int(M, "fmi2GetInteger", 'i', vr, nvr, value));
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    return S(instance_get_int(M, "fmi2GetBoolean", 'b', vr, nvr, value));
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    return S(instance_get_string(M, "fmi2GetString", vr, nvr, value));
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    return S(instance_set_real(M, "fmi2SetReal", vr, nvr, value));
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    return S(instance_set_int(M, "fmi2SetInteger", 'i', vr, nvr, value));
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    return S(instance_set_int(M, "fmi2SetBoolean", 'b', vr, nvr, value));
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    return S(instance_set_string(M, "fmi2SetString", vr, nvr, value));
}

/* ------------------------------------------------------------------ FMU state */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    return S(instance_get_state(M, "fmi2GetFMUstate", state));
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    return S(instance_set_state(M, "fmi2SetFMUstate", state));
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    return S(instance_free_state(M, "fmi2FreeFMUstate", state));
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    return S(instance_state_size(M, "fmi2SerializedFMUstateSize", state, size));
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    return S(instance_serialize(M, "fmi2SerializeFMUstate", state, (unsigned char *)bytes, size));
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state) {
    return S(instance_deserialize(M, "fmi2DeSerializeFMUstate", (const unsigned char *)bytes, size, state));
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref, (void)nUnknown, (void)vKnown_ref, (void)nKnown, (void)dvKnown, (void)dvUnknown;
    return S(instance_refuse(M, "fmi2GetDirectionalDerivative", "not provided (providesDirectionalDerivative=false)"));
}

/* ------------------------------------------------------------------ Co-Simulation */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    return S(instance_refuse(M, "fmi2SetRealInputDerivatives", "not supported (canInterpolateInputs=false); the "
                             "rates are inputs of their own"));
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    return S(instance_refuse(M, "fmi2GetRealOutputDerivatives", "not supported (maxOutputDerivativeOrder=0)"));
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    return S(instance_do_step(M, "fmi2DoStep", currentCommunicationPoint, communicationStepSize));
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    return S(instance_refuse(M, "fmi2CancelStep", "there is no asynchronous step to cancel"));
}

/* The status queries: steps are synchronous, so only the last successful time and "not terminated" are
 * known.  Any other kind: fmi2Discard, as the standard says. */
static fmi2Status status_query(fmi2Component c, const char *fn, int known, const void *value, const char *only) {
    if (!instance_allowed(M, fn, INSTANCE_STATUS_PHASES)) return fmi2Error;
    if (!known || !value) {
        instance_refuse(M, fn, only);
        return fmi2Discard;
    }
    return fmi2OK;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    fmi2Status status = status_query(c, "fmi2GetStatus", s == fmi2DoStepStatus, value,
                                     "only fmi2DoStepStatus is available");
    if (status == fmi2OK) *value = fmi2OK;
    return status;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    fmi2Status status = status_query(c, "fmi2GetRealStatus", s == fmi2LastSuccessfulTime, value,
                                     "only fmi2LastSuccessfulTime is available");
    if (status == fmi2OK) *value = M->v.time;
    return status;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    fmi2Status status = status_query(c, "fmi2GetBooleanStatus", s == fmi2Terminated, value,
                                     "only fmi2Terminated is available");
    if (status == fmi2OK) *value = fmi2False;
    return status;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s, (void)value;
    return status_query(c, "fmi2GetIntegerStatus", 0, NULL, "no integer status is available");
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s, (void)value;
    return status_query(c, "fmi2GetStringStatus", 0, NULL, "no string status is available");
}

/* ------------------------------------------------------------------ Model Exchange */
fmi2Status fmi2EnterEventMode(fmi2Component c) { return S(instance_enter_event_mode(M, "fmi2EnterEventMode")); }

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    fmi2Status status = S(instance_update_discrete_states(M, "fmi2NewDiscreteStates"));
    if (status != fmi2OK) return status;
    if (!info) return S(instance_refuse(M, "fmi2NewDiscreteStates", "fmi2EventInfo is NULL"));
    memset(info, 0, sizeof *info);  /* no discrete states, events or changes: every flag fmi2False */
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    return S(instance_enter_continuous_time_mode(M, "fmi2EnterContinuousTimeMode"));
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    fmi2Status status = S(instance_completed_integrator_step(M, "fmi2CompletedIntegratorStep"));
    if (status == fmi2OK && enterEventMode) *enterEventMode = fmi2False;
    if (status == fmi2OK && terminateSimulation) *terminateSimulation = fmi2False;
    return status;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) { return S(instance_set_time(M, "fmi2SetTime", time)); }

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    return S(instance_set_states(M, "fmi2SetContinuousStates", x, nx));
}
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    return S(instance_get_derivatives(M, "fmi2GetDerivatives", derivatives, nx));
}
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    (void)eventIndicators;
    return S(instance_get_event_indicators(M, "fmi2GetEventIndicators", ni));
}
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    return S(instance_get_states(M, "fmi2GetContinuousStates", x, nx));
}
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    return S(instance_get_nominals(M, "fmi2GetNominalsOfContinuousStates", x_nominal, nx));
}
