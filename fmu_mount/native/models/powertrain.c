/* Powertrain in C: a rigid powertrain (6 DOF, small motions about its centre of gravity) on up to four
 * mounts, over the version-neutral core (core/instance.c).  Issue 19; the physics of the same system is
 * fmu_mount/physics/powertrain.py (its frequency-domain solution is what the co-simulation is held to).
 *
 * Coordinates q = (x, y, z, theta_x, theta_y, theta_z) of the centre of gravity, vehicle axes (x forward,
 * y left, z up), deviations from the static equilibrium (gravity and the static mount forces cancel).  A
 * mount at r_k from the CG deflects by d_k = u + theta x r_k = T_k q, T_k = [I, -skew(r_k)] (powertrain
 * minus body; the body, the mounts' bases, is fixed).  A rubber axis a of mount k puts the force
 * f_a = k_a d_a + c_a d_a' on the body and -f_a on the powertrain; a hydraulic z axis puts the
 * HydraulicMount's F (tension positive: F = K_r x + B_r v + A_p p1 with x = d_z) on the body.  So
 *
 *   M q'' = -K q - C q' - sum_{k hydraulic} t_k^T F_k + (0, 0, 0, 0, T(t), 0)^T,
 *
 * M = diag(m, m, m, J) (J the inertia tensor about the CG), K = sum_k T_k^T diag(k_k) T_k and
 * C = sum_k T_k^T diag(c_k) T_k over the rubber axes, t_k the z row of T_k, T(t) = T0 sin(2 pi f t).
 *
 * State: q then q' (the Model Exchange states, in this order), zero at the start (the static
 * equilibrium).  Co-Simulation: a communication step dt is split into n = ceil(dt/internal_step
 * (1 - 1e-9)) equal RK4 substeps (4th order); the hydraulic forces follow the first-order hold
 * F_k + F_rate_k tau (tau from the start of the step, as the QuarterCar's F_rate) and the torque is
 * evaluated at the stage times.  Outputs: q, q', the torque, per mount its z deflection and rate (the
 * HydraulicMount's x and v: state only, no direct feedthrough) and the force on the body (its z component
 * is the input F for a hydraulic axis: direct feedthrough).
 *
 * model_check refuses, at the end of initialisation, an inertia tensor J unless J - PT_INERTIA_MIN_RATIO
 * tr(J) E is positive definite (Cholesky): its smallest principal moment must exceed that ratio (config.h,
 * from physics.powertrain.INERTIA_MIN_RATIO, which states the rule and its reason; the physics checks
 * the same shifted tensor); every other parameter has its own range (mass > 0, stiffnesses and
 * dampings >= 0).
 */
#include <math.h>
#include <string.h>

#include "model.h"

#define NQ 6
#define NS 12

#if NX != NS
#error "Powertrain: the variable table must declare 12 continuous states"
#endif

#define SLOT(k) \
    {VR_mount_##k##_position_x, VR_mount_##k##_position_y, VR_mount_##k##_position_z, \
     VR_mount_##k##_k_x, VR_mount_##k##_k_y, VR_mount_##k##_k_z, \
     VR_mount_##k##_c_x, VR_mount_##k##_c_y, VR_mount_##k##_c_z, VR_mount_##k##_hydraulic, \
     VR_mount_##k##_F, VR_mount_##k##_F_rate, VR_mount_##k##_x, VR_mount_##k##_v, \
     VR_mount_##k##_F_body_x, VR_mount_##k##_F_body_y, VR_mount_##k##_F_body_z}
enum { S_POS = 0, S_K = 3, S_C = 6, S_HYD = 9, S_F = 10, S_FRATE = 11, S_X = 12, S_V = 13, S_FBODY = 14, S_N = 17 };
static const ValueReference SLOT_VR[PT_N_MAX][S_N] = {SLOT(1), SLOT(2), SLOT(3), SLOT(4)};
static const ValueReference STATE_VR[NS] = {VR_x, VR_y, VR_z, VR_theta_x, VR_theta_y, VR_theta_z,
                                                VR_v_x, VR_v_y, VR_v_z, VR_omega_x, VR_omega_y, VR_omega_z};

static const double TWO_PI = 6.283185307179586;

/* the inertia tensor from its six parameters */
static void inertia(const double *r, double J[3][3]) {
    J[0][0] = r[VR_inertia_xx];
    J[1][1] = r[VR_inertia_yy];
    J[2][2] = r[VR_inertia_zz];
    J[0][1] = J[1][0] = r[VR_inertia_xy];
    J[0][2] = J[2][0] = r[VR_inertia_xz];
    J[1][2] = J[2][1] = r[VR_inertia_yz];
}

/* Cholesky factor L of a symmetric 3x3 A (A = L L^T); 0 if A is not positive definite. */
static int cholesky3(double A[3][3], double L[3][3]) {
    memset(L, 0, 9 * sizeof(double));
    for (int j = 0; j < 3; j++) {
        double s = A[j][j];
        for (int p = 0; p < j; p++) s -= L[j][p] * L[j][p];
        if (!(s > 0.0)) return 0;
        L[j][j] = sqrt(s);
        for (int i = j + 1; i < 3; i++) {
            double t = A[i][j];
            for (int p = 0; p < j; p++) t -= L[i][p] * L[j][p];
            L[i][j] = t / L[j][j];
        }
    }
    return 1;
}

ModelStatus model_check(ModelInstance *m) {
    double J[3][3], L[3][3];
    inertia(m->v.r, J);
    const double margin = PT_INERTIA_MIN_RATIO * (J[0][0] + J[1][1] + J[2][2]);
    for (int i = 0; i < 3; i++) J[i][i] -= margin;
    if (!(margin > 0.0) || !cholesky3(J, L)) {
        const double *r = m->v.r;
        model_error(m, "the inertia tensor [[inertia_xx, inertia_xy, inertia_xz], [., inertia_yy, inertia_yz], "
                    "[., ., inertia_zz]] = [[%.17g, %.17g, %.17g], [%.17g, %.17g], [%.17g]] kg.m2 is not positive "
                    "definite with its smallest principal moment above %g times its trace: a rigid body's inertia "
                    "tensor about its centre of gravity must be", r[VR_inertia_xx], r[VR_inertia_xy],
                    r[VR_inertia_xz], r[VR_inertia_yy], r[VR_inertia_yz], r[VR_inertia_zz], PT_INERTIA_MIN_RATIO);
        return MODEL_ERROR;
    }
    return MODEL_OK;
}

ModelStatus model_initialize(ModelInstance *m) {
    ModelData *d = &m->v.d;
    const double *r = m->v.r;
    const int *iv = m->v.i;
    double J[3][3], L[3][3], Jinv[3][3];
    memset(d, 0, sizeof *d);
    d->n_mounts = iv[VR_n_mounts];
    d->torque_amplitude = r[VR_torque_amplitude];
    d->omega = TWO_PI * r[VR_torque_frequency];
    d->internal_step = r[VR_internal_step];
    for (int k = 0; k < d->n_mounts; k++) {
        const ValueReference *s = SLOT_VR[k];
        const double rx = r[s[S_POS]], ry = r[s[S_POS + 1]], rz = r[s[S_POS + 2]];
        /* T = [I, -skew(r)]: d = u + theta x r; -skew(r) = [[0, rz, -ry], [-rz, 0, rx], [ry, -rx, 0]] */
        const double negskew[3][3] = {{0.0, rz, -ry}, {-rz, 0.0, rx}, {ry, -rx, 0.0}};
        d->hydraulic[k] = iv[s[S_HYD]];
        for (int a = 0; a < 3; a++) {
            for (int j = 0; j < 3; j++) {
                d->T[k][a][j] = a == j ? 1.0 : 0.0;
                d->T[k][a][3 + j] = negskew[a][j];
            }
            d->k[k][a] = r[s[S_K + a]];
            d->c[k][a] = r[s[S_C + a]];
        }
        for (int a = 0; a < 3; a++) {
            if (a == 2 && d->hydraulic[k]) continue;  /* the HydraulicMount supplies this axis */
            for (int i = 0; i < NQ; i++)
                for (int j = 0; j < NQ; j++) {
                    d->K[i][j] += d->T[k][a][i] * d->k[k][a] * d->T[k][a][j];
                    d->C[i][j] += d->T[k][a][i] * d->c[k][a] * d->T[k][a][j];
                }
        }
    }
    /* M^-1 = diag(1/m, 1/m, 1/m, J^-1), J^-1 = L^-T L^-1 from the Cholesky factor (model_check passed) */
    inertia(r, J);
    cholesky3(J, L);
    for (int c = 0; c < 3; c++) {  /* column c of J^-1: solve L y = e_c, L^T z = y */
        double y[3], z[3];
        for (int i = 0; i < 3; i++) {
            double t = i == c ? 1.0 : 0.0;
            for (int p = 0; p < i; p++) t -= L[i][p] * y[p];
            y[i] = t / L[i][i];
        }
        for (int i = 2; i >= 0; i--) {
            double t = y[i];
            for (int p = i + 1; p < 3; p++) t -= L[p][i] * z[p];
            z[i] = t / L[i][i];
        }
        for (int i = 0; i < 3; i++) Jinv[i][c] = z[i];
    }
    for (int i = 0; i < 3; i++) {
        d->Minv[i][i] = 1.0 / r[VR_mass];
        for (int j = 0; j < 3; j++) d->Minv[3 + i][3 + j] = Jinv[i][j];
    }
    memset(m->v.x, 0, sizeof m->v.x);
    return MODEL_OK;
}

void model_input_changed(ModelInstance *m, ValueReference vr) {
    (void)m, (void)vr; /* the hold starts from the inputs' values at each step */
}

/* dy/dt for the state y at time t with the hydraulic forces F[k] */
static void rhs(const ModelData *d, const double *y, double t, const double *F, double *dy) {
    double Q[NQ] = {0.0, 0.0, 0.0, 0.0, d->torque_amplitude * sin(d->omega * t), 0.0};
    for (int i = 0; i < NQ; i++) {
        double acc = 0.0;
        for (int j = 0; j < NQ; j++) acc += d->K[i][j] * y[j] + d->C[i][j] * y[NQ + j];
        Q[i] -= acc;
    }
    for (int k = 0; k < d->n_mounts; k++)
        if (d->hydraulic[k])
            for (int i = 0; i < NQ; i++) Q[i] -= d->T[k][2][i] * F[k];
    for (int i = 0; i < NQ; i++) {
        double acc = 0.0;
        for (int j = 0; j < NQ; j++) acc += d->Minv[i][j] * Q[j];
        dy[i] = y[NQ + i];
        dy[NQ + i] = acc;
    }
}

static void inputs_now(const ModelInstance *m, double *F) {
    for (int k = 0; k < PT_N_MAX; k++) F[k] = m->v.r[SLOT_VR[k][S_F]];
}

void model_outputs(ModelInstance *m) {
    const ModelData *d = &m->v.d;
    double *r = m->v.r;
    const double *y = m->v.x;
    for (int i = 0; i < NS; i++) r[STATE_VR[i]] = y[i];
    r[VR_torque] = d->torque_amplitude * sin(d->omega * m->v.time);
    for (int k = 0; k < PT_N_MAX; k++) {
        const ValueReference *s = SLOT_VR[k];
        double dq[3] = {0.0, 0.0, 0.0}, dv[3] = {0.0, 0.0, 0.0};
        if (k < d->n_mounts)
            for (int a = 0; a < 3; a++)
                for (int j = 0; j < NQ; j++) {
                    dq[a] += d->T[k][a][j] * y[j];
                    dv[a] += d->T[k][a][j] * y[NQ + j];
                }
        r[s[S_X]] = dq[2];
        r[s[S_V]] = dv[2];
        for (int a = 0; a < 3; a++)
            r[s[S_FBODY + a]] = k >= d->n_mounts ? 0.0 : (a == 2 && d->hydraulic[k]) ? r[s[S_F]]
                                : d->k[k][a] * dq[a] + d->c[k][a] * dv[a];
    }
}

ModelStatus model_derivatives(ModelInstance *m, const double *x, double *dx) {
    double F[PT_N_MAX];
    inputs_now(m, F);
    rhs(&m->v.d, x, m->v.time, F, dx);
    for (int i = 0; i < NS; i++)
        if (!isfinite(dx[i])) {
            model_error(m, "the derivatives are not finite at t = %.17g s: check the states and inputs", m->v.time);
            return MODEL_DISCARD;
        }
    return MODEL_OK;
}

ModelStatus model_do_step(ModelInstance *m, double t, double dt) {
    const ModelData *d = &m->v.d;
    long n_sub = model_step_substeps(m, t, dt, d->internal_step);
    if (n_sub == 0) return MODEL_DISCARD;
    const double h = dt / (double)n_sub;
    double F0[PT_N_MAX], rate[PT_N_MAX], y[NS], k1[NS], k2[NS], k3[NS], k4[NS], tmp[NS], w[PT_N_MAX];
    inputs_now(m, F0);
    for (int k = 0; k < PT_N_MAX; k++) rate[k] = m->v.r[SLOT_VR[k][S_FRATE]];
    memcpy(y, m->v.x, sizeof y);
    double *stage_k[4] = {k1, k2, k3, k4};
    for (long j = 0; j < n_sub; j++) {
        const double tj = (double)j * h;
        const double tau[4] = {tj, tj + 0.5 * h, tj + 0.5 * h, tj + h};
        const double frac[4] = {0.0, 0.5 * h, 0.5 * h, h};
        for (int st = 0; st < 4; st++) {
            const double *ys = y;
            if (st > 0) {
                for (int i = 0; i < NS; i++) tmp[i] = y[i] + frac[st] * stage_k[st - 1][i];
                ys = tmp;
            }
            for (int k = 0; k < PT_N_MAX; k++) w[k] = F0[k] + rate[k] * tau[st];
            rhs(d, ys, t + tau[st], w, stage_k[st]);
        }
        for (int i = 0; i < NS; i++) y[i] += (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    for (int i = 0; i < NS; i++)
        if (!isfinite(y[i]))
            return model_refuse_step(m, t, dt, "the state would not be finite after the step: check the mount "
                                     "forces (inputs mount[k].F, F_rate) and internal_step = %.17g s",
                                     d->internal_step);
    memcpy(m->v.x, y, sizeof y);
    return MODEL_OK;
}
