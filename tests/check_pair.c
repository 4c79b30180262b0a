/* Eq. (7) on one motion pair: exact recovery and every way it can fail. */
#include <math.h>

#include "internal.h"
#include "testutil.h"

/* B = X^-1 A X, so that (A, B) is an exact AX = XB pair. */
static void motion_pair(const axxb_tf *A_tf, const axxb_tf *X_tf, axxb_rt *A, axxb_rt *B) {
    axxb_tf Xi, Bt;
    axxb_tf_inv(&Xi, X_tf);
    axxb_tf_mul(&Bt, &Xi, A_tf);
    axxb_tf_mul(&Bt, &Bt, X_tf);
    axxb__rt_from_tf(A, A_tf);
    axxb__rt_from_tf(B, &Bt);
}

static void expect_x(const axxb__pair_solution *sol, const axxb_tf *X, double tol) {
    axxb_tf got;
    double rot, trans;
    axxb__rt_to_tf(&got, &sol->X);
    tu_tf_error(&got, X, &rot, &trans);
    ck_assert_double_le(rot, tol);
    ck_assert_double_le(trans, tol);
}

START_TEST(test_pair_recovers_x_exactly) {
    axxb_lsq_ws ws;
    axxb__pair_solution sol;
    tu_rng g;
    int trial;
    tu_rng_init(&g, tu_seed("pair"));
    for (trial = 0; trial < 200; trial++) {
        axxb_tf X, A1, A2;
        axxb_rt a1, b1, a2, b2;
        tu_random_tf(&g, &X, 0.0, AXXB_PI, 0.3);
        tu_random_tf(&g, &A1, 0.3, 3.0, 0.5);
        tu_random_tf(&g, &A2, 0.3, 3.0, 0.5);
        motion_pair(&A1, &X, &a1, &b1);
        motion_pair(&A2, &X, &a2, &b2);
        if (axxb__pair_solve(&ws, &a1, &b1, &a2, &b2, 1e-6, &sol) == AXXB_ERR_DEGENERATE_PAIR)
            continue; /* random axes can be nearly parallel */
        ck_assert_int_eq(axxb__pair_solve(&ws, &a1, &b1, &a2, &b2, 1e-6, &sol), AXXB_OK);
        expect_x(&sol, &X, 1e-9);
        ck_assert_double_le(sol.residual_rot_rad, 1e-12);
        ck_assert_double_le(sol.residual_trans_m, 1e-12);
        ck_assert_double_gt(sol.conditioning, 1e-6);
    }
}
END_TEST

static const double Z[3] = {0, 0, 1}, XA[3] = {1, 0, 0};

START_TEST(test_pair_parallel_axes_is_degenerate) {
    axxb_lsq_ws ws;
    axxb__pair_solution sol;
    axxb_tf X, A1, A2;
    axxb_rt a1, b1, a2, b2;
    const double t1[3] = {0.1, 0.2, 0.3}, t2[3] = {-0.2, 0.1, 0.05};
    tu_rng g;
    tu_rng_init(&g, 7);
    tu_random_tf(&g, &X, 0.5, 2.0, 0.2);
    tu_tf_axis_angle(&A1, Z, 0.8, t1);
    tu_tf_axis_angle(&A2, Z, -1.3, t2); /* same line, other sense */
    motion_pair(&A1, &X, &a1, &b1);
    motion_pair(&A2, &X, &a2, &b2);
    ck_assert_int_eq(axxb__pair_solve(&ws, &a1, &b1, &a2, &b2, 1e-6, &sol),
                     AXXB_ERR_DEGENERATE_PAIR);
    ck_assert_double_lt(sol.conditioning, 1e-7); /* zero, to the ~1e-8 it is computed to */
}
END_TEST

START_TEST(test_pair_tiny_rotation_is_degenerate) {
    axxb_lsq_ws ws;
    axxb__pair_solution sol;
    axxb_tf X, A1, A2;
    axxb_rt a1, b1, a2, b2;
    const double t1[3] = {0.1, 0.2, 0.3};
    tu_rng g;
    tu_rng_init(&g, 8);
    tu_random_tf(&g, &X, 0.5, 2.0, 0.2);
    tu_tf_axis_angle(&A1, Z, 1e-9, t1);
    tu_tf_axis_angle(&A2, XA, 1.0, t1);
    motion_pair(&A1, &X, &a1, &b1);
    motion_pair(&A2, &X, &a2, &b2);
    ck_assert_int_eq(axxb__pair_solve(&ws, &a1, &b1, &a2, &b2, 1e-6, &sol),
                     AXXB_ERR_DEGENERATE_PAIR);
}
END_TEST

/* Camera motions that are pure rotations about the camera centre (t_b = 0): the
 * rotation rows fix vec(Rx) only up to scale, and nothing else fixes it. */
START_TEST(test_pair_without_camera_translation) {
    axxb_lsq_ws ws;
    axxb__pair_solution sol;
    axxb_tf X, A1, A2;
    axxb_rt a1, b1, a2, b2;
    double zero[3] = {0, 0, 0};
    tu_rng g;
    int k;
    tu_rng_init(&g, 9);
    tu_random_tf(&g, &X, 0.5, 2.0, 0.2);
    tu_tf_axis_angle(&A1, Z, 0.9, zero);
    tu_tf_axis_angle(&A2, XA, 1.1, zero);
    motion_pair(&A1, &X, &a1, &b1);
    motion_pair(&A2, &X, &a2, &b2);
    /* t_a = (I - Ra) tx makes t_b = Rx^T (Ra tx + t_a - tx) = 0 */
    for (k = 0; k < 3; k++) {
        a1.t[k] = X.m[k][3] - (a1.R[k][0] * X.m[0][3] + a1.R[k][1] * X.m[1][3] + a1.R[k][2] * X.m[2][3]);
        a2.t[k] = X.m[k][3] - (a2.R[k][0] * X.m[0][3] + a2.R[k][1] * X.m[1][3] + a2.R[k][2] * X.m[2][3]);
        b1.t[k] = b2.t[k] = 0.0;
    }
    ck_assert_int_eq(axxb__pair_solve(&ws, &a1, &b1, &a2, &b2, 1e-6, &sol),
                     AXXB_ERR_NO_TRANSLATION);
}
END_TEST

/* Translations that contradict the rotations make vec(Rx) come out as -Rx: there is
 * no rotation near it, and the pair says so instead of projecting garbage. */
START_TEST(test_pair_reversed_translations_are_refused) {
    axxb_lsq_ws ws;
    axxb__pair_solution sol;
    axxb_tf X, A1, A2;
    axxb_rt a1, b1, a2, b2;
    const double t1[3] = {0.3, -0.1, 0.2}, t2[3] = {-0.1, 0.3, 0.1};
    tu_rng g;
    int k;
    tu_rng_init(&g, 10);
    axxb_tf_identity(&X);
    tu_tf_axis_angle(&A1, Z, 0.9, t1);
    tu_tf_axis_angle(&A2, XA, 1.1, t2);
    motion_pair(&A1, &X, &a1, &b1);
    motion_pair(&A2, &X, &a2, &b2);
    for (k = 0; k < 3; k++) b1.t[k] = -b1.t[k], b2.t[k] = -b2.t[k];
    ck_assert_int_eq(axxb__pair_solve(&ws, &a1, &b1, &a2, &b2, 1e-6, &sol),
                     AXXB_ERR_NO_TRANSLATION);
}
END_TEST

/* X and an exact pair of well-posed motions for it, from seed; (a, b) in metres. */
static void exact_pair(uint64_t seed, axxb_tf *X, axxb_rt *a1, axxb_rt *b1, axxb_rt *a2,
                       axxb_rt *b2) {
    axxb_tf A1, A2;
    tu_rng g;
    tu_rng_init(&g, seed);
    tu_random_tf(&g, X, 0.5, 2.0, 0.2);
    tu_random_tf(&g, &A1, 0.5, 2.0, 0.5);
    tu_random_tf(&g, &A2, 0.5, 2.0, 0.5);
    motion_pair(&A1, X, a1, b1);
    motion_pair(&A2, X, a2, b2);
}

/* The conditioning measure has no unit: metres or millimetres, the same number. */
START_TEST(test_pair_conditioning_is_unit_free) {
    axxb_lsq_ws ws;
    axxb__pair_solution sol_m, sol_mm;
    axxb_tf X;
    axxb_rt a1, b1, a2, b2;
    int k;
    exact_pair(11, &X, &a1, &b1, &a2, &b2);
    ck_assert_int_eq(axxb__pair_solve(&ws, &a1, &b1, &a2, &b2, 1e-6, &sol_m), AXXB_OK);
    for (k = 0; k < 3; k++)
        a1.t[k] *= 1000, b1.t[k] *= 1000, a2.t[k] *= 1000, b2.t[k] *= 1000;
    ck_assert_int_eq(axxb__pair_solve(&ws, &a1, &b1, &a2, &b2, 1e-6, &sol_mm), AXXB_OK);
    ck_assert_double_eq_tol(sol_m.conditioning, sol_mm.conditioning, 1e-14);
    for (k = 0; k < 3; k++)
        ck_assert_double_eq_tol(sol_mm.X.t[k], 1000 * X.m[k][3], 1e-6);
}
END_TEST

/* Micrometres and nanometres: the rank test of the joint system no more calls a
 * well-posed pair singular as the unit shrinks (its columns are equilibrated by powers
 * of two; it did in micrometres), and the solution is the metres one, scaled (to
 * 2e-9 m in nanometres: the rows are not equilibrated, as the seed weighs them). */
START_TEST(test_pair_rank_test_is_unit_free) {
    static const double units[] = {1e6, 1e9};
    axxb_lsq_ws ws;
    axxb__pair_solution sol_m, sol_u;
    axxb_tf X;
    axxb_rt a1, b1, a2, b2;
    int k, u;
    exact_pair(12, &X, &a1, &b1, &a2, &b2);
    ck_assert_int_eq(axxb__pair_solve(&ws, &a1, &b1, &a2, &b2, 1e-6, &sol_m), AXXB_OK);
    for (u = 0; u < 2; u++) {
        axxb_rt c1 = a1, d1 = b1, c2 = a2, d2 = b2;
        for (k = 0; k < 3; k++)
            c1.t[k] *= units[u], d1.t[k] *= units[u], c2.t[k] *= units[u], d2.t[k] *= units[u];
        ck_assert_int_eq(axxb__pair_solve(&ws, &c1, &d1, &c2, &d2, 1e-6, &sol_u), AXXB_OK);
        for (k = 0; k < 3; k++)
            ck_assert_double_le(fabs(sol_u.X.t[k] / units[u] - X.m[k][3]), 1e-8);
    }
}
END_TEST

Suite *pair_suite(void) {
    Suite *s = suite_create("pair");
    TCase *tc = tcase_create("eq7");
    tcase_add_test(tc, test_pair_recovers_x_exactly);
    tcase_add_test(tc, test_pair_parallel_axes_is_degenerate);
    tcase_add_test(tc, test_pair_tiny_rotation_is_degenerate);
    tcase_add_test(tc, test_pair_without_camera_translation);
    tcase_add_test(tc, test_pair_reversed_translations_are_refused);
    tcase_add_test(tc, test_pair_conditioning_is_unit_free);
    tcase_add_test(tc, test_pair_rank_test_is_unit_free);
    suite_add_tcase(s, tc);
    return s;
}
