/*
 * pose.h -- the vocabulary of pose streams that axxb and axxb-sim share: sample
 * layouts (DESIGN.md section 5) and mount names. Public API (axxb.h) only.
 */
#ifndef AXXB_TOOLS_POSE_H
#define AXXB_TOOLS_POSE_H

#include <stddef.h>
#include <stdio.h>

#include "axxb.h"

typedef enum {
    POSE_LAYOUT_QUAT = 0, /* t  x y z qx qy qz qw  x y z qx qy qz qw   (15 numbers) */
    POSE_LAYOUT_RVEC = 1, /* t  x y z rx ry rz  x y z rx ry rz         (13 numbers) */
    POSE_LAYOUT_MATRIX = 2 /* t  12 numbers of [R | t] row-major, twice (25 numbers) */
} pose_layout;

/* "quat", "rvec", "matrix". Returns 0 for an unknown name. */
int pose_layout_parse(const char *name, pose_layout *layout);
const char *pose_layout_name(pose_layout layout);
/* Numbers in one sample line of the layout, t included. */
size_t pose_layout_fields(pose_layout layout);
#define POSE_LAYOUTS 3
/* The layout whose lines have n numbers. Returns 0 when none has. */
int pose_layout_of_fields(size_t n, pose_layout *layout);

/* "eye-in-hand", "eye-to-hand". Returns 0 for an unknown name. */
int pose_mount_parse(const char *name, axxb_mount *mount);
const char *pose_mount_name(axxb_mount mount);
/* The frame pair X is, by mount: "T_gripper_camera" or "T_base_camera". */
const char *pose_x_name(axxb_mount mount);

/* The widest --orthonormal-tol axxb takes: axxb_config's orthonormal_tol range, [0, 0.1]
 * (axxb.h, which gives it no name). axxb-sim's advice must stay within it. */
#define POSE_MAX_ORTHONORMAL_TOL 0.1

/* Which pose of a sample a conversion error is about. */
typedef enum { POSE_ROBOT = 0, POSE_CAMERA = 1 } pose_which;
/* "T_base_gripper", "T_camera_target" */
const char *pose_which_name(pose_which which);

/*
 * v[0 .. pose_layout_fields(layout)) -> *t, *T_base_gripper, *T_camera_target.
 * Quaternions go through axxb_tf_from_quat with quat_tol; rotation vectors through
 * axxb_tf_from_rvec. Matrices are taken as they are (bottom row 0 0 0 1): whether
 * they are rigid is for axxb_push to say. On an error, *which names the pose.
 * The time t is not checked here.
 */
axxb_status pose_from_numbers(pose_layout layout, const double *v, double quat_tol, double *t,
                              axxb_tf *T_base_gripper, axxb_tf *T_camera_target,
                              pose_which *which);

/* The norm of the quaternion of the `which` pose in a quat-layout sample v (as
 * pose_from_numbers reads it): what a not_unit_quaternion error is off by. */
double pose_quaternion_norm(const double *v, pose_which which);

/* Writes one sample line in the layout, numbers with %.*g of `digits` digits. */
void pose_write(FILE *f, pose_layout layout, int digits, double t,
                const axxb_tf *T_base_gripper, const axxb_tf *T_camera_target);

#endif
