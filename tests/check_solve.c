/* The least-squares back end (whichever is built): solutions, condition estimates,
 * eigenvalues, failure. */
#include <math.h>
#include <string.h>

#include "internal.h"
#include "testutil.h"

#define AT(ws, m, r, c) ((ws)->a[(c) * (m) + (r)])

/* A consistent overdetermined system has its exact solution as the LS answer. */
START_TEST(test_lsq_recovers_exact_solution) {
    axxb_lsq_ws ws;
    tu_rng g;
    double xt[12], x[12], A[24][12], rcond;
    int r, c, trial;
    tu_rng_init(&g, tu_seed("solve"));
    for (trial = 0; trial < 50; trial++) {
        for (c = 0; c < 12; c++) xt[c] = tu_uniform(&g, -2, 2);
        for (r = 0; r < 24; r++)
            for (c = 0; c < 12; c++) A[r][c] = tu_uniform(&g, -1, 1);
        for (r = 0; r < 24; r++) {
            ws.b[r] = 0.0;
            for (c = 0; c < 12; c++) {
                AT(&ws, 24, r, c) = A[r][c];
                ws.b[r] += A[r][c] * xt[c];
            }
        }
        ck_assert_int_eq(axxb__lsq_solve(&ws, 24, 12, x, &rcond), AXXB_OK);
        for (c = 0; c < 12; c++) ck_assert_double_eq_tol(x[c], xt[c], 1e-12);
        ck_assert(rcond > 1e-4 && rcond <= 1.0);
    }
}
END_TEST

/* An inconsistent system: the answer satisfies the normal equations A^T (A x - b) = 0. */
START_TEST(test_lsq_residual_is_orthogonal) {
    axxb_lsq_ws ws;
    tu_rng g;
    double A[6][3], b[6], x[3], rcond;
    int r, c;
    tu_rng_init(&g, tu_seed("solve-normal"));
    for (r = 0; r < 6; r++) {
        for (c = 0; c < 3; c++) A[r][c] = AT(&ws, 6, r, c) = tu_uniform(&g, -1, 1);
        b[r] = ws.b[r] = tu_uniform(&g, -1, 1);
    }
    ck_assert_int_eq(axxb__lsq_solve(&ws, 6, 3, x, &rcond), AXXB_OK);
    for (c = 0; c < 3; c++) {
        double g_c = 0.0;
        for (r = 0; r < 6; r++) g_c += A[r][c] * (A[r][0] * x[0] + A[r][1] * x[1] + A[r][2] * x[2] - b[r]);
        ck_assert_double_eq_tol(g_c, 0.0, 1e-13);
    }
}
END_TEST

/* On a diagonal matrix both back ends' estimates are exact: sigma_min / sigma_max. */
START_TEST(test_lsq_rcond_of_diagonal) {
    axxb_lsq_ws ws;
    double x[3], rcond;
    const double d[3] = {0.5, 3.0, 1e-9};
    int r, c;
    memset(&ws, 0, sizeof ws);
    for (r = 0; r < 4; r++) {
        for (c = 0; c < 3; c++) AT(&ws, 4, r, c) = r == c ? d[c] : 0.0;
        ws.b[r] = 1.0;
    }
    ck_assert_int_eq(axxb__lsq_solve(&ws, 4, 3, x, &rcond), AXXB_OK);
    ck_assert_double_eq_tol(rcond, 1e-9 / 3.0, 1e-22);
    ck_assert_double_eq_tol(x[1], 1.0 / 3.0, 1e-15);
}
END_TEST

/* A rank-deficient system is reported singular, whatever its solution came out as. */
START_TEST(test_lsq_singular_system) {
    axxb_lsq_ws ws;
    double x[3], rcond;
    int r;
    for (r = 0; r < 6; r++) {
        AT(&ws, 6, r, 0) = 1.0 + r;
        AT(&ws, 6, r, 1) = 2.0 * (1.0 + r); /* column 1 = 2 column 0 */
        AT(&ws, 6, r, 2) = r * r;
        ws.b[r] = 1.0;
    }
    ck_assert_int_eq(axxb__lsq_solve(&ws, 6, 3, x, &rcond), AXXB_OK);
    ck_assert_double_lt(rcond, 1e-14);
}
END_TEST

/* Eigenvalues of Q diag(l) Q^T, for an orthogonal Q made of two plane rotations. */
START_TEST(test_psd_eigenvalues) {
    axxb_lsq_ws ws;
    const double l[4] = {0.0, 5.0, 1e-6, 2.0}, sorted[4] = {5.0, 2.0, 1e-6, 0.0};
    double Q[4][4] = {{0}}, c1 = cos(0.3), s1 = sin(0.3), c2 = cos(1.1), s2 = sin(1.1);
    int i, j, k;
    /* rotation in the (0,1) plane times rotation in the (2,3) plane, then mixed */
    Q[0][0] = c1, Q[0][1] = -s1, Q[1][0] = s1, Q[1][1] = c1;
    Q[2][2] = c2, Q[2][3] = -s2, Q[3][2] = s2, Q[3][3] = c2;
    for (i = 0; i < 4; i++) {
        double t = Q[i][1];
        Q[i][1] = (t + Q[i][2]) / sqrt(2.0);
        Q[i][2] = (t - Q[i][2]) / sqrt(2.0);
    }
    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++) {
            double a = 0.0;
            for (k = 0; k < 4; k++) a += Q[i][k] * l[k] * Q[j][k];
            AT(&ws, 4, i, j) = a;
        }
    ck_assert_int_eq(axxb__psd_eigenvalues(&ws, 4), AXXB_OK);
    for (i = 0; i < 4; i++) ck_assert_double_eq_tol(ws.s[i], sorted[i], 1e-14);
}
END_TEST

START_TEST(test_lsq_nan_is_solver_failure) {
    axxb_lsq_ws ws;
    double x[3] = {7, 7, 7}, rcond;
    int r, c;
    for (r = 0; r < 6; r++) {
        for (c = 0; c < 3; c++) AT(&ws, 6, r, c) = r == c ? 1.0 : 0.5;
        ws.b[r] = 1.0;
    }
    AT(&ws, 6, 4, 1) = NAN;
    ck_assert_int_eq(axxb__lsq_solve(&ws, 6, 3, x, &rcond), AXXB_ERR_SOLVER);
    ck_assert_double_eq(x[0], 7.0); /* untouched */
    for (r = 0; r < 9; r++) ws.a[r] = r == 4 ? (double)INFINITY : 1.0;
    ck_assert_int_eq(axxb__psd_eigenvalues(&ws, 3), AXXB_ERR_SOLVER);
}
END_TEST

Suite *solve_suite(void) {
    Suite *s = suite_create("solve");
    TCase *tc = tcase_create("back end");
    tcase_add_test(tc, test_lsq_recovers_exact_solution);
    tcase_add_test(tc, test_lsq_residual_is_orthogonal);
    tcase_add_test(tc, test_lsq_rcond_of_diagonal);
    tcase_add_test(tc, test_lsq_singular_system);
    tcase_add_test(tc, test_psd_eigenvalues);
    tcase_add_test(tc, test_lsq_nan_is_solver_failure);
    suite_add_tcase(s, tc);
    return s;
}
