/*
 * pose.c -- sample layouts and mount names. See pose.h.
 */
#include "pose.h"

#include <math.h>
#include <string.h>

static const char *const layout_names[POSE_LAYOUTS] = {"quat", "rvec", "matrix"};
static const size_t layout_fields[POSE_LAYOUTS] = {15, 13, 25};

int pose_layout_parse(const char *name, pose_layout *layout) {
    size_t i;
    for (i = 0; i < POSE_LAYOUTS; i++)
        if (strcmp(name, layout_names[i]) == 0) {
            *layout = (pose_layout)i;
            return 1;
        }
    return 0;
}

const char *pose_layout_name(pose_layout layout) { return layout_names[layout]; }

size_t pose_layout_fields(pose_layout layout) { return layout_fields[layout]; }

int pose_layout_of_fields(size_t n, pose_layout *layout) {
    size_t i;
    for (i = 0; i < POSE_LAYOUTS; i++)
        if (layout_fields[i] == n) {
            *layout = (pose_layout)i;
            return 1;
        }
    return 0;
}

int pose_mount_parse(const char *name, axxb_mount *mount) {
    if (strcmp(name, "eye-in-hand") == 0) {
        *mount = AXXB_EYE_IN_HAND;
        return 1;
    }
    if (strcmp(name, "eye-to-hand") == 0) {
        *mount = AXXB_EYE_TO_HAND;
        return 1;
    }
    return 0;
}

const char *pose_mount_name(axxb_mount mount) {
    return mount == AXXB_EYE_TO_HAND ? "eye-to-hand" : "eye-in-hand";
}

const char *pose_x_name(axxb_mount mount) {
    return mount == AXXB_EYE_TO_HAND ? "T_base_camera" : "T_gripper_camera";
}

const char *pose_which_name(pose_which which) {
    return which == POSE_CAMERA ? "T_camera_target" : "T_base_gripper";
}

/* [R | t] row-major (12 numbers) -> T; the bottom row is exact, as the layout has none. */
static void tf_from_rows(axxb_tf *T, const double *v) {
    int r, c;
    for (r = 0; r < 3; r++)
        for (c = 0; c < 4; c++) T->m[r][c] = v[4 * r + c];
    T->m[3][0] = T->m[3][1] = T->m[3][2] = 0.0;
    T->m[3][3] = 1.0;
}

/* One pose from its numbers (7, 6 or 12 of them by layout). */
static axxb_status one_pose(pose_layout layout, const double *v, double quat_tol, axxb_tf *T) {
    switch (layout) {
    case POSE_LAYOUT_QUAT: return axxb_tf_from_quat(T, v, v + 3, quat_tol);
    case POSE_LAYOUT_RVEC: return axxb_tf_from_rvec(T, v, v + 3);
    case POSE_LAYOUT_MATRIX: tf_from_rows(T, v); return AXXB_OK;
    }
    return AXXB_ERR_BAD_CONFIG;
}

axxb_status pose_from_numbers(pose_layout layout, const double *v, double quat_tol, double *t,
                              axxb_tf *T_base_gripper, axxb_tf *T_camera_target,
                              pose_which *which) {
    size_t per_pose = (layout_fields[layout] - 1) / 2;
    axxb_status st;
    *t = v[0];
    *which = POSE_ROBOT;
    st = one_pose(layout, v + 1, quat_tol, T_base_gripper);
    if (st != AXXB_OK) return st;
    *which = POSE_CAMERA;
    return one_pose(layout, v + 1 + per_pose, quat_tol, T_camera_target);
}

double pose_quaternion_norm(const double *v, pose_which which) {
    const double *q = v + 1 + (layout_fields[POSE_LAYOUT_QUAT] - 1) / 2 * (size_t)which + 3;
    /* summed as axxb_tf_from_quat sums it, so that the norm reported is the one judged */
    return sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
}

static void write_pose(FILE *f, pose_layout layout, int digits, const axxb_tf *T) {
    double t[3], r[4];
    int i, c;
    switch (layout) {
    case POSE_LAYOUT_QUAT:
        axxb_tf_to_quat(t, r, T);
        fprintf(f, "  %.*g %.*g %.*g %.*g %.*g %.*g %.*g", digits, t[0], digits, t[1], digits,
                t[2], digits, r[0], digits, r[1], digits, r[2], digits, r[3]);
        break;
    case POSE_LAYOUT_RVEC:
        axxb_tf_to_rvec(t, r, T);
        fprintf(f, "  %.*g %.*g %.*g %.*g %.*g %.*g", digits, t[0], digits, t[1], digits, t[2],
                digits, r[0], digits, r[1], digits, r[2]);
        break;
    case POSE_LAYOUT_MATRIX:
        fputc(' ', f);
        for (i = 0; i < 3; i++)
            for (c = 0; c < 4; c++) fprintf(f, " %.*g", digits, T->m[i][c]);
        break;
    }
}

void pose_write(FILE *f, pose_layout layout, int digits, double t,
                const axxb_tf *T_base_gripper, const axxb_tf *T_camera_target) {
    fprintf(f, "%.*g", digits, t);
    write_pose(f, layout, digits, T_base_gripper);
    write_pose(f, layout, digits, T_camera_target);
    fputc('\n', f);
}
