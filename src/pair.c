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

/* Below this, sigma_12 / sigma_1 of the joint system is rounding noise: the system is
 * singular and its solution carries no information about the scale of vec(Rx). */
#define JOINT_RANK_TOL 1e-10

/* a is column-major with leading dimension ld. */
#define AT(a, ld, r, c) ((a)[(size_t)(c) * (size_t)(ld) + (size_t)(r)])

/* The nine rotation rows of one motion, starting at row r0, columns 0..8. */
static void put_rotation_rows(double *a, int ld, int r0, const axxb_rt *A, const axxb_rt *B) {
    int i, j, k, l;
    for (i = 0; i < 3; i++)
        for (k = 0; k < 3; k++)
            for (j = 0; j < 3; j++)
                for (l = 0; l < 3; l++) {
                    int row = 3 * i + k, col = 3 * j + l;
                    AT(a, ld, r0 + row, col) = (row == col ? 1.0 : 0.0) - A->R[i][j] * B->R[k][l];
                }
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

/* sigma_8 / sigma_1 of the 18 x 9 rotation block. vec(Rx) always spans its null space
 * (sigma_9 ~ 0); a second near-null direction means the rotation is not determined:
 * parallel axes, or rotations too small to see. The ratio has no unit, so it means
 * the same whatever the stream's length unit. */
static axxb_status rotation_conditioning(axxb_lsq_ws *ws, const axxb_rt *A1, const axxb_rt *B1,
                                         const axxb_rt *A2, const axxb_rt *B2, double *cond) {
    double x[9];
    int r;
    axxb_status st;
    put_rotation_rows(ws->a, 18, 0, A1, B1);
    put_rotation_rows(ws->a, 18, 9, A2, B2);
    for (r = 0; r < 18; r++) ws->b[r] = 0.0;
    st = axxb__lsq_solve(ws, 18, 9, x);
    if (st != AXXB_OK) return st;
    *cond = ws->s[0] > 0.0 ? ws->s[7] / ws->s[0] : 0.0;
    return AXXB_OK;
}

/* The joint 24 x 12 solve of Eq. (7); M <- vec(Rx) reshaped (not yet a rotation). */
static axxb_status joint_solve(axxb_lsq_ws *ws, const axxb_rt *A1, const axxb_rt *B1,
                               const axxb_rt *A2, const axxb_rt *B2, double M[3][3]) {
    double x[12];
    int c, r;
    axxb_status st;
    for (c = 9; c < 12; c++)
        for (r = 0; r < 24; r++) AT(ws->a, 24, r, c) = 0.0;
    put_rotation_rows(ws->a, 24, 0, A1, B1);
    put_translation_rows(ws->a, ws->b, 24, 9, A1, B1);
    put_rotation_rows(ws->a, 24, 12, A2, B2);
    put_translation_rows(ws->a, ws->b, 24, 21, A2, B2);
    for (r = 0; r < 9; r++) ws->b[r] = ws->b[12 + r] = 0.0;
    st = axxb__lsq_solve(ws, 24, 12, x);
    if (st != AXXB_OK) return st;
    /* The rotation rows fix vec(Rx) only up to scale; the translation rows
     * (I3 (x) tb^T) are what fix it. With no usable camera translation the scale is
     * free and the system singular. */
    if (!(ws->s[11] > JOINT_RANK_TOL * ws->s[0])) return AXXB_ERR_NO_TRANSLATION;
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
    st = axxb__lsq_solve(ws, 6, 3, tx);
    if (st != AXXB_OK) return st;
    /* (I - Ra1; I - Ra2) loses rank exactly when the axes are parallel: the
     * translation along the common axis is then unobservable. */
    if (!(ws->s[2] >= min_cond * ws->s[0])) return AXXB_ERR_DEGENERATE_PAIR;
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
