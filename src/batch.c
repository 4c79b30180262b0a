/*
 * batch.c -- axxb_refine_batch: the maximum-likelihood X of a whole recording, from an
 * online estimate.
 *
 * Model. Sample i gives the chain E_i = Y^-1 L_i X B_i = I, L_i = T_base_gripper
 * (eye-in-hand; Y = T_base_target) or its inverse (eye-to-hand; Y = T_gripper_target),
 * B_i = T_camera_target. Its residual r_i = (log R_E, t_E) has, to first order, the
 * covariance C_i = a Na Na^T + c Drot + e Dt: Na the residual's Jacobian in the
 * robot's rotation error (variance a a axis), which also reaches the translation
 * through the chain's lever; Drot, Dt the projections on the rotation and translation
 * rows, which the camera's rotation error (c) and every translation error (e: robot's
 * and camera's alike, orthogonal maps of isotropic errors) reach. Gauss-Newton on
 * (X, Y) minimises sum r_i^T C_i^-1 r_i; the variances (a, c, e) are updated with it by
 * Fisher scoring on the same whitened residuals. That is the Gauss-Helmert form of the
 * maximum-likelihood problem (bench/fused_oracle.py, told the variances, is the same
 * fit): the online estimator cannot weigh a sample by its lever, since it keeps sums
 * and not samples, and this is what that leaves on the table. Not much: the online
 * estimate is within a few percent of this fit's error on average (bench/python_batch.py,
 * docs/RESULTS.md), and below 50 samples it is the better of the two (MIN_FIT).
 *
 * Units: every weight is a measured variance, so the fit is in sigmas and has no
 * constant with a unit, except the floors that keep C_i positive definite on exact
 * data, which are relative to the data's own scales.
 *
 * Tangent spaces: X = (exp([phi]x) R, t + dt) as axxb_estimate.cov has it, Y likewise;
 * the rotation rows of r take a perturbation of R_E as a right factor exp(v) -> r + v,
 * which is exact to first order in r (~1e-3 here), so the fixed point is the
 * likelihood's to that order.
 *
 * No heap, no globals; at most BATCH_STEPS passes over the arrays, read only.
 */
#include <math.h>
#include <stddef.h>
#include <string.h>

#include "internal.h"

#ifndef AXXB_NO_BATCH

#define BATCH_STEPS 30
#define NP 12 /* unknowns: phi_X, dt_X, psi_Y, dt_Y */
/* candidates tried for Y's start, and samples each is scored on */
#define START_CANDIDATES 16
#define START_PROBES AXXB_GATE_BUF
/* Samples the fit needs. From fewer, the three variances, measured from the same
 * residuals, are too uncertain for the weighted fit to beat the online estimate:
 * python_batch.py's recordings (seeds 1000-1059), RMS rotation error online / refined,
 * eye-in-hand 0.134 / 0.138 deg at 12 samples, 0.094 / 0.093 at 25, 0.062 / 0.059 at
 * 50, 0.041 / 0.041 at 100; eye-to-hand 0.137 / 0.138, 0.089 / 0.088, 0.063 / 0.062,
 * 0.045 / 0.045 (translation alike: 1.32 / 1.29 and 1.77 / 1.75 mm at 50). At 50 the
 * refinement is no worse in any of the four; at 25 it is a wash, at 12 worse. */
#define MIN_FIT 50
/* The variances' floors, relative to the data's scales: on exact data the residuals
 * are rounding, ~1e-16 of them, and the fit's sigmas must stay well above it. */
#define FLOOR_REL 1e-10
/* median of the chi distribution of 3 degrees of freedom */
#define CHI3_MEDIAN 1.5382

typedef struct {
    double r[6];
    double J[6][NP];
    double Na[6][3]; /* d r / d (robot rotation error) */
} chain_lin;

typedef struct {
    double a, c, e; /* variances: robot rotation, camera rotation, translation */
    /* the least each may be, from the data's scales: on exact data the residuals are
     * rounding, and weights tighter than it would make the fit chase it */
    double floor_rot, floor_trans;
} noise_model;

static void skew_mul(double out[3][3], const double M[3][3], const double v[3]) {
    /* out <- M [v]x */
    int i;
    for (i = 0; i < 3; i++) {
        out[i][0] = M[i][1] * v[2] - M[i][2] * v[1];
        out[i][1] = M[i][2] * v[0] - M[i][0] * v[2];
        out[i][2] = M[i][0] * v[1] - M[i][1] * v[0];
    }
}

/* Sample i's robot side of the chain L (T_base_gripper or its inverse, by mount) and
 * camera pose B; 0 when axxb_tf_check refuses either pose (a push would refuse it). */
static int sample_parts(axxb_rt *L, axxb_rt *B, axxb_mount mount, const axxb_tf *TA,
                        const axxb_tf *TB, size_t i) {
    axxb_rt A;
    if (axxb_tf_check(&TA[i], AXXB_DEFAULT_ORTHONORMAL_TOL) != AXXB_OK ||
        axxb_tf_check(&TB[i], AXXB_DEFAULT_ORTHONORMAL_TOL) != AXXB_OK)
        return 0;
    axxb__rt_from_tf(&A, &TA[i]);
    axxb__rt_from_tf(B, &TB[i]);
    if (mount == AXXB_EYE_IN_HAND)
        *L = A;
    else
        axxb__rt_inv(L, &A);
    return 1;
}

/* C <- L X B, the chain's constant transform as sample (L, B) sees it */
static void chain_of(axxb_rt *C, const axxb_rt *L, const axxb_rt *X, const axxb_rt *B) {
    axxb_rt XB;
    axxb__rt_mul(&XB, X, B);
    axxb__rt_mul(C, L, &XB);
}

/* The chain's residual and Jacobians (see the head of the file). */
static void linearise(axxb_mount mount, const axxb_rt *L, const axxb_rt *B, const axxb_rt *X,
                      const axxb_rt *Y, chain_lin *c) {
    double RXB[3][3], RLXB[3][3], RE[3][3], M1[3][3], S[3][3];
    double RXtB[3], tXB[3], tLXB[3], d[3];
    int i, j;
    axxb__mat3_mul(RXB, X->R, B->R);
    axxb__mat3_vec(RXtB, X->R, B->t);
    for (i = 0; i < 3; i++) tXB[i] = RXtB[i] + X->t[i];
    axxb__mat3_mul(RLXB, L->R, AXXB__C3(RXB));
    axxb__mat3_vec(tLXB, L->R, tXB);
    for (i = 0; i < 3; i++) {
        tLXB[i] += L->t[i];
        d[i] = tLXB[i] - Y->t[i];
    }
    axxb__mat3_mul_tn(RE, Y->R, AXXB__C3(RLXB));
    axxb__rvec_from_rot(c->r, AXXB__C3(RE));
    for (i = 0; i < 3; i++)
        c->r[3 + i] = Y->R[0][i] * d[0] + Y->R[1][i] * d[1] + Y->R[2][i] * d[2];
    axxb__mat3_mul_tn(M1, Y->R, L->R);
    memset(c->J, 0, sizeof c->J);
    skew_mul(S, AXXB__C3(M1), RXtB);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            c->J[i][j] = RXB[j][i];         /* rotation by phi_X */
            c->J[3 + i][j] = -S[i][j];      /* its lever */
            c->J[3 + i][3 + j] = M1[i][j];  /* dt_X */
            c->J[i][6 + j] = -RLXB[j][i];   /* psi_Y */
            c->J[3 + i][9 + j] = -Y->R[j][i]; /* dt_Y */
        }
    {
        double RYt[3][3];
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) RYt[i][j] = Y->R[j][i];
        skew_mul(S, AXXB__C3(RYt), d);
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) c->J[3 + i][6 + j] = S[i][j];
        if (mount == AXXB_EYE_IN_HAND) {
            skew_mul(S, AXXB__C3(M1), tXB);
            for (i = 0; i < 3; i++)
                for (j = 0; j < 3; j++) {
                    c->Na[i][j] = RXB[j][i];
                    c->Na[3 + i][j] = -S[i][j];
                }
        } else {
            /* the robot's rotation error turns L = A^-1 as a whole, translation too:
             * its lever is L X B's translation, the target's offset on the flange */
            skew_mul(S, AXXB__C3(RYt), tLXB);
            for (i = 0; i < 3; i++)
                for (j = 0; j < 3; j++) {
                    c->Na[i][j] = -RLXB[j][i];
                    c->Na[3 + i][j] = S[i][j];
                }
        }
    }
}

/* Ccho <- the Cholesky factor of sample c's covariance under model m; -1 when it is
 * not positive definite. */
static int covariance_factor(double Ccho[6][6], const chain_lin *c, const noise_model *m) {
    int i, j, k;
    for (i = 0; i < 6; i++)
        for (j = 0; j < 6; j++) {
            double s = 0.0;
            for (k = 0; k < 3; k++) s += c->Na[i][k] * c->Na[j][k];
            Ccho[i][j] = m->a * s;
        }
    for (i = 0; i < 3; i++) {
        Ccho[i][i] += m->c;
        Ccho[3 + i][3 + i] += m->e;
    }
    return axxb__cholesky(&Ccho[0][0], 6, 6);
}

/* w <- L^-1 of column k of the 6 x ncol matrix M */
static void whiten_column(double w[6], const double *M, int ncol, int k, double Ccho[6][6]) {
    int i;
    for (i = 0; i < 6; i++) w[i] = M[i * ncol + k];
    axxb__cholesky_forward(&Ccho[0][0], 6, 6, w);
}

typedef struct {
    double H[NP][NP], g[NP]; /* whitened normal equations */
    double F[3][3], u[3];    /* Fisher scoring of the variances */
    uint64_t used, rejected, invalid, repeated;
    uint64_t used_index_sum; /* with used, tells a changed set of samples in the fit */
} pass_sums;

/* p += sample c's whitened normal equations (w: its whitened residual) */
static void add_normal_equations(pass_sums *p, const chain_lin *c, double Ccho[6][6],
                                 const double w[6]) {
    double Jw[NP][6];
    int i, k, l;
    for (k = 0; k < NP; k++) whiten_column(Jw[k], &c->J[0][0], NP, k, Ccho);
    for (k = 0; k < NP; k++) {
        for (l = 0; l <= k; l++) {
            double h = 0.0;
            for (i = 0; i < 6; i++) h += Jw[k][i] * Jw[l][i];
            p->H[k][l] += h;
        }
        for (i = 0; i < 6; i++) p->g[k] += Jw[k][i] * w[i];
    }
}

/* p += sample c's terms of the variances' Fisher scoring: with Z_k = C^-1/2 V_k C^-T/2
 * for the three covariance shapes V_k (Na Na^T, rotation rows, translation rows),
 * F_kl = tr(Z_k Z_l) and u_k = w^T Z_k w */
static void add_noise_moments(pass_sums *p, const chain_lin *c, double Ccho[6][6],
                              const double w[6]) {
    double Mk[3][3][6], rows[6][3];
    int i, j, k, l, q;
    for (k = 0; k < 3; k++) whiten_column(Mk[0][k], &c->Na[0][0], 3, k, Ccho);
    for (q = 0; q < 2; q++) {
        memset(rows, 0, sizeof rows);
        for (i = 0; i < 3; i++) rows[3 * q + i][i] = 1.0;
        for (k = 0; k < 3; k++) whiten_column(Mk[1 + q][k], &rows[0][0], 3, k, Ccho);
    }
    for (k = 0; k < 3; k++) {
        for (l = 0; l <= k; l++) {
            double f = 0.0; /* tr(Z_k Z_l) = |Mk^T Ml|_F^2 */
            for (i = 0; i < 3; i++)
                for (j = 0; j < 3; j++) {
                    double x = 0.0;
                    for (q = 0; q < 6; q++) x += Mk[k][i][q] * Mk[l][j][q];
                    f += x * x;
                }
            p->F[k][l] += f;
        }
        for (i = 0; i < 3; i++) {
            double x = 0.0;
            for (j = 0; j < 6; j++) x += Mk[k][i][j] * w[j];
            p->u[k] += x * x;
        }
    }
}

/* One pass over the recording at (X, Y, m), samples beyond chi2 left out. */
static void batch_pass(axxb_mount mount, const axxb_tf *TA, const axxb_tf *TB, size_t n,
                       const axxb_rt *X, const axxb_rt *Y, const noise_model *m, double chi2,
                       pass_sums *p) {
    size_t s, last = 0;
    int k, l, has_last = 0;
    memset(p, 0, sizeof *p);
    for (s = 0; s < n; s++) {
        axxb_rt B, L;
        chain_lin c;
        double Ccho[6][6], w[6], m2 = 0.0;
        int i;
        if (!sample_parts(&L, &B, mount, TA, TB, s)) {
            p->invalid++;
            continue;
        }
        /* the previous valid sample again, bit for bit: a logger holding its value,
         * no new measurement (AXXB_OUTCOME_REPEAT); k copies would weigh it k times */
        if (has_last && memcmp(&TA[s], &TA[last], sizeof TA[s]) == 0 &&
            memcmp(&TB[s], &TB[last], sizeof TB[s]) == 0) {
            p->repeated++;
            continue;
        }
        has_last = 1;
        last = s;
        linearise(mount, &L, &B, X, Y, &c);
        if (covariance_factor(Ccho, &c, m) != 0) {
            p->rejected++;
            continue;
        }
        for (i = 0; i < 6; i++) w[i] = c.r[i];
        axxb__cholesky_forward(&Ccho[0][0], 6, 6, w);
        for (i = 0; i < 6; i++) m2 += w[i] * w[i];
        if (!(m2 <= chi2)) {
            p->rejected++;
            continue;
        }
        p->used++;
        p->used_index_sum += (uint64_t)s;
        add_normal_equations(p, &c, Ccho, w);
        add_noise_moments(p, &c, Ccho, w);
    }
    for (k = 0; k < NP; k++)
        for (l = k + 1; l < NP; l++) p->H[k][l] = p->H[l][k];
    for (k = 0; k < 3; k++)
        for (l = k + 1; l < 3; l++) p->F[k][l] = p->F[l][k];
}

/* The start: Y from the candidate sample whose chain the probes agree with best (the
 * product of the median rotation and translation residuals, which no unit changes the
 * order of), and the variances from those medians. 0 when no candidate is valid. */
static int batch_start(axxb_mount mount, const axxb_tf *TA, const axxb_tf *TB, size_t n,
                       const axxb_rt *X, axxb_rt *Y, noise_model *m) {
    axxb_median_buf rot, trans;
    double best = HUGE_VAL, best_rot = 0.0, best_trans = 0.0, scale = 0.0;
    size_t k, j;
    size_t nc = n < START_CANDIDATES ? n : START_CANDIDATES;
    size_t np = n < START_PROBES ? n : START_PROBES;
    int found = 0;
    /* The translations' scale: the median camera translation of the probes (one absurd
     * pose must not set it), taken over their largest so that the medians, floats,
     * hold unit-free values. */
    for (j = 0; j < np; j++) {
        axxb_rt Bj, Lj;
        if (sample_parts(&Lj, &Bj, mount, TA, TB, j * n / np))
            scale = fmax(scale, axxb__norm3(Bj.t));
    }
    if (!(scale > 0.0)) scale = 1.0;
    axxb__median_clear(&trans);
    for (j = 0; j < np; j++) {
        axxb_rt Bj, Lj;
        if (sample_parts(&Lj, &Bj, mount, TA, TB, j * n / np))
            axxb__median_push(&trans, axxb__norm3(Bj.t) / scale);
    }
    if (trans.n > 0 && axxb__median_of(&trans) > 0.0) scale *= axxb__median_of(&trans);
    for (k = 0; k < nc; k++) {
        axxb_rt B, L, Yk, Yinv;
        if (!sample_parts(&L, &B, mount, TA, TB, k * n / nc)) continue;
        chain_of(&Yk, &L, X, &B);
        axxb__rt_inv(&Yinv, &Yk);
        axxb__median_clear(&rot);
        axxb__median_clear(&trans);
        for (j = 0; j < np; j++) {
            axxb_rt Bj, Lj, E, T;
            if (!sample_parts(&Lj, &Bj, mount, TA, TB, j * n / np)) continue;
            chain_of(&E, &Lj, X, &Bj);
            axxb__rt_mul(&T, &Yinv, &E);
            axxb__median_push(&rot, axxb__rot_angle(AXXB__C3(T.R)));
            axxb__median_push(&trans, axxb__norm3(T.t) / scale);
        }
        if (rot.n == 0) continue;
        {
            double mr = axxb__median_of(&rot), mt = axxb__median_of(&trans) * scale;
            if (!found || mr * mt < best) {
                best = mr * mt;
                best_rot = mr;
                best_trans = mt;
                *Y = Yk;
                found = 1;
            }
        }
    }
    if (!found) return 0;
    m->floor_rot = FLOOR_REL * FLOOR_REL;
    m->floor_trans = FLOOR_REL * FLOOR_REL * scale * scale;
    /* A probe's residual against the candidate's chain carries both samples' noise: a
     * sample's variance a component is half of the residual's. The first pass measures
     * against that one chain, though, whose noise every residual shares: its weights
     * are for the residual's, twice a sample's. */
    {
        double vr = 0.5 * (best_rot / CHI3_MEDIAN) * (best_rot / CHI3_MEDIAN);
        double vt = 0.5 * (best_trans / CHI3_MEDIAN) * (best_trans / CHI3_MEDIAN);
        m->a = fmax(vr, m->floor_rot);
        m->c = fmax(vr, m->floor_rot);
        m->e = fmax(2.0 * vt, m->floor_trans);
    }
    return 1;
}

/* *out <- m with the Fisher scoring update of the variances (theta = F^-1 u), with the
 * degrees of freedom the 12 unknowns take, none below its floor: a variance the data put
 * below it is held there and the others solved again without it (F's rows for it
 * moved to the right-hand side), since a clamp alone would leave them fitted to its
 * negative value. Greedy: a variance once held is not released, which can miss the
 * box-constrained optimum when two fall below their floors at once (exact or nearly
 * exact data only: on noisy data at most one is ever held). Unchanged when they are
 * not separable (F singular). */
static void update_noise(noise_model *out, const noise_model *m, const pass_sums *p) {
    const double floors[3] = {m->floor_rot, m->floor_rot, m->floor_trans};
    double th[3], dof = 6.0 * (double)p->used;
    int held[3] = {0, 0, 0}, round, i, j;
    *out = *m;
    for (round = 0; round < 3; round++) {
        double F[3][3], u[3];
        int free_[3], nf = 0, worst = -1;
        for (i = 0; i < 3; i++)
            if (!held[i]) free_[nf++] = i;
        for (i = 0; i < nf; i++) {
            u[i] = p->u[free_[i]] * dof / (dof - NP);
            for (j = 0; j < 3; j++)
                if (held[j]) u[i] -= p->F[free_[i]][j] * floors[j];
            for (j = 0; j < nf; j++) F[i][j] = p->F[free_[i]][free_[j]];
        }
        if (axxb__cholesky(&F[0][0], 3, nf) != 0 || (axxb__cholesky_solve(&F[0][0], 3, nf, u),
                                                      !axxb__all_finite(u, nf))) {
            return; /* *out is m */
        }
        for (i = 0; i < 3; i++) th[i] = floors[i];
        for (i = 0; i < nf; i++) {
            th[free_[i]] = u[i];
            if (!(u[i] >= floors[free_[i]]) &&
                (worst < 0 || u[i] / floors[free_[i]] < th[worst] / floors[worst]))
                worst = free_[i];
        }
        if (worst < 0) break;
        held[worst] = 1;
        th[worst] = floors[worst];
        if (round == 2) break; /* all three held */
    }
    /* A variance falls by at most 100x an update: while X is still off, a step that
     * fits the residuals well can put a variance near 0 before the next pass has
     * measured it at the new X, and the gate would then leave out every sample. */
    th[0] = fmax(th[0], 0.01 * m->a);
    th[1] = fmax(th[1], 0.01 * m->c);
    th[2] = fmax(th[2], 0.01 * m->e);
    for (i = 0; i < 3; i++) th[i] = fmax(th[i], floors[i]);
    out->a = th[0];
    out->c = th[1];
    out->e = th[2];
}

/* whether the variances moved by under 1% (what that does to X is far below its sigma) */
static int noise_settled(const noise_model *a, const noise_model *b) {
    return fabs(a->a - b->a) <= 0.01 * b->a && fabs(a->c - b->c) <= 0.01 * b->c &&
           fabs(a->e - b->e) <= 0.01 * b->e;
}

/* T <- (exp([v]x) R, t + dt) */
static void retract(axxb_rt *T, const double v[6]) {
    double D[3][3], R[3][3];
    int i;
    axxb__rot_from_rvec(D, v);
    axxb__mat3_mul(R, AXXB__C3(D), AXXB__C3(T->R));
    memcpy(T->R, R, sizeof R);
    axxb__so3_polish(T->R);
    for (i = 0; i < 3; i++) T->t[i] += v[3 + i];
}

/* The fit's steps from the start; AXXB_OK with X, Y, m at the fit and p, L (the
 * Cholesky factor of its information) from its last pass. */
static axxb_status batch_fit(axxb_mount mount, const axxb_tf *TA, const axxb_tf *TB, size_t n,
                             axxb_rt *X, axxb_rt *Y, noise_model *m, pass_sums *p,
                             double L[NP][NP], int *steps) {
    uint64_t last_used = 0, last_sum = 0;
    int it, i, moving = 1;
    for (it = 0; it < BATCH_STEPS; it++) {
        double step[NP], mahal = 0.0;
        noise_model next;
        /* While X moves by more than a sigma a step, the residuals measure X's error as
         * much as the noise, and so do the variances measured from them: the gate is 5x
         * wider (radius) until then, which still leaves out the gross outliers the
         * online gate knows (a random pose is thousands of sigmas off) */
        batch_pass(mount, TA, TB, n, X, Y, m, moving ? 25.0 * AXXB_BATCH_CHI2 : AXXB_BATCH_CHI2,
                   p);
        if (p->used < MIN_FIT) return AXXB_ERR_TOO_FEW_MOTIONS;
        memcpy(L, p->H, sizeof p->H);
        if (axxb__cholesky(&L[0][0], NP, NP) != 0) return AXXB_ERR_SOLVER;
        for (i = 0; i < NP; i++) step[i] = -p->g[i];
        axxb__cholesky_solve(&L[0][0], NP, NP, step);
        if (!axxb__all_finite(step, NP)) return AXXB_ERR_SOLVER;
        for (i = 0; i < NP; i++) mahal -= step[i] * p->g[i];
        update_noise(&next, m, p);
        /* converged: the step is a thousandth of a sigma, on the same samples, with the
         * noise that weighed them what they measure (so X, this pass's covariance and
         * the noise reported agree) */
        if (mahal < 1e-6 && p->used == last_used && p->used_index_sum == last_sum &&
            noise_settled(&next, m))
            return AXXB_OK;
        if (mahal < 1.0) moving = 0;
        last_used = p->used;
        last_sum = p->used_index_sum;
        retract(X, step);
        retract(Y, step + 6);
        *m = next;
        (*steps)++;
    }
    /* Gauss-Newton from a gated start converges in 3-22 steps (axxb-sim, real files); a
     * fit still moving after 30 (samples swapping in and out of the fit, or data no
     * chain model fits) has no X to report */
    return AXXB_ERR_SOLVER;
}

axxb_status axxb_refine_batch(axxb_estimate *est, axxb_mount mount,
                              const axxb_tf *T_base_gripper, const axxb_tf *T_camera_target,
                              size_t n, axxb_batch_info *info) {
    axxb_rt X, Y;
    noise_model m;
    pass_sums p;
    double L[NP][NP];
    axxb_status st;
    int steps = 0, i, j;
    /* zeroed first: a caller reads its counts after any failure (axxb.h) */
    if (info != NULL) memset(info, 0, sizeof *info);
    if (est == NULL || T_base_gripper == NULL || T_camera_target == NULL ||
        (mount != AXXB_EYE_IN_HAND && mount != AXXB_EYE_TO_HAND) || est->status != AXXB_OK ||
        axxb_tf_check(&est->X, AXXB_DEFAULT_ORTHONORMAL_TOL) != AXXB_OK)
        return AXXB_ERR_BAD_CONFIG;
    axxb__rt_from_tf(&X, &est->X);
    if (!batch_start(mount, T_base_gripper, T_camera_target, n, &X, &Y, &m))
        return AXXB_ERR_TOO_FEW_MOTIONS;
    st = batch_fit(mount, T_base_gripper, T_camera_target, n, &X, &Y, &m, &p, L, &steps);
    if (info != NULL) {
        info->samples_used = p.used;
        info->samples_rejected = p.rejected;
        info->samples_invalid = p.invalid;
        info->samples_repeated = p.repeated;
        info->iterations = steps;
    }
    if (st != AXXB_OK) return st;
    /* the covariance of X: the information's inverse with Y marginalised */
    {
        double cov[6][6];
        for (j = 0; j < 6; j++) {
            double e[NP] = {0};
            e[j] = 1.0;
            axxb__cholesky_solve(&L[0][0], NP, NP, e);
            for (i = 0; i < 6; i++) cov[i][j] = e[i];
        }
        if (!axxb__all_finite(&cov[0][0], 36)) return AXXB_ERR_SOLVER;
        memcpy(est->cov, cov, sizeof cov);
        axxb__rt_to_tf(&est->X, &X);
        est->sigma_rot_rad = sqrt(cov[0][0] + cov[1][1] + cov[2][2]);
        est->sigma_trans_m = sqrt(cov[3][3] + cov[4][4] + cov[5][5]);
    }
    if (info != NULL) {
        info->robot_rot_rad = sqrt(m.a);
        info->camera_rot_rad = sqrt(m.c);
        info->trans_m = sqrt(m.e);
    }
    return AXXB_OK;
}

#endif /* AXXB_NO_BATCH */
