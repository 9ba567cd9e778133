/* HydraulicMount in C: the n-channel hydraulic mount of fmu_mount/physics/mount.py over the native FMUs'
 * version-neutral core (core/instance.c).  The same equations (see mount.py's docstring for their derivation, and
 * COMMON contract 1 for the amplitude-dependent terms):
 *
 *   p1_lin = (A_p x - V)/C_u,   p2 = V/C_L (0 for C_L = inf),   p_min = p_vapour - p_atm
 *   p1 = p1_lin (cavitation off), or p_min + w softplus((p1_lin - p_min)/w) (on, w = cavitation_width)
 *   I_i dq_i/dt = p1 - p2 - phi_i R_i q_i - K rho |q_i| q_i / (2 A_i^2)        channel i = 1..n
 *     phi_i = 1 (laminar laws) or phi(Re_i) (blasius: physics/channels.py friction_ratio, the same formula),
 *     Re_i = 2 rho |q_i| / (eta sqrt(pi A_i))
 *   I_d dq_d/dt = p1 - p2 - R_d q_d - p_stop(V_d) - R_stop phi'(V_d/V_f) q_d    limited decoupler
 *     with p_stop = k_s V_f phi(V_d/V_f), phi(u) = c [softplus((u-1)/c) - softplus((-u-1)/c)],
 *     R_stop = 2 zeta sqrt(k_s I_d)   (linear decoupler: no stop terms; off: no decoupler)
 *   dV/dt = sum q_i + q_d,  dV_d/dt = q_d
 *   F = K_r x + B_r v + A_p p1,  F_rate = K_r v + A_p s (A_p v - sum q_i - q_d)/C_u,
 *     s = 1 (off) or logistic((p1_lin - p_min)/w) (on)
 *
 * States (always 7, Model Exchange needs a fixed number): V, q_1..q_4, q_d, V_d; those of unused
 * channels and of an absent decoupler stay 0.  Co-Simulation steps exactly as the pythonfmu slave
 * (MountStepper.advance): a communication step dt is split into n = ceil(dt/internal_step (1 - 1e-9))
 * equal RK4 substeps, and the displacement follows the first-order hold x(t_k + tau) = x_k + v_k tau;
 * after the step the outputs use the held x_k + v_k dt until the master sets x again.
 *
 * Linear models (decoupler off or linear, K = 0, cavitation off): RK4 applied to a linear ODE with the
 * linear hold is a linear map of (y, x_k, v_k), so its matrix G (columns: the substeps applied to unit
 * vectors) is computed once per step size and a step is y_new = G [y; x_k; v_k] (as the pythonfmu slave's
 * composed step matrix: the same scheme, equal to rounding).
 *
 * Validity (physics/validity.py): Re_channel_max from the state; p1_min the initial p1, then the lowest p1 at
 * each accepted point (a communication point; in Model Exchange a completed integrator step), where a warning is
 * logged once per instance per cause: p1_min below p_vapour - p_atm with cavitation off, a channel's Re above
 * 2300 with a laminar law and K = 0.  p1_min and the causes warned are ModelData, so an FMU state keeps them.
 */
#include <math.h>
#include <string.h>

#include "model.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#define NS 7 /* V, q_1..q_4, q_d, V_d */
/* physics/channels.py: laminar up to RE_LAMINAR, Blasius f = 0.3164 Re^-0.25 from RE_TURBULENT */
#define RE_LAMINAR 2300.0
#define RE_TURBULENT 4000.0
#define BLASIUS_COEFFICIENT 0.3164
#define BLASIUS_EXPONENT 0.75
#define S_QD 5
#define S_VD 6

static const ValueReference AREA[MOUNT_N_MAX] = {VR_channel_1_area, VR_channel_2_area, VR_channel_3_area,
                                                     VR_channel_4_area};
static const ValueReference LENGTH[MOUNT_N_MAX] = {VR_channel_1_length, VR_channel_2_length,
                                                       VR_channel_3_length, VR_channel_4_length};
static const ValueReference Q_OUT[MOUNT_N_MAX] = {VR_q_channel_1, VR_q_channel_2, VR_q_channel_3,
                                                      VR_q_channel_4};

#if NX != NS
#error "HydraulicMount: the variable table must declare 7 continuous states"
#endif

static void pressures(const ModelData *d, const double *y, double x, double *p1, double *s, double *p2);

/* ------------------------------------------------------------------ parameters */
ModelStatus model_check(ModelInstance *m) {
#ifdef VR_p_vapour
    if (!(m->v.r[VR_p_vapour] < m->v.r[VR_p_atm])) {
        model_error(m, "parameter 'p_vapour' = %.17g Pa is invalid: allowed is a number < p_atm = %.17g Pa",
                    m->v.r[VR_p_vapour], m->v.r[VR_p_atm]);
        return MODEL_ERROR;
    }
#endif
    (void)m;
    return MODEL_OK;
}

static void derive(ModelInstance *m) {
    ModelData *d = &m->v.d;
    const double *r = m->v.r;
    double rho = r[VR_rho], eta = r[VR_eta], K = 0.0;
#ifdef VR_channel_loss_coefficient
    K = r[VR_channel_loss_coefficient];
#endif
    int paper = model_is(m, VR_resistance_law, "paper");
    d->blasius = model_is(m, VR_resistance_law, "blasius");
    d->n = m->v.i[VR_n_channels];
    for (int k = 0; k < MOUNT_N_MAX; k++) {
        double A = r[AREA[k]], L = r[LENGTH[k]];
        d->I[k] = rho * L / A;  /* physics.channels: I = rho L / A, R by the named law (blasius: Poiseuille) */
        d->R[k] = paper ? pow(M_PI, 3) * eta * L / (2.0 * (A * A)) : 8.0 * M_PI * eta * L / (A * A);
        d->loss[k] = K * rho / (2.0 * (A * A));
        d->re_per_flow[k] = 2.0 * rho / (eta * sqrt(M_PI * A));
    }
    d->K_r = r[VR_K_r];
    d->B_r = r[VR_B_r];
    d->A_p = r[VR_A_p];
    d->C_u = r[VR_C_u];
    d->C_L = r[VR_C_L];
    d->C_L_inf = isinf(d->C_L);
    d->decoupler = model_is(m, VR_decoupler_mode, "limited") ? 2 : model_is(m, VR_decoupler_mode, "linear") ? 1 : 0;
    d->I_d = r[VR_I_d];
    d->R_d = r[VR_R_d];
    d->free_volume = r[VR_decoupler_free_volume];
    d->stop_stiffness = r[VR_decoupler_stop_stiffness];
    d->closure_width = r[VR_decoupler_closure_width];
    d->stop_damping = 2.0 * r[VR_decoupler_stop_damping_ratio] * sqrt(d->stop_stiffness * d->I_d);
    d->cavitation = 0;
#ifdef VR_cavitation
    d->cavitation = model_is(m, VR_cavitation, "on");
    d->p_min = r[VR_p_vapour] - r[VR_p_atm];
    d->cavitation_width = r[VR_cavitation_width];
#endif
    d->internal_step = r[VR_internal_step];
    d->linear = d->decoupler != 2 && !d->cavitation && !d->blasius;
    for (int k = 0; k < d->n; k++) d->linear = d->linear && d->loss[k] == 0.0;
    d->G_dt = 0.0;
    /* the validity limits (physics.validity.validity_limits) */
    d->p1_limit = r[VR_p_vapour] - r[VR_p_atm];
    d->turbulence = d->blasius || K > 0.0;
}

ModelStatus model_initialize(ModelInstance *m) {
    ModelData *d = &m->v.d;
    derive(m);
    d->x_now = m->v.r[VR_x];
    memset(m->v.x, 0, sizeof m->v.x);
    if (model_is(m, VR_initial_state, "equilibrium")) {
        /* static equilibrium at x: no flow, p1 = p2 (mount.equilibrium_state) */
        double c = d->C_L_inf ? 0.0 : 1.0 / d->C_L;
        m->v.x[0] = d->A_p * d->x_now / (1.0 + d->C_u * c);
    }
    double p1, s, p2;
    pressures(d, m->v.x, d->x_now, &p1, &s, &p2);
    d->p1_min = p1;
    d->warned_p1 = d->warned_re = 0;
    return MODEL_OK;
}

void model_input_changed(ModelInstance *m, ValueReference vr) {
    if (vr == VR_x) m->v.d.x_now = m->v.r[VR_x];
}

/* ------------------------------------------------------------------ equations */
/* p1 (with the cavitation limit), its slope s = dp1/dp1_lin, and p2 */
static void pressures(const ModelData *d, const double *y, double x, double *p1, double *s, double *p2) {
    double p1_lin = (d->A_p * x - y[0]) / d->C_u;
    *p1 = p1_lin;
    *s = 1.0;
    if (d->cavitation) {
        double z = (p1_lin - d->p_min) / d->cavitation_width;
        /* p_min + w softplus(z) written as p1_lin + w softplus(-z) (softplus(z) = z + softplus(-z)), as
         * physics mount._cavitation: the first form cancels where p1 ~ 0 (z ~ -p_min/w, p_min ~ -1e5 Pa),
         * losing ~1e-11 Pa there, which tests/native/test_kernel.py found */
        *p1 = p1_lin + d->cavitation_width * model_softplus(-z);
        *s = model_logistic(z);
    }
    *p2 = d->C_L_inf ? 0.0 : y[0] / d->C_L;
}

/* The friction ratio phi = f Re / 64 = dp / (R q) of the blasius law at Reynolds number re >= 0 (physics/channels.py
 * friction_ratio: ln phi a cubic Hermite in ln Re from (ln 2300, 0, slope 0) to Blasius at 4000, Blasius beyond). */
static double friction_ratio(double re) {
    const double x1 = log(RE_LAMINAR), h = log(RE_TURBULENT) - log(RE_LAMINAR);
    const double y2 = log(BLASIUS_COEFFICIENT / 64.0) + BLASIUS_EXPONENT * log(RE_TURBULENT);
    double x = log(re > RE_LAMINAR ? re : RE_LAMINAR), t = (x - x1) / h;
    if (t > 1.0) t = 1.0;
    double t2 = t * t, t3 = t2 * t, beyond = x - x1 - h;
    double y = y2 * (3.0 * t2 - 2.0 * t3) + BLASIUS_EXPONENT * h * (t3 - t2) + BLASIUS_EXPONENT * (beyond > 0.0 ? beyond : 0.0);
    return exp(y);
}

static void rhs(const ModelData *d, const double *y, double x, double *dy) {
    double p1, s, p2;
    pressures(d, y, x, &p1, &s, &p2);
    double dp = p1 - p2, total = 0.0;
    for (int k = 0; k < MOUNT_N_MAX; k++) {
        double q = y[1 + k];
        if (k < d->n) {
            double f = dp - d->R[k] * q;
            if (d->loss[k] != 0.0) f -= d->loss[k] * fabs(q) * q;
            if (d->blasius) f -= (friction_ratio(d->re_per_flow[k] * fabs(q)) - 1.0) * d->R[k] * q;
            dy[1 + k] = f / d->I[k];
            total = k == 0 ? q : total + q;
        } else {
            dy[1 + k] = 0.0;
        }
    }
    dy[S_QD] = dy[S_VD] = 0.0;
    if (d->decoupler) {
        double qd = y[S_QD], stop = 0.0;
        if (d->decoupler == 2) {
            double u = y[S_VD] / d->free_volume, w = d->closure_width;
            double phi = w * (model_softplus((u - 1.0) / w) - model_softplus((-u - 1.0) / w));
            double engaged = model_logistic((u - 1.0) / w) + model_logistic((-u - 1.0) / w);
            stop = d->stop_stiffness * d->free_volume * phi + d->stop_damping * engaged * qd;
        }
        dy[S_QD] = (dp - d->R_d * qd - stop) / d->I_d;
        dy[S_VD] = qd;
        total += qd;
    }
    dy[0] = total;
}

/* The largest Reynolds number of the channels in use at state y. */
static double reynolds_max(const ModelData *d, const double *y) {
    double re = 0.0;
    for (int k = 0; k < d->n; k++) {
        double rk = d->re_per_flow[k] * fabs(y[1 + k]);
        if (rk > re) re = rk;
    }
    return re;
}

/* An accepted point at time t (state y, displacement x): the running minimum of p1, and a warning once per cause
 * when the run leaves the model's validity (the texts of physics/validity.py). */
static void observe(ModelInstance *m, const double *y, double x, double t) {
    ModelData *d = &m->v.d;
    double p1, s, p2;
    pressures(d, y, x, &p1, &s, &p2);
    if (p1 < d->p1_min) d->p1_min = p1;
    if (!d->warned_p1 && !d->cavitation && d->p1_min < d->p1_limit) {
        model_log(m, MODEL_WARNING, "at t = %.10g s the run leaves the model's validity: p1 = %.6g Pa is below "
                  "p_vapour - p_atm = %.6g Pa with cavitation = off: the absolute pressure would be below the vapour "
                  "pressure (cavitation = on models the limit); logged once per instance", t, d->p1_min, d->p1_limit);
        d->warned_p1 = 1;
    }
    if (!d->warned_re && !d->turbulence) {
        double re = reynolds_max(d, y);
        if (re > RE_LAMINAR) {
            model_log(m, MODEL_WARNING, "at t = %.10g s the run leaves the model's validity: Re_channel_max = %.6g is "
                      "above %g, the end of laminar channel flow, with a laminar resistance law and "
                      "channel_loss_coefficient = 0 (resistance_law = blasius models turbulent friction, "
                      "channel_loss_coefficient > 0 entrance and exit losses); logged once per instance", t, re,
                      RE_LAMINAR);
            d->warned_re = 1;
        }
    }
}

void model_completed_integrator_step(ModelInstance *m) { observe(m, m->v.x, m->v.r[VR_x], m->v.time); }

/* The outputs in the order F, F_rate, p1, p2, q_channel[1..4], q_d, V_d. */
static void outputs(const ModelData *d, const double *y, double x, double v, double *out) {
    double p1, s, p2, flow = 0.0;
    pressures(d, y, x, &p1, &s, &p2);
    for (int k = 0; k < d->n; k++) flow += y[1 + k];
    if (d->decoupler) flow += y[S_QD];
    out[0] = d->K_r * x + d->B_r * v + d->A_p * p1;
    out[1] = d->K_r * v + d->A_p * (s * (d->A_p * v - flow) / d->C_u);
    out[2] = p1;
    out[3] = p2;
    for (int k = 0; k < MOUNT_N_MAX; k++) out[4 + k] = k < d->n ? y[1 + k] : 0.0;
    out[8] = d->decoupler ? y[S_QD] : 0.0;
    out[9] = d->decoupler ? y[S_VD] : 0.0;
}

static double x_used(const ModelInstance *m) {
    return m->type == MODEL_COSIMULATION ? m->v.d.x_now : m->v.r[VR_x];
}

void model_outputs(ModelInstance *m) {
    double out[10];
    double *r = m->v.r;
    outputs(&m->v.d, m->v.x, x_used(m), r[VR_v], out);
    r[VR_F] = out[0];
    r[VR_F_rate] = out[1];
    r[VR_p1] = out[2];
    r[VR_p2] = out[3];
    for (int k = 0; k < MOUNT_N_MAX; k++) r[Q_OUT[k]] = out[4 + k];
    r[VR_q_d] = out[8];
    r[VR_V_d] = out[9];
    r[VR_Re_channel_max] = reynolds_max(&m->v.d, m->v.x);
    r[VR_p1_min] = m->v.d.p1_min;
    r[VR_V] = m->v.x[0];
}

ModelStatus model_derivatives(ModelInstance *m, const double *x, double *dx) {
    rhs(&m->v.d, x, x_used(m), dx);
    for (int k = 0; k < NS; k++)
        if (!isfinite(dx[k])) {
            model_error(m, "the derivatives are not finite at t = %.17g s (x = %.17g m): check the states and "
                        "inputs", m->v.time, x_used(m));
            return MODEL_DISCARD;
        }
    return MODEL_OK;
}

/* ------------------------------------------------------------------ Co-Simulation */
/* The right-hand side with the hold x0 + v tau (MountStepper.advance). */
typedef struct {
    const ModelData *d;
    double x0, v;
} Hold;

static void rhs_held(const void *ctx, double tau, const double *y, double *dy) {
    const Hold *hold = (const Hold *)ctx;
    rhs(hold->d, y, hold->x0 + hold->v * tau, dy);
}

/* The n_sub substeps of h from z = [y; x0; v] (model_step_map's advance). */
static void advance(const ModelInstance *m, const double *z, double *y, long n_sub, double h) {
    Hold hold = {&m->v.d, z[NS], z[NS + 1]};
    memcpy(y, z, NS * sizeof *y);
    model_rk4(rhs_held, &hold, NS, y, n_sub, h);
}

ModelStatus model_do_step(ModelInstance *m, double t, double dt) {
    ModelData *d = &m->v.d;
    long n_sub = model_step_substeps(m, t, dt, d->internal_step);
    if (n_sub == 0) return MODEL_DISCARD;
    double x0 = d->x_now, v = m->v.r[VR_v], y[NS];
    double scratch[NS * (NS + 2)];  /* a new step map, committed with the step only */
    const double *G = NULL;
    if (d->linear) {
        G = model_step_map(m, advance, NS, NS + 2, dt, n_sub, &d->G[0][0], d->G_dt, scratch);
        for (int i = 0; i < NS; i++) {
            const double *g = G + i * (NS + 2);
            double acc = g[NS] * x0 + g[NS + 1] * v;
            for (int c = 0; c < NS; c++) acc += g[c] * m->v.x[c];
            y[i] = acc;
        }
    } else {
        Hold hold = {d, x0, v};
        memcpy(y, m->v.x, sizeof y);
        model_rk4(rhs_held, &hold, NS, y, n_sub, dt / (double)n_sub);
    }
    double x_new = x0 + v * dt, out[10];
    outputs(d, y, x_new, v, out);
    int finite = isfinite(x_new);
    for (int i = 0; i < NS; i++) finite = finite && isfinite(y[i]) && fabs(y[i]) < 1e300;
    for (int i = 0; i < 10; i++) finite = finite && isfinite(out[i]) && fabs(out[i]) < 1e300;
    if (!finite)
        return model_refuse_step(m, t, dt, "the state or the outputs would not be finite after the step (inputs x = "
                                 "%.17g m, v = %.17g m/s): check the inputs and internal_step = %.17g s", x0, v,
                                 d->internal_step);
    memcpy(m->v.x, y, sizeof y);
    d->x_now = x_new;
    if (G) model_keep_step_map(G, scratch, &d->G[0][0], &d->G_dt, dt, NS, NS + 2);
    observe(m, y, x_new, t + dt);
    return MODEL_OK;
}

/* ------------------------------------------------------------------ FMU state */
void model_save_extra(const ModelInstance *m, double extra[MODEL_STATE_EXTRA]) {
    extra[0] = m->v.d.x_now;
    extra[1] = m->v.d.G_dt;
    extra[2] = m->v.d.p1_min;
    extra[3] = m->v.d.warned_p1;
    extra[4] = m->v.d.warned_re;
}

ModelStatus model_restore_extra(ModelInstance *m, const double extra[MODEL_STATE_EXTRA]) {
    ModelData *d = &m->v.d;
    /* the validity record: a running minimum of p1 (finite, Pa) and two once-per-cause flags (0 or 1) */
    if (!isfinite(extra[2])) {
        model_error(m, "FMU state: field 'p1_min' = %.17g Pa is invalid: allowed is a finite pressure", extra[2]);
        return MODEL_ERROR;
    }
    for (int k = 3; k < 5; k++) {
        if (extra[k] != 0.0 && extra[k] != 1.0) {
            model_error(m, "FMU state: field '%s' = %.17g is invalid: allowed is 0 or 1", k == 3 ? "warned_p1" :
                        "warned_re", extra[k]);
            return MODEL_ERROR;
        }
    }
    ModelStatus status = model_restore_step_map(m, advance, NS, NS + 2, extra[1], d->internal_step, d->linear,
                                               &d->G[0][0], &d->G_dt);
    if (status != MODEL_OK) return status;
    d->x_now = extra[0];
    d->p1_min = extra[2];
    d->warned_p1 = (int)extra[3];
    d->warned_re = (int)extra[4];
    return MODEL_OK;
}
