/* check_se3.c -- 3x3 and rigid arithmetic, the nearest rotation, the public tf
 * functions. */
#include <float.h>
#include <math.h>
#include <signal.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"
#include "testutil.h"

static uint64_t g_seed;
static tu_rng g_rng;

/* Every test starts from the suite's seed, so each one replays on its own. */
static void setup(void) { tu_rng_init(&g_rng, g_seed); }



static void random_mat3(double M[3][3], double lo, double hi) {
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) M[i][j] = tu_uniform(&g_rng, lo, hi);
}

static void random_rot(double R[3][3], double min_angle, double max_angle) {
    axxb_tf T;
    int i, j;
    tu_random_tf(&g_rng, &T, min_angle, max_angle, 1.0);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) R[i][j] = T.m[i][j];
}

static void random_rt(axxb_rt *r) {
    axxb_tf T;
    tu_random_tf(&g_rng, &T, 0.0, AXXB_PI, 2.0);
    axxb__rt_from_tf(r, &T);
}

static double max_diff_rt(const axxb_rt *a, const axxb_rt *b) {
    double m = tu_mat3_maxdiff(a->R, b->R);
    int i;
    for (i = 0; i < 3; i++)
        if (fabs(a->t[i] - b->t[i]) > m) m = fabs(a->t[i] - b->t[i]);
    return m;
}

static void naive_mul(double C[3][3], const double A[3][3], const double B[3][3], int tn) {
    int i, j, k;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            C[i][j] = 0.0;
            for (k = 0; k < 3; k++) C[i][j] += (tn ? A[k][i] : A[i][k]) * B[k][j];
        }
}

/* ---- 3x3 ------------------------------------------------------------------------- */

START_TEST(test_mat3_mul_alias) {
    double A[3][3], B[3][3], C[3][3], ref[3][3], X[3][3];
    int tn;
    random_mat3(A, -2.0, 2.0);
    random_mat3(B, -2.0, 2.0);
    for (tn = 0; tn < 2; tn++) {
        void (*mul)(double[3][3], const double[3][3], const double[3][3]) =
            tn ? axxb__mat3_mul_tn : axxb__mat3_mul;
        naive_mul(ref, AXXB__C3(A), AXXB__C3(B), tn);
        mul(C, AXXB__C3(A), AXXB__C3(B));
        ck_assert_double_eq_tol(tu_mat3_maxdiff(AXXB__C3(C), AXXB__C3(ref)), 0.0, 1e-15);
        /* C = A */
        memcpy(X, A, sizeof X);
        mul(X, AXXB__C3(X), AXXB__C3(B));
        ck_assert_double_eq_tol(tu_mat3_maxdiff(AXXB__C3(X), AXXB__C3(ref)), 0.0, 1e-15);
        /* C = B */
        memcpy(X, B, sizeof X);
        mul(X, AXXB__C3(A), AXXB__C3(X));
        ck_assert_double_eq_tol(tu_mat3_maxdiff(AXXB__C3(X), AXXB__C3(ref)), 0.0, 1e-15);
        /* C = A = B */
        naive_mul(ref, AXXB__C3(A), AXXB__C3(A), tn);
        memcpy(X, A, sizeof X);
        mul(X, AXXB__C3(X), AXXB__C3(X));
        ck_assert_double_eq_tol(tu_mat3_maxdiff(AXXB__C3(X), AXXB__C3(ref)), 0.0, 1e-15);
    }
}
END_TEST

START_TEST(test_mat3_vec_alias) {
    double A[3][3] = {{1, 2, 3}, {4, 5, 6}, {7, 8, 10}}, x[3] = {1, -1, 2}, y[3];
    axxb__mat3_vec(y, AXXB__C3(A), x);
    ck_assert_double_eq(y[0], 5.0);
    ck_assert_double_eq(y[1], 11.0);
    ck_assert_double_eq(y[2], 19.0);
    axxb__mat3_vec(x, AXXB__C3(A), x);
    ck_assert_double_eq(x[0], 5.0);
    ck_assert_double_eq(x[1], 11.0);
    ck_assert_double_eq(x[2], 19.0);
    /* x is a row of A itself */
    axxb__mat3_vec(A[0], AXXB__C3(A), A[1]);
    ck_assert_double_eq(A[0][0], 32.0);
    ck_assert_double_eq(A[0][1], 77.0);
    ck_assert_double_eq(A[0][2], 128.0);
}
END_TEST

START_TEST(test_det) {
    double A[3][3] = {{1, 2, 3}, {4, 5, 6}, {7, 8, 10}};
    double F[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, -1}};
    double R[3][3];
    int k;
    ck_assert_double_eq(axxb__mat3_det(AXXB__C3(A)), -3.0);
    ck_assert_double_eq(axxb__mat3_det(AXXB__C3(F)), -1.0);
    for (k = 0; k < 100; k++) {
        random_rot(R, 0.0, AXXB_PI);
        ck_assert_double_eq_tol(axxb__mat3_det(AXXB__C3(R)), 1.0, 1e-15);
    }
}
END_TEST

START_TEST(test_orthonormality_error) {
    double R[3][3], I[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    ck_assert_double_eq(axxb__orthonormality_error(AXXB__C3(I)), 0.0);
    random_rot(R, 0.0, AXXB_PI);
    ck_assert_double_le(axxb__orthonormality_error(AXXB__C3(R)), 1e-15);
    /* I + e E00: (R^T R - I)_00 = 2e + e^2 */
    I[0][0] = 1.0 + 1e-4;
    ck_assert_double_eq_tol(axxb__orthonormality_error(AXXB__C3(I)), 2e-4 + 1e-8, 1e-15);
    I[0][0] = 1.0;
    I[2][1] = NAN;
    ck_assert(isnan(axxb__orthonormality_error(AXXB__C3(I))));
}
END_TEST

START_TEST(test_norm3) {
    double a[3] = {3, 4, 12}, big[3] = {3e300, 4e300, 12e300}, tiny[3] = {3e-300, 4e-300, 0};
    double sub[3] = {3e-320, 4e-320, 0}, z[3] = {0, 0, 0}, inf[3] = {1, INFINITY, 0};
    double nan3[3] = {1, NAN, 0}, inf_nan[3] = {INFINITY, NAN, 0};
    ck_assert_double_eq(axxb__norm3(a), 13.0);
    ck_assert_double_eq_tol(axxb__norm3(big) / 13e300, 1.0, 1e-15);
    ck_assert_double_eq_tol(axxb__norm3(tiny) / 5e-300, 1.0, 1e-15);
    ck_assert_double_eq_tol(axxb__norm3(sub) / 5e-320, 1.0, 1e-3); /* subnormal inputs */
    ck_assert_double_eq(axxb__norm3(z), 0.0);
    ck_assert(isinf(axxb__norm3(inf)));
    ck_assert(isnan(axxb__norm3(nan3)));
    ck_assert(isnan(axxb__norm3(inf_nan))); /* hypot alone would say inf */
}
END_TEST

/* ---- nearest rotation -------------------------------------------------------------- */

static double trace_tn(const double A[3][3], const double B[3][3]) {
    int i, j;
    double s = 0.0;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) s += A[i][j] * B[i][j];
    return s;
}

START_TEST(test_project_rotation) {
    double R[3][3], P[3][3];
    int k;
    for (k = 0; k < 2000; k++) {
        /* all angles, including the half turns where Horn's w is ~0 */
        random_rot(R, k < 100 ? AXXB_PI - 1e-9 : 0.0, AXXB_PI);
        ck_assert_int_eq(axxb__so3_project(P, AXXB__C3(R)), 0);
        ck_assert_double_le(tu_mat3_maxdiff(AXXB__C3(P), AXXB__C3(R)), 1e-14);
        /* R = M */
        memcpy(P, R, sizeof P);
        ck_assert_int_eq(axxb__so3_project(P, AXXB__C3(P)), 0);
        ck_assert_double_le(tu_mat3_maxdiff(AXXB__C3(P), AXXB__C3(R)), 1e-14);
    }
}
END_TEST

START_TEST(test_project_identity_exact_cases) {
    double I[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, P[3][3];
    double H[3][3] = {{1, 0, 0}, {0, -1, 0}, {0, 0, -1}};
    ck_assert_int_eq(axxb__so3_project(P, AXXB__C3(I)), 0);
    ck_assert_double_le(tu_mat3_maxdiff(AXXB__C3(P), AXXB__C3(I)), 1e-15);
    ck_assert_int_eq(axxb__so3_project(P, AXXB__C3(H)), 0);
    ck_assert_double_le(tu_mat3_maxdiff(AXXB__C3(P), AXXB__C3(H)), 1e-15);
}
END_TEST

START_TEST(test_project_stretched_and_scaled) {
    static const double scales[] = {1e-200, 1e-3, 0.5, 7.0, 1e200};
    double R[3][3], M[3][3], P[3][3];
    int k, i, j;
    for (k = 0; k < 500; k++) {
        double s[3];
        random_rot(R, 0.0, AXXB_PI);
        for (j = 0; j < 3; j++) s[j] = tu_uniform(&g_rng, 0.05, 20.0);
        /* R diag(s), s > 0: the polar factor is R */
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) M[i][j] = R[i][j] * s[j];
        ck_assert_int_eq(axxb__so3_project(P, AXXB__C3(M)), 0);
        ck_assert_double_le(tu_mat3_maxdiff(AXXB__C3(P), AXXB__C3(R)), 1e-13);
        /* c R, c > 0 */
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) M[i][j] = R[i][j] * scales[k % 5];
        ck_assert_int_eq(axxb__so3_project(P, AXXB__C3(M)), 0);
        ck_assert_double_le(tu_mat3_maxdiff(AXXB__C3(P), AXXB__C3(R)), 1e-14);
    }
}
END_TEST

/* The orthogonal polar factor by Newton's iteration X <- (X + X^-T) / 2: an independent
 * reference for the nearest rotation of any M with det M > 0. */
static void polar_newton(double X[3][3], const double M[3][3]) {
    int it, i, j;
    memcpy(X, M, sizeof(double[3][3]));
    for (it = 0; it < 60; it++) {
        double C[3][3], d = axxb__mat3_det(AXXB__C3(X));
        /* X^-T = cofactor(X) / det X */
        C[0][0] = X[1][1] * X[2][2] - X[1][2] * X[2][1];
        C[0][1] = X[1][2] * X[2][0] - X[1][0] * X[2][2];
        C[0][2] = X[1][0] * X[2][1] - X[1][1] * X[2][0];
        C[1][0] = X[0][2] * X[2][1] - X[0][1] * X[2][2];
        C[1][1] = X[0][0] * X[2][2] - X[0][2] * X[2][0];
        C[1][2] = X[0][1] * X[2][0] - X[0][0] * X[2][1];
        C[2][0] = X[0][1] * X[1][2] - X[0][2] * X[1][1];
        C[2][1] = X[0][2] * X[1][0] - X[0][0] * X[1][2];
        C[2][2] = X[0][0] * X[1][1] - X[0][1] * X[1][0];
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) X[i][j] = 0.5 * (X[i][j] + C[i][j] / d);
    }
}

START_TEST(test_project_vs_polar) {
    double R[3][3], M[3][3], P[3][3], X[3][3];
    int k, n = 0, i, j;
    for (k = 0; k < 1000; k++) {
        double noise = (k % 3 == 0) ? 1e-6 : (k % 3 == 1) ? 0.1 : 0.5;
        random_rot(R, 0.0, AXXB_PI);
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) M[i][j] = R[i][j] + noise * tu_gauss(&g_rng);
        if (!(axxb__mat3_det(AXXB__C3(M)) > 0.05)) continue;
        n++;
        polar_newton(X, AXXB__C3(M));
        ck_assert_int_eq(axxb__so3_project(P, AXXB__C3(M)), 0);
        ck_assert_double_le(tu_mat3_maxdiff(AXXB__C3(P), AXXB__C3(X)), 1e-12);
    }
    ck_assert_int_gt(n, 600);
}
END_TEST

/* SVD definition on any M, det of either sign: R is a rotation, R^T M is symmetric
 * (stationarity) and no nearby rotation Q does better: trace(R^T M) >= trace(Q^T M). */
START_TEST(test_project_optimal) {
    double M[3][3], P[3][3], Q[3][3], D[3][3], S[3][3], w[3];
    int k, p, i, j, neg = 0;
    for (k = 0; k < 1000; k++) {
        random_mat3(M, -1.0, 1.0);
        if (axxb__mat3_det(AXXB__C3(M)) < 0.0) neg++;
        ck_assert_int_eq(axxb__so3_project(P, AXXB__C3(M)), 0);
        ck_assert_double_le(axxb__orthonormality_error(AXXB__C3(P)), 2e-15);
        ck_assert_double_eq_tol(axxb__mat3_det(AXXB__C3(P)), 1.0, 2e-15);
        axxb__mat3_mul_tn(S, AXXB__C3(P), AXXB__C3(M));
        for (i = 0; i < 3; i++)
            for (j = 0; j < i; j++) ck_assert_double_eq_tol(S[i][j], S[j][i], 1e-12);
        for (p = 0; p < 10; p++) {
            double eps = (p < 5) ? 1e-4 : 1e-1;
            tu_unit3(&g_rng, w);
            for (i = 0; i < 3; i++) w[i] *= eps;
            axxb__rot_from_rvec(D, w);
            axxb__mat3_mul(Q, AXXB__C3(P), AXXB__C3(D));
            ck_assert_double_ge(trace_tn(AXXB__C3(P), AXXB__C3(M)) + 1e-14,
                                trace_tn(AXXB__C3(Q), AXXB__C3(M)));
        }
    }
    ck_assert_int_gt(neg, 200); /* the det fix was exercised */
}
END_TEST

START_TEST(test_project_singular) {
    double Z[3][3] = {{0}}, R[3][3], keep[3][3], M[3][3];
    double F[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, -1}};
    double rank2[3][3] = {{1, 0, 0}, {0, 2, 0}, {0, 0, 0}};
    double u[3], v[3];
    int i, j;
    random_rot(keep, 0.0, AXXB_PI);
    memcpy(R, keep, sizeof R);
    ck_assert_int_eq(axxb__so3_project(R, AXXB__C3(Z)), -1);
    ck_assert(memcmp(R, keep, sizeof R) == 0);
    /* rank one: u v^T */
    tu_unit3(&g_rng, u);
    tu_unit3(&g_rng, v);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) M[i][j] = 3.0 * u[i] * v[j];
    ck_assert_int_eq(axxb__so3_project(R, AXXB__C3(M)), -1);
    ck_assert(memcmp(R, keep, sizeof R) == 0);
    /* a reflection with s2 = s3: every half turn about an axis in the xy plane ties */
    ck_assert_int_eq(axxb__so3_project(R, AXXB__C3(F)), -1);
    ck_assert(memcmp(R, keep, sizeof R) == 0);
    /* not numbers */
    M[1][1] = NAN;
    ck_assert_int_eq(axxb__so3_project(R, AXXB__C3(M)), -1);
    M[1][1] = INFINITY;
    ck_assert_int_eq(axxb__so3_project(R, AXXB__C3(M)), -1);
    ck_assert(memcmp(R, keep, sizeof R) == 0);
    /* rank two still has a unique nearest rotation: the identity here */
    ck_assert_int_eq(axxb__so3_project(R, AXXB__C3(rank2)), 0);
    ck_assert_double_eq_tol(R[0][0], 1.0, 1e-15);
    ck_assert_double_eq_tol(R[1][1], 1.0, 1e-15);
    ck_assert_double_eq_tol(R[2][2], 1.0, 1e-15);
}
END_TEST

/* ---- polish ---------------------------------------------------------------------- */

static void polish_case(double noise, double orth_tol, double dist_tol) {
    double R[3][3], M[3][3], P[3][3];
    int k, i, j;
    for (k = 0; k < 300; k++) {
        random_rot(R, 0.0, AXXB_PI);
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) M[i][j] = R[i][j] + noise * tu_uniform(&g_rng, -1.0, 1.0);
        ck_assert_int_eq(axxb__so3_project(P, AXXB__C3(M)), 0);
        axxb__so3_polish(M);
        ck_assert_double_le(axxb__orthonormality_error(AXXB__C3(M)), orth_tol);
        ck_assert_double_le(tu_mat3_maxdiff(AXXB__C3(M), AXXB__C3(P)), dist_tol);
    }
}

START_TEST(test_polish) {
    double R[3][3], S[3][3];
    polish_case(0.0, 1e-15, 1e-14);
    polish_case(1e-9, 1e-15, 1e-14);
    polish_case(1e-6, 1e-15, 1e-14);
    polish_case(1e-3, 1e-15, 1e-14);
    polish_case(3e-2, 1e-15, 1e-14); /* orthonormal_tol may be 0.1 */
    /* an exact rotation stays (to rounding) where it is */
    random_rot(R, 0.0, AXXB_PI);
    memcpy(S, R, sizeof S);
    axxb__so3_polish(S);
    ck_assert_double_le(tu_mat3_maxdiff(AXXB__C3(S), AXXB__C3(R)), 1e-15);
}
END_TEST

/* ---- rigid motions --------------------------------------------------------------- */

START_TEST(test_rt_tf_conversions) {
    axxb_tf T, U;
    axxb_rt r;
    tu_random_tf(&g_rng, &T, 0.0, AXXB_PI, 3.0);
    axxb__rt_from_tf(&r, &T);
    ck_assert_double_eq(r.R[1][2], T.m[1][2]);
    ck_assert_double_eq(r.t[2], T.m[2][3]);
    memset(&U, 0x7f, sizeof U);
    axxb__rt_to_tf(&U, &r);
    ck_assert(memcmp(&U, &T, sizeof U) == 0);
    ck_assert_double_eq(U.m[3][0], 0.0);
    ck_assert_double_eq(U.m[3][3], 1.0);
}
END_TEST

START_TEST(test_rt_algebra_alias) {
    axxb_rt a, b, ab, ai, x, y, I = {{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {0, 0, 0}};
    int k;
    for (k = 0; k < 200; k++) {
        random_rt(&a);
        random_rt(&b);
        axxb__rt_mul(&ab, &a, &b);
        axxb__rt_inv(&ai, &a);
        /* a a^-1 = I, and (a b) p = a (b p) */
        axxb__rt_mul(&x, &a, &ai);
        ck_assert_double_le(max_diff_rt(&x, &I), 1e-14);
        /* between(a, b) = a^-1 b */
        axxb__rt_mul(&x, &ai, &b);
        axxb__rt_between(&y, &a, &b);
        ck_assert_double_le(max_diff_rt(&x, &y), 1e-14);
        /* a * between(a, b) = b */
        axxb__rt_mul(&x, &a, &y);
        ck_assert_double_le(max_diff_rt(&x, &b), 1e-14);

        /* aliasing: out = a, out = b, out = a = b */
        x = a;
        axxb__rt_mul(&x, &x, &b);
        ck_assert(memcmp(&x, &ab, sizeof x) == 0);
        x = b;
        axxb__rt_mul(&x, &a, &x);
        ck_assert(memcmp(&x, &ab, sizeof x) == 0);
        axxb__rt_mul(&y, &a, &a);
        x = a;
        axxb__rt_mul(&x, &x, &x);
        ck_assert(memcmp(&x, &y, sizeof x) == 0);
        x = a;
        axxb__rt_inv(&x, &x);
        ck_assert(memcmp(&x, &ai, sizeof x) == 0);
        axxb__rt_between(&y, &a, &b);
        x = a;
        axxb__rt_between(&x, &x, &b);
        ck_assert(memcmp(&x, &y, sizeof x) == 0);
        x = b;
        axxb__rt_between(&x, &a, &x);
        ck_assert(memcmp(&x, &y, sizeof x) == 0);
        x = a;
        axxb__rt_between(&x, &x, &x);
        ck_assert_double_le(max_diff_rt(&x, &I), 2e-15);
    }
}
END_TEST

/* ---- public tf ------------------------------------------------------------------- */

START_TEST(test_tf_identity) {
    axxb_tf T;
    int i, j;
    memset(&T, 0x55, sizeof T);
    axxb_tf_identity(&T);
    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++) ck_assert_double_eq(T.m[i][j], i == j ? 1.0 : 0.0);
    ck_assert_int_eq(axxb_tf_check(&T, 0.0), AXXB_OK);
}
END_TEST

static void naive_mul4(axxb_tf *C, const axxb_tf *A, const axxb_tf *B) {
    int i, j, k;
    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++) {
            C->m[i][j] = 0.0;
            for (k = 0; k < 4; k++) C->m[i][j] += A->m[i][k] * B->m[k][j];
        }
}

START_TEST(test_tf_mul_inv_alias) {
    axxb_tf A, B, C, ref, X, Ai, I;
    int k;
    axxb_tf_identity(&I);
    for (k = 0; k < 200; k++) {
        tu_random_tf(&g_rng, &A, 0.0, AXXB_PI, 2.0);
        tu_random_tf(&g_rng, &B, 0.0, AXXB_PI, 2.0);
        naive_mul4(&ref, &A, &B);
        axxb_tf_mul(&C, &A, &B);
        ck_assert_double_le(tu_tf_maxdiff(&C, &ref), 1e-15 * 8);
        ck_assert_double_eq(C.m[3][3], 1.0);
        ck_assert_double_eq(C.m[3][1], 0.0);
        X = A;
        axxb_tf_mul(&X, &X, &B);
        ck_assert(memcmp(&X, &C, sizeof X) == 0);
        X = B;
        axxb_tf_mul(&X, &A, &X);
        ck_assert(memcmp(&X, &C, sizeof X) == 0);
        naive_mul4(&ref, &A, &A);
        X = A;
        axxb_tf_mul(&X, &X, &X);
        ck_assert_double_le(tu_tf_maxdiff(&X, &ref), 1e-14);

        axxb_tf_inv(&Ai, &A);
        axxb_tf_mul(&X, &A, &Ai);
        ck_assert_double_le(tu_tf_maxdiff(&X, &I), 1e-14);
        axxb_tf_mul(&X, &Ai, &A);
        ck_assert_double_le(tu_tf_maxdiff(&X, &I), 1e-14);
        X = A;
        axxb_tf_inv(&X, &X);
        ck_assert(memcmp(&X, &Ai, sizeof X) == 0);
    }
}
END_TEST

START_TEST(test_tf_apply_alias) {
    axxb_tf T, U;
    double p[3] = {0.5, -1.0, 2.0}, q[3], r[3], s[3];
    int i;
    tu_random_tf(&g_rng, &T, 0.0, AXXB_PI, 2.0);
    axxb_tf_apply(q, &T, p);
    for (i = 0; i < 3; i++)
        ck_assert_double_eq_tol(q[i],
                                T.m[i][0] * p[0] + T.m[i][1] * p[1] + T.m[i][2] * p[2] + T.m[i][3],
                                1e-15);
    /* T^-1 (T p) = p */
    axxb_tf_inv(&U, &T);
    axxb_tf_apply(r, &U, q);
    for (i = 0; i < 3; i++) ck_assert_double_eq_tol(r[i], p[i], 1e-14);
    /* p_a = p_b */
    memcpy(s, p, sizeof s);
    axxb_tf_apply(s, &T, s);
    ck_assert(memcmp(s, q, sizeof s) == 0);
    /* p_b is a column of T itself (not a point you would use, but legal) */
    U = T;
    for (i = 0; i < 3; i++) s[i] = U.m[0][i];
    axxb_tf_apply(r, &T, s);
    axxb_tf_apply(U.m[0], &U, U.m[0]);
    for (i = 0; i < 3; i++) ck_assert_double_eq(U.m[0][i], r[i]);
}
END_TEST

START_TEST(test_tf_check_statuses) {
    axxb_tf T, U;
    double e = 1e-7;
    tu_random_tf(&g_rng, &T, 0.1, 3.0, 2.0);
    ck_assert_int_eq(axxb_tf_check(&T, AXXB_DEFAULT_ORTHONORMAL_TOL), AXXB_OK);
    ck_assert_int_eq(axxb_tf_check(&T, 1e-14), AXXB_OK);
    ck_assert_int_eq(axxb_tf_check(&T, 0.1), AXXB_OK);

    /* nonfinite anywhere, before everything else (bottom row too) */
    U = T;
    U.m[1][2] = NAN;
    ck_assert_int_eq(axxb_tf_check(&U, 1e-6), AXXB_ERR_NONFINITE);
    U = T;
    U.m[0][3] = -INFINITY;
    ck_assert_int_eq(axxb_tf_check(&U, 1e-6), AXXB_ERR_NONFINITE);
    U = T;
    U.m[3][0] = NAN;
    ck_assert_int_eq(axxb_tf_check(&U, 1e-6), AXXB_ERR_NONFINITE);

    /* translations up to AXXB_MAX_COORDINATE, both signs; beyond: too large, before
     * the bottom row is looked at */
    U = T;
    U.m[2][3] = AXXB_MAX_COORDINATE;
    ck_assert_int_eq(axxb_tf_check(&U, 1e-6), AXXB_OK);
    U.m[2][3] = -AXXB_MAX_COORDINATE;
    ck_assert_int_eq(axxb_tf_check(&U, 1e-6), AXXB_OK);
    U.m[1][3] = nextafter(AXXB_MAX_COORDINATE, INFINITY);
    ck_assert_int_eq(axxb_tf_check(&U, 1e-6), AXXB_ERR_TOO_LARGE);
    U = T;
    U.m[0][3] = -1e155;
    U.m[3][3] = 2.0;
    ck_assert_int_eq(axxb_tf_check(&U, 1e-6), AXXB_ERR_TOO_LARGE);
    U = T;
    U.m[0][0] = 1e155; /* rotation entries are the orthonormality test's */
    ck_assert_int_eq(axxb_tf_check(&U, 1e-6), AXXB_ERR_NOT_ORTHONORMAL);

    /* bottom row, exactly */
    U = T;
    U.m[3][3] = 1.0 + DBL_EPSILON;
    ck_assert_int_eq(axxb_tf_check(&U, 1e-6), AXXB_ERR_NOT_RIGID);
    U = T;
    U.m[3][1] = 1e-300;
    ck_assert_int_eq(axxb_tf_check(&U, 1e-6), AXXB_ERR_NOT_RIGID);
    U = T;
    U.m[3][2] = -0.0; /* -0 == 0 */
    ck_assert_int_eq(axxb_tf_check(&U, 1e-6), AXXB_OK);

    /* zero rotation block; checked before orthonormality, after the bottom row */
    memset(&U, 0, sizeof U);
    U.m[3][3] = 1.0;
    U.m[0][3] = 5.0;
    ck_assert_int_eq(axxb_tf_check(&U, 1e-6), AXXB_ERR_ZERO_ROTATION);
    U.m[1][1] = 0.9e-3;
    ck_assert_int_eq(axxb_tf_check(&U, 1e-6), AXXB_ERR_ZERO_ROTATION);
    U.m[1][1] = 1.1e-3;
    ck_assert_int_eq(axxb_tf_check(&U, 1e-6), AXXB_ERR_NOT_ORTHONORMAL);
    U.m[3][3] = 2.0;
    ck_assert_int_eq(axxb_tf_check(&U, 1e-6), AXXB_ERR_NOT_RIGID);

    /* orthonormality, at the tolerance: (R^T R - I)_00 = 2e + e^2 for R = I + e E00 */
    axxb_tf_identity(&U);
    U.m[0][0] = 1.0 + e;
    ck_assert_int_eq(axxb_tf_check(&U, 2.2e-7), AXXB_OK);
    ck_assert_int_eq(axxb_tf_check(&U, 1.9e-7), AXXB_ERR_NOT_ORTHONORMAL);
    ck_assert_int_eq(axxb_tf_check(&U, 0.0), AXXB_ERR_NOT_ORTHONORMAL);
    /* a huge finite block overflows inside R^T R: still rejected, not passed */
    axxb_tf_identity(&U);
    U.m[0][0] = 1e200;
    U.m[1][0] = -1e200;
    ck_assert_int_eq(axxb_tf_check(&U, 0.1), AXXB_ERR_NOT_ORTHONORMAL);

    /* reflection */
    U = T;
    U.m[0][0] = -T.m[0][0];
    U.m[1][0] = -T.m[1][0];
    U.m[2][0] = -T.m[2][0];
    ck_assert_int_eq(axxb_tf_check(&U, 1e-6), AXXB_ERR_REFLECTION);
    axxb_tf_identity(&U);
    U.m[2][2] = -1.0;
    ck_assert_int_eq(axxb_tf_check(&U, 0.0), AXXB_ERR_REFLECTION);
}
END_TEST

START_TEST(test_tf_distance) {
    axxb_tf A, B, C;
    double rv[3] = {0.0, 0.0, 0.3}, t0[3] = {1.0, 2.0, 3.0}, t1[3] = {1.0, 2.0 + 3.0, 3.0 + 4.0};
    double rot, tr;
    int k;
    ck_assert_int_eq(axxb_tf_from_rvec(&A, t0, rv), AXXB_OK);
    axxb_tf_identity(&B);
    B.m[0][3] = t1[0];
    B.m[1][3] = t1[1];
    B.m[2][3] = t1[2];
    axxb_tf_distance(&rot, &tr, &A, &B);
    ck_assert_double_eq_tol(rot, 0.3, 1e-15);
    ck_assert_double_eq_tol(tr, 5.0, 1e-15);
    axxb_tf_distance(&rot, &tr, &A, &A);
    ck_assert_double_eq(rot, 0.0);
    ck_assert_double_eq(tr, 0.0);
    /* random: the angle of the relative rotation; tiny differences resolved */
    for (k = 0; k < 100; k++) {
        double w[3], D[3][3];
        axxb_rt a, b;
        int i;
        tu_random_tf(&g_rng, &A, 0.0, AXXB_PI, 1.0);
        tu_unit3(&g_rng, w);
        for (i = 0; i < 3; i++) w[i] *= 1e-10;
        axxb__rot_from_rvec(D, w);
        axxb__rt_from_tf(&a, &A);
        b = a;
        axxb__mat3_mul(b.R, AXXB__C3(a.R), AXXB__C3(D));
        axxb__rt_to_tf(&B, &b);
        axxb_tf_distance(&rot, &tr, &A, &B);
        ck_assert_double_eq_tol(rot / 1e-10, 1.0, 1e-5);
        ck_assert_double_eq(tr, 0.0);
    }
    /* outputs aliasing entries of the inputs */
    ck_assert_int_eq(axxb_tf_from_rvec(&A, t0, rv), AXXB_OK);
    axxb_tf_identity(&B);
    C = A;
    axxb_tf_distance(&C.m[0][0], &C.m[0][3], &C, &B);
    ck_assert_double_eq_tol(C.m[0][0], 0.3, 1e-15);
    ck_assert_double_eq_tol(C.m[0][3], sqrt(14.0), 1e-15);
}
END_TEST

/* ---- contract violations --------------------------------------------------------- */

#ifndef NDEBUG
START_TEST(test_check_tol_negative) {
    axxb_tf T;
    tu_quiet_stderr();
    axxb_tf_identity(&T);
    (void)axxb_tf_check(&T, -1e-9);
}
END_TEST

START_TEST(test_check_tol_too_big) {
    axxb_tf T;
    tu_quiet_stderr();
    axxb_tf_identity(&T);
    (void)axxb_tf_check(&T, 0.11);
}
END_TEST

START_TEST(test_check_tol_nan) {
    axxb_tf T;
    tu_quiet_stderr();
    axxb_tf_identity(&T);
    (void)axxb_tf_check(&T, NAN);
}
END_TEST

START_TEST(test_null_check) {
    tu_quiet_stderr();
    (void)axxb_tf_check(NULL, 1e-6);
}
END_TEST

START_TEST(test_null_mul) {
    axxb_tf T;
    tu_quiet_stderr();
    axxb_tf_identity(&T);
    axxb_tf_mul(&T, &T, NULL);
}
END_TEST

START_TEST(test_null_inv) {
    axxb_tf T;
    tu_quiet_stderr();
    axxb_tf_identity(&T);
    axxb_tf_inv(NULL, &T);
}
END_TEST

START_TEST(test_null_apply) {
    axxb_tf T;
    double p[3] = {0, 0, 0};
    tu_quiet_stderr();
    axxb_tf_identity(&T);
    axxb_tf_apply(p, &T, NULL);
}
END_TEST

START_TEST(test_null_distance) {
    axxb_tf T;
    double r;
    tu_quiet_stderr();
    axxb_tf_identity(&T);
    axxb_tf_distance(&r, NULL, &T, &T);
}
END_TEST

START_TEST(test_null_identity) {
    tu_quiet_stderr();
    axxb_tf_identity(NULL);
}
END_TEST
#endif

Suite *se3_suite(void) {
    Suite *s = suite_create("se3");
    TCase *tc = tcase_create("core");
    g_seed = tu_seed("se3");
    tcase_add_checked_fixture(tc, setup, NULL);
    tcase_add_test(tc, test_mat3_mul_alias);
    tcase_add_test(tc, test_mat3_vec_alias);
    tcase_add_test(tc, test_det);
    tcase_add_test(tc, test_orthonormality_error);
    tcase_add_test(tc, test_norm3);
    tcase_add_test(tc, test_project_rotation);
    tcase_add_test(tc, test_project_identity_exact_cases);
    tcase_add_test(tc, test_project_stretched_and_scaled);
    tcase_add_test(tc, test_project_vs_polar);
    tcase_add_test(tc, test_project_optimal);
    tcase_add_test(tc, test_project_singular);
    tcase_add_test(tc, test_polish);
    tcase_add_test(tc, test_rt_tf_conversions);
    tcase_add_test(tc, test_rt_algebra_alias);
    tcase_add_test(tc, test_tf_identity);
    tcase_add_test(tc, test_tf_mul_inv_alias);
    tcase_add_test(tc, test_tf_apply_alias);
    tcase_add_test(tc, test_tf_check_statuses);
    tcase_add_test(tc, test_tf_distance);
    suite_add_tcase(s, tc);
#ifndef NDEBUG
    if (tu_can_fork()) {
        tc = tcase_create("contract");
        tcase_add_test_raise_signal(tc, test_check_tol_negative, SIGABRT);
        tcase_add_test_raise_signal(tc, test_check_tol_too_big, SIGABRT);
        tcase_add_test_raise_signal(tc, test_check_tol_nan, SIGABRT);
        tcase_add_test_raise_signal(tc, test_null_check, SIGABRT);
        tcase_add_test_raise_signal(tc, test_null_mul, SIGABRT);
        tcase_add_test_raise_signal(tc, test_null_inv, SIGABRT);
        tcase_add_test_raise_signal(tc, test_null_apply, SIGABRT);
        tcase_add_test_raise_signal(tc, test_null_distance, SIGABRT);
        tcase_add_test_raise_signal(tc, test_null_identity, SIGABRT);
        suite_add_tcase(s, tc);
    }
#endif
    return s;
}
