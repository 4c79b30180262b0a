/*
 * axxb.h -- online hand-eye calibration (AX = XB), the public API and its manual.
 *
 * axxb reads a stream of robot poses and camera poses and keeps an up-to-date estimate
 * of the hand-eye transform X, with its covariance and a status that says what the data
 * cannot determine. The default, AXXB_MODE_FUSED, screens every sample with an outlier
 * gate and accumulates the accepted ones in fixed-size statistics; AXXB_MODE_PAPER
 * selects the motion pairs that carry information (Shi, Wang and Liu, "An Approach to
 * Improve Online Hand-Eye Calibration", Algorithm I). It is C99 with no heap, no stdio, no globals, no clock and no rand:
 * every byte of state lives in structs the caller owns. Stack: axxb_push needs about
 * 6-7 KB at its deepest, the fused solve (library frames, measured statically at -Os:
 * 5.8 KB on a Cortex-M4F, 7.0 KB on a Cortex-M7; 7.6 KB on x86-64 at -O2, plus the
 * LAPACK back end's own); the transform functions under 0.6 KB.
 *
 * ---------------------------------------------------------------------------------
 * CONVENTIONS
 * ---------------------------------------------------------------------------------
 * - T_a_b is the pose of frame b expressed in frame a: it maps b coordinates to a.
 *   Transforms are 4x4, row-major (m[row][col]), translations in metres (or, in
 *   fused mode, in any one length unit used throughout: it is unit-invariant; the
 *   paper and traditional modes' thresholds and pair solve assume metres, and in
 *   millimetres a clean stream's final paper estimate was 0.28 rad off, against 0.011
 *   in metres), rotations in radians.
 * - Per sample: T_base_gripper (flange in robot base, as the controller reports it)
 *   and T_camera_target (target in the camera frame, as solvePnP returns it). These
 *   are OpenCV calibrateHandEye's R_gripper2base and R_target2cam.
 * - Result X: eye-in-hand (camera on the gripper)  X = T_gripper_camera;
 *             eye-to-hand (camera fixed in the cell) X = T_base_camera.
 * - Motions: Q_i = T_base_gripper(i) (eye-in-hand) or its inverse (eye-to-hand),
 *   P_i = T_camera_target(i)^-1, A = Q_i^-1 Q_j, B = P_i^-1 P_j; then A X = X B.
 * - Quaternions are (qx, qy, qz, qw), unit norm. Rotation vectors are axis * angle,
 *   as OpenCV's rvec.
 * - vec() stacks a matrix row after row: vec(Ra Rx Rb^T) = (Ra (x) Rb) vec(Rx).
 *
 * Errors and outcomes. Every fallible function returns an axxb_status: AXXB_OK (0)
 * or a negative error. Bad data (NaN, Inf, a matrix that is not a rigid transform)
 * is an error status and leaves all state exactly as it was (with camera motions for
 * input, but for the chain of motions, which breaks: axxb_camera_input). Outcomes that are not
 * errors ("sample kept, no motion yet", "motion rejected: rotation too small") come
 * back in the axxb_result out-parameter. API misuse (NULL pointers, a calibrator
 * that was never initialised) is a contract violation and trips AXXB_ASSERT.
 *
 * Aliasing: in every function below, any output may alias any input.
 *
 * ---------------------------------------------------------------------------------
 * FUNCTION INDEX
 * ---------------------------------------------------------------------------------
 * Calibrator                        Rigid transforms
 *   axxb_config_default               axxb_tf_identity
 *   axxb_init                         axxb_tf_mul
 *   axxb_push                         axxb_tf_inv
 *   axxb_estimate_get                 axxb_tf_apply
 *   axxb_refresh
 *   axxb_refine_batch
 *   axxb_reset                        axxb_tf_check
 *   axxb_chain_break                  axxb_tf_from_quat / axxb_tf_to_quat
 *   axxb_ring_capacity
 * Status                              axxb_tf_from_rvec / axxb_tf_to_rvec
 *   axxb_strerror                     axxb_tf_rotation_angle
 *   axxb_status_name                  axxb_tf_distance
 *   axxb_outcome_name
 *
 * ---------------------------------------------------------------------------------
 * EXAMPLE
 * ---------------------------------------------------------------------------------
 *   axxb_config cfg;
 *   axxb_calib c;                       (static, on the stack, or in your own arena)
 *   axxb_result r;
 *   axxb_config_default(&cfg);
 *   cfg.mount = AXXB_EYE_IN_HAND;
 *   if (axxb_init(&c, &cfg) != AXXB_OK) ...;
 *   for each sample:
 *       axxb_status s = axxb_push(&c, &T_base_gripper, &T_camera_target, &r);
 *       if (s != AXXB_OK) report(axxb_strerror(s));   (sample skipped, state unchanged)
 *       else if (r.calibrated) use(r.estimate.X);
 */
#ifndef AXXB_H
#define AXXB_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define AXXB_VERSION_MAJOR 0
#define AXXB_VERSION_MINOR 6
#define AXXB_VERSION_PATCH 0
#define AXXB_VERSION_STRING "0.6.0"

/* The range of axxb_config.fused_gate_sigmas, besides 0 (the gate off). */
#define AXXB_GATE_SIGMAS_MIN 3.0
#define AXXB_GATE_SIGMAS_MAX 100.0

/* Capacity of the fused mode's keyframe ring, fixed at compile time
 * (-DAXXB_RING_CAP=N, N >= 2): the outlier gate tests each new sample against up to N
 * earlier samples. Below 8 the gate's votes are too small to outvote an outlier
 * (the suite's outlier test needs 8), and fewer of the first samples, held back until
 * they can be tested, find room: at 32, none is lost on the benchmark's streams; at
 * 8, about 16 of 200. The library and every translation unit that includes this
 * header must agree on N (sizeof(axxb_calib) depends on it, and a program built
 * with a smaller N than the library's overflows its calibrators): check
 * axxb_ring_capacity() == AXXB_RING_CAP once at start-up. */
#ifndef AXXB_RING_CAP
#define AXXB_RING_CAP 32
#endif
#if AXXB_RING_CAP < 2
#error "AXXB_RING_CAP must be at least 2"
#endif

/* -DAXXB_NO_AXIS_TURN, when building the library, leaves out the fused mode's search
 * for X's turn about the axis when every rotation is about one axis (1.5 KB of code
 * on a Cortex-M4F, whose doubles are software; embedded/embedded.mk builds it so).
 * Such data then give AXXB_ERR_PARALLEL_AXES, never AXXB_ERR_NO_AXIS_TRANSLATION:
 * X's rotation but about the axis, its translation not determined, and a wrong mount
 * goes unseen there (AXXB_ERR_INCONSISTENT judges such data by the translations the
 * search solves). Nothing else changes. Headers and library need not agree on it. */

/* -DAXXB_NO_CHANGE_WATCH leaves out the fused mode's change watch
 * (axxb_estimate.stream_changes; 0.8 KB of state and the code that the Cortex-M4F has
 * no room for: embedded/embedded.mk builds it so). A changed stream is then rejected
 * sample after sample, its old X reported ok until the rejections outnumber the
 * samples accepted. It changes sizeof(axxb_calib) (15576 against 16376 bytes at the
 * default ring), so, as for AXXB_RING_CAP, headers and library must agree on it:
 * define it for the program's build as for the library's. Unlike AXXB_RING_CAP
 * (axxb_ring_capacity), no call tells the library's, so axxb_init takes another
 * symbol name with it (there): a mismatch fails to link. */

/* -DAXXB_NO_MODEL_ALLOWANCE, when building the library, leaves out what the fused
 * mode's residual test allows for the estimate's own error (its sigmas, up to twice
 * the noise limits; gate.c, residual_ok; 0.2 KB of code the Cortex-M4F has no room
 * for: embedded/embedded.mk builds it so). The test then judges by the noise's scales
 * alone, and an early estimate from a weakly exciting start (a few stations at camera
 * rate) can reject the good samples that follow: on low-noise axxb-sim streams the
 * change watch was called so. Headers and library need not agree on it. */

/* Contract violations (NULL, uninitialised calibrator, a tolerance argument outside
 * its documented range: axxb_tf_check's orthonormal_tol, axxb_tf_from_quat's
 * quaternion_tol) go through AXXB_ASSERT. Define it before including axxb.h, and when
 * building the library, to route them to your firmware's fault handler. The default
 * is the C library's assert(): it prints through stdio (the host library references
 * __assert_fail), and -DNDEBUG removes every such check. The handler must not return:
 * the call goes on as if the condition held (on a zeroed calibrator, axxb_push then
 * returns AXXB_OK, its config all zeros). */
#ifndef AXXB_ASSERT
#include <assert.h>
#define AXXB_ASSERT(cond) assert(cond)
#endif

/* ---------------------------------------------------------------------------------
 * Status codes. 0 is success, every error is negative.
 * ------------------------------------------------------------------------------- */
/* The rotation residual (RMS a component, rad) past which AXXB_ERR_INCONSISTENT says no
 * X explains the rotations: past any pose sensor's noise (the real streams of
 * ../shared/data/real fit to 0.001-0.022), short of what a wrong mount or an inverted
 * transform leaves (0.13-0.30 on the same streams). An inconsistent estimate at or
 * under it was judged by its translations. */
#define AXXB_INCONSISTENT_ROT_RAD 0.07

typedef enum {
    AXXB_OK = 0,
    /* bad input data: the sample is skipped and no state changes */
    AXXB_ERR_NONFINITE = -1,        /* a NaN or an infinity in the input */
    AXXB_ERR_NOT_RIGID = -2,        /* bottom row is not (0 0 0 1) */
    AXXB_ERR_ZERO_ROTATION = -3,    /* rotation block is (close to) the zero matrix */
    AXXB_ERR_NOT_ORTHONORMAL = -4,  /* |R^T R - I| exceeds the orthonormality tolerance */
    AXXB_ERR_REFLECTION = -5,       /* orthonormal, but det R = -1 */
    AXXB_ERR_NOT_UNIT_QUATERNION = -6, /* | |q| - 1 | exceeds the quaternion tolerance */
    AXXB_ERR_BAD_CONFIG = -7,       /* a config field is out of range (see axxb_config) */
    /* outcomes of a solve that cannot produce X */
    AXXB_ERR_DEGENERATE_PAIR = -8,  /* rotation axes parallel or rotations ~0: X not unique */
    AXXB_ERR_NO_TRANSLATION = -9,   /* joint system singular: no camera translation fixes
                                       the scale of vec(Rx) */
    AXXB_ERR_SOLVER = -10,          /* the least-squares back end failed (SVD diverged) */
    AXXB_ERR_TOO_FEW_MOTIONS = -11, /* no calibration has been made yet */
    /* fused mode: what the accumulated data do not determine (X holds the rest).
     * Judged against the noise: a spread of the rotations (the eigenvalues of
     * I - Rm^T Rm, Rm their mean) under 100 times the square of the rotation residual
     * (or under 1e-10, rounding) is noise, and likewise for the translations, so
     * rotation noise of degrees a pose hides any motion (axxb-sim --rot-noise 0.1,
     * 3.4 deg a component: no_motion). residual_rot_rad, set with these statuses,
     * says how large that residual is */
    AXXB_ERR_PARALLEL_AXES = -12,   /* every rotation about one axis (unobservable_axis),
                                       and the translations do not fix the rotation
                                       about it (one joint turning alone, or
                                       AXXB_NO_AXIS_TURN): X's rotation but about the
                                       axis; its translation turns with that rotation,
                                       and along the axis is free */
    AXXB_ERR_NO_ROTATION = -13,     /* pure translations: the rotation is determined,
                                       the translation is not */
    AXXB_ERR_NO_MOTION = -14,       /* no rotation and translations along one line at
                                       most: nothing is determined */
    /* unknown_scale: what the camera translations do not determine */
    AXXB_ERR_NO_SCALE = -15,        /* the camera translations never excite the scale
                                       (pure rotations about the camera centre, or
                                       translations a change of scale would not
                                       change): X's rotation is determined, X's
                                       translation and the scale are not */
    /* bad input data, as -1 to -6 (added after them) */
    AXXB_ERR_TOO_LARGE = -16,       /* a translation coordinate beyond AXXB_MAX_COORDINATE
                                       in magnitude */
    /* fused mode: the data contradict A X = X B */
    AXXB_ERR_INCONSISTENT = -17,    /* the rotations disagree, at the best X, by more
                                       than any sensor's noise (residual_rot_rad, the
                                       residual's RMS a component, over
                                       AXXB_INCONSISTENT_ROT_RAD, 0.07 rad): the
                                       wrong mount, or a transform inverted (T_target_
                                       camera for T_camera_target, T_gripper_base for
                                       T_base_gripper). Nothing is determined.
                                       Or the translations disagree: residuals (RMS
                                       a component) over a quarter of the camera
                                       translations' spread and 5% of their RMS, in
                                       quadrature (the real files fit to 1-7% of the
                                       spread): camera translations in another unit
                                       than the robot's (millimetres against metres),
                                       quaternions read w first, or, with every
                                       rotation about one axis, where rotations agree
                                       under any mount, the wrong mount (not with
                                       AXXB_NO_AXIS_TURN). Never with unknown_scale,
                                       which fits the unit. Translation noise of
                                       6-8% of the translations (axxb-sim
                                       --trans-noise 0.06 to 0.08, eye-to-hand
                                       first; 4-5x the residual of the noisiest
                                       real file) reaches it too, and the first
                                       samples of a noisy stream can pass it for
                                       a while.
                                       Also, with camera poses as input, while the
                                       gate has rejected more samples than it
                                       accepted (since the stream's last change,
                                       axxb_estimate.segment_start): the accepted
                                       ones make an X the bulk of the data
                                       contradict (X holds it; not to be trusted,
                                       and no calibration is counted; the push that
                                       makes acceptances overtake again makes one,
                                       with result.calibrated). With the change
                                       watch built in, a degenerate status
                                       (_PARALLEL_AXES, _NO_ROTATION,
                                       _NO_AXIS_TRANSLATION, _NO_SCALE) is
                                       overruled so too.
                                       axxb_estimate.contradiction says which of
                                       the three it is */
    /* fused mode, known scale: what the accumulated data do not determine */
    AXXB_ERR_NO_AXIS_TRANSLATION = -18, /* every rotation about one axis
                                       (unobservable_axis), and the translations fix
                                       the rotation about it (planar motion, as a SCARA
                                       arm's): X is determined but for its
                                       translation along the axis */
    /* bad input data, as -1 to -6 */
    AXXB_ERR_LONG_ROTATION_VECTOR = -19 /* axxb_tf_from_rvec: a rotation vector longer
                                       than AXXB_MAX_ROTATION_VECTOR */
} axxb_status;

/* Why a fused estimate is AXXB_ERR_INCONSISTENT (axxb_estimate.contradiction): each
 * cause points to a different fix. */
typedef enum {
    AXXB_CONTRADICTION_NONE = 0,         /* the status is not AXXB_ERR_INCONSISTENT */
    AXXB_CONTRADICTION_ROTATIONS = 1,    /* no X fits the rotations (residual_rot_rad
                                            over AXXB_INCONSISTENT_ROT_RAD): the wrong
                                            mount, or a transform inverted */
    AXXB_CONTRADICTION_TRANSLATIONS = 2, /* the rotations fit, the translations do
                                            not: camera translations in another unit
                                            than the robot's (unknown_scale fits it),
                                            quaternions read w first, or, every rotation
                                            about one axis, the wrong mount; or
                                            translation noise of 6-8% */
    AXXB_CONTRADICTION_OUTLIERS = 3      /* camera poses: the gate rejected more samples
                                            than it accepted (since the stream's last
                                            change), and the X of those it accepted is
                                            not claimed */
} axxb_contradiction;

/* A sentence for every status, e.g. "input contains NaN or infinity". Static storage;
 * unknown values give "unknown status". Never NULL. A library built with
 * -DAXXB_NO_STATUS_SENTENCES returns axxb_status_name's token instead ("unknown" for
 * unknown values): a firmware with no stdio to print them saves the sentences' 1.1 KB
 * (embedded/embedded.mk builds the Cortex-M4F so). */
const char *axxb_strerror(axxb_status s);

/* A lower-case token for every status, as the CLI prints it: "ok", "nonfinite",
 * "degenerate_pair", "too_few_motions", ... Static storage, never NULL. */
const char *axxb_status_name(axxb_status s);

/* ---------------------------------------------------------------------------------
 * Rigid transforms
 * ------------------------------------------------------------------------------- */
typedef struct {
    double m[4][4]; /* row-major; m[0..2][0..2] rotation, m[0..2][3] translation */
} axxb_tf;

/* Default tolerances of axxb_tf_check and axxb_tf_from_quat (see there). */
#define AXXB_DEFAULT_ORTHONORMAL_TOL 1e-6
#define AXXB_DEFAULT_QUATERNION_TOL 1e-6

/* T <- identity. Cannot fail. */
void axxb_tf_identity(axxb_tf *T);

/* T_a_c <- T_a_b * T_b_c. T_a_c may alias either input. Inputs must be rigid. */
void axxb_tf_mul(axxb_tf *T_a_c, const axxb_tf *T_a_b, const axxb_tf *T_b_c);

/* T_b_a <- T_a_b^-1 = [R^T, -R^T t]. Exact for rigid inputs (no general inversion). */
void axxb_tf_inv(axxb_tf *T_b_a, const axxb_tf *T_a_b);

/* p_a[3] <- T_a_b * p_b[3] (a point, so the translation applies). */
void axxb_tf_apply(double p_a[3], const axxb_tf *T_a_b, const double p_b[3]);

/* The largest translation coordinate accepted, in magnitude, in any unit: the
 * estimators keep sums of squares of translations, which a coordinate past 1e154
 * overflows (one sample at 1e155 made every later solve of a stream fail), and the
 * fused gate keeps its noise scales, differences of lengths among them, as float,
 * whose range ends at 3.4e38 (at 1e50 its decisions changed). No length in any unit
 * comes near 1e30: 1e30 nanometres is 1e21 metres. At the other end, the gate needs
 * the translation noise above float's smallest normal number, 1.2e-38 in the
 * stream's unit: metres to nanometres are far inside, 1e-50 m is not (every sample
 * was rejected). */
#define AXXB_MAX_COORDINATE 1e30

/* Is T a rigid transform? Checks, in this order: every entry finite
 * (AXXB_ERR_NONFINITE); translation coordinates within +-AXXB_MAX_COORDINATE
 * (AXXB_ERR_TOO_LARGE); bottom row exactly 0 0 0 1 (AXXB_ERR_NOT_RIGID); rotation
 * block not ~0, Frobenius norm below 1e-3 (AXXB_ERR_ZERO_ROTATION); every entry of
 * R^T R - I within orthonormal_tol (AXXB_ERR_NOT_ORTHONORMAL); det R > 0
 * (AXXB_ERR_REFLECTION). orthonormal_tol must be in [0, 0.1]. */
axxb_status axxb_tf_check(const axxb_tf *T, double orthonormal_tol);

/* T <- (t[3], q[4] = qx qy qz qw). A quaternion whose norm is within quaternion_tol
 * (>= 0) of 1 is normalised first; farther off, or zero, gives
 * AXXB_ERR_NOT_UNIT_QUATERNION; a NaN or infinity in t or q gives AXXB_ERR_NONFINITE.
 * T is untouched on error. q and -q give the same T. A tolerance of 1 or more admits
 * quaternions of any length, and one longer than 1e154 or shorter than 1e-154 gives
 * a T that is no rigid transform (its squares overflow or underflow; the Cortex-M4F
 * build has no room for the rescaling): keep quaternion_tol under 1. */
axxb_status axxb_tf_from_quat(axxb_tf *T, const double t[3], const double q[4],
                              double quaternion_tol);

/* t[3], q[4] <- T, with qw >= 0; for half turns (qw = 0) the first nonzero of qx, qy,
 * qz is positive, so the sign is always unique. T must be rigid. */
void axxb_tf_to_quat(double t[3], double q[4], const axxb_tf *T);

/* The longest rotation vector axxb_tf_from_rvec takes, radians. Its angle counts only
 * modulo 2 pi, and the rounding of |rvec| is lost to that: at 1e6 rad an ulp is
 * 1.2e-10 rad, at 1e9 it is 1.2e-7, the order of AXXB_DEFAULT_ORTHONORMAL_TOL, and
 * past 1e16 the angle is noise. Rotation vectors from solvePnP, Rodrigues or a robot
 * controller are at most pi or a few turns long: one this long is garbage, not a
 * rotation. */
#define AXXB_MAX_ROTATION_VECTOR 1e6

/* T <- (t[3], rvec[3]): rotation by |rvec| radians about rvec/|rvec| (Rodrigues),
 * exact near 0. A NaN or infinity in t or rvec gives AXXB_ERR_NONFINITE, |rvec| over
 * AXXB_MAX_ROTATION_VECTOR AXXB_ERR_LONG_ROTATION_VECTOR; T is untouched on error. */
axxb_status axxb_tf_from_rvec(axxb_tf *T, const double t[3], const double rvec[3]);

/* t[3], rvec[3] <- T, with |rvec| in [0, pi]; accurate to ~1e-15 rad over the whole
 * range, including 0 and pi (where the axis sign is arbitrary). T must be rigid. */
void axxb_tf_to_rvec(double t[3], double rvec[3], const axxb_tf *T);

/* The rotation angle of T in [0, pi], accurate near 0 and near pi. */
double axxb_tf_rotation_angle(const axxb_tf *T);

/* The difference between two rigid transforms: *rot_rad <- angle of Ra^T Rb,
 * *trans <- |ta - tb|. */
void axxb_tf_distance(double *rot_rad, double *trans, const axxb_tf *Ta,
                      const axxb_tf *Tb);

/* ---------------------------------------------------------------------------------
 * The calibrator
 * ------------------------------------------------------------------------------- */
typedef enum {
    AXXB_EYE_IN_HAND = 0, /* camera on the gripper; X = T_gripper_camera */
    AXXB_EYE_TO_HAND = 1  /* camera fixed, target on the gripper; X = T_base_camera */
} axxb_mount;

typedef enum {
    /* The seed's Algorithm I: motions selected by the alpha/beta/d rules, each
     * accepted motion A'' solved with the previous one A' by Eq. (7). */
    AXXB_MODE_PAPER = 0,
    /* The seed's "traditional method": Eq. (7) on consecutive motions, no selection.
     * The thresholds and the search cap are ignored. */
    AXXB_MODE_TRADITIONAL = 1,
    /* The default. Every sample that passes the outlier gate enters fixed-size
     * sufficient statistics equal to the all-pairs cost (docs/design/fused-study), and
     * the estimate is their joint optimum, with a covariance, solved again whenever
     * they change. The gate tests each sample's motions to keyframes (earlier samples
     * at least fused_keyframe_rotation_rad apart, up to AXXB_RING_CAP of them: four of
     * those in the statistics, in turn round the ring, and every pending one) on the
     * screw invariants, and the sample against the last ok estimate, both against
     * robust running noise scales; samples it cannot test yet wait in the ring as
     * pending until later samples verify them (the first few, which come before the
     * noise scales can be trusted, are judged against each other once they can: a
     * batch of 6 or more poses that rotate by fused_min_rotation_rad between them is
     * verified whole at a ring of 12 or more). Rule 2 (fused_min_rotation_rad) and
     * rule 3 (max_translation_m) choose the motions the gate tests; rule 1 is replaced
     * by the degeneracy test on the accumulated rotations. min_axis_angle_rad,
     * min_rotation_rad and the search cap are ignored. */
    AXXB_MODE_FUSED = 2
} axxb_mode;

/* What the T_camera_target argument of axxb_push holds. */
typedef enum {
    /* The default: the camera's absolute pose of sample k, T_camera_target(k). */
    AXXB_CAMERA_POSES = 0,
    /* The camera motion from sample k-1 to sample k, B_k = T_camera(k-1)_camera(k)
     * = P_{k-1}^-1 P_k (P = T_camera_target^-1), as a visual-odometry front end reports
     * it; the first sample's is ignored. The calibrator composes them into camera
     * poses, P_k = P_{k-1} B_k from P_1 = I (the seed's motion synthesis; the target
     * frame is then the first sample's camera frame), and everything downstream is as
     * with poses. A chain of motions breaks at a sample axxb_push refuses: the motion
     * into the next valid sample starts from a pose never seen, so that sample starts a
     * new chain, as the first one does (its motion ignored), and
     * axxb_estimate.chain_restarts counts it. paper and traditional: the selection's
     * search restarts from that sample (the last selected motion is kept: motions do
     * not depend on the chain's frame). fused: the statistics hold one target frame
     * (and a visual odometry that lost track comes back with a new scale too), so the
     * statistics and the gate start again; the estimate made before stays until the
     * new chain makes one.
     * Limitation (fused): the composed poses carry the motions' noise summed, a random
     * walk, and the statistics treat each pose's noise as its own; so the sigmas are
     * too small for long noisy chains (measured, 1 mrad / 1 mm a motion: the error
     * 2-9 sigmas after 100-500 motions, 15-24 after 600-1000), and the drift at last
     * passes the rotation residual of `inconsistent` (there after 30-40 thousand such
     * motions). Odometry that corrects its drift (loop closure, mapping) keeps the
     * composed poses absolute, and the model right. Otherwise break the chain
     * (axxb_chain_break) before the drift grows past the camera's noise, or read the
     * sigmas as lower bounds. */
    AXXB_CAMERA_MOTIONS = 1
} axxb_camera_input;

typedef struct {
    axxb_mount mount;          /* default AXXB_EYE_IN_HAND */
    axxb_mode mode;            /* default AXXB_MODE_FUSED */
    /* Rule 1 (alpha): angle between the candidate's rotation axis and the previous
     * selected motion's axis, radians in [0, pi/2]. Axes are lines: an angle phi and
     * pi - phi count the same. Default 30 deg. */
    double min_axis_angle_rad;
    /* Rule 2 (beta): the candidate's rotation angle, radians in [0, pi]. Default 30 deg. */
    double min_rotation_rad;
    /* Rule 3 (d): the norm of the robot motion's translation |t_a|, > 0, in the stream's
     * length unit. Default 2.0 (m): eye-to-hand motions carry the lever arm of the
     * gripper about the base, which passes 1 m on ordinary cells. */
    double max_translation_m;
    /* Inputs whose rotation blocks are farther than this from orthonormal are rejected
     * (axxb_tf_check); those within it are re-orthonormalised. [0, 0.1]. Default 1e-6.
     * 0 refuses any rotation with an entry of R^T R - I not exactly 0: nearly every
     * computed one (300 of 300 made by axxb_tf_from_rvec and axxb_tf_mul). */
    double orthonormal_tol;
    /* A pair is degenerate when the rotation block of Eq. (7) (18 x 9) has sigma_8
     * below this times its largest possible value, 2 sqrt 2 (sigma_9 ~ 0 always:
     * vec(Rx) spans the null space). Small for parallel axes and for small rotations.
     * In [1e-7, 1): the measure is computed to ~1e-8, so smaller thresholds would pass
     * pairs that are degenerate to rounding. Default 1e-6. */
    double min_pair_conditioning;
    /* Fused mode. A sample becomes a keyframe when its rotation from the newest
     * keyframe reaches this, radians in (0, pi]. Default 5 deg: at the ring's default
     * 32 keyframes, the last ~160 deg of rotation. */
    double fused_keyframe_rotation_rad;
    /* Fused mode: rule 2 for the gate's motions, radians in [0, pi]: below it a
     * motion's axis and pitch are mostly noise, so the screw test skips it. Default
     * 10 deg. */
    double fused_min_rotation_rad;
    /* Fused mode: a test fails beyond this many robust standard deviations of its
     * running noise scale, in [AXXB_GATE_SIGMAS_MIN, AXXB_GATE_SIGMAS_MAX] = [3, 100],
     * or 0 to switch the gate off (every sample is accepted at once, as a batch solver
     * would). Default 4: 3 costs accuracy on clean streams (design study, Finding 3).
     * The price on clean data, measured on docs/FUSED.md's Gaussian streams (50 a
     * mount): at 4, 0.3-0.4% of the samples are rejected (the residual test's two
     * 3-dof norms each pass 4 sigma in 0.1% of samples); at 3, 6-9%; at 5, 0-0.02%.
     * Why not below 3: the scales learn from the values the tests pass only (so that a
     * run of outliers cannot widen them), which a narrow gate truncates; the scales
     * then shrink with every sample, and a clean stream was 33% rejected at 2.5 and
     * 80-99% at 1-2, ending `inconsistent`. While the estimate is reported ok, the
     * residual test's limits also allow this many of its own sigmas (its error where
     * the sample lies, in quadrature with the noise, up to twice the noise limits): an
     * early estimate from a weakly exciting start fits its samples to the noise and
     * predicts the next ones worse (AXXB_NO_MODEL_ALLOWANCE). A noise-free stream's
     * early estimate can be off by far more than that (2000x its residual scale at
     * camera rate), and the samples after it are rejected until the watch calls a
     * change on them. */
    double fused_gate_sigmas;
    /* (The four 4-byte fields are kept together: the struct has no padding, so two
     * configs with the same fields are the same bytes, and so are calibrators.)
     * Paper mode: samples searched for one motion, >= 1. When a search from the
     * reference sample has looked at this many samples without a motion that passes
     * the rules, the reference moves to the current sample and the search starts again
     * from there; the previous selected motion (for rule 1) is kept. Default 300: at
     * 30 Hz, ten seconds of slow motion before giving up on a reference. */
    uint32_t search_cap;
    /* Fused mode: nonzero runs the joint Gauss-Newton refinement on (rotation, tx,
     * ty) after the separable solve (three steps, fixed work); 0 stops at the
     * separable solution. Default 1: it is the exact joint optimum, and on the
     * benchmark it lowers the median rotation error (docs/FUSED.md). */
    int fused_refine;
    /* Camera input form, default AXXB_CAMERA_POSES (see axxb_camera_input). */
    axxb_camera_input camera_input;
    /* 1 (0 or 1 only: any other value is refused, as a field left uninitialised
     * would be): the camera translations are known only up to one unknown global scale
     * (structure from motion, monocular visual odometry), estimated with X as
     * axxb_estimate.scale. Rotations are unaffected. paper and traditional: each pair
     * by the seed's Algorithm II (rotation from the rotation rows of Eq. (7) alone,
     * then (tx, scale) by least squares). fused: the scale is one more unknown of the
     * translation solve, the joint refinement and the covariance; the gate's screw test
     * compares rotation angles only (a pitch k . t in camera units cannot be compared
     * with the robot's before the scale is known, and comparing it at the current
     * estimate would let an early wrong scale confirm itself); translation outliers
     * are left to the residual test, which uses the estimated scale, and which tests
     * the samples the statistics took before it could (once at the first estimate from
     * 20 of them, once when its scales are trusted): those still in the ring, so an
     * outlier among the first samples of a stream that is ok only after 32 more stays
     * (a smooth start, the camera 1 m off at the second sample: the scale came out
     * 36% off; one of 40 samples, ok only at the last, 2.0 times the clean one).
     * Keeping such keyframes in the ring until then was tried: it made 30
     * odometry streams of docs/SCALE.md move, one 32 mm worse. With
     * AXXB_CAMERA_MOTIONS a motion that is off moves every later composed pose, and
     * one while the residual scales learn (samples 20-28 or so) is taken into the
     * scale: 50-sample streams of scale 3, a motion 1 m off at sample 10 or 25, ended
     * ok with the scale 3.56-4.87 and sigma_scale 0.15-0.30 (later ones are rejected;
     * known scale: inconsistent). Only fused mode
     * can tell that the camera translations do not excite the scale (AXXB_ERR_NO_SCALE,
     * against the residuals' noise); a pair has no noise to judge by, so paper and
     * traditional modes solve a scale from whatever translations the camera has, noise
     * too (motions that turn about the camera centre gave 0.466 for 0.5). Default 0. */
    int unknown_scale;
} axxb_config;

/* What one valid sample did. */
typedef enum {
    AXXB_OUTCOME_REFERENCE = 0,          /* first sample: the reference of the first search */
    AXXB_OUTCOME_FIRST_MOTION = 1,       /* motion accepted; it is A', nothing to pair yet */
    AXXB_OUTCOME_CALIBRATED = 2,         /* motion accepted and a new calibration made */
    AXXB_OUTCOME_DEGENERATE = 3,         /* motion accepted but the pair was degenerate:
                                            no calibration (result.solve_status says why) */
    AXXB_OUTCOME_REJECT_ROTATION = 4,    /* rule 2: rotation angle below beta */
    AXXB_OUTCOME_REJECT_TRANSLATION = 5, /* rule 3: |t_a| above d */
    AXXB_OUTCOME_REJECT_AXIS = 6,        /* rule 1: axis too close to the previous axis */
    AXXB_OUTCOME_ACCUMULATED = 7,        /* fused mode: the sample entered the statistics
                                            but made no new calibration: the solve was
                                            not due yet (see axxb_refresh), or the data
                                            do not determine all of X yet (CALIBRATED:
                                            solved again and determined) */
    AXXB_OUTCOME_PENDING = 8,            /* fused mode: no motion of the sample could be
                                            tested yet; it waits in the keyframe ring and
                                            enters the statistics once later samples
                                            verify it */
    AXXB_OUTCOME_REJECT_SCREW = 9,       /* fused mode: outlier, its motions break the
                                            screw invariants (rotation angle, pitch) */
    AXXB_OUTCOME_REJECT_RESIDUAL = 10,   /* fused mode: outlier, the sample disagrees
                                            with the current estimate */
    AXXB_OUTCOME_REPEAT = 11             /* fused mode: the previous valid sample again,
                                            bit for bit (both poses; with camera
                                            motions, the composed camera pose), as a
                                            logger holding its last value writes it:
                                            no new measurement, and nothing changes
                                            but the sample count. k copies in the
                                            statistics would shrink the sigmas by
                                            sqrt(k), and residual scales learnt on
                                            copies of the few samples that fixed X
                                            rejected every later one (a stream of
                                            stations written 10 times each ended
                                            inconsistent) */
} axxb_outcome;
#define AXXB_OUTCOME_COUNT 12

/* "reference", "first_motion", "calibrated", "degenerate", "reject_rotation",
 * "reject_translation", "reject_axis", "accumulated", "pending", "reject_screw",
 * "reject_residual", "repeat". Static, never NULL. */
const char *axxb_outcome_name(axxb_outcome o);

typedef struct {
    axxb_status status;       /* AXXB_OK when X is fully determined by the data;
                                 otherwise why not: AXXB_ERR_TOO_FEW_MOTIONS (X is the
                                 identity placeholder, not an estimate), or in fused
                                 mode AXXB_ERR_NO_AXIS_TRANSLATION /
                                 _PARALLEL_AXES / _NO_ROTATION (X holds the
                                 determined part, see there) / _NO_MOTION /
                                 _INCONSISTENT (X is no estimate then: with
                                 contradiction ROTATIONS it holds the X of an
                                 earlier solve, or the identity; with
                                 TRANSLATIONS or OUTLIERS, the fit the data
                                 contradict), or
                                 with unknown_scale AXXB_ERR_NO_SCALE (X holds the
                                 rotation; its translation is not determined: the
                                 last determined one, or 0; paper and
                                 traditional report it only before their first
                                 calibration, after which a pair that leaves the
                                 scale free is only a degenerate outcome).
                                 With unknown_scale, AXXB_ERR_PARALLEL_AXES's X holds
                                 the rotation's determined part only (translation as
                                 for NO_SCALE): the scale is not solved for then */
    axxb_tf X;                /* T_gripper_camera or T_base_camera, by mount */
    uint64_t sample;          /* 1-based index of the valid sample that made it */
    uint64_t calibrations;    /* calibrations made since init/reset: X's whose
                                 status was AXXB_OK as reported (in fused mode not
                                 the solves the gate's counts overrule, see
                                 AXXB_ERR_INCONSISTENT) */
    /* How well the pair's two motions agree with X: the larger, over both motions,
     * of the angle of (A X)^-1 (X B) and the norm of its translation. */
    double residual_rot_rad;
    double residual_trans_m;
    double pair_conditioning; /* sigma_8 / (2 sqrt 2) of the pair's rotation block;
                                 0 in fused mode */
    /* Fused mode (0 in the others): covariance of X in the tangent space
     * X = (exp([phi]x) R, t + dt), order (phi, dt), radians and metres; zero unless
     * status is AXXB_OK. sigma_rot_rad = sqrt(tr of the rotation block) is the
     * predicted RMS rotation error angle, sigma_trans_m the predicted RMS translation
     * error norm (infinite unless status is AXXB_OK, but 0 before the first solve).
     * Three samples alone (gate off) give AXXB_OK with both sigmas and the covariance's
     * diagonal infinite: they fit X exactly, and no residual is left to measure the
     * noise. The sigmas are estimated from the residuals, 3n - 9 translation degrees of
     * freedom: from few samples they scatter (relative sd ~ 1 / sqrt(2 (3n - 9))).
     * They assume the rotation and translation noise of a pose independent: eye-in-hand,
     * the robot's rotation noise also moves the translations through the
     * camera-to-target distance, and where that rivals the translation noise the
     * rotation sigma is low (1.17x at 1 mrad / 1 mm a pose, 1.5x at 1 mrad / 10 um).
     * In fused mode residual_rot_rad and residual_trans_m are the residual scales per
     * component over all samples; with AXXB_ERR_NO_MOTION residual_rot_rad is the one
     * its rotations were judged against (before any rotation is solved), with
     * _PARALLEL_AXES and _NO_ROTATION the one at the X reported (within a few percent
     * of it), and residual_trans_m is infinite where no translation was solved. */
    double cov[6][6];
    double sigma_rot_rad;
    double sigma_trans_m;
    double unobservable_axis[3]; /* AXXB_ERR_PARALLEL_AXES, _NO_AXIS_TRANSLATION: the unit
                                    axis, in the frame of X's rotation output; 0
                                    otherwise */
    /* Fused mode: the consistency residual, medians over the motions from the newest
     * keyframe in the statistics to every other one in the ring, of the angle and of
     * the translation norm of (A X)^-1 (X B) at this X (0 with fewer than two such
     * keyframes, and in the other modes). */
    double consistency_rot_rad;
    double consistency_trans_m;
    /* Fused mode: samples in the statistics, and the gate's counts since init/reset,
     * across chain restarts (all 0 in the other modes). */
    uint64_t samples_accepted;
    uint64_t rejected_screw;     /* outcomes AXXB_OUTCOME_REJECT_SCREW */
    uint64_t rejected_residual;  /* outcomes AXXB_OUTCOME_REJECT_RESIDUAL */
    uint64_t keyframes_evicted;  /* keyframes later samples voted out (most tests
                                    failed, or the last three; or, leaving a full
                                    ring, most of two to four fresh motions to the
                                    newest keyframes), or that failed the residual
                                    test when it looked back (at the first estimate
                                    from 20 samples, against their own residuals'
                                    median, and once its scales were trusted) */
    uint64_t pending_dropped;    /* pending samples pushed out of the ring unverified */
    uint64_t stats_restarts;     /* times the statistics contradicted AX = XB
                                    (AXXB_ERR_INCONSISTENT, rotations over 10x the
                                    gate's noise) and were summed again from the
                                    ring's 8 or more keyframes in them alone, the
                                    samples that had left the ring dropped, good ones
                                    too (outliers let in while the gate's scales
                                    learnt; a wrong mount restarts too, about once
                                    a ring, and stays inconsistent). Gate on, ring
                                    capacity 8 or more; at most once the statistics
                                    hold twice what a restart keeps. A push's outcome
                                    says what its sample did before a restart */
    /* unknown_scale: the camera's length unit per metre, camera translations = scale x
     * metric translations (divide the camera's by it to get metres): a stream made by
     * axxb-sim --scale L has scale L. 0 unless status is AXXB_OK; then 1 when the
     * scale is known. sigma_scale: its 1-sigma, from the covariance (fused mode; first order
     * in 1/scale, which is the unknown the solve is linear in); 0 in the other modes
     * and when the scale is known. */
    double scale;
    double sigma_scale;
    uint64_t chain_restarts;     /* AXXB_CAMERA_MOTIONS: chains broken by a refused
                                    sample (see axxb_camera_input) */
    /* Fused mode, camera poses: times the stream changed under the calibrator (the
     * change watch, below axxb_calib), and of those, the times X no longer held for
     * the samples after the change. A change is called when AXXB_WATCH_CAP samples
     * the gate rejected in a row by far (a gate 3 times as wide would reject them too;
     * or, once 32 or more samples in a row were rejected, most of them by the residual
     * test at twice its limits or more, rejected so: a shift of a few noise widths with
     * no turn, never rejected by far; none accepted between them; each at least
     * fused_keyframe_rotation_rad from the one before) agree with one another on the screw test, three of their motions
     * passed and none failed: the target moved, or the camera on its mount, or the
     * robot's base frame was set anew. A rejected sample that fails against two or
     * more of the watched samples, once they confirmed one another, and agrees with
     * none, is an outlier and left out; one that agrees with some and fails only ones
     * no test had joined to the others leaves those out. The statistics and the gate then start again
     * from the watched samples (the rejected ones between them, closer than that
     * rotation, are not taken back), and the estimate goes back to
     * AXXB_ERR_TOO_FEW_MOTIONS, the identity placeholder, its counts kept, until they
     * make one: its sigmas say how well the samples since determine X. x_changes
     * counts the changes whose watched samples the X held then did not fit (through
     * it, they do not see the target at one pose: the median disagreement of two of
     * them beyond sqrt 2 x fused_gate_sigmas / 1.538 times the residual test's noise
     * scales, or, before the gate has any, 1.538 times the fit's residual scales,
     * residual_*: an RMS, which outliers the fit took in inflate); a change of X too
     * small for four samples to tell counts as none. An X
     * is not kept across a change on their word: on real streams whose noise let a
     * moved camera pass for a moved target, a kept X was reported ok 5-10 deg off.
     * Without the watch, a changed stream was rejected sample after sample, the old X
     * reported ok until the rejections outnumbered the samples accepted before the
     * change. A change is called only while the estimate is reported ok from 50
     * samples or more (a wrong mount, whose runs of neighbouring samples agree, looks
     * like a change at the end of a run), and at ring capacity 8 or more. Left out of
     * builds with AXXB_NO_CHANGE_WATCH (then stream_changes, x_changes and
     * segment_start stay 0). */
    uint64_t stream_changes;
    uint64_t x_changes;
    /* The 1-based index (axxb_result.sample) of the first sample of the stream since
     * the last change, the oldest of the watched samples; 0 before any change (the
     * stream is one from its first sample). A batch refinement (axxb_refine_batch) of
     * such a stream takes the samples from there on: its model has one X and one Y. */
    uint64_t segment_start;
    axxb_contradiction contradiction; /* AXXB_ERR_INCONSISTENT: which data contradict
                                         AX = XB; AXXB_CONTRADICTION_NONE otherwise */
} axxb_estimate;

typedef struct {
    uint64_t sample;            /* 1-based index of this sample among valid samples */
    axxb_outcome outcome;       /* what it did */
    int search_restarted;       /* nonzero when this sample was rejected and the search
                                   cap was reached: it is the new reference */
    int calibrated;             /* nonzero exactly when this push made a new calibration
                                   (estimate.calibrations went up), which is never
                                   with an estimate status but AXXB_OK: outcome
                                   AXXB_OUTCOME_CALIBRATED, or in fused mode a
                                   sample that waits or was rejected while the
                                   solve it set off, of earlier samples it
                                   verified, made one */
    axxb_status solve_status;   /* AXXB_OK, or the reason of AXXB_OUTCOME_DEGENERATE */
    /* Paper and traditional modes: the candidate motion A from the reference to this
     * sample (0 for REFERENCE; always 0 in fused mode, which has no single one). */
    double rotation_rad;        /* its angle */
    double translation_m;       /* |t_a| */
    double axis_angle_rad;      /* angle to the previous selected motion's axis, or 0 */
    axxb_estimate estimate;     /* the current estimate after this sample */
} axxb_result;

/* The types below are public only so that the caller can allocate axxb_calib and
 * sizeof() is known at compile time. Their fields are private and may change between
 * versions; touch them only through the functions of this header.
 *
 * Saving a calibrator (to NVRAM, across a reboot): its bytes, copied out and back,
 * make a calibrator that goes on bit for bit as the original would have, but only
 * within one build of the library: the same version, AXXB_RING_CAP and
 * AXXB_NO_CHANGE_WATCH. Nothing checks that for you (the magic word axxb_init writes
 * is the same in every build): bytes from another build are misread, or crash. Store
 * AXXB_VERSION_STRING, axxb_ring_capacity() and sizeof(axxb_calib) with them and
 * compare before copying them back (the Python package's pickle does). After
 * axxb_reset, the bytes are not those of a fresh axxb_init (buffers no longer in use
 * keep their contents), though it behaves exactly as one. */

/* A rigid motion in compact form: rotation R and translation t (12 doubles). */
typedef struct {
    double R[3][3];
    double t[3];
} axxb_rt;

/* A keyframe of the fused mode: the sample (Q, P) and the gate's votes on it. */
typedef struct {
    axxb_rt Q, P;
    uint32_t tests;   /* screw tests from later accepted samples and keyframes */
    uint32_t passes;  /* of which passed */
    uint16_t in_stats; /* nonzero once its sample is in the statistics */
    uint16_t failed_in_row; /* of the latest tests, how many failed in a row (gate.c) */
} axxb_keyframe;

/* The keyframe ring: up to AXXB_RING_CAP keyframes, oldest first. */
typedef struct {
    axxb_keyframe kf[AXXB_RING_CAP];
    uint32_t size;
} axxb_ring;

/* A running robust noise scale: the newest values of one gate quantity (float: a
 * median needs no more), in arrival order and sorted. */
#define AXXB_GATE_BUF 64 /* at most 256: a slot is a byte */
typedef struct {
    float sorted[AXXB_GATE_BUF];  /* the values, ascending */
    uint8_t slot[AXXB_GATE_BUF];  /* slot[i]: sorted[i]'s place in arrival order, a
                                     ring (a byte, not the value again: 192 bytes less
                                     a scale, which the change watch spends) */
    uint32_t n;    /* values held, <= AXXB_GATE_BUF */
    uint32_t next; /* arrival slot the next value takes (the oldest's, once full) */
} axxb_median_buf;

/* The fused mode's outlier gate (gate.c). */
typedef struct {
    axxb_ring ring;
    axxb_median_buf angle_gap;  /* |theta_a - theta_b| of rule-passing motions */
    axxb_median_buf pitch_gap;  /* |k_a . t_a - k_b . t_b| */
    axxb_median_buf resid_rot;  /* a sample's rotation residual against the estimate */
    axxb_median_buf resid_trans; /* and its translation residual */
    uint64_t rejected_screw, rejected_residual, keyframes_evicted, pending_dropped;
    uint32_t rotated;    /* nonzero once a motion has passed rules 2 and 3 */
    uint32_t retro_done; /* what was judged again once its scales were trusted
                            (bits, gate.c) */
    uint32_t turn;       /* where in the ring the next screw test starts (gate.c) */
    uint32_t far;        /* how far the last sample pushed was rejected: bits
                            AXXB__REJECT_FAR, AXXB__REJECT_WIDE (gate.c) */
} axxb_gate;

/* The fused mode's change watch (change.c): the latest samples the gate rejected in a
 * row, oldest first, while they agree with one another. */
#define AXXB_WATCH_CAP 4
typedef struct {
    axxb_rt Q[AXXB_WATCH_CAP], P[AXXB_WATCH_CAP];
    uint64_t first;                     /* the oldest one's index (axxb_result.sample) */
    uint32_t step[AXXB_WATCH_CAP - 1];  /* index of each but the oldest less the one's
                                           before it (saturating at 2^32 - 1: then
                                           segment_start is too early by the rest) */
    uint8_t passed[AXXB_WATCH_CAP]; /* bit i of passed[j]: the screw test of the motion
                                       from watched sample i to j passed */
    uint32_t size;
    uint16_t run;      /* samples the gate rejected since it last accepted one, */
    uint16_t run_wide; /* of which by twice the residual test's limits or more
                          (both halved at 2^16 - 1: their ratio is what counts) */
} axxb_change_watch;

/* Motion-selection state (Algorithm I). */
typedef struct {
    int state;              /* no reference / searching A' / searching A'' */
    axxb_rt Q_ref, P_ref;   /* the reference sample the candidate motion starts at */
    axxb_rt A_prev, B_prev; /* the previous selected motion A', B' */
    double axis_prev[3];    /* unit axis of A_prev, or 0 when it has no rotation */
    uint32_t searched;      /* samples looked at since the reference */
} axxb_selector;

/* Least-squares workspace: column-major system, right-hand side, eigenvalues and
 * back-end scratch, sized for the largest system solved (24 x 12). */
typedef struct {
    double a[24 * 12];
    double b[24];
    double s[12];
    double work[256];
    int32_t iwork[12];
} axxb_lsq_ws;

/* The fused estimator's sufficient statistics (fuse.c; docs/design/fused-study). */
typedef struct {
    double n;             /* samples added */
    double K[9][9];       /* sum Rq (x) Rct^T: K vec(Rx) = sum vec(Z_i) (row-major vec) */
    double SRq[3][3];     /* sum Rq */
    double Stc[3];        /* sum tct */
    double Srtq[3];       /* sum Rq^T tq' */
    double G[3][3][3];    /* G[a][b][c] = sum Rq[a][b] tct[c] */
    double Stq[3];        /* sum tq' */
    double Ttc, Ttq;      /* sum |tct|^2, sum |tq'|^2 */
    double Xct[3][3];     /* sum (Rq^T tq') tct^T */
    double Tcc[3][3];     /* sum tct tct^T */
    double tq0[3];        /* the first sample's tq (tq' = tq - tq0); 0 while n == 0 */
} axxb_fuse_stats;

/* The calibrator. Allocate it anywhere (static, stack, arena); initialise it with
 * axxb_init. */
typedef struct {
    uint32_t magic; /* set by axxb_init; checked by every call */
    /* fused mode: that solve's sigma_rot_rad (0 when it had none), which the gate's
     * residual test allows for (gate.c, residual_ok); a float, in what was padding */
    float model_sigma_rot;
    axxb_config cfg;
    uint64_t samples; /* valid samples pushed since init/reset */
    axxb_selector sel;
    axxb_gate gate;
    axxb_lsq_ws ws;
    axxb_fuse_stats fuse;
    axxb_rt X_model, Y; /* fused mode: X and the eliminated Y of the last ok solve,
                           which the gate judges by (calib.c, fused_step) */
    double rho;       /* fused mode: metres per camera unit of that solve (1/scale) */
    axxb_rt P_chain;  /* AXXB_CAMERA_MOTIONS: the last valid sample's composed P */
    uint32_t chain;   /* AXXB_CAMERA_MOTIONS: nonzero while a chain runs */
    uint32_t unsolved; /* fused mode: samples in or out of the statistics since the last
                          solve */
    uint16_t has_last;  /* fused mode: nonzero once last_Q, last_P hold a sample */
    uint16_t has_model; /* fused mode: nonzero while X_model, Y, rho hold an ok solve */
    float model_sigma_trans; /* fused mode: and its sigma_trans_m (0 when none) */
    axxb_rt last_Q, last_P; /* fused mode: the last valid sample's frames, which a
                               repeat (AXXB_OUTCOME_REPEAT) matches bit for bit */
#ifndef AXXB_NO_CHANGE_WATCH
    axxb_change_watch watch; /* fused mode, camera poses (axxb_estimate.stream_changes) */
#endif
    uint64_t rejected_before; /* fused mode: the gate's rejections before the current
                                 stream segment began (reported_status, calib.c) */
    axxb_estimate est;
} axxb_calib;

/* cfg <- defaults (see axxb_config). Cannot fail. */
void axxb_config_default(axxb_config *cfg);

/* Initialise c with a copy of cfg. Returns AXXB_ERR_BAD_CONFIG, and leaves c
 * uninitialised, when a field is out of its documented range or not finite. Any
 * previous content of c (garbage included) is irrelevant.
 *
 * Built with AXXB_NO_CHANGE_WATCH, its symbol is axxb_init_no_change_watch: sizeof
 * (axxb_calib) differs by the watch, no call tells a program which the library has
 * (above), and a program whose header disagrees with its library on it fails to link
 * instead of having axxb_init write past the calibrator it allocated. */
#ifdef AXXB_NO_CHANGE_WATCH
#define axxb_init axxb_init_no_change_watch
#endif
axxb_status axxb_init(axxb_calib *c, const axxb_config *cfg);

/* The AXXB_RING_CAP the library was built with (see there). */
uint32_t axxb_ring_capacity(void);

/* Forget every sample and estimate; keep the config. Afterwards c behaves exactly
 * like a calibrator just initialised with the same config. */
void axxb_reset(axxb_calib *c);

/* Push one sample. On AXXB_OK, *result says what the sample did and carries the
 * current estimate. On an error (bad data: see axxb_tf_check with cfg.orthonormal_tol)
 * nothing in c changes and *result is untouched: the stream goes on as if the sample
 * had never been pushed -- except with AXXB_CAMERA_MOTIONS, where the chain of camera
 * motions breaks (see axxb_camera_input). result may be NULL. T_camera_target is the
 * camera motion B_k with AXXB_CAMERA_MOTIONS. */
axxb_status axxb_push(axxb_calib *c, const axxb_tf *T_base_gripper,
                      const axxb_tf *T_camera_target, axxb_result *result);

/* AXXB_CAMERA_MOTIONS: a sample was lost before it reached the calibrator (a line
 * that did not parse, a frame the odometry dropped), so the next sample's camera
 * motion does not start at the last sample pushed: the chain breaks, exactly as at a
 * sample axxb_push refuses (see axxb_camera_input). Does nothing while no chain runs,
 * or with AXXB_CAMERA_POSES. Cannot fail. */
void axxb_chain_break(axxb_calib *c);

/* Fused mode: solve the statistics now if samples entered or left them since the last
 * solve. A push solves only when it is due: at once while X is not determined, then
 * when the changes since the last solve reach 5% of the samples in the statistics, or
 * 64 samples; so the estimate lags the statistics by at most that, and a camera-rate
 * stream costs a solve (~40 us on a desktop core) every 64 samples instead of every
 * one. Call it at the end of a stream, or whenever an estimate must include every
 * sample pushed (calling it after every push gives a solve per sample). Returns the
 * estimate's status, or AXXB_ERR_SOLVER (the estimate unchanged). No effect in the
 * other modes, whose every push is up to date. The outlier gate judges later samples
 * by the estimate it finds (its residual test), so a stream pushed with refreshes in
 * other places takes other samples in (calling it after every push of a 600-sample
 * stream changed 57 outcomes): for bit-identical runs, refresh at the same samples. */
axxb_status axxb_refresh(axxb_calib *c);

/* *est <- the current estimate. Returns est->status: AXXB_OK when the data determine
 * X; else why not (axxb_estimate.status lists them: AXXB_ERR_TOO_FEW_MOTIONS before
 * any calibration; in fused mode also the statuses of what the data leave
 * undetermined, and AXXB_ERR_INCONSISTENT, which can follow an AXXB_OK when later
 * samples contradict it). */
axxb_status axxb_estimate_get(const axxb_calib *c, axxb_estimate *est);

/* ---- Batch refinement: a whole recording at hand ------------------------------- */

/* What axxb_refine_batch measured. The noise is per axis, one standard deviation, of a
 * model in which every pose has an isotropic rotation error and an isotropic
 * translation error of its own, independent: the robot's rotation error also moves
 * the chain's translation through its lever (the target's position in the gripper
 * frame: eye-in-hand about the camera-to-target distance, eye-to-hand the target's
 * offset on the flange), which is how it is told from the camera's. A lever short
 * against translation noise over rotation noise (a target a few cm off the flange,
 * 1 mrad and 2 mm) leaves the split arbitrary and only the sum of the two measured.
 * The robot's and the camera's translation errors enter a recording of absolute poses
 * alike, so only their sum is measured. A variance the data cannot tell from 0 (exact
 * data, or that split) is reported at its floor, 1e-10 rad or 1e-10 of the camera
 * translations' median. */
typedef struct {
    double robot_rot_rad;
    double camera_rot_rad;
    double trans_m;            /* sqrt(robot^2 + camera^2) */
    uint64_t samples_used;     /* in the final fit */
    uint64_t samples_rejected; /* valid, but their chain residual was beyond the fit's
                                  noise by more than AXXB_BATCH_CHI2 (squared
                                  Mahalanobis norm, 6 degrees of freedom) */
    uint64_t samples_invalid;  /* a pose axxb_tf_check refused (the default tolerance):
                                  left out, as a push would leave it */
    uint64_t samples_repeated; /* the previous valid sample again, bit for bit (as
                                  AXXB_OUTCOME_REPEAT): left out, no new measurement */
    int iterations;            /* Gauss-Newton steps taken */
} axxb_batch_info;

/* chi-square of 6 degrees of freedom at 1 - 1e-4: a good sample is left out of the
 * batch fit once in 10^4 */
#define AXXB_BATCH_CHI2 27.86

/* Refines an AXXB_OK estimate of an online run (est->X the start) by the maximum
 * likelihood of the whole recording: each sample's pose chain (eye-in-hand
 * T_base_gripper X T_camera_target, eye-to-hand T_base_gripper^-1 X T_camera_target)
 * equals one unknown constant transform, under the noise model of axxb_batch_info,
 * whose three variances are estimated with X (Fisher scoring; unit-free: translations
 * in another unit scale X's translation and nothing else). Samples whose chains
 * disagree beyond AXXB_BATCH_CHI2 are left out, so the start must come from the outlier
 * gate (a fused estimate). Cost O(n) a step, at most 30 steps (measured: 3-7 on axxb-sim
 * recordings, 7-22 on the real files of ../shared/data/real); no heap; the
 * arrays are read only.
 *
 * On AXXB_OK, est->X, cov, sigma_rot_rad and sigma_trans_m are the refined X and its
 * covariance (est's tangent space; the fit's information, the constant transform
 * marginalised); every other field stays the online run's. info (may be NULL) says
 * what was measured; on a failure, only the counts of the last pass over the arrays
 * and the steps taken (0 when none was made). Otherwise *est is unchanged, and the
 * status is AXXB_ERR_BAD_CONFIG (est or an array NULL, an unknown mount, est not AXXB_OK or
 * its X no rigid transform),
 * AXXB_ERR_TOO_FEW_MOTIONS (fewer than 50 samples in the fit: the variances measured
 * from fewer are too uncertain for the weighted fit to beat the online estimate) or
 * AXXB_ERR_SOLVER (the fit's system not positive definite, a step not finite, or no
 * convergence in 30 steps: samples swapping in and out of the fit, or data no chain
 * fits). The start must be within a few sigmas: one far off against the noise (30 deg
 * with nanoradians of noise) can leave no sample in the fit, AXXB_ERR_TOO_FEW_MOTIONS.
 *
 * It assumes known scale and absolute camera poses: not for a calibrator with
 * unknown_scale or AXXB_CAMERA_MOTIONS. -DAXXB_NO_BATCH, when building the library,
 * leaves it out (the firmware builds of embedded/: a controller calibrates online and
 * holds no recording). */
axxb_status axxb_refine_batch(axxb_estimate *est, axxb_mount mount,
                              const axxb_tf *T_base_gripper, const axxb_tf *T_camera_target,
                              size_t n, axxb_batch_info *info);

#ifdef __cplusplus
}
#endif

#endif /* AXXB_H */
