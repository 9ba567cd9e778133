/* RoadProfile in C: the harmonic ISO 8608 road of fmu_mount/physics/road.py over the native FMUs'
 * version-neutral core (core/instance.c), with the same profile for the same parameters (common/road.h: numpy's
 * phases bit for bit, the sums to rounding).
 *
 * Time as the pythonfmu slave (road_profile_fmu.py): before the first step the outputs are the
 * direct sum at the start time; every step of the same size (within a relative 1e-9) continuing the
 * grid advances k, t = tb + k dt; a new step size or a point off the grid starts a new grid at the
 * communication point (tb = t, k = 1 after the step).  On a grid the outputs come from the grid
 * evaluator at k (road.h: a rotation per harmonic and step, an exact anchor every 1024 steps, the
 * value a function of k alone, so a restored FMU state gives a run's numbers bit for bit).
 *
 * The harmonics (4 N doubles) and the evaluator (4 N) live in ModelInstance.cache, rebuilt when the
 * parameters or the grid differ from the cache's (after a reset, or on a new grid).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"
#include "road.h"

#if NX != 0
#error "RoadProfile has no continuous states"
#endif

#define K_MAX ((int64_t)1 << 52)  /* grid index limit (exact in a double): then a new grid starts */

/* G_d(n0) of the ISO 8608 classes A..H (m3): physics.road.ROAD_CLASSES (the native tests compare
 * the profiles of every class with the Python road) */
static const char CLASS_NAMES[] = "ABCDEFGH";
static const double CLASS_VALUES[8] = {16e-6, 64e-6, 256e-6, 1024e-6, 4096e-6, 16384e-6, 65536e-6, 262144e-6};

typedef struct {
    double g0, waviness, speed, length, n_min, n_max; /* the parameters the harmonics are made of */
    int64_t seed;
    int grid_ready;
    RoadHarmonics r;
    RoadGrid g;
} RoadCache;

void model_free_cache(ModelInstance *m) {
    RoadCache *c = (RoadCache *)m->cache;
    if (c) free(c->r.amplitude);
    free(c);
    m->cache = NULL;
}

static double class_value(const ModelInstance *m) {
    const char *p = strchr(CLASS_NAMES, m->v.s[VR_road_class][0]);
    return p && m->v.s[VR_road_class][0] && !m->v.s[VR_road_class][1] ? CLASS_VALUES[p - CLASS_NAMES] : NAN;
}

ModelStatus model_check(ModelInstance *m) {
    const double *r = m->v.r;
    if (!(r[VR_n_max] > r[VR_n_min])) {
        model_error(m, "parameter 'n_max' = %.17g 1/m is invalid: allowed is a number > n_min = %.17g (in 1/m)",
                    r[VR_n_max], r[VR_n_min]);
        return MODEL_ERROR;
    }
    if ((r[VR_n_max] - r[VR_n_min]) * r[VR_length] > ROAD_MAX_HARMONICS) {
        model_error(m, "parameter 'length' = %.17g m is invalid: allowed is at most %.0f harmonics, (n_max - n_min) "
                    "* length <= %.0f", r[VR_length], ROAD_MAX_HARMONICS, ROAD_MAX_HARMONICS);
        return MODEL_ERROR;
    }
    return MODEL_OK;
}

/* the cache of the current parameters, (re)built if needed; NULL (logged) when out of memory */
static RoadCache *cache(ModelInstance *m) {
    const ModelData *d = &m->v.d;
    RoadCache *c = (RoadCache *)m->cache;
    if (c && c->g0 == d->g0 && c->waviness == d->waviness && c->speed == d->speed && c->length == d->length &&
        c->n_min == d->n_min && c->n_max == d->n_max && c->seed == d->seed)
        return c;
    model_free_cache(m);
    size_t n = road_harmonics(d->n_min, d->n_max, d->length);
    if (n == 0) {  /* model_check refuses such parameters first */
        model_error(m, "parameter 'length' = %.17g m is invalid: allowed is at most %.0f harmonics", d->length,
                    ROAD_MAX_HARMONICS);
        return NULL;
    }
    c = (RoadCache *)calloc(1, sizeof *c);
    double *mem = c ? (double *)malloc(8 * n * sizeof *mem) : NULL;
    if (!mem) {
        free(c);
        model_error(m, "out of memory for %zu road harmonics", n);
        return NULL;
    }
    c->g0 = d->g0, c->waviness = d->waviness, c->speed = d->speed, c->length = d->length;
    c->n_min = d->n_min, c->n_max = d->n_max, c->seed = d->seed;
    c->r.n = n;
    c->r.amplitude = mem, c->r.phase = mem + n, c->r.omega = mem + 2 * n, c->r.amp_omega = mem + 3 * n;
    c->g.c = mem + 4 * n, c->g.s = mem + 5 * n, c->g.cos_step = mem + 6 * n, c->g.sin_step = mem + 7 * n;
    road_fill(&c->r, d->g0, d->waviness, d->speed, d->length, d->n_min, (uint64_t)d->seed);
    m->cache = c;
    return c;
}

ModelStatus model_initialize(ModelInstance *m) {
    ModelData *d = &m->v.d;
    const double *r = m->v.r;
    d->g0 = class_value(m);
    d->waviness = r[VR_waviness];
    d->speed = r[VR_speed];
    d->length = r[VR_length];
    d->n_min = r[VR_n_min];
    d->n_max = r[VR_n_max];
    d->seed = m->v.i[VR_seed];
    d->tb = m->v.time;
    d->dt = 0.0;
    d->k = 0;
    return cache(m) ? MODEL_OK : MODEL_ERROR;
}

void model_input_changed(ModelInstance *m, ValueReference vr) {
    (void)m, (void)vr; /* no inputs */
}

void model_outputs(ModelInstance *m) {
    const ModelData *d = &m->v.d;
    RoadCache *c = cache(m);
    double h = NAN, hdot = NAN;
    if (c && d->dt == 0.0) {
        road_height_and_rate(&c->r, m->v.time, &h, &hdot);
    } else if (c) {
        if (!c->grid_ready || c->g.t0 != d->tb || c->g.dt != d->dt) {
            road_grid_start(&c->g, &c->r, d->tb, d->dt);
            c->grid_ready = 1;
        }
        road_grid_at(&c->g, &c->r, d->k, &h, &hdot);
    }
    m->v.r[VR_h] = h;
    m->v.r[VR_hdot] = hdot;
}

void model_save_extra(const ModelInstance *m, double extra[MODEL_STATE_EXTRA]) {
    extra[0] = m->v.d.tb;
    extra[1] = m->v.d.dt;
    extra[2] = (double)m->v.d.k;
}

ModelStatus model_restore_extra(ModelInstance *m, const double extra[MODEL_STATE_EXTRA]) {
    ModelData *d = &m->v.d;
    double tb = extra[0], dt = extra[1], k = extra[2], t = m->v.time;
    const char *problem = NULL;
    if (dt == 0.0 && !(k == 0.0 && tb == t))
        problem = "before the first step (dt = 0) k = 0 and tb = the time";
    else if (!(dt >= 0.0 && dt <= 2.0 * MODEL_TIME_MAX && fabs(tb) <= MODEL_TIME_MAX))
        problem = "0 <= dt <= 2 MODEL_TIME_MAX and |tb| <= MODEL_TIME_MAX";
    else if (dt > 0.0 && !(k >= 1.0 && k <= (double)K_MAX && k == floor(k)))
        problem = "an integer k with 1 <= k <= 2^52";
    else if (dt > 0.0 && !(fabs(tb + k * dt - t) <= 1e-6 * fmax(fabs(t), dt)))
        problem = "tb + k dt = the time (to 1e-6 of the time or the step)";
    if (problem) {
        model_error(m, "FMU state: fields 'tb' = %.17g s, 'dt' = %.17g s, 'k' = %.17g (the time grid) are invalid at "
                    "time %.17g s: allowed is %s", tb, dt, k, t, problem);
        return MODEL_ERROR;
    }
    d->tb = tb;
    d->dt = dt;
    d->k = (int64_t)k;
    return MODEL_OK;
}

ModelStatus model_derivatives(ModelInstance *m, const double *x, double *dx) {
    (void)m, (void)x, (void)dx;
    return MODEL_OK;
}

ModelStatus model_do_step(ModelInstance *m, double t, double dt) {
    ModelData *d = &m->v.d;
    if (d->k < K_MAX && model_same_step(dt, d->dt) &&
        fabs(t - (d->tb + (double)d->k * d->dt)) <= MODEL_SAME_STEP * fmax(fabs(t), d->dt)) {
        d->k += 1;
    } else {  /* first step, a new step size, or a point off the grid: a new grid from here */
        d->tb = t;
        d->dt = dt;
        d->k = 1;
    }
    return MODEL_OK;
}
