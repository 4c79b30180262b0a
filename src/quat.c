/*
 * quat.c -- unit quaternions (qx, qy, qz, qw) <-> rigid transforms.
 *
 * Aliasing: outputs are written last, so t and q may point into T.
 */
#include <math.h>
#include <stddef.h>

#include "internal.h"

axxb_status axxb_tf_from_quat(axxb_tf *T, const double t[3], const double q[4],
                              double quaternion_tol) {
    axxb_rt r;
    double n;
    int i;
    AXXB_ASSERT(T != NULL && t != NULL && q != NULL);
    AXXB_ASSERT(quaternion_tol >= 0.0); /* NaN fails too */
    if (!axxb__all_finite(t, 3) || !axxb__all_finite(q, 4)) return AXXB_ERR_NONFINITE;
    n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    /* n > 0 is tested on its own: a tolerance of 1 or more must not let the zero
     * quaternion through to a division by zero. */
    if (!(n > 0.0) || !(fabs(n - 1.0) <= quaternion_tol)) return AXXB_ERR_NOT_UNIT_QUATERNION;
    /* axxb__rot_from_quat divides by |q|^2 itself: that is the normalisation. */
    axxb__rot_from_quat(r.R, q);
    for (i = 0; i < 3; i++) r.t[i] = t[i];
    axxb__rt_to_tf(T, &r);
    return AXXB_OK;
}

/*
 * Shepperd's method, on M = 4 q q^T written in R's entries: its diagonal is 4w^2, 4x^2,
 * 4y^2, 4z^2 (sums of diagonal entries, 1 + trace and 1 + 2 R_ii - trace) and its row
 * i is 4 q_i q (off-diagonal sums and differences). The largest diagonal entry is
 * >= 1 (the four add to 4), so its square root is far from 0 and its row, divided by
 * it, gives the other three components without cancellation. The direct formula
 * w = sqrt(1 + trace) / 2 alone loses everything near a half turn.
 */
static void quat_from_rot(double q[4], const double R[3][3]) {
    /* M's off-diagonal entry (i, j), i < j, is R[a][b] + sign R[b][a], (a, b, sign) the
     * row i + j - 1 + (i > 0) of this table: (i, j) = (0,1) (0,2) (0,3) (1,2) (1,3) (2,3) */
    static const signed char off[6][3] = {{0, 1, 1}, {0, 2, 1},  {2, 1, -1},
                                          {1, 2, 1}, {0, 2, -1}, {1, 0, -1}};
    double d[4], s;
    int i, best = 3;
    d[0] = 1.0 + R[0][0] - R[1][1] - R[2][2];
    d[1] = 1.0 - R[0][0] + R[1][1] - R[2][2];
    d[2] = 1.0 - R[0][0] - R[1][1] + R[2][2];
    d[3] = 1.0 + R[0][0] + R[1][1] + R[2][2];
    for (i = 0; i < 3; i++)
        if (d[i] > d[best]) best = i;
    s = 0.5 * sqrt(d[best]); /* the component picked; the others are (.)/(4 s) */
    for (i = 0; i < 4; i++) {
        int lo = i < best ? i : best, hi = i < best ? best : i;
        const signed char *e;
        if (i == best) {
            q[i] = s;
            continue;
        }
        e = off[lo + hi - 1 + (lo > 0)];
        q[i] = (R[e[0]][e[1]] + e[2] * R[e[1]][e[0]]) / (4.0 * s);
    }
}

/*
 * q and -q are the same rotation; the sign is fixed so that qw >= 0. When qw == 0 (a
 * half turn, where both signs have qw >= 0) the first nonzero of qx, qy, qz is made
 * positive, so equal rotations always give equal quaternions.
 */
static void quat_canonical(double q[4]) {
    double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    double lead = (q[0] != 0.0) ? q[0] : (q[1] != 0.0) ? q[1] : q[2];
    int flip = q[3] < 0.0 || (q[3] == 0.0 && lead < 0.0);
    int i;
    /* Renormalise: R is only orthonormal to the input tolerance. */
    if (flip) n = -n;
    for (i = 0; i < 4; i++) q[i] /= n;
    q[3] = fabs(q[3]); /* -0.0 -> +0.0 */
}

void axxb_tf_to_quat(double t[3], double q[4], const axxb_tf *T) {
    axxb_rt r;
    double u[4];
    int i;
    AXXB_ASSERT(t != NULL && q != NULL && T != NULL);
    axxb__rt_from_tf(&r, T);
    quat_from_rot(u, AXXB__C3(r.R));
    quat_canonical(u);
    for (i = 0; i < 3; i++) t[i] = r.t[i];
    for (i = 0; i < 4; i++) q[i] = u[i];
}
