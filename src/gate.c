/*
 * gate.c -- the fused mode's outlier gate (docs/design/fused-study, Findings 2 and 3).
 *
 * Every sample is tested before it may enter the statistics:
 *   screw test     the motions to the new sample from four keyframes in the
 *                  statistics, taken in turn, and from every pending one: each that
 *                  passes rule 2 (and rule 3) must have equal rotation angles and
 *                  equal pitches k . t in the robot and the camera: A = X B X^-1
 *                  preserves both, whatever X is, so the test needs no estimate.
 *                  Thresholds are sigmas x the robust standard deviation (1.4826 x
 *                  median of the absolute gaps: the gaps are differences of two noisy
 *                  quantities near zero) of the newest values, fed by the motions
 *                  that passed (or, while untrusted, by every rule-passing motion).
 *                  The sample passes when at least one motion and at least half of
 *                  those tested pass: one bad keyframe must not veto a good sample.
 *   residual test  once enough samples make a trustworthy estimate, the sample's own
 *                  residual of A X = Y B (rotation angle, translation norm), against
 *                  sigmas / 1.538 x its running median (the median of a 3-dof
 *                  Gaussian norm is 1.538 sigma); at the first estimate from 20
 *                  samples, and again when that median is first trusted, the samples
 *                  in the statistics are tested too, against their own medians
 *                  (recheck_limits).
 * A sample none of whose motions can be tested yet is pending: it becomes a keyframe
 * regardless of spacing (while the ring has room), and enters the statistics once
 * three screw tests from later accepted samples (or the retro votes) have passed it
 * while it is not evicted, so with at least half of its tests passed (and it passes
 * the residual test); a keyframe whose tests failed more often than not, or the last
 * three of them, is evicted (below 3/4, as the study had it, a single unlucky test
 * among the first three evicted a good sample in a third of 25-pose batches), and one
 * in the statistics leaving a full ring leaves them too when most of its motions to
 * the newest keyframes fail (departure_fails). Accepting untestable
 * samples outright let one or two outliers a run leak in during warm-up (study,
 * Finding 3); dropping them lost the first ~14 good samples of every stream.
 *
 * Unit invariance: no constant here carries a length. Thresholds scale with the data
 * through the medians; the pitch is k . t with a unit axis; rule 3's d is the user's.
 */
#include <math.h>
#include <stddef.h>

#include "internal.h"

/* Counts, all unit-free. */
#define SCREW_TRUSTED 8u    /* values before the screw medians are trusted */
#define RESID_TRUSTED 8u    /* values before the residual medians are trusted */
#define RESID_WARM 20.0     /* samples in the statistics before the estimate is tested
                               against: fewer make an estimate too rough to judge by */
#define SCREW_TESTS 4u      /* motions a sample is tested on (screw_test); one bad
                               keyframe among four is outvoted */
#define VERIFY_TESTS 3u     /* votes before a pending keyframe is promoted */
#define FAILS_IN_ROW 3u     /* failed votes in a row that evict any keyframe: an
                               outlier among the first samples, voted in by scales
                               that outliers inflated, keeps a majority of those
                               early passes long after the scales are trusted;
                               three 4-sigma tests in a row fail a good one with
                               odds of 1e-12 for Gaussian gaps, and of about 4e-8
                               at the 1 in 300 that a single test failed on clean
                               streams (departure_fails) */
/* Bits of axxb_gate.retro_done: what was judged again once it could be. */
#define RETRO_SCREW 1u          /* the motions between the first keyframes (retro_votes) */
#define RETRO_RESIDUAL_WARM 2u  /* the samples in the statistics, at RESID_WARM of them */
#define RETRO_RESIDUAL_TRUST 4u /* and again once the residual scales are trusted */
#define MAD_TO_SIGMA 1.4826 /* robust standard deviation of a Gaussian from its MAD */
/* A sample is rejected by far (axxb_gate.far) when a gate this many times as wide
 * would reject it too. Good samples that the tests reject come in runs along one move
 * of a camera-rate stream, and agree with one another, but lie near the limits (each
 * test taken alone: axxb-sim streams of 2000 camera-rate samples with 20% outliers,
 * where such runs were called a change, in 2 of 40); a 5 deg change of X put the
 * residuals at 14 times them. */
#define FAR_LIMITS 3.0
/* A residual rejection by this many times the limits is wide (AXXB__REJECT_WIDE): a
 * camera or target shifted by a few noise widths, and not turned, fails the residual
 * test by about twice its limits, never by far, and X stayed the old one, reported ok
 * (axxb-sim, 1% translation noise, shifted 50 mm at sample 200 of 400, eye-in-hand:
 * the rejections' residual over limit 1.88 / 2.09 / 2.34, quartiles, 61% of them wide);
 * good samples that it rejects fail by less (a camera one frame late at 300 frames a
 * move: 1.22 / 1.40 / 1.58, 1% wide), so their runs are wide in a minority of their
 * samples (change.c). Eye-to-hand, the same shift fails by 1.56 / 1.75 / 1.92 (17%
 * wide): not told from those. */
#define WIDE_LIMITS 2.0
/* The most the residual test allows for the estimate's error, in its noise limits
 * (residual_ok): at camera rate most motions are too short for the screw test, and
 * the residual test is all that stands between a glitch and the statistics; allowed
 * for in full, an early X's centimetres let glitches of 6-20 cm in (a review: with an
 * unknown scale 1.4% off, against 0.1% without). 2 (limits at most 2.2x wider) keeps
 * them out as well as no allowance does on the review's 36 streams (4 let one more
 * stream end over 2 mm off), and covers the low-noise starts. */
#define MODEL_CAP 2.0

/* On exact data every gap and residual is rounding, and a median of rounding is no
 * noise scale: a test never fails below this (relative to the quantities compared,
 * so it carries no unit), far above double rounding and far below any sensor. */
#define ROUNDING_FLOOR 1e-12

/* residual_ok has two callers; inlined into both, its code would count twice against
 * the Cortex-M4F's 32 KiB (embedded/budget.sh). */
#if defined(__GNUC__)
#define NOINLINE __attribute__((noinline)) static
#else
#define NOINLINE static
#endif

/* Axes near a half turn have an arbitrary sign (log R flips it as the noise carries
 * the angle across pi), which flips the pitch; within this of pi either sign counts. */
#define HALF_TURN_MARGIN 0.25

/* ---- running medians -------------------------------------------------------------- */

/* Four medians are read for every sample (limits_of) and a few values pushed; by
 * selection over the 64 values, the reads were a quarter of a camera-rate stream's
 * time (perf). Kept sorted as they arrive, a push costs a search and a shift, and a
 * read two loads. Each value carries its arrival slot, so the oldest is found by a
 * byte compare, and the value it replaces need not be stored twice. */

void axxb__median_clear(axxb_median_buf *b) { b->n = b->next = 0; }

void axxb__median_push(axxb_median_buf *b, double v) {
    float x = (float)v;
    uint32_t j = 0;
    /* A NaN has no place in an order; it counts as the largest value (a test it
     * meets fails), which keeps the order total. */
    if (isnan(x)) x = INFINITY;
    /* x takes the place of the oldest value (a full buffer) or of the first free
     * slot, then moves to its own: only the values between the two places move. */
    if (b->n < AXXB_GATE_BUF)
        j = b->n++;
    else
        while (b->slot[j] != b->next) j++;
    for (; j > 0 && x < b->sorted[j - 1u]; j--) {
        b->sorted[j] = b->sorted[j - 1u];
        b->slot[j] = b->slot[j - 1u];
    }
    for (; j + 1u < b->n && b->sorted[j + 1u] < x; j++) {
        b->sorted[j] = b->sorted[j + 1u];
        b->slot[j] = b->slot[j + 1u];
    }
    b->sorted[j] = x;
    b->slot[j] = (uint8_t)b->next;
    b->next = (b->next + 1u) % AXXB_GATE_BUF;
}

/* The mean of the two middle values, (n-1)/2 and n/2 (one and the same when n is odd:
 * then x + x halved is x exactly). */
double axxb__median_of(const axxb_median_buf *b) {
    if (b->n == 0) return INFINITY;
    return 0.5 * ((double)b->sorted[(b->n - 1u) / 2u] + (double)b->sorted[b->n / 2u]);
}

/* (n <= AXXB_RING_CAP, once a solve) */
double axxb__median_in_place(double *v, uint32_t n) {
    uint32_t i, j;
    for (i = 1; i < n; i++) {
        double x = v[i];
        for (j = i; j > 0 && x < v[j - 1u]; j--) v[j] = v[j - 1u];
        v[j] = x;
    }
    return 0.5 * (v[(n - 1u) / 2u] + v[n / 2u]);
}

/* ---- the tests -------------------------------------------------------------------- */

/* The counts are the caller's: they run from init/reset, across the restarts of a
 * camera-motion chain, which clear the rest. */
void axxb__gate_clear(axxb_gate *g) {
    axxb__ring_clear(&g->ring);
    axxb__median_clear(&g->angle_gap);
    axxb__median_clear(&g->pitch_gap);
    axxb__median_clear(&g->resid_rot);
    axxb__median_clear(&g->resid_trans);
    g->rotated = g->retro_done = g->turn = 0;
}

/* A motion's part in the screw test: rule 2 or 3 failed; rules passed but the scales
 * are not trusted yet; tested. */
enum { UNTESTED = 0, UNJUDGED = 1, PASSED = 2, FAILED = 3 };

/* What a motion can be tested on. */
enum { NOT_TESTABLE = 0, ANGLE_ONLY = 1, SCREW = 2 };

/* The gaps of the screw invariants between robot motion A and camera motion B.
 * SCREW when A passes rules 2 and 3; ANGLE_ONLY (only *angle_gap set) when it fails
 * rule 2 only and angle_only is set; else NOT_TESTABLE. */
static int screw_gaps(const axxb__gate_rules *rules, const axxb_rt *A, const axxb_rt *B,
                      int angle_only, double *angle_gap, double *pitch_gap,
                      double *pitch_floor) {
    double ka[3], kb[3], tha, thb, pa, pb;
    axxb__rot_axis_angle(ka, &tha, AXXB__C3(A->R));
    if (!(axxb__norm3(A->t) <= rules->max_translation_m)) return NOT_TESTABLE;
    if (!(tha >= rules->min_rotation_rad) && !angle_only) return NOT_TESTABLE;
    axxb__rot_axis_angle(kb, &thb, AXXB__C3(B->R));
    if (!(tha >= rules->min_rotation_rad)) {
        *angle_gap = fabs(tha - thb);
        return ANGLE_ONLY;
    }
    pa = axxb__dot3(ka, A->t);
    pb = axxb__dot3(kb, B->t);
    *angle_gap = fabs(tha - thb);
    *pitch_gap = fabs(pa - pb);
    *pitch_floor = ROUNDING_FLOOR * (axxb__norm3(A->t) + axxb__norm3(B->t));
    if (tha + thb > 2.0 * (AXXB_PI - HALF_TURN_MARGIN) && fabs(pa + pb) < *pitch_gap)
        *pitch_gap = fabs(pa + pb);
    return SCREW;
}

/* The tests' thresholds for one sample, from the values before it (+inf while a scale
 * is untrusted): computed once a sample, since the medians are a quarter of a push's
 * cost (perf, camera-rate stream). */
typedef struct {
    double angle, pitch; /* screw test */
    double rot, trans;   /* residual test */
    double model_k;      /* of the model's own error, the residual test allows this
                            many sigmas more (residual_ok) */
} limits;

static void limits_of(const axxb_gate *g, const axxb__gate_rules *rules, limits *L) {
    double k_screw = rules->sigmas * MAD_TO_SIGMA;
    double k_resid = rules->sigmas / AXXB__NORM3_MEDIAN;
    L->angle = L->pitch = L->rot = L->trans = INFINITY;
#ifndef AXXB_NO_MODEL_ALLOWANCE
    L->model_k = rules->sigmas;
#endif
    if (g->angle_gap.n >= SCREW_TRUSTED) {
        L->angle = k_screw * axxb__median_of(&g->angle_gap);
        if (L->angle < ROUNDING_FLOOR) L->angle = ROUNDING_FLOOR;
        /* after an angle-only start the pitch scale may still be learning */
        if (g->pitch_gap.n >= SCREW_TRUSTED) L->pitch = k_screw * axxb__median_of(&g->pitch_gap);
    }
    if (g->resid_rot.n >= RESID_TRUSTED) {
        L->rot = k_resid * axxb__median_of(&g->resid_rot);
        L->trans = k_resid * axxb__median_of(&g->resid_trans);
    }
}

/* Judge the motion from keyframe (kQ, kP) to sample (Q, P): UNTESTED, UNJUDGED (rules
 * passed, scales untrusted: L NULL), PASSED or FAILED, with its gaps in *ea and *ep
 * (*ep < 0: angle only). A motion that passes rules 2 and 3 sets *rotated (a second
 * look, which learns nothing, passes NULL). */
static int judge_motion(uint32_t *rotated, const axxb__gate_rules *rules, const limits *L,
                        int angle_only, const axxb_rt *kQ, const axxb_rt *kP, const axxb_rt *Q,
                        const axxb_rt *P, double *ea, double *ep) {
    double ep_floor;
    int kind;
    axxb_rt A, B;
    axxb__rt_between(&A, kQ, Q);
    axxb__rt_between(&B, kP, P);
    *ep = -1.0; /* no pitch: an angle-only test */
    kind = screw_gaps(rules, &A, &B, angle_only, ea, ep, &ep_floor);
    if (kind == NOT_TESTABLE) return UNTESTED;
    if (kind == SCREW && rotated != NULL) *rotated = 1;
    if (kind == SCREW && !rules->pitch) { /* unknown scale: see axxb_config */
        kind = ANGLE_ONLY;
        *ep = -1.0;
    }
    if (L == NULL) return UNJUDGED;
    return (*ea <= L->angle && (kind == ANGLE_ONLY || *ep <= L->pitch || *ep <= ep_floor))
               ? PASSED
               : FAILED;
}

/* Screw-test the sample (Q, P) against the keyframes: vote[i] <- UNTESTED,
 * UNJUDGED, PASSED or FAILED; returns the verdict on the sample, PENDING when nothing
 * could be tested. Every pending keyframe is tested (it waits for votes), and of those
 * in the statistics as many as it takes to test SCREW_TESTS motions, taken in turn
 * round the ring from where the last sample's tests began, plus SCREW_TESTS, so that
 * each keyframe is voted on every AXXB_RING_CAP / SCREW_TESTS samples or so. Testing
 * every keyframe was two thirds of a push's cost (perf, camera-rate stream), and fed
 * the scales 32 gaps a sample, a window of two samples; the verdicts on the benchmark
 * streams (docs/FUSED.md) are as good with four. Before the scales are trusted no
 * motion is tested (all are UNJUDGED), so all are looked at, as the scales learn from
 * them. The thresholds come from the values before this sample, so that
 * the order of the keyframes does not matter. The scales learn only from what looks
 * like noise: the motions of a sample the test rejects, and those that failed in a
 * sample it accepts, are left out. An outlier brings a gap on each of its up to
 * AXXB_RING_CAP motions at once: fed in, three outliers in a row carried the median
 * past a radian, and the gate let everything through.
 * A stream that has filled the ring without a single motion passing rule 2 (pure
 * translations, or a wrist that barely turns) would leave every sample pending for
 * good; until the first such motion, the rotation angle, the one invariant that
 * needs no axis, is tested alone. */
static axxb__gate_verdict screw_test(axxb_gate *g, const axxb__gate_rules *rules,
                                     const limits *L, const axxb_rt *Q, const axxb_rt *P,
                                     unsigned char vote[AXXB_RING_CAP]) {
    double ea[AXXB_RING_CAP], ep[AXXB_RING_CAP];
    const limits *judge = g->angle_gap.n >= SCREW_TRUSTED ? L : NULL;
    int angle_only = !g->rotated && g->ring.size == AXXB_RING_CAP;
    uint32_t i, step, size = g->ring.size, tested = 0, passed = 0, near = 0;
    axxb__gate_verdict v;
    for (step = 0, i = size ? g->turn % size : 0; step < size; step++, i = (i + 1u) % size) {
        const axxb_keyframe *k = &g->ring.kf[i];
        if (tested >= SCREW_TESTS && k->in_stats) {
            vote[i] = UNTESTED;
            continue;
        }
        vote[i] = (unsigned char)judge_motion(&g->rotated, rules, judge, angle_only, &k->Q,
                                              &k->P, Q, P, &ea[i], &ep[i]);
        tested += vote[i] == PASSED || vote[i] == FAILED;
        passed += vote[i] == PASSED;
#ifndef AXXB_NO_CHANGE_WATCH
        /* passed, or failed but within FAR_LIMITS times the limits */
        near += vote[i] == PASSED ||
                (vote[i] == FAILED && ea[i] <= FAR_LIMITS * L->angle &&
                 (ep[i] < 0.0 || ep[i] <= FAR_LIMITS * L->pitch));
#endif
    }
    g->turn = i + SCREW_TESTS; /* i is back where it began */
    if (tested == 0)
        v = AXXB__GATE_PENDING;
    else
        v = (passed >= 1 && 2u * passed >= tested) ? AXXB__GATE_ACCEPT : AXXB__GATE_REJECT_SCREW;
#ifndef AXXB_NO_CHANGE_WATCH
    /* rejected even by a gate FAR_LIMITS times as wide */
    g->far = v == AXXB__GATE_REJECT_SCREW && !(near >= 1 && 2u * near >= tested)
                 ? AXXB__REJECT_FAR | AXXB__REJECT_WIDE
                 : 0u;
#else
    (void)near;
#endif
    if (v != AXXB__GATE_REJECT_SCREW)
        for (i = 0; i < g->ring.size; i++)
            if (vote[i] == UNJUDGED || vote[i] == PASSED) {
                axxb__median_push(&g->angle_gap, ea[i]);
                if (ep[i] >= 0.0) axxb__median_push(&g->pitch_gap, ep[i]);
            }
    return v;
}

/* A verdict of a motion through keyframe k, as a vote on k (saturating: a keyframe can
 * outlive 2^32 samples). Out of line: it has three call sites, and the Cortex-M4F's
 * 32 KiB (embedded/budget.sh) has no room for three copies. */
NOINLINE void count_vote(axxb_keyframe *k, int vote) {
    if (vote != PASSED && vote != FAILED) return;
    if (k->tests < UINT32_MAX) k->tests++;
    if (vote == PASSED && k->passes < UINT32_MAX) k->passes++;
    k->failed_in_row =
        vote == PASSED ? 0u : (uint16_t)(k->failed_in_row + (k->failed_in_row < FAILS_IN_ROW));
}

/* The keyframes that arrive before the scales are trusted are pending, and wait for
 * three later samples to vote on them: a batch of seven poses ended with five of them
 * pending, and too_few_motions. So once, at the first sample that finds the scales
 * trusted and before it is tested, the motions between the keyframes held then are
 * judged, each verdict a vote on both ends (one of them is at fault when the motion
 * fails); tend_keyframes promotes or evicts them with the sample's own votes. Their
 * gaps are in the scales already: they were fed in, unjudged, when the newer end
 * arrived. Screw tests only: a stream whose scales were learnt on rotation angles alone
 * (a full ring that never rotated) has nothing to judge here, and waits as before. */
static void retro_votes(axxb_gate *g, const axxb__gate_rules *rules, const limits *L) {
    uint32_t i, j;
    double ea, ep;
    for (j = 1; j < g->ring.size; j++)
        for (i = 0; i < j; i++) {
            axxb_keyframe *a = &g->ring.kf[i], *b = &g->ring.kf[j];
            int vote =
                judge_motion(&g->rotated, rules, L, 0, &a->Q, &a->P, &b->Q, &b->P, &ea, &ep);
            count_vote(a, vote);
            count_vote(b, vote);
        }
    for (i = 0; i < g->ring.size; i++) g->ring.kf[i].failed_in_row = 0;
}

/* The sample's residual of A X = Y B in the statistics' form (fuse.c):
 * rotation angle(Y_R^T Rq Rx Rct), translation |Rx (rho tct) + tx - Rq^T (ty - tq)|
 * (rho = 1 when the scale is known: an exact product). */
static void residuals(const axxb__gate_model *m, const axxb_rt *Q, const axxb_rt *Tct,
                      double *rot, double *trans, double *trans_floor, double *lever) {
    double M[3][3], N[3][3], d[3], r[3], tc[3];
    int i, j;
    axxb__mat3_mul(M, AXXB__C3(Q->R), AXXB__C3(m->X.R));
    axxb__mat3_mul(N, AXXB__C3(M), AXXB__C3(Tct->R));
    axxb__mat3_mul_tn(M, AXXB__C3(m->Y.R), AXXB__C3(N));
    *rot = axxb__rot_angle(AXXB__C3(M));
    for (i = 0; i < 3; i++) {
        d[i] = m->Y.t[i] - Q->t[i];
        tc[i] = m->rho * Tct->t[i];
    }
    axxb__mat3_vec(r, AXXB__C3(m->X.R), tc);
    for (i = 0; i < 3; i++) {
        double rq_t_d = 0.0; /* (Rq^T d)_i */
        for (j = 0; j < 3; j++) rq_t_d += Q->R[j][i] * d[j];
        r[i] += m->X.t[i] - rq_t_d;
    }
    *trans = axxb__norm3(r);
    *lever = axxb__norm3(tc);
    *trans_floor = ROUNDING_FLOOR * (*lever + axxb__norm3(d) + axxb__norm3(m->X.t));
}

/* Does the sample agree with the estimate? Always, while there is no trusted estimate
 * or too few residuals to judge by. With record, the residuals of a sample that
 * passes join the running scales (as for the screw test, rejected ones would drag
 * them up); a keyframe's second look does not record: it would count twice. */
NOINLINE int residual_ok(axxb_gate *g, const limits *L, const axxb__gate_model *m,
                       const axxb__fuse_stats *f, const axxb_rt *Q, const axxb_rt *Tct,
                       int record) {
    double rr, rt, rt_floor, lever, lim_rot, lim_trans;
    int ok = 1;
    if (m == NULL || !(f->n >= RESID_WARM)) return 1;
    residuals(m, Q, Tct, &rr, &rt, &rt_floor, &lever);
    /* A residual is the sample's noise plus the model's own error, and the running
     * scales measure the first only: they come from samples the model was fitted to.
     * An early X from a few stations at camera rate fits them to the noise and is off
     * by more where the stream goes next: on low-noise streams (2e-4 rad) the test
     * rejected the good samples after it by 3-6x its limits, and the watch called a
     * change on 2 of 40. So the limits allow model_k sigmas of the model too (its
     * translation error, and its rotation error through the camera's lever), in
     * quadrature with the noise, up to MODEL_CAP times the noise limit. A late X,
     * sigma ~ noise / sqrt(n), widens them by a part in 2n. */
#ifndef AXXB_NO_MODEL_ALLOWANCE
    lim_rot = hypot(L->rot, fmin(L->model_k * m->sigma_rot, MODEL_CAP * L->rot));
    lim_trans = hypot(L->trans, fmin(L->model_k * (m->sigma_trans + lever * m->sigma_rot),
                                     MODEL_CAP * L->trans));
#else
    (void)lever;
    lim_rot = L->rot;
    lim_trans = L->trans;
#endif
    ok = (rr <= lim_rot || rr <= ROUNDING_FLOOR) && (rt <= lim_trans || rt <= rt_floor);
#ifndef AXXB_NO_CHANGE_WATCH
    if (record && !ok)
        g->far = (rr > FAR_LIMITS * lim_rot || rt > FAR_LIMITS * lim_trans ? AXXB__REJECT_FAR
                                                                             : 0u) |
                 (rr > WIDE_LIMITS * lim_rot || rt > WIDE_LIMITS * lim_trans ? AXXB__REJECT_WIDE
                                                                              : 0u);
#endif
    if (record && ok) {
        axxb__median_push(&g->resid_rot, rr);
        axxb__median_push(&g->resid_trans, rt);
    }
    return ok;
}

/* The samples that entered the statistics before the residual scales were trusted
 * passed a residual test that passes everything, and screw tests that with an unknown
 * scale compare angles only: a camera translation that is off passes both (one 1 m
 * off among the first 30 put the scale 11% off, reported ok). So those the ring holds
 * are tested again (tend_keyframes), against limits from their own residuals' medians:
 * robust to the few that are off, and in the fit as they are (the running scales,
 * from the 8 samples since, are not: against an estimate an outlier has bent, every
 * keyframe failed those). Twice: as soon as the statistics hold RESID_WARM samples
 * and there is an estimate, while the ring still holds the first ones (at the second
 * time, after the scales' 8 samples, the first sample had left a full ring: the scale
 * stayed 19% off), and once the scales are trusted, for those that came in between.
 * A ring too small to hold them (AXXB_RING_CAP under 32) cannot look back that far.
 * *L <- those limits; nonzero when there is anything to test. */
static int recheck_limits(const axxb_gate *g, const axxb__gate_rules *rules,
                          const axxb__gate_model *m, limits *L) {
    double vr[AXXB_RING_CAP], vt[AXXB_RING_CAP], floor, lever, scale;
    uint32_t i, n = 0;
    axxb_rt Tct;
    for (i = 0; i < g->ring.size; i++) {
        const axxb_keyframe *k = &g->ring.kf[i];
        if (!k->in_stats) continue;
        axxb__rt_inv(&Tct, &k->P);
        residuals(m, &k->Q, &Tct, &vr[n], &vt[n], &floor, &lever);
        n++;
    }
    if (n == 0) return 0;
    scale = rules->sigmas / AXXB__NORM3_MEDIAN;
    L->rot = scale * axxb__median_in_place(vr, n);
    L->trans = scale * axxb__median_in_place(vt, n);
#ifndef AXXB_NO_MODEL_ALLOWANCE
    L->model_k = 0.0; /* the samples the model was fitted to: judged by their own spread */
#endif
    return 1;
}

/* Votes from an accepted sample; evictions; promotions of verified pending keyframes
 * into the statistics; with recheck (recheck_limits), samples in the statistics that
 * fail the residual test against those limits are evicted too. An evicted keyframe
 * already in the statistics leaves them again: the early samples, judged by scales
 * from a handful of values, are the ones an outlier slips in with, and they are all
 * keyframes; later votes find it out. Returns the number of samples added or taken
 * out. */
static uint32_t tend_keyframes(axxb_gate *g, const limits *L,
                               const axxb__gate_model *m, axxb__fuse_stats *f,
                               const unsigned char vote[AXXB_RING_CAP], int accepted,
                               const limits *recheck) {
    uint32_t i = 0, j = 0, changed = 0, size = g->ring.size;
    axxb_rt Tct;
    /* vote[] is indexed by the ring as it was; j walks it while i walks the ring as
     * evictions shift it. */
    for (j = 0; j < size; j++) {
        axxb_keyframe *k = &g->ring.kf[i];
        int evict;
        if (accepted) count_vote(k, vote[j]);
        evict = (k->tests >= VERIFY_TESTS && 2u * (uint64_t)k->passes < (uint64_t)k->tests) ||
                k->failed_in_row >= FAILS_IN_ROW;
        if (k->in_stats && (evict || recheck != NULL)) {
            axxb__rt_inv(&Tct, &k->P);
            if (!evict) evict = !residual_ok(g, recheck, m, f, &k->Q, &Tct, 0);
        }
        if (evict) {
            if (k->in_stats) {
                axxb__fuse_remove(f, &k->Q, &Tct);
                changed++;
            }
            axxb__ring_remove(&g->ring, i);
            g->keyframes_evicted++;
            continue;
        }
        if (!k->in_stats && k->passes >= VERIFY_TESTS) {
            axxb__rt_inv(&Tct, &k->P);
            if (residual_ok(g, L, m, f, &k->Q, &Tct, 0)) {
                k->in_stats = 1;
                axxb__fuse_add(f, &k->Q, &Tct);
                changed++;
            }
        }
        i++;
    }
    return changed;
}

/* A keyframe in the statistics that leaves a full ring can never be taken out of them
 * again, so it is judged once more on its way out, by its motions to the newest
 * keyframes in the statistics and to the sample taking its place when that was
 * accepted, at most SCREW_TESTS of them tested: it leaves the statistics too when
 * more than half fail, of two or more (a ring of 2 or 3 often has one to test).
 * An outlier voted in early (FAILS_IN_ROW) is tested by trusted scales only every
 * AXXB_RING_CAP / SCREW_TESTS samples or so, and could leave before its third failure.
 * A majority, not one failure: the scales pool motions of every size, whose gaps are
 * not of one spread, and one failure evicted 1.3 good samples of 400 a stream (25
 * clean streams of bench/python_batch.py), as against 0.24 without the rule.
 * Measured on axxb-sim streams of 300 samples, seeds 1-30 of both mounts, with
 * these two rules and the last ok estimate (calib.c): 0 of the 60 with 20% outliers
 * end inconsistent or no_motion (12 before), 3 of 60 with 30% (12 before); on seeds
 * 1-180, 1, 5 and 19 of 360 at 20, 25 and 30%, which the statistics restart of
 * calib.c (fused_solve) takes to 0 of 360 at each. */
static int departure_fails(axxb_gate *g, const axxb__gate_rules *rules, const limits *L,
                           const axxb_rt *Q, const axxb_rt *P, int accepted) {
    const axxb_keyframe *k = &g->ring.kf[0];
    double ea, ep;
    uint32_t i = g->ring.size, tested = 0, failed = 0;
    if (g->angle_gap.n < SCREW_TRUSTED) return 0; /* nothing to judge by */
    while (tested < SCREW_TESTS) {
        int vote;
        if (accepted) {
            vote = judge_motion(&g->rotated, rules, L, 0, &k->Q, &k->P, Q, P, &ea, &ep);
            accepted = 0;
        } else {
            if (--i == 0) break;
            if (!g->ring.kf[i].in_stats) continue;
            vote = judge_motion(&g->rotated, rules, L, 0, &k->Q, &k->P, &g->ring.kf[i].Q,
                                &g->ring.kf[i].P, &ea, &ep);
        }
        tested += vote == PASSED || vote == FAILED;
        failed += vote == FAILED;
    }
    return tested >= 2u && 2u * failed > tested;
}

#if !defined(AXXB_NO_CHANGE_WATCH) || !defined(AXXB_NO_MODEL_ALLOWANCE)
int axxb__gate_residual_scales(const axxb_gate *g, double *rot_rad, double *trans_m) {
    if (g->resid_rot.n < RESID_TRUSTED) return 0;
    *rot_rad = axxb__median_of(&g->resid_rot);
    *trans_m = axxb__median_of(&g->resid_trans);
    return 1;
}
#endif

#ifndef AXXB_NO_CHANGE_WATCH

int axxb__gate_agree(const axxb_gate *g, const axxb__gate_rules *rules, const axxb_rt *Q0,
                     const axxb_rt *P0, const axxb_rt *Q1, const axxb_rt *P1) {
    limits L;
    double ea, ep;
    int vote;
    if (g->angle_gap.n < SCREW_TRUSTED) return -1;
    limits_of(g, rules, &L);
    vote = judge_motion(NULL, rules, &L, 0, Q0, P0, Q1, P1, &ea, &ep);
    return vote == PASSED ? 1 : vote == FAILED ? 0 : -1;
}
#endif

axxb__gate_verdict axxb__gate_push(axxb_gate *g, const axxb__gate_rules *rules,
                                   const axxb__gate_model *model, axxb__fuse_stats *f,
                                   const axxb_rt *Q, const axxb_rt *P, const axxb_rt *Tct,
                                   uint32_t *changed) {
    unsigned char vote[AXXB_RING_CAP];
    axxb__gate_verdict v;
    limits L, early;
    const limits *recheck = NULL;
    int keyframe;
#ifndef AXXB_NO_CHANGE_WATCH
    g->far = 0;
#endif
    if (rules->sigmas == 0.0) {
        v = AXXB__GATE_ACCEPT;
        *changed = 0;
    } else {
        limits_of(g, rules, &L);
        if (!(g->retro_done & RETRO_SCREW) && g->angle_gap.n >= SCREW_TRUSTED) {
            g->retro_done |= RETRO_SCREW;
            retro_votes(g, rules, &L);
        }
        if (model != NULL && f->n >= RESID_WARM) {
            uint32_t due = RETRO_RESIDUAL_WARM;
            if (g->resid_rot.n >= RESID_TRUSTED) due |= RETRO_RESIDUAL_TRUST;
            if ((due & ~g->retro_done) != 0 && recheck_limits(g, rules, model, &early))
                recheck = &early;
            g->retro_done |= due;
        }
        v = screw_test(g, rules, &L, Q, P, vote);
        if (v != AXXB__GATE_REJECT_SCREW) {
            if (!residual_ok(g, &L, model, f, Q, Tct, 1))
                v = AXXB__GATE_REJECT_RESIDUAL;
            else if (v == AXXB__GATE_PENDING && model != NULL && f->n >= RESID_WARM &&
                     g->resid_rot.n >= RESID_TRUSTED)
                v = AXXB__GATE_ACCEPT; /* the residual test alone vouches for it (not
                                          while its scales are untrusted and it passes
                                          everything: a glitch 2.5 m off, whose motions
                                          rule 3 leaves untested, got in so) */
        }
        *changed = tend_keyframes(g, &L, model, f, vote, v == AXXB__GATE_ACCEPT, recheck);
    }
    if (v == AXXB__GATE_REJECT_SCREW) g->rejected_screw++;
    if (v == AXXB__GATE_REJECT_RESIDUAL) g->rejected_residual++;
    if (v == AXXB__GATE_ACCEPT) {
        axxb__fuse_add(f, Q, Tct);
        (*changed)++;
    }
    /* While the ring has room every sample is kept, whatever its spacing: a pending
     * one would be lost otherwise (the first dozen samples of every stream, before any
     * motion is large enough to test), and an accepted one could not be taken out
     * again if later votes find it out (early acceptances are judged by scales from a
     * handful of values). In a full ring a sample needs the spacing, or a small ring
     * would fill with samples too close to test one another, for good. */
    if (v == AXXB__GATE_ACCEPT || v == AXXB__GATE_PENDING) {
        keyframe = g->ring.size < AXXB_RING_CAP;
        if (!keyframe) {
            double R[3][3];
            axxb__mat3_mul_tn(R, AXXB__C3(g->ring.kf[g->ring.size - 1u].Q.R), AXXB__C3(Q->R));
            keyframe = axxb__rot_angle(AXXB__C3(R)) >= rules->keyframe_rotation_rad;
        }
        if (keyframe) {
            const axxb_keyframe *oldest = &g->ring.kf[0];
            if (g->ring.size == AXXB_RING_CAP && oldest->in_stats && rules->sigmas != 0.0 &&
                departure_fails(g, rules, &L, Q, P, v == AXXB__GATE_ACCEPT)) {
                axxb_rt Tct_oldest;
                axxb__rt_inv(&Tct_oldest, &oldest->P);
                axxb__fuse_remove(f, &oldest->Q, &Tct_oldest);
                (*changed)++;
                g->keyframes_evicted++;
            }
            if (axxb__ring_append(&g->ring, Q, P, v == AXXB__GATE_ACCEPT)) g->pending_dropped++;
        } else if (v == AXXB__GATE_PENDING) {
            g->pending_dropped++;
        }
    }
    return v;
}

/* A restart keeps at least this many keyframes: three fit any X exactly, and a ring of
 * three restarted to them made a wrong mount ok, 98-167 deg off, on 28 of 40 streams
 * (a review); from eight a wrong X leaves its residual (none of 150 streams a mount at
 * ring capacity 8, 16 or 32 was ok). So a ring under 8 has no restart. */
#define RESTART_KEEPS_AT_LEAST 8u
/* A restart needs statistics whose rotation residual is this many times the screw
 * tests' noise scale, once that is trusted. A sample's residual, per component, is the
 * noise of two poses; an angle gap is that of four, sqrt 2 times it, so consistent
 * data sit near 0.7: measured 0.40-1.49, median 0.67-0.71, on axxb-sim streams whose
 * rotation noise (--rot-noise 0.12, 0.16) makes them inconsistent by itself (up to
 * 4.3 and 6.1 at samples 7-11, before the scale is trusted: a review). Outliers let
 * in at the start of streams with 30-40% of them: 10-600, median 300, with 11 of some
 * 2000 decisions between 2 and 10 (seeds 1-30). Noise is not helped by a restart, and
 * keeping its samples keeps it averaging out (0.02 rad a component on every pose,
 * tests/check_gate.c: inconsistent at samples 30-32, ok at 200). */
#define RESTART_NOISE_RATIO 10.0

int axxb__gate_restart_stats(const axxb_gate *g, axxb__fuse_stats *f, double residual_rot_rad) {
    uint32_t i, kept = 0;
    axxb_rt Tct;
    /* (the gate off has no gaps, so no trusted scale, and no restart) */
    if (g->angle_gap.n < SCREW_TRUSTED ||
        !(residual_rot_rad > RESTART_NOISE_RATIO * MAD_TO_SIGMA * axxb__median_of(&g->angle_gap)))
        return 0;
    for (i = 0; i < g->ring.size; i++) kept += g->ring.kf[i].in_stats != 0;
    /* Once the statistics hold twice what a restart keeps, not at every solve: data
     * that stay inconsistent whatever is dropped, a wrong mount (the ring's own
     * motions contradict it), restarted at 268 of 300 samples, which halved the
     * filter's speed; now 8 times in 300, and the outliers of a poisoned start go as
     * before (0 of 120 streams not ok at 30 and 40%, seeds 1-60). */
    if (kept < RESTART_KEEPS_AT_LEAST || !(f->n >= 2.0 * (double)kept)) return 0;
    /* summed afresh, not by taking the others out: their number has no bound, nor
     * has the rounding that taking them out would leave behind */
    axxb__fuse_clear(f);
    for (i = 0; i < g->ring.size; i++)
        if (g->ring.kf[i].in_stats) {
            axxb__rt_inv(&Tct, &g->ring.kf[i].P);
            axxb__fuse_add(f, &g->ring.kf[i].Q, &Tct);
        }
    return 1;
}

void axxb__gate_consistency(const axxb_gate *g, const axxb_rt *X, double rho, double *rot_rad,
                            double *trans_m) {
    double vr[AXXB_RING_CAP], vt[AXXB_RING_CAP];
    uint32_t i, n = 0, newest = g->ring.size;
    axxb_rt A, B, AX, XB, E;
    *rot_rad = *trans_m = 0.0;
    for (i = g->ring.size; i > 0; i--)
        if (g->ring.kf[i - 1u].in_stats) {
            newest = i - 1u;
            break;
        }
    if (newest == g->ring.size) return;
    for (i = 0; i < newest; i++) {
        const axxb_keyframe *k = &g->ring.kf[i];
        if (!k->in_stats) continue;
        axxb__rt_between(&A, &k->Q, &g->ring.kf[newest].Q);
        axxb__rt_between(&B, &k->P, &g->ring.kf[newest].P);
        B.t[0] *= rho, B.t[1] *= rho, B.t[2] *= rho; /* to metres; exact for rho = 1 */
        axxb__rt_mul(&AX, &A, X);
        axxb__rt_mul(&XB, X, &B);
        axxb__rt_between(&E, &AX, &XB);
        vr[n] = axxb__rot_angle(AXXB__C3(E.R));
        vt[n] = axxb__norm3(E.t);
        n++;
    }
    if (n == 0) return;
    *rot_rad = axxb__median_in_place(vr, n);
    *trans_m = axxb__median_in_place(vt, n);
}
