/*
 * pair.c -- one calibration from two motions: the seed's Eq. (7).
 *
 * For a motion (A, B), A X = X B splits into
 *   rotation:     (I9 - Ra (x) Rb) vec(Rx) = 0          (vec stacks rows)
 *   translation:  (I3 (x) tb^T) vec(Rx) + (I3 - Ra) tx = ta
 * and two motions stack to the 24 x 12 system solved jointly in least squares.
 */
#include <math.h>
#include <stddef.h>

#include "internal.h"

/* Below this reciprocal condition number the joint system is singular to rounding:
 * its solution carries no information about the scale of vec(Rx). */
#define JOINT_RANK_TOL 1e-10

/* a is column-major with leading dimension ld. */
#define AT(a, ld, r, c) ((a)[(size_t)(c) * (size_t)(ld) + (size_t)(r)])

/* K <- Ra (x) Rb, indexed as vec() stacks rows: K[3i+k][3j+l] = Ra[i][j] Rb[k][l]. */
static void kron_rotations(double K[9][9], const axxb_rt *A, const axxb_rt *B) {
    int i, j, k, l;
    for (i = 0; i < 3; i++)
        for (k = 0; k < 3; k++)
            for (j = 0; j < 3; j++)
                for (l = 0; l < 3; l++) K[3 * i + k][3 * j + l] = A->R[i][j] * B->R[k][l];
}

/* The nine rotation rows I9 - Ra (x) Rb of one motion, from row r0, columns 0..8. */
static void put_rotation_rows(double *a, int ld, int r0, const axxb_rt *A, const axxb_rt *B) {
    double K[9][9];
    int row, col;
    kron_rotations(K, A, B);
    for (row = 0; row < 9; row++)
        for (col = 0; col < 9; col++)
            AT(a, ld, r0 + row, col) = (row == col ? 1.0 : 0.0) - K[row][col];
}

/* The three translation rows of one motion, starting at row r0, all 12 columns, and
 * their right-hand side. */
static void put_translation_rows(double *a, double *b, int ld, int r0, const axxb_rt *A,
                                 const axxb_rt *B) {
    int i, c;
    for (i = 0; i < 3; i++) {
        for (c = 0; c < 9; c++) AT(a, ld, r0 + i, c) = (c / 3 == i) ? B->t[c % 3] : 0.0;
        for (c = 0; c < 3; c++) AT(a, ld, r0 + i, 9 + c) = (i == c ? 1.0 : 0.0) - A->R[i][c];
        b[r0 + i] = A->t[i];
    }
}

/* N += (I - K)^T (I - K) with K = Ra (x) Rb. K is orthogonal (a Kronecker product of
 * rotations, and the inputs are rotations to rounding), so this is 2I - K - K^T: 81
 * terms instead of a 9 x 9 x 9 product. */
static void add_rotation_normal(double *N, const axxb_rt *A, const axxb_rt *B) {
    double K[9][9];
    int row, col;
    kron_rotations(K, A, B);
    for (row = 0; row < 9; row++)
        for (col = 0; col < 9; col++)
            AT(N, 9, row, col) += (row == col ? 2.0 : 0.0) - K[row][col] - K[col][row];
}

/* Each block I - K has 2-norm at most 2 (K is orthogonal), so the stacked 18 x 9
 * rotation block has sigma_1 <= 2 sqrt 2 whatever the motions. */
#define ROTATION_BLOCK_MAX_SIGMA 2.8284271247461903

/* sigma_8 of the 18 x 9 rotation block over its largest possible value, from the
 * eigenvalues of its normal matrix (sigma^2). vec(Rx) always spans the null space
 * (sigma_9 ~ 0); a second near-null direction means the rotation is not determined:
 * parallel axes, or rotations too small to see. The block has no unit, so neither
 * has the measure. It is taken against the fixed bound, not against sigma_1: a ratio
 * sigma_8 / sigma_1 stays large when both rotations are tiny, which is exactly when
 * noise swamps them. Squaring costs half the digits: eigenvalues are exact to ~1e-16
 * of the largest, so the measure is good to ~1e-8, below any useful threshold
 * (axxb_config allows 1e-7 and up). */
static axxb_status rotation_conditioning(axxb_lsq_ws *ws, const axxb_rt *A1, const axxb_rt *B1,
                                         const axxb_rt *A2, const axxb_rt *B2, double *cond) {
    int r;
    axxb_status st;
    for (r = 0; r < 81; r++) ws->a[r] = 0.0;
    add_rotation_normal(ws->a, A1, B1);
    add_rotation_normal(ws->a, A2, B2);
    st = axxb__psd_eigenvalues(ws, 9);
    if (st != AXXB_OK) return st;
    *cond = ws->s[7] > 0.0 ? sqrt(ws->s[7]) / ROTATION_BLOCK_MAX_SIGMA : 0.0;
    return AXXB_OK;
}

/* The joint 24 x 12 solve of Eq. (7); M <- vec(Rx) reshaped (not yet a rotation). */
static axxb_status joint_solve(axxb_lsq_ws *ws, const axxb_rt *A1, const axxb_rt *B1,
                               const axxb_rt *A2, const axxb_rt *B2, double M[3][3]) {
    double x[12], rcond, scale[12];
    int c, r;
    axxb_status st;
    for (c = 9; c < 12; c++)
        for (r = 0; r < 24; r++) AT(ws->a, 24, r, c) = 0.0;
    put_rotation_rows(ws->a, 24, 0, A1, B1);
    put_translation_rows(ws->a, ws->b, 24, 9, A1, B1);
    put_rotation_rows(ws->a, 24, 12, A2, B2);
    put_translation_rows(ws->a, ws->b, 24, 21, A2, B2);
    for (r = 0; r < 9; r++) ws->b[r] = ws->b[12 + r] = 0.0;
    /* The vec(Rx) columns hold unitless rotation rows and the camera's translations,
     * the tx columns unitless rows only, so the condition number grew with the unit
     * and the rank test called well-posed pairs singular (micrometres: every pair).
     * Each column is scaled by the power of two that brings its largest entry into
     * [0.5, 1): exact, and the LAPACK back end's Householder QR commutes with it, so
     * its solution is the unscaled one bit for bit (every stream of the tests, in
     * metres: the builtin Jacobi SVD's moves by rounding) and only the rank test
     * changes. */
    for (c = 0; c < 12; c++) {
        double *column = &AT(ws->a, 24, 0, c);
        int e = axxb__max_exponent(column, 24);
        axxb__scale_pow2(column, 24, -e);
        scale[c] = ldexp(1.0, -e);
    }
    st = axxb__lsq_solve(ws, 24, 12, x, &rcond);
    if (st != AXXB_OK) return st;
    /* The rotation rows fix vec(Rx) only up to scale; the translation rows
     * (I3 (x) tb^T) are what fix it. With no usable camera translation the scale is
     * free and the system singular. */
    if (!(rcond > JOINT_RANK_TOL)) return AXXB_ERR_NO_TRANSLATION;
    for (r = 0; r < 9; r++) M[r / 3][r % 3] = x[r] * scale[r];
    return AXXB_OK;
}

/* tx from the translation rows alone with Rx fixed: (I - Ra_k) tx = ta_k - Rx tb_k.
 * The joint solve's tx was fitted together with a vec(Rx) that noise had scaled and
 * sheared; once Rx is projected onto SO(3), re-solving makes tx the least-squares
 * translation for the rotation actually reported. */
static axxb_status translation_step(axxb_lsq_ws *ws, const axxb_rt *A1, const axxb_rt *B1,
                                    const axxb_rt *A2, const axxb_rt *B2,
                                    const double Rx[3][3], double min_cond, double tx[3]) {
    const axxb_rt *As[2], *Bs[2];
    double rcond;
    int k, i, c;
    axxb_status st;
    As[0] = A1, As[1] = A2, Bs[0] = B1, Bs[1] = B2;
    for (k = 0; k < 2; k++) {
        double Rtb[3];
        axxb__mat3_vec(Rtb, Rx, Bs[k]->t);
        for (i = 0; i < 3; i++) {
            for (c = 0; c < 3; c++)
                AT(ws->a, 6, 3 * k + i, c) = (i == c ? 1.0 : 0.0) - As[k]->R[i][c];
            ws->b[3 * k + i] = As[k]->t[i] - Rtb[i];
        }
    }
    st = axxb__lsq_solve(ws, 6, 3, tx, &rcond);
    if (st != AXXB_OK) return st;
    /* (I - Ra1; I - Ra2) loses rank exactly when the axes are parallel: the
     * translation along the common axis is then unobservable. */
    if (!(rcond >= min_cond)) return AXXB_ERR_DEGENERATE_PAIR;
    return AXXB_OK;
}

/* How far (A X)^-1 (X B) is from the identity. */
static void motion_residual(const axxb_rt *A, const axxb_rt *B, const axxb_rt *X,
                            double *rot, double *trans) {
    axxb_rt AX, XB, E;
    axxb__rt_mul(&AX, A, X);
    axxb__rt_mul(&XB, X, B);
    axxb__rt_between(&E, &AX, &XB);
    *rot = axxb__rot_angle(AXXB__C3(E.R));
    *trans = axxb__norm3(E.t);
}

/* ---- Algorithm II: camera translations up to one unknown scale ---------------------- */

/*
 * With camera translations known only up to scale, t_a = rho Rx t_b + (I - Ra) tx
 * (rho: metres per camera unit). In Eq. (7) rho would multiply vec(Rx) in the
 * translation rows, so the joint solve's vec(Rx) would come back as rho Rx (Andreff's
 * absorbed scale) and its projection would be right only on exact data. The seed's
 * Algorithm II solves the rotation from the rotation rows alone and then the
 * translation and the scale, linear in (rho, tx) once Rx is known.
 */

/* Rx from the 18 x 9 rotation rows alone. Their null vector is fixed up to scale; the
 * scale is fixed by pinning one entry of Rx's first row to 1 (a unit row has an entry
 * of magnitude >= 1/sqrt 3) and solving the other eight in least squares. Each of
 * the three is tried, and the one whose pinned entry is the largest of its row wins:
 * pinning an entry near 0 blows the others up. The normalised, sign-fixed (det > 0)
 * vector is projected onto SO(3). */
static axxb_status rotation_from_rows(axxb_lsq_ws *ws, const axxb_rt *A1, const axxb_rt *B1,
                                      const axxb_rt *A2, const axxb_rt *B2, double Rx[3][3]) {
    double x[8], best[9], M[3][3], rcond, best_row = 0.0;
    int j, r, c, found = 0;
    axxb_status st;
    for (j = 0; j < 3; j++) {
        double v[9], row;
        put_rotation_rows(ws->a, 18, 0, A1, B1);
        put_rotation_rows(ws->a, 18, 9, A2, B2);
        for (r = 0; r < 18; r++) ws->b[r] = -AT(ws->a, 18, r, j);
        for (c = j; c < 8; c++)
            for (r = 0; r < 18; r++) AT(ws->a, 18, r, c) = AT(ws->a, 18, r, c + 1);
        st = axxb__lsq_solve(ws, 18, 8, x, &rcond);
        if (st != AXXB_OK) return st;
        if (!(rcond > JOINT_RANK_TOL)) continue;
        for (c = 0, r = 0; c < 9; c++) v[c] = c == j ? 1.0 : x[r++];
        row = fmax(fabs(v[0]), fmax(fabs(v[1]), fabs(v[2])));
        if (!found || row < best_row)
            for (found = 1, best_row = row, c = 0; c < 9; c++) best[c] = v[c];
    }
    if (!found) return AXXB_ERR_DEGENERATE_PAIR;
    for (r = 0; r < 9; r++) M[r / 3][r % 3] = best[r];
    if (axxb__mat3_det(AXXB__C3(M)) < 0.0)
        for (r = 0; r < 9; r++) M[r / 3][r % 3] = -M[r / 3][r % 3];
    if (axxb__so3_project(Rx, AXXB__C3(M)) != 0) return AXXB_ERR_DEGENERATE_PAIR;
    return AXXB_OK;
}

/* (rho, tx) from [Rx tb_k | I - Ra_k] (rho, tx) = ta_k, k = 1, 2 (6 x 4). The rho
 * column is in camera units: it is normalised to unit length, so that the back end's
 * conditioning reads the angle between it and the span of the tx columns, whatever
 * the camera's unit. Not determined (AXXB_ERR_NO_SCALE): no camera translation, a
 * rho column within that span (when the (I - Ra) block alone is well conditioned;
 * otherwise it is the axes, AXXB_ERR_DEGENERATE_PAIR), rho <= 0 (a scale is
 * positive), or a camera part rho Rx tb that explains less than min_cond of ta: on
 * pure rotations about the camera centre t_b is rounding, and so is what it explains. */
static axxb_status scale_translation(axxb_lsq_ws *ws, const axxb_rt *A1, const axxb_rt *B1,
                                     const axxb_rt *A2, const axxb_rt *B2, const double Rx[3][3],
                                     double min_cond, double *rho, double tx[3]) {
    const axxb_rt *As[2], *Bs[2];
    double col[6], x[4], norm, ta, rcond;
    int k, i, c;
    axxb_status st;
    As[0] = A1, As[1] = A2, Bs[0] = B1, Bs[1] = B2;
    for (k = 0; k < 2; k++) axxb__mat3_vec(col + 3 * k, Rx, Bs[k]->t);
    norm = sqrt(axxb__dot3(col, col) + axxb__dot3(col + 3, col + 3));
    ta = sqrt(axxb__dot3(A1->t, A1->t) + axxb__dot3(A2->t, A2->t));
    if (!(norm > 0.0)) return AXXB_ERR_NO_SCALE;
    for (k = 0; k < 2; k++)
        for (i = 0; i < 3; i++) {
            AT(ws->a, 6, 3 * k + i, 0) = col[3 * k + i] / norm;
            for (c = 0; c < 3; c++)
                AT(ws->a, 6, 3 * k + i, 1 + c) = (i == c ? 1.0 : 0.0) - As[k]->R[i][c];
            ws->b[3 * k + i] = As[k]->t[i];
        }
    st = axxb__lsq_solve(ws, 6, 4, x, &rcond);
    if (st != AXXB_OK) return st;
    if (!(rcond >= min_cond)) {
        st = translation_step(ws, A1, B1, A2, B2, Rx, min_cond, x + 1);
        return st == AXXB_OK ? AXXB_ERR_NO_SCALE : st;
    }
    if (!(x[0] > 0.0) || !(x[0] >= min_cond * ta)) return AXXB_ERR_NO_SCALE;
    *rho = x[0] / norm;
    for (i = 0; i < 3; i++) tx[i] = x[1 + i];
    return AXXB_OK;
}

/* Both: Algorithm I's Eq. (7) (scaled 0) or Algorithm II (scaled 1), then the
 * residuals of both motions, with the camera translations in metres (times rho; 1
 * for Eq. (7), an exact product). */
static axxb_status solve_pair(axxb_lsq_ws *ws, const axxb_rt *A1, const axxb_rt *B1,
                              const axxb_rt *A2, const axxb_rt *B2, double min_conditioning,
                              int scaled, axxb__pair_solution *sol) {
    double M[3][3], Rx[3][3], tx[3], rho = 1.0, rot1, rot2, tr1, tr2;
    axxb_rt B1m = *B1, B2m = *B2;
    int i, j;
    axxb_status st;

    sol->conditioning = 0.0;
    st = rotation_conditioning(ws, A1, B1, A2, B2, &sol->conditioning);
    if (st != AXXB_OK) return st;
    if (!(sol->conditioning >= min_conditioning)) return AXXB_ERR_DEGENERATE_PAIR;
    if (!scaled) {
        st = joint_solve(ws, A1, B1, A2, B2, M);
        if (st != AXXB_OK) return st;
        /* vec(Rx) came back as c Rx plus noise, with c fixed by the translations. A
         * c <= 0 means the translations contradict the rotations: no rotation is near
         * M. */
        if (!(axxb__mat3_det(AXXB__C3(M)) > 0.0) || axxb__so3_project(Rx, AXXB__C3(M)) != 0)
            return AXXB_ERR_NO_TRANSLATION;
        st = translation_step(ws, A1, B1, A2, B2, AXXB__C3(Rx), min_conditioning, tx);
    } else {
        st = rotation_from_rows(ws, A1, B1, A2, B2, Rx);
        if (st != AXXB_OK) return st;
        st = scale_translation(ws, A1, B1, A2, B2, AXXB__C3(Rx), min_conditioning, &rho, tx);
    }
    if (st != AXXB_OK && st != AXXB_ERR_NO_SCALE) return st;
    for (i = 0; i < 3; i++) {
        for (j = 0; j < 3; j++) sol->X.R[i][j] = Rx[i][j];
        sol->X.t[i] = st == AXXB_OK ? tx[i] : 0.0;
    }
    sol->rho = st == AXXB_OK ? rho : 0.0;
    if (st != AXXB_OK) return st;
    for (i = 0; i < 3; i++) {
        B1m.t[i] *= rho;
        B2m.t[i] *= rho;
    }
    motion_residual(A1, &B1m, &sol->X, &rot1, &tr1);
    motion_residual(A2, &B2m, &sol->X, &rot2, &tr2);
    sol->residual_rot_rad = rot1 > rot2 ? rot1 : rot2;
    sol->residual_trans_m = tr1 > tr2 ? tr1 : tr2;
    return AXXB_OK;
}

axxb_status axxb__pair_solve(axxb_lsq_ws *ws, const axxb_rt *A1, const axxb_rt *B1,
                             const axxb_rt *A2, const axxb_rt *B2, double min_conditioning,
                             axxb__pair_solution *sol) {
    return solve_pair(ws, A1, B1, A2, B2, min_conditioning, 0, sol);
}

axxb_status axxb__pair_solve_scaled(axxb_lsq_ws *ws, const axxb_rt *A1, const axxb_rt *B1,
                                    const axxb_rt *A2, const axxb_rt *B2,
                                    double min_conditioning, axxb__pair_solution *sol) {
    return solve_pair(ws, A1, B1, A2, B2, min_conditioning, 1, sol);
}
