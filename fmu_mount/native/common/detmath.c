/* Deterministic sin, cos and pow; see detmath.h. */
#include <math.h>

#include "detmath.h"

/* pi/2 = P1 + P2 + P3 + P4 (P1..P3: 27 significant bits each, so k Pi is exact for |k| < 2^26), 2/pi */
#define PIO2_1 0x1.921fb54p+0
#define PIO2_2 0x1.10b461p-30
#define PIO2_3 0x1.a62633p-58
#define PIO2_4 0x1.45c06e0e68948p-86
#define TWO_OVER_PI 0x1.45f306dc9c883p-1
/* ln 2 = L1 + L2 (L1: 32 significant bits), 1/ln 2 */
#define LN2_1 0x1.62e42ffp-1
#define LN2_2 -0x1.718432a1b0e26p-35
#define INV_LN2 0x1.71547652b82fep+0

/* nearest integer (ties up); floor is exact in IEEE arithmetic */
static double nearest(double x) { return floor(x + 0.5); }

/* 1/n! for n = 0..18 (n! is an exact double up to 18!, so each is the correctly rounded 1/n!) */
static const double INV_FACT[19] = {
    1.0, 1.0, 1.0 / 2.0, 1.0 / 6.0, 1.0 / 24.0, 1.0 / 120.0, 1.0 / 720.0, 1.0 / 5040.0, 1.0 / 40320.0,
    1.0 / 362880.0, 1.0 / 3628800.0, 1.0 / 39916800.0, 1.0 / 479001600.0, 1.0 / 6227020800.0,
    1.0 / 87178291200.0, 1.0 / 1307674368000.0, 1.0 / 20922789888000.0, 1.0 / 355687428096000.0,
    1.0 / 6402373705728000.0};

/* sum_{j=0}^{J} c_j x^j by Horner from the highest term, c_j = s_j / (low + step j)!, low + step J = high,
 * s_j = first (ratio)^j with ratio +1 or -1: a Taylor series of exp, sin or cos (signs are exact) */
static double taylor(double x, int low, int high, int step, double first, double ratio)
{
    double sign = ((high - low) / step) % 2 ? first * ratio : first; /* s_J */
    double p = sign * INV_FACT[high];
    for (int n = high - step; n >= low; n -= step) {
        sign *= ratio;
        p = p * x + sign * INV_FACT[n];
    }
    return p;
}

void det_sincos(double x, double *s, double *c)
{
    if (!isfinite(x)) { /* sin and cos of inf or NaN are NaN (and the quadrant below needs a finite k) */
        *s = *c = x - x;
        return;
    }
    double k = nearest(x * TWO_OVER_PI);
    double r = (((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3) - k * PIO2_4;
    double r2 = r * r;
    /* sin r = r + r^3 P(r^2), P = -1/3! + r^2/5! - ... + r^14/17!;  cos r = 1 + r^2 Q(r^2),
     * Q = -1/2! + r^2/4! - ... - r^16/18! */
    double p = taylor(r2, 3, 17, 2, -1.0, -1.0), q = taylor(r2, 2, 18, 2, -1.0, -1.0);
    double sin_r = r + (r * r2) * p, cos_r = 1.0 + r2 * q;
    /* the quadrant k mod 4 (k is an integer-valued double; fmod is exact) */
    double m = fmod(k, 4.0);
    int quadrant = (int)(m < 0.0 ? m + 4.0 : m);
    switch (quadrant) {
    case 0: *s = sin_r, *c = cos_r; break;
    case 1: *s = cos_r, *c = -sin_r; break;
    case 2: *s = -sin_r, *c = -cos_r; break;
    default: *s = -cos_r, *c = sin_r; break;
    }
}

static double det_log(double x)
{
    int e;
    double m = frexp(x, &e); /* x = m 2^e, m in [1/2, 1): exact */
    if (m < 0x1.6a09e667f3bcdp-1) { /* sqrt(1/2): m in [sqrt(1/2), sqrt(2)) */
        m *= 2.0;
        e -= 1;
    }
    double f = (m - 1.0) / (m + 1.0), s = f * f;
    /* log m = 2 atanh f = 2 f (1 + s/3 + s^2/5 + ... + s^11/23), |f| <= 0.1716, s <= 0.0295 */
    double t = 1.0 / 23.0;
    for (int n = 21; n >= 1; n -= 2) t = t * s + 1.0 / (double)n;
    double log_m = 2.0 * f * t;
    return (double)e * LN2_1 + ((double)e * LN2_2 + log_m);
}

static double det_exp(double z)
{
    if (!(z < 710.0)) return z != z ? z : HUGE_VAL;
    if (z < -746.0) return 0.0;
    double k = nearest(z * INV_LN2);
    double r = (z - k * LN2_1) - k * LN2_2;
    /* exp r = 1 + r (1 + r/2! + ... + r^12/13!), |r| <= ln2/2 (to rounding) */
    return ldexp(1.0 + r * taylor(r, 1, 13, 1, 1.0, 1.0), (int)k);
}

double det_pow(double x, double y)
{
    if (y == floor(y) && fabs(y) <= 64.0) {
        unsigned n = (unsigned)fabs(y);
        double result = 1.0, base = x;
        while (n) {
            if (n & 1u) result *= base;
            base *= base;
            n >>= 1;
        }
        return y < 0.0 ? 1.0 / result : result;
    }
    return det_exp(y * det_log(x));
}
