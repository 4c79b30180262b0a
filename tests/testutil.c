#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

uint64_t tu_seed(const char *suite) {
    const char *env = getenv("AXXB_TEST_SEED");
    uint64_t seed = env ? strtoull(env, NULL, 0) : 0x5eed2026u;
    printf("%s: seed %llu (set AXXB_TEST_SEED to replay)\n", suite, (unsigned long long)seed);
    return seed;
}

void tu_rng_init(tu_rng *g, uint64_t seed) {
    /* xorshift must not start at 0 */
    g->s = seed ? seed : 0x9e3779b97f4a7c15u;
}

static uint64_t next_u64(tu_rng *g) {
    g->s ^= g->s >> 12;
    g->s ^= g->s << 25;
    g->s ^= g->s >> 27;
    return g->s * 0x2545f4914f6cdd1du;
}

double tu_uniform(tu_rng *g, double lo, double hi) {
    /* 53 random bits -> [0, 1) */
    double u = (double)(next_u64(g) >> 11) * (1.0 / 9007199254740992.0);
    return lo + (hi - lo) * u;
}

double tu_gauss(tu_rng *g) {
    /* Box-Muller; 1 - u keeps log() away from 0 */
    double u1 = 1.0 - tu_uniform(g, 0.0, 1.0);
    double u2 = tu_uniform(g, 0.0, 1.0);
    return sqrt(-2.0 * log(u1)) * cos(2.0 * 3.14159265358979323846 * u2);
}

void tu_unit3(tu_rng *g, double u[3]) {
    double n;
    do {
        u[0] = tu_gauss(g);
        u[1] = tu_gauss(g);
        u[2] = tu_gauss(g);
        n = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    } while (n < 1e-6);
    u[0] /= n;
    u[1] /= n;
    u[2] /= n;
}

void tu_random_tf(tu_rng *g, axxb_tf *T, double min_angle, double max_angle, double half_t) {
    double axis[3], rvec[3], t[3];
    double angle = tu_uniform(g, min_angle, max_angle);
    int i;
    tu_unit3(g, axis);
    for (i = 0; i < 3; i++) {
        rvec[i] = axis[i] * angle;
        t[i] = tu_uniform(g, -half_t, half_t);
    }
    ck_assert_int_eq(axxb_tf_from_rvec(T, t, rvec), AXXB_OK);
}

double tu_tf_maxdiff(const axxb_tf *A, const axxb_tf *B) {
    double m = 0.0;
    int i, j;
    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++) {
            double d = fabs(A->m[i][j] - B->m[i][j]);
            if (d > m) m = d;
        }
    return m;
}

void tu_camera_pose(axxb_tf *T_camera_target, axxb_mount mount, const axxb_tf *X,
                    const axxb_tf *W, const axxb_tf *T_base_gripper) {
    axxb_tf M;
    if (mount == AXXB_EYE_IN_HAND) {
        axxb_tf_mul(&M, T_base_gripper, X);
        axxb_tf_inv(&M, &M);
        axxb_tf_mul(T_camera_target, &M, W);
    } else {
        axxb_tf_inv(&M, X);
        axxb_tf_mul(&M, &M, T_base_gripper);
        axxb_tf_mul(T_camera_target, &M, W);
    }
}

void tu_tf_error(const axxb_tf *A, const axxb_tf *B, double *rot, double *trans) {
    axxb_tf_distance(rot, trans, A, B);
}

void tu_tf_axis_angle(axxb_tf *T, const double axis[3], double angle, const double t[3]) {
    double r[3], z[3] = {0.0, 0.0, 0.0};
    int i;
    for (i = 0; i < 3; i++) r[i] = axis[i] * angle;
    ck_assert_int_eq(axxb_tf_from_rvec(T, t ? t : z, r), AXXB_OK);
}

double tu_mat3_maxdiff(const double A[3][3], const double B[3][3]) {
    double m = 0.0;
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            if (fabs(A[i][j] - B[i][j]) > m) m = fabs(A[i][j] - B[i][j]);
    return m;
}

int tu_can_fork(void) {
    const char *f = getenv("CK_FORK");
    return !(f != NULL && strcmp(f, "no") == 0);
}

void tu_quiet_stderr(void) { (void)freopen("/dev/null", "w", stderr); }
