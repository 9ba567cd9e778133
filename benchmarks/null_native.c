/* A do-nothing native FMU model: the interface of a real FMU (its variable table, without the Model
 * Exchange states), no equations.  benchmarks/bench.py builds it over the same core and FMI 2.0 adapter as the
 * real native FMUs (fmu_mount/native/core, fmi2), so a step through a host costs only the plumbing of the same
 * interface: the denominator of the native benchmark ratios, as benchmarks/null_slave.py is for pythonfmu. */
#include "model.h"

ModelStatus model_check(ModelInstance *m) { (void)m; return MODEL_OK; }
ModelStatus model_initialize(ModelInstance *m) { (void)m; return MODEL_OK; }
void model_input_changed(ModelInstance *m, ValueReference vr) { (void)m, (void)vr; }
void model_outputs(ModelInstance *m) { (void)m; }
ModelStatus model_derivatives(ModelInstance *m, const double *x, double *dx) {
    (void)m, (void)x, (void)dx;
    return MODEL_OK;
}
ModelStatus model_do_step(ModelInstance *m, double t, double h) {
    (void)m, (void)t, (void)h;
    return MODEL_OK;
}
