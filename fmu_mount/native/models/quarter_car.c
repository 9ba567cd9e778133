/* QuarterCar in C: engine, body and wheel of fmu_mount/physics/quarter_car.py over the native FMUs'
 * version-neutral core (core/instance.c).  The same equations (quarter_car.py's docstring derives them; F is the
 * mount force, tension positive, g_eff = g in 'rest' mode and 0 in 'equilibrium' coordinates):
 *
 *   M_e x_e'' = F_exc - F                                             - M_e g_eff
 *   M_b y_c'' = F - K_u (y_c - z_w) - B_u (y_c' - z_w')               - M_b g_eff
 *   M_w z_w'' = K_u (y_c - z_w) + B_u (y_c' - z_w') - K_t (z_w - h) - B_t (z_w' - hdot) - M_w g_eff
 *
 * State x_e, y_c, z_w, v_e, v_c, v_w (the Model Exchange states, in this order), zero at the start
 * in both modes.  Outputs: the state, the accelerations above at the current inputs, and the mount's
 * inputs x = x_e - y_c, v = v_e - v_c (no feedthrough).
 *
 * Co-Simulation steps as the pythonfmu slave (QuarterCarStepper.advance): a communication step dt
 * is split into n = ceil(dt/internal_step (1 - 1e-9)) equal RK4 substeps, with the inputs held to
 * first order, u(tau) = u_k + r_k tau for u = (F, h, hdot, F_exc) and r = (F_rate, hdot, 0, 0),
 * tau from the start of the step.  The inputs keep their values after a step until the master sets
 * them.  The model is linear in z = [state; F, h, hdot, F_exc; F_rate; 1] (gravity is the constant
 * column), and so is RK4 with the hold: the substeps of a step dt are composed once per step size
 * into the matrix G whose column c is the substeps applied to the unit vector e_c, and a step is
 * y_new = G z (as the pythonfmu slave's composed step matrix in 'equilibrium' mode; equal to the
 * substeps to rounding).
 */
#include <math.h>
#include <string.h>

#include "model.h"

#define NS 6

#if NX != NS
#error "QuarterCar: the variable table must declare 6 continuous states"
#endif

/* the value references of the state outputs, in state order */
static const ValueReference STATE_VR[NS] = {VR_x_e, VR_y_c, VR_z_w, VR_v_e, VR_v_c, VR_v_w};

ModelStatus model_check(ModelInstance *m) {
    (void)m; /* every parameter has its own range; no relation between them */
    return MODEL_OK;
}

ModelStatus model_initialize(ModelInstance *m) {
    ModelData *d = &m->v.d;
    const double *r = m->v.r;
    d->M_e = r[VR_M_e];
    d->M_b = r[VR_M_b];
    d->M_w = r[VR_M_w];
    d->K_u = r[VR_K_u];
    d->B_u = r[VR_B_u];
    d->K_t = r[VR_K_t];
    d->B_t = r[VR_B_t];
    d->gravity = model_is(m, VR_start, "rest") ? r[VR_g] : 0.0;
    d->internal_step = r[VR_internal_step];
    d->G_dt = 0.0;
    memset(m->v.x, 0, sizeof m->v.x);  /* QuarterCar.initial_state: zeros in both modes */
    return MODEL_OK;
}

void model_input_changed(ModelInstance *m, ValueReference vr) {
    (void)m, (void)vr; /* the hold starts from the inputs' values at each step */
}

/* dy/dt for the state y, the inputs F, h, hdot, F_exc and gravity times `one` (QuarterCar.rhs) */
static void rhs(const ModelData *d, const double *y, double F, double h, double hdot, double F_exc, double one,
                double *dy) {
    double g = d->gravity * one;
    double susp = d->K_u * (y[1] - y[2]) + d->B_u * (y[4] - y[5]);
    double tyre = d->K_t * (y[2] - h) + d->B_t * (y[5] - hdot);
    dy[0] = y[3];
    dy[1] = y[4];
    dy[2] = y[5];
    dy[3] = (F_exc - F) / d->M_e - g;
    dy[4] = (F - susp) / d->M_b - g;
    dy[5] = (susp - tyre) / d->M_w - g;
}

static void rhs_now(const ModelInstance *m, const double *y, double *dy) {
    const double *r = m->v.r;
    rhs(&m->v.d, y, r[VR_F], r[VR_h], r[VR_hdot], r[VR_F_exc], 1.0, dy);
}

void model_outputs(ModelInstance *m) {
    double *r = m->v.r, dy[NS];
    const double *y = m->v.x;
    rhs_now(m, y, dy);
    for (int i = 0; i < NS; i++) r[STATE_VR[i]] = y[i];
    r[VR_a_e] = dy[3];
    r[VR_a_c] = dy[4];
    r[VR_a_w] = dy[5];
    r[VR_x] = y[0] - y[1];
    r[VR_v] = y[3] - y[4];
}

ModelStatus model_derivatives(ModelInstance *m, const double *x, double *dx) {
    rhs_now(m, x, dx);
    for (int i = 0; i < NS; i++)
        if (!isfinite(dx[i])) {
            model_error(m, "the derivatives are not finite at t = %.17g s: check the states and inputs", m->v.time);
            return MODEL_DISCARD;
        }
    return MODEL_OK;
}

/* The right-hand side with the inputs of z[6..11] = F, h, hdot, F_exc, F_rate, 1 held to first order:
 * u(tau) = u + r tau, u = (F, h, hdot, F_exc), r = (F_rate, hdot, 0, 0), tau from the start of the step
 * (QuarterCarStepper.advance). */
typedef struct {
    const ModelData *d;
    const double *z;
} Hold;

static void rhs_held(const void *ctx, double tau, const double *y, double *dy) {
    const Hold *hold = (const Hold *)ctx;
    const double *z = hold->z;
    rhs(hold->d, y, z[6] + z[10] * tau, z[7] + z[8] * tau, z[8] + 0.0 * tau, z[9] + 0.0 * tau, z[11], dy);
}

/* The n_sub substeps of h from z = [y; F, h, hdot, F_exc, F_rate, 1] (model_step_map's advance). */
static void advance(const ModelInstance *m, const double *z, double *y, long n_sub, double h) {
    Hold hold = {&m->v.d, z};
    memcpy(y, z, NS * sizeof *y);
    model_rk4(rhs_held, &hold, NS, y, n_sub, h);
}

ModelStatus model_do_step(ModelInstance *m, double t, double dt) {
    ModelData *d = &m->v.d;
    const double *r = m->v.r;
    long n_sub = model_step_substeps(m, t, dt, d->internal_step);
    if (n_sub == 0) return MODEL_DISCARD;
    const double z[12] = {m->v.x[0], m->v.x[1], m->v.x[2], m->v.x[3], m->v.x[4], m->v.x[5],
                          r[VR_F], r[VR_h], r[VR_hdot], r[VR_F_exc], r[VR_F_rate], 1.0};
    const double *u = z + 6, *rate = z + 10;
    double y[NS], scratch[NS * 12];  /* a new step map, committed with the step only */
    const double *G = model_step_map(m, advance, NS, 12, dt, n_sub, &d->G[0][0], d->G_dt, scratch);
    for (int i = 0; i < NS; i++) {
        double acc = 0.0;
        for (int c = 0; c < 12; c++) acc += G[i * 12 + c] * z[c];
        y[i] = acc;
    }
    double dy[NS];
    rhs(d, y, u[0], u[1], u[2], u[3], 1.0, dy);
    int finite = 1;
    for (int i = 0; i < NS; i++) finite = finite && isfinite(y[i]) && isfinite(dy[i]);
    if (!finite)
        return model_refuse_step(m, t, dt, "the state or the outputs would not be finite after the step (inputs F = "
                                 "%.17g N, F_rate = %.17g N/s, h = %.17g m, hdot = %.17g m/s, F_exc = %.17g N): check "
                                 "the inputs and internal_step = %.17g s", u[0], rate[0], u[1], u[2], u[3],
                                 d->internal_step);
    memcpy(m->v.x, y, sizeof y);
    model_keep_step_map(G, scratch, &d->G[0][0], &d->G_dt, dt, NS, 12);
    return MODEL_OK;
}

/* ------------------------------------------------------------------ FMU state */
void model_save_extra(const ModelInstance *m, double extra[MODEL_STATE_EXTRA]) {
    extra[0] = m->v.d.G_dt;
}

ModelStatus model_restore_extra(ModelInstance *m, const double extra[MODEL_STATE_EXTRA]) {
    ModelData *d = &m->v.d;
    return model_restore_step_map(m, advance, NS, 12, extra[0], d->internal_step, 1, &d->G[0][0], &d->G_dt);
}
