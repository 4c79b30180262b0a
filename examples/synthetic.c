/*
 * synthetic.c -- the library's example: stream synthetic poses of an eye-in-hand
 * robot through the calibrator and print each calibration and its error.
 *
 * The robot wanders (a random walk of small and large motions); the camera sees a
 * fixed target. Poses are exact, so every calibration should match the true X to
 * rounding. At the end, the recording (its first MAX_KEPT samples) refined as a whole
 * by axxb_refine_batch, which host builds have. Usage: example [samples] [seed]
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "axxb.h"

#define MAX_KEPT 1000

static unsigned long long rng_state;
static axxb_tf kept_robot[MAX_KEPT], kept_camera[MAX_KEPT]; /* the recording, for the batch */

static double uniform(double lo, double hi) {
    /* xorshift64*: small, seeded, the same on every machine */
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return lo + (hi - lo) * (double)((rng_state * 0x2545f4914f6cdd1dULL) >> 11) / 9007199254740992.0;
}

static void random_motion(axxb_tf *T, double max_angle, double max_step) {
    double r[3], t[3];
    int i;
    for (i = 0; i < 3; i++) {
        r[i] = uniform(-max_angle, max_angle);
        t[i] = uniform(-max_step, max_step);
    }
    axxb_tf_from_rvec(T, t, r);
}

int main(int argc, char **argv) {
    long n = argc > 1 ? strtol(argv[1], NULL, 10) : 200;
    axxb_config cfg;
    axxb_calib calib;
    axxb_result res;
    axxb_tf X, X_inv, T_base_target, T_base_gripper, T_camera_target, step;
    const double x_t[3] = {0.05, -0.02, 0.10}, x_r[3] = {0.1, -0.2, 1.5};
    const double w_t[3] = {0.6, 0.1, 0.0}, w_r[3] = {3.0, 0.1, 0.2};
    long i;
    size_t kept = 0;
    int made = 0;

    rng_state = argc > 2 ? strtoull(argv[2], NULL, 10) : 2026;
    if (rng_state == 0) rng_state = 1;
    axxb_tf_from_rvec(&X, x_t, x_r); /* the truth: T_gripper_camera */
    axxb_tf_inv(&X_inv, &X);
    axxb_tf_from_rvec(&T_base_target, w_t, w_r);
    axxb_tf_identity(&T_base_gripper);

    /* a library built with another ring capacity would overflow calib */
    if (axxb_ring_capacity() != AXXB_RING_CAP) return 2;
    axxb_config_default(&cfg);
    cfg.mount = AXXB_EYE_IN_HAND;
    if (axxb_init(&calib, &cfg) != AXXB_OK) return 2;
    printf("axxb %s example: %ld synthetic eye-in-hand samples, seed %llu\n",
           AXXB_VERSION_STRING, n, rng_state);
    for (i = 0; i < n; i++) {
        axxb_status st;
        random_motion(&step, 0.4, 0.05);
        axxb_tf_mul(&T_base_gripper, &T_base_gripper, &step);
        /* T_camera_target = X^-1 T_gripper_base T_base_target */
        axxb_tf_inv(&T_camera_target, &T_base_gripper);
        axxb_tf_mul(&T_camera_target, &X_inv, &T_camera_target);
        axxb_tf_mul(&T_camera_target, &T_camera_target, &T_base_target);
        st = axxb_push(&calib, &T_base_gripper, &T_camera_target, &res);
        if (st != AXXB_OK) {
            fprintf(stderr, "sample %ld: %s\n", i + 1, axxb_strerror(st));
            continue;
        }
        if (kept < MAX_KEPT) {
            kept_robot[kept] = T_base_gripper;
            kept_camera[kept++] = T_camera_target;
        }
        if (res.calibrated) {
            double rot, trans;
            axxb_tf_distance(&rot, &trans, &res.estimate.X, &X);
            made++;
            printf("sample %4ld  calibration %3d  error %.2e rad %.2e m\n", i + 1, made, rot,
                   trans);
        }
    }
    (void)axxb_refresh(&calib); /* the end of the stream: count every sample */
    if (axxb_estimate_get(&calib, &res.estimate) != AXXB_OK) {
        printf("no calibration: %s\n", axxb_strerror(res.estimate.status));
        return 1;
    }
    printf("X = T_gripper_camera:\n");
    for (i = 0; i < 4; i++)
        printf("  % .12f % .12f % .12f % .12f\n", res.estimate.X.m[i][0], res.estimate.X.m[i][1],
               res.estimate.X.m[i][2], res.estimate.X.m[i][3]);
    {
        axxb_batch_info info;
        double rot, trans;
        axxb_status st = axxb_refine_batch(&res.estimate, cfg.mount, kept_robot, kept_camera,
                                           kept, &info);
        if (st != AXXB_OK) {
            printf("batch refinement of %lu samples: %s\n", (unsigned long)kept,
                   axxb_strerror(st));
            return 0; /* the online estimate stands */
        }
        axxb_tf_distance(&rot, &trans, &res.estimate.X, &X);
        printf("refined over all %lu samples (%lu in the fit): error %.2e rad %.2e m; "
               "noise measured %.2g rad (robot), %.2g rad (camera), %.2g m\n",
               (unsigned long)kept, (unsigned long)info.samples_used, rot, trans,
               info.robot_rot_rad, info.camera_rot_rad, info.trans_m);
        if (!(rot < 1e-9 && trans < 1e-9)) return 1; /* exact poses: X to rounding */
    }
    return 0;
}
