/*
 * internal.h -- what the files of src/ share and the outside never sees.
 *
 * Data flows one way: sample -> validation (se3.c) -> in the seed's modes, selection
 * (select.c) -> pair solve (pair.c, over the least-squares back end solve.c); in fused
 * mode, the outlier gate (gate.c, with its keyframe ring ring.c) -> statistics and
 * their solve (fuse.c) -> estimate (calib.c). A module uses only the modules before
 * it in this file.
 *
 * Internal names carry a double underscore: axxb__name. Aliasing: as in the public
 * header, any output may alias any input unless a comment says otherwise.
 */
#ifndef AXXB_INTERNAL_H
#define AXXB_INTERNAL_H

#include "axxb.h"

#define AXXB_PI 3.14159265358979323846

/* C99 will not pass a double[3][3] where a const double[3][3] parameter is expected
 * (pointers to arrays with different qualifiers); this makes the conversion explicit
 * at call sites that pass a matrix they own as a read-only input. */
#define AXXB__C3(M) ((const double(*)[3])(M))

/* The median of |n| for n ~ N(0, I_3), in sigmas: a 3-dof residual norm's median is
 * this many per-component sigmas (the gate's residual scales, the change watch). */
#define AXXB__NORM3_MEDIAN 1.538

/* ---- se3.c: 3x3 and rigid-motion arithmetic ------------------------------------ */

void axxb__mat3_mul(double C[3][3], const double A[3][3], const double B[3][3]);
/* C <- A^T B */
void axxb__mat3_mul_tn(double C[3][3], const double A[3][3], const double B[3][3]);
void axxb__mat3_vec(double y[3], const double A[3][3], const double x[3]);
double axxb__mat3_det(const double A[3][3]);
/* max |(R^T R - I)_ij| */
double axxb__orthonormality_error(const double R[3][3]);
/* R <- the rotation nearest to M in the Frobenius norm (det +1); R may alias M.
 * Returns -1, R untouched, when the answer is not unique to working precision (the
 * top two eigenvalues of Horn's 4x4 matrix within 1e-8 |M|_F: rank <= 1, zero, some
 * reflections) or M holds a NaN or infinity. */
int axxb__so3_project(double R[3][3], const double M[3][3]);
/* R <- R re-orthonormalised (Bjorck's iteration), for an R with det > 0 within the
 * orthonormal_tol range (<= 0.1) of orthonormal. */
void axxb__so3_polish(double R[3][3]);

/* R <- the rotation of the quaternion q = (x, y, z, w) of any nonzero length (the
 * formula divides by |q|^2, which is the normalisation). */
void axxb__rot_from_quat(double R[3][3], const double q[4]);
/* Are all n entries of a finite? */
int axxb__all_finite(const double *a, int n);
/* The exponent e with max |a_i| in [2^(e-1), 2^e), or 0 when all n are zero; and
 * a[0..n) <- a * 2^e, exact (no digit changes) unless it overflows or goes subnormal:
 * the scalings that equilibrate a system without moving its solution. */
int axxb__max_exponent(const double *a, int n);
void axxb__scale_pow2(double *a, int n, int e);

void axxb__rt_from_tf(axxb_rt *out, const axxb_tf *T);
void axxb__rt_to_tf(axxb_tf *T, const axxb_rt *in);
/* out <- a * b */
void axxb__rt_mul(axxb_rt *out, const axxb_rt *a, const axxb_rt *b);
/* out <- a^-1 */
void axxb__rt_inv(axxb_rt *out, const axxb_rt *a);
/* out <- a^-1 * b: the motion from pose a to pose b */
void axxb__rt_between(axxb_rt *out, const axxb_rt *a, const axxb_rt *b);

double axxb__dot3(const double a[3], const double b[3]);
/* c <- a x b; c may alias either */
void axxb__cross3(double c[3], const double a[3], const double b[3]);
double axxb__norm3(const double a[3]);

/* ---- rodrigues.c: rotation matrix <-> axis-angle -------------------------------- */

/* R <- exp([r]x): rotation by |r| about r/|r|. r must be finite. */
void axxb__rot_from_rvec(double R[3][3], const double r[3]);
/* r <- log(R), |r| in [0, pi]. R must be a rotation. */
void axxb__rvec_from_rot(double r[3], const double R[3][3]);
/* The rotation angle of R in [0, pi]. */
double axxb__rot_angle(const double R[3][3]);
/* axis[3] <- unit rotation axis of R and *angle <- its angle; axis is 0 when the angle
 * is exactly 0. */
void axxb__rot_axis_angle(double axis[3], double *angle, const double R[3][3]);

/* ---- ring.c: the fused mode's keyframe ring -------------------------------------- */

void axxb__ring_clear(axxb_ring *ring);
/* Append the keyframe (Q, P) with no votes; a full ring drops its oldest first.
 * Returns nonzero when the one dropped was pending (not in the statistics). */
int axxb__ring_append(axxb_ring *ring, const axxb_rt *Q, const axxb_rt *P, int in_stats);
/* Remove keyframe i (0 = oldest), i < size; the newer ones move down by one. */
void axxb__ring_remove(axxb_ring *ring, uint32_t i);

/* ---- select.c: the motion-selection state machine ------------------------------- */

typedef struct {
    double min_axis_angle_rad; /* alpha */
    double min_rotation_rad;   /* beta */
    double max_translation_m;  /* d */
    uint32_t search_cap;
} axxb__rules;

/* The decision on one sample. outcome is one of REFERENCE, FIRST_MOTION, CALIBRATED
 * (meaning: a pair (A', B'), (A'', B'') is ready to solve), REJECT_ROTATION,
 * REJECT_TRANSLATION, REJECT_AXIS; search_restarted as in axxb_result. */
typedef struct {
    axxb_outcome outcome;
    int search_restarted;
    double rotation_rad, translation_m, axis_angle_rad; /* of the candidate motion */
    axxb_rt A1, B1; /* A', B' (for CALIBRATED) */
    axxb_rt A2, B2; /* A'', B'' (for CALIBRATED), or the new A' (for FIRST_MOTION) */
} axxb__selection;

void axxb__select_reset(axxb_selector *sel);
void axxb__select_step(axxb_selector *sel, const axxb__rules *rules, const axxb_rt *Q,
                       const axxb_rt *P, axxb__selection *out);
/* The search starts again from (Q, P) as its reference (outcome REFERENCE;
 * search_restarted set unless it is the first sample), A' kept: for a camera chain
 * that broke (axxb_camera_input), whose poses before and after are in two frames. */
void axxb__select_rebase(axxb_selector *sel, const axxb_rt *Q, const axxb_rt *P,
                         axxb__selection *out);

/* ---- solve.c: the least-squares back end (one interface, one file per back end) - */

#define AXXB_LSQ_MAX_ROWS 24
#define AXXB_LSQ_MAX_COLS 12

/* Least-squares solution of A x = b, m x n with n <= m <= 24, n <= 12. A is
 * column-major with leading dimension m, in ws->a; b in ws->b; both are destroyed.
 * *rcond <- an estimate of the reciprocal condition number of A in [0, 1], 0 when A is
 * singular to working precision; x[n] <- the solution, meaningful only when *rcond is
 * well above DBL_EPSILON (the caller judges). The estimate is the back end's own (LAPACK:
 * dtrcon's 1-norm estimate on the QR factor; builtin: sigma_n / sigma_1), so callers
 * use it only against thresholds far from either's error. Returns AXXB_OK, or
 * AXXB_ERR_SOLVER on non-finite data or a back-end failure (x untouched). */
axxb_status axxb__lsq_solve(axxb_lsq_ws *ws, int m, int n, double x[], double *rcond);

/* ws->s[0..n-1] <- the eigenvalues, in descending order, of the symmetric positive
 * semidefinite n x n matrix (n <= 12) in ws->a, column-major with leading dimension n
 * (destroyed). Accurate to about DBL_EPSILON times the largest. Returns AXXB_OK or
 * AXXB_ERR_SOLVER. */
axxb_status axxb__psd_eigenvalues(axxb_lsq_ws *ws, int n);

/* ---- pair.c: Eq. (7) for one motion pair ---------------------------------------- */

typedef struct {
    axxb_rt X;
    double conditioning;     /* sigma_8 / (2 sqrt 2) of the 18 x 9 rotation block */
    double residual_rot_rad; /* max over both motions of the angle of (AX)^-1 XB */
    double residual_trans_m; /* max over both motions of its translation norm (camera
                                translations taken times rho) */
    double rho;              /* metres per camera unit: 1, or Algorithm II's estimate */
} axxb__pair_solution;

/* Solve A1 X = X B1, A2 X = X B2 by the seed's Eq. (7). AXXB_OK, AXXB_ERR_DEGENERATE_PAIR,
 * AXXB_ERR_NO_TRANSLATION or AXXB_ERR_SOLVER; sol is written only on AXXB_OK, except
 * sol->conditioning, which is always written. */
axxb_status axxb__pair_solve(axxb_lsq_ws *ws, const axxb_rt *A1, const axxb_rt *B1,
                             const axxb_rt *A2, const axxb_rt *B2, double min_conditioning,
                             axxb__pair_solution *sol);
/* The seed's Algorithm II for camera translations up to one unknown scale: Rx from
 * the rotation rows of Eq. (7) alone, then (rho, tx) by least squares, rho the metres
 * per camera unit (sol->rho). AXXB_OK, AXXB_ERR_DEGENERATE_PAIR, AXXB_ERR_NO_SCALE
 * (sol->X holds Rx and a zero translation; sol->rho is 0) or AXXB_ERR_SOLVER. */
axxb_status axxb__pair_solve_scaled(axxb_lsq_ws *ws, const axxb_rt *A1, const axxb_rt *B1,
                                    const axxb_rt *A2, const axxb_rt *B2,
                                    double min_conditioning, axxb__pair_solution *sol);

/* ---- fuse.c: per-sample sufficient statistics and their joint solve ------------- */

/*
 * The fused estimator's statistics (docs/design/fused-study, Finding 1): fixed-size
 * sums over the accepted samples from which the all-pairs chordal rotation cost and
 * the per-sample translation residual of A X = Y B are evaluated exactly, at any
 * (Rx, tx, ty), at O(1) cost per sample. Per sample i, with Q_i = (Rq, tq) as in
 * DESIGN.md section 1 and T_camera_target(i) = (Rct, tct):
 *   rotation     Z_i = Rq Rx Rct (= Y_R for every i on exact data)
 *   translation  r_i = Rx tct + tx - Rq^T (ty - tq)
 * Y = T_base_target (eye-in-hand) or T_gripper_target (eye-to-hand) is eliminated,
 * not estimated: nothing here depends on it being known.
 *
 * Against cancellation every tq enters as tq - tq0, tq0 the first sample's tq: an
 * exact change of variable ty' = ty - tq0 (the study's guard). The functions below
 * take and return ty in the caller's frame; only the sums are shifted.
 */
/* The struct is in axxb.h (axxb_calib holds it); its fields are documented there. */
typedef axxb_fuse_stats axxb__fuse_stats;

/* What the data determine. */
typedef enum {
    AXXB__FUSE_OK = 0,            /* X fully determined; joint solve and covariance */
    AXXB__FUSE_TOO_FEW = 1,       /* fewer than 3 samples: nothing */
    AXXB__FUSE_PARALLEL_AXES = 2, /* every rotation about one axis (unobservable_axis),
                                     and the translations do not fix the turn about it
                                     (axis_turn), or AXXB_NO_AXIS_TURN: Rx but for that
                                     turn; tx the least-squares one at it, along the
                                     axis X_prev's (or 0). No covariance */
    AXXB__FUSE_NO_ROTATION = 3,   /* pure translations: Rx from the translation
                                     directions; tx not determined (X_prev's, or 0) */
    AXXB__FUSE_NO_MOTION = 4,     /* no rotation and translations along a line at most:
                                     nothing determined (X_prev, or the identity) */
    AXXB__FUSE_NO_SCALE = 5,      /* unknown scale not excited (solve_scale in fuse.c):
                                     Rx solved; tx X_prev's, or 0 */
    AXXB__FUSE_INCONSISTENT = 6,  /* rotations that no X makes agree within any
                                     sensor's noise: nothing (X_prev, or the identity) */
    AXXB__FUSE_NO_AXIS_TRANSLATION = 7, /* parallel axes whose turn the translations fix
                                     (axis_turn in fuse.c): all but tx along
                                     unobservable_axis (X_prev's, or 0) */
    AXXB__FUSE_TRANSLATIONS_CONTRADICT = 8 /* the rotations fit, the translations no X
                                     (translations_contradict in fuse.c): X solved but
                                     not claimed, no covariance */
} axxb__fuse_outcome;

typedef struct {
    axxb__fuse_outcome outcome;
    axxb_rt X;        /* T_gripper_camera or T_base_camera (by the caller's mount) */
    axxb_rt Y;        /* the eliminated Y: nearest rotation of the mean Z_i, and ty */
    /* Covariance of X in the tangent space X = (exp([phi]x) R, t + dt), order
     * (phi, dt), from the inverse of the joint information at the solution (study,
     * Finding 4). Zero unless outcome is AXXB__FUSE_OK. */
    double cov[6][6];
    double sigma_rot_rad;  /* sqrt(tr C_phiphi): predicted RMS rotation error angle */
    double sigma_trans_m;  /* sqrt(tr C_tt): predicted RMS translation error norm;
                              both +inf unless outcome is AXXB__FUSE_OK */
    /* Residual scales at the solution, per component: rotation sqrt(s2r),
     * s2r = cost / (6 (n - 1)) with cost = sum |Z_i - Zbar|_F^2; translation
     * sqrt(s2t), s2t = sum |r_i|^2 / max(3n - 9, 1) (3n - 6 for pure translations,
     * which fit no tx). The joint weights are 1/s2r and 1/s2t; +inf when not computed. */
    double residual_rot_rad;
    double residual_trans_m;
    /* The degeneracy test (study, Finding 6): eigenvalues, descending, of
     * Gr = I - Rbar^T Rbar, Rbar = sum Rq / n (0 for identical rotations, up to 1),
     * and the threshold each must reach, max(100 s2r0, 1e-10), s2r0 the unconstrained
     * rotation residual scale. All unit-free. */
    double rotation_spread[3];
    double spread_threshold;
    /* AXXB__FUSE_PARALLEL_AXES: the unit axis (sign: largest component > 0) in the
     * frame of X's rotation output (gripper for eye-in-hand, base for eye-to-hand);
     * 0 otherwise. */
    double unobservable_axis[3];
    /* Unknown scale: rho, metres per camera length unit (camera translations times
     * rho are metric), and its variance from the joint information; rho is 0 unless
     * outcome is AXXB__FUSE_OK. Known scale: rho = 1, var_rho = 0. */
    double rho;
    double var_rho;
} axxb__fuse_solution;

/* f <- no samples. */
void axxb__fuse_clear(axxb__fuse_stats *f);

/* Add one sample: Q = T_base_gripper (eye-in-hand) or its inverse (eye-to-hand), and
 * T_camera_target itself, not P = T_camera_target^-1 (the sums are written in it; an
 * inversion would only add rounding). Both must be finite rigid motions (the caller
 * validates them); a NaN stays in the sums and makes axxb__fuse_solve fail. */
void axxb__fuse_add(axxb__fuse_stats *f, const axxb_rt *Q, const axxb_rt *T_camera_target);
/* Take out a sample added before (the same Q and T_camera_target): the sums are linear
 * in the samples, so this is exact up to rounding of the order of the sums'. */
void axxb__fuse_remove(axxb__fuse_stats *f, const axxb_rt *Q, const axxb_rt *T_camera_target);

/* sum_i |Z_i - Zbar|_F^2 at Rx, = (1/n) sum_{i<j} |Ra_ij Rx - Rx Rb_ij|_F^2 over all
 * sample pairs (the study's identity). Exact to rounding of ~3n ulp: it can come out
 * slightly negative at a zero cost. */
double axxb__fuse_rotation_cost(const axxb__fuse_stats *f, const double Rx[3][3]);

/* Test hooks: the three functions below, and axxb__fuse_solve, serve the tests only
 * (finite differences, brute-force sums); a firmware build defines AXXB_NO_TEST_HOOKS
 * and leaves them out (embedded/embedded.mk). */

/* sum_i |r_i|^2 at (Rx, tx, ty). */
double axxb__fuse_translation_rss(const axxb__fuse_stats *f, const double Rx[3][3],
                                  const double tx[3], const double ty[3]);

/* The joint Gauss-Newton system at (X, ty) on the unknowns (phi, tx, ty), for the
 * objective F = cost / (4 s2r) + rss / (2 s2t) with s2r, s2t evaluated at (X, ty) and
 * then held fixed: info[9][9] <- J^T W J, neg_grad[9] <- -dF. Returns AXXB_OK, or
 * AXXB_ERR_SOLVER when n < 3, a sum is not finite or every translation is zero (no
 * translation scale to weigh by). Exposed for the tests' finite-difference checks. */
axxb_status axxb__fuse_information(const axxb__fuse_stats *f, const axxb_rt *X,
                                   const double ty[3], double info[9][9], double neg_grad[9],
                                   double *s2r, double *s2t);

/* steps joint Gauss-Newton steps from (X, ty), in place (solve runs 3). AXXB_OK, or
 * AXXB_ERR_SOLVER (see axxb__fuse_information; also a step system singular to
 * rounding after equilibration); X and ty are written only on AXXB_OK. */
axxb_status axxb__fuse_refine(const axxb__fuse_stats *f, axxb_lsq_ws *ws, axxb_rt *X,
                              double ty[3], int steps);

/* The estimate from the statistics: degeneracy test; rotation from X_prev when given,
 * else from the top right singular vector of K, then 5 Newton steps on the chordal
 * cost; translation by the 6 x 6 normal equations in (tx, ty); when refine is
 * nonzero, 3 joint Gauss-Newton steps on (phi, tx, ty); covariance (of the joint
 * objective, at the solution reached). Fixed work: no loop depends on the data.
 * Pass X_prev = NULL after a degenerate outcome: a rotation left arbitrary about an
 * axis is no start for Newton's method. Returns AXXB_OK with sol->outcome saying what
 * is determined (AXXB_OK does not mean X is: read outcome), AXXB_ERR_TOO_FEW_MOTIONS
 * (n < 3; sol->outcome AXXB__FUSE_TOO_FEW, X = X_prev or the identity), or
 * AXXB_ERR_SOLVER (a sum not finite, or a back-end failure; sol untouched).
 * X_prev may alias &sol->X. Known scale; a test hook too (the calibrator calls
 * axxb__fuse_solve_scaled): left out under AXXB_NO_TEST_HOOKS. */
axxb_status axxb__fuse_solve(const axxb__fuse_stats *f, axxb_lsq_ws *ws, const axxb_rt *X_prev,
                             int refine, axxb__fuse_solution *sol);
/* The same with the camera translations known up to one scale when unknown_scale is
 * nonzero: r_i = Rx (rho tct) + tx - Rq^T (ty - tq), rho one more unknown of the
 * translation solve, the joint steps and the covariance (sol->rho, sol->var_rho);
 * the outcome AXXB__FUSE_NO_SCALE when the data do not excite it. With unknown_scale
 * 0 it is axxb__fuse_solve, bit for bit. */
axxb_status axxb__fuse_solve_scaled(const axxb__fuse_stats *f, axxb_lsq_ws *ws,
                                    const axxb_rt *X_prev, int refine, int unknown_scale,
                                    axxb__fuse_solution *sol);

/* ---- cholesky.c ------------------------------------------------------------------- */

/* Element (r, c) of the matrix at A, row-major with leading dimension ld. */
#define AXXB__EL(A, ld, r, c) ((A)[(size_t)(r) * (size_t)(ld) + (size_t)(c)])

/* The n x n matrices below are row-major at A with leading dimension ld (n <= ld).
 * A <- L, its lower triangle, A = L L^T. -1 when A is not positive definite to
 * rounding (a pivot not > 0, a NaN included). */
int axxb__cholesky(double *A, int ld, int n);
/* x <- L^-1 x (whitening by the factor) */
void axxb__cholesky_forward(const double *L, int ld, int n, double x[]);
/* x <- (L L^T)^-1 x */
void axxb__cholesky_solve(const double *L, int ld, int n, double x[]);

/* ---- gate.c: the fused mode's outlier gate --------------------------------------- */

void axxb__median_clear(axxb_median_buf *b);
/* Add v, overwriting the oldest of a full buffer. */
void axxb__median_push(axxb_median_buf *b, double v);
/* The median of the values held (the mean of the middle two for an even count);
 * +inf when empty. */
double axxb__median_of(const axxb_median_buf *b);

typedef struct {
    double min_rotation_rad;      /* rule 2 for the motions tested */
    double max_translation_m;     /* rule 3 for the motions tested */
    double keyframe_rotation_rad; /* spacing of keyframes */
    double sigmas;                /* test width; 0 switches the gate off */
    int pitch;                    /* nonzero: the screw test compares pitches too (0
                                     with an unknown scale: angles only) */
} axxb__gate_rules;

typedef enum {
    AXXB__GATE_ACCEPT = 0,          /* into the statistics */
    AXXB__GATE_PENDING = 1,         /* untestable yet: a pending keyframe */
    AXXB__GATE_REJECT_SCREW = 2,    /* its motions break the screw invariants */
    AXXB__GATE_REJECT_RESIDUAL = 3  /* it disagrees with the estimate */
} axxb__gate_verdict;

/* The estimate the residual test judges by: X, and the Y of the same solve. */
typedef struct {
    axxb_rt X, Y;
    double rho; /* metres per camera unit (1 when the scale is known) */
    /* what that solve's covariance says of its error: RMS rotation error angle, RMS
     * translation error norm (axxb_estimate.sigma_*); 0 when it said nothing */
    double sigma_rot, sigma_trans;
} axxb__gate_model;

/* Bits of axxb_gate.far: how far the gate rejected the last sample pushed. */
#define AXXB__REJECT_FAR 1u  /* a gate FAR_LIMITS times as wide would reject it too */
#define AXXB__REJECT_WIDE 2u /* the residual test's, WIDE_LIMITS times as wide, too */

void axxb__gate_clear(axxb_gate *g);

/* Screen one sample (Q as for axxb__fuse_add, P = Tct^-1): the screw test against the
 * keyframes, the residual test against model (NULL: no estimate to trust yet); then
 * the keyframes' votes, evictions (an evicted keyframe's sample leaves f if it was
 * in) and promotions (a promoted keyframe's sample enters f), the sample itself into
 * f when accepted, and into the ring when pending or rotated far enough from the
 * newest keyframe. *changed <- samples added to or taken out of f. */
axxb__gate_verdict axxb__gate_push(axxb_gate *g, const axxb__gate_rules *rules,
                                   const axxb__gate_model *model, axxb__fuse_stats *f,
                                   const axxb_rt *Q, const axxb_rt *P, const axxb_rt *Tct,
                                   uint32_t *changed);

/* Statistics whose rotation residual (rad a component) is far above the noise the
 * screw tests measure hold samples the gate would not take now: f <- the statistics
 * of the ring's keyframes in f, alone. Nonzero when it did: f held at least twice
 * as many samples as those, and those are at least eight. */
int axxb__gate_restart_stats(const axxb_gate *g, axxb__fuse_stats *f, double residual_rot_rad);

/* The screw test of the motion from sample (Q0, P0) to (Q1, P1), by the gate's noise
 * scales as they are (nothing is learnt): 1 passed, 0 failed, -1 untestable (rules 2
 * and 3, or the scales not trusted yet). */
int axxb__gate_agree(const axxb_gate *g, const axxb__gate_rules *rules, const axxb_rt *Q0,
                     const axxb_rt *P0, const axxb_rt *Q1, const axxb_rt *P1);

/* The residual test's noise scales, the running medians of the samples' rotation
 * (rad) and translation residuals; 0 while they are not trusted. */
int axxb__gate_residual_scales(const axxb_gate *g, double *rot_rad, double *trans_m);

/* The median of v[0..n-1], n >= 1, sorted in place by insertion. */
double axxb__median_in_place(double *v, uint32_t n);

/* The consistency residual of X (axxb_estimate.consistency_rot_rad, _trans_m): medians
 * over the motions from the newest keyframe in the statistics to each other one, the
 * camera translations taken times rho (metres per camera unit). */
void axxb__gate_consistency(const axxb_gate *g, const axxb_rt *X, double rho, double *rot_rad,
                            double *trans_m);

/* ---- change.c: the fused mode's change watch ------------------------------------ */

void axxb__watch_clear(axxb_change_watch *w);
/* Watch one sample (its index: axxb_result.sample) after the gate's verdict v on it:
 * an acceptance clears the watch; a rejection by far (axxb_gate.far), or by the
 * residual test's WIDE_LIMITS in a long run of rejections most of which are, that turned the
 * keyframe spacing from the newest watched sample is tested against the watched ones
 * and joins them: alone, when one of its tests fails; not at all when it fails
 * against two or more that have confirmed one another, and agrees with none; without
 * the ones it failed when it agrees with others and those were confirmed by none (and
 * not at all when that leaves it within the keyframe spacing of the newest kept).
 * Nonzero when the watch is full and its samples passed enough tests among
 * themselves: a change. */
int axxb__watch_step(axxb_change_watch *w, const axxb_gate *g, const axxb__gate_rules *rules,
                     axxb__gate_verdict v, const axxb_rt *Q, const axxb_rt *P,
                     uint64_t sample);
/* Does X (camera translations times rho) still hold for the watched samples: do they
 * see the target at one pose through it, within sigmas of the residual test's noise
 * scales? While those are not trusted, fit_rot and fit_trans stand in for them: the
 * per-component residual scales of the fit that made X (axxb_estimate.residual_*). */
int axxb__watch_fits(const axxb_change_watch *w, const axxb_gate *g, const axxb_rt *X,
                     double rho, double sigmas, double fit_rot, double fit_trans);

#endif /* AXXB_INTERNAL_H */
