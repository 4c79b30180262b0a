/* The fused estimator's statistics and solve (fuse.c) against brute force over the
 * samples, on the trajectories of docs/design/fused-study/common.py gen(). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "internal.h"
#include "testutil.h"

#define MAXN 200

/* TURNTABLE: SINGLE_AXIS's rotations about a line fixed in the gripper, as when one
 * joint alone moves */
typedef enum { SMOOTH, SINGLE_AXIS, PURE_TRANSLATION, LINE, TURNTABLE } trajectory;

typedef struct {
    double robot_rot, robot_trans, cam_rot, cam_trans; /* per-axis sigma */
} noise;

static const noise NOISE_FREE = {0.0, 0.0, 0.0, 0.0};
/* issue 3's protocol */
static const noise NOISY = {0.001, 0.001, 0.002, 0.002};

typedef struct {
    axxb_mount mount;
    int n;
    axxb_tf X;
    double axis[3];    /* SINGLE_AXIS: the motions' axis in the frame of X's output */
    axxb_rt Q[MAXN];   /* Q_i as DESIGN.md section 1 */
    axxb_rt C[MAXN];   /* T_camera_target(i) */
} scene;

/* out[i][0..dim) <- amp * sum of three sinusoids of 0.5-2.5 cycles over the stream, / 1.5
 * (common.py smooth()) */
static void smooth(tu_rng *g, double amp, int dim, int n, double out[][3]) {
    int d, k, i;
    for (i = 0; i < n; i++) out[i][0] = out[i][1] = out[i][2] = 0.0;
    for (k = 0; k < 3; k++)
        for (d = 0; d < dim; d++) {
            double fr = tu_uniform(g, 0.5, 2.5), ph = tu_uniform(g, 0.0, 2.0 * AXXB_PI);
            double a = tu_uniform(g, 0.3, 1.0);
            for (i = 0; i < n; i++)
                out[i][d] += amp * a * sin(2.0 * AXXB_PI * fr * i / n + ph) / 1.5;
        }
}

/* T <- T with rotation R exp([sr N]x) and translation t + st N */
static void add_noise(tu_rng *g, axxb_tf *T, double sr, double st) {
    axxb_rt r;
    double w[3], E[3][3];
    int k;
    axxb__rt_from_tf(&r, T);
    for (k = 0; k < 3; k++) w[k] = sr * tu_gauss(g);
    axxb__rot_from_rvec(E, w);
    axxb__mat3_mul(r.R, AXXB__C3(r.R), AXXB__C3(E));
    for (k = 0; k < 3; k++) r.t[k] += st * tu_gauss(g);
    axxb__rt_to_tf(T, &r);
}

/* common.py gen(): robot tool pointing down near (0.5, 0, 0.4), +-0.5 rad, +-0.15 m;
 * eye-in-hand X 0.1 m off the flange and the target 0.5 m below; eye-to-hand the
 * camera ~1 m away and the target ~6 cm off the flange. Translations times scale. */
static void gen(scene *s, tu_rng *g, axxb_mount mount, int n, trajectory traj, noise nz,
                double scale) {
    static double rv[MAXN][3], pos[MAXN][3], line[MAXN][3];
    axxb_tf R0, Rz, W, T_bg, T_ct;
    double ax[3], dir[3], p0[3], t[3], d[3], x180[3] = {AXXB_PI, 0.0, 0.0}, zero[3] = {0, 0, 0};
    int i, k;
    ck_assert_int_le(n, MAXN);
    s->mount = mount;
    s->n = n;
    tu_tf_axis_angle(&R0, x180, 1.0, zero);
    t[0] = 0.0, t[1] = 0.0, t[2] = tu_uniform(g, -AXXB_PI, AXXB_PI);
    ck_assert_int_eq(axxb_tf_from_rvec(&Rz, zero, t), AXXB_OK);
    axxb_tf_mul(&R0, &Rz, &R0);
    for (k = 0; k < 3; k++) p0[k] = (k == 0 ? 0.5 : k == 2 ? 0.4 : 0.0) + tu_uniform(g, -0.05, 0.05);
    tu_unit3(g, ax);
    tu_unit3(g, dir);
    if (traj == SMOOTH) smooth(g, 0.5, 3, n, rv);
    if (traj == SINGLE_AXIS || traj == TURNTABLE) {
        smooth(g, 0.5, 1, n, rv);
        for (i = 0; i < n; i++)
            for (k = 2; k >= 0; k--) rv[i][k] = rv[i][0] * ax[k];
    }
    if (traj == PURE_TRANSLATION || traj == LINE)
        for (i = 0; i < n; i++) rv[i][0] = rv[i][1] = rv[i][2] = 0.0;
    smooth(g, 0.15, 3, n, pos);
    if (traj == LINE) {
        smooth(g, 0.15, 1, n, line);
        for (i = 0; i < n; i++)
            for (k = 0; k < 3; k++) pos[i][k] = line[i][0] * dir[k];
    }
    /* the motions' axis: ax in the gripper frame; for eye-to-hand (Q = T_bg^-1) R0 ax
     * in the base frame */
    if (mount == AXXB_EYE_IN_HAND)
        for (k = 0; k < 3; k++) s->axis[k] = ax[k];
    else
        for (k = 0; k < 3; k++)
            s->axis[k] = R0.m[k][0] * ax[0] + R0.m[k][1] * ax[1] + R0.m[k][2] * ax[2];

    tu_random_tf(g, &s->X, 0.0, AXXB_PI, 0.0);
    tu_random_tf(g, &W, 0.0, AXXB_PI, 0.0);
    if (mount == AXXB_EYE_IN_HAND) {
        tu_unit3(g, d);
        for (k = 0; k < 3; k++) {
            s->X.m[k][3] = 0.1 * d[k];
            W.m[k][3] = p0[k] + (k == 2 ? -0.5 : 0.0) + tu_uniform(g, -0.05, 0.05);
        }
    } else {
        for (k = 0; k < 3; k++) {
            s->X.m[k][3] = (k == 0 ? 1.1 : k == 2 ? 0.7 : 0.0) + 0.3 * tu_gauss(g);
            W.m[k][3] = 0.06 * tu_gauss(g);
        }
    }
    for (i = 0; i < n; i++) {
        axxb_tf E;
        axxb_rt q;
        ck_assert_int_eq(axxb_tf_from_rvec(&E, zero, rv[i]), AXXB_OK);
        axxb_tf_mul(&T_bg, &R0, &E);
        if (traj == TURNTABLE) { /* p0 + R0 (c - E c), c = (0.1, -0.2, 0.05) in the gripper */
            const double c[3] = {0.1, -0.2, 0.05};
            double ec[3];
            for (k = 0; k < 3; k++) ec[k] = c[k] - (E.m[k][0] * c[0] + E.m[k][1] * c[1] + E.m[k][2] * c[2]);
            for (k = 0; k < 3; k++)
                pos[i][k] = R0.m[k][0] * ec[0] + R0.m[k][1] * ec[1] + R0.m[k][2] * ec[2];
        }
        for (k = 0; k < 3; k++) T_bg.m[k][3] = p0[k] + pos[i][k];
        tu_camera_pose(&T_ct, mount, &s->X, &W, &T_bg);
        add_noise(g, &T_bg, nz.robot_rot, nz.robot_trans);
        add_noise(g, &T_ct, nz.cam_rot, nz.cam_trans);
        for (k = 0; k < 3; k++) T_bg.m[k][3] *= scale, T_ct.m[k][3] *= scale;
        axxb__rt_from_tf(&q, &T_bg);
        if (mount == AXXB_EYE_IN_HAND)
            s->Q[i] = q;
        else
            axxb__rt_inv(&s->Q[i], &q);
        axxb__rt_from_tf(&s->C[i], &T_ct);
    }
    for (k = 0; k < 3; k++) s->X.m[k][3] *= scale;
}

static void fill(axxb__fuse_stats *f, const scene *s) {
    int i;
    axxb__fuse_clear(f);
    for (i = 0; i < s->n; i++) axxb__fuse_add(f, &s->Q[i], &s->C[i]);
}

/* A scene of trajectory traj for mount 0 (eye-in-hand) or 1 (eye-to-hand) and its
 * sums in f. */
typedef struct {
    scene s;
    axxb__fuse_stats f;
    axxb__fuse_solution sol;
    axxb_lsq_ws ws;
} fixture;

static void gen_fill(fixture *x, tu_rng *g, int mount, int n, trajectory traj, int noisy) {
    gen(&x->s, g, mount ? AXXB_EYE_TO_HAND : AXXB_EYE_IN_HAND, n, traj,
        noisy ? NOISY : NOISE_FREE, 1.0);
    fill(&x->f, &x->s);
}

static const char *mount_name(int mount) { return mount ? "eye-to-hand" : "eye-in-hand"; }

static void x_error(const axxb_rt *X, const axxb_tf *Xt, double *rot, double *trans) {
    axxb_tf T;
    axxb__rt_to_tf(&T, X);
    tu_tf_error(&T, Xt, rot, trans);
}

/* ---- brute force over the samples ----------------------------------------------- */

static double fro2_diff(const double A[3][3], const double B[3][3]) {
    double s = 0.0;
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) s += (A[i][j] - B[i][j]) * (A[i][j] - B[i][j]);
    return s;
}

/* sum_{i<j} |Ra_ij Rx - Rx Rb_ij|_F^2, A = Q_i^-1 Q_j, B = P_i^-1 P_j, P = T_ct^-1 */
static double bf_all_pairs(const scene *s, const double R[3][3]) {
    double sum = 0.0;
    int i, j;
    for (i = 0; i < s->n; i++)
        for (j = i + 1; j < s->n; j++) {
            axxb_rt A, B, Pi, Pj;
            double AR[3][3], RB[3][3];
            axxb__rt_between(&A, &s->Q[i], &s->Q[j]);
            axxb__rt_inv(&Pi, &s->C[i]);
            axxb__rt_inv(&Pj, &s->C[j]);
            axxb__rt_between(&B, &Pi, &Pj);
            axxb__mat3_mul(AR, AXXB__C3(A.R), R);
            axxb__mat3_mul(RB, R, AXXB__C3(B.R));
            sum += fro2_diff(AXXB__C3(AR), AXXB__C3(RB));
        }
    return sum;
}

/* sum_i |Z_i - Zbar|^2, Z_i = Rq Rx Rct */
static double bf_cost(const scene *s, const double R[3][3]) {
    double Z[MAXN][3][3], M[3][3] = {{0}}, sum = 0.0;
    int i, a, b;
    for (i = 0; i < s->n; i++) {
        axxb__mat3_mul(Z[i], AXXB__C3(s->Q[i].R), R);
        axxb__mat3_mul(Z[i], AXXB__C3(Z[i]), AXXB__C3(s->C[i].R));
        for (a = 0; a < 3; a++)
            for (b = 0; b < 3; b++) M[a][b] += Z[i][a][b] / s->n;
    }
    for (i = 0; i < s->n; i++) sum += fro2_diff(AXXB__C3(Z[i]), AXXB__C3(M));
    return sum;
}

/* sum_i |Rx tct + tx - Rq^T (ty - tq)|^2 */
static double bf_rss(const scene *s, const double R[3][3], const double tx[3], const double ty[3]) {
    double sum = 0.0;
    int i, k;
    for (i = 0; i < s->n; i++) {
        double w[3], d[3], r[3];
        axxb__mat3_vec(w, R, s->C[i].t);
        for (k = 0; k < 3; k++) d[k] = ty[k] - s->Q[i].t[k];
        for (k = 0; k < 3; k++)
            r[k] = w[k] + tx[k] -
                   (s->Q[i].R[0][k] * d[0] + s->Q[i].R[1][k] * d[1] + s->Q[i].R[2][k] * d[2]);
        sum += axxb__dot3(r, r);
    }
    return sum;
}

/* The joint objective with fixed weights. */
static double bf_F(const scene *s, const axxb_rt *X, const double ty[3], double s2r, double s2t) {
    return bf_cost(s, AXXB__C3(X->R)) / (4.0 * s2r) + bf_rss(s, AXXB__C3(X->R), X->t, ty) / (2.0 * s2t);
}

/* (X, ty) moved by dx on (phi, tx, ty) */
static void perturb(axxb_rt *X, double ty[3], const axxb_rt *X0, const double ty0[3],
                    const double dx[9]) {
    double E[3][3];
    int k;
    axxb__rot_from_rvec(E, dx);
    axxb__mat3_mul(X->R, AXXB__C3(E), AXXB__C3(X0->R));
    for (k = 0; k < 3; k++) {
        X->t[k] = X0->t[k] + dx[3 + k];
        ty[k] = ty0[k] + dx[6 + k];
    }
}

/* ---- tests ------------------------------------------------------------------------ */

START_TEST(test_fuse_noise_free_recovers_x) {
    static scene s;
    axxb__fuse_stats f;
    axxb__fuse_solution sol;
    axxb_lsq_ws ws;
    tu_rng g;
    double worst_r = 0.0, worst_t = 0.0, rot, trans;
    int trial, m;
    tu_rng_init(&g, tu_seed("fuse noise-free"));
    for (m = 0; m < 2; m++)
        for (trial = 0; trial < 20; trial++) {
            axxb_rt start;
            double w[3], E[3][3];
            int k;
            gen(&s, &g, m ? AXXB_EYE_TO_HAND : AXXB_EYE_IN_HAND, 8 + 4 * trial, SMOOTH, NOISE_FREE,
                1.0);
            fill(&f, &s);
            ck_assert_int_eq(axxb__fuse_solve(&f, &ws, NULL, 1, &sol), AXXB_OK);
            ck_assert_int_eq(sol.outcome, AXXB__FUSE_OK);
            x_error(&sol.X, &s.X, &rot, &trans);
            worst_r = fmax(worst_r, rot), worst_t = fmax(worst_t, trans);
            /* from a previous estimate 0.1 rad and 2 cm off */
            axxb__rt_from_tf(&start, &s.X);
            tu_unit3(&g, w);
            for (k = 0; k < 3; k++) w[k] *= 0.1, start.t[k] += 0.02 * w[k] / 0.1;
            axxb__rot_from_rvec(E, w);
            axxb__mat3_mul(start.R, AXXB__C3(E), AXXB__C3(start.R));
            ck_assert_int_eq(axxb__fuse_solve(&f, &ws, &start, 1, &sol), AXXB_OK);
            x_error(&sol.X, &s.X, &rot, &trans);
            worst_r = fmax(worst_r, rot), worst_t = fmax(worst_t, trans);
        }
    printf("fuse noise-free: worst error %.2g rad, %.2g m\n", worst_r, worst_t);
    ck_assert_double_le(worst_r, 1e-9);
    ck_assert_double_le(worst_t, 1e-9);
}
END_TEST

static void expect_same_solution(const axxb__fuse_solution *a, const axxb__fuse_solution *b) {
    ck_assert_int_eq(a->outcome, b->outcome);
    ck_assert(memcmp(&a->X, &b->X, sizeof a->X) == 0);
    ck_assert(memcmp(&a->Y, &b->Y, sizeof a->Y) == 0);
    ck_assert(memcmp(a->cov, b->cov, sizeof a->cov) == 0);
    ck_assert(a->sigma_rot_rad == b->sigma_rot_rad && a->sigma_trans_m == b->sigma_trans_m);
    ck_assert(a->residual_rot_rad == b->residual_rot_rad &&
              a->residual_trans_m == b->residual_trans_m);
    ck_assert(memcmp(a->rotation_spread, b->rotation_spread, sizeof a->rotation_spread) == 0);
    ck_assert(a->spread_threshold == b->spread_threshold);
}

START_TEST(test_fuse_incremental_equals_one_shot) {
    static scene s;
    axxb__fuse_stats inc, once, shuf;
    axxb__fuse_solution si, so, ss;
    axxb_lsq_ws ws;
    tu_rng g;
    int i, perm[MAXN], m;
    tu_rng_init(&g, tu_seed("fuse incremental"));
    for (m = 0; m < 2; m++) {
        double rot, trans;
        gen(&s, &g, m ? AXXB_EYE_TO_HAND : AXXB_EYE_IN_HAND, 60, SMOOTH, NOISY, 1.0);
        /* one by one, solving after each sample as the calibrator will */
        axxb__fuse_clear(&inc);
        for (i = 0; i < s.n; i++) {
            axxb__fuse_add(&inc, &s.Q[i], &s.C[i]);
            if (i >= 2) ck_assert_int_eq(axxb__fuse_solve(&inc, &ws, NULL, 1, &si), AXXB_OK);
        }
        fill(&once, &s);
        ck_assert(memcmp(&inc, &once, sizeof inc) == 0);
        ck_assert_int_eq(axxb__fuse_solve(&once, &ws, NULL, 1, &so), AXXB_OK);
        expect_same_solution(&si, &so);
        /* the solve reads the sums only: solving twice changes nothing */
        ck_assert_int_eq(axxb__fuse_solve(&once, &ws, NULL, 1, &si), AXXB_OK);
        expect_same_solution(&si, &so);
        ck_assert(memcmp(&inc, &once, sizeof inc) == 0);

        /* any order: the same estimate to rounding (a shuffled first sample moves the
         * translation origin too) */
        for (i = 0; i < s.n; i++) perm[i] = i;
        for (i = s.n - 1; i > 0; i--) {
            int j = (int)tu_uniform(&g, 0.0, (double)(i + 1)), t = perm[i];
            perm[i] = perm[j], perm[j] = t;
        }
        axxb__fuse_clear(&shuf);
        for (i = 0; i < s.n; i++) axxb__fuse_add(&shuf, &s.Q[perm[i]], &s.C[perm[i]]);
        ck_assert_int_eq(axxb__fuse_solve(&shuf, &ws, NULL, 1, &ss), AXXB_OK);
        {
            axxb_tf a, b;
            axxb__rt_to_tf(&a, &so.X);
            axxb__rt_to_tf(&b, &ss.X);
            tu_tf_error(&a, &b, &rot, &trans);
        }
        printf("fuse order: rotation %.2g rad, translation %.2g m, sigma %.2g / %.2g relative\n",
               rot, trans, fabs(ss.sigma_rot_rad / so.sigma_rot_rad - 1),
               fabs(ss.sigma_trans_m / so.sigma_trans_m - 1));
        ck_assert_double_le(rot, 1e-12);
        ck_assert_double_le(trans, 1e-12);
        ck_assert_double_eq_tol(ss.sigma_rot_rad / so.sigma_rot_rad, 1.0, 1e-9);
        ck_assert_double_eq_tol(ss.sigma_trans_m / so.sigma_trans_m, 1.0, 1e-9);
    }
}
END_TEST

START_TEST(test_fuse_statistics_match_brute_force) {
    static scene s;
    axxb__fuse_stats f;
    axxb__fuse_solution sol;
    axxb_lsq_ws ws;
    tu_rng g;
    double worst_r = 0.0, worst_t = 0.0;
    int trial, m, k;
    tu_rng_init(&g, tu_seed("fuse brute force"));
    for (m = 0; m < 2; m++)
        for (trial = 0; trial < 10; trial++) {
            axxb_tf X;
            axxb_rt x;
            double ty[3], pairs, cost, rss, bf;
            gen(&s, &g, m ? AXXB_EYE_TO_HAND : AXXB_EYE_IN_HAND, 40, SMOOTH, NOISY, 1.0);
            fill(&f, &s);
            tu_random_tf(&g, &X, 0.0, AXXB_PI, 1.0);
            axxb__rt_from_tf(&x, &X);
            for (k = 0; k < 3; k++) ty[k] = tu_uniform(&g, -1.0, 1.0);
            pairs = bf_all_pairs(&s, AXXB__C3(x.R));
            cost = axxb__fuse_rotation_cost(&f, AXXB__C3(x.R));
            /* the identity itself, then the sums against it */
            ck_assert_double_eq_tol(pairs / (s.n * bf_cost(&s, AXXB__C3(x.R))), 1.0, 1e-12);
            worst_r = fmax(worst_r, fabs(s.n * cost / pairs - 1.0));
            rss = axxb__fuse_translation_rss(&f, AXXB__C3(x.R), x.t, ty);
            bf = bf_rss(&s, AXXB__C3(x.R), x.t, ty);
            worst_t = fmax(worst_t, fabs(rss / bf - 1.0));
            /* and at the solution, where both are small: cancellation there is what the
             * tq0 shift guards against */
            ck_assert_int_eq(axxb__fuse_solve(&f, &ws, NULL, 1, &sol), AXXB_OK);
            ck_assert_double_eq_tol(axxb__fuse_rotation_cost(&f, AXXB__C3(sol.X.R)) /
                                        bf_cost(&s, AXXB__C3(sol.X.R)),
                                    1.0, 1e-8);
            ck_assert_double_eq_tol(axxb__fuse_translation_rss(&f, AXXB__C3(sol.X.R), sol.X.t, sol.Y.t) /
                                        bf_rss(&s, AXXB__C3(sol.X.R), sol.X.t, sol.Y.t),
                                    1.0, 1e-8);
        }
    printf("fuse sums vs brute force: rotation %.2g, translation %.2g relative\n", worst_r, worst_t);
    ck_assert_double_le(worst_r, 1e-10);
    ck_assert_double_le(worst_t, 1e-10);
}
END_TEST

/* The study warns that ps_joint's signs are easy to get wrong. */
START_TEST(test_fuse_joint_step_against_finite_differences) {
    static scene s;
    axxb__fuse_stats f;
    axxb__fuse_solution sol;
    axxb_lsq_ws ws;
    tu_rng g;
    double L[9][9], b[9], s2r, s2t, F0, worst_grad = 0.0;
    int m, k, j;
    tu_rng_init(&g, tu_seed("fuse joint"));
    for (m = 0; m < 2; m++) {
        axxb_rt Xp, Xq;
        double typ[3], tyq[3], dx[9], Fp, Fq, Fstep;
        gen(&s, &g, m ? AXXB_EYE_TO_HAND : AXXB_EYE_IN_HAND, 50, SMOOTH, NOISY, 1.0);
        fill(&f, &s);
        ck_assert_int_eq(axxb__fuse_solve(&f, &ws, NULL, 1, &sol), AXXB_OK);
        ck_assert_int_eq(axxb__fuse_information(&f, &sol.X, sol.Y.t, L, b, &s2r, &s2t), AXXB_OK);
        ck_assert_double_eq_tol(sqrt(s2r), sol.residual_rot_rad, 1e-12 * sol.residual_rot_rad);
        /* a minimum of F: no small move in any of the nine directions lowers it */
        F0 = bf_F(&s, &sol.X, sol.Y.t, s2r, s2t);
        for (k = 0; k < 9; k++) {
            int sign;
            for (sign = -1; sign <= 1; sign += 2) {
                for (j = 0; j < 9; j++) dx[j] = (j == k) ? sign * 1e-4 : 0.0;
                perturb(&Xp, typ, &sol.X, sol.Y.t, dx);
                Fp = bf_F(&s, &Xp, typ, s2r, s2t);
                ck_assert_double_gt(Fp, F0);
                /* and it rises as the information says, 1/2 L_kk h^2 */
                ck_assert_double_eq_tol((Fp - F0) / (0.5 * L[k][k] * 1e-8), 1.0, 0.05);
            }
        }
        /* the gradient at a point off the minimum against central differences */
        for (j = 0; j < 9; j++) dx[j] = (j < 3 ? 3e-3 : 3e-3) * tu_gauss(&g);
        perturb(&Xp, typ, &sol.X, sol.Y.t, dx);
        ck_assert_int_eq(axxb__fuse_information(&f, &Xp, typ, L, b, &s2r, &s2t), AXXB_OK);
        for (k = 0; k < 9; k++) {
            double h = 1e-6, fd, bmax = 0.0;
            for (j = 0; j < 9; j++) dx[j] = (j == k) ? h : 0.0;
            perturb(&Xq, tyq, &Xp, typ, dx);
            Fq = bf_F(&s, &Xq, tyq, s2r, s2t);
            dx[k] = -h;
            perturb(&Xq, tyq, &Xp, typ, dx);
            fd = (Fq - bf_F(&s, &Xq, tyq, s2r, s2t)) / (2 * h);
            for (j = 0; j < 9; j++) bmax = fmax(bmax, fabs(b[j]));
            worst_grad = fmax(worst_grad, fabs(fd + b[k]) / bmax);
        }
        /* one step from there goes most of the way down */
        Fp = bf_F(&s, &Xp, typ, s2r, s2t);
        F0 = bf_F(&s, &sol.X, sol.Y.t, s2r, s2t);
        Xq = Xp;
        memcpy(tyq, typ, sizeof tyq);
        ck_assert_int_eq(axxb__fuse_refine(&f, &ws, &Xq, tyq, 1), AXXB_OK);
        Fstep = bf_F(&s, &Xq, tyq, s2r, s2t);
        printf("fuse joint step: F %.6g -> %.6g (at the solution %.6g)\n", Fp, Fstep, F0);
        ck_assert_double_lt(Fstep, Fp);
        ck_assert_double_lt(Fstep - F0, 0.01 * (Fp - F0));
    }
    printf("fuse joint gradient vs finite differences: %.2g of its largest entry\n", worst_grad);
    ck_assert_double_le(worst_grad, 1e-6);
}
END_TEST

START_TEST(test_fuse_unit_invariance) {
    static scene s_m, s_mm;
    axxb__fuse_stats f;
    axxb__fuse_solution m, mm;
    axxb_lsq_ws ws;
    tu_rng g1, g2;
    double rot, trans;
    int mount, k;
    uint64_t seed = tu_seed("fuse units");
    for (mount = 0; mount < 2; mount++) {
        tu_rng_init(&g1, seed + (uint64_t)mount);
        tu_rng_init(&g2, seed + (uint64_t)mount);
        gen(&s_m, &g1, mount ? AXXB_EYE_TO_HAND : AXXB_EYE_IN_HAND, 60, SMOOTH, NOISY, 1.0);
        gen(&s_mm, &g2, mount ? AXXB_EYE_TO_HAND : AXXB_EYE_IN_HAND, 60, SMOOTH, NOISY, 1000.0);
        fill(&f, &s_m);
        ck_assert_int_eq(axxb__fuse_solve(&f, &ws, NULL, 1, &m), AXXB_OK);
        fill(&f, &s_mm);
        ck_assert_int_eq(axxb__fuse_solve(&f, &ws, NULL, 1, &mm), AXXB_OK);
        ck_assert_int_eq(mm.outcome, AXXB__FUSE_OK);
        rot = sqrt(fro2_diff(AXXB__C3(m.X.R), AXXB__C3(mm.X.R)));
        for (trans = 0.0, k = 0; k < 3; k++) trans = fmax(trans, fabs(mm.X.t[k] / 1000.0 - m.X.t[k]));
        trans /= axxb__norm3(m.X.t);
        printf("fuse m vs mm: Rx %.2g, tx %.2g relative; sigma_rot %.2g, sigma_trans %.2g\n", rot,
               trans, fabs(mm.sigma_rot_rad / m.sigma_rot_rad - 1),
               fabs(mm.sigma_trans_m / (1000.0 * m.sigma_trans_m) - 1));
        ck_assert_double_le(rot, 1e-9);
        ck_assert_double_le(trans, 1e-9);
        ck_assert_double_eq_tol(mm.sigma_rot_rad / m.sigma_rot_rad, 1.0, 1e-9);
        ck_assert_double_eq_tol(mm.sigma_trans_m / (1000.0 * m.sigma_trans_m), 1.0, 1e-9);
        ck_assert_double_eq_tol(mm.spread_threshold / m.spread_threshold, 1.0, 1e-6);
    }
}
END_TEST

/* Camera translations in another unit than the robot's (millimetres against metres,
 * and back), or at twice or half the scale: the rotations still fit, the translations
 * cannot, and the status says so, with no covariance; with an unknown scale the same
 * data are fine, and the scale is found. Issue 3: never ok for data that contradict. */
START_TEST(test_fuse_translations_in_another_unit_are_inconsistent) {
    static scene s;
    static const double factors[] = {1.0, 1000.0, 0.001, 100.0, 0.01, 10.0, 0.1, 25.4, 0.0254, 2.0, 0.5};
    axxb__fuse_stats f;
    axxb__fuse_solution sol;
    axxb_lsq_ws ws;
    tu_rng g;
    int mount, i, j, k;
    for (mount = 0; mount < 2; mount++) {
        tu_rng_init(&g, tu_seed("fuse units mixed") + (uint64_t)mount);
        gen(&s, &g, mount ? AXXB_EYE_TO_HAND : AXXB_EYE_IN_HAND, 60, SMOOTH, NOISY, 1.0);
        for (j = 0; j < (int)(sizeof factors / sizeof factors[0]); j++) {
            axxb__fuse_clear(&f);
            for (i = 0; i < s.n; i++) {
                axxb_rt C = s.C[i];
                for (k = 0; k < 3; k++) C.t[k] *= factors[j];
                axxb__fuse_add(&f, &s.Q[i], &C);
            }
            ck_assert_int_eq(axxb__fuse_solve(&f, &ws, NULL, 1, &sol), AXXB_OK);
            printf("fuse %s, camera translations x %g: %s, translation residual %.3g m\n",
                   mount_name(mount), factors[j],
                   sol.outcome == AXXB__FUSE_OK ? "ok" : "inconsistent", sol.residual_trans_m);
            if (factors[j] == 1.0) {
                ck_assert_int_eq(sol.outcome, AXXB__FUSE_OK);
                continue;
            }
            if (factors[j] == 2.0 || factors[j] == 0.5) continue; /* as the geometry has it */
            ck_assert_int_eq(sol.outcome, AXXB__FUSE_TRANSLATIONS_CONTRADICT);
            ck_assert(isinf(sol.sigma_rot_rad) && isinf(sol.sigma_trans_m));
            for (k = 0; k < 36; k++) ck_assert_double_eq(sol.cov[k / 6][k % 6], 0.0);
            ck_assert_int_eq(axxb__fuse_solve_scaled(&f, &ws, NULL, 1, 1, &sol), AXXB_OK);
            ck_assert_int_eq(sol.outcome, AXXB__FUSE_OK);
            ck_assert_double_eq_tol(sol.rho * factors[j], 1.0, 0.01);
        }
    }
}
END_TEST

/* Finding 4: the covariance needs no correction. 200 trials a mount of 60 samples. */
START_TEST(test_fuse_covariance_is_calibrated) {
    static scene s;
    axxb__fuse_stats f;
    axxb__fuse_solution sol;
    axxb_lsq_ws ws;
    tu_rng g;
    int mount, trial;
    const int trials = 200;
    tu_rng_init(&g, tu_seed("fuse coverage"));
    for (mount = 0; mount < 2; mount++) {
        int r1 = 0, r2 = 0, t1 = 0, t2 = 0;
        double med_r = 0.0, med_t = 0.0;
        for (trial = 0; trial < trials; trial++) {
            double rot, trans;
            gen(&s, &g, mount ? AXXB_EYE_TO_HAND : AXXB_EYE_IN_HAND, 60, SMOOTH, NOISY, 1.0);
            fill(&f, &s);
            ck_assert_int_eq(axxb__fuse_solve(&f, &ws, NULL, 1, &sol), AXXB_OK);
            ck_assert_int_eq(sol.outcome, AXXB__FUSE_OK);
            x_error(&sol.X, &s.X, &rot, &trans);
            r1 += rot <= sol.sigma_rot_rad, r2 += rot <= 2 * sol.sigma_rot_rad;
            t1 += trans <= sol.sigma_trans_m, t2 += trans <= 2 * sol.sigma_trans_m;
            med_r += rot / trials, med_t += trans / trials;
        }
        printf("fuse coverage %s (%d trials of 60): rotation %.3f / %.3f, translation %.3f / %.3f "
               "within 1 / 2 sigma; mean error %.3g deg, %.3g mm\n",
               mount ? "eye-to-hand" : "eye-in-hand", trials, (double)r1 / trials,
               (double)r2 / trials, (double)t1 / trials, (double)t2 / trials,
               med_r * 180 / AXXB_PI, med_t * 1000);
        ck_assert_int_ge(r1, (int)(0.55 * trials));
        ck_assert_int_le(r1, (int)(0.80 * trials));
        ck_assert_int_ge(r2, (int)(0.90 * trials));
        ck_assert_int_ge(t1, (int)(0.55 * trials));
        ck_assert_int_le(t1, (int)(0.80 * trials));
        ck_assert_int_ge(t2, (int)(0.90 * trials));
    }
}
END_TEST

/* Fewer than three samples determine nothing; three determine X but fit it exactly
 * (3n = 9 translation equations for tx, ty and the rotation), so nothing measures the
 * noise: the sigmas are unknown (infinite), not rounding's, on exact data and noisy
 * alike. The fourth sample leaves residuals, and sigmas of the noise's size. */
START_TEST(test_fuse_too_few_samples) {
    static scene s;
    axxb__fuse_stats f;
    axxb__fuse_solution sol;
    axxb_lsq_ws ws;
    tu_rng g;
    int i, noisy;
    for (noisy = 0; noisy <= 1; noisy++) {
        tu_rng_init(&g, 21);
        gen(&s, &g, AXXB_EYE_IN_HAND, 4, SMOOTH, noisy ? NOISY : NOISE_FREE, 1.0);
        axxb__fuse_clear(&f);
        for (i = 0; i <= 3; i++) {
            axxb_status st = axxb__fuse_solve(&f, &ws, NULL, 1, &sol);
            ck_assert_int_eq(st, i < 3 ? AXXB_ERR_TOO_FEW_MOTIONS : AXXB_OK);
            ck_assert_int_eq(sol.outcome, i < 3 ? AXXB__FUSE_TOO_FEW : AXXB__FUSE_OK);
            ck_assert(isinf(sol.sigma_rot_rad) && isinf(sol.sigma_trans_m));
            if (i == 3) ck_assert(isinf(sol.cov[0][0]) && isinf(sol.cov[5][5]) && sol.cov[0][1] == 0.0);
            axxb__fuse_add(&f, &s.Q[i], &s.C[i]);
        }
        ck_assert_int_eq(axxb__fuse_solve(&f, &ws, NULL, 1, &sol), AXXB_OK);
        ck_assert_int_eq(sol.outcome, AXXB__FUSE_OK);
        ck_assert(isfinite(sol.sigma_rot_rad) && isfinite(sol.sigma_trans_m));
        if (noisy) { /* NOISY's 1e-3 rad and 1e-3 m; far above rounding's ~1e-9 */
            ck_assert_double_ge(sol.sigma_rot_rad, 1e-5);
            ck_assert_double_ge(sol.sigma_trans_m, 1e-5);
        }
    }
}
END_TEST

/* Rotations about one axis: Rx maps the camera-side axis onto it, whatever else. */
static void expect_axis_mapped(const scene *s, const axxb__fuse_solution *sol, double tol) {
    axxb_rt truth;
    double kb[3], ka[3], d = 0.0;
    int k;
    ck_assert_double_ge(fabs(axxb__dot3(sol->unobservable_axis, s->axis)), 1 - tol);
    axxb__rt_from_tf(&truth, &s->X);
    for (k = 0; k < 3; k++)
        kb[k] = truth.R[0][k] * s->axis[0] + truth.R[1][k] * s->axis[1] +
                truth.R[2][k] * s->axis[2];
    axxb__mat3_vec(ka, AXXB__C3(sol->X.R), kb);
    for (k = 0; k < 3; k++) d = fmax(d, fabs(ka[k] - s->axis[k]));
    ck_assert_double_le(d, tol);
}

/* Rotations about one axis with the gripper translating across it (planar motion):
 * the translations fix the turn about the axis, and only tx along the axis is
 * unobservable (its own outcome): exact on exact data, from the singular-vector start,
 * whichever family of rotations that start lies in; with noise, to the noise. */
START_TEST(test_fuse_parallel_axes) {
    static fixture x;
    tu_rng g;
    int mount, noisy;
    tu_rng_init(&g, tu_seed("fuse parallel"));
    for (mount = 0; mount < 2; mount++)
        for (noisy = 0; noisy < 2; noisy++) {
            const scene *s = &x.s;
            const axxb__fuse_solution *sol = &x.sol;
            axxb_rt truth;
            double rot, trans, along, d[3];
            int k;
            gen_fill(&x, &g, mount, 60, SINGLE_AXIS, noisy);
            ck_assert_int_eq(axxb__fuse_solve(&x.f, &x.ws, NULL, 1, &x.sol), AXXB_OK);
            axxb__rt_from_tf(&truth, &s->X);
            x_error(&sol->X, &s->X, &rot, &trans);
            for (k = 0; k < 3; k++) d[k] = sol->X.t[k] - truth.t[k];
            along = axxb__dot3(d, sol->unobservable_axis);
            for (k = 0; k < 3; k++) d[k] -= along * sol->unobservable_axis[k];
            printf("fuse parallel axes (%s, %s): %s; spread %.3g %.3g %.3g, threshold %.3g; "
                   "rotation error %.3g deg, translation across the axis %.3g mm\n",
                   mount_name(mount), noisy ? "noisy" : "noise-free",
                   sol->outcome == AXXB__FUSE_NO_AXIS_TRANSLATION ? "turn determined"
                                                                  : "turn not determined",
                   sol->rotation_spread[0], sol->rotation_spread[1], sol->rotation_spread[2],
                   sol->spread_threshold, rot * 180.0 / AXXB_PI, 1e3 * axxb__norm3(d));
            expect_axis_mapped(s, sol, noisy ? 1e-2 : 1e-9);
            ck_assert(isinf(sol->sigma_rot_rad) && isinf(sol->sigma_trans_m));
#ifdef AXXB_NO_AXIS_TURN /* the turn is not searched for: the axis only */
            ck_assert_int_eq(sol->outcome, AXXB__FUSE_PARALLEL_AXES);
            continue;
#endif
            ck_assert_int_eq(sol->outcome, AXXB__FUSE_NO_AXIS_TRANSLATION);
            ck_assert_double_le(rot, noisy ? 0.01 : 1e-9);
            ck_assert_double_le(axxb__norm3(d), noisy ? 0.005 : 1e-9);
            /* from the truth, tx along the axis keeps its value (and on exact data the
             * rest is exact) */
            ck_assert_int_eq(axxb__fuse_solve(&x.f, &x.ws, &truth, 1, &x.sol), AXXB_OK);
            x_error(&sol->X, &s->X, &rot, &trans);
            along = axxb__dot3(sol->X.t, sol->unobservable_axis) -
                    axxb__dot3(truth.t, sol->unobservable_axis);
            ck_assert_double_le(fabs(along), 1e-12);
            if (!noisy) {
                ck_assert_double_le(rot, 1e-9);
                ck_assert_double_le(trans, 1e-9);
            }
        }
}
END_TEST

/* Rotations about a line fixed in the gripper (one joint moving): the camera's
 * translations are then those of a turn about that line, and X turned about the axis,
 * its translation turning with it, fits as well: the turn stays undetermined
 * (AXXB__FUSE_PARALLEL_AXES), and X is one of that family: every sample's chain closes. */
START_TEST(test_fuse_parallel_axes_turntable) {
    static fixture x;
    tu_rng g;
    int mount, n;
    tu_rng_init(&g, tu_seed("fuse turntable"));
    /* with noise, too: its curvature along the free turn is no information on it */
    for (n = 60; n <= MAXN; n += MAXN - 60)
        for (mount = 0; mount < 2; mount++) {
            gen(&x.s, &g, mount, n, TURNTABLE, NOISY, 1.0);
            fill(&x.f, &x.s);
            ck_assert_int_eq(axxb__fuse_solve(&x.f, &x.ws, NULL, 1, &x.sol), AXXB_OK);
            ck_assert_int_eq(x.sol.outcome, AXXB__FUSE_PARALLEL_AXES);
        }
    for (mount = 0; mount < 2; mount++) {
        const axxb__fuse_solution *sol = &x.sol;
        axxb_rt truth;
        gen_fill(&x, &g, mount, 60, TURNTABLE, 0);
        ck_assert_int_eq(axxb__fuse_solve(&x.f, &x.ws, NULL, 1, &x.sol), AXXB_OK);
        ck_assert_int_eq(sol->outcome, AXXB__FUSE_PARALLEL_AXES);
        expect_axis_mapped(&x.s, sol, 1e-9);
        ck_assert_double_le(sol->residual_trans_m, 1e-6); /* ~1e-8: the ty' block is ill-
                                                              conditioned on one turn */
        axxb__rt_from_tf(&truth, &x.s.X);
        ck_assert_int_eq(axxb__fuse_solve(&x.f, &x.ws, &truth, 1, &x.sol), AXXB_OK);
        ck_assert_int_eq(sol->outcome, AXXB__FUSE_PARALLEL_AXES);
        expect_axis_mapped(&x.s, sol, 1e-9);
        ck_assert_double_le(sol->residual_trans_m, 1e-6);
    }
}
END_TEST

START_TEST(test_fuse_pure_translation) {
    static fixture x;
    tu_rng g;
    int c;
    tu_rng_init(&g, tu_seed("fuse pure translation"));
    for (c = 0; c < 4; c++) {
        int mount = c / 2, noisy = c % 2;
        axxb_rt prev;
        double rot, trans;
        /* the study's 200 samples when noisy (0.13 / 0.03 deg measured there); X_prev
         * the truth with tx 0.25 m off */
        gen_fill(&x, &g, mount, noisy ? 200 : 30, PURE_TRANSLATION, noisy);
        axxb__rt_from_tf(&prev, &x.s.X);
        prev.t[0] += 0.25;
        ck_assert_int_eq(axxb__fuse_solve(&x.f, &x.ws, &prev, 1, &x.sol), AXXB_OK);
        ck_assert_int_eq(x.sol.outcome, AXXB__FUSE_NO_ROTATION);
        x_error(&x.sol.X, &x.s.X, &rot, &trans);
        printf("fuse pure translation (%s, %s): rotation error %.3g deg, threshold %.3g, "
               "spread %.3g %.3g %.3g\n",
               mount_name(mount), noisy ? "noisy" : "noise-free", rot * 180 / AXXB_PI,
               x.sol.spread_threshold, x.sol.rotation_spread[0], x.sol.rotation_spread[1],
               x.sol.rotation_spread[2]);
        ck_assert_double_le(rot, noisy ? 0.5 * AXXB_PI / 180 : 1e-9);
        /* tx is not determined: it stays where it was */
        ck_assert(memcmp(x.sol.X.t, prev.t, sizeof prev.t) == 0);
        ck_assert(isinf(x.sol.sigma_trans_m));
    }
}
END_TEST

START_TEST(test_fuse_translation_on_a_line_determines_nothing) {
    static scene s;
    axxb__fuse_stats f;
    axxb__fuse_solution sol;
    axxb_lsq_ws ws;
    tu_rng g;
    int noisy;
    tu_rng_init(&g, 23);
    for (noisy = 0; noisy < 2; noisy++) {
        gen(&s, &g, AXXB_EYE_IN_HAND, 40, LINE, noisy ? NOISY : NOISE_FREE, 1.0);
        fill(&f, &s);
        ck_assert_int_eq(axxb__fuse_solve(&f, &ws, NULL, 1, &sol), AXXB_OK);
        ck_assert_int_eq(sol.outcome, AXXB__FUSE_NO_MOTION);
    }
}
END_TEST

START_TEST(test_fuse_nonfinite_stats_fail) {
    static scene s;
    axxb__fuse_stats f;
    axxb__fuse_solution sol;
    axxb_lsq_ws ws;
    axxb_rt X;
    double L[9][9], b[9], s2r, s2t, ty[3] = {0, 0, 0};
    tu_rng g;
    tu_rng_init(&g, 24);
    gen(&s, &g, AXXB_EYE_IN_HAND, 20, SMOOTH, NOISY, 1.0);
    fill(&f, &s);
    f.K[4][7] = NAN;
    memset(&sol, 0x5a, sizeof sol);
    ck_assert_int_eq(axxb__fuse_solve(&f, &ws, NULL, 1, &sol), AXXB_ERR_SOLVER);
    ck_assert_int_eq((int)sol.outcome, 0x5a5a5a5a); /* untouched */
    axxb__rt_from_tf(&X, &s.X);
    ck_assert_int_eq(axxb__fuse_information(&f, &X, ty, L, b, &s2r, &s2t), AXXB_ERR_SOLVER);
    ck_assert_int_eq(axxb__fuse_refine(&f, &ws, &X, ty, 1), AXXB_ERR_SOLVER);
    fill(&f, &s);
    f.Tcc[2][2] = INFINITY;
    ck_assert_int_eq(axxb__fuse_solve(&f, &ws, NULL, 1, &sol), AXXB_ERR_SOLVER);
}
END_TEST

/* Aliasing: X_prev may be the solution's own X. */
START_TEST(test_fuse_prev_may_alias_solution) {
    static scene s;
    axxb__fuse_stats f;
    axxb__fuse_solution a, b;
    axxb_lsq_ws ws;
    tu_rng g;
    tu_rng_init(&g, 25);
    gen(&s, &g, AXXB_EYE_TO_HAND, 30, SMOOTH, NOISY, 1.0);
    fill(&f, &s);
    ck_assert_int_eq(axxb__fuse_solve(&f, &ws, NULL, 1, &a), AXXB_OK);
    b = a;
    ck_assert_int_eq(axxb__fuse_solve(&f, &ws, &a.X, 1, &a), AXXB_OK);
    ck_assert_int_eq(axxb__fuse_solve(&f, &ws, &b.X, 1, &b), AXXB_OK);
    expect_same_solution(&a, &b);
}
END_TEST

Suite *fuse_suite(void) {
    Suite *s = suite_create("fuse");
    TCase *tc = tcase_create("fuse");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, test_fuse_noise_free_recovers_x);
    tcase_add_test(tc, test_fuse_incremental_equals_one_shot);
    tcase_add_test(tc, test_fuse_statistics_match_brute_force);
    tcase_add_test(tc, test_fuse_joint_step_against_finite_differences);
    tcase_add_test(tc, test_fuse_unit_invariance);
    tcase_add_test(tc, test_fuse_translations_in_another_unit_are_inconsistent);
    tcase_add_test(tc, test_fuse_covariance_is_calibrated);
    tcase_add_test(tc, test_fuse_too_few_samples);
    tcase_add_test(tc, test_fuse_parallel_axes);
    tcase_add_test(tc, test_fuse_parallel_axes_turntable);
    tcase_add_test(tc, test_fuse_pure_translation);
    tcase_add_test(tc, test_fuse_translation_on_a_line_determines_nothing);
    tcase_add_test(tc, test_fuse_nonfinite_stats_fail);
    tcase_add_test(tc, test_fuse_prev_may_alias_solution);
    suite_add_tcase(s, tc);
    return s;
}
