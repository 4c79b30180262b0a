/*
 * fuse.c -- the fused estimator's per-sample statistics and their solve.
 *
 * A port of docs/design/fused-study/persample.py (ps_add, ps_rot, ps_trans, ps_joint,
 * ps_rss) and of the study's covariance and degeneracy tests (README, Findings 1, 4,
 * 5 and 6). Every sample enters 150 fixed sums once; the all-pairs chordal rotation
 * cost sum_{i<j} |Ra_ij Rx - Rx Rb_ij|^2 = n sum_i |Z_i - Zbar|^2 and the camera-frame
 * translation residuals of A X = Y B (Y eliminated) are evaluated from the sums alone,
 * so the cost per sample does not grow with the stream.
 *
 * Units (Finding 5): nothing below compares a length with a constant. Degeneracy is
 * judged on the unit-free Gr = I - Rbar^T Rbar against the rotation residual; the
 * joint system mixes radians and metres, so it is equilibrated by exact powers of two
 * before it is solved or its conditioning read; iteration counts are fixed.
 *
 * Linear algebra: the 3 x 3 Newton, 6 x 6 translation and 9 x 9 joint steps go
 * through the back end (axxb__lsq_solve); eigenvalues through axxb__psd_eigenvalues.
 * Two 9 x 9 tasks need many right-hand sides of one SPD matrix -- the covariance (the
 * inverse) and the inverse iteration that turns the back end's top eigenvalue of
 * K^T K into its eigenvector (the back end returns no vectors) -- and the back end
 * destroys its matrix on every solve, so a small Cholesky factorisation (cholesky.c)
 * serves both with one factorisation each.
 *
 * No heap, no globals; every loop has a fixed trip count.
 */
#include <float.h>
#include <math.h>
#include <stddef.h>
#include <string.h>

#include "internal.h"

/* Study, ps_rot: 3-5 Newton steps; from the singular-vector start 5 reach rounding. */
#define ROT_NEWTON_STEPS 5
/* Study, ps_joint: 3 joint Gauss-Newton iterations. */
#define JOINT_STEPS 3
/* Parallel axes (axis_turn): the turn about the axis is weakly tied to the rest, and
 * Gauss-Newton from a quarter turn away needs more steps. */
#define AXIS_STEPS 8
/* Study, Finding 6: a rotation spread below KAPPA s2r is noise, and below
 * SPREAD_FLOOR rounding (it decides on noise-free data, where s2r is ~0). */
#define KAPPA 100.0
#define SPREAD_FLOOR 1e-10
/* Inverse iteration shifts the top eigenvalue of K^T K / n^2 (~1) up by this much:
 * enough above its ~1e-16 error that the shifted matrix stays positive definite,
 * small enough that one solve already damps every other direction by ~1e-8 / gap. */
#define SHIFT_REL 1e-8
/* The rotation residual's RMS a component beyond which no X explains the data (axxb.h:
 * 4 deg a component, 7 deg of angle; the rotations of a wrong mount's data still spread,
 * so the spread test alone called them no_motion). */
#define INCONSISTENT_RMS AXXB_INCONSISTENT_ROT_RAD
/* The same for translations, against the camera translations themselves, as no length
 * may be a constant here (Finding 5): a residual (RMS a component) over a quarter of
 * their spread and 5% of their RMS, the two in quadrature (translations_contradict). */
#define INCONSISTENT_SHARE 0.25
#define INCONSISTENT_DISTANCE 0.05
/* An equilibrated joint system with a smaller reciprocal condition number is
 * singular to rounding: its step would be noise. */
#define STEP_RCOND_MIN 1e-12

#define AT(a, ld, r, c) ((a)[(size_t)(c) * (size_t)(ld) + (size_t)(r)])
/* Each stage of the solve has its own few hundred bytes of matrices; inlined into
 * one frame (GCC inlines functions called once) they would pass the 2 KiB a frame of
 * embedded/budget.sh. Kept apart, the deepest chain stays within it too. */
#if defined(__GNUC__)
#define STAGE __attribute__((noinline)) static
#else
#define STAGE static
#endif

/* The joint system's largest size: (phi, tx, ty') and, with an unknown scale, rho. */
#define JN 10

/* ---- small helpers ---------------------------------------------------------------- */

static void skew(double S[3][3], const double v[3]) {
    S[0][0] = 0.0, S[0][1] = -v[2], S[0][2] = v[1];
    S[1][0] = v[2], S[1][1] = 0.0, S[1][2] = -v[0];
    S[2][0] = -v[1], S[2][1] = v[0], S[2][2] = 0.0;
}

/* out <- sum_i u_i x v_i, given P = sum_i u_i v_i^T. */
static void cross_of_outer(double out[3], const double P[3][3]) {
    out[0] = P[1][2] - P[2][1];
    out[1] = P[2][0] - P[0][2];
    out[2] = P[0][1] - P[1][0];
}

/* <A, B>_F */
static double frob(const double A[3][3], const double B[3][3]) {
    double s = 0.0;
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) s += A[i][j] * B[i][j];
    return s;
}

/* Two unit vectors that complete the unit a to an orthonormal basis. */
static void complete_basis(double u[3], double v[3], const double a[3]) {
    double e[3] = {0.0, 0.0, 0.0}, n;
    int i, k = 0;
    for (i = 1; i < 3; i++)
        if (fabs(a[i]) < fabs(a[k])) k = i;
    e[k] = 1.0;
    axxb__cross3(u, a, e);
    n = axxb__norm3(u);
    for (i = 0; i < 3; i++) u[i] /= n;
    axxb__cross3(v, a, u);
}

/* The 3 x 3 or 6 x 6 system in row-major M (leading dimension ld), right-hand side b,
 * through the back end. */
static axxb_status solve_small(axxb_lsq_ws *ws, const double *M, int ld, const double *b, int n,
                               double x[], double *rcond) {
    int r, c;
    for (r = 0; r < n; r++) {
        for (c = 0; c < n; c++) AT(ws->a, n, r, c) = M[r * ld + c];
        ws->b[r] = b[r];
    }
    return axxb__lsq_solve(ws, n, n, x, rcond);
}

/* d[i] <- a power of two near 1 / sqrt(A[i][i]), so that d_i d_j A_ij has a unit-size
 * diagonal: exact scaling that takes the units out of the joint system. -1 when a
 * diagonal entry is not positive and finite. */
static int equilibrate(const double *A, int ld, int n, double d[]) {
    int i, e;
    for (i = 0; i < n; i++) {
        double a = AXXB__EL(A, ld, i, i);
        if (!(a > 0.0 && a <= DBL_MAX)) return -1;
        (void)frexp(a, &e);
        d[i] = ldexp(1.0, -(e / 2));
    }
    return 0;
}

/* ---- statistics --------------------------------------------------------------------- */

void axxb__fuse_clear(axxb__fuse_stats *f) {
    AXXB_ASSERT(f != NULL);
    memset(f, 0, sizeof *f);
}

/* w = 1 adds the sample, w = -1 takes it out again. */
static void accumulate(axxb__fuse_stats *f, const axxb_rt *Q, const axxb_rt *T_camera_target,
                       double w) {
    const double(*Rq)[3] = AXXB__C3(Q->R);
    const double(*Rct)[3] = AXXB__C3(T_camera_target->R);
    const double *tct = T_camera_target->t;
    double tq[3], rtq[3];
    int a, b, c, d;
    AXXB_ASSERT(f != NULL && Q != NULL && T_camera_target != NULL);
    if (f->n == 0.0)
        for (a = 0; a < 3; a++) f->tq0[a] = Q->t[a];
    for (a = 0; a < 3; a++) tq[a] = Q->t[a] - f->tq0[a];
    for (a = 0; a < 3; a++) rtq[a] = Rq[0][a] * tq[0] + Rq[1][a] * tq[1] + Rq[2][a] * tq[2];

    f->n += w;
    /* (Rq (x) Rp)[3a+b][3c+d] = Rq[a][c] Rp[b][d] with Rp = Rct^T */
    for (a = 0; a < 3; a++)
        for (b = 0; b < 3; b++)
            for (c = 0; c < 3; c++)
                for (d = 0; d < 3; d++) f->K[3 * a + b][3 * c + d] += w * (Rq[a][c] * Rct[d][b]);
    for (a = 0; a < 3; a++) {
        for (b = 0; b < 3; b++) {
            f->SRq[a][b] += w * Rq[a][b];
            f->Xct[a][b] += w * (rtq[a] * tct[b]);
            f->Tcc[a][b] += w * (tct[a] * tct[b]);
            for (c = 0; c < 3; c++) f->G[a][b][c] += w * (Rq[a][b] * tct[c]);
        }
        f->Stc[a] += w * tct[a];
        f->Srtq[a] += w * rtq[a];
        f->Stq[a] += w * tq[a];
    }
    f->Ttc += w * axxb__dot3(tct, tct);
    f->Ttq += w * axxb__dot3(tq, tq);
}

void axxb__fuse_add(axxb__fuse_stats *f, const axxb_rt *Q, const axxb_rt *T_camera_target) {
    accumulate(f, Q, T_camera_target, 1.0);
}

void axxb__fuse_remove(axxb__fuse_stats *f, const axxb_rt *Q, const axxb_rt *T_camera_target) {
    AXXB_ASSERT(f != NULL && f->n >= 1.0);
    accumulate(f, Q, T_camera_target, -1.0);
}

/* ---- rotation terms ------------------------------------------------------------------ */

/* s[9] <- K vec(R) = sum vec(Z_i) */
static void k_apply(double s[9], const axxb__fuse_stats *f, const double R[3][3]) {
    int r, c;
    for (r = 0; r < 9; r++) {
        double v = 0.0;
        for (c = 0; c < 9; c++) v += f->K[r][c] * R[c / 3][c % 3];
        s[r] = v;
    }
}

/* cost = 3n - |S|^2 / n, S = K vec(R): sum |Z_i|^2 = 3n for rotations. */
static double cost_from(const axxb__fuse_stats *f, const double s[9]) {
    double q = 0.0;
    int r;
    for (r = 0; r < 9; r++) q += s[r] * s[r];
    return 3.0 * f->n - q / f->n;
}

double axxb__fuse_rotation_cost(const axxb__fuse_stats *f, const double Rx[3][3]) {
    double s[9];
    AXXB_ASSERT(f != NULL && Rx != NULL && f->n > 0.0);
    k_apply(s, f, Rx);
    return cost_from(f, s);
}

/*
 * The chordal cost's Gauss-Newton model at R (ps_rot): with S = K vec(R) and
 * D = [K vec([e_k]x R)] (9 x 3), R(phi) = exp([phi]x) R has
 *   cost(phi) ~ cost - 2 g^T phi + phi^T H phi,   g = D^T S / n,  H = 2n I - D^T D / n
 * (study: Lr = n (2I - Dbar^T Dbar), Dbar = D / n). g is the exact gradient; H drops
 * terms of the size of the residual.
 */
static void rot_model(const axxb__fuse_stats *f, const double R[3][3], double s[9],
                      double H[3][3], double g[3]) {
    double D[9][3], e[3], E[3][3], ER[3][3], col[9];
    int k, l, r;
    k_apply(s, f, R);
    for (k = 0; k < 3; k++) {
        e[0] = e[1] = e[2] = 0.0;
        e[k] = 1.0;
        skew(E, e);
        axxb__mat3_mul(ER, AXXB__C3(E), R);
        k_apply(col, f, AXXB__C3(ER));
        for (r = 0; r < 9; r++) D[r][k] = col[r];
    }
    for (k = 0; k < 3; k++) {
        double gk = 0.0;
        for (r = 0; r < 9; r++) gk += D[r][k] * s[r];
        g[k] = gk / f->n;
        for (l = 0; l < 3; l++) {
            double dd = 0.0;
            for (r = 0; r < 9; r++) dd += D[r][k] * D[r][l];
            H[k][l] = (k == l ? 2.0 * f->n : 0.0) - dd / f->n;
        }
    }
}

/* ---- translation terms -------------------------------------------------------------- */

/* The sums the translation residual needs at R (ps_trans), in the shifted frame, with
 * the camera translations taken times rho, the metres per camera unit (1 when the
 * scale is known; multiplying by 1 is exact, so the known-scale sums are unchanged):
 *   w   = rho sum R tct_i              sc  = sum c_i,  c_i = rho R tct_i + Rq_i^T tq_i'
 *   src = sum Rq_i c_i                 scc = sum |c_i|^2
 * and, for the derivatives in rho, rs = sum R tct_i, gr = sum Rq_i R tct_i,
 * xr = sum (Rq_i^T tq_i') . (R tct_i). */
typedef struct {
    double w[3], sc[3], src[3], scc;
    double rs[3], gr[3], xr;
} trans_sums;

static void trans_terms(const axxb__fuse_stats *f, const double R[3][3], double rho,
                        trans_sums *t) {
    int a, b, c;
    axxb__mat3_vec(t->rs, R, f->Stc);
    for (a = 0; a < 3; a++) {
        double v = 0.0;
        for (b = 0; b < 3; b++)
            for (c = 0; c < 3; c++) v += f->G[a][b][c] * R[b][c];
        t->w[a] = rho * t->rs[a];
        t->gr[a] = v;
        t->sc[a] = t->w[a] + f->Srtq[a];
        t->src[a] = rho * v + f->Stq[a];
    }
    t->xr = frob(R, AXXB__C3(f->Xct));
    t->scc = rho * rho * f->Ttc + f->Ttq + 2.0 * rho * t->xr;
}

/* sum |c_i + tx - Rq_i^T ty'|^2 (ps_rss) */
static double rss_shifted(const axxb__fuse_stats *f, const trans_sums *t, const double tx[3],
                          const double tys[3]) {
    double srt[3];
    axxb__mat3_vec(srt, f->SRq, tx);
    return t->scc + f->n * (axxb__dot3(tx, tx) + axxb__dot3(tys, tys)) +
           2.0 * axxb__dot3(t->sc, tx) - 2.0 * axxb__dot3(t->src, tys) -
           2.0 * axxb__dot3(srt, tys);
}

#ifndef AXXB_NO_TEST_HOOKS
static void shift_ty(double tys[3], const axxb__fuse_stats *f, const double ty[3]) {
    int a;
    for (a = 0; a < 3; a++) tys[a] = ty[a] - f->tq0[a];
}

double axxb__fuse_translation_rss(const axxb__fuse_stats *f, const double Rx[3][3],
                                  const double tx[3], const double ty[3]) {
    trans_sums t;
    double tys[3];
    AXXB_ASSERT(f != NULL && Rx != NULL && tx != NULL && ty != NULL);
    trans_terms(f, Rx, 1.0, &t);
    shift_ty(tys, f, ty);
    return rss_shifted(f, &t, tx, tys);
}
#endif

/* The 6 x 6 normal equations of (tx, ty') at fixed R (ps_trans):
 * [[nI, -SRq^T], [-SRq, nI]] (tx, ty') = (-sum c, sum Rq c). */
static void trans_normal(const axxb__fuse_stats *f, const trans_sums *t, double N[6][6],
                         double rhs[6]) {
    int a, b;
    for (a = 0; a < 3; a++) {
        for (b = 0; b < 3; b++) {
            N[a][b] = N[3 + a][3 + b] = (a == b) ? f->n : 0.0;
            N[a][3 + b] = -f->SRq[b][a];
            N[3 + a][b] = -f->SRq[a][b];
        }
        rhs[a] = -t->sc[a];
        rhs[3 + a] = t->src[a];
    }
}

/* sum |tct_i - mean tct|^2: the camera translations' own spread */
static double tct_scatter(const axxb__fuse_stats *f) {
    return f->Ttc - axxb__dot3(f->Stc, f->Stc) / f->n;
}

/* Is s2t, the translation residual's variance a component, more than noise? A wrong
 * scale leaves residuals in proportion to the camera translations' spread (a constant
 * part goes into X), so the spread is the yardstick, and INCONSISTENT_SHARE of it is
 * past noise: the real streams of ../shared/data/real fit to 1-7% of theirs, while
 * camera translations in another unit than the robot's (millimetres against metres,
 * centimetres, inches, and the other way) leave 40-90% or more, and a mount that
 * rotations about one axis cannot tell over 100%. The distance term keeps a camera
 * that always looks at the target's centre, whose translations barely spread, from
 * being judged by its noise: 5% of the distance is past any pose sensor (the real
 * streams: 0.1-2%). Data at twice or half the scale are caught or not as the geometry
 * has it. */
static int translations_contradict(const axxb__fuse_stats *f, double s2t) {
    /* Every camera translation zero (the target at the camera's centre, synthetic data):
     * the yardstick is 0 while s2t sits at its floor, and the robot's translations are
     * the only lengths left to be 5% of; every translation zero: nothing to contradict. */
    double distance2 = f->Ttc > 0.0 ? f->Ttc : f->Ttq;
    if (!(distance2 > 0.0)) return 0;
    return !(3.0 * f->n * s2t <= INCONSISTENT_SHARE * INCONSISTENT_SHARE * tct_scatter(f) +
                                     INCONSISTENT_DISTANCE * INCONSISTENT_DISTANCE * distance2);
}

/* ---- residual scales ---------------------------------------------------------------- */

/* The rotation residual's variance a component at a fitted R (residual_scales); n >= 3. */
static double rot_scale(const axxb__fuse_stats *f, double cost) {
    return (cost > 0.0 ? cost : 0.0) / (6.0 * (f->n - 2.0));
}

/* s2r = cost / (6 (n - 2)), s2t = rss / max(3n - 9 - nu, 1), clamped at 0 (study;
 * nu = 1 with an unknown scale, its one more unknown). The chordal cost is about
 * 2 sum |delta_i - dbar|^2, 3 components a sample, less the 3 of Zbar and the 3 of the
 * fitted R: 6 (n - 2) degrees of freedom (the study's 6 (n - 1) left out R's, which
 * made s2r low by a third at 4 samples, and the sigmas with it). Exact
 * data leave only rounding, and the joint weights 1/s2 must stay finite: s2r is kept
 * at or above DBL_EPSILON (the rounding of 3 - |Zbar|^2) and s2t at or above
 * DBL_EPSILON times the mean square of the terms rss is summed from, a length^2 of
 * the data's own (Finding 5), or at DBL_EPSILON when every translation is zero. -1 when
 * a scale is not finite. */
static int residual_scales(const axxb__fuse_stats *f, int nu, double cost, double rss,
                           double scale_t, double *s2r, double *s2t) {
    double fit = 9.0 + (double)nu;
    double dof_t = 3.0 * f->n - fit > 1.0 ? 3.0 * f->n - fit : 1.0;
    double r = rot_scale(f, cost);
    double t = (rss > 0.0 ? rss : 0.0) / dof_t;
    /* Every length of the data zero (rotations about the camera centre, exact): no
     * length to be relative to, and none needed, since a floor is then the same in
     * every unit; DBL_EPSILON keeps the weights finite, as for s2r. */
    double t_floor = scale_t > 0.0 ? DBL_EPSILON * scale_t / f->n : DBL_EPSILON;
    *s2r = r > DBL_EPSILON ? r : DBL_EPSILON;
    *s2t = t > t_floor ? t : t_floor;
    return (*s2t > 0.0 && *s2t <= DBL_MAX && *s2r <= DBL_MAX) ? 0 : -1;
}

/* ---- the joint system ----------------------------------------------------------------- */

/*
 * ps_joint's system on (phi, tx, ty') at (R, tx, ty'). Rotation: the chordal model
 * above, weighed 1/(4 s2r) (|Z_i - Zbar|^2 ~ 2 |delta_i - dbar|^2, delta 3-dof with
 * variance s2r a component), so it adds H / (2 s2r) to the information.
 * Translation: r_i = w_i + Rq^T tq' + tx - Rq^T ty', w_i = rho R tct_i, with Jacobian
 * J_i = [-[w_i]x, I, -Rq_i^T] (exp([phi]x) w = w - [w]x phi), weighed 1/(2 s2t).
 * With nu = 1 (an unknown scale) rho is the tenth unknown, J_i gains the column
 * R tct_i = w_i / rho, and its coupling to phi vanishes: (w/rho)^T [w]x = 0. With
 * nu = 0, rho = 1 and every rho factor below is an exact multiplication by 1.
 */
static int joint_system(const axxb__fuse_stats *f, const double R[3][3], const double tx[3],
                        const double tys[3], double rho, int nu, const double *flat,
                        double L[JN][JN], double b[JN], double *s2r, double *s2t) {
    double s[9], H[3][3], g[3], Wx[3][3], RT[3][3], M[3][3], P[3][3], v[3], u[3], srt[3];
    double cost, rss, scale_t, wr, wt, rho2 = rho * rho;
    trans_sums t;
    int a, c, e, k;

    rot_model(f, R, s, H, g);
#ifndef AXXB_NO_AXIS_TURN
    if (flat != NULL) {
        /* parallel axes: the rotation cost is flat about the axis (a turn about it
         * commutes with every robot rotation), so its model there is rounding, which
         * exact data's weight 1 / DBL_EPSILON made as large as the translations' say:
         * H <- P H P, g <- P g, P = I - flat flat^T */
        for (a = 0; a < 3; a++)
            for (c = 0; c < 3; c++) P[a][c] = (a == c ? 1.0 : 0.0) - flat[a] * flat[c];
        axxb__mat3_mul(M, AXXB__C3(P), AXXB__C3(H));
        axxb__mat3_mul(H, AXXB__C3(M), AXXB__C3(P));
        axxb__mat3_vec(v, AXXB__C3(P), g);
        for (a = 0; a < 3; a++) g[a] = v[a];
    }
#else
    (void)flat;
#endif
    cost = cost_from(f, s);
    trans_terms(f, R, rho, &t);
    rss = rss_shifted(f, &t, tx, tys);
    scale_t = t.scc + f->n * (axxb__dot3(tx, tx) + axxb__dot3(tys, tys));
    if (residual_scales(f, nu, cost, rss, scale_t, s2r, s2t) != 0) return -1;
    wr = 1.0 / *s2r;
    wt = 1.0 / *s2t;

    for (a = 0; a < JN; a++)
        for (c = 0; c < JN; c++) L[a][c] = 0.0;

    /* phi phi: rotation H / (2 s2r); translation sum [w]x^T [w]x = Ttc I - R Tcc R^T */
    axxb__mat3_mul(RT, R, AXXB__C3(f->Tcc));
    for (a = 0; a < 3; a++)
        for (c = 0; c < 3; c++) {
            double rtr = RT[a][0] * R[c][0] + RT[a][1] * R[c][1] + RT[a][2] * R[c][2];
            L[a][c] = 0.5 * H[a][c] * wr + rho2 * ((a == c ? f->Ttc : 0.0) - rtr) * wt;
        }
    /* phi tx: sum (-[w]x)^T I = [sum w]x */
    skew(Wx, t.w);
    /* phi ty: sum (-[w]x)^T (-Rq^T) = -sum [w_i]x Rq_i^T; its column c is
     * -sum w_i x (row c of Rq_i), from P[d][b] = sum_i w_i[d] Rq_i[c][b]. */
    for (c = 0; c < 3; c++) {
        for (a = 0; a < 3; a++)
            for (e = 0; e < 3; e++) {
                double pv = 0.0;
                for (k = 0; k < 3; k++) pv += R[a][k] * f->G[c][e][k];
                P[a][e] = pv;
            }
        cross_of_outer(v, AXXB__C3(P));
        for (a = 0; a < 3; a++) M[a][c] = -v[a];
    }
    for (a = 0; a < 3; a++)
        for (c = 0; c < 3; c++) {
            L[a][3 + c] = L[3 + c][a] = Wx[a][c] * wt;
            L[a][6 + c] = L[6 + c][a] = rho * M[a][c] * wt;
            L[3 + a][3 + c] = L[6 + a][6 + c] = (a == c ? f->n : 0.0) * wt;
            L[3 + a][6 + c] = L[6 + c][3 + a] = -f->SRq[c][a] * wt;
        }

    /* -dF. Rotation: dcost/dphi = -2n Dbar^T Zbar = -2 g, so -dF = g / (2 s2r)
     * (ps_joint: n Dbar^T Zbar / 2 / s2r). Translation: -J^T r / s2t, where
     * J_phi^T r = sum [w_i]x r_i = sum w_i x (Rq_i^T tq') + (sum w) x tx
     *             - sum w_i x (Rq_i^T ty'). */
    /* sum w_i (Rq_i^T tq')^T = R Xct^T */
    for (a = 0; a < 3; a++)
        for (e = 0; e < 3; e++)
            P[a][e] = R[a][0] * f->Xct[e][0] + R[a][1] * f->Xct[e][1] + R[a][2] * f->Xct[e][2];
    cross_of_outer(v, AXXB__C3(P));
    axxb__cross3(u, t.w, tx);
    for (a = 0; a < 3; a++) v[a] = rho * v[a] + u[a];
    /* sum w_i (Rq_i^T ty')^T: P[a][e] = sum_c ty'_c sum_i w_i[a] Rq_i[c][e] */
    for (a = 0; a < 3; a++)
        for (e = 0; e < 3; e++) {
            double pv = 0.0;
            for (c = 0; c < 3; c++)
                for (k = 0; k < 3; k++) pv += tys[c] * R[a][k] * f->G[c][e][k];
            P[a][e] = pv;
        }
    cross_of_outer(u, AXXB__C3(P));
    axxb__mat3_vec(srt, f->SRq, tx);
    for (a = 0; a < 3; a++) {
        double rq_t = f->SRq[0][a] * tys[0] + f->SRq[1][a] * tys[1] + f->SRq[2][a] * tys[2];
        b[a] = 0.5 * g[a] * wr - (v[a] - rho * u[a]) * wt;
        b[3 + a] = -(t.sc[a] + f->n * tx[a] - rq_t) * wt;
        b[6 + a] = (t.src[a] + srt[a] - f->n * tys[a]) * wt;
    }
    if (nu) {
        /* the rho row: J_rho^T J = (0, rs^T, -gr^T, Ttc); J_rho^T r = rho Ttc + xr
         * + rs . tx - gr . ty' */
        for (a = 0; a < 3; a++) {
            L[9][3 + a] = L[3 + a][9] = t.rs[a] * wt;
            L[9][6 + a] = L[6 + a][9] = -t.gr[a] * wt;
        }
        L[9][9] = f->Ttc * wt;
        b[9] = -(rho * f->Ttc + t.xr + axxb__dot3(t.rs, tx) - axxb__dot3(t.gr, tys)) * wt;
    }
    return 0;
}

#ifndef AXXB_NO_TEST_HOOKS
axxb_status axxb__fuse_information(const axxb__fuse_stats *f, const axxb_rt *X,
                                   const double ty[3], double info[9][9], double neg_grad[9],
                                   double *s2r, double *s2t) {
    double tys[3], L[JN][JN], b[JN];
    int i, j;
    AXXB_ASSERT(f != NULL && X != NULL && ty != NULL && info != NULL && neg_grad != NULL &&
                s2r != NULL && s2t != NULL);
    if (!(f->n >= 3.0) || !axxb__all_finite(&f->n, (int)(sizeof *f / sizeof(double))))
        return AXXB_ERR_SOLVER;
    shift_ty(tys, f, ty);
    if (joint_system(f, X->R, X->t, tys, 1.0, 0, NULL, L, b, s2r, s2t) != 0)
        return AXXB_ERR_SOLVER;
    for (i = 0; i < 9; i++) {
        for (j = 0; j < 9; j++) info[i][j] = L[i][j];
        neg_grad[i] = b[i];
    }
    return AXXB_OK;
}
#endif

/* v[0], v[stride], v[2 stride] <- their components on the k unit rows of U, and the
 * rest of the line, n long, moves up 3 - k places. */
static void to_basis(double *v, int stride, int n, const double U[][3], int k) {
    double w[3];
    int i;
    for (i = 0; i < k; i++) w[i] = U[i][0] * v[0] + U[i][1] * v[stride] + U[i][2] * v[2 * stride];
    for (i = 0; i < k; i++) v[i * stride] = w[i];
    for (i = k; i < n - (3 - k); i++) v[i * stride] = v[(i + 3 - k) * stride];
}

/* The joint system, of size *n (9, or 10 with rho), or with axis (parallel axes) in
 * the unknowns (phi on U = (B0, B1, axis); tx on B0, B1; ty'; rho), *n - 1 of them:
 * tx along the axis is unobservable (it and ty' along Rbar axis trade off exactly),
 * and phi along it is known from the translations alone, weakly beside the rotations'
 * weight: in U its own coordinate, equilibration scales it up. Then equilibrated: d[]
 * its scaling. -1 when it has no solve. */
static int joint_reduced(const axxb__fuse_stats *f, const double R[3][3], const double tx[3],
                         const double tys[3], const double *rho, const double *axis,
                         double L[JN][JN], double b[JN], double d[JN], double U[3][3], int *n,
                         double *s2r, double *s2t) {
    int r, k;
    *n = 9 + (rho != NULL);
    if (joint_system(f, R, tx, tys, rho != NULL ? *rho : 1.0, rho != NULL, axis, L, b, s2r,
                     s2t) != 0)
        return -1;
#ifndef AXXB_NO_AXIS_TURN
    if (axis != NULL) {
        complete_basis(U[0], U[1], axis);
        for (k = 0; k < 3; k++) U[2][k] = axis[k];
        for (r = 0; r < *n; r++) {
            to_basis(&L[r][0], 1, *n, AXXB__C3(U), 3);
            to_basis(&L[r][3], 1, *n - 3, AXXB__C3(U), 2);
        }
        for (r = 0; r < *n - 1; r++) {
            to_basis(&L[0][r], JN, *n, AXXB__C3(U), 3);
            to_basis(&L[3][r], JN, *n - 3, AXXB__C3(U), 2);
        }
        to_basis(b, 1, *n, AXXB__C3(U), 3);
        to_basis(b + 3, 1, *n - 3, AXXB__C3(U), 2);
        (*n)--;
    }
#else
    (void)axis, (void)U, (void)k, (void)r;
#endif
    return equilibrate(&L[0][0], JN, *n, d);
}

/* One equilibrated joint step through the back end; rho NULL: the scale is known; axis
 * (parallel axes, known scale): tx along it is kept. */
STAGE axxb_status joint_step(const axxb__fuse_stats *f, axxb_lsq_ws *ws, double R[3][3],
                              double tx[3], double tys[3], double *rho, const double *axis) {
    double L[JN][JN], b[JN], d[JN], y[JN], dR[3][3], U[3][3], s2r, s2t, rcond;
    int r, c, n;
    axxb_status st;
    if (joint_reduced(f, AXXB__C3(R), tx, tys, rho, axis, L, b, d, U, &n, &s2r, &s2t) != 0)
        return AXXB_ERR_SOLVER;
    for (r = 0; r < n; r++) {
        for (c = 0; c < n; c++) AT(ws->a, n, r, c) = d[r] * L[r][c] * d[c];
        ws->b[r] = d[r] * b[r];
    }
    st = axxb__lsq_solve(ws, n, n, y, &rcond);
    if (st != AXXB_OK) return st;
    if (!(rcond >= STEP_RCOND_MIN)) return AXXB_ERR_SOLVER;
    for (r = 0; r < n; r++) y[r] *= d[r];
#ifndef AXXB_NO_AXIS_TURN
    if (axis != NULL) { /* back to (phi, tx, ty') from joint_reduced's unknowns */
        double p[3], c0 = y[3], c1 = y[4];
        for (r = 0; r < 3; r++) p[r] = U[0][r] * y[0] + U[1][r] * y[1] + U[2][r] * y[2];
        for (r = 8; r > 5; r--) y[r] = y[r - 1];
        for (r = 0; r < 3; r++) {
            y[r] = p[r];
            y[3 + r] = U[0][r] * c0 + U[1][r] * c1;
        }
    }
#endif
    axxb__rot_from_rvec(dR, y);
    axxb__mat3_mul(R, AXXB__C3(dR), AXXB__C3(R));
    for (r = 0; r < 3; r++) {
        tx[r] += y[3 + r];
        tys[r] += y[6 + r];
    }
    if (rho != NULL) *rho += y[9];
    return AXXB_OK;
}

#ifndef AXXB_NO_TEST_HOOKS
axxb_status axxb__fuse_refine(const axxb__fuse_stats *f, axxb_lsq_ws *ws, axxb_rt *X,
                              double ty[3], int steps) {
    axxb_rt x;
    double tys[3];
    int k;
    axxb_status st;
    AXXB_ASSERT(f != NULL && ws != NULL && X != NULL && ty != NULL && steps >= 0);
    if (!(f->n >= 3.0) || !axxb__all_finite(&f->n, (int)(sizeof *f / sizeof(double))))
        return AXXB_ERR_SOLVER;
    x = *X;
    shift_ty(tys, f, ty);
    for (k = 0; k < steps; k++) {
        st = joint_step(f, ws, x.R, x.t, tys, NULL, NULL);
        if (st != AXXB_OK) return st;
    }
    *X = x;
    for (k = 0; k < 3; k++) ty[k] = tys[k] + f->tq0[k];
    return AXXB_OK;
}
#endif

/* cov <- the top-left 6 x 6 of the inverse joint information (Finding 4); with rho
 * (an unknown scale, rho not NULL) also *var_rho <- its rho entry; with axis (parallel
 * axes, tx along it held) only the rotation's 3 x 3 block, on joint_reduced's basis U
 * (cov[2][2]: the variance of the turn about the axis). */
STAGE axxb_status joint_covariance(const axxb__fuse_stats *f, const double R[3][3],
                                    const double tx[3], const double tys[3], const double *rho,
                                    const double *axis, double cov[6][6], double *var_rho,
                                    double *s2r, double *s2t) {
    double L[JN][JN], b[JN], d[JN], x[JN], U[3][3];
    int i, j, n, rows = axis != NULL ? 3 : 6;
    if (joint_reduced(f, R, tx, tys, rho, axis, L, b, d, U, &n, s2r, s2t) != 0)
        return AXXB_ERR_SOLVER;
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) L[i][j] *= d[i] * d[j];
    if (axxb__cholesky(&L[0][0], JN, n) != 0) return AXXB_ERR_SOLVER;
    for (j = 0; j < (axis != NULL ? 3 : 6 + 4 * (rho != NULL)); j++) {
        if (j >= 6 && j < 9) continue;
        for (i = 0; i < n; i++) x[i] = (i == j) ? 1.0 : 0.0;
        axxb__cholesky_solve(&L[0][0], JN, n, x);
        if (j == 9)
            *var_rho = d[9] * x[9] * d[9];
        else
            for (i = 0; i < rows; i++) cov[i][j] = d[i] * x[i] * d[j];
    }
    return AXXB_OK;
}

/* ---- rotation ------------------------------------------------------------------------- */

/*
 * *lam1 <- the top eigenvalue of M = K^T K / n^2 (1 on exact data: each Rq (x) Rp is
 * orthogonal, so |K v| <= n |v| with equality at v = vec(Rx)), by the back end. With
 * R0 not NULL also R0 <- the nearest rotation of its eigenvector (ps_rot's start):
 * inverse iteration on mu I - M, mu = lam1 (1 + SHIFT_REL), which is positive
 * definite. The start vector is the column of (mu I - M)^-1 with the largest
 * diagonal entry, sum_k v_kj^2 / (mu - lam_k): dominated by the top eigenvector's
 * largest component, so it cannot be orthogonal to it; one more solve refines it.
 * Fixed work: one eigenvalue call, one factorisation, ten solves.
 */
STAGE axxb_status k_spectrum(const axxb__fuse_stats *f, axxb_lsq_ws *ws, double *lam1,
                              double R0[3][3]) {
    double M[9][9], x[9], best[9], V[3][3], mu, bestd = -1.0, n2 = f->n * f->n;
    int i, j, r;
    axxb_status st;
    for (i = 0; i < 9; i++)
        for (j = 0; j < 9; j++) {
            double v = 0.0;
            for (r = 0; r < 9; r++) v += f->K[r][i] * f->K[r][j];
            M[i][j] = v / n2;
            AT(ws->a, 9, i, j) = M[i][j];
        }
    st = axxb__psd_eigenvalues(ws, 9);
    if (st != AXXB_OK) return st;
    *lam1 = ws->s[0];
    if (R0 == NULL) return AXXB_OK;

    mu = *lam1 * (1.0 + SHIFT_REL);
    for (i = 0; i < 9; i++)
        for (j = 0; j < 9; j++) M[i][j] = (i == j ? mu : 0.0) - M[i][j];
    for (i = 0; i < 9; i++) best[i] = 0.0;
    if (axxb__cholesky(&M[0][0], 9, 9) == 0) {
        for (j = 0; j < 9; j++) {
            for (i = 0; i < 9; i++) x[i] = (i == j) ? 1.0 : 0.0;
            axxb__cholesky_solve(&M[0][0], 9, 9, x);
            if (x[j] > bestd)
                for (bestd = x[j], i = 0; i < 9; i++) best[i] = x[i];
        }
        axxb__cholesky_solve(&M[0][0], 9, 9, best);
    }
    for (i = 0; i < 9; i++) V[i / 3][i % 3] = best[i];
    /* the eigenvector's sign is free; vec(Rx) is the one with det > 0 */
    if (axxb__mat3_det(AXXB__C3(V)) < 0.0)
        for (i = 0; i < 9; i++) V[i / 3][i % 3] = -V[i / 3][i % 3];
    if (axxb__so3_project(R0, AXXB__C3(V)) != 0) {
        /* no unique nearest rotation: only when K carries no rotation information,
         * which the degeneracy test has already caught; Newton starts anywhere then */
        for (i = 0; i < 9; i++) R0[i / 3][i % 3] = (i % 4 == 0) ? 1.0 : 0.0;
    }
    return AXXB_OK;
}


/*
 * ROT_NEWTON_STEPS of ps_rot's Newton iteration phi = H^-1 g, R <- exp([phi]x) R.
 * With axis (parallel axes), phi is kept orthogonal to it: the cost is flat about
 * the axis, H singular there, and the rotation about it keeps its start value.
 */
STAGE axxb_status rot_newton(const axxb__fuse_stats *f, axxb_lsq_ws *ws, double R[3][3],
                              const double *axis) {
    double s[9], H[3][3], g[3], phi[3], dR[3][3], B[2][3], y[3], rcond;
    int k, i, n = 3;
    axxb_status st;
    if (axis != NULL) complete_basis(B[0], B[1], axis);
    for (k = 0; k < ROT_NEWTON_STEPS; k++) {
        rot_model(f, AXXB__C3(R), s, H, g);
        if (axis != NULL) { /* on B: the model across the axis */
            for (i = 0; i < 3; i++) to_basis(&H[i][0], 1, 3, AXXB__C3(B), 2);
            for (i = 0; i < 2; i++) to_basis(&H[0][i], 3, 3, AXXB__C3(B), 2);
            to_basis(g, 1, 3, AXXB__C3(B), 2);
            n = 2;
        }
        st = solve_small(ws, &H[0][0], 3, g, n, y, &rcond);
        if (st != AXXB_OK) return st;
        for (i = 0; i < 3; i++) phi[i] = axis == NULL ? y[i] : B[0][i] * y[0] + B[1][i] * y[1];
        axxb__rot_from_rvec(dR, phi);
        axxb__mat3_mul(R, AXXB__C3(dR), AXXB__C3(R));
    }
    return AXXB_OK;
}

/* ---- translation ---------------------------------------------------------------------- */

/* (tx, ty') at fixed R by the 6 x 6 normal equations (ps_trans). With axis (parallel
 * axes) they are singular along (axis, Rbar axis): the rss is minimised instead over
 * tx . axis = tx_keep . axis, in the other five unknowns (tx on B, which completes
 * axis, and ty'), by the equations reduced as joint_reduced reduces the joint system,
 * from rhs - N x0, x0 = (axis (axis . tx_keep), 0): the unobservable component keeps
 * its value exactly. */
STAGE axxb_status trans_solve(const axxb__fuse_stats *f, axxb_lsq_ws *ws, const double R[3][3],
                               const double *axis, const double tx_keep[3], double tx[3],
                               double tys[3]) {
    trans_sums t;
    double N[6][6], rhs[6], x[6], B[2][3], rcond, keep = 0.0;
    int r, k, n = 6;
    axxb_status st;
    trans_terms(f, R, 1.0, &t);
    trans_normal(f, &t, N, rhs);
    if (axis != NULL) {
        complete_basis(B[0], B[1], axis);
        keep = axxb__dot3(axis, tx_keep);
        for (r = 0; r < 6; r++)
            for (k = 0; k < 3; k++) rhs[r] -= N[r][k] * axis[k] * keep;
        for (r = 0; r < 6; r++) to_basis(&N[r][0], 1, 6, AXXB__C3(B), 2);
        for (r = 0; r < 5; r++) to_basis(&N[0][r], 6, 6, AXXB__C3(B), 2);
        to_basis(rhs, 1, 6, AXXB__C3(B), 2);
        n = 5;
    }
    st = solve_small(ws, &N[0][0], 6, rhs, n, x, &rcond);
    if (st != AXXB_OK) return st;
    for (r = 0; r < 3; r++) { /* with axis, back from (tx on B, ty') */
        tys[r] = x[r + (axis != NULL ? 2 : 3)];
        tx[r] = axis == NULL ? x[r] : axis[r] * keep + B[0][r] * x[0] + B[1][r] * x[1];
    }
    return AXXB_OK;
}

/* (tx, ty', rho) at fixed R with an unknown scale: r_i is linear in them. The normal
 * equations are the known-scale ones taken at rho = 0 (which leaves the camera
 * translations out of their right-hand side), bordered by the rho row (rs, -gr, Ttc;
 * right-hand side -xr). rho's column is in camera units and the others are unit-free,
 * so they are equilibrated by powers of two, as the joint system is, and solved by
 * Cholesky, whose factor also gives the scale's excitation: *s_rho <- the Schur
 * complement of rho, 1 / (N^-1)_rho,rho, the sum of squares of the camera
 * translations that tx and ty' cannot explain (camera units^2). 0, and the unknowns
 * untouched, when nothing excites the scale to rounding (the factorisation fails). */
STAGE void trans_solve_scaled(const axxb__fuse_stats *f, const double R[3][3], double tx[3],
                              double tys[3], double *rho, double *s_rho) {
    trans_sums t;
    double N6[6][6], rhs6[6], N[7][7], x[7], e[7], d[7];
    int r, c;
    trans_terms(f, R, 0.0, &t);
    trans_normal(f, &t, N6, rhs6);
    for (r = 0; r < 6; r++) {
        for (c = 0; c < 6; c++) N[r][c] = N6[r][c];
        x[r] = rhs6[r];
    }
    for (r = 0; r < 3; r++) {
        N[6][r] = N[r][6] = t.rs[r];
        N[6][3 + r] = N[3 + r][6] = -t.gr[r];
    }
    N[6][6] = f->Ttc;
    x[6] = -t.xr;
    *s_rho = 0.0;
    if (equilibrate(&N[0][0], 7, 7, d) != 0) return;
    for (r = 0; r < 7; r++) {
        for (c = 0; c < 7; c++) N[r][c] *= d[r] * d[c];
        x[r] *= d[r];
        e[r] = r == 6 ? 1.0 : 0.0;
    }
    if (axxb__cholesky(&N[0][0], 7, 7) != 0) return;
    axxb__cholesky_solve(&N[0][0], 7, 7, x);
    axxb__cholesky_solve(&N[0][0], 7, 7, e);
    for (r = 0; r < 3; r++) {
        tx[r] = d[r] * x[r];
        tys[r] = d[3 + r] * x[3 + r];
    }
    *rho = d[6] * x[6];
    *s_rho = 1.0 / (d[6] * d[6] * e[6]);
}

/* ---- parallel axes: the turn about the axis ------------------------------------------ */

/* R <- exp(angle [v]x) R, v a unit vector */
static void turn(double R[3][3], const double v[3], double angle) {
    double w[3], dR[3][3];
    int i;
    for (i = 0; i < 3; i++) w[i] = angle * v[i];
    axxb__rot_from_rvec(dR, w);
    axxb__mat3_mul(R, AXXB__C3(dR), AXXB__C3(R));
}

/*
 * Parallel axes: rot_newton keeps R's image of the camera's axis on the axis or on its
 * opposite, whichever the start was nearer (the singular-vector start, from a 3-dim
 * eigenspace there, can be either), and the opposite is a maximum of the rotation cost
 * across the axis, where Newton stays. A half turn about a perpendicular crosses over;
 * the lower cost is the data's.
 */
STAGE axxb_status axis_sign(const axxb__fuse_stats *f, axxb_lsq_ws *ws, double R[3][3],
                            const double axis[3]) {
    double F[3][3], B[2][3];
    axxb_status st;
    complete_basis(B[0], B[1], axis);
    memcpy(F, R, sizeof F);
    turn(F, B[0], AXXB_PI);
    st = rot_newton(f, ws, F, axis);
    if (st == AXXB_OK &&
        axxb__fuse_rotation_cost(f, AXXB__C3(F)) < axxb__fuse_rotation_cost(f, AXXB__C3(R)))
        memcpy(R, F, sizeof F);
    return st;
}

#ifndef AXXB_NO_AXIS_TURN
/*
 * Parallel axes, known scale. The rotations leave X's turn about the axis free, but the
 * translations do not: in the plane across the axis each motion says
 * (R_a - I) tx = R_x t_b - t_a, two equations for tx's two components there and the
 * turn, so that only tx along the axis stays unobservable (planar motion, as a SCARA
 * arm makes: Ulrich and Steger 2016), unless the camera's translations are those of a
 * turn about a fixed point. Held at Newton's start instead, the turn was arbitrary, and
 * the translation solved with it off by centimetres.
 * The turn: the translation cost is a trigonometric polynomial of low degree in it,
 * with at most two minima, so the joint steps (tx along the axis held) start from four
 * quarter turns and the least rss wins: X and ty' <- it (or, every start singular,
 * trans_solve's at the turn Newton left). The turn is determined when the
 * translations' information on it, a sample, is at least KAPPA times what their noise
 * alone gives, as the spread tests ask of the rotations: var <= 1 / (KAPPA n). Not
 * var <= 1 / KAPPA: noise on the turns of one joint about a fixed line (the turn free)
 * puts curvature into the translation cost in proportion to itself, so that var alone
 * shrinks as 1/n, and 200 noisy samples of one joint passed 0.1 rad with X 7-178 deg
 * off. Then the outcome is AXXB__FUSE_NO_AXIS_TRANSLATION.
 */
STAGE axxb_status axis_turn(const axxb__fuse_stats *f, axxb_lsq_ws *ws,
                            axxb__fuse_solution *s, const double tx_keep[3], double tys[3]) {
    const double *axis = s->unobservable_axis;
    double R[3][3], best_R[3][3], tx[3], ty[3], best_tx[3], best_ty[3], cov[6][6];
    double best = (double)INFINITY, rss, s2r, s2t, unused;
    trans_sums t;
    int k, j;
    axxb_status st;
    for (k = 0; k < 4; k++) {
        memcpy(R, s->X.R, sizeof R);
        turn(R, axis, 0.5 * AXXB_PI * k);
        st = trans_solve(f, ws, AXXB__C3(R), axis, tx_keep, tx, ty);
        for (j = 0; st == AXXB_OK && j < AXIS_STEPS; j++)
            st = joint_step(f, ws, R, tx, ty, NULL, axis);
        if (st != AXXB_OK) continue; /* singular: nothing from this start */
        trans_terms(f, AXXB__C3(R), 1.0, &t);
        rss = rss_shifted(f, &t, tx, ty);
        if (rss < best) {
            best = rss;
            memcpy(best_R, R, sizeof R);
            memcpy(best_tx, tx, sizeof tx);
            memcpy(best_ty, ty, sizeof ty);
        }
    }
    if (!(best <= DBL_MAX)) /* every start singular: the turn as Newton left it */
        return trans_solve(f, ws, AXXB__C3(s->X.R), axis, tx_keep, s->X.t, tys);
    memcpy(s->X.R, best_R, sizeof best_R);
    memcpy(s->X.t, best_tx, sizeof best_tx);
    memcpy(tys, best_ty, sizeof best_ty);
    if (joint_covariance(f, AXXB__C3(best_R), best_tx, best_ty, NULL, axis, cov, &unused, &s2r,
                         &s2t) != AXXB_OK)
        return AXXB_OK;
    if (cov[2][2] * KAPPA * f->n <= 1.0) s->outcome = AXXB__FUSE_NO_AXIS_TRANSLATION;
    return AXXB_OK;
}
#endif

/* ---- degeneracy ----------------------------------------------------------------------- */

/* ws->s[0..2] <- the eigenvalues, descending, of the symmetric 3 x 3 A. */
static axxb_status eig3(axxb_lsq_ws *ws, const double A[3][3]) {
    int r, c;
    for (r = 0; r < 3; r++)
        for (c = 0; c < 3; c++) AT(ws->a, 3, r, c) = A[r][c];
    return axxb__psd_eigenvalues(ws, 3);
}

/* v <- the unit eigenvector of the symmetric A for its eigenvalue lam, lam simple:
 * the null vector of A - lam I (rank 2) is the cross product of two of its rows, the
 * pair with the largest product being the best conditioned. Sign: the largest
 * component positive, so that the report is reproducible. */
static void null_vector3(double v[3], const double A[3][3], double lam) {
    double B[3][3], c[3], best = -1.0, n;
    int i, j, k = 0;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) B[i][j] = A[i][j] - (i == j ? lam : 0.0);
    for (i = 0; i < 3; i++) {
        axxb__cross3(c, B[i], B[(i + 1) % 3]);
        n = axxb__norm3(c);
        if (n > best)
            for (best = n, j = 0; j < 3; j++) v[j] = c[j] / n;
    }
    for (i = 1; i < 3; i++)
        if (fabs(v[i]) > fabs(v[k])) k = i;
    if (v[k] < 0.0)
        for (i = 0; i < 3; i++) v[i] = -v[i];
}

/*
 * Pure translations (Finding 6): Rq is the same at every sample, so the residual
 * r_i = Rx tct_i + Rq^T tq_i' + (tx - Rq^T ty') centred over the samples is
 * Rx dtct_i + drtq_i, and Rx is the Procrustes solution, the nearest rotation of
 * -C, C = sum drtq dtct^T = Xct - Srtq Stc^T / n. It is unique when the centred
 * tct scatter has rank 2 or more: its second eigenvalue must clear KAPPA s2t (and
 * rounding, relative to the first). tx is unobservable.
 */
STAGE axxb_status pure_translation(const axxb__fuse_stats *f, axxb_lsq_ws *ws,
                                    const axxb_rt *X_prev, int unknown_scale,
                                    axxb__fuse_solution *sol, double tys[3]) {
    double C[3][3], mC[3][3], S[3][3], Rx[3][3], rss, s2t, dof, fit, e1, e2, scc, cr, rho = 1.0;
    int a, b;
    trans_sums t;
    axxb_status st;
    for (a = 0; a < 3; a++)
        for (b = 0; b < 3; b++) {
            C[a][b] = f->Xct[a][b] - f->Srtq[a] * f->Stc[b] / f->n;
            mC[a][b] = -C[a][b];
            S[a][b] = f->Tcc[a][b] / f->n - (f->Stc[a] / f->n) * (f->Stc[b] / f->n);
        }
    st = eig3(ws, AXXB__C3(S));
    if (st != AXXB_OK) return st;
    e1 = ws->s[0];
    e2 = ws->s[1];
    sol->outcome = AXXB__FUSE_NO_MOTION;
    if (axxb__so3_project(Rx, AXXB__C3(mC)) != 0) return AXXB_OK;
    /* rss(rho) = rho^2 Scc + Sqq + 2 rho <Rx, C>, and Rx does not depend on rho > 0.
     * An unknown scale takes its minimum, and the camera scatter e1, e2 to metres by
     * rho^2 so that the test compares like with like; rho <= 0 is translations that
     * contradict. rho = 1 otherwise: every product with it is exact. */
    scc = tct_scatter(f);
    cr = frob(AXXB__C3(Rx), AXXB__C3(C));
    if (unknown_scale) {
        if (!(scc > 0.0 && -cr > 0.0)) return AXXB_OK;
        rho = -cr / scc;
    }
    rss = rho * rho * scc + (f->Ttq - axxb__dot3(f->Srtq, f->Srtq) / f->n) + 2.0 * rho * cr;
    fit = 6.0 + (double)unknown_scale;
    dof = 3.0 * f->n - fit > 1.0 ? 3.0 * f->n - fit : 1.0;
    e1 *= rho * rho;
    e2 *= rho * rho;
    s2t = (rss > 0.0 ? rss : 0.0) / dof;
    if (!(e2 >= KAPPA * s2t && e2 >= SPREAD_FLOOR * e1)) return AXXB_OK;

    sol->outcome = AXXB__FUSE_NO_ROTATION;
    for (a = 0; a < 3; a++) {
        for (b = 0; b < 3; b++) sol->X.R[a][b] = Rx[a][b];
        sol->X.t[a] = X_prev != NULL ? X_prev->t[a] : 0.0;
    }
    /* ty' from the second block row of the normal equations at this tx */
    trans_terms(f, AXXB__C3(Rx), rho, &t);
    axxb__mat3_vec(tys, f->SRq, sol->X.t);
    for (a = 0; a < 3; a++) tys[a] = (t.src[a] + tys[a]) / f->n;
    sol->residual_trans_m = sqrt(s2t);
    return AXXB_OK;
}

/* ---- the solve ------------------------------------------------------------------------ */

static void set_identity_rt(axxb_rt *X) {
    int i, j;
    for (i = 0; i < 3; i++) {
        for (j = 0; j < 3; j++) X->R[i][j] = (i == j) ? 1.0 : 0.0;
        X->t[i] = 0.0;
    }
}

/* The parts of sol every outcome shares: Y from the final X, residual scales. */
static void finish(const axxb__fuse_stats *f, axxb__fuse_solution *sol, const double tys[3]) {
    double s[9], Z[3][3];
    int i;
    k_apply(s, f, AXXB__C3(sol->X.R));
    for (i = 0; i < 9; i++) Z[i / 3][i % 3] = s[i];
    if (axxb__so3_project(sol->Y.R, AXXB__C3(Z)) != 0) set_identity_rt(&sol->Y);
    for (i = 0; i < 3; i++) sol->Y.t[i] = tys[i] + f->tq0[i];
}

/* With an unknown scale and a rotation solved (OK so far): rho with the translation,
 * and the scale test. The scale is determined when rho > 0 (a scale is positive; a
 * negative one is translations that contradict the rotations), its excitation is
 * above rounding (s_rho against SPREAD_FLOOR of the camera translations' own sum of
 * squares, unit-free), and above noise: rho^2 s_rho >= KAPPA s2t, i.e. its relative
 * 1-sigma, sqrt(s2t / (rho^2 s_rho)), is at most 1 / sqrt(KAPPA) = 10%. Otherwise
 * AXXB__FUSE_NO_SCALE, with tx kept from tx_keep. */
static void solve_scale(const axxb__fuse_stats *f, axxb__fuse_solution *s,
                        const double tx_keep[3], double tys[3]) {
    trans_sums t;
    double rho = 0.0, s_rho, rss, s2r, s2t, tx[3] = {0.0, 0.0, 0.0};
    int i;
    trans_solve_scaled(f, AXXB__C3(s->X.R), tx, tys, &rho, &s_rho);
    trans_terms(f, AXXB__C3(s->X.R), rho, &t);
    rss = rss_shifted(f, &t, tx, tys);
    if (s_rho > 0.0 && rho > 0.0 && s_rho >= SPREAD_FLOOR * f->Ttc &&
        residual_scales(f, 1, 0.0, rss, t.scc + f->n * (axxb__dot3(tx, tx) + axxb__dot3(tys, tys)),
                        &s2r, &s2t) == 0 &&
        rho * rho * s_rho >= KAPPA * s2t) {
        for (i = 0; i < 3; i++) s->X.t[i] = tx[i];
        s->rho = rho;
        return;
    }
    s->outcome = AXXB__FUSE_NO_SCALE;
    for (i = 0; i < 3; i++) {
        s->X.t[i] = tx_keep[i];
        tys[i] = 0.0;
    }
}

#ifndef AXXB_NO_TEST_HOOKS
axxb_status axxb__fuse_solve(const axxb__fuse_stats *f, axxb_lsq_ws *ws, const axxb_rt *X_prev,
                             int refine, axxb__fuse_solution *sol) {
    return axxb__fuse_solve_scaled(f, ws, X_prev, refine, 0, sol);
}
#endif

axxb_status axxb__fuse_solve_scaled(const axxb__fuse_stats *f, axxb_lsq_ws *ws,
                                    const axxb_rt *X_prev, int refine, int unknown_scale,
                                    axxb__fuse_solution *sol) {
    axxb__fuse_solution s;
    axxb_rt prev;
    double Rb[3][3], Gr[3][3], tys[3] = {0.0, 0.0, 0.0}, lam1, s2r0, s2r, s2t, thr;
    const double *axis = NULL;
    int i, j;
    axxb_status st;
    AXXB_ASSERT(f != NULL && ws != NULL && sol != NULL);

    memset(&s, 0, sizeof s);
    if (X_prev != NULL)
        prev = *X_prev;
    else
        set_identity_rt(&prev);
    s.X = prev;
    set_identity_rt(&s.Y);
    s.sigma_rot_rad = s.sigma_trans_m = INFINITY;
    s.residual_rot_rad = s.residual_trans_m = INFINITY;
    s.rho = unknown_scale ? 0.0 : 1.0;
    if (!(f->n >= 3.0)) {
        s.outcome = AXXB__FUSE_TOO_FEW;
        *sol = s;
        return AXXB_ERR_TOO_FEW_MOTIONS;
    }
    if (!axxb__all_finite(&f->n, (int)(sizeof *f / sizeof(double)))) return AXXB_ERR_SOLVER;

    /* The test needs a rotation residual scale before any rotation is solved: the
     * unconstrained minimum of the chordal cost, 3n (1 - lam1), is one (at most the
     * constrained one, and close to it), and needs no rotation. */
    st = k_spectrum(f, ws, &lam1, NULL);
    if (st != AXXB_OK) return st;
    s2r0 = (lam1 < 1.0 ? 3.0 * f->n * (1.0 - lam1) : 0.0) / (6.0 * (f->n - 1.0));
    if (!(s2r0 <= INCONSISTENT_RMS * INCONSISTENT_RMS)) {
        s.outcome = AXXB__FUSE_INCONSISTENT;
        s.residual_rot_rad = sqrt(s2r0);
        *sol = s;
        return AXXB_OK;
    }
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) Rb[i][j] = f->SRq[i][j] / f->n;
    axxb__mat3_mul_tn(Gr, AXXB__C3(Rb), AXXB__C3(Rb));
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) Gr[i][j] = (i == j ? 1.0 : 0.0) - Gr[i][j];
    st = eig3(ws, AXXB__C3(Gr));
    if (st != AXXB_OK) return st;
    for (i = 0; i < 3; i++) s.rotation_spread[i] = ws->s[i];
    thr = KAPPA * s2r0 > SPREAD_FLOOR ? KAPPA * s2r0 : SPREAD_FLOOR;
    s.spread_threshold = thr;
    /* what a degenerate outcome was judged against (axxb.h): noise of degrees makes
     * any motion look like none, and the status alone would not say so */
    s.residual_rot_rad = sqrt(s2r0);

    if (!(s.rotation_spread[1] >= thr)) {
        st = pure_translation(f, ws, X_prev, unknown_scale, &s, tys);
        if (st != AXXB_OK) return st;
        if (s.outcome == AXXB__FUSE_NO_MOTION) {
            *sol = s;
            return AXXB_OK;
        }
    } else {
        if (!(s.rotation_spread[2] >= thr)) {
            s.outcome = AXXB__FUSE_PARALLEL_AXES;
            null_vector3(s.unobservable_axis, AXXB__C3(Gr), s.rotation_spread[2]);
            axis = s.unobservable_axis;
        } else {
            s.outcome = AXXB__FUSE_OK;
        }
        if (X_prev == NULL) {
            st = k_spectrum(f, ws, &lam1, s.X.R);
            if (st != AXXB_OK) return st;
        }
        st = rot_newton(f, ws, s.X.R, axis);
        if (st == AXXB_OK && axis != NULL) st = axis_sign(f, ws, s.X.R, axis);
        if (st != AXXB_OK) return st;
#ifndef AXXB_NO_AXIS_TURN
        if (axis != NULL && !unknown_scale)
            st = axis_turn(f, ws, &s, prev.t, tys);
        else
#endif
            if (!unknown_scale)
            st = trans_solve(f, ws, AXXB__C3(s.X.R), axis, prev.t, s.X.t, tys);
        else if (axis == NULL)
            solve_scale(f, &s, prev.t, tys);
        else /* parallel axes: the rotation's determined part only (axxb.h) */
            for (i = 0; i < 3; i++) s.X.t[i] = prev.t[i];
        if (st != AXXB_OK) return st;
    }

    if (s.outcome == AXXB__FUSE_OK) {
        double *rho = unknown_scale ? &s.rho : NULL;
        for (i = 0; refine && i < JOINT_STEPS; i++) {
            st = joint_step(f, ws, s.X.R, s.X.t, tys, rho, NULL);
            if (st != AXXB_OK) return st;
        }
        st = joint_covariance(f, AXXB__C3(s.X.R), s.X.t, tys, rho, NULL, s.cov, &s.var_rho, &s2r,
                              &s2t);
        if (st != AXXB_OK) return st;
        /* Three samples determine X but fit it exactly (3n translation equations, 9 + nu
         * unknowns: n >= 4 leaves a residual, scale or not), so no residual measures
         * the noise: the covariance above is of rounding and would claim an exact X
         * (error 1e4 of its sigmas at 1 mm of noise). Unknown, not small. */
        if (!(f->n >= 4.0)) {
            memset(s.cov, 0, sizeof s.cov);
            for (i = 0; i < 6; i++) s.cov[i][i] = INFINITY;
            s.var_rho = INFINITY;
        }
        /* An unknown scale is fitted, and is what such translations need. The sigmas
         * stay infinite, the covariance 0, as for every outcome but OK. */
        if (!unknown_scale && translations_contradict(f, s2t)) {
            s.outcome = AXXB__FUSE_TRANSLATIONS_CONTRADICT;
            memset(s.cov, 0, sizeof s.cov);
        } else {
            s.sigma_rot_rad = sqrt(s.cov[0][0] + s.cov[1][1] + s.cov[2][2]);
            s.sigma_trans_m = sqrt(s.cov[3][3] + s.cov[4][4] + s.cov[5][5]);
        }
        s.residual_rot_rad = sqrt(s2r);
        s.residual_trans_m = sqrt(s2t);
    } else {
        s.residual_rot_rad = sqrt(rot_scale(f, axxb__fuse_rotation_cost(f, AXXB__C3(s.X.R))));
        if ((s.outcome == AXXB__FUSE_PARALLEL_AXES ||
             s.outcome == AXXB__FUSE_NO_AXIS_TRANSLATION) &&
            !unknown_scale) {
            trans_sums t;
            double rss, dof = 3.0 * f->n - 9.0 > 1.0 ? 3.0 * f->n - 9.0 : 1.0;
            trans_terms(f, AXXB__C3(s.X.R), 1.0, &t);
            rss = rss_shifted(f, &t, s.X.t, tys);
            rss = (rss > 0.0 ? rss : 0.0) / dof;
            s.residual_trans_m = sqrt(rss);
#ifndef AXXB_NO_AXIS_TURN
            /* Rotations about one axis agree under any mount, and the rotation test
             * cannot see a wrong one; the translations can (SCARA-like streams: 0.002 m
             * right, 0.32 m under the wrong mount, against 0.2-0.3 m of spread). Only
             * after the turn search: without it the translation is solved at an
             * arbitrary turn. */
            if (translations_contradict(f, rss)) {
                s.outcome = AXXB__FUSE_TRANSLATIONS_CONTRADICT;
                memset(s.unobservable_axis, 0, sizeof s.unobservable_axis); /* axxb.h */
            }
#endif
        }
    }
    finish(f, &s, tys);
    *sol = s;
    return AXXB_OK;
}
