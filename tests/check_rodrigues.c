/* check_rodrigues.c -- rotation matrix <-> rotation vector over the whole range,
 * 0 and pi included. */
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



static double max_diff_v(const double a[3], const double b[3], double sign) {
    double m = 0.0;
    int i;
    for (i = 0; i < 3; i++)
        if (fabs(a[i] - sign * b[i]) > m) m = fabs(a[i] - sign * b[i]);
    return m;
}

static void scaled_axis(double r[3], double angle) {
    int i;
    tu_unit3(&g_rng, r);
    for (i = 0; i < 3; i++) r[i] *= angle;
}

/* ---- the sweep --------------------------------------------------------------------- */

#define N_LOG 3000
#define N_UNIFORM 5000
#define N_NEAR_PI_EACH 100 /* for each k = 1..12 */
#define N_PI 200
#define N_LISTED_EACH 50

static const double listed_angles[] = {0.0,
                                       1e-300,
                                       1e-15,
                                       1e-12,
                                       1e-9,
                                       1e-6,
                                       1e-4,
                                       1e-3 * (1.0 - 1e-12), /* both sides of the series */
                                       1e-3,
                                       1e-3 * (1.0 + 1e-12),
                                       0.5,
                                       1.0,
                                       AXXB_PI / 2.0 - 1e-12, /* both sides of cos = 0 */
                                       AXXB_PI / 2.0,
                                       AXXB_PI / 2.0 + 1e-12,
                                       2.0,
                                       3.0,
                                       AXXB_PI - 1e-9,
                                       AXXB_PI};
#define N_LISTED (sizeof listed_angles / sizeof listed_angles[0])

/* The i-th angle of the sweep, and whether it is pi exactly (sign of the axis free). */
static double sweep_angle(int i, int *at_pi) {
    *at_pi = 0;
    if (i < N_LOG) return pow(10.0, -15.0 + 14.0 * (double)i / (double)(N_LOG - 1));
    i -= N_LOG;
    if (i < N_UNIFORM) return tu_uniform(&g_rng, 0.0, AXXB_PI);
    i -= N_UNIFORM;
    if (i < 12 * N_NEAR_PI_EACH) return AXXB_PI - pow(10.0, -(double)(1 + i / N_NEAR_PI_EACH));
    i -= 12 * N_NEAR_PI_EACH;
    if (i < N_PI) {
        *at_pi = 1;
        return AXXB_PI;
    }
    i -= N_PI;
    *at_pi = listed_angles[i / N_LISTED_EACH] == AXXB_PI;
    return listed_angles[i / N_LISTED_EACH];
}

#define N_SWEEP (N_LOG + N_UNIFORM + 12 * N_NEAR_PI_EACH + N_PI + (int)N_LISTED * N_LISTED_EACH)

START_TEST(test_roundtrip_sweep) {
    double worst_abs = 0.0, worst_rel = 0.0, worst_orth = 0.0, worst_R = 0.0;
    int i, n = 0;
    ck_assert_int_ge(N_SWEEP, 10000);
    for (i = 0; i < N_SWEEP; i++) {
        double r[3], s[3], R[3][3], S[3][3], e, angle;
        int at_pi;
        angle = sweep_angle(i, &at_pi);
        scaled_axis(r, angle);
        axxb__rot_from_rvec(R, r);
        axxb__rvec_from_rot(s, AXXB__C3(R));
        e = max_diff_v(s, r, 1.0);
        if (at_pi) {
            /* either sign is the same rotation; the matrices must agree */
            double f = max_diff_v(s, r, -1.0);
            if (f < e) e = f;
            axxb__rot_from_rvec(S, s);
            if (tu_mat3_maxdiff(AXXB__C3(S), AXXB__C3(R)) > worst_R)
                worst_R = tu_mat3_maxdiff(AXXB__C3(S), AXXB__C3(R));
            ck_assert_double_le(tu_mat3_maxdiff(AXXB__C3(S), AXXB__C3(R)), 2e-15);
        }
        ck_assert_msg(e <= 1e-12, "round trip at angle %.17g: error %g", angle, e);
        if (e > worst_abs) worst_abs = e;
        if (angle > 0.0 && angle < 0.1 && e / angle > worst_rel) worst_rel = e / angle;
        ck_assert_double_le(axxb__orthonormality_error(AXXB__C3(R)), 1e-15);
        ck_assert_double_eq_tol(axxb__mat3_det(AXXB__C3(R)), 1.0, 1e-15);
        if (axxb__orthonormality_error(AXXB__C3(R)) > worst_orth)
            worst_orth = axxb__orthonormality_error(AXXB__C3(R));
        n++;
    }
    printf("rodrigues sweep: %d rotations, worst |dr| %.3g rad, worst relative (small "
           "angles) %.3g, worst |R^T R - I| %.3g, worst |dR| at pi %.3g\n",
           n, worst_abs, worst_rel, worst_orth, worst_R);
    /* far inside the 1e-12 asked for: the conversion is exact to rounding */
    ck_assert_double_le(worst_abs, 2e-15);
    /* small rotation vectors come back to relative rounding, not just absolute */
    ck_assert_double_le(worst_rel, 1e-15);
}
END_TEST

/* ---- exp ---------------------------------------------------------------------------- */

/* exp([r]x) by its Taylor series: an independent reference for |r| <= 1. */
static void exp_series(double E[3][3], const double r[3]) {
    double K[3][3] = {{0, -r[2], r[1]}, {r[2], 0, -r[0]}, {-r[1], r[0], 0}};
    double P[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    int n, i, j;
    memcpy(E, P, sizeof P);
    for (n = 1; n < 30; n++) {
        axxb__mat3_mul(P, AXXB__C3(P), AXXB__C3(K));
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) {
                P[i][j] /= (double)n;
                E[i][j] += P[i][j];
            }
    }
}

START_TEST(test_exp_vs_series) {
    double r[3], R[3][3], E[3][3];
    int k;
    for (k = 0; k < 2000; k++) {
        scaled_axis(r, k < 1000 ? pow(10.0, tu_uniform(&g_rng, -16.0, -2.0))
                                : tu_uniform(&g_rng, 0.0, 1.0));
        axxb__rot_from_rvec(R, r);
        exp_series(E, r);
        ck_assert_double_le(tu_mat3_maxdiff(AXXB__C3(R), AXXB__C3(E)), 1e-15);
    }
}
END_TEST

START_TEST(test_exp_known) {
    double z90[3] = {0, 0, AXXB_PI / 2}, x180[3] = {AXXB_PI, 0, 0}, zero[3] = {0, 0, 0};
    double Rz[3][3] = {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}}, Rx[3][3] = {{1, 0, 0}, {0, -1, 0}, {0, 0, -1}};
    double I[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, R[3][3];
    axxb__rot_from_rvec(R, z90);
    ck_assert_double_le(tu_mat3_maxdiff(AXXB__C3(R), AXXB__C3(Rz)), 3e-16);
    axxb__rot_from_rvec(R, x180);
    ck_assert_double_le(tu_mat3_maxdiff(AXXB__C3(R), AXXB__C3(Rx)), 3e-16);
    axxb__rot_from_rvec(R, zero);
    ck_assert(memcmp(R, I, sizeof R) == 0);
}
END_TEST

START_TEST(test_exp_composes_and_wraps) {
    double k3[3], a[3], b[3], ab[3], Ra[3][3], Rb[3][3], Rab[3][3], P[3][3];
    double big[3] = {1e200, -3e199, 7e199}, R[3][3];
    int n, i;
    for (n = 0; n < 500; n++) {
        double x = tu_uniform(&g_rng, -3.0, 3.0), y = tu_uniform(&g_rng, -3.0, 3.0);
        tu_unit3(&g_rng, k3);
        for (i = 0; i < 3; i++) {
            a[i] = x * k3[i];
            b[i] = y * k3[i];
            ab[i] = (x + y) * k3[i];
        }
        axxb__rot_from_rvec(Ra, a);
        axxb__rot_from_rvec(Rb, b);
        axxb__rot_from_rvec(Rab, ab);
        axxb__mat3_mul(P, AXXB__C3(Ra), AXXB__C3(Rb));
        ck_assert_double_le(tu_mat3_maxdiff(AXXB__C3(P), AXXB__C3(Rab)), 2e-15);
        /* a full turn more is the same rotation */
        for (i = 0; i < 3; i++) ab[i] = (x + 2.0 * AXXB_PI) * k3[i];
        axxb__rot_from_rvec(Rab, ab);
        ck_assert_double_le(tu_mat3_maxdiff(AXXB__C3(Ra), AXXB__C3(Rab)), 4e-15);
    }
    /* huge but finite: no overflow, still a rotation */
    axxb__rot_from_rvec(R, big);
    ck_assert_double_le(axxb__orthonormality_error(AXXB__C3(R)), 1e-15);
    ck_assert_double_eq_tol(axxb__mat3_det(AXXB__C3(R)), 1.0, 1e-15);
}
END_TEST

START_TEST(test_exp_alias) {
    double R[3][3], S[3][3], r[3] = {0.3, -0.2, 0.9};
    axxb__rot_from_rvec(S, r);
    /* r is the first row of R itself */
    memcpy(R[0], r, sizeof r);
    axxb__rot_from_rvec(R, R[0]);
    ck_assert(memcmp(R, S, sizeof R) == 0);
}
END_TEST

/* ---- log, angle, axis ----------------------------------------------------------------- */

START_TEST(test_log_exact_half_turns) {
    double Rx[3][3] = {{1, 0, 0}, {0, -1, 0}, {0, 0, -1}};
    double Ryz[3][3] = {{-1, 0, 0}, {0, 0, 1}, {0, 1, 0}};
    double Ryz2[3][3] = {{-1, 0, 0}, {0, 0, -1}, {0, -1, 0}};
    double r[3], h = sqrt(0.5) * AXXB_PI;
    double ex[3] = {AXXB_PI, 0, 0}, eyz[3] = {0, h, h}, eyz2[3] = {0, h, -h};
    axxb__rvec_from_rot(r, AXXB__C3(Rx));
    ck_assert_double_le(fmin(max_diff_v(r, ex, 1.0), max_diff_v(r, ex, -1.0)), 1e-15);
    axxb__rvec_from_rot(r, AXXB__C3(Ryz));
    ck_assert_double_le(fmin(max_diff_v(r, eyz, 1.0), max_diff_v(r, eyz, -1.0)), 1e-15);
    axxb__rvec_from_rot(r, AXXB__C3(Ryz2));
    ck_assert_double_le(fmin(max_diff_v(r, eyz2, 1.0), max_diff_v(r, eyz2, -1.0)), 1e-15);
    ck_assert_double_eq_tol(axxb__rot_angle(AXXB__C3(Ryz2)), AXXB_PI, 1e-15);
}
END_TEST

START_TEST(test_log_alias) {
    double R[3][3], r[3], w[3] = {-1.0, 2.0, 0.5};
    int k;
    for (k = 0; k < 2; k++) {
        if (k == 1) w[0] = -2.5; /* cos < 0: the symmetric branch */
        axxb__rot_from_rvec(R, w);
        axxb__rvec_from_rot(r, AXXB__C3(R));
        axxb__rvec_from_rot(R[1], AXXB__C3(R));
        ck_assert(memcmp(R[1], r, sizeof r) == 0);
    }
}
END_TEST

START_TEST(test_angle_near_zero) {
    static const double angles[] = {1e-300, 1e-200, 1e-100, 1e-15, 1e-12, 1e-9, 1e-6, 1e-3};
    double r[3], R[3][3], I[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    int i, k;
    ck_assert_double_eq(axxb__rot_angle(AXXB__C3(I)), 0.0);
    for (i = 0; i < (int)(sizeof angles / sizeof angles[0]); i++)
        for (k = 0; k < 100; k++) {
            double t;
            scaled_axis(r, angles[i]);
            axxb__rot_from_rvec(R, r);
            t = axxb__rot_angle(AXXB__C3(R));
            ck_assert_double_eq_tol(t / axxb__norm3(r), 1.0, 1e-9);
            ck_assert_double_eq_tol(t / axxb__norm3(r), 1.0, 1e-15);
        }
}
END_TEST

START_TEST(test_angle_near_pi) {
    double r[3], R[3][3];
    int k, n;
    for (k = 1; k <= 15; k++)
        for (n = 0; n < 100; n++) {
            double want = AXXB_PI - pow(10.0, -(double)k);
            scaled_axis(r, want);
            axxb__rot_from_rvec(R, r);
            ck_assert_double_eq_tol(axxb__rot_angle(AXXB__C3(R)), axxb__norm3(r), 2e-15);
        }
    scaled_axis(r, AXXB_PI);
    axxb__rot_from_rvec(R, r);
    ck_assert_double_eq_tol(axxb__rot_angle(AXXB__C3(R)), AXXB_PI, 1e-15);
    ck_assert_double_le(axxb__rot_angle(AXXB__C3(R)), AXXB_PI);
}
END_TEST

START_TEST(test_axis_angle) {
    static const double angles[] = {1e-320, 1e-300, 1e-12, 1e-3, 1.0, 2.0, AXXB_PI - 1e-12};
    double r[3], k3[3], axis[3], R[3][3], I[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    double angle;
    int i, n, j;
    /* exactly zero: no axis */
    axxb__rot_axis_angle(axis, &angle, AXXB__C3(I));
    ck_assert_double_eq(angle, 0.0);
    for (j = 0; j < 3; j++) ck_assert_double_eq(axis[j], 0.0);
    /* any angle above zero: a unit axis, the right one (even for subnormal angles) */
    for (i = 0; i < (int)(sizeof angles / sizeof angles[0]); i++)
        for (n = 0; n < 100; n++) {
            tu_unit3(&g_rng, k3);
            for (j = 0; j < 3; j++) r[j] = angles[i] * k3[j];
            axxb__rot_from_rvec(R, r);
            axxb__rot_axis_angle(axis, &angle, AXXB__C3(R));
            ck_assert_double_gt(angle, 0.0);
            ck_assert_double_eq_tol(axxb__norm3(axis), 1.0, 1e-15);
            /* subnormal angles have only a few bits to give the axis */
            ck_assert_double_le(max_diff_v(axis, k3, 1.0), angles[i] < 1e-307 ? 1e-2 : 1e-14);
            ck_assert_double_eq_tol(angle / angles[i], 1.0, angles[i] < 1e-307 ? 1e-2 : 1e-14);
        }
    /* pi: either sign */
    for (n = 0; n < 100; n++) {
        tu_unit3(&g_rng, k3);
        for (j = 0; j < 3; j++) r[j] = AXXB_PI * k3[j];
        axxb__rot_from_rvec(R, r);
        axxb__rot_axis_angle(axis, &angle, AXXB__C3(R));
        ck_assert_double_le(fmin(max_diff_v(axis, k3, 1.0), max_diff_v(axis, k3, -1.0)), 1e-15);
        ck_assert_double_eq_tol(angle, AXXB_PI, 1e-15);
    }
}
END_TEST

START_TEST(test_axis_angle_alias) {
    double R[3][3], S[3][3], axis[3], angle, w[3] = {0.1, 0.7, -0.4};
    int k;
    for (k = 0; k < 2; k++) {
        if (k == 1) w[1] = 2.9; /* cos < 0 */
        axxb__rot_from_rvec(R, w);
        memcpy(S, R, sizeof S);
        axxb__rot_axis_angle(axis, &angle, AXXB__C3(R));
        /* the axis overwrites row 0 and the angle an entry of row 1 of R itself */
        axxb__rot_axis_angle(S[0], &S[1][1], AXXB__C3(S));
        ck_assert(memcmp(S[0], axis, sizeof axis) == 0);
        ck_assert_double_eq(S[1][1], angle);
    }
}
END_TEST

/* ---- public ---------------------------------------------------------------------------- */

START_TEST(test_tf_rvec) {
    axxb_tf T, U, keep;
    double t[3] = {1.0, -2.0, 0.25}, rv[3] = {0.2, -0.4, 1.1}, t2[3], rv2[3];
    int i, j;
    ck_assert_int_eq(axxb_tf_from_rvec(&T, t, rv), AXXB_OK);
    ck_assert_int_eq(axxb_tf_check(&T, 1e-15), AXXB_OK);
    for (i = 0; i < 3; i++) {
        ck_assert_double_eq(T.m[i][3], t[i]);
        ck_assert_double_eq(T.m[3][i], 0.0);
    }
    ck_assert_double_eq(T.m[3][3], 1.0);
    axxb_tf_to_rvec(t2, rv2, &T);
    for (i = 0; i < 3; i++) {
        ck_assert_double_eq(t2[i], t[i]);
        ck_assert_double_eq_tol(rv2[i], rv[i], 1e-15);
    }
    ck_assert_double_eq_tol(axxb_tf_rotation_angle(&T), axxb__norm3(rv), 1e-15);

    /* nonfinite in either input: NONFINITE, T untouched */
    for (j = 0; j < 6; j++) {
        double tt[3], rr[3];
        memcpy(tt, t, sizeof tt);
        memcpy(rr, rv, sizeof rr);
        if (j < 3)
            rr[j] = (j == 1) ? INFINITY : NAN;
        else
            tt[j - 3] = (j == 4) ? -INFINITY : NAN;
        keep = T;
        ck_assert_int_eq(axxb_tf_from_rvec(&T, tt, rr), AXXB_ERR_NONFINITE);
        ck_assert(memcmp(&T, &keep, sizeof T) == 0);
    }

    /* longer than AXXB_MAX_ROTATION_VECTOR (and squares that overflow): refused, T
     * untouched; at the limit, a rotation by its angle modulo 2 pi */
    for (j = 0; j < 4; j++) {
        static const double too_long[4][3] = {
            {1e6, 1e3, 0.0}, {0.0, -7.1e5, 7.1e5}, {1e300, 0.0, 0.0}, {-1e200, 1e200, 1e200}};
        keep = T;
        ck_assert_int_eq(axxb_tf_from_rvec(&T, t, too_long[j]), AXXB_ERR_LONG_ROTATION_VECTOR);
        ck_assert(memcmp(&T, &keep, sizeof T) == 0);
    }
    {
        const double turns[3] = {0.0, 0.0, 1e5 * 2.0 * AXXB_PI + 0.25}, quarter[3] = {0, 0, 0.25};
        ck_assert_int_eq(axxb_tf_from_rvec(&U, t, turns), AXXB_OK);
        ck_assert_int_eq(axxb_tf_from_rvec(&keep, t, quarter), AXXB_OK);
        double rot, trans;
        axxb_tf_distance(&rot, &trans, &U, &keep);
        ck_assert_double_le(rot, 1e-10); /* 2 pi 1e5 carries an ulp of 1.5e-11 */
    }

    /* aliasing: inputs taken from T's own rows, outputs written into them */
    U = T;
    U.m[3][0] = 0.3; /* the bottom row as a scratch rvec (overwritten by the result) */
    U.m[3][1] = 0.1;
    U.m[3][2] = -0.2;
    ck_assert_int_eq(axxb_tf_from_rvec(&keep, U.m[0], U.m[3]), AXXB_OK);
    ck_assert_int_eq(axxb_tf_from_rvec(&U, U.m[0], U.m[3]), AXXB_OK);
    ck_assert(memcmp(&U, &keep, sizeof U) == 0);
    axxb_tf_to_rvec(t2, rv2, &T);
    U = T;
    axxb_tf_to_rvec(U.m[1], U.m[0], &U);
    ck_assert(memcmp(U.m[1], t2, sizeof t2) == 0);
    ck_assert(memcmp(U.m[0], rv2, sizeof rv2) == 0);
}
END_TEST

START_TEST(test_tf_rvec_random) {
    axxb_tf T, U;
    double t[3], rv[3];
    int k;
    for (k = 0; k < 1000; k++) {
        tu_random_tf(&g_rng, &T, 0.0, AXXB_PI, 5.0);
        axxb_tf_to_rvec(t, rv, &T);
        ck_assert_double_le(axxb__norm3(rv), AXXB_PI);
        ck_assert_int_eq(axxb_tf_from_rvec(&U, t, rv), AXXB_OK);
        ck_assert_double_le(tu_tf_maxdiff(&T, &U), 2e-15);
    }
}
END_TEST

#ifndef NDEBUG
START_TEST(test_null_from_rvec) {
    axxb_tf T;
    double z[3] = {0, 0, 0};
    tu_quiet_stderr();
    (void)axxb_tf_from_rvec(&T, z, NULL);
}
END_TEST

START_TEST(test_null_to_rvec) {
    axxb_tf T;
    double z[3];
    tu_quiet_stderr();
    axxb_tf_identity(&T);
    axxb_tf_to_rvec(NULL, z, &T);
}
END_TEST

START_TEST(test_null_rotation_angle) {
    tu_quiet_stderr();
    (void)axxb_tf_rotation_angle(NULL);
}
END_TEST
#endif

Suite *rodrigues_suite(void) {
    Suite *s = suite_create("rodrigues");
    TCase *tc = tcase_create("core");
    g_seed = tu_seed("rodrigues");
    tcase_add_checked_fixture(tc, setup, NULL);
    tcase_add_test(tc, test_roundtrip_sweep);
    tcase_add_test(tc, test_exp_vs_series);
    tcase_add_test(tc, test_exp_known);
    tcase_add_test(tc, test_exp_composes_and_wraps);
    tcase_add_test(tc, test_exp_alias);
    tcase_add_test(tc, test_log_exact_half_turns);
    tcase_add_test(tc, test_log_alias);
    tcase_add_test(tc, test_angle_near_zero);
    tcase_add_test(tc, test_angle_near_pi);
    tcase_add_test(tc, test_axis_angle);
    tcase_add_test(tc, test_axis_angle_alias);
    tcase_add_test(tc, test_tf_rvec);
    tcase_add_test(tc, test_tf_rvec_random);
    suite_add_tcase(s, tc);
#ifndef NDEBUG
    if (tu_can_fork()) {
        tc = tcase_create("contract");
        tcase_add_test_raise_signal(tc, test_null_from_rvec, SIGABRT);
        tcase_add_test_raise_signal(tc, test_null_to_rvec, SIGABRT);
        tcase_add_test_raise_signal(tc, test_null_rotation_angle, SIGABRT);
        suite_add_tcase(s, tc);
    }
#endif
    return s;
}
