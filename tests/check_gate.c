/* The fused mode's outlier gate: running medians, verdicts on clean and corrupted
 * streams, pending samples, the gate switched off, unit invariance with the gate. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"
#include "testutil.h"

#define N 200

START_TEST(test_median_buffer) {
    axxb_median_buf b;
    int i;
    axxb__median_clear(&b);
    ck_assert(isinf(axxb__median_of(&b)));
    axxb__median_push(&b, 5.0);
    axxb__median_push(&b, 1.0);
    axxb__median_push(&b, 3.0);
    ck_assert_double_eq(axxb__median_of(&b), 3.0);
    axxb__median_push(&b, 4.0);
    ck_assert_double_eq(axxb__median_of(&b), 3.5); /* even count: the middle two's mean */
    /* a full buffer forgets its oldest: after 0..99 it holds 36..99 */
    axxb__median_clear(&b);
    for (i = 0; i < 100; i++) axxb__median_push(&b, (double)i);
    ck_assert_uint_eq(b.n, AXXB_GATE_BUF);
    ck_assert_double_eq(axxb__median_of(&b), 100.0 - AXXB_GATE_BUF / 2.0 - 0.5);
}
END_TEST

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The selection against a sort, on every fill level, with ties and sorted runs: the
 * partition's index arithmetic is where a median goes wrong. */
START_TEST(test_median_matches_a_sort) {
    axxb_median_buf b;
    double ref[AXXB_GATE_BUF];
    tu_rng g;
    int trial, n, i;
    tu_rng_init(&g, 408);
    for (trial = 0; trial < 400; trial++) {
        int kind = trial % 5; /* random, few distinct values, ascending, descending,
                                 all alike */
        axxb__median_clear(&b);
        n = 1 + trial % AXXB_GATE_BUF;
        for (i = 0; i < n; i++) {
            double v = kind == 0   ? tu_uniform(&g, 0.0, 1.0)
                       : kind == 1 ? (double)(int)tu_uniform(&g, 0.0, 3.0)
                       : kind == 2 ? (double)i
                       : kind == 3 ? (double)(n - i)
                                   : 7.0;
            axxb__median_push(&b, v);
            ref[i] = (double)(float)v;
        }
        qsort(ref, (size_t)n, sizeof ref[0], cmp_double);
        ck_assert_double_eq(axxb__median_of(&b),
                            n % 2 ? ref[n / 2] : 0.5 * (ref[n / 2 - 1] + ref[n / 2]));
    }
}
END_TEST

/* The buffer kept sorted as values come and go: over a long run of pushes, with ties
 * and runs, the median is the sort's of the newest AXXB_GATE_BUF values after every
 * push (the oldest must leave from the right place, a tie included), and a NaN counts
 * as +inf. */
START_TEST(test_median_window_matches_a_sort) {
    axxb_median_buf b;
    double hist[600], ref[AXXB_GATE_BUF];
    tu_rng g;
    int i, j, n, kind;
    tu_rng_init(&g, 409);
    for (kind = 0; kind < 3; kind++) {
        axxb__median_clear(&b);
        for (i = 0; i < 600; i++) {
            double v = kind == 0   ? tu_uniform(&g, 0.0, 1.0)
                       : kind == 1 ? (double)(int)tu_uniform(&g, 0.0, 4.0)
                                   : (double)((i / 100) % 2 ? 600 - i : i);
            if (i == 300) v = NAN;
            axxb__median_push(&b, v);
            hist[i] = isnan(v) ? (double)INFINITY : (double)(float)v;
            n = i + 1 < AXXB_GATE_BUF ? i + 1 : AXXB_GATE_BUF;
            for (j = 0; j < n; j++) ref[j] = hist[i + 1 - n + j];
            qsort(ref, (size_t)n, sizeof ref[0], cmp_double);
            ck_assert_double_eq(axxb__median_of(&b),
                                n % 2 ? ref[n / 2] : 0.5 * (ref[n / 2 - 1] + ref[n / 2]));
            for (j = 1; j < n; j++) ck_assert(b.sorted[j - 1] <= b.sorted[j]);
        }
    }
}
END_TEST

static void init_fused(axxb_calib *c, axxb_mount mount, double sigmas, double length_unit) {
    axxb_config cfg;
    axxb_config_default(&cfg);
    cfg.mount = mount;
    cfg.mode = AXXB_MODE_FUSED;
    cfg.fused_gate_sigmas = sigmas;
    cfg.max_translation_m *= length_unit;
    ck_assert_int_eq(axxb_init(c, &cfg), AXXB_OK);
}

/* Outcome counts of a whole stream, and the last result, its estimate brought up to
 * date at the end of the stream (axxb_refresh), as a batch user does. */
typedef struct {
    int count[AXXB_OUTCOME_COUNT];
    axxb_result last;
} run_summary;

static void run(axxb_calib *c, const tu_stream *s, run_summary *sum) {
    int i;
    memset(sum, 0, sizeof *sum);
    for (i = 0; i < s->n; i++) {
        ck_assert_int_eq(axxb_push(c, &s->T_bg[i], &s->T_ct[i], &sum->last), AXXB_OK);
        sum->count[sum->last.outcome]++;
    }
    (void)axxb_refresh(c);
    (void)axxb_estimate_get(c, &sum->last.estimate);
}

/* Data that contradict A X = X B (the wrong mount, a transform inverted, mixed units)
 * are a status of their own, not no_motion: their rotations spread as any others, but
 * no X makes them agree; contradiction says which data do. Consistent data at ten
 * times the benchmark's rotation noise are not. */
START_TEST(test_contradicting_data_are_inconsistent) {
    static tu_stream s, t, u;
    static axxb_calib c;
    run_summary sum;
    tu_rng g;
    int i, j;
    tu_rng_init(&g, 409);
    tu_smooth_stream(&g, &s, AXXB_EYE_TO_HAND, N, 0.5, 0.15);
    t = s;
    tu_add_benchmark_noise(&g, &s);
    init_fused(&c, AXXB_EYE_TO_HAND, 4.0, 1.0);
    run(&c, &s, &sum);
    ck_assert_int_eq(sum.last.estimate.status, AXXB_OK);
    ck_assert_int_eq(sum.last.estimate.contradiction, AXXB_CONTRADICTION_NONE);
    /* camera translations in millimetres, the robot's in metres: the rotations fit
     * and the translations say it */
    u = s;
    for (i = 0; i < u.n; i++)
        for (j = 0; j < 3; j++) u.T_ct[i].m[j][3] *= 1000.0;
    init_fused(&c, AXXB_EYE_TO_HAND, 4.0, 1.0);
    run(&c, &u, &sum);
    ck_assert_int_eq(sum.last.estimate.status, AXXB_ERR_INCONSISTENT);
    ck_assert_int_eq(sum.last.estimate.contradiction, AXXB_CONTRADICTION_TRANSLATIONS);
    ck_assert_double_lt(sum.last.estimate.residual_rot_rad, 0.07);
    /* the wrong mount: with the gate off every sample is in the solve, whose
     * rotation residual says it; with the gate on, a run of samples agrees and the gate
     * rejects the rest against their X, and the count of rejections says it (without
     * the change watch; with it, the end of the run is taken for a change of X, once,
     * and the next run is too short: its own solve, or the count, says it) */
    init_fused(&c, AXXB_EYE_IN_HAND, 0.0, 1.0);
    run(&c, &s, &sum);
    ck_assert_int_eq(sum.last.estimate.status, AXXB_ERR_INCONSISTENT);
    ck_assert_double_gt(sum.last.estimate.residual_rot_rad, 0.07);
    ck_assert_int_eq(sum.last.estimate.contradiction, AXXB_CONTRADICTION_ROTATIONS);
    init_fused(&c, AXXB_EYE_IN_HAND, 4.0, 1.0);
    run(&c, &s, &sum);
    ck_assert_int_eq(sum.last.estimate.status, AXXB_ERR_INCONSISTENT);
    ck_assert_uint_gt(sum.last.estimate.rejected_screw + sum.last.estimate.rejected_residual,
                      sum.last.estimate.samples_accepted);
    ck_assert_uint_le(sum.last.estimate.stream_changes, 1);
    if (sum.last.estimate.stream_changes == 0)
        ck_assert_int_eq(sum.last.estimate.contradiction, AXXB_CONTRADICTION_OUTLIERS);
    else
        ck_assert_int_ne(sum.last.estimate.contradiction, AXXB_CONTRADICTION_NONE);
    for (i = 0; i < s.n; i++) axxb_tf_inv(&s.T_ct[i], &s.T_ct[i]); /* T_target_camera */
    init_fused(&c, AXXB_EYE_TO_HAND, 4.0, 1.0);
    run(&c, &s, &sum);
    ck_assert_int_eq(sum.last.estimate.status, AXXB_ERR_INCONSISTENT);
    ck_assert_int_ne(sum.last.estimate.contradiction, AXXB_CONTRADICTION_NONE);
    for (i = 0; i < t.n; i++) { /* 0.02 rad a component on each pose */
        tu_perturb(&g, &t.T_bg[i], 0.02, 0.002);
        tu_perturb(&g, &t.T_ct[i], 0.02, 0.002);
    }
    init_fused(&c, AXXB_EYE_TO_HAND, 4.0, 1.0);
    run(&c, &t, &sum);
    ck_assert_int_eq(sum.last.estimate.status, AXXB_OK);
    ck_assert_double_lt(sum.last.estimate.residual_rot_rad, 0.07);
}
END_TEST

/* A stream that turns into outliers (3 of every 4 camera poses random after 40 clean
 * samples): while the gate has rejected more samples than it accepted, the estimate is
 * reported inconsistent, and no push reports a calibration to use then, nor a
 * covariance, sigmas or a scale (axxb.h). */
START_TEST(test_outlier_majority_claims_nothing) {
    static tu_stream s;
    static axxb_calib c;
    axxb_result r;
    tu_rng g;
    int i, k, inconsistent = 0;
    tu_rng_init(&g, 410);
    tu_smooth_stream(&g, &s, AXXB_EYE_IN_HAND, N, 0.5, 0.15);
    tu_add_benchmark_noise(&g, &s);
    for (i = 40; i < s.n; i++)
        if (i % 4 != 0) tu_random_tf(&g, &s.T_ct[i], 0.0, AXXB_PI, 0.5);
    init_fused(&c, AXXB_EYE_IN_HAND, 4.0, 1.0);
    for (i = 0; i < s.n; i++) {
        ck_assert_int_eq(axxb_push(&c, &s.T_bg[i], &s.T_ct[i], &r), AXXB_OK);
        if (r.estimate.status == AXXB_OK) continue;
        ck_assert_int_eq(r.calibrated, 0);
        ck_assert(isinf(r.estimate.sigma_rot_rad) || r.estimate.sigma_rot_rad == 0.0);
        for (k = 0; k < 36; k++) ck_assert_double_eq(r.estimate.cov[k / 6][k % 6], 0.0);
        inconsistent += r.estimate.status == AXXB_ERR_INCONSISTENT;
        /* the accepted samples fit their X: the counts are what contradict it */
        if (r.estimate.status == AXXB_ERR_INCONSISTENT)
            ck_assert_int_eq(r.estimate.contradiction, AXXB_CONTRADICTION_OUTLIERS);
    }
    ck_assert_int_gt(inconsistent, 0);
    ck_assert_uint_eq(axxb_ring_capacity(), AXXB_RING_CAP);
}
END_TEST

/* A claim withdrawn and renewed: outliers in 3 of 4 camera poses from sample 30 to 110,
 * then clean ones again. calibrations counts only the X's the status reports ok: none
 * while the report is inconsistent, not the final refresh's, and the push that makes
 * the status ok again reports a calibration, as the first one does (axxb.h). */
START_TEST(test_a_withdrawn_claim_counts_no_calibrations) {
    static tu_stream s;
    static axxb_calib c;
    axxb_result r;
    axxb_estimate e;
    axxb_status was = AXXB_ERR_TOO_FEW_MOTIONS;
    uint64_t calibrations = 0;
    tu_rng g;
    int i, withdrawn = 0, renewed = 0;
    tu_rng_init(&g, 411);
    tu_smooth_stream(&g, &s, AXXB_EYE_IN_HAND, N, 0.5, 0.15);
    tu_add_benchmark_noise(&g, &s);
    for (i = 30; i < 110; i++)
        if (i % 4 != 0) tu_random_tf(&g, &s.T_ct[i], 0.0, AXXB_PI, 0.5);
    init_fused(&c, AXXB_EYE_IN_HAND, 4.0, 1.0);
    for (i = 0; i < s.n; i++) {
        ck_assert_int_eq(axxb_push(&c, &s.T_bg[i], &s.T_ct[i], &r), AXXB_OK);
        ck_assert_uint_eq(r.estimate.calibrations, calibrations + (r.calibrated ? 1u : 0u));
        if (r.estimate.status == AXXB_OK && was != AXXB_OK) {
            ck_assert_msg(r.calibrated, "sample %d: ok again without a calibration", i + 1);
            renewed += calibrations > 0;
        }
        withdrawn += was == AXXB_OK && r.estimate.status == AXXB_ERR_INCONSISTENT;
        calibrations = r.estimate.calibrations;
        was = r.estimate.status;
    }
    ck_assert_int_gt(withdrawn, 0);
    ck_assert_int_gt(renewed, 0);
    ck_assert_int_eq(was, AXXB_OK);
    /* the same samples cut where the report is inconsistent: the refresh claims none */
    init_fused(&c, AXXB_EYE_IN_HAND, 4.0, 1.0);
    for (i = 0; i < 100; i++) ck_assert_int_eq(axxb_push(&c, &s.T_bg[i], &s.T_ct[i], &r), AXXB_OK);
    ck_assert_int_eq(r.estimate.status, AXXB_ERR_INCONSISTENT);
    ck_assert_int_eq(axxb_refresh(&c), AXXB_ERR_INCONSISTENT);
    ck_assert_int_eq(axxb_estimate_get(&c, &e), AXXB_ERR_INCONSISTENT);
    ck_assert_uint_eq(e.calibrations, r.estimate.calibrations);
}
END_TEST

/* One bad sample among the first 30, while the residual test cannot judge yet (its
 * scales learn from the samples after the 20th), must not stay in the statistics:
 * a copy of sample `at` with the robot 2.5 m off (its motions too long for rule 3 to
 * let the screw test judge), or, with an unknown scale (screw tests on angles only),
 * with the camera 1 m off. The stream ends ok, with X within half a sigma of the clean
 * stream's (measured: 0.22 at most; and the scale within 0.5%). It used to end
 * inconsistent (a robot glitch accepted untested, after the 20th sample), or ok with
 * the scale 31-40% off: 17 to 307 sigmas in translation. */
static void run_with_glitch(axxb_calib *c, const tu_stream *s, int at, int robot,
                            axxb_estimate *e) {
    axxb_result r;
    axxb_tf bad;
    int i;
    for (i = 0; i < s->n; i++) {
        ck_assert_int_eq(axxb_push(c, &s->T_bg[i], &s->T_ct[i], &r), AXXB_OK);
        if (i != at) continue;
        bad = robot ? s->T_bg[i] : s->T_ct[i];
        bad.m[0][3] += robot ? 2.5 : 1.0;
        ck_assert_int_eq(robot ? axxb_push(c, &bad, &s->T_ct[i], &r)
                               : axxb_push(c, &s->T_bg[i], &bad, &r),
                         AXXB_OK);
    }
    (void)axxb_refresh(c);
    (void)axxb_estimate_get(c, e);
}

START_TEST(test_an_early_glitch_does_not_stay) {
    static tu_stream s;
    static axxb_calib c;
    static const int at[] = {12, 25, 29};
    axxb_config cfg;
    axxb_estimate clean, e;
    tu_rng g;
    int k, m, robot;
    double rot, trans;
    if (AXXB_RING_CAP < 32) { /* the early samples must still be in the ring */
        printf("gate early glitch: skipped at ring capacity %d (< 32)\n", AXXB_RING_CAP);
        return;
    }
    for (m = 0; m < 2; m++) {
        axxb_mount mount = m ? AXXB_EYE_TO_HAND : AXXB_EYE_IN_HAND;
        tu_rng_init(&g, 420 + (uint64_t)m);
        tu_smooth_stream(&g, &s, mount, 150, 0.5, 0.15);
        tu_add_benchmark_noise(&g, &s);
        for (robot = 0; robot < 2; robot++) {
            axxb_config_default(&cfg);
            cfg.mount = mount;
            cfg.unknown_scale = !robot;
            ck_assert_int_eq(axxb_init(&c, &cfg), AXXB_OK);
            run_with_glitch(&c, &s, -1, robot, &clean);
            ck_assert_int_eq(clean.status, AXXB_OK);
            for (k = 0; k < 3; k++) {
                ck_assert_int_eq(axxb_init(&c, &cfg), AXXB_OK);
                run_with_glitch(&c, &s, at[k], robot, &e);
                tu_tf_error(&e.X, &clean.X, &rot, &trans);
                printf("gate early glitch (%s, %s at sample %d): %s, %.3g sigma rotation, "
                       "%.3g sigma translation from the clean X, scale %.6g (clean %.6g)\n",
                       m ? "eye-to-hand" : "eye-in-hand",
                       robot ? "robot 2.5 m off" : "camera 1 m off, unknown scale",
                       at[k] + 1, axxb_status_name(e.status), rot / clean.sigma_rot_rad,
                       trans / clean.sigma_trans_m, e.scale, clean.scale);
                ck_assert_int_eq(e.status, AXXB_OK);
                ck_assert_double_le(rot, 0.5 * clean.sigma_rot_rad);
                ck_assert_double_le(trans, 0.5 * clean.sigma_trans_m);
                ck_assert_double_le(fabs(e.scale / clean.scale - 1.0), 0.005);

            }
        }
    }
}
END_TEST

/* A glitch that unsettles the estimate (camera 1 m off, unknown scale, on short smooth
 * streams: the scale's solve has little to go on) must not switch off the residual
 * test that finds it out: the gate judges by the last ok estimate while the current
 * one is not. Every one of these 12 streams, glitched at any sample from the 13th
 * to the fourth-last, ends ok with the scale within 0.5% of the clean stream's. It
 * used to end no_scale (79), or ok with the scale up to 2.5 times the clean one (25),
 * on 104 of the 420. A glitch earlier than the 13th comes before the first estimate
 * (axxb.h, unknown_scale). */
START_TEST(test_a_glitch_that_unsettles_the_estimate_does_not_stay) {
    static tu_stream s;
    static axxb_calib c;
    axxb_config cfg;
    axxb_estimate clean, e;
    tu_rng g;
    int at, m, seed, n, failed = 0;
    if (AXXB_RING_CAP < 32) { /* the recheck finds it among the keyframes */
        printf("gate unsettling glitch: skipped at ring capacity %d (< 32)\n", AXXB_RING_CAP);
        return;
    }
    for (n = 40; n <= 60; n += 20)
        for (seed = 0; seed < 6; seed++) {
            m = seed % 2;
            tu_rng_init(&g, 700 + (uint64_t)seed);
            tu_smooth_stream(&g, &s, (axxb_mount)m, n, 0.5, 0.15);
            tu_add_benchmark_noise(&g, &s);
            axxb_config_default(&cfg);
            cfg.mount = (axxb_mount)m;
            cfg.unknown_scale = 1;
            ck_assert_int_eq(axxb_init(&c, &cfg), AXXB_OK);
            run_with_glitch(&c, &s, -1, 0, &clean);
            ck_assert_int_eq(clean.status, AXXB_OK);
            for (at = 12; at < n - 3; at++) {
                ck_assert_int_eq(axxb_init(&c, &cfg), AXXB_OK);
                run_with_glitch(&c, &s, at, 0, &e);
                if (e.status == AXXB_OK && fabs(e.scale / clean.scale - 1.0) <= 0.005) continue;
                printf("gate unsettling glitch: %d samples, seed %d, at sample %d: %s, scale "
                       "%.4g (clean %.4g)\n", n, seed, at + 1, axxb_status_name(e.status),
                       e.scale, clean.scale);
                failed++;
            }
        }
    ck_assert_int_eq(failed, 0);
}
END_TEST

/* The same on a stream whose X is determined from the first samples on (robot poses
 * scattered, every motion informative): the statistics are tested again as soon as
 * they hold 20 samples and an X, while the ring still holds the first one. A camera
 * 1 m off right after the first sample stayed in (scale 19% off, reported ok) while
 * the test waited for the residual scales, by which time it had left the ring. A
 * smooth start, ok only later, cannot look back so far (axxb.h, unknown_scale). */
START_TEST(test_a_glitch_at_the_start_does_not_stay) {
    static tu_stream s;
    static axxb_calib c;
    axxb_config cfg;
    axxb_estimate clean, e;
    tu_rng g;
    if (AXXB_RING_CAP < 32) {
        printf("gate glitch at the start: skipped at ring capacity %d (< 32)\n", AXXB_RING_CAP);
        return;
    }
    tu_scattered_stream(&s, AXXB_EYE_IN_HAND, 80, 31);
    tu_rng_init(&g, 431);
    tu_add_benchmark_noise(&g, &s);
    axxb_config_default(&cfg);
    cfg.unknown_scale = 1;
    ck_assert_int_eq(axxb_init(&c, &cfg), AXXB_OK);
    run_with_glitch(&c, &s, -1, 0, &clean);
    ck_assert_int_eq(axxb_init(&c, &cfg), AXXB_OK);
    run_with_glitch(&c, &s, 0, 0, &e);
    printf("gate glitch at the start (camera 1 m off at sample 2, unknown scale): %s, scale "
           "%.6g (clean %.6g), %llu evicted\n",
           axxb_status_name(e.status), e.scale, clean.scale,
           (unsigned long long)e.keyframes_evicted);
    ck_assert_int_eq(clean.status, AXXB_OK);
    ck_assert_int_eq(e.status, AXXB_OK);
    ck_assert_double_le(fabs(e.scale / clean.scale - 1.0), 0.005);
}
END_TEST

/* Noise-free: the gate rejects nothing, and every sample it held back as pending is
 * verified in the end, or counted as dropped (a ring too small to hold them all:
 * none at the default capacity); X is exact. */
START_TEST(test_exact_stream_all_samples_accepted) {
    static tu_stream s;
    static axxb_calib c;
    run_summary sum;
    double rot, trans;
    tu_rng g;
    tu_rng_init(&g, 401);
    tu_smooth_stream(&g, &s, AXXB_EYE_IN_HAND, N, 0.5, 0.15);
    init_fused(&c, AXXB_EYE_IN_HAND, 4.0, 1.0);
    run(&c, &s, &sum);
    ck_assert_int_gt(sum.count[AXXB_OUTCOME_PENDING], 0);
    ck_assert_int_eq(sum.count[AXXB_OUTCOME_REJECT_SCREW], 0);
    ck_assert_int_eq(sum.count[AXXB_OUTCOME_REJECT_RESIDUAL], 0);
    ck_assert_uint_eq(sum.last.estimate.samples_accepted + sum.last.estimate.pending_dropped, N);
    if (AXXB_RING_CAP >= 32) ck_assert_uint_eq(sum.last.estimate.pending_dropped, 0);
    ck_assert_uint_eq(sum.last.estimate.keyframes_evicted, 0);
    ck_assert_int_eq(sum.last.estimate.status, AXXB_OK);
    tu_tf_error(&sum.last.estimate.X, &s.X, &rot, &trans);
    ck_assert_double_le(rot, 1e-9);
    ck_assert_double_le(trans, 1e-9);
    ck_assert_double_le(sum.last.estimate.consistency_rot_rad, 1e-9);
    ck_assert_double_le(sum.last.estimate.consistency_trans_m, 1e-9);
}
END_TEST

/* The benchmark's noise: hardly any good sample is lost (a 4-sigma test), and the
 * consistency residual is of the order of the noise. */
START_TEST(test_noisy_stream_few_false_rejections) {
    static tu_stream s;
    static axxb_calib c;
    run_summary sum;
    tu_rng g;
    int mount;
    for (mount = 0; mount < 2; mount++) {
        tu_rng_init(&g, 402 + (uint64_t)mount);
        tu_smooth_stream(&g, &s, (axxb_mount)mount, N, 0.5, 0.15);
        tu_add_benchmark_noise(&g, &s);
        init_fused(&c, (axxb_mount)mount, 4.0, 1.0);
        run(&c, &s, &sum);
        ck_assert_int_le(sum.count[AXXB_OUTCOME_REJECT_SCREW] +
                             sum.count[AXXB_OUTCOME_REJECT_RESIDUAL], N / 50);
        ck_assert_uint_ge(sum.last.estimate.samples_accepted + sum.last.estimate.pending_dropped,
                          N - N / 20);
        ck_assert_int_eq(sum.last.estimate.status, AXXB_OK);
        /* per motion, noise of a few mrad and mm */
        ck_assert_double_gt(sum.last.estimate.consistency_rot_rad, 1e-4);
        ck_assert_double_lt(sum.last.estimate.consistency_rot_rad, 0.02);
        ck_assert_double_gt(sum.last.estimate.consistency_trans_m, 1e-4);
        ck_assert_double_lt(sum.last.estimate.consistency_trans_m, 0.05);
    }
}
END_TEST

/* Replace every tenth camera pose (from the third on) by a random pose: gross
 * outliers. */
static int corrupt(tu_rng *g, tu_stream *s, unsigned char is_outlier[TU_MAX_N]) {
    int i, n = 0;
    memset(is_outlier, 0, TU_MAX_N);
    for (i = 2; i < s->n; i += 10) {
        tu_random_tf(g, &s->T_ct[i], 0.0, AXXB_PI, 0.5);
        s->T_ct[i].m[2][3] += 0.7;
        is_outlier[i] = 1;
        n++;
    }
    return n;
}

/* 10% gross outliers: none reaches the statistics, almost every one is rejected by
 * name (the others stay pending until they fall out of the ring), and X is as good
 * as on the clean stream; with the gate off, the same stream ruins X. Needs a ring of
 * 8 or more (axxb.h, AXXB_RING_CAP): with fewer keyframes a vote is one or two
 * motions, and an outlier can win it. */
START_TEST(test_gross_outliers_are_rejected) {
    static tu_stream clean, s;
    static axxb_calib c;
    static unsigned char is_outlier[TU_MAX_N];
    run_summary sum;
    double rot, trans, rot_clean, trans_clean, rot_off, trans_off;
    tu_rng g;
    int i, mount, n_out;
    if (AXXB_RING_CAP < 8) {
        printf("gate outliers: skipped at ring capacity %d (< 8)\n", AXXB_RING_CAP);
        return;
    }
    for (mount = 0; mount < 2; mount++) {
        tu_rng_init(&g, 404 + (uint64_t)mount);
        tu_smooth_stream(&g, &clean, (axxb_mount)mount, N, 0.5, 0.15);
        tu_add_benchmark_noise(&g, &clean);
        s = clean;
        n_out = corrupt(&g, &s, is_outlier);

        init_fused(&c, (axxb_mount)mount, 4.0, 1.0);
        run(&c, &clean, &sum);
        tu_tf_error(&sum.last.estimate.X, &clean.X, &rot_clean, &trans_clean);

        init_fused(&c, (axxb_mount)mount, 4.0, 1.0);
        memset(&sum, 0, sizeof sum);
        for (i = 0; i < s.n; i++) {
            ck_assert_int_eq(axxb_push(&c, &s.T_bg[i], &s.T_ct[i], &sum.last), AXXB_OK);
            if (is_outlier[i]) {
                ck_assert(sum.last.outcome == AXXB_OUTCOME_REJECT_SCREW ||
                          sum.last.outcome == AXXB_OUTCOME_REJECT_RESIDUAL ||
                          sum.last.outcome == AXXB_OUTCOME_PENDING);
                sum.count[sum.last.outcome]++;
            }
        }
        (void)axxb_refresh(&c);
        (void)axxb_estimate_get(&c, &sum.last.estimate);
        ck_assert_int_ge(sum.count[AXXB_OUTCOME_REJECT_SCREW] +
                             sum.count[AXXB_OUTCOME_REJECT_RESIDUAL], n_out - 2);
        ck_assert_uint_eq(sum.last.estimate.rejected_screw + sum.last.estimate.rejected_residual >=
                              (uint64_t)(n_out - 2), 1);
        ck_assert_uint_le(sum.last.estimate.samples_accepted, (uint64_t)(N - n_out));
        ck_assert_int_eq(sum.last.estimate.status, AXXB_OK);
        tu_tf_error(&sum.last.estimate.X, &s.X, &rot, &trans);
        ck_assert_double_le(rot, 1.5 * rot_clean + 2e-4);
        ck_assert_double_le(trans, 1.5 * trans_clean + 2e-4);

        init_fused(&c, (axxb_mount)mount, 0.0, 1.0);
        run(&c, &s, &sum);
        tu_tf_error(&sum.last.estimate.X, &s.X, &rot_off, &trans_off);
        ck_assert_double_gt(rot_off, 10.0 * rot);
    }
}
END_TEST

/* A batch of a handful of poses, as taken by hand: every sample of 6 to 12 noisy ones
 * is verified by the end of the stream (the first keyframes are judged against each
 * other once the scales are trusted; before that, a batch of 7 ended with 5 samples
 * pending and too_few_motions), and an outlier among 7 is kept out while the other 6
 * calibrate. */
START_TEST(test_small_batches_are_verified) {
    static tu_stream s;
    static axxb_calib c;
    run_summary sum;
    double rot, trans;
    tu_rng g;
    int i, n, mount;
    if (AXXB_RING_CAP < 12) { /* the batch must fit the ring to be judged whole */
        printf("gate small batches: skipped at ring capacity %d (< 12)\n", AXXB_RING_CAP);
        return;
    }
    for (mount = 0; mount < 2; mount++)
        for (n = 6; n <= 12; n++) {
            tu_scattered_stream(&s, (axxb_mount)mount, n, 430 + (uint64_t)n);
            tu_rng_init(&g, 440 + (uint64_t)n);
            for (i = 0; i < n; i++) {
                tu_perturb(&g, &s.T_bg[i], 1e-3, 1e-3);
                tu_perturb(&g, &s.T_ct[i], 2e-3, 2e-3);
            }
            init_fused(&c, (axxb_mount)mount, 4.0, 1.0);
            run(&c, &s, &sum);
            ck_assert_int_eq(sum.last.estimate.status, AXXB_OK);
            ck_assert_uint_eq(sum.last.estimate.samples_accepted, (uint64_t)n);
            tu_tf_error(&sum.last.estimate.X, &s.X, &rot, &trans);
            ck_assert_double_le(rot, 0.02);
            ck_assert_double_le(trans, 0.02);
            if (n != 7) continue;
            tu_random_tf(&g, &s.T_ct[3], 0.0, AXXB_PI, 0.5);
            s.T_ct[3].m[2][3] += 0.7;
            init_fused(&c, (axxb_mount)mount, 4.0, 1.0);
            run(&c, &s, &sum);
            ck_assert_int_eq(sum.last.estimate.status, AXXB_OK);
            ck_assert_uint_eq(sum.last.estimate.samples_accepted, 6);
            ck_assert_uint_eq(sum.last.estimate.keyframes_evicted, 1);
        }
}
END_TEST

/* A share of the camera poses random, on streams whose every motion the gate can
 * test, 60 streams of 300 samples: every one ends ok, X as good as a clean stream's;
 * *restarts <- the statistics restarts of all of them. */
static void run_outlier_streams(double share, uint64_t *restarts) {
    static tu_stream s;
    static axxb_calib c;
    run_summary sum;
    double rot, trans, worst_rot = 0.0, worst_trans = 0.0;
    tu_rng g;
    int i, mount, seed, outliers;
    *restarts = 0;
    for (mount = 0; mount < 2; mount++)
        for (seed = 1; seed <= 30; seed++) {
            tu_scattered_stream(&s, (axxb_mount)mount, 300, 500 + (uint64_t)seed);
            tu_rng_init(&g, 600 + (uint64_t)(seed + 100 * mount));
            tu_add_benchmark_noise(&g, &s);
            for (i = outliers = 0; i < s.n; i++)
                if (tu_uniform(&g, 0.0, 1.0) < share) {
                    tu_random_tf(&g, &s.T_ct[i], 0.0, AXXB_PI, 0.5);
                    outliers += i < 8;
                }
            init_fused(&c, (axxb_mount)mount, 4.0, 1.0);
            run(&c, &s, &sum);
            tu_tf_error(&sum.last.estimate.X, &s.X, &rot, &trans);
            if (sum.last.estimate.status != AXXB_OK)
                printf("gate outliers %.0f%%: %s, seed %d, %d outliers among the first 8: %s\n",
                       100.0 * share, mount ? "eye-to-hand" : "eye-in-hand", seed, outliers,
                       axxb_status_name(sum.last.estimate.status));
            ck_assert_int_eq(sum.last.estimate.status, AXXB_OK);
            if (rot > worst_rot) worst_rot = rot;
            if (trans > worst_trans) worst_trans = trans;
            *restarts += sum.last.estimate.stats_restarts;
        }
    printf("gate outliers (60 streams, %.0f%% random camera poses): worst X error "
           "%.3g rad, %.3g mm, %llu statistics restarts\n", 100.0 * share, worst_rot,
           1e3 * worst_trans, (unsigned long long)*restarts);
    ck_assert_double_le(worst_rot, 1e-3);
    ck_assert_double_le(worst_trans, 1e-3);
}

/* 20%: the outliers that come among the first samples, before the noise scales are
 * worth anything, are voted in by scales they inflated themselves, and must still be
 * found out. It used to end inconsistent on 4 of these 60 streams: such a keyframe
 * kept a majority of passes from its first votes, or left the ring still in the
 * statistics, for good. */
START_TEST(test_early_outliers_do_not_stay) {
    uint64_t restarts;
    if (AXXB_RING_CAP < 32) { /* the votes need the early samples in the ring */
        printf("gate early outliers: skipped at ring capacity %d (< 32)\n", AXXB_RING_CAP);
        return;
    }
    run_outlier_streams(0.2, &restarts);
}
END_TEST

/* 40%: a motion is clean only when both its ends are (36%), so the first screw scales
 * are learnt mostly from outliers' gaps and the gate passes everything for the first
 * few dozen samples; the outliers let in then leave the ring still in the statistics.
 * The statistics, inconsistent, are restarted from the ring once the gate has found
 * its feet (calib.c, fused_solve). Without the restart 12 of these 60 streams ended
 * inconsistent. */
START_TEST(test_a_poisoned_start_is_restarted) {
    uint64_t restarts;
    if (AXXB_RING_CAP < 32) {
        printf("gate poisoned start: skipped at ring capacity %d (< 32)\n", AXXB_RING_CAP);
        return;
    }
    run_outlier_streams(0.4, &restarts);
    ck_assert_uint_gt(restarts, 0);
}
END_TEST

/* A wrong mount is never ok, at any ring capacity: the statistics restart (calib.c,
 * fused_solve) drops the samples that left the ring, and a ring of 3 restarted to
 * its 3 keyframes, which any X fits exactly, made it ok, 98-167 deg off, on 28 of 40
 * streams (a review); a restart keeps 8 or more. */
START_TEST(test_a_wrong_mount_is_never_ok) {
    static tu_stream s;
    static axxb_calib c;
    run_summary sum;
    tu_rng g;
    int mount, seed, ok_pushes;
    for (mount = 0; mount < 2; mount++)
        for (seed = 1; seed <= 20; seed++) {
            int i;
            tu_scattered_stream(&s, (axxb_mount)mount, 300, 700 + (uint64_t)seed);
            tu_rng_init(&g, 800 + (uint64_t)(seed + 100 * mount));
            tu_add_benchmark_noise(&g, &s);
            init_fused(&c, (axxb_mount)(1 - mount), 4.0, 1.0);
            for (i = ok_pushes = 0; i < s.n; i++) {
                ck_assert_int_eq(axxb_push(&c, &s.T_bg[i], &s.T_ct[i], &sum.last), AXXB_OK);
                ok_pushes += sum.last.estimate.status == AXXB_OK && i >= 50;
            }
            (void)axxb_refresh(&c);
            (void)axxb_estimate_get(&c, &sum.last.estimate);
            ck_assert_int_eq(sum.last.estimate.status, AXXB_ERR_INCONSISTENT);
            ck_assert_int_eq(ok_pushes, 0);
        }
}
END_TEST

/* fused_gate_sigmas = 0: every sample goes straight into the statistics. */
START_TEST(test_gate_off_accepts_every_sample) {
    static tu_stream s;
    static axxb_calib c;
    run_summary sum;
    tu_rng g;
    tu_rng_init(&g, 406);
    tu_smooth_stream(&g, &s, AXXB_EYE_TO_HAND, 50, 0.5, 0.15);
    tu_add_benchmark_noise(&g, &s);
    init_fused(&c, AXXB_EYE_TO_HAND, 0.0, 1.0);
    run(&c, &s, &sum);
    ck_assert_int_eq(sum.count[AXXB_OUTCOME_ACCUMULATED] + sum.count[AXXB_OUTCOME_CALIBRATED], 50);
    ck_assert_uint_eq(sum.last.estimate.samples_accepted, 50);
}
END_TEST

/* The same noisy, corrupted stream in millimetres (d scaled with it): the same
 * verdict on every sample, X's translation x1000, its rotation and the sigmas the
 * same, to 1e-9 relative. */
START_TEST(test_gate_is_unit_invariant) {
    static tu_stream s, smm;
    static axxb_calib m, mm;
    static unsigned char is_outlier[TU_MAX_N];
    axxb_result rm, rmm;
    tu_rng g;
    int i, j;
    tu_rng_init(&g, 407);
    tu_smooth_stream(&g, &s, AXXB_EYE_IN_HAND, N, 0.5, 0.15);
    tu_add_benchmark_noise(&g, &s);
    (void)corrupt(&g, &s, is_outlier);
    smm = s;
    for (i = 0; i < N; i++)
        for (j = 0; j < 3; j++) smm.T_bg[i].m[j][3] *= 1000.0, smm.T_ct[i].m[j][3] *= 1000.0;
    init_fused(&m, AXXB_EYE_IN_HAND, 4.0, 1.0);
    init_fused(&mm, AXXB_EYE_IN_HAND, 4.0, 1000.0);
    for (i = 0; i < N; i++) {
        ck_assert_int_eq(axxb_push(&m, &s.T_bg[i], &s.T_ct[i], &rm), AXXB_OK);
        ck_assert_int_eq(axxb_push(&mm, &smm.T_bg[i], &smm.T_ct[i], &rmm), AXXB_OK);
        ck_assert_int_eq(rmm.outcome, rm.outcome);
    }
    ck_assert_uint_eq(rmm.estimate.samples_accepted, rm.estimate.samples_accepted);
    tu_expect_unit_scaled(&rm.estimate, &rmm.estimate, 1000.0);
}
END_TEST

/* Deferred solves (axxb_refresh): pushing with a refresh after every sample (a solve
 * each time) and pushing with one refresh at the end accept the same samples and end
 * at the same optimum (at a ring of 8 or more); the deferred run solves far less
 * often. */
START_TEST(test_deferred_solves_reach_the_same_estimate) {
    static tu_stream s;
    static axxb_calib every, deferred;
    axxb_result r;
    axxb_estimate a, b;
    tu_rng g;
    int i, solves_every = 0, solves_deferred = 0;
    tu_rng_init(&g, 409);
    tu_smooth_stream(&g, &s, AXXB_EYE_TO_HAND, N, 0.5, 0.15);
    tu_add_benchmark_noise(&g, &s);
    init_fused(&every, AXXB_EYE_TO_HAND, 4.0, 1.0);
    init_fused(&deferred, AXXB_EYE_TO_HAND, 4.0, 1.0);
    for (i = 0; i < N; i++) {
        ck_assert_int_eq(axxb_push(&every, &s.T_bg[i], &s.T_ct[i], &r), AXXB_OK);
        (void)axxb_refresh(&every);
        ck_assert_int_eq(axxb_push(&deferred, &s.T_bg[i], &s.T_ct[i], &r), AXXB_OK);
        solves_deferred += r.outcome == AXXB_OUTCOME_CALIBRATED;
    }
    ck_assert_int_eq(axxb_refresh(&deferred), AXXB_OK);
    (void)axxb_estimate_get(&every, &a);
    (void)axxb_estimate_get(&deferred, &b);
    solves_every = (int)a.calibrations;
    printf("gate deferred solves: %d calibrations against %d with a solve a sample\n",
           (int)b.calibrations, solves_every);
    ck_assert_int_lt(solves_deferred, solves_every / 2);
    if (AXXB_RING_CAP < 8) {
        /* a vote of one or two motions: the residual test, judging by an estimate a
         * few samples older, can turn one sample (measured: 1 of 200) */
        ck_assert_int_le(llabs((long long)a.samples_accepted - (long long)b.samples_accepted), 2);
        return;
    }
    ck_assert_uint_eq(a.samples_accepted, b.samples_accepted);
    ck_assert_double_le(tu_tf_maxdiff(&a.X, &b.X), 1e-9);
}
END_TEST

/* The reported sigmas are calibrated (issue 3): over 200 trials of the benchmark's
 * streams (100 a mount, 200 samples each, the gate on), the true error is within
 * 2 sigma in at least 90% of them and within 1 sigma in 55% to 80%, for rotation
 * and for translation. */
START_TEST(test_sigmas_are_calibrated) {
    static tu_stream s;
    static axxb_calib c;
    run_summary sum;
    tu_rng g;
    int t, mount, in1[2] = {0, 0}, in2[2] = {0, 0}, trials = 0;
    tu_rng_init(&g, tu_seed("gate coverage"));
    for (mount = 0; mount < 2; mount++)
        for (t = 0; t < 100; t++, trials++) {
            double rot, trans;
            tu_smooth_stream(&g, &s, (axxb_mount)mount, N, 0.5, 0.15);
            tu_add_benchmark_noise(&g, &s);
            init_fused(&c, (axxb_mount)mount, 4.0, 1.0);
            run(&c, &s, &sum);
            ck_assert_int_eq(sum.last.estimate.status, AXXB_OK);
            tu_tf_error(&sum.last.estimate.X, &s.X, &rot, &trans);
            in1[0] += rot <= sum.last.estimate.sigma_rot_rad;
            in2[0] += rot <= 2.0 * sum.last.estimate.sigma_rot_rad;
            in1[1] += trans <= sum.last.estimate.sigma_trans_m;
            in2[1] += trans <= 2.0 * sum.last.estimate.sigma_trans_m;
        }
    printf("gate coverage (%d trials of %d samples, both mounts): rotation %.3f / %.3f, "
           "translation %.3f / %.3f within 1 / 2 sigma\n", trials, N,
           (double)in1[0] / trials, (double)in2[0] / trials, (double)in1[1] / trials,
           (double)in2[1] / trials);
    for (t = 0; t < 2; t++) {
        ck_assert_int_ge(in2[t], trials * 90 / 100);
        ck_assert_int_ge(in1[t], trials * 55 / 100);
        ck_assert_int_le(in1[t], trials * 80 / 100);
    }
}
END_TEST

Suite *gate_suite(void) {
    Suite *s = suite_create("gate");
    TCase *tc = tcase_create("gate");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, test_median_buffer);
    tcase_add_test(tc, test_median_matches_a_sort);
    tcase_add_test(tc, test_median_window_matches_a_sort);
    tcase_add_test(tc, test_exact_stream_all_samples_accepted);
    tcase_add_test(tc, test_contradicting_data_are_inconsistent);
    tcase_add_test(tc, test_outlier_majority_claims_nothing);
    tcase_add_test(tc, test_a_withdrawn_claim_counts_no_calibrations);
    tcase_add_test(tc, test_noisy_stream_few_false_rejections);
    tcase_add_test(tc, test_gross_outliers_are_rejected);
    tcase_add_test(tc, test_an_early_glitch_does_not_stay);
    tcase_add_test(tc, test_a_glitch_at_the_start_does_not_stay);
    tcase_add_test(tc, test_a_glitch_that_unsettles_the_estimate_does_not_stay);
    tcase_add_test(tc, test_small_batches_are_verified);
    tcase_add_test(tc, test_early_outliers_do_not_stay);
    tcase_add_test(tc, test_a_poisoned_start_is_restarted);
    tcase_add_test(tc, test_a_wrong_mount_is_never_ok);
    tcase_add_test(tc, test_gate_off_accepts_every_sample);
    tcase_add_test(tc, test_gate_is_unit_invariant);
    tcase_add_test(tc, test_sigmas_are_calibrated);
    tcase_add_test(tc, test_deferred_solves_reach_the_same_estimate);
    suite_add_tcase(s, tc);
    return s;
}
