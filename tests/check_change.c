/* Check suite: the fused mode's change watch (src/change.c, axxb_estimate.stream_changes).
 * A stream whose target moves, or whose camera moves on its mount, halfway through:
 * the change is found within a few samples, X is kept or dropped as it still fits or
 * not, and the stream after it calibrates as a stream of its own would; streams that do
 * not change never are taken to. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "internal.h"
#include "testutil.h"

#ifndef AXXB_NO_CHANGE_WATCH /* (else the suite is empty: the Cortex-M4F's build) */

#define N 400
#define AT 200 /* the first sample after the change */

static void init_fused(axxb_calib *c, axxb_mount mount, double length_unit) {
    axxb_config cfg;
    axxb_config_default(&cfg);
    cfg.mount = mount;
    cfg.max_translation_m *= length_unit;
    ck_assert_int_eq(axxb_init(c, &cfg), AXXB_OK);
}

/* D: 5 deg about a fixed axis and 20 mm (times unit), the change applied. */
static void change_of(axxb_tf *D, double unit) {
    const double axis[3] = {0.6, 0.0, 0.8}, t[3] = {0.0067 * unit, -0.0133 * unit,
                                                   0.0133 * unit};
    tu_tf_axis_angle(D, axis, 5.0 * AXXB_PI / 180.0, t);
}

/* From sample AT on, the target moved (T_camera_target <- T_camera_target D) or the
 * camera on its mount (T_camera_target <- D T_camera_target: X <- X D^-1). */
enum { TARGET_MOVED, CAMERA_MOVED };
static void apply_change(tu_stream *s, int what, axxb_tf *X_after, double unit) {
    axxb_tf D, Dinv, T;
    int i;
    change_of(&D, unit);
    for (i = AT; i < s->n; i++) {
        T = s->T_ct[i];
        if (what == TARGET_MOVED)
            axxb_tf_mul(&s->T_ct[i], &T, &D);
        else
            axxb_tf_mul(&s->T_ct[i], &D, &T);
    }
    *X_after = s->X;
    if (what == CAMERA_MOVED) {
        axxb_tf_inv(&Dinv, &D);
        axxb_tf_mul(X_after, &s->X, &Dinv);
    }
}

/* How far the robot turned from the first sample after the change to sample at (1-based):
 * the most, deg, from the one to any up to the other. The watch needs motions among the new
 * samples that the gate can test (10 deg by default), so no fewer samples can tell. */
static double turned_deg(const tu_stream *s, uint64_t at) {
    double most = 0.0, rot, trans;
    uint64_t i;
    for (i = AT; i < at; i++) {
        tu_tf_error(&s->T_bg[i], &s->T_bg[AT], &rot, &trans);
        if (rot > most) most = rot;
    }
    return most * 180.0 / AXXB_PI;
}

/* The calibrator's count of screw (which 0) or residual (1) rejections. */
static uint64_t last_counts(const axxb_calib *c, int which) {
    axxb_estimate e;
    (void)axxb_estimate_get(c, &e);
    return which ? e.rejected_residual : e.rejected_screw;
}

/* Runs s; *first_status_after <- the estimate's status right after the change is
 * called, *change_at <- the sample that called it (0: none), *x_at <- the sample after
 * which x_changes was 1 (0: never). */
static void run(axxb_calib *c, const tu_stream *s, axxb_estimate *last,
                axxb_status *first_status_after, uint64_t *change_at, uint64_t *x_at) {
    axxb_result r;
    uint64_t changes = 0, screw = 0, residual = 0;
    int i;
    *change_at = *x_at = 0;
    *first_status_after = AXXB_OK;
    for (i = 0; i < s->n; i++) {
        ck_assert_int_eq(axxb_push(c, &s->T_bg[i], &s->T_ct[i], &r), AXXB_OK);
        if (r.estimate.stream_changes > changes) {
            changes = r.estimate.stream_changes;
            *change_at = r.sample;
            *first_status_after = r.estimate.status;
        }
        if (r.estimate.x_changes > 0 && *x_at == 0) *x_at = r.sample;
        screw += r.outcome == AXXB_OUTCOME_REJECT_SCREW;
        residual += r.outcome == AXXB_OUTCOME_REJECT_RESIDUAL;
    }
    /* the counts are of the outcomes pushes reported: the sample that calls a change
     * is judged again, in the new statistics, and reported as that */
    ck_assert_uint_eq(screw, last_counts(c, 0));
    ck_assert_uint_eq(residual, last_counts(c, 1));
    (void)axxb_refresh(c);
    (void)axxb_estimate_get(c, last);
}

/* e's X is X within 3 of its sigmas, which are at most factor times ref's. */
static void expect_within(const axxb_estimate *e, const axxb_tf *X, const axxb_estimate *ref,
                          double factor) {
    double rot, trans;
    tu_tf_error(&e->X, X, &rot, &trans);
    ck_assert_double_le(rot, 3.0 * e->sigma_rot_rad);
    ck_assert_double_le(trans, 3.0 * e->sigma_trans_m);
    ck_assert_double_le(e->sigma_rot_rad, factor * ref->sigma_rot_rad);
    ck_assert_double_le(e->sigma_trans_m, factor * ref->sigma_trans_m);
}

static void noisy_stream(tu_stream *s, axxb_mount mount, uint64_t seed) {
    tu_rng g;
    tu_rng_init(&g, seed);
    tu_smooth_stream(&g, s, mount, N, 0.5, 0.15);
    tu_add_benchmark_noise(&g, s);
}

/* The target moved, or the camera on its mount: the change is called once the robot has
 * turned 30 deg or less since (camera-rate samples; a few samples of scattered stations),
 * the estimate goes back to the placeholder at once (the old X is not reported ok), and
 * the end is the X after the change, within its sigmas, about as precise as from a
 * calibrator that saw only the samples after the change (those it took to call it, about
 * a fifth of them, are not in). A moved target leaves X fitting the new samples: no X
 * change is counted; a 5 deg move of the camera over the 15-20 deg of turning that
 * called the change is told eye-in-hand, and may pass for none eye-to-hand. */
START_TEST(test_moved_stream_recalibrates) {
    static tu_stream s, after_only;
    static axxb_calib c;
    axxb_estimate e, e_after;
    axxb_status after;
    axxb_tf X_after;
    uint64_t at, x_at;
    int mount, what, i;
    for (what = 0; what < 2; what++)
        for (mount = 0; mount < 2; mount++) {
            noisy_stream(&s, (axxb_mount)mount, 700 + 10 * (uint64_t)what + (uint64_t)mount);
            apply_change(&s, what, &X_after, 1.0);
            after_only = s;
            after_only.n = N - AT;
            for (i = 0; i < N - AT; i++) {
                after_only.T_bg[i] = s.T_bg[AT + i];
                after_only.T_ct[i] = s.T_ct[AT + i];
            }
            init_fused(&c, (axxb_mount)mount, 1.0);
            run(&c, &after_only, &e_after, &after, &at, &x_at);
            ck_assert_uint_eq(e_after.stream_changes, 0);
            ck_assert_uint_eq(e_after.segment_start, 0);
            init_fused(&c, (axxb_mount)mount, 1.0);
            run(&c, &s, &e, &after, &at, &x_at);
            printf("change: %s moved (%s): called at sample %llu (the robot turned %.1f deg "
                   "since the change), segment from %llu, x_changes %llu\n",
                   what == CAMERA_MOVED ? "camera" : "target",
                   mount ? "eye-to-hand" : "eye-in-hand", (unsigned long long)at,
                   turned_deg(&s, at), (unsigned long long)e.segment_start,
                   (unsigned long long)e.x_changes);
            ck_assert_uint_eq(e.stream_changes, 1);
            ck_assert_uint_gt(at, AT);
            ck_assert_double_le(turned_deg(&s, at), 30.0);
            ck_assert_uint_gt(e.segment_start, AT);
            ck_assert_uint_le(e.segment_start, at);
            ck_assert_int_eq(after, AXXB_ERR_TOO_FEW_MOTIONS);
            if (what == TARGET_MOVED) ck_assert_uint_eq(e.x_changes, 0);
            if (what == CAMERA_MOVED && mount == AXXB_EYE_IN_HAND)
                ck_assert_uint_eq(e.x_changes, 1);
            ck_assert_int_eq(e.status, AXXB_OK);
            ck_assert_uint_gt(e.calibrations, 1);
            expect_within(&e, &X_after, &e_after, 1.5);
        }
}
END_TEST

/* Exact data: the gate's scales are rounding, and the watch works on them all the same;
 * the moved target keeps X exact. */
START_TEST(test_exact_data) {
    static tu_stream s;
    static axxb_calib c;
    axxb_estimate e;
    axxb_status after;
    axxb_tf X_after;
    uint64_t at, x_at;
    int mount, what;
    for (mount = 0; mount < 2; mount++)
        for (what = 0; what < 2; what++) {
            tu_scattered_stream(&s, (axxb_mount)mount, N, 720 + (uint64_t)mount);
            apply_change(&s, what, &X_after, 1.0);
            init_fused(&c, (axxb_mount)mount, 1.0);
            run(&c, &s, &e, &after, &at, &x_at);
            ck_assert_uint_eq(e.stream_changes, 1);
            ck_assert_uint_eq(e.x_changes, (uint64_t)(what == CAMERA_MOVED));
            ck_assert_uint_le(at, AT + 6);
            ck_assert_int_eq(e.status, AXXB_OK);
            ck_assert_double_le(tu_tf_maxdiff(&e.X, &X_after), 1e-9);
        }
}
END_TEST

/* Unit invariance: the same streams in millimetres call the same changes at the same
 * samples, and end with the same X, its translation times 1000. */
START_TEST(test_unit_invariance) {
    static tu_stream s, mm;
    static axxb_calib c;
    axxb_estimate e, e_mm;
    axxb_status after, after_mm;
    axxb_tf X_after;
    uint64_t at, at_mm, x_at;
    int what, i, k;
    for (what = 0; what < 2; what++) {
        noisy_stream(&s, AXXB_EYE_IN_HAND, 730 + (uint64_t)what);
        mm = s;
        for (i = 0; i < N; i++)
            for (k = 0; k < 3; k++) {
                mm.T_bg[i].m[k][3] *= 1000.0;
                mm.T_ct[i].m[k][3] *= 1000.0;
            }
        apply_change(&s, what, &X_after, 1.0);
        apply_change(&mm, what, &X_after, 1000.0);
        init_fused(&c, AXXB_EYE_IN_HAND, 1.0);
        run(&c, &s, &e, &after, &at, &x_at);
        init_fused(&c, AXXB_EYE_IN_HAND, 1000.0);
        run(&c, &mm, &e_mm, &after_mm, &at_mm, &x_at);
        ck_assert_uint_eq(e.stream_changes, 1);
        ck_assert_uint_eq(e_mm.stream_changes, 1);
        ck_assert_uint_eq(e_mm.x_changes, e.x_changes);
        ck_assert_uint_eq(at_mm, at);
        ck_assert_uint_eq(e_mm.segment_start, e.segment_start);
        tu_expect_unit_scaled(&e, &e_mm, 1000.0);
    }
}
END_TEST

/* The gate the watch tests with, its scales set by hand (limits 4 x 1.4826 x 0.01), and
 * the rules of the default config. */
static void hand_gate(axxb_gate *g, axxb__gate_rules *rules) {
    int i;
    memset(g, 0, sizeof *g);
    for (i = 0; i < 8; i++) {
        axxb__median_push(&g->angle_gap, 0.01);
        axxb__median_push(&g->pitch_gap, 0.01);
    }
    g->far = 1;
    rules->min_rotation_rad = 10.0 * AXXB_PI / 180.0;
    rules->max_translation_m = 2.0;
    rules->keyframe_rotation_rad = 5.0 * AXXB_PI / 180.0;
    rules->sigmas = 4.0;
    rules->pitch = 1;
}

/* (Q, P) of an exact eye-in-hand sample of X and W: the robot at D base, at t. */
static void exact_sample(const axxb_tf *X, const axxb_tf *W, const axxb_tf *base,
                         const axxb_tf *D, const double t[3], axxb_rt *Q, axxb_rt *P) {
    axxb_tf T_bg, T_ct;
    int i;
    axxb_tf_mul(&T_bg, D, base);
    for (i = 0; i < 3; i++) T_bg.m[i][3] = t[i];
    tu_camera_pose(&T_ct, AXXB_EYE_IN_HAND, X, W, &T_bg);
    axxb__rt_from_tf(Q, &T_bg);
    axxb__rt_from_tf(P, &T_ct);
    axxb__rt_inv(P, P);
}

/* The watch counts the tests among the samples it holds, not those of a sample it
 * dropped: s0, then s1-s4 at 7 deg from one another (a tetrahedron of rotations: the
 * keyframe spacing, 5 deg, lets each in, and rule 2, 10 deg, tests none of their
 * motions) and 25 deg or more from s0. s1-s3 pass three tests with s0: a change. s4
 * pushes s0 out, and the four held have passed none (a count kept as the watch rolled
 * still said three, and called changes on one pass: a review). Exact samples of one X,
 * the gate's scales set by hand. */
START_TEST(test_watch_counts_the_samples_it_holds) {
    static axxb_gate g;
    static axxb_change_watch w;
    const double base_axis[3] = {0.0, 0.6, 0.8}, s0_axis[3] = {1.0, 0.0, 0.0};
    const double u[4][3] = {{0.57735, 0.57735, 0.57735}, {0.57735, -0.57735, -0.57735},
                            {-0.57735, 0.57735, -0.57735}, {-0.57735, -0.57735, 0.57735}};
    axxb__gate_rules rules;
    axxb_tf X, W, base, D;
    axxb_rt Q, P;
    tu_rng rng;
    int k, calls[5];
    tu_rng_init(&rng, 750);
    tu_random_tf(&rng, &X, 0.3, 2.0, 0.1);
    tu_random_tf(&rng, &W, 0.3, 2.0, 0.5);
    hand_gate(&g, &rules);
    axxb__watch_clear(&w);
    tu_tf_axis_angle(&base, base_axis, 1.0, NULL);
    for (k = 0; k < 5; k++) {
        const double t[3] = {0.1 * k, 0.05 * (k % 2), 0.4};
        /* 4.3 deg along the tetrahedron's vertices: 7 deg between two of them */
        if (k == 0)
            tu_tf_axis_angle(&D, s0_axis, 25.0 * AXXB_PI / 180.0, NULL);
        else
            tu_tf_axis_angle(&D, u[k - 1], 4.3 * AXXB_PI / 180.0, NULL);
        exact_sample(&X, &W, &base, &D, t, &Q, &P);
        calls[k] = axxb__watch_step(&w, &g, &rules, AXXB__GATE_REJECT_SCREW, &Q, &P,
                                    (uint64_t)(k + 1));
        ck_assert_uint_eq(w.size, (uint32_t)(k < 4 ? k + 1 : 4));
    }
    ck_assert_int_eq(calls[0] + calls[1] + calls[2], 0);
    ck_assert_int_eq(calls[3], 1);
    ck_assert_int_eq(calls[4], 0);
    ck_assert_uint_eq(w.first, 2); /* s0 (sample 1) dropped */
}
END_TEST

/* The scene of the outlier tests: exact samples of a random X and W, the gate's scales
 * set by hand, the robot turned about z from base; Q, P <- three samples at 0, 15 and
 * 30 deg about x (each motion between them tested). */
static const double x_axis[3] = {1.0, 0.0, 0.0}, outlier_t[3] = {0.1, 0.05, 0.4};
static void three_about_x(uint64_t seed, tu_rng *rng, axxb_gate *g, axxb__gate_rules *rules,
                          axxb_tf *X, axxb_tf *W, axxb_tf *base, axxb_rt Q[3], axxb_rt P[3]) {
    const double z_axis[3] = {0.0, 0.0, 1.0};
    const double t[3][3] = {{0.0, 0.0, 0.4}, {0.1, 0.05, 0.4}, {0.2, 0.0, 0.4}};
    axxb_tf D;
    int k;
    tu_rng_init(rng, seed);
    tu_random_tf(rng, X, 0.3, 2.0, 0.1);
    tu_random_tf(rng, W, 0.3, 2.0, 0.5);
    hand_gate(g, rules);
    tu_tf_axis_angle(base, z_axis, 0.5, NULL);
    for (k = 0; k < 3; k++) {
        tu_tf_axis_angle(&D, x_axis, 15.0 * k * AXXB_PI / 180.0, NULL);
        exact_sample(X, W, base, &D, t[k], &Q[k], &P[k]);
    }
}

/* Qo, Po <- an outlier: the robot deg about axis from base, its camera pose random. */
static void outlier_at(const double axis[3], double deg, tu_rng *rng, const axxb_tf *X,
                       const axxb_tf *W, const axxb_tf *base, axxb_rt *Qo, axxb_rt *Po) {
    axxb_tf D, junk;
    tu_tf_axis_angle(&D, axis, deg * AXXB_PI / 180.0, NULL);
    exact_sample(X, W, base, &D, outlier_t, Qo, Po);
    tu_random_tf(rng, &junk, 0.5, 3.0, 1.0);
    axxb__rt_from_tf(Po, &junk);
}

/* An outlier among the samples after a change is left out of the watch when it fails
 * against two or more watched samples that confirmed one another, and agrees with none:
 * the watch goes on; when they confirmed nothing, or it fails against one only, the
 * watch starts again from it. */
START_TEST(test_watch_leaves_out_an_outlier) {
    static axxb_gate g;
    static axxb_change_watch w;
    const double z_axis[3] = {0.0, 0.0, 1.0};
    axxb__gate_rules rules;
    axxb_tf X, W, base;
    axxb_rt Q[3], P[3], Qo, Po;
    tu_rng rng;
    three_about_x(751, &rng, &g, &rules, &X, &W, &base, Q, P);
    outlier_at(z_axis, 20.0, &rng, &X, &W, &base, &Qo, &Po); /* 20 deg about z from them */
    axxb__watch_clear(&w);
    ck_assert_int_eq(axxb__watch_step(&w, &g, &rules, AXXB__GATE_REJECT_SCREW, &Q[0], &P[0], 1), 0);
    ck_assert_int_eq(axxb__watch_step(&w, &g, &rules, AXXB__GATE_REJECT_SCREW, &Q[1], &P[1], 2), 0);
    ck_assert_uint_eq(w.passed[1], 1u); /* confirmed by the motion from sample 1 */
    ck_assert_int_eq(axxb__watch_step(&w, &g, &rules, AXXB__GATE_REJECT_SCREW, &Qo, &Po, 3), 0);
    ck_assert_uint_eq(w.size, 2); /* left out */
    ck_assert_int_eq(axxb__watch_step(&w, &g, &rules, AXXB__GATE_REJECT_SCREW, &Q[2], &P[2], 4), 0);
    ck_assert_uint_eq(w.size, 3);
    ck_assert_uint_eq(w.passed[2], 3u);
    /* one watched sample only: the outlier starts the watch again */
    axxb__watch_clear(&w);
    (void)axxb__watch_step(&w, &g, &rules, AXXB__GATE_REJECT_SCREW, &Q[0], &P[0], 1);
    (void)axxb__watch_step(&w, &g, &rules, AXXB__GATE_REJECT_SCREW, &Qo, &Po, 2);
    ck_assert_uint_eq(w.size, 1);
    ck_assert_uint_eq(w.first, 2);
}
END_TEST

/* An outlier whose motions to the watched samples are too short for rule 2 joins the
 * watch untested; the next good sample, which agrees with the others and fails it, leaves
 * it out and keeps them (it started the watch again from itself: with 20% outliers at
 * camera rate, changes called 44-48 samples after the move, median, now, from 47-64). */
START_TEST(test_watch_drops_an_outlier_it_took_untested) {
    static axxb_gate g;
    static axxb_change_watch w;
    axxb__gate_rules rules;
    axxb_tf X, W, base;
    axxb_rt Q[3], P[3], Qo, Po;
    tu_rng rng;
    three_about_x(752, &rng, &g, &rules, &X, &W, &base, Q, P);
    /* the outlier at 7.5 deg, between the first two (7.5 deg from each: untested) */
    outlier_at(x_axis, 7.5, &rng, &X, &W, &base, &Qo, &Po);
    axxb__watch_clear(&w);
    (void)axxb__watch_step(&w, &g, &rules, AXXB__GATE_REJECT_SCREW, &Q[0], &P[0], 1);
    (void)axxb__watch_step(&w, &g, &rules, AXXB__GATE_REJECT_SCREW, &Q[1], &P[1], 2);
    (void)axxb__watch_step(&w, &g, &rules, AXXB__GATE_REJECT_SCREW, &Qo, &Po, 3);
    ck_assert_uint_eq(w.size, 3);
    ck_assert_uint_eq(w.passed[2], 0u); /* in, untested */
    (void)axxb__watch_step(&w, &g, &rules, AXXB__GATE_REJECT_SCREW, &Q[2], &P[2], 7);
    ck_assert_uint_eq(w.size, 3); /* the outlier out, the three good ones held */
    ck_assert_uint_eq(w.first, 1);
    ck_assert_uint_eq(w.step[0], 1);
    ck_assert_uint_eq(w.step[1], 5); /* sample 2 to sample 7, across the one dropped */
    ck_assert_uint_eq(w.passed[1], 1u);
    ck_assert_uint_eq(w.passed[2], 3u);
    /* A good sample 3 deg from the newest good one (18 deg) leaves the outlier out too,
     * but does not join: it is within the keyframe spacing of the newest kept (it
     * joined, its tests counted twice: a review) */
    {
        axxb_tf D;
        axxb_rt Q18, P18;
        const double t18[3] = {0.15, 0.0, 0.4};
        tu_tf_axis_angle(&D, x_axis, 18.0 * AXXB_PI / 180.0, NULL);
        exact_sample(&X, &W, &base, &D, t18, &Q18, &P18);
        axxb__watch_clear(&w);
        (void)axxb__watch_step(&w, &g, &rules, AXXB__GATE_REJECT_SCREW, &Q[0], &P[0], 1);
        (void)axxb__watch_step(&w, &g, &rules, AXXB__GATE_REJECT_SCREW, &Q[1], &P[1], 2);
        (void)axxb__watch_step(&w, &g, &rules, AXXB__GATE_REJECT_SCREW, &Qo, &Po, 3);
        (void)axxb__watch_step(&w, &g, &rules, AXXB__GATE_REJECT_SCREW, &Q18, &P18, 4);
        ck_assert_uint_eq(w.size, 2);
        ck_assert_uint_eq(w.passed[1], 1u);
    }
}
END_TEST

/* A change right after the estimate's first ok: 70 samples that turn about one axis
 * alone (no estimate: no_axis_translation), then scattered ones, which make it ok, with
 * the change at the sample after the first ok. The gate has no residual scales of its
 * own when it is called (asserted: the case this test is for), and whether X still fits
 * came out "no" untested (x_changes 1 for a moved target); the fit's own residual
 * scales tell it. Eye-in-hand, 1 mrad / 1 mm on every pose, three seeds. */
#define EARLY_PLANAR 70
#define EARLY_N 370
static void early_change_stream(tu_stream *s, int what, int at, uint64_t seed) {
    tu_rng g;
    axxb_tf D, T;
    const double z[3] = {0.0, 0.0, 1.0};
    int i;
    tu_rng_init(&g, seed);
    s->n = EARLY_N;
    s->mount = AXXB_EYE_IN_HAND;
    tu_random_tf(&g, &s->X, 0.5, 1.5, 0.1);
    tu_random_tf(&g, &s->W, 0.5, 1.5, 0.5);
    change_of(&D, 1.0);
    for (i = 0; i < EARLY_N; i++) {
        const double p[3] = {0.5 + tu_uniform(&g, -0.2, 0.2), tu_uniform(&g, -0.2, 0.2),
                             0.4 + tu_uniform(&g, -0.1, 0.1)};
        if (i < EARLY_PLANAR) {
            tu_tf_axis_angle(&s->T_bg[i], z, tu_uniform(&g, -1.2, 1.2), p);
        } else {
            tu_random_tf(&g, &s->T_bg[i], 0.3, 1.0, 0.0);
            s->T_bg[i].m[0][3] = p[0], s->T_bg[i].m[1][3] = p[1], s->T_bg[i].m[2][3] = p[2];
        }
        tu_camera_pose(&s->T_ct[i], AXXB_EYE_IN_HAND, &s->X, &s->W, &s->T_bg[i]);
        if (i >= at) {
            T = s->T_ct[i];
            if (what == TARGET_MOVED)
                axxb_tf_mul(&s->T_ct[i], &T, &D);
            else
                axxb_tf_mul(&s->T_ct[i], &D, &T);
        }
        tu_perturb(&g, &s->T_bg[i], 0.001, 0.001);
        tu_perturb(&g, &s->T_ct[i], 0.001, 0.001);
    }
}

START_TEST(test_early_change_is_told_by_the_fits_residuals) {
    static tu_stream s;
    static axxb_calib c;
    axxb_result r;
    uint64_t seed;
    int what, i, first_ok;
    for (seed = 1; seed <= 3; seed++) {
        /* the stream unmoved: where its first ok is */
        early_change_stream(&s, TARGET_MOVED, EARLY_N, 900 + seed);
        init_fused(&c, AXXB_EYE_IN_HAND, 1.0);
        for (first_ok = -1, i = 0; i < s.n && first_ok < 0; i++) {
            ck_assert_int_eq(axxb_push(&c, &s.T_bg[i], &s.T_ct[i], &r), AXXB_OK);
            if (r.estimate.status == AXXB_OK) first_ok = i;
        }
        ck_assert_int_ge(first_ok, EARLY_PLANAR);
        ck_assert_int_lt(first_ok, EARLY_PLANAR + 30);
        for (what = TARGET_MOVED; what <= CAMERA_MOVED; what++) {
            int untrusted_at_call = 0;
            early_change_stream(&s, what, first_ok + 1, 900 + seed);
            init_fused(&c, AXXB_EYE_IN_HAND, 1.0);
            for (i = 0; i < s.n; i++) {
                double sr, st;
                int trusted = axxb__gate_residual_scales(&c.gate, &sr, &st);
                ck_assert_int_eq(axxb_push(&c, &s.T_bg[i], &s.T_ct[i], &r), AXXB_OK);
                if (r.estimate.stream_changes == 1 && !untrusted_at_call && i < first_ok + 30)
                    untrusted_at_call = 1 + !trusted;
            }
            ck_assert_int_eq(untrusted_at_call, 2);
            ck_assert_uint_eq(r.estimate.stream_changes, 1);
            ck_assert_uint_eq(r.estimate.x_changes, what == CAMERA_MOVED ? 1u : 0u);
        }
    }
}
END_TEST

/* The camera shifted on its mount by a few of the residual test's noise widths, and not
 * turned: every sample after it fails the residual test by about 2.5 times its limits,
 * never 3 (never by far), and its screw tests pass. Before the wide runs
 * (AXXB__REJECT_WIDE) no change was called, and the old X was reported ok to the end,
 * off by the shift, against a sigma a twentieth of it. Now the change is called, and the
 * end is the X after the shift. */
START_TEST(test_shift_of_a_few_noise_widths) {
    static tu_stream s;
    static axxb_calib c;
    const double axis[3] = {1.0, 0.0, 0.0}, dir[3] = {0.6, -0.8, 0.0};
    axxb_estimate e;
    axxb_status after;
    axxb_tf D, Dinv, T, X_after;
    uint64_t at, x_at;
    double scale_rot, scale_trans, shift, t[3], rot, trans;
    int i;
    noisy_stream(&s, AXXB_EYE_IN_HAND, 760);
    init_fused(&c, AXXB_EYE_IN_HAND, 1.0);
    s.n = AT;
    run(&c, &s, &e, &after, &at, &x_at);
    ck_assert_int_eq(e.status, AXXB_OK);
    ck_assert(axxb__gate_residual_scales(&c.gate, &scale_rot, &scale_trans));
    s.n = N;
    /* 2.5 limits of the residual test (gate.c, limits_of) */
    shift = 2.5 * c.cfg.fused_gate_sigmas / AXXB__NORM3_MEDIAN * scale_trans;
    for (i = 0; i < 3; i++) t[i] = shift * dir[i];
    tu_tf_axis_angle(&D, axis, 0.0, t);
    for (i = AT; i < N; i++) {
        T = s.T_ct[i];
        axxb_tf_mul(&s.T_ct[i], &D, &T);
    }
    axxb_tf_inv(&Dinv, &D);
    axxb_tf_mul(&X_after, &s.X, &Dinv);
    init_fused(&c, AXXB_EYE_IN_HAND, 1.0);
    run(&c, &s, &e, &after, &at, &x_at);
    tu_tf_error(&e.X, &X_after, &rot, &trans);
    printf("change: camera shifted %.1f mm, not turned: called at sample %llu, X %.2f mm "
           "from the X after it (sigma %.2f mm)\n",
           shift * 1e3, (unsigned long long)at, trans * 1e3, e.sigma_trans_m * 1e3);
    ck_assert_uint_eq(e.stream_changes, 1);
    ck_assert_uint_gt(at, AT);
    ck_assert_int_eq(e.status, AXXB_OK);
    ck_assert_double_le(trans, 3.0 * e.sigma_trans_m);
    ck_assert_double_le(rot, 3.0 * e.sigma_rot_rad);
}
END_TEST

/* A moved target with a batch refinement over the samples since the change
 * (segment_start): the refinement's one Y is the new target's. */
#ifndef AXXB_NO_BATCH
START_TEST(test_batch_after_a_change) {
    static tu_stream s;
    static axxb_calib c;
    axxb_estimate e;
    axxb_batch_info info;
    axxb_status after;
    axxb_tf X_after;
    uint64_t at, from, x_at;
    double rot, trans;
    noisy_stream(&s, AXXB_EYE_IN_HAND, 740);
    apply_change(&s, CAMERA_MOVED, &X_after, 1.0);
    init_fused(&c, AXXB_EYE_IN_HAND, 1.0);
    run(&c, &s, &e, &after, &at, &x_at);
    ck_assert_uint_gt(e.segment_start, AT);
    from = e.segment_start - 1u;
    ck_assert_int_eq(axxb_refine_batch(&e, AXXB_EYE_IN_HAND, s.T_bg + from, s.T_ct + from,
                                       (size_t)((uint64_t)N - from), &info),
                     AXXB_OK);
    tu_tf_error(&e.X, &X_after, &rot, &trans);
    ck_assert_double_le(rot, 1e-3);
    ck_assert_double_le(trans, 1e-3);
    ck_assert_uint_le(info.samples_rejected, 4);
}
END_TEST
#endif

#endif /* AXXB_NO_CHANGE_WATCH */

Suite *change_suite(void) {
    Suite *s = suite_create("change");
    TCase *tc = tcase_create("watch");
    tcase_set_timeout(tc, 60);
#ifndef AXXB_NO_CHANGE_WATCH
    if (AXXB_RING_CAP < 8) { /* no watch there (axxb.h, stream_changes) */
        printf("change: skipped at ring capacity %d (< 8)\n", AXXB_RING_CAP);
        suite_add_tcase(s, tc);
        return s;
    }
    tcase_add_test(tc, test_moved_stream_recalibrates);
    tcase_add_test(tc, test_exact_data);
    tcase_add_test(tc, test_unit_invariance);
    tcase_add_test(tc, test_watch_counts_the_samples_it_holds);
    tcase_add_test(tc, test_watch_leaves_out_an_outlier);
    tcase_add_test(tc, test_watch_drops_an_outlier_it_took_untested);
    tcase_add_test(tc, test_early_change_is_told_by_the_fits_residuals);
    tcase_add_test(tc, test_shift_of_a_few_noise_widths);
#ifndef AXXB_NO_BATCH
    tcase_add_test(tc, test_batch_after_a_change);
#endif
#endif
    suite_add_tcase(s, tc);
    return s;
}
