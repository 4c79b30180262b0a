/*
 * calib.c -- the calibrator: init / push / estimate / reset. It ties the modules
 * together in the order data flows: validation, then selection and the pair solve
 * (paper, traditional) or the gate and the statistics' solve (fused).
 */
#include <float.h>
#include <math.h>
#include <stddef.h>
#include <string.h>

#include "internal.h"

/* "axxb" in ASCII: a calibrator that axxb_init never saw (zeroed or garbage memory)
 * is very unlikely to hold it. */
#define CALIB_MAGIC 0x61787862u

#define DEG (AXXB_PI / 180.0)

/* AXXB_CAMERA_MOTIONS: the chain of composed camera poses. */
enum { CHAIN_NONE = 0, CHAIN_RUNNING = 1, CHAIN_BROKEN = 2 };

void axxb_config_default(axxb_config *cfg) {
    AXXB_ASSERT(cfg != NULL);
    cfg->mount = AXXB_EYE_IN_HAND;
    cfg->mode = AXXB_MODE_FUSED;
    cfg->min_axis_angle_rad = 30.0 * DEG;
    cfg->min_rotation_rad = 30.0 * DEG;
    cfg->max_translation_m = 2.0;
    cfg->search_cap = 300;
    cfg->orthonormal_tol = AXXB_DEFAULT_ORTHONORMAL_TOL;
    cfg->min_pair_conditioning = 1e-6;
    cfg->fused_keyframe_rotation_rad = 5.0 * DEG;
    cfg->fused_min_rotation_rad = 10.0 * DEG;
    cfg->fused_gate_sigmas = 4.0;
    cfg->fused_refine = 1;
    cfg->camera_input = AXXB_CAMERA_POSES;
    cfg->unknown_scale = 0;
}

/* The double fields' ranges, closed: an open end is the adjacent double (0x1p-1074,
 * the least positive one, for "> 0"; 1 - 2^-53 for "< 1"), so one test serves all.
 * A table: fourteen soft-float comparisons written out cost the Cortex-M4F more code
 * than this loop and its 168 bytes. */
static const struct {
    size_t offset;
    double lo, hi;
} config_ranges[] = {
    {offsetof(axxb_config, min_axis_angle_rad), 0.0, AXXB_PI / 2.0},
    {offsetof(axxb_config, min_rotation_rad), 0.0, AXXB_PI},
    {offsetof(axxb_config, max_translation_m), 0x1p-1074, DBL_MAX},
    {offsetof(axxb_config, orthonormal_tol), 0.0, 0.1},
    {offsetof(axxb_config, min_pair_conditioning), 1e-7, 0x1.fffffffffffffp-1},
    {offsetof(axxb_config, fused_keyframe_rotation_rad), 0x1p-1074, AXXB_PI},
    {offsetof(axxb_config, fused_min_rotation_rad), 0.0, AXXB_PI},
};

/* Every comparison is written so that NaN fails it. */
static int config_ok(const axxb_config *cfg) {
    size_t i;
    for (i = 0; i < sizeof config_ranges / sizeof config_ranges[0]; i++) {
        double v = *(const double *)(const void *)((const char *)cfg + config_ranges[i].offset);
        if (!(v >= config_ranges[i].lo && v <= config_ranges[i].hi)) return 0;
    }
    return (cfg->mount == AXXB_EYE_IN_HAND || cfg->mount == AXXB_EYE_TO_HAND) &&
           (cfg->mode == AXXB_MODE_PAPER || cfg->mode == AXXB_MODE_TRADITIONAL ||
            cfg->mode == AXXB_MODE_FUSED) &&
           cfg->search_cap >= 1 &&
           (cfg->fused_gate_sigmas == 0.0 ||
            (cfg->fused_gate_sigmas >= AXXB_GATE_SIGMAS_MIN &&
             cfg->fused_gate_sigmas <= AXXB_GATE_SIGMAS_MAX)) &&
           (cfg->camera_input == AXXB_CAMERA_POSES || cfg->camera_input == AXXB_CAMERA_MOTIONS) &&
           (cfg->unknown_scale == 0 || cfg->unknown_scale == 1);
}

static void placeholder_estimate(axxb_estimate *est) {
    memset(est, 0, sizeof *est);
    est->status = AXXB_ERR_TOO_FEW_MOTIONS;
    axxb_tf_identity(&est->X);
}

axxb_status axxb_init(axxb_calib *c, const axxb_config *cfg) {
    axxb_config copy; /* cfg may point into c itself */
    AXXB_ASSERT(c != NULL && cfg != NULL);
    copy = *cfg;
    if (!config_ok(&copy)) {
        c->magic = 0;
        return AXXB_ERR_BAD_CONFIG;
    }
    /* Zero everything first, so that a calibrator made over garbage memory is
     * bit-identical to one made over zeroed memory. */
    memset(c, 0, sizeof *c);
    c->cfg = copy;
    c->magic = CALIB_MAGIC;
    axxb_reset(c);
    return AXXB_OK;
}

void axxb_reset(axxb_calib *c) {
    AXXB_ASSERT(c != NULL && c->magic == CALIB_MAGIC);
    c->samples = 0;
    axxb__select_reset(&c->sel);
    axxb__gate_clear(&c->gate);
    c->gate.rejected_screw = c->gate.rejected_residual = 0;
    c->gate.keyframes_evicted = c->gate.pending_dropped = 0;
    axxb__fuse_clear(&c->fuse);
    c->unsolved = 0;
    c->has_last = c->has_model = 0;
    memset(&c->last_Q, 0, sizeof c->last_Q); /* the same bytes as a fresh init's */
    memset(&c->last_P, 0, sizeof c->last_P);
    memset(&c->X_model, 0, sizeof c->X_model);
    memset(&c->Y, 0, sizeof c->Y);
    c->rho = 1.0;
#ifndef AXXB_NO_MODEL_ALLOWANCE
    c->model_sigma_rot = c->model_sigma_trans = 0.0f;
#endif
    c->chain = CHAIN_NONE;
    c->rejected_before = 0;
#ifndef AXXB_NO_CHANGE_WATCH
    axxb__watch_clear(&c->watch);
#endif
    placeholder_estimate(&c->est);
}

/* Validation and conversion to the motion frames of DESIGN.md section 1:
 * Q = T_base_gripper (eye-in-hand) or its inverse (eye-to-hand), P = T_camera_target^-1
 * (and Tct, T_camera_target itself, which the fused statistics are written in).
 * Rotations within tolerance of orthonormal are polished, so that everything
 * downstream works on rotations exact to rounding. */
static axxb_status to_motion_frames(const axxb_calib *c, const axxb_tf *T_base_gripper,
                                    const axxb_tf *T_camera_target, axxb_rt *Q, axxb_rt *P,
                                    axxb_rt *Tct) {
    axxb_status st = axxb_tf_check(T_base_gripper, c->cfg.orthonormal_tol);
    if (st != AXXB_OK) return st;
    st = axxb_tf_check(T_camera_target, c->cfg.orthonormal_tol);
    if (st != AXXB_OK) return st;
    axxb__rt_from_tf(Q, T_base_gripper);
    axxb__rt_from_tf(Tct, T_camera_target);
    axxb__so3_polish(Q->R);
    axxb__so3_polish(Tct->R);
    if (c->cfg.mount == AXXB_EYE_TO_HAND) axxb__rt_inv(Q, Q);
    if (c->cfg.camera_input == AXXB_CAMERA_MOTIONS) {
        /* motion synthesis: P_k = P_{k-1} B_k; a chain starts at P = I. The product of
         * rotations drifts from orthonormal by an ulp or so a step: polished, as
         * inputs are, so that a chain of millions stays a rotation. */
        if (c->chain == CHAIN_RUNNING) {
            axxb__rt_mul(P, &c->P_chain, Tct);
            axxb__so3_polish(P->R);
        } else {
            axxb_tf I;
            axxb_tf_identity(&I);
            axxb__rt_from_tf(P, &I);
        }
        axxb__rt_inv(Tct, P);
        return AXXB_OK;
    }
    axxb__rt_inv(P, Tct);
    return AXXB_OK;
}

/* The traditional method is Algorithm I with every rule switched off: then every
 * sample is a motion, so each pair is two consecutive motions. */
static void rules_of(const axxb_config *cfg, axxb__rules *rules) {
    if (cfg->mode == AXXB_MODE_TRADITIONAL) {
        rules->min_axis_angle_rad = 0.0;
        rules->min_rotation_rad = 0.0;
        rules->max_translation_m = DBL_MAX;
        rules->search_cap = UINT32_MAX;
    } else {
        rules->min_axis_angle_rad = cfg->min_axis_angle_rad;
        rules->min_rotation_rad = cfg->min_rotation_rad;
        rules->max_translation_m = cfg->max_translation_m;
        rules->search_cap = cfg->search_cap;
    }
}

static void record_calibration(axxb_calib *c, const axxb__pair_solution *sol) {
    axxb__rt_to_tf(&c->est.X, &sol->X);
    c->est.status = AXXB_OK;
    c->est.scale = 1.0 / sol->rho;
    c->est.sample = c->samples;
    c->est.calibrations++;
    c->est.residual_rot_rad = sol->residual_rot_rad;
    c->est.residual_trans_m = sol->residual_trans_m;
    c->est.pair_conditioning = sol->conditioning;
}

/* What each outcome of the fused solve means for the estimate. */
static axxb_status fused_status(axxb__fuse_outcome o) {
    switch (o) {
    case AXXB__FUSE_OK: return AXXB_OK;
    case AXXB__FUSE_TOO_FEW: return AXXB_ERR_TOO_FEW_MOTIONS;
    case AXXB__FUSE_PARALLEL_AXES: return AXXB_ERR_PARALLEL_AXES;
    case AXXB__FUSE_NO_ROTATION: return AXXB_ERR_NO_ROTATION;
    case AXXB__FUSE_NO_MOTION: return AXXB_ERR_NO_MOTION;
    case AXXB__FUSE_NO_SCALE: return AXXB_ERR_NO_SCALE;
    case AXXB__FUSE_INCONSISTENT:
    case AXXB__FUSE_TRANSLATIONS_CONTRADICT: return AXXB_ERR_INCONSISTENT;
    case AXXB__FUSE_NO_AXIS_TRANSLATION: return AXXB_ERR_NO_AXIS_TRANSLATION;
    }
    return AXXB_ERR_SOLVER;
}

/* The status as reported: the solve's, unless the gate has rejected more samples than
 * it accepted (since the stream's last change). The accepted ones then make an X that
 * the bulk of the data contradict (a wrong mount lets a run of neighbouring samples
 * agree, and the gate judges the rest by their X), and it is not claimed, whole or the
 * part of it a degenerate status claims (a wrong mount whose run was too short to
 * determine X, after the change watch took the run's end for a change: parallel_axes,
 * 150 of 200 samples rejected). Only the report changes: the gate goes on judging by
 * that X, so the status returns if acceptances overtake. Camera poses only: poses
 * composed from camera motions drift, and the residual test rejects by the drift (on
 * odometry-like streams, up to 70% of samples, the estimate right). */
static axxb_status reported_status(const axxb_calib *c) {
    axxb_status st = c->est.status;
#ifdef AXXB_NO_CHANGE_WATCH /* (no changes, and no room: the Cortex-M4F) */
    if (st == AXXB_OK && c->cfg.camera_input == AXXB_CAMERA_POSES &&
#else
    if ((st == AXXB_OK || st == AXXB_ERR_PARALLEL_AXES || st == AXXB_ERR_NO_ROTATION ||
         st == AXXB_ERR_NO_AXIS_TRANSLATION || st == AXXB_ERR_NO_SCALE) &&
        c->cfg.camera_input == AXXB_CAMERA_POSES &&
#endif
        c->est.rejected_screw + c->est.rejected_residual - c->rejected_before >
            c->est.samples_accepted)
        return AXXB_ERR_INCONSISTENT;
    return st;
}

#ifndef AXXB_NO_MODEL_ALLOWANCE
/* The sigma of an ok solve as the gate allows for it (gate.c, residual_ok), in a float.
 * The solve's covariance scales with its residuals' RMS (fit, a component), which the
 * samples the gate let in with a stretched allowance stretch in turn: glitches of a
 * few cm at camera rate, let in so, blew sigma_trans up and with it the limits (a
 * review: admitted 35 against 4, the final X 3x worse). So sigma is scaled down to the
 * gate's robust noise scale (the residuals' median norm, a component: median / 1.538)
 * where that is below the fit's. 0, no allowance, when the solve has no sigma (an X
 * fitted exactly by three samples: unknown, axxb_estimate.sigma_rot_rad) or one past a
 * float's range, where a conversion is undefined (lengths up to 1e30,
 * AXXB_MAX_COORDINATE, leave sigmas far below 3e38). */
static float gate_sigma(const axxb_gate *g, double sigma, double fit, int rotation) {
    double robust_rot, robust_trans, robust;
    if (axxb__gate_residual_scales(g, &robust_rot, &robust_trans)) {
        robust = (rotation ? robust_rot : robust_trans) / AXXB__NORM3_MEDIAN;
        if (robust < fit) sigma *= robust / fit;
    }
    return sigma < (double)FLT_MAX ? (float)sigma : 0.0f;
}
#endif

static void record_fused(axxb_calib *c, const axxb__fuse_solution *sol) {
    int i, j;
    c->est.status = fused_status(sol->outcome);
    if (c->est.status == AXXB_ERR_TOO_FEW_MOTIONS) return; /* still the placeholder */
    c->est.contradiction = sol->outcome == AXXB__FUSE_INCONSISTENT ? AXXB_CONTRADICTION_ROTATIONS
                           : sol->outcome == AXXB__FUSE_TRANSLATIONS_CONTRADICT
                               ? AXXB_CONTRADICTION_TRANSLATIONS
                               : AXXB_CONTRADICTION_NONE;
    axxb__rt_to_tf(&c->est.X, &sol->X);
    c->est.sample = c->samples;
    c->est.scale = c->est.sigma_scale = 0.0;
    if (c->est.status == AXXB_OK) {
        /* an X the report does not claim is no calibration (reported_status) */
        if (reported_status(c) == AXXB_OK) c->est.calibrations++;
        c->X_model = sol->X;
        c->Y = sol->Y;
        c->has_model = 1;
#ifndef AXXB_NO_MODEL_ALLOWANCE
        c->model_sigma_rot = gate_sigma(&c->gate, sol->sigma_rot_rad, sol->residual_rot_rad, 1);
        c->model_sigma_trans =
            gate_sigma(&c->gate, sol->sigma_trans_m, sol->residual_trans_m, 0);
#endif
        c->rho = sol->rho;
        /* scale = 1 / rho: first order, sigma_scale = sigma_rho / rho^2 */
        c->est.scale = 1.0 / sol->rho;
        if (c->cfg.unknown_scale) c->est.sigma_scale = sqrt(sol->var_rho) / (sol->rho * sol->rho);
    }
    c->est.residual_rot_rad = sol->residual_rot_rad;
    c->est.residual_trans_m = sol->residual_trans_m;
    c->est.pair_conditioning = 0.0;
    for (i = 0; i < 6; i++)
        for (j = 0; j < 6; j++) c->est.cov[i][j] = sol->cov[i][j];
    c->est.sigma_rot_rad = sol->sigma_rot_rad;
    c->est.sigma_trans_m = sol->sigma_trans_m;
    for (i = 0; i < 3; i++) c->est.unobservable_axis[i] = sol->unobservable_axis[i];
    axxb__gate_consistency(&c->gate, &sol->X, sol->rho, &c->est.consistency_rot_rad,
                           &c->est.consistency_trans_m);
}

static void gate_rules_of(const axxb_config *cfg, axxb__gate_rules *rules) {
    rules->min_rotation_rad = cfg->fused_min_rotation_rad;
    rules->max_translation_m = cfg->max_translation_m;
    rules->keyframe_rotation_rad = cfg->fused_keyframe_rotation_rad;
    rules->sigmas = cfg->fused_gate_sigmas;
    rules->pitch = !cfg->unknown_scale;
}

static axxb_outcome outcome_of_verdict(axxb__gate_verdict v) {
    switch (v) {
    case AXXB__GATE_PENDING: return AXXB_OUTCOME_PENDING;
    case AXXB__GATE_REJECT_SCREW: return AXXB_OUTCOME_REJECT_SCREW;
    case AXXB__GATE_REJECT_RESIDUAL: return AXXB_OUTCOME_REJECT_RESIDUAL;
    case AXXB__GATE_ACCEPT: break;
    }
    return AXXB_OUTCOME_ACCUMULATED;
}

/* Fused mode: the gate decides what enters the statistics, and whenever they change
 * the estimate is solved again, from the last determined X when there is one (a
 * rotation left arbitrary about an axis is no start for Newton's method, so not after
 * a degenerate one). */
/* Fused mode solves its statistics again only when enough has changed since the last
 * solve: at once while X is not determined, then whenever the changes reach 1/20 of the
 * samples in them, and at least every SOLVE_AT_MOST_EVERY changes. A camera-rate stream
 * adds a sample every few milliseconds that moves the optimum by a hair; solving each
 * time made the filter 20x slower than its parser (a solve is ~40 us). The estimate lags
 * by at most 5% of the data or 64 samples; axxb_refresh brings it up to date. */
#define SOLVE_FRACTION 20u
#define SOLVE_AT_MOST_EVERY 64u

/* claimed: the status as reported before the sample's counts. A sample that makes the
 * report ok again is solved at once, as the first calibration is: its X is new to the
 * caller, and counts as a calibration (record_fused). While the report stays overruled
 * the schedule is the usual one (solving every change there cost 4x). */
static int solve_due(const axxb_calib *c, int claimed) {
    if (c->unsolved == 0) return 0;
    if (c->est.status != AXXB_OK) return 1;
    if (!claimed && reported_status(c) == AXXB_OK) return 1;
    return c->unsolved >= SOLVE_AT_MOST_EVERY ||
           (uint64_t)c->unsolved * SOLVE_FRACTION >= (uint64_t)c->fuse.n;
}

/* Solve the fused statistics, from the last determined X when there is one. AXXB_OK
 * (the estimate recorded, whatever the data determine) or the solver's failure.
 * Statistics whose rotations contradict AX = XB far beyond the noise the gate now
 * measures are restarted from the ring's keyframes in them (axxb__gate_restart_stats),
 * and solved again: every one of those has been voted on by later samples, and a
 * sample that has left the ring can never be taken out again. With 30% of the camera
 * poses random, the first screw scales are learnt from gaps most of which involve an
 * outlier (a motion is clean only when both its ends are: 0.7^2 = 49%), every sample
 * passes until the scales settle some 30 samples later, and the outliers let in then
 * stayed: 3 of 60 axxb-sim streams of 300 samples ended inconsistent or no_motion, for
 * good, though the gate judged every sample right for the last 200 (23 of 60 at 40%).
 * Restarted: 0 of 60 at 30% and at 40%, 5 of 60 at 45%; at ring capacity 8, 0 of 60
 * at 20, 30 and 40% (9, 11 and 34 before). Only then, and at most once the statistics
 * have doubled (axxb__gate_restart_stats): an estimate that is ok, or degenerate (it
 * keeps its determined part), keeps all its samples, and so do translations that
 * contradict (a unit mixed up is no outlier), noise, and the gate off
 * (fused_gate_sigmas 0: every sample, as a batch would). */
static axxb_status fused_solve(axxb_calib *c) {
    axxb__fuse_solution sol;
    axxb_rt X_prev;
    axxb_status st;
    for (;;) {
        int determined = c->est.status == AXXB_OK;
        if (determined) axxb__rt_from_tf(&X_prev, &c->est.X);
        st = axxb__fuse_solve_scaled(&c->fuse, &c->ws, determined ? &X_prev : NULL,
                                     c->cfg.fused_refine, c->cfg.unknown_scale, &sol);
        if (st != AXXB_OK && st != AXXB_ERR_TOO_FEW_MOTIONS) return st; /* again next time */
        c->unsolved = 0;
        if (st == AXXB_ERR_TOO_FEW_MOTIONS) return AXXB_OK;
        record_fused(c, &sol);
        /* at most once: the restarted statistics hold the ring's keyframes only */
        if (c->est.status != AXXB_ERR_INCONSISTENT ||
            !axxb__gate_restart_stats(&c->gate, &c->fuse, c->est.residual_rot_rad))
            return AXXB_OK;
        c->est.stats_restarts++;
        c->est.samples_accepted = (uint64_t)c->fuse.n;
        c->unsolved = 1;
    }
}

/* The previous valid sample again, bit for bit (AXXB_OUTCOME_REPEAT)? Compared as the
 * frames both were converted to, which the same input always gives; a -0 for a 0 is
 * another sample, and a repeat missed costs only what repeats cost before. */
static int is_repeat(const axxb_calib *c, const axxb_rt *Q, const axxb_rt *P) {
    return c->has_last && memcmp(Q, &c->last_Q, sizeof *Q) == 0 &&
           memcmp(P, &c->last_P, sizeof *P) == 0;
}

/* Fused mode has no single candidate motion, nor a search (axxb_result). */
static void fused_outcome(axxb__selection *sel, axxb_outcome o) {
    sel->rotation_rad = sel->translation_m = sel->axis_angle_rad = 0.0;
    sel->search_restarted = 0;
    sel->outcome = o;
}

/* Returns the gate's verdict on the sample (which sel->outcome refines). */
static axxb__gate_verdict fused_step(axxb_calib *c, const axxb_rt *Q, const axxb_rt *P,
                                     const axxb_rt *Tct, axxb__selection *sel,
                                     axxb_status *solve_st) {
    axxb__gate_rules rules;
    axxb__gate_model model;
    axxb__gate_verdict v;
    uint32_t changed;
    uint64_t calibrations = c->est.calibrations, evicted = c->gate.keyframes_evicted;
    int claimed = reported_status(c) == AXXB_OK;
    /* Camera poses: by the last ok solve's X, not only while the estimate is ok: a
     * sample that makes it degenerate (an outlier let in while the residual scales
     * learn, say) would otherwise switch off the residual test that could find it out,
     * for good (one camera translation 1 m off among 50 samples of unknown scale left
     * the scale at 2.41 +- 0.24, reported ok; 1.002 without it). Not with camera
     * motions: their composed poses drift away from a Y that is no longer solved, and
     * the test rejected the samples that would have made the estimate ok again (4 of
     * the 100 odometry streams of docs/SCALE.md ended parallel_axes or
     * no_axis_translation). */
    int judge = c->has_model && (c->est.status == AXXB_OK ||
                                 c->cfg.camera_input == AXXB_CAMERA_POSES);
    if (judge) {
        model.X = c->X_model;
        model.Y = c->Y;
        model.rho = c->rho;
#ifndef AXXB_NO_MODEL_ALLOWANCE
        /* Allowed for only while the estimate is claimed: a degenerate spell judges by
         * the last ok X, and its sigma, from before the spell, widened the limits to
         * let in the glitches that came in it (0.36 m on a review's stream) */
        model.sigma_rot = claimed ? (double)c->model_sigma_rot : 0.0;
        model.sigma_trans = claimed ? (double)c->model_sigma_trans : 0.0;
#endif
    }
    gate_rules_of(&c->cfg, &rules);
    v = axxb__gate_push(&c->gate, &rules, judge ? &model : NULL, &c->fuse, Q, P, Tct,
                        &changed);
    fused_outcome(sel, outcome_of_verdict(v));
    c->est.samples_accepted = (uint64_t)c->fuse.n;
    c->est.rejected_screw = c->gate.rejected_screw;
    c->est.rejected_residual = c->gate.rejected_residual;
    c->est.keyframes_evicted = c->gate.keyframes_evicted;
    c->est.pending_dropped = c->gate.pending_dropped;
    c->unsolved += changed;
    /* An eviction most often takes out a sample the gate's estimate was fitted to (an
     * outlier that slipped in early; a pending keyframe's costs a needless solve):
     * solved at once, or the gate goes on judging by that estimate, and rejects the
     * good samples that would move it (a 1 m camera translation among the first 30
     * locked a scale 55% off in so). */
    if (!solve_due(c, claimed) && c->gate.keyframes_evicted == evicted) return v;
    *solve_st = fused_solve(c);
    if (*solve_st != AXXB_OK) {
        if (v == AXXB__GATE_ACCEPT) sel->outcome = AXXB_OUTCOME_DEGENERATE;
        return v;
    }
    if (v == AXXB__GATE_ACCEPT && c->est.calibrations > calibrations)
        sel->outcome = AXXB_OUTCOME_CALIBRATED;
    return v;
}

/* *e <- the estimate as reported: when reported_status overrides an ok solve, the rest
 * as for any status but ok (axxb.h: no covariance, sigmas infinite, no scale). */
static void report(const axxb_calib *c, axxb_estimate *e) {
    *e = c->est;
    e->status = reported_status(c);
    if (e->status == c->est.status) return;
    e->contradiction = AXXB_CONTRADICTION_OUTLIERS;
    memset(e->cov, 0, sizeof e->cov);
    e->sigma_rot_rad = e->sigma_trans_m = INFINITY;
    e->scale = e->sigma_scale = 0.0;
#ifndef AXXB_NO_CHANGE_WATCH /* (only a degenerate status, overruled, has one) */
    memset(e->unobservable_axis, 0, sizeof e->unobservable_axis);
#endif
}

axxb_status axxb_refresh(axxb_calib *c) {
    AXXB_ASSERT(c != NULL && c->magic == CALIB_MAGIC);
    if (c->cfg.mode == AXXB_MODE_FUSED && c->unsolved > 0) {
        axxb_status st = fused_solve(c);
        if (st != AXXB_OK) return st;
    }
    return reported_status(c);
}

#ifndef AXXB_NO_CHANGE_WATCH
/* The samples in the statistics before a change can be called. The benchmark's smooth
 * eye-to-hand stream read as eye-in-hand (tests/check_gate.c) had runs that agreed for
 * 13 to 45 samples before the gate rejected the rest, each taken for a change (two in
 * 200 samples, each reported ok for a while); at 50 there was one, at the end of a
 * first run of 145, after which the stream stays inconsistent. */
#define CHANGE_MIN_ACCEPTED 50u

/* The change watch called a change (change.c) at a sample the gate rejected (verdict
 * v): the statistics and the gate start again from the watched samples, the last of
 * them the sample just pushed, whose outcome and solve become the push's. The estimate
 * goes back to the placeholder, its counts kept, until they make one: an X kept on the
 * word of four samples, when they found it still held (a moved target), was reported
 * ok 5-10 deg off for hundreds of samples on real streams whose noise let a moved
 * camera pass for a moved target (a review), and the new samples' first estimate says
 * with its sigmas how well they determine X. x_changes counts the changes whose
 * samples X no longer held for. */
static void start_segment(axxb_calib *c, axxb__gate_verdict v, axxb__selection *sel,
                          axxb_status *solve_st) {
    uint32_t i;
    axxb_rt Tct;
    uint64_t calibrations = c->est.calibrations, stats_restarts = c->est.stats_restarts;
    uint64_t stream_changes = c->est.stream_changes, x_changes = c->est.x_changes;
    uint64_t chain_restarts = c->est.chain_restarts;
    int x_held = c->has_model && axxb__watch_fits(&c->watch, &c->gate, &c->X_model, c->rho,
                                                  c->cfg.fused_gate_sigmas,
                                                  c->est.residual_rot_rad,
                                                  c->est.residual_trans_m);
    placeholder_estimate(&c->est);
    c->est.calibrations = calibrations;
    c->est.stats_restarts = stats_restarts;
    c->est.stream_changes = stream_changes + 1u;
    c->est.x_changes = x_changes + (uint64_t)!x_held;
    c->est.chain_restarts = chain_restarts;
    c->est.segment_start = c->watch.first;
    axxb__gate_clear(&c->gate);
    axxb__fuse_clear(&c->fuse);
    c->unsolved = 0;
    c->has_model = 0; /* its Y was the old stream's */
    /* the sample just pushed is judged again, below */
    if (v == AXXB__GATE_REJECT_SCREW)
        c->gate.rejected_screw--;
    else
        c->gate.rejected_residual--;
    c->rejected_before = c->gate.rejected_screw + c->gate.rejected_residual;
    for (i = 0; i < c->watch.size; i++) {
        axxb__rt_inv(&Tct, &c->watch.P[i]);
        fused_step(c, &c->watch.Q[i], &c->watch.P[i], &Tct, sel, solve_st);
    }
    axxb__watch_clear(&c->watch);
}
#endif

axxb_status axxb_push(axxb_calib *c, const axxb_tf *T_base_gripper,
                      const axxb_tf *T_camera_target, axxb_result *result) {
    axxb_rt Q, P, Tct;
    axxb__rules rules;
    axxb__selection sel;
    axxb__pair_solution sol;
    axxb_status st, solve_st = AXXB_OK;
    uint64_t calibrations;
    int rebase = 0;

    AXXB_ASSERT(c != NULL && c->magic == CALIB_MAGIC);
    AXXB_ASSERT(T_base_gripper != NULL && T_camera_target != NULL);
    /* read after the asserts: read before, c->... let the compiler drop the NULL test */
    calibrations = c->est.calibrations;
    st = to_motion_frames(c, T_base_gripper, T_camera_target, &Q, &P, &Tct);
    if (st != AXXB_OK) {
        axxb_chain_break(c);
        return st;
    }

    c->samples++;
    if (c->cfg.camera_input == AXXB_CAMERA_MOTIONS) {
        rebase = c->chain == CHAIN_BROKEN;
        if (rebase) c->est.chain_restarts++;
        c->P_chain = P;
        c->chain = CHAIN_RUNNING;
    }
    if (c->cfg.mode == AXXB_MODE_FUSED) {
        if (rebase) { /* a new chain, a new target frame (axxb_camera_input) */
            axxb__gate_clear(&c->gate);
            axxb__fuse_clear(&c->fuse);
            c->unsolved = 0;
            c->has_last = c->has_model = 0; /* Y was the old target's */
        }
        if (is_repeat(c, &Q, &P)) {
            fused_outcome(&sel, AXXB_OUTCOME_REPEAT);
        } else {
            c->last_Q = Q;
            c->last_P = P;
            c->has_last = 1;
            axxb__gate_verdict v = fused_step(c, &Q, &P, &Tct, &sel, &solve_st);
#ifndef AXXB_NO_CHANGE_WATCH
            /* A ring under 8 has votes too small to outvote an outlier (axxb.h,
             * AXXB_RING_CAP), and no restart of the statistics either (gate.c): a
             * wrong mount at capacity 3 was taken for a change, and ended consistent
             * enough to be reported inconsistent by its rotations alone. */
            if (c->cfg.camera_input == AXXB_CAMERA_POSES && AXXB_RING_CAP >= 8) {
                axxb__gate_rules gate_rules;
                gate_rules_of(&c->cfg, &gate_rules);
                /* Only a claimed estimate of CHANGE_MIN_ACCEPTED samples or more is a
                 * stream that can change: data that no X fits (the wrong mount) let
                 * runs of neighbouring samples agree, and the gate rejects the rest as
                 * after a change; restarted, each run made an estimate of a few
                 * samples, and the next run looked like a change again. */
                if (axxb__watch_step(&c->watch, &c->gate, &gate_rules, v, &Q, &P,
                                     c->samples) &&
                    reported_status(c) == AXXB_OK &&
                    c->est.samples_accepted >= CHANGE_MIN_ACCEPTED)
                    start_segment(c, v, &sel, &solve_st);
            }
#else
            (void)v;
#endif
        }
    } else if (rebase) {
        axxb__select_rebase(&c->sel, &Q, &P, &sel);
    } else {
        rules_of(&c->cfg, &rules);
        axxb__select_step(&c->sel, &rules, &Q, &P, &sel);
    }
    if (c->cfg.mode != AXXB_MODE_FUSED && sel.outcome == AXXB_OUTCOME_CALIBRATED) {
        if (c->cfg.unknown_scale)
            solve_st = axxb__pair_solve_scaled(&c->ws, &sel.A1, &sel.B1, &sel.A2, &sel.B2,
                                               c->cfg.min_pair_conditioning, &sol);
        else
            solve_st = axxb__pair_solve(&c->ws, &sel.A1, &sel.B1, &sel.A2, &sel.B2,
                                        c->cfg.min_pair_conditioning, &sol);
        if (solve_st == AXXB_OK) {
            record_calibration(c, &sol);
        } else {
            sel.outcome = AXXB_OUTCOME_DEGENERATE;
            /* before any calibration, the rotation is what the data determine */
            if (solve_st == AXXB_ERR_NO_SCALE && c->est.status != AXXB_OK) {
                axxb__rt_to_tf(&c->est.X, &sol.X);
                c->est.status = AXXB_ERR_NO_SCALE;
                c->est.sample = c->samples;
            }
        }
    }

    if (result != NULL) {
        result->sample = c->samples;
        result->outcome = sel.outcome;
        result->search_restarted = sel.search_restarted;
        result->calibrated = c->est.calibrations > calibrations;
        result->solve_status = solve_st;
        result->rotation_rad = sel.rotation_rad;
        result->translation_m = sel.translation_m;
        result->axis_angle_rad = sel.axis_angle_rad;
        report(c, &result->estimate);
    }
    return AXXB_OK;
}

void axxb_chain_break(axxb_calib *c) {
    AXXB_ASSERT(c != NULL && c->magic == CALIB_MAGIC);
    if (c->cfg.camera_input == AXXB_CAMERA_MOTIONS && c->chain == CHAIN_RUNNING)
        c->chain = CHAIN_BROKEN;
}

axxb_status axxb_estimate_get(const axxb_calib *c, axxb_estimate *est) {
    AXXB_ASSERT(c != NULL && c->magic == CALIB_MAGIC && est != NULL);
    report(c, est);
    return est->status;
}
