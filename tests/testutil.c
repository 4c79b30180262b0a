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

/* One coordinate of the smooth trajectory at phase u in [0, 1). */
typedef struct {
    double amp[3], freq[3], phase[3];
} smooth_axis;

static void smooth_axis_init(tu_rng *g, smooth_axis *a, double scale) {
    int k;
    for (k = 0; k < 3; k++) {
        a->freq[k] = tu_uniform(g, 0.5, 2.5);
        a->phase[k] = tu_uniform(g, 0.0, 2.0 * 3.14159265358979323846);
        a->amp[k] = scale * tu_uniform(g, 0.3, 1.0) / 1.5;
    }
}

static double smooth_axis_at(const smooth_axis *a, double u) {
    double v = 0.0;
    int k;
    for (k = 0; k < 3; k++)
        v += a->amp[k] * sin(2.0 * 3.14159265358979323846 * a->freq[k] * u + a->phase[k]);
    return v;
}

void tu_smooth_stream(tu_rng *g, tu_stream *s, axxb_mount mount, int n, double rot_amp,
                      double pos_amp) {
    smooth_axis rot[3], pos[3];
    const double down[3] = {3.14159265358979323846, 0.0, 0.0}, zero[3] = {0.0, 0.0, 0.0};
    axxb_tf R0, D;
    int i, k;
    ck_assert(n >= 1 && n <= TU_MAX_N);
    s->n = n;
    s->mount = mount;
    ck_assert_int_eq(axxb_tf_from_rvec(&R0, zero, down), AXXB_OK);
    for (k = 0; k < 3; k++) {
        smooth_axis_init(g, &rot[k], rot_amp);
        smooth_axis_init(g, &pos[k], pos_amp);
    }
    if (mount == AXXB_EYE_IN_HAND) {
        tu_random_tf(g, &s->X, 0.0, 3.14159265358979323846, 0.06);
        tu_random_tf(g, &s->W, 0.0, 3.14159265358979323846, 0.05);
        s->W.m[0][3] += 0.5; /* the target about 0.5 m below the nominal flange */
        s->W.m[2][3] -= 0.1;
    } else {
        tu_random_tf(g, &s->X, 0.0, 3.14159265358979323846, 0.3);
        s->X.m[0][3] += 1.1; /* a camera about a metre from the base */
        s->X.m[2][3] += 0.7;
        tu_random_tf(g, &s->W, 0.0, 3.14159265358979323846, 0.06);
    }
    for (i = 0; i < n; i++) {
        double u = (double)i / n, rv[3], t[3];
        for (k = 0; k < 3; k++) {
            rv[k] = smooth_axis_at(&rot[k], u);
            t[k] = smooth_axis_at(&pos[k], u);
        }
        t[0] += 0.5;
        t[2] += 0.4;
        ck_assert_int_eq(axxb_tf_from_rvec(&D, zero, rv), AXXB_OK);
        axxb_tf_mul(&s->T_bg[i], &R0, &D);
        for (k = 0; k < 3; k++) s->T_bg[i].m[k][3] = t[k];
        tu_camera_pose(&s->T_ct[i], mount, &s->X, &s->W, &s->T_bg[i]);
    }
}

void tu_perturb(tu_rng *g, axxb_tf *T, double sigma_rot, double sigma_trans) {
    double rv[3], zero[3] = {0.0, 0.0, 0.0};
    axxb_tf E;
    int k;
    for (k = 0; k < 3; k++) rv[k] = sigma_rot * tu_gauss(g);
    ck_assert_int_eq(axxb_tf_from_rvec(&E, zero, rv), AXXB_OK);
    axxb_tf_mul(T, T, &E);
    for (k = 0; k < 3; k++) T->m[k][3] += sigma_trans * tu_gauss(g);
}

void tu_add_benchmark_noise(tu_rng *g, tu_stream *s) {
    int i;
    for (i = 0; i < s->n; i++) {
        tu_perturb(g, &s->T_bg[i], 0.001, 0.001);
        tu_perturb(g, &s->T_ct[i], 0.002, 0.002);
    }
}

void tu_expect_unit_scaled(const axxb_estimate *m, const axxb_estimate *mm, double unit) {
    int j, k;
    ck_assert_int_eq(m->status, AXXB_OK);
    ck_assert_int_eq(mm->status, AXXB_OK);
    for (j = 0; j < 3; j++) {
        for (k = 0; k < 3; k++) ck_assert_double_eq_tol(mm->X.m[j][k], m->X.m[j][k], 1e-9);
        ck_assert_double_eq_tol(mm->X.m[j][3] / unit, m->X.m[j][3],
                                1e-9 * (1.0 + fabs(m->X.m[j][3])));
    }
    ck_assert_double_eq_tol(mm->sigma_rot_rad, m->sigma_rot_rad, 1e-9 * m->sigma_rot_rad);
    ck_assert_double_eq_tol(mm->sigma_trans_m / unit, m->sigma_trans_m, 1e-9 * m->sigma_trans_m);
    ck_assert_double_eq_tol(mm->consistency_trans_m / unit, m->consistency_trans_m,
                            1e-9 * m->consistency_trans_m);
}

void tu_scattered_stream(tu_stream *s, axxb_mount mount, int n, uint64_t seed) {
    tu_rng g;
    int i;
    ck_assert(n >= 1 && n <= TU_MAX_N);
    tu_rng_init(&g, seed);
    s->n = n;
    s->mount = mount;
    tu_random_tf(&g, &s->X, 0.2, 3.0, 0.2);
    tu_random_tf(&g, &s->W, 0.0, 3.14159265358979323846, 1.0);
    for (i = 0; i < n; i++) {
        tu_random_tf(&g, &s->T_bg[i], 0.0, 3.14159265358979323846, 0.4);
        tu_camera_pose(&s->T_ct[i], mount, &s->X, &s->W, &s->T_bg[i]);
    }
}
