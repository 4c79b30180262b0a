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

#define BATCH_STEPS 20
#define NP 12 /* unknowns: phi_X, dt_X, psi_Y, dt_Y */
/* candidates tried for Y's start, and samples each is scored on */
#define START_CANDIDATES 16
#define START_PROBES AXXB_GATE_BUF
/* Samples the fit needs. Below about 50 the three variances, measured from the same
 * residuals, are noisy enough that the weighted fit is worse than the online
 * estimate: python_batch.py's recordings, 60 seeds, median rotation error online /
 * refined, eye-in-hand 0.119 / 0.129 deg at 12 samples, 0.080 / 0.079 at 25, 0.056 /
 * 0.054 at 50 (the fit told the true variances: 0.120, 0.080, 0.055); eye-to-hand
 * 0.114 / 0.135, 0.076 / 0.079, 0.057 / 0.059 (told them: 0.116, 0.076, 0.059). From 50
 * on it is the fit told them. */
#define MIN_FIT 50
/* median of the chi distribution of 3 degrees of freedom */
#define CHI3_MEDIAN 1.5382

typedef struct {
    double r[6];
    double J[6][NP];
    double Na[6][3]; /* d r / d (robot rotation error) */
} chain_lin;

typedef struct {
    double a, c, e; /* variances: robot rotation, camera rotation, translation */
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
             * its lever is the target's position in the base */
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
    double lever2;           /* sum over the fit of tr(Na Na^T) on translation rows */
    uint64_t used, rejected, invalid;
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
    for (i = 3; i < 6; i++)
        for (k = 0; k < 3; k++) p->lever2 += c->Na[i][k] * c->Na[i][k];
}

/* One pass over the recording at (X, Y, m). */
static void batch_pass(axxb_mount mount, const axxb_tf *TA, const axxb_tf *TB, size_t n,
                       const axxb_rt *X, const axxb_rt *Y, const noise_model *m,
                       pass_sums *p) {
    size_t s;
    int k, l;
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
        linearise(mount, &L, &B, X, Y, &c);
        if (covariance_factor(Ccho, &c, m) != 0) {
            p->rejected++;
            continue;
        }
        for (i = 0; i < 6; i++) w[i] = c.r[i];
        axxb__cholesky_forward(&Ccho[0][0], 6, 6, w);
        for (i = 0; i < 6; i++) m2 += w[i] * w[i];
        if (!(m2 <= AXXB_BATCH_CHI2)) {
            p->rejected++;
            continue;
        }
        p->used++;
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
    static const double tiny = 1e-15; /* relative floor: exact data still factor */
    axxb_median_buf rot, trans, tsize;
    double best = HUGE_VAL, best_rot = 0.0, best_trans = 0.0, scale;
    size_t k, j;
    size_t nc = n < START_CANDIDATES ? n : START_CANDIDATES;
    size_t np = n < START_PROBES ? n : START_PROBES;
    int found = 0;
    axxb__median_clear(&tsize);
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
            axxb__median_push(&trans, axxb__norm3(T.t));
            if (k == 0) axxb__median_push(&tsize, axxb__norm3(Bj.t));
        }
        if (rot.n == 0) continue;
        {
            double mr = axxb__median_of(&rot), mt = axxb__median_of(&trans);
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
    scale = tsize.n > 0 ? axxb__median_of(&tsize) : 0.0;
    if (!(scale > 0.0)) scale = best_trans > 0.0 ? best_trans : 1.0;
    /* a chain residual carries the candidate's noise and the probe's: half of it a sample */
    {
        double vr = 0.5 * (best_rot / CHI3_MEDIAN) * (best_rot / CHI3_MEDIAN);
        double vt = 0.5 * (best_trans / CHI3_MEDIAN) * (best_trans / CHI3_MEDIAN);
        if (!(vr > tiny * tiny)) vr = tiny * tiny;
        if (!(vt > tiny * tiny * scale * scale)) vt = tiny * tiny * scale * scale;
        m->a = 0.5 * vr;
        m->c = 0.5 * vr;
        m->e = 0.5 * vt;
    }
    return 1;
}

/* m <- the Fisher scoring update of the variances, with the degrees of freedom the 12
 * unknowns take; each kept above a floor relative to the others, so that C_i stays
 * positive definite (a variance the data put at or below 0 is one they cannot tell
 * from 0). Unchanged when the three are not separable (F singular). */
static void update_noise(noise_model *m, const pass_sums *p) {
    double F[3][3], th[3], dof, rot, lever;
    int i, j;
    for (i = 0; i < 3; i++) {
        for (j = 0; j < 3; j++) F[i][j] = p->F[i][j];
        th[i] = p->u[i];
    }
    if (axxb__cholesky(&F[0][0], 3, 3) != 0) return;
    axxb__cholesky_solve(&F[0][0], 3, 3, th);
    dof = 6.0 * (double)p->used;
    for (i = 0; i < 3; i++) th[i] *= dof / (dof - NP);
    rot = (th[0] > 0.0 ? th[0] : 0.0) + (th[1] > 0.0 ? th[1] : 0.0);
    if (!(rot > 0.0)) rot = m->a + m->c;
    lever = p->lever2 / (3.0 * (double)p->used);
    for (i = 0; i < 2; i++)
        if (!(th[i] > 1e-6 * rot)) th[i] = 1e-6 * rot;
    if (!(th[2] > 1e-6 * rot * lever)) th[2] = 1e-6 * rot * lever;
    if (!axxb__all_finite(th, 3)) return;
    m->a = th[0];
    m->c = th[1];
    m->e = th[2];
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
    uint64_t last_used = 0;
    int it, i;
    for (it = 0; it < BATCH_STEPS; it++) {
        double step[NP], mahal = 0.0;
        batch_pass(mount, TA, TB, n, X, Y, m, p);
        if (p->used < MIN_FIT) return AXXB_ERR_TOO_FEW_MOTIONS;
        memcpy(L, p->H, sizeof p->H);
        if (axxb__cholesky(&L[0][0], NP, NP) != 0) return AXXB_ERR_SOLVER;
        for (i = 0; i < NP; i++) step[i] = -p->g[i];
        axxb__cholesky_solve(&L[0][0], NP, NP, step);
        if (!axxb__all_finite(step, NP)) return AXXB_ERR_SOLVER;
        for (i = 0; i < NP; i++) mahal -= step[i] * p->g[i];
        /* converged: the step is a millionth of a sigma, on the same samples */
        if (mahal < 1e-12 && p->used == last_used) break;
        last_used = p->used;
        retract(X, step);
        retract(Y, step + 6);
        update_noise(m, p);
        (*steps)++;
    }
    return AXXB_OK;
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
    if (est == NULL || T_base_gripper == NULL || T_camera_target == NULL ||
        (mount != AXXB_EYE_IN_HAND && mount != AXXB_EYE_TO_HAND) || est->status != AXXB_OK)
        return AXXB_ERR_BAD_CONFIG;
    if (info != NULL) memset(info, 0, sizeof *info);
    axxb__rt_from_tf(&X, &est->X);
    if (!batch_start(mount, T_base_gripper, T_camera_target, n, &X, &Y, &m))
        return AXXB_ERR_TOO_FEW_MOTIONS;
    st = batch_fit(mount, T_base_gripper, T_camera_target, n, &X, &Y, &m, &p, L, &steps);
    if (info != NULL) {
        info->samples_used = p.used;
        info->samples_rejected = p.rejected;
        info->samples_invalid = p.invalid;
        info->iterations = steps;
    }
    if (st != AXXB_OK) return st;
    /* the covariance of X: the information's inverse with Y marginalised */
    {
        axxb_estimate out = *est;
        for (j = 0; j < 6; j++) {
            double e[NP] = {0};
            e[j] = 1.0;
            axxb__cholesky_solve(&L[0][0], NP, NP, e);
            for (i = 0; i < 6; i++) out.cov[i][j] = e[i];
        }
        if (!axxb__all_finite(&out.cov[0][0], 36)) return AXXB_ERR_SOLVER;
        axxb__rt_to_tf(&out.X, &X);
        out.sigma_rot_rad = sqrt(out.cov[0][0] + out.cov[1][1] + out.cov[2][2]);
        out.sigma_trans_m = sqrt(out.cov[3][3] + out.cov[4][4] + out.cov[5][5]);
        *est = out;
    }
    if (info != NULL) {
        info->robot_rot_rad = sqrt(m.a);
        info->camera_rot_rad = sqrt(m.c);
        info->trans_m = sqrt(m.e);
    }
    return AXXB_OK;
}

#endif /* AXXB_NO_BATCH */
