/* The least-squares back end: solutions, singular values, failure. */
#include <math.h>
#include <string.h>

#include "internal.h"
#include "testutil.h"

#define AT(ws, m, r, c) ((ws)->a[(c) * (m) + (r)])

/* A consistent overdetermined system has its exact solution as the LS answer. */
START_TEST(test_lsq_recovers_exact_solution) {
    axxb_lsq_ws ws;
    tu_rng g;
    double xt[12], x[12], A[24][12];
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
        ck_assert_int_eq(axxb__lsq_solve(&ws, 24, 12, x), AXXB_OK);
        for (c = 0; c < 12; c++) ck_assert_double_eq_tol(x[c], xt[c], 1e-12);
        for (c = 1; c < 12; c++) ck_assert(ws.s[c] <= ws.s[c - 1]);
    }
}
END_TEST

/* An inconsistent system: the answer satisfies the normal equations A^T (A x - b) = 0. */
START_TEST(test_lsq_residual_is_orthogonal) {
    axxb_lsq_ws ws;
    tu_rng g;
    double A[6][3], b[6], x[3];
    int r, c;
    tu_rng_init(&g, tu_seed("solve-normal"));
    for (r = 0; r < 6; r++) {
        for (c = 0; c < 3; c++) A[r][c] = AT(&ws, 6, r, c) = tu_uniform(&g, -1, 1);
        b[r] = ws.b[r] = tu_uniform(&g, -1, 1);
    }
    ck_assert_int_eq(axxb__lsq_solve(&ws, 6, 3, x), AXXB_OK);
    for (c = 0; c < 3; c++) {
        double g_c = 0.0;
        for (r = 0; r < 6; r++) g_c += A[r][c] * (A[r][0] * x[0] + A[r][1] * x[1] + A[r][2] * x[2] - b[r]);
        ck_assert_double_eq_tol(g_c, 0.0, 1e-13);
    }
}
END_TEST

START_TEST(test_lsq_singular_values_of_diagonal) {
    axxb_lsq_ws ws;
    double x[3];
    const double d[3] = {0.5, 3.0, 1e-9};
    int r, c;
    memset(&ws, 0, sizeof ws);
    for (r = 0; r < 4; r++)
        for (c = 0; c < 3; c++) AT(&ws, 4, r, c) = r == c ? d[c] : 0.0;
    ck_assert_int_eq(axxb__lsq_solve(&ws, 4, 3, x), AXXB_OK);
    ck_assert_double_eq_tol(ws.s[0], 3.0, 1e-15);
    ck_assert_double_eq_tol(ws.s[1], 0.5, 1e-15);
    ck_assert_double_eq_tol(ws.s[2], 1e-9, 1e-24);
}
END_TEST

START_TEST(test_lsq_nan_is_solver_failure) {
    axxb_lsq_ws ws;
    double x[3] = {7, 7, 7};
    int r, c;
    for (r = 0; r < 6; r++) {
        for (c = 0; c < 3; c++) AT(&ws, 6, r, c) = r == c ? 1.0 : 0.5;
        ws.b[r] = 1.0;
    }
    AT(&ws, 6, 4, 1) = NAN;
    ck_assert_int_eq(axxb__lsq_solve(&ws, 6, 3, x), AXXB_ERR_SOLVER);
    ck_assert_double_eq(x[0], 7.0); /* untouched */
}
END_TEST

Suite *solve_suite(void) {
    Suite *s = suite_create("solve");
    TCase *tc = tcase_create("lapack");
    tcase_add_test(tc, test_lsq_recovers_exact_solution);
    tcase_add_test(tc, test_lsq_residual_is_orthogonal);
    tcase_add_test(tc, test_lsq_singular_values_of_diagonal);
    tcase_add_test(tc, test_lsq_nan_is_solver_failure);
    suite_add_tcase(s, tc);
    return s;
}
