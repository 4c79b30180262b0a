/* testutil.h -- what the Check suites share: a small seeded generator (it prints its
 * seed, never reads a clock), random rigid motions, and comparisons. */
#ifndef AXXB_TESTUTIL_H
#define AXXB_TESTUTIL_H

#include <check.h>
#include <signal.h>
#include <stdint.h>

#include "axxb.h"

/* xorshift64* state; the suites seed it with tu_seed() from AXXB_TEST_SEED or a fixed
 * default, and print the seed so a failure can be replayed. */
typedef struct {
    uint64_t s;
} tu_rng;

uint64_t tu_seed(const char *suite);
void tu_rng_init(tu_rng *g, uint64_t seed);
double tu_uniform(tu_rng *g, double lo, double hi);
double tu_gauss(tu_rng *g);
/* A unit vector, uniform on the sphere. */
void tu_unit3(tu_rng *g, double u[3]);
/* A rigid transform with rotation angle in [min_angle, max_angle] about a uniform
 * axis and translation uniform in a cube of half-size half_t. */
void tu_random_tf(tu_rng *g, axxb_tf *T, double min_angle, double max_angle, double half_t);
/* max |A_ij - B_ij| over the 4x4 entries */
double tu_tf_maxdiff(const axxb_tf *A, const axxb_tf *B);

/* A consistent sample for the true X: eye-in-hand, W = T_base_target fixed and
 * T_camera_target = (T_base_gripper X)^-1 W; eye-to-hand, W = T_gripper_target fixed and
 * T_camera_target = X^-1 T_base_gripper W. */
void tu_camera_pose(axxb_tf *T_camera_target, axxb_mount mount, const axxb_tf *X,
                    const axxb_tf *W, const axxb_tf *T_base_gripper);
/* Rotation error angle and translation error norm between two transforms. */
void tu_tf_error(const axxb_tf *A, const axxb_tf *B, double *rot, double *trans);
/* Rotation of angle about a unit axis, with translation t (NULL for zero). */
void tu_tf_axis_angle(axxb_tf *T, const double axis[3], double angle, const double t[3]);

/* The benchmark's streams (issue 3, docs/design/fused-study): a smooth robot
 * trajectory about a tool-down pose, each axis of the rotation vector and of the
 * position a sum of three sinusoids of 0.5-2.5 cycles over the n samples (about
 * +-rot_amp rad, +-pos_amp m); consistent camera poses for a random X and W; then
 * per-axis Gaussian noise, rotations right-multiplied by exp(noise). n <= TU_MAX_N. */
#define TU_MAX_N 400
typedef struct {
    int n;
    axxb_mount mount;
    axxb_tf X, W;
    axxb_tf T_bg[TU_MAX_N], T_ct[TU_MAX_N];
} tu_stream;
void tu_smooth_stream(tu_rng *g, tu_stream *s, axxb_mount mount, int n, double rot_amp,
                      double pos_amp);
/* Robot poses scattered with large rotations (every consecutive motion informative)
 * and exact camera poses, deterministic from seed: X a rotation of 0.2-3 rad with a
 * translation in a 0.2 m cube, W anywhere in a 1 m cube, n <= TU_MAX_N samples. */
void tu_scattered_stream(tu_stream *s, axxb_mount mount, int n, uint64_t seed);
/* T <- T with its rotation right-multiplied by exp(N(0, sigma_rot^2 I)) and
 * N(0, sigma_trans^2 I) added to its translation. */
void tu_perturb(tu_rng *g, axxb_tf *T, double sigma_rot, double sigma_trans);
/* The seed protocol's noise levels: robot 0.001 rad / 1 mm, camera 0.002 rad / 2 mm. */
void tu_add_benchmark_noise(tu_rng *g, tu_stream *s);

/* Unit invariance: the estimate mm, made from the same stream as m with every length
 * times unit, has X's rotation and sigma_rot equal to m's and its translation,
 * sigma_trans and consistency_trans_m times unit, to 1e-9 relative. */
void tu_expect_unit_scaled(const axxb_estimate *m, const axxb_estimate *mm, double unit);

/* max |A_ij - B_ij| over 3x3 entries */
double tu_mat3_maxdiff(const double A[3][3], const double B[3][3]);

/* Contract tests need Check's fork mode (the assert aborts the test's own process);
 * under CK_FORK=no they are left out rather than killing the run. */
int tu_can_fork(void);
/* For a test that expects an abort: the assert's message would clutter the report. */
void tu_quiet_stderr(void);

/* The suites, one per module. */
Suite *se3_suite(void);
Suite *rodrigues_suite(void);
Suite *quat_suite(void);
Suite *ring_suite(void);
Suite *select_suite(void);
Suite *solve_suite(void);
Suite *pair_suite(void);
Suite *fuse_suite(void);
Suite *gate_suite(void);
Suite *change_suite(void);
Suite *calib_suite(void);
Suite *status_suite(void);
Suite *scale_suite(void);
Suite *batch_suite(void);

#endif
