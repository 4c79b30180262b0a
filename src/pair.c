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
    double x[12], rcond;
    int c, r;
    axxb_status st;
    for (c = 9; c < 12; c++)
        for (r = 0; r < 24; r++) AT(ws->a, 24, r, c) = 0.0;
    put_rotation_rows(ws->a, 24, 0, A1, B1);
    put_translation_rows(ws->a, ws->b, 24, 9, A1, B1);
    put_rotation_rows(ws->a, 24, 12, A2, B2);
    put_translation_rows(ws->a, ws->b, 24, 21, A2, B2);
    for (r = 0; r < 9; r++) ws->b[r] = ws->b[12 + r] = 0.0;
    st = axxb__lsq_solve(ws, 24, 12, x, &rcond);
    if (st != AXXB_OK) return st;
    /* The rotation rows fix vec(Rx) only up to scale; the translation rows
     * (I3 (x) tb^T) are what fix it. With no usable camera translation the scale is
     * free and the system singular. */
    if (!(rcond > JOINT_RANK_TOL)) return AXXB_ERR_NO_TRANSLATION;
    for (r = 0; r < 9; r++) M[r / 3][r % 3] = x[r];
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

axxb_status axxb__pair_solve(axxb_lsq_ws *ws, const axxb_rt *A1, const axxb_rt *B1,
                             const axxb_rt *A2, const axxb_rt *B2, double min_conditioning,
                             axxb__pair_solution *sol) {
    double M[3][3], Rx[3][3], tx[3], rot1, rot2, tr1, tr2;
    int i, j;
    axxb_status st;

    sol->conditioning = 0.0;
    st = rotation_conditioning(ws, A1, B1, A2, B2, &sol->conditioning);
    if (st != AXXB_OK) return st;
    if (!(sol->conditioning >= min_conditioning)) return AXXB_ERR_DEGENERATE_PAIR;
    st = joint_solve(ws, A1, B1, A2, B2, M);
    if (st != AXXB_OK) return st;
    /* vec(Rx) came back as c Rx plus noise, with c fixed by the translations. A c <= 0
     * means the translations contradict the rotations: no rotation is near M. */
    if (!(axxb__mat3_det(AXXB__C3(M)) > 0.0) || axxb__so3_project(Rx, AXXB__C3(M)) != 0)
        return AXXB_ERR_NO_TRANSLATION;
    st = translation_step(ws, A1, B1, A2, B2, AXXB__C3(Rx), min_conditioning, tx);
    if (st != AXXB_OK) return st;

    for (i = 0; i < 3; i++) {
        for (j = 0; j < 3; j++) sol->X.R[i][j] = Rx[i][j];
        sol->X.t[i] = tx[i];
    }
    motion_residual(A1, B1, &sol->X, &rot1, &tr1);
    motion_residual(A2, B2, &sol->X, &rot2, &tr2);
    sol->residual_rot_rad = rot1 > rot2 ? rot1 : rot2;
    sol->residual_trans_m = tr1 > tr2 ? tr1 : tr2;
    return AXXB_OK;
}
