/* axxb_refine_batch: the maximum-likelihood refinement of a whole recording. */
#include <math.h>
#include <string.h>

#include "internal.h"
#include "testutil.h"

#ifndef AXXB_NO_BATCH

/* The fused online estimate of s, refreshed at its end. */
static axxb_status online(const tu_stream *s, axxb_estimate *est) {
    static axxb_calib c;
    axxb_config cfg;
    axxb_result r;
    int i;
    axxb_config_default(&cfg);
    cfg.mount = s->mount;
    ck_assert_int_eq(axxb_init(&c, &cfg), AXXB_OK);
    for (i = 0; i < s->n; i++)
        ck_assert_int_eq(axxb_push(&c, &s->T_bg[i], &s->T_ct[i], &r), AXXB_OK);
    axxb_refresh(&c);
    return axxb_estimate_get(&c, est);
}

static const axxb_mount MOUNTS[2] = {AXXB_EYE_IN_HAND, AXXB_EYE_TO_HAND};

/* *est <- an ok estimate at X, as a start (its other fields 0) */
static void start_at(axxb_estimate *est, const axxb_tf *X) {
    memset(est, 0, sizeof *est);
    est->status = AXXB_OK;
    est->X = *X;
}

START_TEST(test_batch_exact_data_give_x) {
    static tu_stream s;
    int m;
    for (m = 0; m < 2; m++) {
        axxb_estimate est;
        axxb_batch_info info;
        double rot, trans;
        tu_rng g;
        tu_scattered_stream(&s, MOUNTS[m], 60, 11u + (uint64_t)m);
        start_at(&est, &s.X);
        tu_rng_init(&g, 5);
        tu_perturb(&g, &est.X, 0.01, 0.005); /* a start 0.6 deg and 9 mm off */
        ck_assert_int_eq(axxb_refine_batch(&est, MOUNTS[m], s.T_bg, s.T_ct, (size_t)s.n, &info),
                         AXXB_OK);
        tu_tf_error(&est.X, &s.X, &rot, &trans);
        ck_assert_msg(rot < 1e-9 && trans < 1e-9, "mount %d: %g rad, %g m off", m, rot, trans);
        ck_assert_uint_eq(info.samples_used, 60);
        ck_assert_uint_eq(info.samples_rejected + info.samples_invalid, 0);
    }
}
END_TEST

/* Short noisy recordings from the online start keep every good sample: the first
 * pass's residuals carry the start chain's noise too, and weighed by one sample's
 * variance 10-25% of them fell out (and 50-60 sample recordings failed). Exact data
 * from the true X: floors tied to the data, not to the variances of the step before
 * (which collapsed until every sample was out). */
START_TEST(test_batch_keeps_good_samples) {
    static tu_stream s;
    int m, k;
    for (m = 0; m < 2; m++)
        for (k = 0; k < 10; k++) {
            axxb_estimate est;
            axxb_batch_info info;
            tu_rng g;
            tu_rng_init(&g, 300u + (uint64_t)k);
            tu_scattered_stream(&s, MOUNTS[m], 60, 300u + (uint64_t)k);
            tu_add_benchmark_noise(&g, &s);
            ck_assert_int_eq(online(&s, &est), AXXB_OK);
            ck_assert_int_eq(axxb_refine_batch(&est, MOUNTS[m], s.T_bg, s.T_ct, 60, &info),
                             AXXB_OK);
            /* one false rejection in 10^4 */
            ck_assert_msg(info.samples_used >= 59, "mount %d seed %d: %d of 60 in the fit", m,
                          k, (int)info.samples_used);
        }
    for (m = 0; m < 2; m++) {
        axxb_estimate est;
        axxb_batch_info info;
        double rot, trans;
        tu_scattered_stream(&s, MOUNTS[m], 200, 40u + (uint64_t)m);
        start_at(&est, &s.X);
        ck_assert_int_eq(axxb_refine_batch(&est, MOUNTS[m], s.T_bg, s.T_ct, 200, &info), AXXB_OK);
        ck_assert_uint_eq(info.samples_used, 200);
        tu_tf_error(&est.X, &s.X, &rot, &trans);
        ck_assert_msg(rot < 1e-12 && trans < 1e-12, "mount %d: %g rad, %g m", m, rot, trans);
    }
}
END_TEST

/* Nearly exact data (1e-7 rad and m of noise) from a start 0.5 deg and 9 mm off, many
 * sigmas: the first steps' residuals are X's error more than noise, and a variance
 * that fell to its floor in one update left every sample out. */
START_TEST(test_batch_converges_from_a_start_many_sigmas_off) {
    static tu_stream s;
    int m, k;
    for (m = 0; m < 2; m++)
        for (k = 0; k < 8; k++) {
            axxb_estimate est;
            axxb_batch_info info;
            double rot, trans;
            tu_rng g;
            int i;
            tu_scattered_stream(&s, MOUNTS[m], 100, 500u + (uint64_t)k);
            tu_rng_init(&g, 500u + (uint64_t)k);
            for (i = 0; i < s.n; i++) {
                tu_perturb(&g, &s.T_bg[i], 1e-7, 1e-7);
                tu_perturb(&g, &s.T_ct[i], 1e-7, 1e-7);
            }
            start_at(&est, &s.X);
            tu_perturb(&g, &est.X, 0.005, 0.005);
            ck_assert_int_eq(axxb_refine_batch(&est, MOUNTS[m], s.T_bg, s.T_ct, 100, &info),
                             AXXB_OK);
            tu_tf_error(&est.X, &s.X, &rot, &trans);
            ck_assert_msg(rot < 1e-6 && trans < 1e-6, "mount %d seed %d: %g rad, %g m", m, k,
                          rot, trans);
        }
}
END_TEST

/* Over 20 noisy benchmark streams a case: the error is within the refined sigmas as a
 * calibrated 1-sigma would be, the noise is measured, and the refinement is not worse
 * than the online estimate it starts from (RMS over the streams). The robot's rotation
 * noise is told from the camera's by its lever: eye-in-hand the camera-to-target
 * distance, eye-to-hand the target's offset on the gripper, which the benchmark's
 * streams make 6 cm: too short to split them there (each run splits them its own
 * way), so that case checks their sum, which the rotation residuals alone measure,
 * and scattered poses (a target anywhere in a 1 m cube) check the split. */
START_TEST(test_batch_noisy_streams_measure_their_noise) {
    static tu_stream s;
    int cs;
    for (cs = 0; cs < 3; cs++) {
        int m = cs == 0 ? 0 : 1, scattered = cs == 2;
        double robot = 0.0, camera = 0.0, rot2 = 0.0, tr = 0.0, ss_on[2] = {0, 0},
               ss_b[2] = {0, 0};
        int k, within2[2] = {0, 0}, runs = 20;
        for (k = 0; k < runs; k++) {
            axxb_estimate est;
            axxb_batch_info info;
            double rot, trans;
            tu_rng g;
            tu_rng_init(&g, 100u + (uint64_t)k);
            if (scattered)
                tu_scattered_stream(&s, MOUNTS[m], 200, 100u + (uint64_t)k);
            else
                tu_smooth_stream(&g, &s, MOUNTS[m], 200, 0.5, 0.15);
            tu_add_benchmark_noise(&g, &s);
            ck_assert_int_eq(online(&s, &est), AXXB_OK);
            tu_tf_error(&est.X, &s.X, &rot, &trans);
            ss_on[0] += rot * rot;
            ss_on[1] += trans * trans;
            ck_assert_int_eq(axxb_refine_batch(&est, MOUNTS[m], s.T_bg, s.T_ct, 200, &info),
                             AXXB_OK);
            tu_tf_error(&est.X, &s.X, &rot, &trans);
            ss_b[0] += rot * rot;
            ss_b[1] += trans * trans;
            within2[0] += rot <= 2.0 * est.sigma_rot_rad;
            within2[1] += trans <= 2.0 * est.sigma_trans_m;
            robot += info.robot_rot_rad / runs;
            camera += info.camera_rot_rad / runs;
            rot2 += (info.robot_rot_rad * info.robot_rot_rad +
                     info.camera_rot_rad * info.camera_rot_rad) / runs;
            /* each run's sum too (3.4 sd of 600 degrees of freedom): where the data
             * put one variance below 0, clamping it alone left the other fitted to
             * the negative value, up to 47% over in case 1 */
            ck_assert_msg(fabs(hypot(info.robot_rot_rad, info.camera_rot_rad) / sqrt(5e-6) - 1.0) <
                              0.1,
                          "case %d run %d: rotation noise together %g rad", cs, k,
                          hypot(info.robot_rot_rad, info.camera_rot_rad));
            tr += info.trans_m / runs;
            ck_assert_uint_ge(info.samples_used, 198);
        }
        ck_assert_msg(within2[0] >= 17 && within2[1] >= 17, "case %d: within 2 sigma %d, %d of 20",
                      cs, within2[0], within2[1]);
        /* the streams' noise: robot 1 mrad, camera 2 mrad, translations 1 and 2 mm */
        ck_assert_msg(fabs(tr / sqrt(5e-6) - 1.0) < 0.1, "case %d: translation noise %g m", cs, tr);
        ck_assert_msg(fabs(sqrt(rot2 / 5e-6) - 1.0) < 0.1, "case %d: rotation noise, robot and "
                      "camera together, %g rad", cs, sqrt(rot2));
        if (cs != 1)
            ck_assert_msg(fabs(robot / 1e-3 - 1.0) < 0.15 && fabs(camera / 2e-3 - 1.0) < 0.15,
                          "case %d: rotation noise measured %g, %g rad", cs, robot, camera);
        /* The mean square over 20 runs of a 3-dof error varies by ~18% from draw to
         * draw, and the two estimates' by less together (they share the data): 1.25 is
         * "not worse" past that noise. Measured, refined over online: 1.08, 1.04, 0.90
         * (rotation) and 1.04, 1.00, 0.98 (translation) for the three cases at ring 32;
         * 1.16, 1.00, 0.94 and 0.97, 0.97, 0.99 at ring 3, where the online estimate
         * gained most from the residual test's allowance for its own error. */
        ck_assert_msg(ss_b[0] <= 1.25 * ss_on[0] && ss_b[1] <= 1.25 * ss_on[1],
                      "case %d: RMS %g rad %g m, online %g rad %g m", cs, sqrt(ss_b[0] / runs),
                      sqrt(ss_b[1] / runs), sqrt(ss_on[0] / runs), sqrt(ss_on[1] / runs));
    }
}
END_TEST

START_TEST(test_batch_leaves_outliers_out) {
    static tu_stream s;
    int m;
    for (m = 0; m < 2; m++) {
        axxb_estimate est;
        axxb_batch_info info;
        double rot, trans;
        tu_rng g;
        int i;
        tu_rng_init(&g, 7);
        tu_smooth_stream(&g, &s, MOUNTS[m], 200, 0.5, 0.15);
        tu_add_benchmark_noise(&g, &s);
        for (i = 5; i < 200; i += 10) tu_random_tf(&g, &s.T_ct[i], 0.0, 3.0, 0.5);
        ck_assert_int_eq(online(&s, &est), AXXB_OK);
        ck_assert_int_eq(axxb_refine_batch(&est, MOUNTS[m], s.T_bg, s.T_ct, 200, &info), AXXB_OK);
        ck_assert_uint_ge(info.samples_rejected, 20);
        ck_assert_uint_le(info.samples_rejected, 22);
        tu_tf_error(&est.X, &s.X, &rot, &trans);
        ck_assert_msg(rot < 3.0 * est.sigma_rot_rad && trans < 3.0 * est.sigma_trans_m,
                      "mount %d: %g rad (sigma %g), %g m (sigma %g)", m, rot, est.sigma_rot_rad,
                      trans, est.sigma_trans_m);
    }
}
END_TEST

/* Millimetres for metres: X's translation and sigma times 1000, its rotation the same. */
START_TEST(test_batch_unit_invariance) {
    static tu_stream s, mm;
    axxb_estimate est, est_mm;
    axxb_batch_info info, info_mm;
    tu_rng g;
    int i, j;
    tu_rng_init(&g, 3);
    tu_smooth_stream(&g, &s, AXXB_EYE_IN_HAND, 150, 0.5, 0.15);
    tu_add_benchmark_noise(&g, &s);
    ck_assert_int_eq(online(&s, &est), AXXB_OK);
    mm = s;
    est_mm = est;
    for (i = 0; i < s.n; i++)
        for (j = 0; j < 3; j++) {
            mm.T_bg[i].m[j][3] *= 1000.0;
            mm.T_ct[i].m[j][3] *= 1000.0;
        }
    for (j = 0; j < 3; j++) est_mm.X.m[j][3] *= 1000.0;
    ck_assert_int_eq(axxb_refine_batch(&est, AXXB_EYE_IN_HAND, s.T_bg, s.T_ct, 150, &info),
                     AXXB_OK);
    ck_assert_int_eq(axxb_refine_batch(&est_mm, AXXB_EYE_IN_HAND, mm.T_bg, mm.T_ct, 150, &info_mm),
                     AXXB_OK);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) ck_assert_double_eq_tol(est_mm.X.m[i][j], est.X.m[i][j], 1e-9);
    for (j = 0; j < 3; j++)
        ck_assert_double_eq_tol(est_mm.X.m[j][3] / 1000.0, est.X.m[j][3], 1e-9 * 0.2);
    ck_assert_double_eq_tol(est_mm.sigma_rot_rad / est.sigma_rot_rad, 1.0, 1e-6);
    ck_assert_double_eq_tol(est_mm.sigma_trans_m / (1000.0 * est.sigma_trans_m), 1.0, 1e-6);
    ck_assert_double_eq_tol(info_mm.trans_m / (1000.0 * info.trans_m), 1.0, 1e-6);
    ck_assert_uint_eq(info_mm.samples_used, info.samples_used);
}
END_TEST

START_TEST(test_batch_refuses_bad_calls) {
    static tu_stream s;
    axxb_estimate est, before;
    axxb_batch_info info;
    tu_rng g;
    tu_rng_init(&g, 9);
    tu_smooth_stream(&g, &s, AXXB_EYE_IN_HAND, 100, 0.5, 0.15);
    tu_add_benchmark_noise(&g, &s);
    ck_assert_int_eq(online(&s, &est), AXXB_OK);
    before = est;
    ck_assert_int_eq(axxb_refine_batch(NULL, AXXB_EYE_IN_HAND, s.T_bg, s.T_ct, 100, NULL),
                     AXXB_ERR_BAD_CONFIG);
    ck_assert_int_eq(axxb_refine_batch(&est, AXXB_EYE_IN_HAND, NULL, s.T_ct, 100, NULL),
                     AXXB_ERR_BAD_CONFIG);
    ck_assert_int_eq(axxb_refine_batch(&est, AXXB_EYE_IN_HAND, s.T_bg, NULL, 100, NULL),
                     AXXB_ERR_BAD_CONFIG);
    ck_assert_int_eq(axxb_refine_batch(&est, (axxb_mount)7, s.T_bg, s.T_ct, 100, NULL),
                     AXXB_ERR_BAD_CONFIG);
    /* info holds the counts on every failure: none here (it was left as the caller's) */
    memset(&info, 0xff, sizeof info);
    ck_assert_int_eq(axxb_refine_batch(&est, (axxb_mount)7, s.T_bg, s.T_ct, 100, &info),
                     AXXB_ERR_BAD_CONFIG);
    ck_assert_int_eq(info.iterations, 0);
    ck_assert_uint_eq(info.samples_used + info.samples_rejected, 0);
    /* fewer than 50 samples measure the noise too poorly to weigh by it */
    ck_assert_int_eq(axxb_refine_batch(&est, AXXB_EYE_IN_HAND, s.T_bg, s.T_ct, 49, &info),
                     AXXB_ERR_TOO_FEW_MOTIONS);
    ck_assert_uint_eq(info.samples_used + info.samples_rejected, 49);
    ck_assert_int_eq(axxb_refine_batch(&est, AXXB_EYE_IN_HAND, s.T_bg, s.T_ct, 0, NULL),
                     AXXB_ERR_TOO_FEW_MOTIONS);
    ck_assert_int_eq(memcmp(&est, &before, sizeof est), 0);
    est.X.m[0][0] = NAN; /* nor is an X that is no rigid transform */
    ck_assert_int_eq(axxb_refine_batch(&est, AXXB_EYE_IN_HAND, s.T_bg, s.T_ct, 100, NULL),
                     AXXB_ERR_BAD_CONFIG);
    est = before;
    est.status = AXXB_ERR_PARALLEL_AXES; /* only a determined X is a start */
    ck_assert_int_eq(axxb_refine_batch(&est, AXXB_EYE_IN_HAND, s.T_bg, s.T_ct, 100, NULL),
                     AXXB_ERR_BAD_CONFIG);
}
END_TEST

/* Camera poses that no chain fits (random), from an ok start: the fit never settles,
 * and says so instead of reporting the X it stopped at. */
START_TEST(test_batch_data_no_chain_fits_fail) {
    static tu_stream s;
    int m;
    for (m = 0; m < 2; m++) {
        axxb_estimate est, before;
        axxb_batch_info info;
        tu_rng g;
        int i;
        tu_scattered_stream(&s, MOUNTS[m], 120, 21u + (uint64_t)m);
        tu_rng_init(&g, 17);
        for (i = 0; i < s.n; i++) tu_random_tf(&g, &s.T_ct[i], 0.0, 3.0, 1.0);
        start_at(&est, &s.X);
        before = est;
        ck_assert_int_eq(axxb_refine_batch(&est, MOUNTS[m], s.T_bg, s.T_ct, 120, &info),
                         AXXB_ERR_SOLVER);
        ck_assert_int_eq(memcmp(&est, &before, sizeof est), 0);
        ck_assert_int_eq(info.iterations, 30);
    }
}
END_TEST

/* Each sample written three times, as a logger holding its value writes it: the
 * copies are left out and counted, and the fit is the one of the samples alone (to its
 * convergence). They used to weigh each sample three times: sigmas 1.7x too small. */
START_TEST(test_batch_leaves_repeats_out) {
    static tu_stream s, copies;
    axxb_estimate est, est_copies;
    axxb_batch_info info, info_copies;
    double rot, trans;
    tu_rng g;
    int i;
    tu_rng_init(&g, 19);
    tu_smooth_stream(&g, &s, AXXB_EYE_IN_HAND, 120, 0.5, 0.15);
    tu_add_benchmark_noise(&g, &s);
    ck_assert_int_eq(online(&s, &est), AXXB_OK);
    est_copies = est;
    for (i = 0; i < 3 * 120; i++) {
        copies.T_bg[i] = s.T_bg[i / 3];
        copies.T_ct[i] = s.T_ct[i / 3];
    }
    ck_assert_int_eq(axxb_refine_batch(&est, AXXB_EYE_IN_HAND, s.T_bg, s.T_ct, 120, &info),
                     AXXB_OK);
    ck_assert_int_eq(axxb_refine_batch(&est_copies, AXXB_EYE_IN_HAND, copies.T_bg, copies.T_ct,
                                       360, &info_copies),
                     AXXB_OK);
    ck_assert_uint_eq(info_copies.samples_repeated, 240);
    ck_assert_uint_eq(info_copies.samples_used, info.samples_used);
    tu_tf_error(&est.X, &est_copies.X, &rot, &trans);
    ck_assert_msg(rot < 1e-4 * est.sigma_rot_rad && trans < 1e-4 * est.sigma_trans_m,
                  "%g rad, %g m apart", rot, trans);
    ck_assert_double_eq_tol(est_copies.sigma_trans_m / est.sigma_trans_m, 1.0, 1e-3);
}
END_TEST

/* Poses axxb_tf_check refuses are left out and counted: the fit is the one without
 * them (to its convergence, a millionth of a sigma). */
START_TEST(test_batch_skips_invalid_poses) {
    static tu_stream s, clean;
    axxb_estimate est, est_clean;
    axxb_batch_info info, info_clean;
    double rot, trans;
    tu_rng g;
    int i, k = 0;
    tu_rng_init(&g, 13);
    tu_smooth_stream(&g, &s, AXXB_EYE_TO_HAND, 120, 0.5, 0.15);
    tu_add_benchmark_noise(&g, &s);
    ck_assert_int_eq(online(&s, &est), AXXB_OK);
    est_clean = est;
    clean = s;
    s.T_ct[10].m[0][0] = NAN;
    s.T_bg[40].m[3][0] = 0.5;           /* not rigid */
    s.T_ct[77].m[1][3] = 1e31;          /* beyond AXXB_MAX_COORDINATE */
    for (i = 0; i < 120; i++)
        if (i != 10 && i != 40 && i != 77) {
            clean.T_bg[k] = s.T_bg[i];
            clean.T_ct[k++] = s.T_ct[i];
        }
    ck_assert_int_eq(axxb_refine_batch(&est, AXXB_EYE_TO_HAND, s.T_bg, s.T_ct, 120, &info),
                     AXXB_OK);
    ck_assert_int_eq(axxb_refine_batch(&est_clean, AXXB_EYE_TO_HAND, clean.T_bg, clean.T_ct, 117,
                                       &info_clean),
                     AXXB_OK);
    ck_assert_uint_eq(info.samples_invalid, 3);
    ck_assert_uint_eq(info.samples_used, info_clean.samples_used);
    tu_tf_error(&est.X, &est_clean.X, &rot, &trans);
    ck_assert_msg(rot < 1e-4 * est.sigma_rot_rad && trans < 1e-4 * est.sigma_trans_m,
                  "%g rad, %g m apart", rot, trans);
}
END_TEST

#endif

Suite *batch_suite(void) {
    Suite *s = suite_create("batch");
    TCase *tc = tcase_create("refine");
#ifndef AXXB_NO_BATCH
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, test_batch_exact_data_give_x);
    tcase_add_test(tc, test_batch_keeps_good_samples);
    tcase_add_test(tc, test_batch_converges_from_a_start_many_sigmas_off);
    tcase_add_test(tc, test_batch_noisy_streams_measure_their_noise);
    tcase_add_test(tc, test_batch_leaves_outliers_out);
    tcase_add_test(tc, test_batch_unit_invariance);
    tcase_add_test(tc, test_batch_refuses_bad_calls);
    tcase_add_test(tc, test_batch_data_no_chain_fits_fail);
    tcase_add_test(tc, test_batch_skips_invalid_poses);
    tcase_add_test(tc, test_batch_leaves_repeats_out);
#endif
    suite_add_tcase(s, tc);
    return s;
}
