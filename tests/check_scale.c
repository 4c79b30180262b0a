/* Unknown camera scale (issue 4): the seed's Algorithm II in the paper and traditional
 * modes, the scale as one more unknown of the fused mode, camera input as motions
 * (motion synthesis), the no_scale status, and what a broken chain of motions does. */
#include <math.h>
#include <string.h>

#include "internal.h"
#include "testutil.h"

#define N_SAMPLES 60

typedef tu_stream stream;

/* tu_scattered_stream with every camera translation times scale (axxb-sim --scale). */
static void make_stream(stream *s, axxb_mount mount, uint64_t seed, double scale) {
    int i, k;
    tu_scattered_stream(s, mount, N_SAMPLES, seed);
    for (i = 0; i < N_SAMPLES; i++)
        for (k = 0; k < 3; k++) s->T_ct[i].m[k][3] *= scale;
}

/* T_ct[i] <- the camera motion B_i = P_{i-1}^-1 P_i, P = T_ct^-1 (B_0 = identity). */
static void to_motions(axxb_tf *T_ct, int n) {
    axxb_tf P_prev, P;
    int i;
    axxb_tf_identity(&P_prev);
    for (i = 0; i < n; i++) {
        axxb_tf_inv(&P, &T_ct[i]);
        if (i == 0) {
            axxb_tf_identity(&T_ct[i]);
        } else {
            axxb_tf_inv(&T_ct[i], &P_prev);
            axxb_tf_mul(&T_ct[i], &T_ct[i], &P);
        }
        P_prev = P;
    }
}

/* unit: the stream's length unit in metres^-1 (rule 3's d follows it) */
static void init_scaled_unit(axxb_calib *c, axxb_mount mount, axxb_mode mode,
                             axxb_camera_input in, double unit) {
    axxb_config cfg;
    axxb_config_default(&cfg);
    cfg.max_translation_m *= unit;
    cfg.mount = mount;
    cfg.mode = mode;
    cfg.camera_input = in;
    cfg.unknown_scale = 1;
    ck_assert_int_eq(axxb_init(c, &cfg), AXXB_OK);
}

static void init_scaled(axxb_calib *c, axxb_mount mount, axxb_mode mode, axxb_camera_input in) {
    init_scaled_unit(c, mount, mode, in, 1.0);
}

/* X within 1e-9 rad and 1e-9 relative (of |t|), the scale within 1e-9 relative. */
static void expect_x_and_scale(const axxb_estimate *e, const axxb_tf *X, double scale) {
    double rot, trans;
    tu_tf_error(&e->X, X, &rot, &trans);
    ck_assert_int_eq(e->status, AXXB_OK);
    ck_assert_double_le(rot, 1e-9);
    ck_assert_double_le(trans, 1e-9 * sqrt(X->m[0][3] * X->m[0][3] + X->m[1][3] * X->m[1][3] +
                                           X->m[2][3] * X->m[2][3]));
    ck_assert_double_le(fabs(e->scale - scale), 1e-9 * scale);
}

/* Noise-free streams with scale 0.1, 1 and 10, both input forms, both mounts: every
 * calibration is X and the scale. */
static void expect_recovery(axxb_mode mode) {
    static const double scales[3] = {0.1, 1.0, 10.0};
    static stream s;
    static axxb_calib c;
    axxb_result r;
    int k, in, mount, i, made;
    for (k = 0; k < 3; k++)
        for (in = 0; in < 2; in++)
            for (mount = 0; mount < 2; mount++) {
                make_stream(&s, (axxb_mount)mount, 401 + (uint64_t)k, scales[k]);
                if (in == AXXB_CAMERA_MOTIONS) to_motions(s.T_ct, N_SAMPLES);
                init_scaled(&c, (axxb_mount)mount, mode, (axxb_camera_input)in);
                for (i = 0, made = 0; i < N_SAMPLES; i++) {
                    ck_assert_int_eq(axxb_push(&c, &s.T_bg[i], &s.T_ct[i], &r), AXXB_OK);
                    if (!r.calibrated) continue;
                    expect_x_and_scale(&r.estimate, &s.X, scales[k]);
                    made++;
                }
                ck_assert_int_ge(made, mode == AXXB_MODE_FUSED ? 20 : 5);
                if (mode == AXXB_MODE_FUSED) {
                    ck_assert_double_gt(r.estimate.sigma_scale, 0.0);
                    ck_assert_double_le(r.estimate.sigma_scale, 1e-6 * scales[k]);
                } else {
                    ck_assert_double_eq(r.estimate.sigma_scale, 0.0);
                }
            }
}

START_TEST(test_paper_recovers_x_and_scale) { expect_recovery(AXXB_MODE_PAPER); }
END_TEST

START_TEST(test_traditional_recovers_x_and_scale) { expect_recovery(AXXB_MODE_TRADITIONAL); }
END_TEST

START_TEST(test_fused_recovers_x_and_scale) { expect_recovery(AXXB_MODE_FUSED); }
END_TEST

/* The known-scale estimate says scale 1; the default config is poses, known scale. */
START_TEST(test_known_scale_reports_one) {
    static stream s;
    static axxb_calib c;
    axxb_config cfg;
    axxb_result r;
    int i;
    axxb_config_default(&cfg);
    ck_assert_int_eq(cfg.camera_input, AXXB_CAMERA_POSES);
    ck_assert_int_eq(cfg.unknown_scale, 0);
    make_stream(&s, AXXB_EYE_IN_HAND, 410, 1.0);
    ck_assert_int_eq(axxb_init(&c, &cfg), AXXB_OK);
    for (i = 0; i < N_SAMPLES; i++) ck_assert_int_eq(axxb_push(&c, &s.T_bg[i], &s.T_ct[i], &r), AXXB_OK);
    ck_assert_double_eq(r.estimate.scale, 1.0);
    ck_assert_double_eq(r.estimate.sigma_scale, 0.0);
}
END_TEST

START_TEST(test_bad_scale_config_is_refused) {
    static axxb_calib c;
    axxb_config cfg;
    axxb_config_default(&cfg);
    cfg.camera_input = (axxb_camera_input)2;
    ck_assert_int_eq(axxb_init(&c, &cfg), AXXB_ERR_BAD_CONFIG);
    axxb_config_default(&cfg);
    cfg.unknown_scale = 2;
    ck_assert_int_eq(axxb_init(&c, &cfg), AXXB_ERR_BAD_CONFIG);
}
END_TEST

/* Pure rotations about the camera centre (eye-in-hand, the camera's position in the
 * base fixed, its orientation random): the camera translations never move, so
 * nothing fixes the scale. The status says so and X's rotation is reported. */
static void expect_no_scale(axxb_mode mode, axxb_camera_input in) {
    static axxb_calib c;
    static axxb_tf T_bg[N_SAMPLES], T_ct[N_SAMPLES];
    axxb_tf X, X_inv, W, T_bc;
    axxb_result r;
    double centre[3] = {0.3, -0.2, 0.5}, rot, trans;
    tu_rng g;
    int i, said = 0;
    tu_rng_init(&g, 420 + (uint64_t)mode);
    tu_random_tf(&g, &X, 0.2, 3.0, 0.2);
    tu_random_tf(&g, &W, 0.0, AXXB_PI, 1.0);
    axxb_tf_inv(&X_inv, &X);
    for (i = 0; i < N_SAMPLES; i++) {
        tu_random_tf(&g, &T_bc, 0.0, AXXB_PI, 0.0); /* T_base_camera */
        T_bc.m[0][3] = centre[0], T_bc.m[1][3] = centre[1], T_bc.m[2][3] = centre[2];
        axxb_tf_mul(&T_bg[i], &T_bc, &X_inv);
        tu_camera_pose(&T_ct[i], AXXB_EYE_IN_HAND, &X, &W, &T_bg[i]);
    }
    if (in == AXXB_CAMERA_MOTIONS) to_motions(T_ct, N_SAMPLES);
    init_scaled(&c, AXXB_EYE_IN_HAND, mode, in);
    for (i = 0; i < N_SAMPLES; i++) {
        ck_assert_int_eq(axxb_push(&c, &T_bg[i], &T_ct[i], &r), AXXB_OK);
        ck_assert_int_eq(r.calibrated, 0);
        said += r.solve_status == AXXB_ERR_NO_SCALE;
    }
    ck_assert_int_eq(r.estimate.status, AXXB_ERR_NO_SCALE);
    ck_assert_double_eq(r.estimate.scale, 0.0);
    tu_tf_error(&r.estimate.X, &X, &rot, &trans);
    ck_assert_double_le(rot, 1e-9);
    if (mode != AXXB_MODE_FUSED) ck_assert_int_ge(said, 5);
}

START_TEST(test_pure_rotation_is_no_scale) {
    int in;
    for (in = 0; in < 2; in++) {
        expect_no_scale(AXXB_MODE_PAPER, (axxb_camera_input)in);
        expect_no_scale(AXXB_MODE_FUSED, (axxb_camera_input)in);
    }
}
END_TEST

/* Fused with an unknown scale is unit-invariant too: every length (robot and camera)
 * in millimetres scales X's translation by 1000 and leaves the rotation and the
 * scale (camera units per robot unit) as they were. */
START_TEST(test_fused_scaled_is_unit_invariant) {
    static tu_stream s, smm;
    static axxb_calib m, mm;
    axxb_result rm, rmm;
    tu_rng g;
    int i, j;
    tu_rng_init(&g, 430);
    tu_smooth_stream(&g, &s, AXXB_EYE_IN_HAND, 200, 0.5, 0.15);
    tu_add_benchmark_noise(&g, &s);
    for (i = 0; i < 200; i++)
        for (j = 0; j < 3; j++) s.T_ct[i].m[j][3] *= 3.0;
    smm = s;
    for (i = 0; i < 200; i++)
        for (j = 0; j < 3; j++) smm.T_bg[i].m[j][3] *= 1000.0, smm.T_ct[i].m[j][3] *= 1000.0;
    init_scaled(&m, AXXB_EYE_IN_HAND, AXXB_MODE_FUSED, AXXB_CAMERA_POSES);
    init_scaled_unit(&mm, AXXB_EYE_IN_HAND, AXXB_MODE_FUSED, AXXB_CAMERA_POSES, 1000.0);
    for (i = 0; i < 200; i++) {
        ck_assert_int_eq(axxb_push(&m, &s.T_bg[i], &s.T_ct[i], &rm), AXXB_OK);
        ck_assert_int_eq(axxb_push(&mm, &smm.T_bg[i], &smm.T_ct[i], &rmm), AXXB_OK);
        ck_assert_int_eq(rmm.outcome, rm.outcome);
    }
    ck_assert_int_eq(rm.estimate.status, AXXB_OK);
    tu_expect_unit_scaled(&rm.estimate, &rmm.estimate, 1000.0);
    ck_assert_double_eq_tol(rmm.estimate.scale / rm.estimate.scale, 1.0, 1e-9);
    ck_assert_double_eq_tol(rmm.estimate.sigma_scale / rm.estimate.sigma_scale, 1.0, 1e-9);
    ck_assert_double_le(fabs(rm.estimate.scale - 3.0), 0.03 * 3.0);
}
END_TEST

/* A motion stream with a bad sample in the middle. The refused sample's motion is
 * lost, so the chain breaks there: the next valid sample starts a new chain
 * (chain_restarts 1). paper: the search restarts, and the calibrations after the break
 * are still X; fused: the statistics start again and the estimate from the new chain
 * is X. Telling the calibrator of a lost sample (axxb_chain_break) does the same, bit
 * for bit. Skipping the sample without a break composes the next motion onto the wrong
 * pose: every later pose is off by one fixed transform. Motions within either side
 * stay right (so the paper modes mostly recover), but the fused statistics would mix
 * two target frames: the estimate is wrong, or (on these exact data) the gate turns
 * the new frame's samples away, which the last check shows. */
static void run_broken_chain(axxb_mode mode, int how, axxb_estimate *e) {
    static stream s;
    static axxb_calib c;
    axxb_result r;
    axxb_tf bad;
    int i;
    make_stream(&s, AXXB_EYE_IN_HAND, 440, 2.0);
    to_motions(s.T_ct, N_SAMPLES);
    init_scaled(&c, AXXB_EYE_IN_HAND, mode, AXXB_CAMERA_MOTIONS);
    for (i = 0; i < N_SAMPLES; i++) {
        if (i == N_SAMPLES / 3) {
            if (how == 0) {
                bad = s.T_ct[i];
                bad.m[1][3] = NAN;
                ck_assert_int_eq(axxb_push(&c, &s.T_bg[i], &bad, &r), AXXB_ERR_NONFINITE);
            } else if (how == 1) {
                axxb_chain_break(&c);
            }
            continue;
        }
        ck_assert_int_eq(axxb_push(&c, &s.T_bg[i], &s.T_ct[i], &r), AXXB_OK);
        if (i == N_SAMPLES / 3 + 1 && how != 2) {
            ck_assert_int_eq(r.outcome, mode == AXXB_MODE_FUSED ? r.outcome
                                                                : AXXB_OUTCOME_REFERENCE);
            ck_assert_uint_eq(r.estimate.chain_restarts, 1);
        }
        if (r.calibrated && how != 2 && i > N_SAMPLES / 3) expect_x_and_scale(&r.estimate, &s.X, 2.0);
    }
    *e = r.estimate;
}

START_TEST(test_broken_chain_restarts) {
    int mode;
    for (mode = 0; mode < 3; mode++) {
        axxb_estimate refused, told, skipped;
        double rot, trans;
        run_broken_chain((axxb_mode)mode, 0, &refused);
        run_broken_chain((axxb_mode)mode, 1, &told);
        run_broken_chain((axxb_mode)mode, 2, &skipped);
        ck_assert_uint_eq(refused.chain_restarts, 1);
        ck_assert_uint_eq(skipped.chain_restarts, 0);
        ck_assert_int_eq(memcmp(&refused.X, &told.X, sizeof refused.X), 0);
        ck_assert_uint_eq(refused.calibrations, told.calibrations);
        ck_assert_int_eq(refused.status, AXXB_OK);
        if (mode == AXXB_MODE_FUSED) {
            /* the new chain's samples alone, and enough of them */
            ck_assert_uint_le(refused.samples_accepted, N_SAMPLES - N_SAMPLES / 3 - 1);
            ck_assert_uint_ge(refused.samples_accepted, 20);
        }
        if (mode == AXXB_MODE_FUSED && skipped.status == AXXB_OK) {
            axxb_estimate *e = &skipped;
            tu_tf_error(&e->X, &refused.X, &rot, &trans);
            ck_assert(rot > 1e-6 || trans > 1e-6 || fabs(e->scale - 2.0) > 1e-6 ||
                      e->rejected_residual + e->rejected_screw >= 10);
        }
    }
}
END_TEST

/* The gate's counts run from init across chain restarts (axxb.h): a restart clears
 * the statistics and the keyframes, a new target frame's, not what the gate did. A
 * robot pose turned by 0.5 rad before the break is an outlier the gate turns away. */
START_TEST(test_chain_restart_keeps_gate_counts) {
    static stream s;
    static axxb_calib c;
    axxb_result r;
    axxb_tf turn, bad;
    const double axis[3] = {0.0, 0.0, 1.0}, zero[3] = {0.0, 0.0, 0.0};
    uint64_t before = 0;
    int i;
    make_stream(&s, AXXB_EYE_IN_HAND, 440, 2.0);
    to_motions(s.T_ct, N_SAMPLES);
    tu_tf_axis_angle(&turn, axis, 0.5, zero);
    axxb_tf_mul(&bad, &s.T_bg[N_SAMPLES / 2 - 5], &turn);
    s.T_bg[N_SAMPLES / 2 - 5] = bad;
    init_scaled(&c, AXXB_EYE_IN_HAND, AXXB_MODE_FUSED, AXXB_CAMERA_MOTIONS);
    for (i = 0; i < N_SAMPLES; i++) {
        if (i == N_SAMPLES / 2) {
            before = r.estimate.rejected_screw + r.estimate.rejected_residual;
            axxb_chain_break(&c);
        }
        ck_assert_int_eq(axxb_push(&c, &s.T_bg[i], &s.T_ct[i], &r), AXXB_OK);
    }
    ck_assert_uint_ge(before, 1);
    ck_assert_uint_eq(r.estimate.chain_restarts, 1);
    ck_assert_uint_ge(r.estimate.rejected_screw + r.estimate.rejected_residual, before);
}
END_TEST

/* Poses input ignores axxb_chain_break. */
START_TEST(test_chain_break_ignored_for_poses) {
    static stream s;
    static axxb_calib a, b;
    axxb_result ra, rb;
    int i;
    make_stream(&s, AXXB_EYE_IN_HAND, 450, 1.0);
    init_scaled(&a, AXXB_EYE_IN_HAND, AXXB_MODE_FUSED, AXXB_CAMERA_POSES);
    init_scaled(&b, AXXB_EYE_IN_HAND, AXXB_MODE_FUSED, AXXB_CAMERA_POSES);
    for (i = 0; i < N_SAMPLES; i++) {
        if (i == 20) axxb_chain_break(&b);
        ck_assert_int_eq(axxb_push(&a, &s.T_bg[i], &s.T_ct[i], &ra), AXXB_OK);
        ck_assert_int_eq(axxb_push(&b, &s.T_bg[i], &s.T_ct[i], &rb), AXXB_OK);
    }
    ck_assert_int_eq(memcmp(&ra.estimate, &rb.estimate, sizeof ra.estimate), 0);
}
END_TEST

Suite *scale_suite(void) {
    Suite *s = suite_create("scale");
    TCase *tc = tcase_create("scale");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, test_paper_recovers_x_and_scale);
    tcase_add_test(tc, test_traditional_recovers_x_and_scale);
    tcase_add_test(tc, test_fused_recovers_x_and_scale);
    tcase_add_test(tc, test_known_scale_reports_one);
    tcase_add_test(tc, test_bad_scale_config_is_refused);
    tcase_add_test(tc, test_pure_rotation_is_no_scale);
    tcase_add_test(tc, test_fused_scaled_is_unit_invariant);
    tcase_add_test(tc, test_broken_chain_restarts);
    tcase_add_test(tc, test_chain_restart_keeps_gate_counts);
    tcase_add_test(tc, test_chain_break_ignored_for_poses);
    suite_add_tcase(s, tc);
    return s;
}
