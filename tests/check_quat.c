/* check_quat.c -- unit quaternions (qx, qy, qz, qw) <-> rigid transforms. */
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


static const double zero_t[3] = {0.0, 0.0, 0.0};

static double max_diff4(const double a[4], const double b[4], double sign) {
    double m = 0.0;
    int i;
    for (i = 0; i < 4; i++)
        if (fabs(a[i] - sign * b[i]) > m) m = fabs(a[i] - sign * b[i]);
    return m;
}

static void random_quat(double q[4]) {
    double n = 0.0;
    int i;
    for (i = 0; i < 4; i++) {
        q[i] = tu_gauss(&g_rng);
        n += q[i] * q[i];
    }
    n = sqrt(n);
    for (i = 0; i < 4; i++) q[i] /= n;
}

static void set_rot(axxb_tf *T, const double R[3][3]) {
    int i, j;
    axxb_tf_identity(T);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) T->m[i][j] = R[i][j];
}

START_TEST(test_known) {
    double s45 = sqrt(0.5);
    double qi[4] = {0, 0, 0, 1}, qz[4] = {0, 0, s45, s45}, qx[4] = {1, 0, 0, 0};
    double Rz[3][3] = {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}};
    double Rx[3][3] = {{1, 0, 0}, {0, -1, 0}, {0, 0, -1}};
    axxb_tf T, I, E;
    axxb_tf_identity(&I);
    ck_assert_int_eq(axxb_tf_from_quat(&T, zero_t, qi, 0.0), AXXB_OK);
    ck_assert(memcmp(&T, &I, sizeof T) == 0);
    ck_assert_int_eq(axxb_tf_from_quat(&T, zero_t, qz, 1e-15), AXXB_OK);
    set_rot(&E, AXXB__C3(Rz));
    ck_assert_double_le(tu_tf_maxdiff(&T, &E), 4e-16);
    ck_assert_int_eq(axxb_tf_from_quat(&T, zero_t, qx, 0.0), AXXB_OK);
    set_rot(&E, AXXB__C3(Rx));
    ck_assert(memcmp(&T, &E, sizeof T) == 0);
}
END_TEST

/* Rotation about z by 90 degrees: rvec (0, 0, pi/2) and q = (0, 0, sin 45, cos 45). */
START_TEST(test_agrees_with_rvec) {
    double rv[3] = {0, 0, AXXB_PI / 2}, t[3] = {0.1, 0.2, 0.3}, q[4], t2[3], s45 = sqrt(0.5);
    double want[4] = {0, 0, s45, s45};
    axxb_tf A, B;
    int k, i;
    ck_assert_int_eq(axxb_tf_from_rvec(&A, t, rv), AXXB_OK);
    axxb_tf_to_quat(t2, q, &A);
    ck_assert_double_le(max_diff4(q, want, 1.0), 2e-16);
    ck_assert(memcmp(t2, t, sizeof t) == 0);
    ck_assert_int_eq(axxb_tf_from_quat(&B, t, want, 1e-15), AXXB_OK);
    ck_assert_double_le(tu_tf_maxdiff(&A, &B), 4e-16);
    /* random: q = (k sin(t/2), cos(t/2)) is the rvec t k */
    for (k = 0; k < 1000; k++) {
        double axis[3], angle = tu_uniform(&g_rng, 0.0, AXXB_PI);
        tu_unit3(&g_rng, axis);
        for (i = 0; i < 3; i++) {
            rv[i] = angle * axis[i];
            q[i] = sin(0.5 * angle) * axis[i];
        }
        q[3] = cos(0.5 * angle);
        ck_assert_int_eq(axxb_tf_from_rvec(&A, t, rv), AXXB_OK);
        ck_assert_int_eq(axxb_tf_from_quat(&B, t, q, 1e-12), AXXB_OK);
        ck_assert_double_le(tu_tf_maxdiff(&A, &B), 2e-15);
        axxb_tf_to_quat(t2, want, &A);
        ck_assert_double_le(max_diff4(want, q, 1.0), 2e-15);
    }
}
END_TEST

START_TEST(test_q_and_minus_q) {
    double q[4], m[4], t[3] = {1, 2, 3};
    axxb_tf A, B;
    int k, i;
    for (k = 0; k < 500; k++) {
        random_quat(q);
        for (i = 0; i < 4; i++) m[i] = -q[i];
        ck_assert_int_eq(axxb_tf_from_quat(&A, t, q, 1e-12), AXXB_OK);
        ck_assert_int_eq(axxb_tf_from_quat(&B, t, m, 1e-12), AXXB_OK);
        /* R is even in q: the two are bit for bit the same */
        ck_assert(memcmp(&A, &B, sizeof A) == 0);
    }
}
END_TEST

START_TEST(test_roundtrip) {
    double q[4], q2[4], t[3], t2[3];
    axxb_tf T, U;
    int k;
    for (k = 0; k < 2000; k++) {
        /* quaternion -> T -> quaternion: the same, up to the sign rule */
        random_quat(q);
        if (k < 200) { /* near half turns: qw ~ 0, where sqrt(1 + trace) fails */
            q[3] = (k % 2 ? 1.0 : -1.0) * pow(10.0, -(double)(k % 16));
            random_quat(q2);
            q[0] = q2[0];
            q[1] = q2[1];
            q[2] = q2[2];
            {
                double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
                int i;
                for (i = 0; i < 4; i++) q[i] /= n;
            }
        }
        t[0] = tu_uniform(&g_rng, -5, 5);
        t[1] = tu_uniform(&g_rng, -5, 5);
        t[2] = tu_uniform(&g_rng, -5, 5);
        ck_assert_int_eq(axxb_tf_from_quat(&T, t, q, 1e-12), AXXB_OK);
        ck_assert_int_eq(axxb_tf_check(&T, 1e-15), AXXB_OK);
        axxb_tf_to_quat(t2, q2, &T);
        ck_assert(memcmp(t2, t, sizeof t) == 0);
        ck_assert_double_ge(q2[3], 0.0);
        ck_assert_double_le(fmin(max_diff4(q2, q, 1.0), max_diff4(q2, q, -1.0)), 2e-15);
        if (q[3] > 1e-12) ck_assert_double_le(max_diff4(q2, q, 1.0), 2e-15);
        if (q[3] < -1e-12) ck_assert_double_le(max_diff4(q2, q, -1.0), 2e-15);
        /* T -> quaternion -> T */
        tu_random_tf(&g_rng, &T, 0.0, AXXB_PI, 5.0);
        axxb_tf_to_quat(t2, q2, &T);
        ck_assert_double_eq_tol(q2[0] * q2[0] + q2[1] * q2[1] + q2[2] * q2[2] + q2[3] * q2[3],
                                1.0, 1e-15);
        ck_assert_int_eq(axxb_tf_from_quat(&U, t2, q2, 1e-15), AXXB_OK);
        ck_assert_double_le(tu_tf_maxdiff(&T, &U), 2e-15);
    }
}
END_TEST

/* qw == 0: both q and -q have qw >= 0, so the first nonzero of qx, qy, qz is made
 * positive. Exact half-turn matrices give qw exactly 0. */
START_TEST(test_sign_rule_half_turns) {
    double h = sqrt(0.5);
    double R1[3][3] = {{1, 0, 0}, {0, -1, 0}, {0, 0, -1}};   /* about x */
    double R2[3][3] = {{-1, 0, 0}, {0, 1, 0}, {0, 0, -1}};   /* about y */
    double R3[3][3] = {{-1, 0, 0}, {0, -1, 0}, {0, 0, 1}};   /* about z */
    double R4[3][3] = {{-1, 0, 0}, {0, 0, -1}, {0, -1, 0}};  /* about (0, 1, -1) */
    double R5[3][3] = {{0, -1, 0}, {-1, 0, 0}, {0, 0, -1}};  /* about (1, -1, 0) */
    double w1[4] = {1, 0, 0, 0}, w2[4] = {0, 1, 0, 0}, w3[4] = {0, 0, 1, 0};
    double w4[4] = {0, h, -h, 0}, w5[4] = {h, -h, 0, 0};
    const double(*Rs[5])[3] = {AXXB__C3(R1), AXXB__C3(R2), AXXB__C3(R3), AXXB__C3(R4),
                               AXXB__C3(R5)};
    const double *ws[5] = {w1, w2, w3, w4, w5};
    double t[3], q[4];
    axxb_tf T;
    int k;
    for (k = 0; k < 5; k++) {
        set_rot(&T, Rs[k]);
        ck_assert_int_eq(axxb_tf_check(&T, 1e-15), AXXB_OK);
        axxb_tf_to_quat(t, q, &T);
        ck_assert_double_le(max_diff4(q, ws[k], 1.0), 2e-16);
        ck_assert(q[3] == 0.0 && !signbit(q[3]));
    }
}
END_TEST

START_TEST(test_non_unit) {
    double q[4], big[4], t[3] = {1, 2, 3}, z[4] = {0, 0, 0, 0}, n;
    axxb_tf T, U, keep;
    int i;
    random_quat(q);
    ck_assert_int_eq(axxb_tf_from_quat(&U, t, q, 1e-12), AXXB_OK);
    /* within tolerance: normalised, the same T */
    for (i = 0; i < 4; i++) big[i] = q[i] * (1.0 + 0.9e-6);
    ck_assert_int_eq(axxb_tf_from_quat(&T, t, big, 1e-6), AXXB_OK);
    ck_assert_double_le(tu_tf_maxdiff(&T, &U), 1e-15);
    ck_assert_int_eq(axxb_tf_check(&T, 1e-15), AXXB_OK);
    for (i = 0; i < 4; i++) big[i] = q[i] * (1.0 - 0.9e-6);
    ck_assert_int_eq(axxb_tf_from_quat(&T, t, big, 1e-6), AXXB_OK);
    ck_assert_double_le(tu_tf_maxdiff(&T, &U), 1e-15);
    /* a tolerance of 0.5 takes a half-length quaternion */
    for (i = 0; i < 4; i++) big[i] = q[i] * 0.6;
    ck_assert_int_eq(axxb_tf_from_quat(&T, t, big, 0.5), AXXB_OK);
    ck_assert_double_le(tu_tf_maxdiff(&T, &U), 1e-15);
    /* beyond: NOT_UNIT, T untouched */
    keep = T;
    for (i = 0; i < 4; i++) big[i] = q[i] * (1.0 + 1.1e-6);
    ck_assert_int_eq(axxb_tf_from_quat(&T, t, big, 1e-6), AXXB_ERR_NOT_UNIT_QUATERNION);
    ck_assert(memcmp(&T, &keep, sizeof T) == 0);
    for (i = 0; i < 4; i++) big[i] = q[i] * (1.0 - 1.1e-6);
    ck_assert_int_eq(axxb_tf_from_quat(&T, t, big, 1e-6), AXXB_ERR_NOT_UNIT_QUATERNION);
    ck_assert(memcmp(&T, &keep, sizeof T) == 0);
    for (i = 0; i < 4; i++) big[i] = q[i] * 2.0;
    ck_assert_int_eq(axxb_tf_from_quat(&T, t, big, AXXB_DEFAULT_QUATERNION_TOL),
                     AXXB_ERR_NOT_UNIT_QUATERNION);
    ck_assert(memcmp(&T, &keep, sizeof T) == 0);
    /* the zero quaternion is never unit, whatever the tolerance */
    ck_assert_int_eq(axxb_tf_from_quat(&T, t, z, 0.5), AXXB_ERR_NOT_UNIT_QUATERNION);
    ck_assert_int_eq(axxb_tf_from_quat(&T, t, z, 2.0), AXXB_ERR_NOT_UNIT_QUATERNION);
    ck_assert(memcmp(&T, &keep, sizeof T) == 0);
    /* huge finite components overflow the norm: not unit, not a crash */
    big[0] = 1e300;
    big[1] = big[2] = 0.0;
    big[3] = 1e300;
    ck_assert_int_eq(axxb_tf_from_quat(&T, t, big, 0.1), AXXB_ERR_NOT_UNIT_QUATERNION);
    ck_assert(memcmp(&T, &keep, sizeof T) == 0);
    /* tolerance 0: only quaternions whose computed norm is exactly 1 */
    n = 0.0;
    ck_assert_int_eq(axxb_tf_from_quat(&T, t, (const double[4]){0, 0, 0, 1}, n), AXXB_OK);
    ck_assert_int_eq(axxb_tf_from_quat(&T, t, (const double[4]){0, 0, 0, 1.0 + DBL_EPSILON}, n),
                     AXXB_ERR_NOT_UNIT_QUATERNION);
}
END_TEST

START_TEST(test_nonfinite) {
    double q[4] = {0, 0, 0, 1}, t[3] = {1, 2, 3}, qq[4], tt[3];
    axxb_tf T, keep;
    int j;
    axxb_tf_identity(&T);
    T.m[0][3] = 42.0;
    keep = T;
    for (j = 0; j < 7; j++) {
        memcpy(qq, q, sizeof qq);
        memcpy(tt, t, sizeof tt);
        if (j < 4)
            qq[j] = (j % 2) ? NAN : INFINITY;
        else
            tt[j - 4] = (j % 2) ? -INFINITY : NAN;
        ck_assert_int_eq(axxb_tf_from_quat(&T, tt, qq, 1e-6), AXXB_ERR_NONFINITE);
        ck_assert(memcmp(&T, &keep, sizeof T) == 0);
    }
    /* NaN wins over non-unit */
    qq[0] = 5.0;
    qq[1] = NAN;
    qq[2] = 0.0;
    qq[3] = 0.0;
    ck_assert_int_eq(axxb_tf_from_quat(&T, t, qq, 1e-6), AXXB_ERR_NONFINITE);
    ck_assert(memcmp(&T, &keep, sizeof T) == 0);
}
END_TEST

START_TEST(test_alias) {
    axxb_tf T, U, ref;
    double q[4], t[3];
    /* inputs read from T's own rows: t = row 0, q = row 1 (4 numbers) */
    tu_random_tf(&g_rng, &T, 0.0, AXXB_PI, 1.0);
    random_quat(T.m[1]);
    ck_assert_int_eq(axxb_tf_from_quat(&ref, T.m[0], T.m[1], 1e-12), AXXB_OK);
    ck_assert_int_eq(axxb_tf_from_quat(&T, T.m[0], T.m[1], 1e-12), AXXB_OK);
    ck_assert(memcmp(&T, &ref, sizeof T) == 0);
    /* outputs written over T's own rows */
    axxb_tf_to_quat(t, q, &T);
    U = T;
    axxb_tf_to_quat(U.m[2], U.m[0], &U);
    ck_assert(memcmp(U.m[2], t, sizeof t) == 0);
    ck_assert(memcmp(U.m[0], q, sizeof q) == 0);
}
END_TEST

START_TEST(test_to_quat_slightly_off) {
    /* a rotation block within the orthonormality tolerance still gives a unit q */
    axxb_tf T;
    double q[4], t[3];
    int k, i, j;
    for (k = 0; k < 200; k++) {
        tu_random_tf(&g_rng, &T, 0.0, AXXB_PI, 1.0);
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) T.m[i][j] += 1e-7 * tu_uniform(&g_rng, -1.0, 1.0);
        axxb_tf_to_quat(t, q, &T);
        ck_assert_double_eq_tol(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3], 1.0,
                                1e-15);
        ck_assert_double_ge(q[3], 0.0);
    }
}
END_TEST

#ifndef NDEBUG
START_TEST(test_negative_tol) {
    axxb_tf T;
    double q[4] = {0, 0, 0, 1};
    tu_quiet_stderr();
    (void)axxb_tf_from_quat(&T, zero_t, q, -1e-6);
}
END_TEST

START_TEST(test_nan_tol) {
    axxb_tf T;
    double q[4] = {0, 0, 0, 1};
    tu_quiet_stderr();
    (void)axxb_tf_from_quat(&T, zero_t, q, NAN);
}
END_TEST

START_TEST(test_null_from_quat) {
    axxb_tf T;
    tu_quiet_stderr();
    (void)axxb_tf_from_quat(&T, zero_t, NULL, 1e-6);
}
END_TEST

START_TEST(test_null_to_quat) {
    double t[3], q[4];
    tu_quiet_stderr();
    axxb_tf_to_quat(t, q, NULL);
}
END_TEST
#endif

Suite *quat_suite(void) {
    Suite *s = suite_create("quat");
    TCase *tc = tcase_create("core");
    g_seed = tu_seed("quat");
    tcase_add_checked_fixture(tc, setup, NULL);
    tcase_add_test(tc, test_known);
    tcase_add_test(tc, test_agrees_with_rvec);
    tcase_add_test(tc, test_q_and_minus_q);
    tcase_add_test(tc, test_roundtrip);
    tcase_add_test(tc, test_sign_rule_half_turns);
    tcase_add_test(tc, test_non_unit);
    tcase_add_test(tc, test_nonfinite);
    tcase_add_test(tc, test_alias);
    tcase_add_test(tc, test_to_quat_slightly_off);
    suite_add_tcase(s, tc);
#ifndef NDEBUG
    if (tu_can_fork()) {
        tc = tcase_create("contract");
        tcase_add_test_raise_signal(tc, test_negative_tol, SIGABRT);
        tcase_add_test_raise_signal(tc, test_nan_tol, SIGABRT);
        tcase_add_test_raise_signal(tc, test_null_from_quat, SIGABRT);
        tcase_add_test_raise_signal(tc, test_null_to_quat, SIGABRT);
        suite_add_tcase(s, tc);
    }
#endif
    return s;
}
