/*
 * rodrigues.c -- rotation matrix <-> rotation vector (axis * angle), exact near 0 and
 * near pi.
 *
 * The angle always comes from atan2(sin, cos) with sin = |vee(R - R^T)| / 2 and
 * cos = (trace R - 1) / 2: acos(cos) alone loses half the digits near 0 (cos is flat
 * there) and asin(sin) near pi/2 and pi. atan2 takes each from where it is accurate.
 *
 * Aliasing: outputs are written last, so r may even point into R (R[0]).
 */
#include <math.h>
#include <stddef.h>

#include "internal.h"

/* Below this angle the series are used. Their first dropped terms are at most
 * t^6 / 480 ~ 2e-21 here, far under rounding, and at t = 0 they are the only way to
 * avoid 0/0. */
#define SERIES_MAX 1e-3

/* sin(t) / t */
static double sinc(double t) {
    double t2 = t * t;
    return 1.0 - t2 / 6.0 * (1.0 - t2 / 20.0);
}

/* t / sin(t) */
static double inv_sinc(double t) {
    double t2 = t * t;
    return 1.0 + t2 / 6.0 + 7.0 * t2 * t2 / 360.0;
}

void axxb__rot_from_rvec(double R[3][3], const double r[3]) {
    double t = axxb__norm3(r), q[4];
    int i;
    /* Through the quaternion (sin(t/2) k, cos(t/2)): it has no 1 - cos t to cancel and,
     * with axxb__rot_from_quat, gives R orthonormal to its own rounding. */
    if (t < SERIES_MAX) {
        /* r itself times sin(t/2)/t, not r / t: t may be 0 or subnormal. */
        double f = 0.5 * sinc(0.5 * t);
        for (i = 0; i < 3; i++) q[i] = f * r[i];
    } else {
        /* r / t first: a huge finite r must not overflow. */
        double h = sin(0.5 * t);
        for (i = 0; i < 3; i++) q[i] = h * (r[i] / t);
    }
    q[3] = cos(0.5 * t);
    axxb__rot_from_quat(R, q);
}

/* v <- vee(R - R^T) / 2 = sin(t) k, *c <- (trace R - 1) / 2 = cos(t); returns t. */
static double log_parts(double v[3], double *c, const double R[3][3]) {
    v[0] = 0.5 * (R[2][1] - R[1][2]);
    v[1] = 0.5 * (R[0][2] - R[2][0]);
    v[2] = 0.5 * (R[1][0] - R[0][1]);
    *c = 0.5 * (R[0][0] + R[1][1] + R[2][2] - 1.0);
    return atan2(axxb__norm3(v), *c);
}

/* k <- v / |v| for v != 0. Scaled by the largest component first: for a subnormal v,
 * |v| itself would be subnormal, with too few bits left to normalise by. */
static void unit3(double k[3], const double v[3]) {
    double m = fabs(v[0]), u[3], n;
    int i;
    if (fabs(v[1]) > m) m = fabs(v[1]);
    if (fabs(v[2]) > m) m = fabs(v[2]);
    for (i = 0; i < 3; i++) u[i] = v[i] / m;
    n = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    for (i = 0; i < 3; i++) k[i] = u[i] / n;
}

/*
 * The unit axis for cos(t) < 0. There sin(t) -> 0 and v / sin(t) is 0/0, but the
 * symmetric part still holds the axis at full size: (R + R^T)/2 - cos(t) I =
 * (1 - cos t) k k^T with 1 - cos t in (1, 2]. Its column with the largest diagonal
 * entry, k_j k (|k_j|^2 >= 1/3), normalised, is +-k to rounding; v, tiny as it is,
 * still carries the sign, and at t = pi exactly either sign is right (then the sign
 * with k_j > 0 is kept).
 */
static void axis_from_symmetric(double k[3], const double R[3][3], double c,
                                const double v[3]) {
    double B[3][3], col[3];
    int i, j, best = 0;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) B[i][j] = 0.5 * (R[i][j] + R[j][i]) - (i == j ? c : 0.0);
    for (i = 1; i < 3; i++)
        if (B[i][i] > B[best][best]) best = i;
    for (i = 0; i < 3; i++) col[i] = B[i][best];
    unit3(k, col);
    if (axxb__dot3(k, v) < 0.0)
        for (i = 0; i < 3; i++) k[i] = -k[i];
}

void axxb__rvec_from_rot(double r[3], const double R[3][3]) {
    double v[3], k[3], c, t, f;
    int i;
    t = log_parts(v, &c, R);
    if (c >= 0.0) {
        /* t <= pi/2: v = sin(t) k is accurate to relative rounding, even for t ~ 0,
         * because the entries it is made from are themselves ~ t. Dividing by |v|
         * rather than sin(t) keeps |r| equal to the angle for R slightly off SO(3). */
        f = (t < SERIES_MAX) ? inv_sinc(t) : t / axxb__norm3(v);
        for (i = 0; i < 3; i++) k[i] = f * v[i];
    } else {
        axis_from_symmetric(k, R, c, v);
        for (i = 0; i < 3; i++) k[i] *= t;
    }
    for (i = 0; i < 3; i++) r[i] = k[i];
}

double axxb__rot_angle(const double R[3][3]) {
    double v[3], c;
    return log_parts(v, &c, R);
}

void axxb__rot_axis_angle(double axis[3], double *angle, const double R[3][3]) {
    double v[3], k[3] = {0.0, 0.0, 0.0}, c, s, t;
    int i;
    t = log_parts(v, &c, R);
    s = axxb__norm3(v);
    /* t == 0 exactly when v == 0 and cos > 0: then there is no axis. For any t > 0 one
     * of the branches below has a nonzero vector to normalise (s > 0, or cos < 0). */
    if (t == 0.0) {
        /* k stays 0 */
    } else if (c >= 0.0 && s > 0.0) {
        unit3(k, v);
    } else {
        axis_from_symmetric(k, R, c, v);
    }
    for (i = 0; i < 3; i++) axis[i] = k[i];
    *angle = t;
}

/* ---- public ---------------------------------------------------------------------- */

axxb_status axxb_tf_from_rvec(axxb_tf *T, const double t[3], const double rvec[3]) {
    axxb_rt r;
    int i;
    AXXB_ASSERT(T != NULL && t != NULL && rvec != NULL);
    if (!axxb__all_finite(t, 3) || !axxb__all_finite(rvec, 3)) return AXXB_ERR_NONFINITE;
    /* squares that overflow to inf are rejected too, as they should be */
    if (!(axxb__dot3(rvec, rvec) <= AXXB_MAX_ROTATION_VECTOR * AXXB_MAX_ROTATION_VECTOR))
        return AXXB_ERR_LONG_ROTATION_VECTOR;
    axxb__rot_from_rvec(r.R, rvec);
    for (i = 0; i < 3; i++) r.t[i] = t[i];
    axxb__rt_to_tf(T, &r);
    return AXXB_OK;
}

void axxb_tf_to_rvec(double t[3], double rvec[3], const axxb_tf *T) {
    axxb_rt r;
    double w[3];
    int i;
    AXXB_ASSERT(t != NULL && rvec != NULL && T != NULL);
    axxb__rt_from_tf(&r, T);
    axxb__rvec_from_rot(w, AXXB__C3(r.R));
    for (i = 0; i < 3; i++) {
        t[i] = r.t[i];
        rvec[i] = w[i];
    }
}

double axxb_tf_rotation_angle(const axxb_tf *T) {
    axxb_rt r;
    AXXB_ASSERT(T != NULL);
    axxb__rt_from_tf(&r, T);
    return axxb__rot_angle(AXXB__C3(r.R));
}
