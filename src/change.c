/*
 * change.c -- the fused mode's change watch: has the stream changed under the
 * calibrator? (axxb_estimate.stream_changes)
 *
 * The gate judges every sample by its motions to the keyframes. When the target is
 * moved, or the camera on its mount, every motion from a sample before the change to
 * one after it breaks the screw invariants, and so every later sample is rejected: the
 * ring never takes one in, and the statistics keep the old X for good. The samples
 * after the change still agree with one another, which rejected outliers do not (a
 * random pose breaks the invariants against any other), so the watch keeps the latest
 * rejected ones (by far: a gate three times as wide would reject them too) while they
 * agree, and calls a change once AXXB_WATCH_CAP of them, in a row, have passed CHANGE_PASSES screw
 * tests among themselves and failed none.
 *
 * Unit invariance: nothing here carries a length; the tests are the gate's, and whether
 * the old X still holds is judged against the residual test's own noise scales.
 */
#include <math.h>

#include "internal.h"

#ifndef AXXB_NO_CHANGE_WATCH

/* Screw tests among the watched samples that must pass before a change is called, of
 * the six motions among four samples that the gate can test: rule 2 leaves out those
 * under fused_min_rotation_rad, which on a camera-rate stream whose watched samples
 * are spaced by the keyframe rotation (5 deg against 10, by default) leaves three,
 * from each sample to the next but one and the first to the last. A good sample is
 * rejected about once in 300 on clean streams (axxb.h, fused_gate_sigmas), so four in
 * a row, with no acceptance between, are rare, and an outlier fails its tests against
 * the others (one failure clears the watch). */
#define CHANGE_PASSES 3u

/* as gate.c's: exact data leave rounding only */
#define ROUNDING_FLOOR 1e-12

/* A run of rejections this long, wide in most of its samples, lets its wide ones into
 * the watch (axxb__watch_step). Runs of outliers are short: at most 8 in a row on the
 * real files, 11 on axxb-sim streams with 40% of the camera poses random. */
#define WIDE_RUN 32u

void axxb__watch_clear(axxb_change_watch *w) { w->size = w->run = w->run_wide = 0; }

/* One more rejection in the run, wide or not. The counts are halved, not saturated,
 * at their limit: what is judged is the share of wide ones. */
static void count_run(axxb_change_watch *w, uint32_t wide) {
    if (w->run == UINT16_MAX) {
        w->run = (uint16_t)(w->run / 2u);
        w->run_wide = (uint16_t)(w->run_wide / 2u);
    }
    w->run++;
    w->run_wide = (uint16_t)(w->run_wide + (wide != 0u));
}

/* w <- w without its sample k, and the tests of its motions. */
static void drop(axxb_change_watch *w, uint32_t k) {
    uint32_t i, below = (1u << k) - 1u;
    if (k == 0u && w->size > 1u)
        w->first += w->step[0];
    else if (k > 0u && k + 1u < w->size) /* the steps on either side join (saturating) */
        w->step[k - 1u] = w->step[k] > UINT32_MAX - w->step[k - 1u]
                              ? UINT32_MAX
                              : w->step[k - 1u] + w->step[k];
    for (i = k; i + 2u < w->size; i++) w->step[i] = w->step[i + 1u];
    for (i = k; i + 1u < w->size; i++) {
        w->Q[i] = w->Q[i + 1u];
        w->P[i] = w->P[i + 1u];
        w->passed[i] = w->passed[i + 1u];
    }
    w->size--;
    for (i = 0; i < w->size; i++) /* bit k out, the bits above it down one */
        w->passed[i] = (uint8_t)((w->passed[i] & below) | ((w->passed[i] >> 1) & ~below));
}

/* w <- w with sample (Q, P) of index `sample` appended, `passed` the bits of its motions
 * from the watched ones that passed (bit i: from sample i); the oldest is dropped when
 * full, and with it the tests of its motions. */
static void append(axxb_change_watch *w, const axxb_rt *Q, const axxb_rt *P, uint64_t sample,
                   uint32_t passed) {
    uint32_t i;
    uint64_t last = w->first;
    for (i = 0; i + 1u < w->size; i++) last += w->step[i];
    if (w->size == AXXB_WATCH_CAP) {
        drop(w, 0);
        passed >>= 1;
    }
    w->passed[w->size] = (uint8_t)passed;
    if (w->size == 0)
        w->first = sample;
    else /* a watch spans 2^32 samples (months at camera rate) only if it waits that long */
        w->step[w->size - 1u] = sample - last > UINT32_MAX ? UINT32_MAX : (uint32_t)(sample - last);
    w->Q[w->size] = *Q;
    w->P[w->size] = *P;
    w->size++;
}

/* Is Q the keyframe rotation or more from the newest watched sample (w not empty)? */
static int spaced(const axxb_change_watch *w, const axxb__gate_rules *rules, const axxb_rt *Q) {
    double R[3][3];
    axxb__mat3_mul_tn(R, AXXB__C3(w->Q[w->size - 1u].R), AXXB__C3(Q->R));
    return axxb__rot_angle(AXXB__C3(R)) >= rules->keyframe_rotation_rad;
}

int axxb__watch_step(axxb_change_watch *w, const axxb_gate *g, const axxb__gate_rules *rules,
                     axxb__gate_verdict v, const axxb_rt *Q, const axxb_rt *P,
                     uint64_t sample) {
    uint32_t i, j, passed = 0, passes = 0, failed = 0, failed_mask = 0, held = 0, confirmed = 0;
    int agree[AXXB_WATCH_CAP];
    if (v == AXXB__GATE_ACCEPT) {
        axxb__watch_clear(w); /* the keyframes' stream goes on */
        return 0;
    }
    /* Rejected by far (axxb_gate.far), by either test: a small change passes some
     * screw tests (A = X1 B X2^-1 can keep B's angle and pitch when B's axis is across
     * the change's), and fails the residual test by far; good samples that the tests
     * reject fail them by little, in runs that agree (false changes on axxb-sim's
     * camera-rate streams, before). A pending sample says nothing. */
    if (v != AXXB__GATE_REJECT_SCREW && v != AXXB__GATE_REJECT_RESIDUAL) return 0;
    count_run(w, g->far & AXXB__REJECT_WIDE);
    /* A shift of a few noise widths, with no turn, is never far, but it is wide in
     * nearly every sample of the run it starts (WIDE_LIMITS, gate.c), which the runs of
     * good samples rejected are not. */
    if (!(g->far & AXXB__REJECT_FAR) &&
        !((g->far & AXXB__REJECT_WIDE) && w->run >= WIDE_RUN && 2u * w->run_wide > w->run))
        return 0;
    /* Spaced like keyframes: at camera rate, the next frames are the same pose again,
     * and their tests would count one motion many times. */
    if (w->size > 0 && !spaced(w, rules, Q)) return 0;
    for (i = 0; i < w->size; i++) {
        agree[i] = axxb__gate_agree(g, rules, &w->Q[i], &w->P[i], Q, P);
        failed += agree[i] == 0;
        if (agree[i] == 0) failed_mask |= 1u << i;
        if (agree[i] == 1) passed |= 1u << i;
        held |= w->passed[i];
        if (w->passed[i] != 0) confirmed |= 1u << i;
    }
    confirmed |= held; /* a sample is confirmed by a test passed from it or to it */
    /* Failed against two or more watched samples that have passed a test among
     * themselves, and agreed with none: an outlier among the new stream's samples, left
     * out (with 20% of the camera poses random at camera rate, starting the watch again
     * from such a sample put the call 78-92 samples after the move, median; 47-63 so).
     * Not when they have passed none: two outliers that no test joined would keep every
     * good sample out (three of 80 such streams stayed inconsistent). Any other failure:
     * one of the two is no part of a new stream, and the watch starts again from this
     * sample. */
    if (failed >= 2 && passed == 0 && held != 0) return 0;
    if (failed > 0 && passed != 0 && (failed_mask & confirmed) == 0) {
        /* Agreed with some, and failed only samples no test had joined to the others:
         * those are the outliers, left out. (An outlier whose motions to the watched
         * samples are too short to test joins untested; the next good sample failed
         * it, and starting again from that sample dropped the good ones: 6 of 40
         * camera-rate streams, 20% outliers, moved at sample 200, were never called,
         * and ended inconsistent.) */
        uint32_t held_before = w->size;
        for (i = held_before; i-- > 0u;)
            if (failed_mask & (1u << i)) drop(w, i);
        for (passed = 0, i = j = 0; i < held_before; i++) /* the kept ones' bits, renumbered */
            if (!(failed_mask & (1u << i))) passed |= (uint32_t)(agree[i] == 1) << j++;
        /* its spacing was checked against the newest before the drops (a review: a
         * sample 3 deg from the newest kept joined, and its tests counted twice) */
        if (w->size > 0 && !spaced(w, rules, Q)) return 0;
    } else if (failed > 0) {
        w->size = 0; /* the run goes on */
        passed = 0;
    }
    append(w, Q, P, sample, passed);
    if (w->size < AXXB_WATCH_CAP) return 0;
    /* the tests among the samples held now, not those of samples the watch dropped */
    for (i = 0; i < w->size; i++)
        for (passed = w->passed[i]; passed != 0; passed &= passed - 1u) passes++;
    return passes >= CHANGE_PASSES;
}

int axxb__watch_fits(const axxb_change_watch *w, const axxb_gate *g, const axxb_rt *X,
                     double rho, double sigmas, double fit_rot, double fit_trans) {
    double vr[AXXB_WATCH_CAP * (AXXB_WATCH_CAP - 1) / 2];
    double vt[AXXB_WATCH_CAP * (AXXB_WATCH_CAP - 1) / 2];
    double scale_rot, scale_trans, rot, trans, lengths = axxb__norm3(X->t);
    /* a pair's disagreement is the difference of two samples' residuals: sqrt 2 of one */
    double k = sigmas / AXXB__NORM3_MEDIAN * 1.4142135623730951;
    axxb_rt Y[AXXB_WATCH_CAP], QX, Tct, E;
    uint32_t i, j, n = 0;
    if (w->size < 2) return 0;
    /* A change right after the estimate's first ok (a planar start, then one turn)
     * comes before the gate has residuals of its own to scale by: it was counted as X
     * not fitting, untested. The fit's residuals are of the same samples' noise, per
     * component: the median norm of three such is AXXB__NORM3_MEDIAN of them. */
    if (!axxb__gate_residual_scales(g, &scale_rot, &scale_trans)) {
        scale_rot = AXXB__NORM3_MEDIAN * fit_rot;
        scale_trans = AXXB__NORM3_MEDIAN * fit_trans;
    }
    /* The target (eye-in-hand: in the base; eye-to-hand: in the gripper) as each sample
     * sees it through X: one and the same, to the noise, when X still holds. */
    for (i = 0; i < w->size; i++) {
        axxb__rt_inv(&Tct, &w->P[i]);
        Tct.t[0] *= rho, Tct.t[1] *= rho, Tct.t[2] *= rho; /* to metres; exact for rho = 1 */
        axxb__rt_mul(&QX, &w->Q[i], X);
        axxb__rt_mul(&Y[i], &QX, &Tct);
        lengths += axxb__norm3(w->Q[i].t) + axxb__norm3(Tct.t);
    }
    for (j = 1; j < w->size; j++)
        for (i = 0; i < j; i++) {
            axxb__rt_between(&E, &Y[i], &Y[j]);
            vr[n] = axxb__rot_angle(AXXB__C3(E.R));
            vt[n] = axxb__norm3(E.t);
            n++;
        }
    rot = axxb__median_in_place(vr, n);
    trans = axxb__median_in_place(vt, n);
    return (rot <= k * scale_rot || rot <= ROUNDING_FLOOR) &&
           (trans <= k * scale_trans || trans <= ROUNDING_FLOOR * lengths);
}

#endif
