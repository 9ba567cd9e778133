/* The version-neutral core of the native FMUs, as the FMI adapters (fmi2/fmi2.c, fmi3/fmi3.c) see it.
 *
 * Every rule of an FMU is here once (instance.c): the call-sequence state machine, argument checks,
 * the variable table's ranges, logging, the FMU state, the Co-Simulation step checks, Model Exchange.
 * An adapter maps its standard's types onto these functions and adds only what its standard has of its
 * own (FMI 2.0: the status queries; FMI 3.0: array variables, the variable `time`, Boolean as bool).
 *
 * `fn` is the name of the FMI function the host called: every message names it, in the adapter's own
 * words (ModelWords), so no message is ever rewritten.  Each function returns the status the adapter
 * returns (MODEL_OK ... MODEL_FATAL, the values of fmi2Status and fmi3Status).
 */
#ifndef FMU_MOUNT_INSTANCE_H
#define FMU_MOUNT_INSTANCE_H

#include "model.h"

/* The phases an FMU state may be taken in, and those of the getters (as the FMI 2.0 state machine). */
#define INSTANCE_ALL_PHASES 0x1ffu
#define INSTANCE_STATUS_PHASES (PHASE_STEP_COMPLETE | PHASE_STEP_FAILED | PHASE_TERMINATED)

/* An error message before there is an instance (instantiation refused by the adapter). */
void instance_log_before(const ModelLogger *logger, const char *instance_name, const char *format, ...);

/* A new instance (start values set, phase Instantiated), or NULL after logging why: an empty name, a
 * token that is not MODEL_GUID (`token_word`: "GUID", "instantiation token"), no memory. */
ModelInstance *instance_new(const char *fn, const char *name, ModelInterface type, const char *token,
                            const char *token_word, const ModelLogger *logger, const ModelWords *words,
                            int logging_on);
void instance_free(ModelInstance *m);

/* 1 if `fn` may be called in the instance's phase (one of `phases`); else logs and returns 0. */
int instance_allowed(ModelInstance *m, const char *fn, unsigned phases);
/* Log "fn: why" as an error and return MODEL_ERROR (a function these FMUs do not offer). */
ModelStatus instance_refuse(ModelInstance *m, const char *fn, const char *why);

ModelStatus instance_set_debug_logging(ModelInstance *m, const char *fn, int on, size_t n,
                                       const char *const categories[]);
/* The start (and stop) time, in Instantiated. */
ModelStatus instance_setup(ModelInstance *m, const char *fn, double start, int stop_defined, double stop);
ModelStatus instance_enter_initialization(ModelInstance *m, const char *fn);
ModelStatus instance_exit_initialization(ModelInstance *m, const char *fn);
ModelStatus instance_terminate(ModelInstance *m, const char *fn);
ModelStatus instance_reset(ModelInstance *m, const char *fn);

/* Values by scalar value reference.  `type` of the integer ones: 'i' Integer, 'b' Boolean (0 or 1).
 * A setter checks every value before it writes any: a refused call changes nothing. */
ModelStatus instance_get_real(ModelInstance *m, const char *fn, const ValueReference vr[], size_t n, double out[]);
ModelStatus instance_get_int(ModelInstance *m, const char *fn, char type, const ValueReference vr[], size_t n,
                             int out[]);
ModelStatus instance_get_string(ModelInstance *m, const char *fn, const ValueReference vr[], size_t n,
                                const char *out[]);
ModelStatus instance_set_real(ModelInstance *m, const char *fn, const ValueReference vr[], size_t n,
                              const double value[]);
ModelStatus instance_set_int(ModelInstance *m, const char *fn, char type, const ValueReference vr[], size_t n,
                             const int value[]);
ModelStatus instance_set_string(ModelInstance *m, const char *fn, const ValueReference vr[], size_t n,
                                const char *const value[]);

/* FMU states: opaque blobs of this FMU (a validated byte layout, instance.c "FMU state"). */
ModelStatus instance_get_state(ModelInstance *m, const char *fn, void **state);
ModelStatus instance_set_state(ModelInstance *m, const char *fn, const void *state);
ModelStatus instance_free_state(ModelInstance *m, const char *fn, void **state);
ModelStatus instance_state_size(ModelInstance *m, const char *fn, const void *state, size_t *size);
ModelStatus instance_serialize(ModelInstance *m, const char *fn, const void *state, unsigned char bytes[],
                               size_t size);
ModelStatus instance_deserialize(ModelInstance *m, const char *fn, const unsigned char bytes[], size_t size,
                                 void **state);

/* Co-Simulation: the step from t over h (refused with MODEL_DISCARD, nothing changed, for a bad t or h). */
ModelStatus instance_do_step(ModelInstance *m, const char *fn, double t, double h);

/* Model Exchange. */
ModelStatus instance_enter_event_mode(ModelInstance *m, const char *fn);
/* Event Mode's update: these FMUs have no discrete states or events, so every answer is "no". */
ModelStatus instance_update_discrete_states(ModelInstance *m, const char *fn);
ModelStatus instance_enter_continuous_time_mode(ModelInstance *m, const char *fn);
ModelStatus instance_completed_integrator_step(ModelInstance *m, const char *fn);
ModelStatus instance_set_time(ModelInstance *m, const char *fn, double time);
ModelStatus instance_set_states(ModelInstance *m, const char *fn, const double x[], size_t n);
ModelStatus instance_get_derivatives(ModelInstance *m, const char *fn, double dx[], size_t n);
ModelStatus instance_get_event_indicators(ModelInstance *m, const char *fn, size_t n);
ModelStatus instance_get_states(ModelInstance *m, const char *fn, double x[], size_t n);
ModelStatus instance_get_nominals(ModelInstance *m, const char *fn, double x[], size_t n);

#endif
