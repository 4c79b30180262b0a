/*
 * solve_builtin.c -- the least-squares back end with no dependency but libm.
 *
 * Same interface as solve.c (internal.h), chosen at build time with
 * AXXB_BACKEND=builtin, for controllers that have no LAPACK. It is a one-sided Jacobi
 * SVD (Hestenes): plane rotations applied to the columns of A until every pair of
 * columns is orthogonal, so that A V = W with orthogonal columns w_j = sigma_j u_j.
 * Jacobi was chosen over Golub-Kahan because it is short (no bidiagonalisation, no
 * implicit shifts), needs no workspace beyond V, converges in a handful of sweeps at
 * 24 x 12, and is at least as accurate: it finds small singular values to high
 * relative accuracy, which is what the callers' conditioning tests read. The same
 * SVD serves the eigenvalues of a positive semidefinite matrix: they are its singular
 * values.
 *
 * Everything is in place in ws: A is rotated into W in ws->a, V lives in ws->work.
 * The cyclic order of the rotations is fixed, so results are bit-identical from run
 * to run on one platform (with -ffp-contract=off, as the build sets).
 */
#include <float.h>
#include <math.h>
#include <stddef.h>

#include "internal.h"

#define WORK_LEN (sizeof(((axxb_lsq_ws *)0)->work) / sizeof(double))

/* ws->work holds V (n x n), two n-vectors of coefficients, and x until it is known
 * to be finite (x is untouched on failure). */
typedef char axxb__builtin_work_is_large_enough
    [WORK_LEN >= AXXB_LSQ_MAX_COLS * AXXB_LSQ_MAX_COLS + 3 * AXXB_LSQ_MAX_COLS ? 1 : -1];

/* Jacobi converges quadratically once the columns are nearly orthogonal: every system
 * of the tests settles within 10 sweeps (they fail with a cap of 8). The cap turns a
 * loop that rounding might keep going (a test flickering at its tolerance) into
 * AXXB_ERR_SOLVER instead of a hang. */
#define MAX_SWEEPS 40

/* Column j of the column-major a with leading dimension ld. */
static double *col(double *a, int ld, int j) { return a + (size_t)j * (size_t)ld; }

static double dot(const double *x, const double *y, int len) {
    double d = 0.0;
    int i;
    for (i = 0; i < len; i++) d += x[i] * y[i];
    return d;
}

static void set_identity(double *v, int n) {
    int i;
    for (i = 0; i < n * n; i++) v[i] = 0.0;
    for (i = 0; i < n; i++) col(v, n, i)[i] = 1.0;
}

/* (x, y) <- (c x - s y, s x + c y) */
static void rotate(double *x, double *y, int len, double c, double s) {
    int i;
    for (i = 0; i < len; i++) {
        double xi = x[i], yi = y[i];
        x[i] = c * xi - s * yi;
        y[i] = s * xi + c * yi;
    }
}

/* Makes columns p and q of a orthogonal, and applies the same rotation to V. Returns
 * 0 when they already were, to tol relative to their norms: that measure, unlike an
 * absolute one, lets columns of rounding-noise size settle too, so the sweep loop
 * ends on rank-deficient systems. */
static int orthogonalise_pair(double *a, double *v, int m, int n, int p, int q, double tol) {
    double *ap = col(a, m, p), *aq = col(a, m, q);
    double alpha = dot(ap, ap, m), beta = dot(aq, aq, m), gamma = dot(ap, aq, m);
    double zeta, t, c;
    /* Written so that a zero column (alpha or beta 0, so gamma 0) never rotates. */
    if (!(fabs(gamma) > tol * sqrt(alpha) * sqrt(beta))) return 0;
    /* Rutishauser's rotation: t = tan(theta) is the smaller root of
     * t^2 + 2 zeta t - 1 = 0, which zeroes the new inner product with |theta| <= pi/4. */
    zeta = (beta - alpha) / (2.0 * gamma);
    if (fabs(zeta) > 1e100)
        t = 0.5 / zeta; /* sqrt(1 + zeta^2) would overflow; this is its limit */
    else
        t = (zeta >= 0.0 ? 1.0 : -1.0) / (fabs(zeta) + sqrt(1.0 + zeta * zeta));
    c = 1.0 / sqrt(1.0 + t * t);
    rotate(ap, aq, m, c, c * t);
    rotate(col(v, n, p), col(v, n, q), n, c, c * t);
    return 1;
}

/* Sweeps until no pair rotates. Returns -1 when MAX_SWEEPS did not suffice. */
static int jacobi(double *a, double *v, int m, int n) {
    /* sqrt(m) eps, as LAPACK's dgesvj when it computes singular vectors: the inner
     * product of two unit columns of length m carries about that much rounding, so a
     * smaller tolerance could chase noise for ever. */
    const double tol = sqrt((double)m) * DBL_EPSILON;
    int sweep, p, q;
    for (sweep = 0; sweep < MAX_SWEEPS; sweep++) {
        int rotated = 0;
        for (p = 0; p < n - 1; p++)
            for (q = p + 1; q < n; q++) rotated += orthogonalise_pair(a, v, m, n, p, q, tol);
        if (!rotated) return 0;
    }
    return -1;
}

static void swap_columns(double *a, int len, int i, int j) {
    double *x = col(a, len, i), *y = col(a, len, j);
    int k;
    for (k = 0; k < len; k++) {
        double t = x[k];
        x[k] = y[k];
        y[k] = t;
    }
}

/* s[j] <- |w_j|, then W, V and s sorted by descending s (selection sort: n <= 12). */
static void singular_values(double *a, double *v, double *s, int m, int n) {
    int i, j;
    for (j = 0; j < n; j++) s[j] = sqrt(dot(col(a, m, j), col(a, m, j), m));
    for (i = 0; i < n - 1; i++) {
        int big = i;
        for (j = i + 1; j < n; j++)
            if (s[j] > s[big]) big = j;
        if (big != i) {
            double t = s[i];
            s[i] = s[big];
            s[big] = t;
            swap_columns(a, m, i, big);
            swap_columns(v, n, i, big);
        }
    }
}

/* x <- the minimum-norm least-squares solution V y, y_j = (u_j . b) / sigma_j over the
 * r singular values above the cut (u_j = w_j / sigma_j), y_j = 0 for the others.
 * The sweeps leave the u_j orthogonal only to their tolerance tau, and u_j . b then
 * carries tau sigma_1 |x| of the large components, an error tau kappa once divided
 * by a small sigma_j: seven times LAPACK's error at kappa 1e6. So z = U^T b is
 * corrected once, z <- z - E z with E_jk = u_j . u_k (j != k): the first step of
 * solving the normal equations U^T U z' = U^T b, which leaves tau^2 kappa and brings
 * the error down to LAPACK's (tests/backend_agree.c measures both against the exact
 * answer). z[n], zc[n] are scratch. */
static void min_norm_solution(double *a, double *v, const double *s,
                              const double *b, int m, int n, int r, double *z, double *zc,
                              double *x) {
    int i, j, k;
    for (j = 0; j < r; j++) z[j] = dot(col(a, m, j), b, m) / s[j];
    for (j = 0; j < r; j++) {
        zc[j] = z[j];
        for (k = 0; k < r; k++)
            if (k != j) zc[j] -= dot(col(a, m, j), col(a, m, k), m) / (s[j] * s[k]) * z[k];
    }
    for (i = 0; i < n; i++) {
        x[i] = 0.0;
        for (j = 0; j < r; j++) x[i] += col(v, n, j)[i] * zc[j] / s[j];
    }
}

/* How many of the descending s[n] are above max(m, n) eps s[0]. That is numpy's
 * lstsq cut: the rounding of a backward-stable SVD reaches that far, and a singular
 * value within it carries no information. (LAPACK's dgelss with rcond = -1 cuts at
 * eps s[0]: the two differ only on systems the callers reject by their singular
 * values anyway.) */
static int numerical_rank(const double *s, int m, int n) {
    double thr = (double)(m > n ? m : n) * DBL_EPSILON * s[0];
    int r = 0;
    while (r < n && s[r] > thr) r++;
    return r;
}

/* The scaled one-sided Jacobi SVD of the m x n matrix in ws->a: on return ws->a holds
 * W = A V / 2^e (columns sorted), ws->work V, ws->s the singular values of A / 2^e;
 * *e the exponent. -1 when the sweeps did not converge or A is not finite. */
static int scaled_svd(axxb_lsq_ws *ws, int m, int n, int *e) {
    /* An infinity has no exponent to scale by, and a NaN would stop the sweeps at once
     * (no comparison with it holds) and come out in x: both are refused up front. */
    if (!axxb__all_finite(ws->a, m * n)) return -1;
    *e = axxb__max_exponent(ws->a, m * n);
    /* A / 2^e has entries in [-1, 1]: no column's squared norm can overflow or
     * underflow to zero while the column matters. */
    axxb__scale_pow2(ws->a, m * n, -*e);
    set_identity(ws->work, n);
    if (jacobi(ws->a, ws->work, m, n) != 0) return -1;
    singular_values(ws->a, ws->work, ws->s, m, n);
    return 0;
}

axxb_status axxb__lsq_solve(axxb_lsq_ws *ws, int m, int n, double x[], double *rcond) {
    double *v = ws->work, *z = v + (size_t)n * (size_t)n, *zc = z + n, *xs = zc + n;
    int e, i;

    AXXB_ASSERT(n >= 1 && n <= AXXB_LSQ_MAX_COLS && m >= n && m <= AXXB_LSQ_MAX_ROWS);
    if (!axxb__all_finite(ws->b, m) || scaled_svd(ws, m, n, &e) != 0) return AXXB_ERR_SOLVER;
    min_norm_solution(ws->a, v, ws->s, ws->b, m, n, numerical_rank(ws->s, m, n), z, zc, xs);
    /* A = 2^e A', so x = x' / 2^e; the ratio of singular values needs no unscaling. */
    axxb__scale_pow2(xs, n, -e);
    for (i = 0; i < n; i++)
        if (!(xs[i] - xs[i] == 0.0)) return AXXB_ERR_SOLVER;
    *rcond = ws->s[0] > 0.0 ? ws->s[n - 1] / ws->s[0] : 0.0;
    for (i = 0; i < n; i++) x[i] = xs[i];
    return AXXB_OK;
}

axxb_status axxb__psd_eigenvalues(axxb_lsq_ws *ws, int n) {
    int e;
    AXXB_ASSERT(n >= 1 && n <= AXXB_LSQ_MAX_COLS);
    if (scaled_svd(ws, n, n, &e) != 0) return AXXB_ERR_SOLVER;
    axxb__scale_pow2(ws->s, n, e);
    return AXXB_OK;
}
