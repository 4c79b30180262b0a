/*
 * se3.c -- 3x3 and rigid-motion arithmetic, the nearest rotation, and the public
 * rigid-transform functions.
 *
 * Aliasing: every function computes into locals and writes its outputs last, so any
 * output may alias any input (axxb__mat3_mul(C, C, C), axxb_tf_mul(&A, &A, &A)).
 */
#include <float.h>
#include <math.h>
#include <stddef.h>

#include "internal.h"

/* ---- 3x3 ------------------------------------------------------------------------- */

static void mat3_copy(double D[3][3], const double S[3][3]) {
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) D[i][j] = S[i][j];
}

/* C <- A B, or A^T B (tn); C may alias A or B. One body for both: on a Cortex-M4F
 * every product is a call, and two copies of the loop cost 100 bytes of its 32 KiB. */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static void mat3_mul_op(double C[3][3], const double A[3][3], const double B[3][3], int tn) {
    double P[3][3];
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            double a0 = tn ? A[0][i] : A[i][0], a1 = tn ? A[1][i] : A[i][1];
            double a2 = tn ? A[2][i] : A[i][2];
            P[i][j] = a0 * B[0][j] + a1 * B[1][j] + a2 * B[2][j];
        }
    mat3_copy(C, AXXB__C3(P));
}

void axxb__mat3_mul(double C[3][3], const double A[3][3], const double B[3][3]) {
    mat3_mul_op(C, A, B, 0);
}

void axxb__mat3_mul_tn(double C[3][3], const double A[3][3], const double B[3][3]) {
    mat3_mul_op(C, A, B, 1);
}

void axxb__mat3_vec(double y[3], const double A[3][3], const double x[3]) {
    double v[3];
    int i;
    for (i = 0; i < 3; i++) v[i] = A[i][0] * x[0] + A[i][1] * x[1] + A[i][2] * x[2];
    for (i = 0; i < 3; i++) y[i] = v[i];
}

void axxb__cross3(double c[3], const double a[3], const double b[3]) {
    double r[3];
    r[0] = a[1] * b[2] - a[2] * b[1];
    r[1] = a[2] * b[0] - a[0] * b[2];
    r[2] = a[0] * b[1] - a[1] * b[0];
    c[0] = r[0], c[1] = r[1], c[2] = r[2];
}

/* The cofactor expansion along the first row, bit for bit: its middle term, negated,
 * is the cross product's. */
double axxb__mat3_det(const double A[3][3]) {
    double c[3];
    axxb__cross3(c, A[1], A[2]);
    return axxb__dot3(A[0], c);
}

/* max(m, d), except that a NaN d sticks: an error measure must not hide a NaN. */
static double max_nan(double m, double d) {
    return (isnan(d) || d > m) ? d : m;
}

double axxb__orthonormality_error(const double R[3][3]) {
    double G[3][3], e = 0.0;
    int i, j;
    axxb__mat3_mul_tn(G, R, R);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) e = max_nan(e, fabs(G[i][j] - (i == j ? 1.0 : 0.0)));
    return e;
}

double axxb__dot3(const double a[3], const double b[3]) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

double axxb__norm3(const double a[3]) {
    double s = a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
    /* The plain sum of squares overflows above ~1e154 and loses its bits to underflow
     * below ~1e-154 (tiny rotation vectors do reach there); rescale only then, so the
     * common case stays three products and a square root. */
    if (s >= DBL_MIN && s <= DBL_MAX) return sqrt(s);
    /* NaN in, NaN out (hypot(inf, NaN) is inf: a norm must not hide a NaN); an
     * infinity, a zero, and the rest by hypot, which scales as it must */
    if (isnan(s)) return s;
    return hypot(hypot(a[0], a[1]), a[2]);
}

/* ---- nearest rotation -------------------------------------------------------------- */

/* Cyclic Jacobi converges quadratically: a 4x4 takes three to six sweeps. The cap
 * bounds the work whatever the input, so the cost has a fixed worst case. */
#define JACOBI_MAX_SWEEPS 16

/* Two top eigenvalues of the Horn matrix closer than this, relative to |M|_F: see
 * axxb__so3_project. */
#define PROJECT_GAP_TOL 1e-8

/* (x_k, y_k) <- (c x_k - s y_k, s x_k + c y_k) for the 4 entries k, stride apart: a
 * row pair or a column pair of a 4x4. One body for the three pairs a Jacobi rotation
 * turns (the Cortex-M4F's 32 KiB has no room for three inlined copies). */
static void plane_rotate(double *x, double *y, int stride, double c, double s) {
    int k;
    for (k = 0; k < 4; k++, x += stride, y += stride) {
        double xk = *x, yk = *y;
        *x = c * xk - s * yk;
        *y = s * xk + c * yk;
    }
}

/* One Jacobi rotation in the (p, q) plane: zeroes A[p][q], accumulates into V. */
static void jacobi_rotate(double A[4][4], double V[4][4], int p, int q) {
    double theta, t, c, s;
    if (A[p][q] == 0.0) return;
    theta = (A[q][q] - A[p][p]) / (2.0 * A[p][q]);
    /* The smaller root of t^2 + 2 theta t - 1 = 0 keeps the rotation below 45 degrees,
     * which is what makes the cyclic method converge; for a huge theta, theta^2 would
     * overflow and t = 1 / (2 theta) is already exact. */
    if (fabs(theta) > 1e150)
        t = 1.0 / (2.0 * theta);
    else
        t = (theta >= 0.0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1.0));
    c = 1.0 / sqrt(t * t + 1.0);
    s = t * c;
    plane_rotate(&A[0][p], &A[0][q], 4, c, s); /* columns p and q */
    plane_rotate(A[p], A[q], 1, c, s);         /* rows p and q */
    /* Zero in exact arithmetic; storing the rounding residue would only slow the
     * convergence. */
    A[p][q] = A[q][p] = 0.0;
    plane_rotate(&V[0][p], &V[0][q], 4, c, s);
}

/* A <- diag(eigenvalues), V <- eigenvectors (columns), for A symmetric 4x4. */
static void jacobi4(double A[4][4], double V[4][4]) {
    int sweep, p, q;
    for (p = 0; p < 4; p++)
        for (q = 0; q < 4; q++) V[p][q] = (p == q) ? 1.0 : 0.0;
    for (sweep = 0; sweep < JACOBI_MAX_SWEEPS; sweep++) {
        double off = 0.0, all = 0.0;
        for (p = 0; p < 4; p++)
            for (q = 0; q < 4; q++) {
                all += A[p][q] * A[p][q];
                if (p != q) off += A[p][q] * A[p][q];
            }
        /* Off-diagonal mass at the rounding level of A moves the eigenvectors by no
         * more than rounding already does; one more sweep would change nothing. */
        if (!(off > (DBL_EPSILON * DBL_EPSILON / 16.0) * all)) break;
        for (p = 0; p < 3; p++)
            for (q = p + 1; q < 4; q++) jacobi_rotate(A, V, p, q);
    }
}

/* R <- the rotation of the quaternion q = (x, y, z, w) of any nonzero length. The
 * homogeneous form over |q|^2 is orthogonal in exact arithmetic whatever |q| is, so R
 * is orthonormal to its own rounding instead of inheriting |q|^2 - 1 on top (on 2e5
 * random rotations: max |R^T R - I| 6.7e-16, against 2e-15 for 1 - 2(y^2 + z^2)). */
void axxb__rot_from_quat(double R[3][3], const double q[4]) {
    double x = q[0], y = q[1], z = q[2], w = q[3];
    double xx = x * x, yy = y * y, zz = z * z, ww = w * w;
    double n = (ww + xx) + (yy + zz);
    double xy = 2.0 * x * y, xz = 2.0 * x * z, yz = 2.0 * y * z;
    double wx = 2.0 * w * x, wy = 2.0 * w * y, wz = 2.0 * w * z;
    R[0][0] = ((ww + xx) - (yy + zz)) / n;
    R[1][1] = ((ww + yy) - (xx + zz)) / n;
    R[2][2] = ((ww + zz) - (xx + yy)) / n;
    R[0][1] = (xy - wz) / n;
    R[1][0] = (xy + wz) / n;
    R[0][2] = (xz + wy) / n;
    R[2][0] = (xz - wy) / n;
    R[1][2] = (yz - wx) / n;
    R[2][1] = (yz + wx) / n;
}

/* For R = R(q), q = (x, y, z, w) unit, trace(R^T M) = q^T K q with this symmetric K
 * (Horn 1987; Bar-Itzhack 2000): maximising trace(R^T M) over rotations, which is
 * minimising |R - M|_F, becomes the top eigenvector of K. */
static void horn_matrix(double K[4][4], const double M[3][3]) {
    double tr = M[0][0] + M[1][1] + M[2][2];
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) K[i][j] = M[i][j] + M[j][i] - (i == j ? tr : 0.0);
    K[0][3] = K[3][0] = M[2][1] - M[1][2];
    K[1][3] = K[3][1] = M[0][2] - M[2][0];
    K[2][3] = K[3][2] = M[1][0] - M[0][1];
    K[3][3] = tr;
}

/* The largest |M_ij|, or -1 when an entry is not finite. */
static double max_abs_finite(const double M[3][3]) {
    double m = 0.0;
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            if (!isfinite(M[i][j])) return -1.0;
            if (fabs(M[i][j]) > m) m = fabs(M[i][j]);
        }
    return m;
}

/*
 * Without LAPACK: this module must build for microcontrollers.
 *
 * With singular values s1 >= s2 >= s3 of M and s3' = sign(det M) s3, the eigenvalues
 * of the Horn matrix K are s1+s2+s3', s1-s2-s3', -s1+s2-s3', -s1-s2+s3': the gap
 * between the top two is 2 (s2 + s3'), and it is zero exactly when the nearest
 * rotation is not unique (rank(M) <= 1, or det M < 0 with s2 = s3). The top
 * eigenvector moves by about |dK| / gap under a perturbation dK, so with a gap below
 * PROJECT_GAP_TOL |M|_F, errors at the rounding level of M already turn R by ~1e-8 rad
 * and any error in M that is not pure rounding decides R outright: return -1 then.
 * A rank-2 M keeps a positive gap and has a unique answer.
 */
int axxb__so3_project(double R[3][3], const double M[3][3]) {
    double S[3][3], K[4][4], V[4][4], q[4], P[3][3], m, fro = 0.0;
    int i, j, top = 0, second;

    m = max_abs_finite(M);
    if (!(m > 0.0)) return -1;
    /* R does not depend on a positive scale of M; scaling by the largest entry keeps
     * K and its squares far from overflow and underflow whatever |M| is. */
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            S[i][j] = M[i][j] / m;
            fro += S[i][j] * S[i][j];
        }
    horn_matrix(K, AXXB__C3(S));
    jacobi4(K, V);
    for (i = 1; i < 4; i++)
        if (K[i][i] > K[top][top]) top = i;
    second = (top == 0) ? 1 : 0;
    for (i = 0; i < 4; i++)
        if (i != top && K[i][i] > K[second][second]) second = i;
    if (!(K[top][top] - K[second][second] > PROJECT_GAP_TOL * sqrt(fro))) return -1;

    for (i = 0; i < 4; i++) q[i] = V[i][top];
    axxb__rot_from_quat(P, q);
    mat3_copy(R, AXXB__C3(P));
    return 0;
}

/*
 * Bjorck's iteration R <- R (3I - R^T R) / 2 converges quadratically to the orthogonal
 * polar factor of R, which is the nearest rotation when det R > 0. Every sample pushed
 * runs through here, so a full eigen-solve (axxb__so3_project) would be too slow; two
 * steps (two 3x3 products each) are enough for inputs at the default tolerance.
 *
 * With eta the largest |s_i^2 - 1| over the singular values s_i of R, one step maps
 * eta to 3/4 eta^2 + 1/4 eta^3. eta <= 3 e for e = max |(R^T R - I)_ij| (a 3x3 bound),
 * so e <= 1e-6 reaches rounding in two steps, e = 1e-3 needs three. The first step's
 * R^T R gives e for free, so inputs far enough off (axxb_config allows
 * orthonormal_tol up to 0.1) get the extra steps they need instead of coming out
 * half-polished. The iteration converges for eta < 2; the step cap bounds the work.
 */
#define POLISH_MAX_STEPS 8

static void bjorck_step(double R[3][3], const double G[3][3]) {
    double H[3][3];
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) H[i][j] = (i == j ? 1.5 : 0.0) - 0.5 * G[i][j];
    axxb__mat3_mul(R, AXXB__C3(R), AXXB__C3(H));
}

/* A rotation already orthonormal to a few ulps (one made from a quaternion, say) has
 * nothing left for a step to fix but rounding: skipping it keeps the hot path of
 * axxb_push short for the common input. */
#define POLISH_NOTHING_TO_DO (4.0 * DBL_EPSILON)

static int polish_steps(double e) {
    double eta = 3.0 * e;
    int steps = 0;
    if (e <= POLISH_NOTHING_TO_DO) return 0;
    while (steps < POLISH_MAX_STEPS && (steps < 2 || eta > DBL_EPSILON)) {
        eta = 0.75 * eta * eta + 0.25 * eta * eta * eta;
        steps++;
    }
    return steps;
}

/* The first step forms R^T R again after the error did: one product more a polish,
 * and 108 bytes less on the Cortex-M4F than the error's loop written out here. */
void axxb__so3_polish(double R[3][3]) {
    double G[3][3];
    int k, steps = polish_steps(axxb__orthonormality_error(AXXB__C3(R)));
    for (k = 0; k < steps; k++) {
        axxb__mat3_mul_tn(G, AXXB__C3(R), AXXB__C3(R));
        bjorck_step(R, AXXB__C3(G));
    }
}

/* ---- rigid motions (R, t) -------------------------------------------------------- */

void axxb__rt_from_tf(axxb_rt *out, const axxb_tf *T) {
    axxb_rt r;
    int i, j;
    for (i = 0; i < 3; i++) {
        for (j = 0; j < 3; j++) r.R[i][j] = T->m[i][j];
        r.t[i] = T->m[i][3];
    }
    *out = r;
}

void axxb__rt_to_tf(axxb_tf *T, const axxb_rt *in) {
    axxb_tf M;
    int i, j;
    for (i = 0; i < 3; i++) {
        for (j = 0; j < 3; j++) M.m[i][j] = in->R[i][j];
        M.m[i][3] = in->t[i];
        M.m[3][i] = 0.0;
    }
    M.m[3][3] = 1.0;
    *T = M;
}

void axxb__rt_mul(axxb_rt *out, const axxb_rt *a, const axxb_rt *b) {
    axxb_rt r;
    int i;
    axxb__mat3_mul(r.R, a->R, b->R);
    axxb__mat3_vec(r.t, a->R, b->t);
    for (i = 0; i < 3; i++) r.t[i] += a->t[i];
    *out = r;
}

void axxb__rt_inv(axxb_rt *out, const axxb_rt *a) {
    axxb_rt r;
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) r.R[i][j] = a->R[j][i];
    axxb__mat3_vec(r.t, AXXB__C3(r.R), a->t);
    for (i = 0; i < 3; i++) r.t[i] = -r.t[i];
    *out = r;
}

void axxb__rt_between(axxb_rt *out, const axxb_rt *a, const axxb_rt *b) {
    axxb_rt r;
    double d[3];
    int i;
    /* Ra^T (tb - ta) directly, not inv(a) * b: one rounding fewer in t. */
    for (i = 0; i < 3; i++) d[i] = b->t[i] - a->t[i];
    axxb__mat3_mul_tn(r.R, a->R, b->R);
    for (i = 0; i < 3; i++) r.t[i] = a->R[0][i] * d[0] + a->R[1][i] * d[1] + a->R[2][i] * d[2];
    *out = r;
}

/* ---- public rigid transforms ----------------------------------------------------- */

void axxb_tf_identity(axxb_tf *T) {
    axxb_rt r = {{{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}}, {0.0, 0.0, 0.0}};
    AXXB_ASSERT(T != NULL);
    axxb__rt_to_tf(T, &r);
}

void axxb_tf_mul(axxb_tf *T_a_c, const axxb_tf *T_a_b, const axxb_tf *T_b_c) {
    axxb_rt ab, bc, ac;
    AXXB_ASSERT(T_a_c != NULL && T_a_b != NULL && T_b_c != NULL);
    axxb__rt_from_tf(&ab, T_a_b);
    axxb__rt_from_tf(&bc, T_b_c);
    axxb__rt_mul(&ac, &ab, &bc);
    axxb__rt_to_tf(T_a_c, &ac);
}

void axxb_tf_inv(axxb_tf *T_b_a, const axxb_tf *T_a_b) {
    axxb_rt ab, ba;
    AXXB_ASSERT(T_b_a != NULL && T_a_b != NULL);
    axxb__rt_from_tf(&ab, T_a_b);
    axxb__rt_inv(&ba, &ab);
    axxb__rt_to_tf(T_b_a, &ba);
}

void axxb_tf_apply(double p_a[3], const axxb_tf *T_a_b, const double p_b[3]) {
    double p[3];
    int i;
    AXXB_ASSERT(p_a != NULL && T_a_b != NULL && p_b != NULL);
    for (i = 0; i < 3; i++)
        p[i] = T_a_b->m[i][0] * p_b[0] + T_a_b->m[i][1] * p_b[1] + T_a_b->m[i][2] * p_b[2] +
               T_a_b->m[i][3];
    for (i = 0; i < 3; i++) p_a[i] = p[i];
}

int axxb__all_finite(const double *a, int n) {
    int i;
    for (i = 0; i < n; i++)
        if (!isfinite(a[i])) return 0;
    return 1;
}

int axxb__max_exponent(const double *a, int n) {
    double amax = 0.0;
    int i, e = 0;
    for (i = 0; i < n; i++)
        if (fabs(a[i]) > amax) amax = fabs(a[i]);
    if (amax > 0.0) (void)frexp(amax, &e);
    return e;
}

void axxb__scale_pow2(double *a, int n, int e) {
    int i;
    for (i = 0; i < n; i++) a[i] = ldexp(a[i], e);
}

/* The threshold of AXXB_ERR_ZERO_ROTATION, as documented in axxb.h. */
#define ZERO_ROTATION_FRO 1e-3

axxb_status axxb_tf_check(const axxb_tf *T, double orthonormal_tol) {
    axxb_rt r;
    double fro2 = 0.0;
    int i, j;
    AXXB_ASSERT(T != NULL);
    AXXB_ASSERT(orthonormal_tol >= 0.0 && orthonormal_tol <= 0.1);
    if (!axxb__all_finite(&T->m[0][0], 16)) return AXXB_ERR_NONFINITE;
    for (i = 0; i < 3; i++)
        if (!(fabs(T->m[i][3]) <= AXXB_MAX_COORDINATE)) return AXXB_ERR_TOO_LARGE;
    if (!(T->m[3][0] == 0.0 && T->m[3][1] == 0.0 && T->m[3][2] == 0.0 && T->m[3][3] == 1.0))
        return AXXB_ERR_NOT_RIGID;
    axxb__rt_from_tf(&r, T);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) fro2 += r.R[i][j] * r.R[i][j];
    if (fro2 < ZERO_ROTATION_FRO * ZERO_ROTATION_FRO) return AXXB_ERR_ZERO_ROTATION;
    /* Written as !(e <= tol) so that an overflowed (NaN) error is rejected too. */
    if (!(axxb__orthonormality_error(AXXB__C3(r.R)) <= orthonormal_tol))
        return AXXB_ERR_NOT_ORTHONORMAL;
    if (!(axxb__mat3_det(AXXB__C3(r.R)) > 0.0)) return AXXB_ERR_REFLECTION;
    return AXXB_OK;
}

void axxb_tf_distance(double *rot_rad, double *trans, const axxb_tf *Ta, const axxb_tf *Tb) {
    axxb_rt a, b, e;
    double d[3], rot;
    int i;
    AXXB_ASSERT(rot_rad != NULL && trans != NULL && Ta != NULL && Tb != NULL);
    axxb__rt_from_tf(&a, Ta);
    axxb__rt_from_tf(&b, Tb);
    axxb__mat3_mul_tn(e.R, AXXB__C3(a.R), AXXB__C3(b.R));
    for (i = 0; i < 3; i++) d[i] = a.t[i] - b.t[i];
    rot = axxb__rot_angle(AXXB__C3(e.R));
    /* Both results are computed before either is stored: an output may alias an entry
     * of Ta or Tb. */
    *trans = axxb__norm3(d);
    *rot_rad = rot;
}
