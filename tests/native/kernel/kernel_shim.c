/* Test-only: a native model's kernel for ctypes (tests/native/test_kernel.py).
 *
 * Compiled with the model file, the core, the FMI 2.0 adapter and the generated config.h into one
 * shared library.  The instance is made and its parameters set through the FMI API (fmi2Instantiate
 * ... fmi2ExitInitializationMode); these functions then hand the test the instance's value and state
 * arrays and call the model's own functions of model.h directly. */
#include "model.h"

#define KERNEL_EXPORT __attribute__((visibility("default")))

KERNEL_EXPORT int kernel_nv(void) { return NV; }
KERNEL_EXPORT int kernel_nx(void) { return NX; }
KERNEL_EXPORT double *kernel_r(void *c) { return ((ModelInstance *)c)->v.r; }
KERNEL_EXPORT double *kernel_x(void *c) { return ((ModelInstance *)c)->v.x; }
KERNEL_EXPORT double kernel_time(void *c) { return ((ModelInstance *)c)->v.time; }
KERNEL_EXPORT int kernel_derivatives(void *c, const double *x, double *dx) {
    return (int)model_derivatives((ModelInstance *)c, x, dx);
}
KERNEL_EXPORT void kernel_outputs(void *c) { model_outputs((ModelInstance *)c); }
KERNEL_EXPORT int kernel_do_step(void *c, double t, double h) { return (int)model_do_step((ModelInstance *)c, t, h); }
