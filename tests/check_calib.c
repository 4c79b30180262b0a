/* The calibrator end to end: recovery, mounts, modes, bad data, determinism, misuse. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "internal.h"
#include "testutil.h"

#define DEG (AXXB_PI / 180.0)
#define N_SAMPLES 60

typedef tu_stream stream;

static void make_stream(stream *s, axxb_mount mount, uint64_t seed) {
    tu_scattered_stream(s, mount, N_SAMPLES, seed);
}

static void init_with(axxb_calib *c, axxb_mount mount, axxb_mode mode) {
    axxb_config cfg;
    axxb_config_default(&cfg);
    cfg.mount = mount;
    cfg.mode = mode;
    ck_assert_int_eq(axxb_init(c, &cfg), AXXB_OK);
}

/* Every calibration the stream produces is X, to 1e-9 rad and 1e-9 m. */
static void expect_recovery(axxb_mount mount, axxb_mode mode, uint64_t seed) {
    static stream s;
    static axxb_calib c;
    axxb_result r;
    int i, made = 0;
    make_stream(&s, mount, seed);
    init_with(&c, mount, mode);
    for (i = 0; i < N_SAMPLES; i++) {
        ck_assert_int_eq(axxb_push(&c, &s.T_bg[i], &s.T_ct[i], &r), AXXB_OK);
        ck_assert_uint_eq(r.sample, (uint64_t)i + 1);
        if (r.calibrated) {
            double rot, trans;
            tu_tf_error(&r.estimate.X, &s.X, &rot, &trans);
            ck_assert_double_le(rot, 1e-9);
            ck_assert_double_le(trans, 1e-9);
            ck_assert_int_eq(r.estimate.status, AXXB_OK);
            ck_assert_uint_eq(r.estimate.sample, (uint64_t)i + 1);
            made++;
        }
    }
    ck_assert_int_ge(made, mode == AXXB_MODE_TRADITIONAL ? N_SAMPLES - 5 : 5);
    ck_assert_uint_eq(r.estimate.calibrations, (uint64_t)made);
}

START_TEST(test_recovers_x_eye_in_hand_paper) { expect_recovery(AXXB_EYE_IN_HAND, AXXB_MODE_PAPER, 101); }
END_TEST
START_TEST(test_recovers_x_eye_to_hand_paper) { expect_recovery(AXXB_EYE_TO_HAND, AXXB_MODE_PAPER, 102); }
END_TEST
START_TEST(test_recovers_x_eye_in_hand_traditional) {
    expect_recovery(AXXB_EYE_IN_HAND, AXXB_MODE_TRADITIONAL, 103);
}
END_TEST
START_TEST(test_recovers_x_eye_to_hand_traditional) {
    expect_recovery(AXXB_EYE_TO_HAND, AXXB_MODE_TRADITIONAL, 104);
}
END_TEST
START_TEST(test_recovers_x_eye_in_hand_fused) { expect_recovery(AXXB_EYE_IN_HAND, AXXB_MODE_FUSED, 111); }
END_TEST
START_TEST(test_recovers_x_eye_to_hand_fused) { expect_recovery(AXXB_EYE_TO_HAND, AXXB_MODE_FUSED, 112); }
END_TEST

/* Fused mode: the first samples wait as pending until the gate can vote on them;
 * the first estimate comes with its covariance, and from then on every accepted
 * sample calibrates again. */
START_TEST(test_fused_reports_covariance) {
    static stream s;
    static axxb_calib c;
    axxb_result r;
    int i, made;
    make_stream(&s, AXXB_EYE_IN_HAND, 113);
    init_with(&c, AXXB_EYE_IN_HAND, AXXB_MODE_FUSED);
    ck_assert_int_eq(axxb_push(&c, &s.T_bg[0], &s.T_ct[0], &r), AXXB_OK);
    ck_assert_int_eq(r.outcome, AXXB_OUTCOME_PENDING);
    for (i = 1; r.estimate.status == AXXB_ERR_TOO_FEW_MOTIONS; i++) {
        ck_assert_int_lt(i, N_SAMPLES);
        ck_assert_int_eq(axxb_push(&c, &s.T_bg[i], &s.T_ct[i], &r), AXXB_OK);
        ck_assert(r.outcome == AXXB_OUTCOME_PENDING || r.outcome == AXXB_OUTCOME_ACCUMULATED ||
                  r.outcome == AXXB_OUTCOME_CALIBRATED);
    }
    ck_assert_int_eq(r.estimate.status, AXXB_OK);
    ck_assert_uint_ge(r.estimate.samples_accepted, 3);
    ck_assert(r.estimate.sigma_rot_rad >= 0.0 && r.estimate.sigma_rot_rad < 1e-6);
    ck_assert(r.estimate.cov[0][0] >= 0.0 && r.estimate.cov[5][5] >= 0.0);
    ck_assert_double_eq(r.estimate.pair_conditioning, 0.0);
    /* then a solve when due (5% more samples), the others accumulated; axxb_refresh at
     * the end makes the estimate count every sample */
    for (made = 0; i < N_SAMPLES; i++) {
        ck_assert_int_eq(axxb_push(&c, &s.T_bg[i], &s.T_ct[i], &r), AXXB_OK);
        ck_assert(r.outcome == AXXB_OUTCOME_CALIBRATED || r.outcome == AXXB_OUTCOME_ACCUMULATED);
        made += r.outcome == AXXB_OUTCOME_CALIBRATED;
    }
    ck_assert_int_ge(made, 3);
    ck_assert_int_eq(axxb_refresh(&c), AXXB_OK);
    ck_assert_int_eq(axxb_estimate_get(&c, &r.estimate), AXXB_OK);
    ck_assert_uint_eq(r.estimate.sample, N_SAMPLES);
    ck_assert_uint_eq(r.estimate.samples_accepted + r.estimate.pending_dropped, N_SAMPLES);
    ck_assert_int_eq(axxb_refresh(&c), AXXB_OK); /* nothing new: no solve */
    {
        axxb_estimate again;
        (void)axxb_estimate_get(&c, &again);
        ck_assert_uint_eq(again.calibrations, r.estimate.calibrations);
    }
}
END_TEST

/* The same stream in millimetres: X's translation x1000, its rotation the same. */
START_TEST(test_fused_is_unit_invariant) {
    static stream s;
    static axxb_calib m, mm;
    axxb_config cfg;
    axxb_result rm, rmm;
    int i, j;
    tu_rng g;
    make_stream(&s, AXXB_EYE_TO_HAND, 114);
    tu_rng_init(&g, 115);
    init_with(&m, AXXB_EYE_TO_HAND, AXXB_MODE_FUSED);
    axxb_config_default(&cfg);
    cfg.mount = AXXB_EYE_TO_HAND;
    cfg.mode = AXXB_MODE_FUSED;
    cfg.max_translation_m *= 1000.0; /* d is a length: it changes unit with the data */
    ck_assert_int_eq(axxb_init(&mm, &cfg), AXXB_OK);
    for (i = 0; i < N_SAMPLES; i++) {
        axxb_tf a = s.T_bg[i], b = s.T_ct[i];
        /* noise, so the solve has residuals to weigh (in rotation too: with exact
         * rotations the rotation weight is rounding, and so are the sigmas' digits) */
        tu_perturb(&g, &b, 1e-3, 1e-3);
        ck_assert_int_eq(axxb_push(&m, &a, &b, &rm), AXXB_OK);
        for (j = 0; j < 3; j++) a.m[j][3] *= 1000.0, b.m[j][3] *= 1000.0;
        ck_assert_int_eq(axxb_push(&mm, &a, &b, &rmm), AXXB_OK);
    }
    tu_expect_unit_scaled(&rm.estimate, &rmm.estimate, 1000.0);
}
END_TEST

/* An eye-in-hand sample whose robot rotation is about the base z axis only, with a
 * random translation: a stream of these leaves the rotation about z undetermined. */
static void single_axis_sample(tu_rng *g, const axxb_tf *X, const axxb_tf *W, axxb_tf *T_bg,
                               axxb_tf *T_ct) {
    const double z[3] = {0, 0, 1};
    double t[3];
    t[0] = tu_uniform(g, -0.3, 0.3);
    t[1] = tu_uniform(g, -0.3, 0.3);
    t[2] = tu_uniform(g, -0.3, 0.3);
    tu_tf_axis_angle(T_bg, z, tu_uniform(g, -3.0, 3.0), t);
    tu_camera_pose(T_ct, AXXB_EYE_IN_HAND, X, W, T_bg);
}

/* Fused mode, rotations about one axis only, the gripper translating across it: its
 * own status, the axis, and all of X but its translation along the axis, exact on
 * exact data and to the noise with the benchmark's (robot 1 mrad / 1 mm, camera 2 mrad
 * / 2 mm). */
/* 60 eye-in-hand single-axis samples (noisy: the benchmark's noise, robot 1 mrad /
 * 1 mm, camera 2 mrad / 2 mm) into a fused calibrator of the mount given; *X the
 * truth; the estimate brought up to date. */
static void run_single_axis(axxb_calib *c, axxb_mount mount, int noisy, axxb_tf *X,
                            axxb_estimate *e) {
    axxb_tf W, T_bg, T_ct;
    axxb_result r;
    tu_rng g;
    int i;
    tu_rng_init(&g, 116);
    tu_random_tf(&g, X, 0.2, 3.0, 0.2);
    tu_random_tf(&g, &W, 0.2, 3.0, 1.0);
    init_with(c, mount, AXXB_MODE_FUSED);
    for (i = 0; i < 60; i++) {
        single_axis_sample(&g, X, &W, &T_bg, &T_ct);
        if (noisy) {
            tu_perturb(&g, &T_bg, 0.001, 0.001);
            tu_perturb(&g, &T_ct, 0.002, 0.002);
        }
        ck_assert_int_eq(axxb_push(c, &T_bg, &T_ct, &r), AXXB_OK);
        ck_assert_int_eq(r.calibrated, 0);
    }
    (void)axxb_refresh(c);
    (void)axxb_estimate_get(c, e);
}

START_TEST(test_fused_single_axis_is_parallel_axes) {
    static axxb_calib c;
    axxb_tf X;
    axxb_estimate e;
    double rot, trans, along;
    int noisy;
    for (noisy = 0; noisy < 2; noisy++) {
        run_single_axis(&c, AXXB_EYE_IN_HAND, noisy, &X, &e);
        ck_assert_double_eq_tol(fabs(e.unobservable_axis[2]), 1.0, noisy ? 1e-4 : 1e-9);
#ifdef AXXB_NO_AXIS_TURN /* the turn is not searched for */
        ck_assert_int_eq(e.status, AXXB_ERR_PARALLEL_AXES);
        continue;
#endif
        ck_assert_int_eq(e.status, AXXB_ERR_NO_AXIS_TRANSLATION);
        along = e.X.m[2][3] - X.m[2][3];
        e.X.m[2][3] = X.m[2][3]; /* the error across the axis (z) only */
        tu_tf_error(&e.X, &X, &rot, &trans);
        printf("calib single axis (%s): rotation error %.3g deg, translation across the axis "
               "%.3g mm, along it %.3g mm (not determined)\n",
               noisy ? "noisy" : "noise-free", rot * 180.0 / AXXB_PI, trans * 1e3, along * 1e3);
        ck_assert_double_le(rot, noisy ? 0.2 * AXXB_PI / 180.0 : 1e-9);
        ck_assert_double_le(trans, noisy ? 0.005 : 1e-9);
    }
}
END_TEST

/* The same stream read with the wrong mount: rotations about one axis agree under any
 * mount, so only the translations can say the data contradict AX = XB, and they do.
 * No part of X is determined then, and no axis is left unobservable (axxb.h: it kept
 * the axis of the solve before the translations were judged). */
START_TEST(test_fused_single_axis_wrong_mount_is_inconsistent) {
    static axxb_calib c;
    axxb_tf X;
    axxb_estimate e;
    run_single_axis(&c, AXXB_EYE_TO_HAND, 1, &X, &e);
#ifdef AXXB_NO_AXIS_TURN /* no turn search, no translation to judge by */
    ck_assert_int_eq(e.status, AXXB_ERR_PARALLEL_AXES);
#else
    ck_assert_int_eq(e.status, AXXB_ERR_INCONSISTENT);
    ck_assert_int_eq(e.contradiction, AXXB_CONTRADICTION_TRANSLATIONS);
    ck_assert(e.unobservable_axis[0] == 0.0 && e.unobservable_axis[1] == 0.0 &&
              e.unobservable_axis[2] == 0.0);
#endif
}
END_TEST

/* Fused mode on samples whose robot rotation is the identity plus noise (1 mrad):
 * translations in 3-D determine X's rotation only; translations along one line
 * determine nothing. The gate, with no motion of 10 deg to test the screw on, tests
 * the rotation angle alone, and the samples are used. */
static void run_translations(int along_a_line, axxb_estimate *e) {
    static axxb_calib c;
    axxb_tf X, W, T_bg, T_ct;
    axxb_result r;
    double dir[3];
    tu_rng g;
    int i, k;
    tu_rng_init(&g, 117 + (uint64_t)along_a_line);
    tu_random_tf(&g, &X, 0.2, 3.0, 0.2);
    tu_random_tf(&g, &W, 0.2, 3.0, 1.0);
    tu_unit3(&g, dir);
    init_with(&c, AXXB_EYE_IN_HAND, AXXB_MODE_FUSED);
    for (i = 0; i < 80; i++) {
        double t[3], s = tu_uniform(&g, -0.3, 0.3), rv[3];
        for (k = 0; k < 3; k++) {
            t[k] = along_a_line ? s * dir[k] : tu_uniform(&g, -0.3, 0.3);
            rv[k] = 1e-3 * tu_gauss(&g);
        }
        ck_assert_int_eq(axxb_tf_from_rvec(&T_bg, t, rv), AXXB_OK);
        tu_camera_pose(&T_ct, AXXB_EYE_IN_HAND, &X, &W, &T_bg);
        tu_perturb(&g, &T_ct, 1e-3, 1e-3);
        ck_assert_int_eq(axxb_push(&c, &T_bg, &T_ct, &r), AXXB_OK);
        ck_assert_int_eq(r.calibrated, 0);
    }
    *e = r.estimate;
    {
        double rot, trans;
        tu_tf_error(&e->X, &X, &rot, &trans);
        if (!along_a_line) ck_assert_double_lt(rot, 2.0 * DEG); /* the determined part */
    }
}

START_TEST(test_fused_pure_translation_is_no_rotation) {
    axxb_estimate e;
    run_translations(0, &e);
    ck_assert_int_eq(e.status, AXXB_ERR_NO_ROTATION);
    ck_assert_uint_ge(e.samples_accepted, 40);
    ck_assert(isinf(e.sigma_trans_m));
    ck_assert_double_lt(e.residual_rot_rad, 3e-3); /* what the spread was judged against */
}
END_TEST

START_TEST(test_fused_translation_along_a_line_is_no_motion) {
    axxb_estimate e;
    run_translations(1, &e);
    ck_assert_int_eq(e.status, AXXB_ERR_NO_MOTION);
    ck_assert_double_lt(e.residual_rot_rad, 3e-3);
}
END_TEST

/* Fused mode, every translation exactly zero (rotations about the camera centre,
 * noise-free): X is determined, its translation 0, and the status says so. The
 * translation noise scale had no length to be relative to, so every solve failed and
 * the estimate stayed too_few_motions, with 30 samples accepted. And every camera
 * translation zero, the robot's not (the target at the camera's centre, X's
 * translation 0.1 m): X is determined too; it was inconsistent, the camera's
 * translations a yardstick of 0. */
START_TEST(test_fused_zero_translations_are_determined) {
    static axxb_calib c;
    axxb_tf X, W, T_bg, T_ct;
    axxb_result r;
    tu_rng g;
    int i, m;
    for (m = 0; m < 3; m++) {
        axxb_mount mount = m == 1 ? AXXB_EYE_TO_HAND : AXXB_EYE_IN_HAND;
        tu_rng_init(&g, 131 + (uint64_t)m);
        tu_random_tf(&g, &X, 0.3, 2.0, 0.0);
        tu_random_tf(&g, &W, 0.3, 2.0, 0.0);
        if (m == 2) X.m[0][3] = 0.02, X.m[1][3] = 0.03, X.m[2][3] = 0.1;
        init_with(&c, mount, AXXB_MODE_FUSED);
        for (i = 0; i < 30; i++) {
            tu_random_tf(&g, &T_bg, 0.3, 2.0, 0.0);
            if (m == 2) { /* the camera's centre, T_bg X's origin, at W's: tq = -Rq tx */
                int a;
                for (a = 0; a < 3; a++)
                    T_bg.m[a][3] = -(T_bg.m[a][0] * X.m[0][3] + T_bg.m[a][1] * X.m[1][3] +
                                     T_bg.m[a][2] * X.m[2][3]);
            }
            tu_camera_pose(&T_ct, mount, &X, &W, &T_bg);
            ck_assert_int_eq(axxb_push(&c, &T_bg, &T_ct, &r), AXXB_OK);
        }
        (void)axxb_refresh(&c);
        (void)axxb_estimate_get(&c, &r.estimate);
        ck_assert_int_eq(r.estimate.status, AXXB_OK);
        ck_assert_double_le(tu_tf_maxdiff(&r.estimate.X, &X), 1e-9);
        ck_assert(isfinite(r.estimate.sigma_rot_rad) && isfinite(r.estimate.sigma_trans_m));
    }
}
END_TEST

/* Fused mode: two samples are too few for anything. */
START_TEST(test_fused_two_samples_are_too_few) {
    static stream s;
    static axxb_calib c;
    axxb_result r;
    make_stream(&s, AXXB_EYE_IN_HAND, 119);
    init_with(&c, AXXB_EYE_IN_HAND, AXXB_MODE_FUSED);
    ck_assert_int_eq(axxb_push(&c, &s.T_bg[0], &s.T_ct[0], &r), AXXB_OK);
    ck_assert_int_eq(axxb_push(&c, &s.T_bg[1], &s.T_ct[1], &r), AXXB_OK);
    ck_assert_int_eq(r.estimate.status, AXXB_ERR_TOO_FEW_MOTIONS);
    ck_assert_int_eq(r.calibrated, 0);
}
END_TEST

/* Traditional mode pairs consecutive motions: the third sample already calibrates. */
START_TEST(test_traditional_pairs_consecutive_motions) {
    static stream s;
    static axxb_calib c;
    axxb_result r;
    make_stream(&s, AXXB_EYE_IN_HAND, 105);
    init_with(&c, AXXB_EYE_IN_HAND, AXXB_MODE_TRADITIONAL);
    axxb_push(&c, &s.T_bg[0], &s.T_ct[0], &r);
    ck_assert_int_eq(r.outcome, AXXB_OUTCOME_REFERENCE);
    axxb_push(&c, &s.T_bg[1], &s.T_ct[1], &r);
    ck_assert_int_eq(r.outcome, AXXB_OUTCOME_FIRST_MOTION);
    axxb_push(&c, &s.T_bg[2], &s.T_ct[2], &r);
    ck_assert_int_eq(r.outcome, AXXB_OUTCOME_CALIBRATED);
}
END_TEST

/* One rotation axis only: X's rotation about it and translation along it are not
 * determined. Paper mode rejects by rule 1; with rule 1 off, and in traditional
 * mode, each pair is reported degenerate; no estimate is ever claimed. */
START_TEST(test_single_axis_is_degenerate) {
    static axxb_calib c;
    axxb_mode modes[2] = {AXXB_MODE_PAPER, AXXB_MODE_TRADITIONAL};
    double alphas[2] = {30 * DEG, 0.0};
    int m, a, i, degenerate;
    for (m = 0; m < 2; m++)
        for (a = 0; a < 2; a++) {
            axxb_config cfg;
            axxb_tf X, W, T_bg, T_ct;
            axxb_result r;
            axxb_estimate e;
            tu_rng g;
            tu_rng_init(&g, 106);
            tu_random_tf(&g, &X, 0.2, 3.0, 0.2);
            tu_random_tf(&g, &W, 0.2, 3.0, 1.0);
            axxb_config_default(&cfg);
            cfg.mode = modes[m];
            cfg.min_axis_angle_rad = alphas[a];
            ck_assert_int_eq(axxb_init(&c, &cfg), AXXB_OK);
            degenerate = 0;
            for (i = 0; i < 40; i++) {
                single_axis_sample(&g, &X, &W, &T_bg, &T_ct);
                ck_assert_int_eq(axxb_push(&c, &T_bg, &T_ct, &r), AXXB_OK);
                ck_assert_int_eq(r.calibrated, 0);
                if (r.outcome == AXXB_OUTCOME_DEGENERATE) {
                    ck_assert_int_eq(r.solve_status, AXXB_ERR_DEGENERATE_PAIR);
                    degenerate++;
                }
            }
            if (modes[m] == AXXB_MODE_TRADITIONAL || alphas[a] == 0.0)
                ck_assert_int_gt(degenerate, 5);
            ck_assert_int_eq(axxb_estimate_get(&c, &e), AXXB_ERR_TOO_FEW_MOTIONS);
            ck_assert_int_eq(e.status, AXXB_ERR_TOO_FEW_MOTIONS);
        }
}
END_TEST

START_TEST(test_no_estimate_before_calibration) {
    static axxb_calib c;
    axxb_estimate e;
    axxb_tf I;
    init_with(&c, AXXB_EYE_IN_HAND, AXXB_MODE_PAPER);
    ck_assert_int_eq(axxb_estimate_get(&c, &e), AXXB_ERR_TOO_FEW_MOTIONS);
    ck_assert_uint_eq(e.calibrations, 0);
    axxb_tf_identity(&I);
    ck_assert_double_eq(tu_tf_maxdiff(&e.X, &I), 0.0);
}
END_TEST

/* Bad data: its own status, and the calibrator is left byte for byte as it was. */
START_TEST(test_bad_samples_leave_state_unchanged) {
    static stream s;
    static axxb_calib c, before;
    axxb_result r, r_before;
    struct {
        int row, col;
        double value;
        axxb_status expect;
    } cases[] = {
        {0, 0, NAN, AXXB_ERR_NONFINITE},        {1, 3, INFINITY, AXXB_ERR_NONFINITE},
        {2, 1, -INFINITY, AXXB_ERR_NONFINITE},  {3, 0, 0.5, AXXB_ERR_NOT_RIGID},
        {3, 3, 2.0, AXXB_ERR_NOT_RIGID},        {0, 1, 1e-3, AXXB_ERR_NOT_ORTHONORMAL},
        {1, 1, 1e300, AXXB_ERR_NOT_ORTHONORMAL}, {0, 3, 1e155, AXXB_ERR_TOO_LARGE},
        {2, 3, -1.1e30, AXXB_ERR_TOO_LARGE},
    };
    int i, k, which;
    make_stream(&s, AXXB_EYE_IN_HAND, 107);
    init_with(&c, AXXB_EYE_IN_HAND, AXXB_MODE_PAPER);
    for (i = 0; i < 10; i++) axxb_push(&c, &s.T_bg[i], &s.T_ct[i], &r);
    for (which = 0; which < 2; which++)
        for (k = 0; k < (int)(sizeof cases / sizeof cases[0]); k++) {
            axxb_tf bad[2];
            bad[0] = s.T_bg[10];
            bad[1] = s.T_ct[10];
            bad[which].m[cases[k].row][cases[k].col] += cases[k].value;
            if (cases[k].value != cases[k].value) bad[which].m[cases[k].row][cases[k].col] = NAN;
            before = c;
            memset(&r_before, 0x5a, sizeof r_before);
            r = r_before;
            ck_assert_int_eq(axxb_push(&c, &bad[0], &bad[1], &r), cases[k].expect);
            ck_assert(memcmp(&c, &before, sizeof c) == 0);
            ck_assert(memcmp(&r, &r_before, sizeof r) == 0);
        }
    {
        /* a zero matrix, and a reflection */
        axxb_tf zero, refl = s.T_ct[10];
        memset(&zero, 0, sizeof zero);
        zero.m[3][3] = 1.0;
        before = c;
        ck_assert_int_eq(axxb_push(&c, &zero, &s.T_ct[10], &r), AXXB_ERR_ZERO_ROTATION);
        for (k = 0; k < 4; k++) refl.m[0][k] = -refl.m[0][k];
        ck_assert_int_eq(axxb_push(&c, &s.T_bg[10], &refl, &r), AXXB_ERR_REFLECTION);
        ck_assert(memcmp(&c, &before, sizeof c) == 0);
    }
}
END_TEST

/* Bad samples in the stream change nothing: the results are those of the stream
 * without them, bit for bit. */
START_TEST(test_bad_samples_are_as_if_absent) {
    static stream s;
    static axxb_calib clean, dirty;
    axxb_result rc, rd;
    axxb_tf nan_tf;
    int i;
    make_stream(&s, AXXB_EYE_TO_HAND, 108);
    init_with(&clean, AXXB_EYE_TO_HAND, AXXB_MODE_PAPER);
    init_with(&dirty, AXXB_EYE_TO_HAND, AXXB_MODE_PAPER);
    nan_tf = s.T_bg[0];
    nan_tf.m[1][2] = NAN;
    for (i = 0; i < N_SAMPLES; i++) {
        if (i % 3 == 0) ck_assert_int_ne(axxb_push(&dirty, &nan_tf, &s.T_ct[i], &rd), AXXB_OK);
        ck_assert_int_eq(axxb_push(&clean, &s.T_bg[i], &s.T_ct[i], &rc), AXXB_OK);
        ck_assert_int_eq(axxb_push(&dirty, &s.T_bg[i], &s.T_ct[i], &rd), AXXB_OK);
        ck_assert_int_eq(rc.outcome, rd.outcome);
        ck_assert(memcmp(&rc.estimate.X, &rd.estimate.X, sizeof rc.estimate.X) == 0);
    }
}
END_TEST

/* A logger that holds its last value writes a sample many times while the robot
 * dwells: in fused mode the copies are repeats (a bad sample between them does not
 * part them: it is as if absent), and the estimate is that of the stream without
 * them, bit for bit, sigmas and covariance too. With camera motions a copy composes a
 * new camera pose, and only no motion (the identity) with the robot where it was is a
 * repeat. */
START_TEST(test_fused_repeats_change_nothing) {
    static tu_stream s;
    static axxb_calib once, copies;
    axxb_result r1, rk;
    axxb_config cfg;
    axxb_tf nan_tf, I;
    tu_rng g;
    int i, k, repeats = 0;
    tu_rng_init(&g, 113);
    tu_smooth_stream(&g, &s, AXXB_EYE_IN_HAND, 120, 0.5, 0.15);
    tu_add_benchmark_noise(&g, &s);
    init_with(&once, AXXB_EYE_IN_HAND, AXXB_MODE_FUSED);
    init_with(&copies, AXXB_EYE_IN_HAND, AXXB_MODE_FUSED);
    nan_tf = s.T_bg[0];
    nan_tf.m[0][0] = NAN;
    for (i = 0; i < s.n; i++) {
        ck_assert_int_eq(axxb_push(&once, &s.T_bg[i], &s.T_ct[i], &r1), AXXB_OK);
        for (k = 0; k <= i % 4; k++) {
            if (k == 1 && i % 8 == 3)
                ck_assert_int_ne(axxb_push(&copies, &nan_tf, &s.T_ct[i], &rk), AXXB_OK);
            ck_assert_int_eq(axxb_push(&copies, &s.T_bg[i], &s.T_ct[i], &rk), AXXB_OK);
            if (k == 0) {
                ck_assert_int_eq(rk.outcome, r1.outcome);
                continue;
            }
            ck_assert_int_eq(rk.outcome, AXXB_OUTCOME_REPEAT);
            ck_assert_int_eq(rk.calibrated, 0);
            repeats++;
        }
        ck_assert(memcmp(&rk.estimate.X, &r1.estimate.X, sizeof r1.estimate.X) == 0);
        ck_assert(memcmp(rk.estimate.cov, r1.estimate.cov, sizeof r1.estimate.cov) == 0);
        ck_assert(rk.estimate.sigma_trans_m == r1.estimate.sigma_trans_m ||
                  (isinf(rk.estimate.sigma_trans_m) && isinf(r1.estimate.sigma_trans_m)));
        ck_assert_uint_eq(rk.estimate.calibrations, r1.estimate.calibrations);
        ck_assert_uint_eq(rk.estimate.samples_accepted, r1.estimate.samples_accepted);
    }
    ck_assert_int_eq(r1.estimate.status, AXXB_OK);
    ck_assert_int_eq(repeats, 30 * (0 + 1 + 2 + 3));
    ck_assert_str_eq(axxb_outcome_name(AXXB_OUTCOME_REPEAT), "repeat");
    /* camera motions: a motion written twice is two motions; no motion twice, a repeat */
    axxb_config_default(&cfg);
    cfg.camera_input = AXXB_CAMERA_MOTIONS;
    ck_assert_int_eq(axxb_init(&copies, &cfg), AXXB_OK);
    axxb_tf_identity(&I);
    ck_assert_int_eq(axxb_push(&copies, &s.T_bg[0], &s.T_ct[5], &rk), AXXB_OK);
    ck_assert_int_eq(axxb_push(&copies, &s.T_bg[0], &s.T_ct[5], &rk), AXXB_OK);
    ck_assert_int_ne(rk.outcome, AXXB_OUTCOME_REPEAT);
    ck_assert_int_eq(axxb_push(&copies, &s.T_bg[0], &I, &rk), AXXB_OK);
    ck_assert_int_eq(rk.outcome, AXXB_OUTCOME_REPEAT);
    ck_assert_int_eq(axxb_push(&copies, &s.T_bg[1], &I, &rk), AXXB_OK);
    ck_assert_int_ne(rk.outcome, AXXB_OUTCOME_REPEAT); /* the robot moved */
    axxb_reset(&copies); /* forgets the last sample too */
    ck_assert_int_eq(axxb_push(&copies, &s.T_bg[1], &I, &rk), AXXB_OK);
    ck_assert_int_ne(rk.outcome, AXXB_OUTCOME_REPEAT);
    ck_assert_int_eq(axxb_push(&copies, &s.T_bg[1], &I, &rk), AXXB_OK);
    ck_assert_int_eq(rk.outcome, AXXB_OUTCOME_REPEAT);
}
END_TEST

/* A finite sample too large for the sums (one at 1e155 overflowed them, and every later
 * solve of the stream failed) is refused, in the mode that takes every sample at face
 * value: fused with the gate off. The stream's estimates are those without it. */
START_TEST(test_huge_sample_is_refused) {
    static stream s;
    static axxb_calib clean, dirty;
    axxb_config cfg;
    axxb_result rc, rd;
    axxb_tf huge;
    int i;
    make_stream(&s, AXXB_EYE_IN_HAND, 109);
    axxb_config_default(&cfg);
    cfg.fused_gate_sigmas = 0.0;
    ck_assert_int_eq(axxb_init(&clean, &cfg), AXXB_OK);
    ck_assert_int_eq(axxb_init(&dirty, &cfg), AXXB_OK);
    for (i = 0; i < N_SAMPLES; i++) {
        if (i == 0 || i == 12) {
            huge = s.T_bg[i];
            huge.m[0][3] = 1e155;
            ck_assert_int_eq(axxb_push(&dirty, &huge, &s.T_ct[i], &rd), AXXB_ERR_TOO_LARGE);
            huge = s.T_ct[i];
            huge.m[2][3] = -1e155;
            ck_assert_int_eq(axxb_push(&dirty, &s.T_bg[i], &huge, &rd), AXXB_ERR_TOO_LARGE);
        }
        ck_assert_int_eq(axxb_push(&clean, &s.T_bg[i], &s.T_ct[i], &rc), AXXB_OK);
        ck_assert_int_eq(axxb_push(&dirty, &s.T_bg[i], &s.T_ct[i], &rd), AXXB_OK);
        ck_assert_int_eq(rc.outcome, rd.outcome);
        ck_assert_int_eq(rc.estimate.status, rd.estimate.status);
        ck_assert_uint_eq(rc.estimate.calibrations, rd.estimate.calibrations);
        ck_assert(memcmp(&rc.estimate.X, &rd.estimate.X, sizeof rc.estimate.X) == 0);
    }
    ck_assert_int_eq(rc.estimate.status, AXXB_OK);
}
END_TEST

/* The same stream gives bit-identical results; reset then replay equals a fresh run;
 * init over garbage equals init over zeros. */
START_TEST(test_deterministic_reset_and_poisoned_init) {
    static stream s;
    static axxb_calib a, b;
    axxb_config cfg;
    axxb_result ra, rb;
    int i, pass;
    make_stream(&s, AXXB_EYE_IN_HAND, 109);
    axxb_config_default(&cfg);
    memset(&a, 0, sizeof a);
    memset(&b, 0xA5, sizeof b);
    ck_assert_int_eq(axxb_init(&a, &cfg), AXXB_OK);
    ck_assert_int_eq(axxb_init(&b, &cfg), AXXB_OK);
    ck_assert(memcmp(&a, &b, sizeof a) == 0);
    for (pass = 0; pass < 2; pass++) {
        for (i = 0; i < N_SAMPLES; i++) {
            axxb_push(&a, &s.T_bg[i], &s.T_ct[i], &ra);
            axxb_push(&b, &s.T_bg[i], &s.T_ct[i], &rb);
            ck_assert_int_eq(ra.outcome, rb.outcome);
            ck_assert_int_eq(ra.calibrated, rb.calibrated);
            ck_assert(memcmp(&ra.estimate, &rb.estimate, sizeof ra.estimate) == 0);
        }
        /* b replays after a reset; a goes on from a fresh init */
        axxb_reset(&b);
        ck_assert_int_eq(axxb_init(&a, &cfg), AXXB_OK);
    }
}
END_TEST

/* Inputs may alias each other, and cfg may live inside the calibrator. */
START_TEST(test_aliasing) {
    static axxb_calib c;
    axxb_result r;
    axxb_tf T;
    axxb_config_default(&c.cfg);
    ck_assert_int_eq(axxb_init(&c, &c.cfg), AXXB_OK);
    ck_assert_double_eq(c.cfg.min_rotation_rad, 30 * DEG);
    axxb_tf_identity(&T);
    ck_assert_int_eq(axxb_push(&c, &T, &T, &r), AXXB_OK);
    ck_assert_int_eq(r.outcome, AXXB_OUTCOME_PENDING); /* fused, the default */
}
END_TEST

/* Two configs made by axxb_config_default over different garbage are the same bytes
 * (axxb_config has no padding to carry the garbage), and so are the calibrators made
 * from them over different garbage: a checksum of a calibrator kept in NVRAM, or a
 * memcmp, sees only its state. */
START_TEST(test_calibrators_are_the_same_bytes) {
    static axxb_calib c1, c2;
    axxb_config a, b;
    memset(&a, 0xAA, sizeof a);
    memset(&b, 0x55, sizeof b);
    axxb_config_default(&a);
    axxb_config_default(&b);
    ck_assert_int_eq(memcmp(&a, &b, sizeof a), 0);
    memset(&c1, 0xAA, sizeof c1);
    memset(&c2, 0x55, sizeof c2);
    ck_assert_int_eq(axxb_init(&c1, &a), AXXB_OK);
    ck_assert_int_eq(axxb_init(&c2, &b), AXXB_OK);
    ck_assert_int_eq(memcmp(&c1, &c2, sizeof c1), 0);
}
END_TEST

START_TEST(test_bad_config_is_refused) {
    static axxb_calib c;
    axxb_config cfg;
    int k;
    for (k = 0; k < 16; k++) {
        axxb_config_default(&cfg);
        switch (k) {
        case 0: cfg.mount = (axxb_mount)7; break;
        case 1: cfg.mode = (axxb_mode)-1; break;
        case 2: cfg.min_axis_angle_rad = -0.1; break;
        case 3: cfg.min_axis_angle_rad = 2.0; break;
        case 4: cfg.min_rotation_rad = NAN; break;
        case 5: cfg.min_rotation_rad = 4.0; break;
        case 6: cfg.max_translation_m = 0.0; break;
        case 7: cfg.max_translation_m = INFINITY; break;
        case 8: cfg.search_cap = 0; break;
        case 9: cfg.orthonormal_tol = -1e-9; break;
        case 10: cfg.orthonormal_tol = 0.5; break;
        case 11: cfg.min_pair_conditioning = 0.0; break;
        case 12: cfg.min_pair_conditioning = 1.0; break;
        case 13: cfg.max_translation_m = NAN; break;
        case 14: cfg.fused_gate_sigmas = 2.99; break; /* narrower gates run away (axxb.h) */
        case 15: cfg.fused_gate_sigmas = 100.5; break;
        }
        ck_assert_int_eq(axxb_init(&c, &cfg), AXXB_ERR_BAD_CONFIG);
    }
    axxb_config_default(&cfg);
    cfg.fused_gate_sigmas = AXXB_GATE_SIGMAS_MIN;
    ck_assert_int_eq(axxb_init(&c, &cfg), AXXB_OK);
    cfg.fused_gate_sigmas = 0.0;
    ck_assert_int_eq(axxb_init(&c, &cfg), AXXB_OK);
}
END_TEST

/* A re-orthonormalised input: within tolerance it is accepted and gives the same X. */
START_TEST(test_slightly_off_rotation_is_polished) {
    static stream s;
    static axxb_calib c;
    axxb_result r;
    int i, made = 0;
    make_stream(&s, AXXB_EYE_IN_HAND, 110);
    init_with(&c, AXXB_EYE_IN_HAND, AXXB_MODE_TRADITIONAL);
    for (i = 0; i < N_SAMPLES; i++) {
        axxb_tf T = s.T_bg[i];
        T.m[0][0] *= 1.0 + 4e-7; /* within the default 1e-6 */
        ck_assert_int_eq(axxb_push(&c, &T, &s.T_ct[i], &r), AXXB_OK);
        if (r.calibrated) {
            double rot, trans;
            tu_tf_error(&r.estimate.X, &s.X, &rot, &trans);
            ck_assert_double_le(rot, 1e-5);
            made++;
        }
    }
    ck_assert_int_gt(made, 10);
}
END_TEST

/* Contract violations trip AXXB_ASSERT (abort by default). */
START_TEST(test_push_uninitialised_asserts) {
    tu_quiet_stderr();
    static axxb_calib c; /* zeroed, never initialised */
    axxb_tf T;
    axxb_result r;
    axxb_tf_identity(&T);
    axxb_push(&c, &T, &T, &r);
}
END_TEST

START_TEST(test_push_null_asserts) {
    tu_quiet_stderr();
    static axxb_calib c;
    axxb_tf T;
    init_with(&c, AXXB_EYE_IN_HAND, AXXB_MODE_PAPER);
    axxb_tf_identity(&T);
    axxb_push(&c, NULL, &T, NULL);
}
END_TEST

/* the calibrator NULL: read before the assert, c->... let the compiler drop its test,
 * and the push crashed (SIGSEGV) instead */
START_TEST(test_push_null_calibrator_asserts) {
    axxb_tf T;
    tu_quiet_stderr();
    axxb_tf_identity(&T);
    axxb_push(NULL, &T, &T, NULL);
}
END_TEST

START_TEST(test_init_null_asserts) {
    tu_quiet_stderr();
    axxb_init(NULL, NULL);
}
END_TEST

START_TEST(test_failed_init_leaves_calibrator_unusable) {
    tu_quiet_stderr();
    static axxb_calib c;
    axxb_config cfg;
    axxb_tf T;
    init_with(&c, AXXB_EYE_IN_HAND, AXXB_MODE_PAPER);
    axxb_config_default(&cfg);
    cfg.search_cap = 0;
    ck_assert_int_eq(axxb_init(&c, &cfg), AXXB_ERR_BAD_CONFIG);
    axxb_tf_identity(&T);
    axxb_push(&c, &T, &T, NULL);
}
END_TEST

Suite *calib_suite(void) {
    Suite *s = suite_create("calib");
    TCase *tc = tcase_create("calibrator");
    TCase *misuse = tcase_create("misuse");
    tcase_add_test(tc, test_recovers_x_eye_in_hand_paper);
    tcase_add_test(tc, test_recovers_x_eye_to_hand_paper);
    tcase_add_test(tc, test_recovers_x_eye_in_hand_traditional);
    tcase_add_test(tc, test_recovers_x_eye_to_hand_traditional);
    tcase_add_test(tc, test_recovers_x_eye_in_hand_fused);
    tcase_add_test(tc, test_recovers_x_eye_to_hand_fused);
    tcase_add_test(tc, test_fused_reports_covariance);
    tcase_add_test(tc, test_fused_is_unit_invariant);
    tcase_add_test(tc, test_fused_single_axis_is_parallel_axes);
    tcase_add_test(tc, test_fused_single_axis_wrong_mount_is_inconsistent);
    tcase_add_test(tc, test_traditional_pairs_consecutive_motions);
    tcase_add_test(tc, test_single_axis_is_degenerate);
    tcase_add_test(tc, test_fused_pure_translation_is_no_rotation);
    tcase_add_test(tc, test_fused_translation_along_a_line_is_no_motion);
    tcase_add_test(tc, test_fused_two_samples_are_too_few);
    tcase_add_test(tc, test_fused_zero_translations_are_determined);
    tcase_add_test(tc, test_no_estimate_before_calibration);
    tcase_add_test(tc, test_bad_samples_leave_state_unchanged);
    tcase_add_test(tc, test_huge_sample_is_refused);
    tcase_add_test(tc, test_bad_samples_are_as_if_absent);
    tcase_add_test(tc, test_fused_repeats_change_nothing);
    tcase_add_test(tc, test_deterministic_reset_and_poisoned_init);
    tcase_add_test(tc, test_aliasing);
    tcase_add_test(tc, test_bad_config_is_refused);
    tcase_add_test(tc, test_calibrators_are_the_same_bytes);
    tcase_add_test(tc, test_slightly_off_rotation_is_polished);
    tcase_add_test_raise_signal(misuse, test_push_uninitialised_asserts, SIGABRT);
    tcase_add_test_raise_signal(misuse, test_push_null_asserts, SIGABRT);
    tcase_add_test_raise_signal(misuse, test_push_null_calibrator_asserts, SIGABRT);
    tcase_add_test_raise_signal(misuse, test_init_null_asserts, SIGABRT);
    tcase_add_test_raise_signal(misuse, test_failed_init_leaves_calibrator_unusable, SIGABRT);
    suite_add_tcase(s, tc);
    suite_add_tcase(s, misuse);
    return s;
}
