/*
 * backend_agree.c -- the LAPACK back end (solve.c) and the builtin one
 * (solve_builtin.c) give the same answers, within AGREE_TOL relative.
 *
 * Both back ends define axxb__lsq_solve, so one program cannot link both as they
 * are. The build (embedded/embedded.mk) links the library twice: once over LAPACK as
 * usual, and once over the builtin back end as one relocatable object whose axxb_*
 * symbols objcopy renamed bi_axxb_*. So the second copy is the whole calibrator,
 * exactly the code a firmware runs, and a stream pushed through both copies is
 * compared estimate by estimate.
 *
 * Usage: backend_agree [STREAM]...  Every STREAM (the default pose layout of
 * DESIGN.md section 5, mount from its "# mount:" line) is pushed through both
 * calibrators in the paper and the traditional mode.
 *
 * How "relative" is measured:
 *   least-squares solution x:  |x_L - x_B|_inf / |x_L|_inf (and the same against the
 *                              exact answer x*, where the test knows it);
 *   eigenvalues of A^T A:      max_i |l_L,i - l_B,i| / l_L,0 (both are backward
 *                              stable in norm: l_i is fixed to eps |A^T A|, not to
 *                              eps l_i);
 *   condition estimates:       not compared: LAPACK's is dtrcon's 1-norm estimate,
 *                              the builtin's the exact 2-norm ratio; both must call a
 *                              rank-deficient system singular (below 1e-12);
 *   estimate X = [R t]:        max( max_ij |R_L - R_B|_ij, |t_L - t_B|_2 / |t_L|_2 ),
 *                              rotation entries on their unit scale, translation
 *                              relative to its length;
 *   pair conditioning c:       |c_L - c_B| / c_L;
 *   residuals (rot, trans):    |rot_L - rot_B| in radians, like R's entries, and
 *                              |trans_L - trans_B| / |t_L|_2, like t: residuals of a
 *                              noise-free stream are rounding noise, which agrees only
 *                              on the scale of X, not relative to itself.
 * Every decision (status, outcome, solve status, calibration count) must be equal.
 *
 * Where 1e-10 cannot hold. Two backward-stable solvers each come within about
 * kappa eps of the exact answer, in different directions, so their difference is
 * kappa eps too: below 1e-10 up to kappa ~ 1e5, not beyond. The random systems
 * past that check each back end against the exact answer instead. In the
 * traditional mode (consecutive motions, no selection) the calibrator accepts
 * joint systems up to kappa 1e10 (pair.c's JOINT_RANK_TOL); on noisy data, pairs of
 * small consecutive motions (residuals of 0.01 to 0.05 rad, some with |t| of metres
 * to kilometres) give estimates the data fix only to ~1e-9. There the agreement
 * asked is ILL_POSED_TOL, and the calibrations past AGREE_TOL are counted and
 * printed. Two LAPACK drivers (dgelss, dgelsd) differ there by as much: 2.3e-9 on
 * ethz-robot-arm-stream.txt.
 */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"
#include "testutil.h"

#define AGREE_TOL 1e-10
#define ILL_POSED_TOL 1e-8
/* Past the kappa where back ends can agree: each is within this many kappa eps of
 * the exact answer (measured: up to 1.2 for either). */
#define ACCURACY_KAPPA_EPS 10.0

/* The library over the builtin back end, renamed (see the top of this file). */
axxb_status bi_axxb__lsq_solve(axxb_lsq_ws *ws, int m, int n, double x[], double *rcond);
axxb_status bi_axxb__psd_eigenvalues(axxb_lsq_ws *ws, int n);
axxb_status bi_axxb_init(axxb_calib *c, const axxb_config *cfg);
axxb_status bi_axxb_push(axxb_calib *c, const axxb_tf *T_base_gripper,
                         const axxb_tf *T_camera_target, axxb_result *result);

static double rel_diff(double a, double b, double scale) { return fabs(a - b) / scale; }

static double max2(double a, double b) { return a > b ? a : b; }

/* ---- random systems ----------------------------------------------------------- */

/* q (column-major, m x n, n <= m) <- orthonormal columns: Gram-Schmidt, twice, on a
 * Gaussian matrix (the second pass restores orthogonality lost to rounding). */
static void random_orthonormal(tu_rng *g, double *q, int m, int n) {
    int i, j, k, pass;
    for (i = 0; i < m * n; i++) q[i] = tu_gauss(g);
    for (j = 0; j < n; j++) {
        double *qj = q + j * m, nrm = 0.0;
        for (pass = 0; pass < 2; pass++)
            for (k = 0; k < j; k++) {
                double d = 0.0, *qk = q + k * m;
                for (i = 0; i < m; i++) d += qk[i] * qj[i];
                for (i = 0; i < m; i++) qj[i] -= d * qk[i];
            }
        for (i = 0; i < m; i++) nrm += qj[i] * qj[i];
        for (i = 0; i < m; i++) qj[i] /= sqrt(nrm);
    }
}

typedef enum { RHS_CONSISTENT, RHS_RANDOM } rhs_kind;

/* ws <- A = U diag(sigma) V^T with sigma log-spaced from 1 down to 1/kappa (then the
 * last `null` of them set to 0: a rank-deficient A), and b = A x_true, or b random.
 * xmin <- the exact minimum-norm solution of a consistent system: x_true projected
 * onto the row space, V_r V_r^T x_true. */
static void random_system(tu_rng *g, axxb_lsq_ws *ws, int m, int n, double kappa, int null,
                          rhs_kind rhs, double xmin[]) {
    double u[AXXB_LSQ_MAX_ROWS * AXXB_LSQ_MAX_COLS], v[AXXB_LSQ_MAX_COLS * AXXB_LSQ_MAX_COLS];
    double sigma[AXXB_LSQ_MAX_COLS], xt[AXXB_LSQ_MAX_COLS];
    int i, j, k;
    random_orthonormal(g, u, m, n);
    random_orthonormal(g, v, n, n);
    for (k = 0; k < n; k++) {
        sigma[k] = k >= n - null ? 0.0 : pow(kappa, -(double)k / (double)(n > 1 ? n - 1 : 1));
        xt[k] = tu_uniform(g, -1.0, 1.0);
    }
    for (i = 0; i < m; i++)
        for (j = 0; j < n; j++) {
            double a = 0.0;
            for (k = 0; k < n; k++) a += u[k * m + i] * sigma[k] * v[k * n + j];
            ws->a[j * m + i] = a;
        }
    for (i = 0; i < m; i++) {
        ws->b[i] = 0.0;
        if (rhs == RHS_RANDOM) ws->b[i] = tu_uniform(g, -1.0, 1.0);
        else
            for (j = 0; j < n; j++) ws->b[i] += ws->a[j * m + i] * xt[j];
    }
    for (j = 0; j < n; j++) xmin[j] = 0.0;
    for (k = 0; k < n - null; k++) {
        double d = 0.0;
        for (j = 0; j < n; j++) d += v[k * n + j] * xt[j];
        for (j = 0; j < n; j++) xmin[j] += d * v[k * n + j];
    }
}

typedef enum {
    CHECK_AGREE, /* the back ends agree to AGREE_TOL */
    CHECK_EXACT  /* each back end is within ACCURACY_KAPPA_EPS kappa eps of x* */
} system_check;

typedef struct {
    const char *name;
    double kappa;
    int null;
    rhs_kind rhs;
    system_check check;
} system_class;

/* Worst differences over systems of one class and size: between the back ends
 * (x, s) and of each from the exact solution (lapack, builtin; consistent b only). */
typedef struct {
    double x, s, lapack, builtin;
    double rcond_l, rcond_b; /* largest condition estimates seen (rank-deficient class) */
} system_worst;

static double vec_rel(const double *a, const double *ref, int n) {
    double d = 0.0, r = 0.0;
    int i;
    for (i = 0; i < n; i++) {
        d = max2(d, fabs(a[i] - ref[i]));
        r = max2(r, fabs(ref[i]));
    }
    return r > 0.0 ? d / r : d;
}

/* ws->a <- A^T A (n x n, leading dimension n) for the m x n A in sys->a. */
static void normal_matrix(axxb_lsq_ws *ws, const axxb_lsq_ws *sys, int m, int n) {
    int i, j, k;
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
            double a = 0.0;
            for (k = 0; k < m; k++) a += sys->a[i * m + k] * sys->a[j * m + k];
            ws->a[j * n + i] = a;
        }
}

static void compare_systems(tu_rng *g, const system_class *cls, int m, int n, int trials,
                            system_worst *w) {
    static axxb_lsq_ws sys, wl, wb;
    double xl[AXXB_LSQ_MAX_COLS], xb[AXXB_LSQ_MAX_COLS], xmin[AXXB_LSQ_MAX_COLS];
    double rl, rb;
    int t, i;
    memset(w, 0, sizeof *w);
    for (t = 0; t < trials; t++) {
        random_system(g, &sys, m, n, cls->kappa, cls->null, cls->rhs, xmin);
        wl = wb = sys;
        ck_assert_int_eq(axxb__lsq_solve(&wl, m, n, xl, &rl), AXXB_OK);
        ck_assert_int_eq(bi_axxb__lsq_solve(&wb, m, n, xb, &rb), AXXB_OK);
        w->rcond_l = max2(w->rcond_l, rl);
        w->rcond_b = max2(w->rcond_b, rb);
        normal_matrix(&wl, &sys, m, n);
        normal_matrix(&wb, &sys, m, n);
        ck_assert_int_eq(axxb__psd_eigenvalues(&wl, n), AXXB_OK);
        ck_assert_int_eq(bi_axxb__psd_eigenvalues(&wb, n), AXXB_OK);
        for (i = 0; i < n; i++) w->s = max2(w->s, rel_diff(wl.s[i], wb.s[i], wl.s[0]));
        if (cls->null) continue; /* no solution to compare: both must say singular */
        w->x = max2(w->x, vec_rel(xb, xl, n));
        if (cls->rhs == RHS_CONSISTENT) {
            w->lapack = max2(w->lapack, vec_rel(xl, xmin, n));
            w->builtin = max2(w->builtin, vec_rel(xb, xmin, n));
        }
    }
}

START_TEST(test_random_systems_agree) {
    static const system_class classes[] = {
        {"well, kappa 1e1, random b", 1e1, 0, RHS_RANDOM, CHECK_AGREE},
        {"well, kappa 1e1, consistent b", 1e1, 0, RHS_CONSISTENT, CHECK_AGREE},
        {"bad, kappa 1e4, consistent b", 1e4, 0, RHS_CONSISTENT, CHECK_AGREE},
        {"bad, kappa 1e8, consistent b", 1e8, 0, RHS_CONSISTENT, CHECK_EXACT},
        {"rank-deficient by 2, kappa 1e2", 1e2, 2, RHS_CONSISTENT, CHECK_EXACT},
    };
    static const int sizes[3][2] = {{6, 3}, {18, 9}, {24, 12}};
    tu_rng g;
    size_t c;
    int z;
    tu_rng_init(&g, tu_seed("agree-systems"));
    printf("random systems, 1000 a row: worst relative difference lapack-builtin (x, and\n"
           "the eigenvalues s of A^T A), and from the exact solution (consistent b)\n");
    for (c = 0; c < sizeof classes / sizeof classes[0]; c++)
        for (z = 0; z < 3; z++) {
            const system_class *cls = &classes[c];
            system_worst w;
            double exact_tol = ACCURACY_KAPPA_EPS * cls->kappa * DBL_EPSILON;
            compare_systems(&g, cls, sizes[z][0], sizes[z][1], 1000, &w);
            printf("  %-31s %2d x %2d  x %.1e  s %.1e", cls->name, sizes[z][0], sizes[z][1],
                   w.x, w.s);
            if (cls->rhs == RHS_CONSISTENT)
                printf("  exact: lapack %.1e builtin %.1e", w.lapack, w.builtin);
            if (cls->null)
                printf("  largest rcond: lapack %.1e builtin %.1e", w.rcond_l, w.rcond_b);
            printf("\n");
            fflush(stdout);
            ck_assert_double_le(w.s, AGREE_TOL);
            if (cls->check == CHECK_AGREE) ck_assert_double_le(w.x, AGREE_TOL);
            if (cls->null) {
                /* a rank-deficient system has no solution to agree on: both back
                 * ends must report it singular */
                ck_assert_double_lt(w.rcond_l, 1e-12);
                ck_assert_double_lt(w.rcond_b, 1e-12);
            } else if (cls->check == CHECK_EXACT) {
                ck_assert_double_le(w.builtin, exact_tol);
                ck_assert_double_le(w.lapack, exact_tol);
            }
        }
}
END_TEST

/* ---- streams through both calibrators --------------------------------------- */

typedef struct {
    axxb_calib lapack, builtin;
    double tol; /* what X, the conditioning and the residuals must agree to */
    uint64_t pushes, calibrations, mismatches, over; /* over: calibrations past AGREE_TOL */
    double x, cond, resid; /* worst relative differences */
} stream_run;

static void run_init(stream_run *r, axxb_mount mount, axxb_mode mode) {
    axxb_config cfg;
    axxb_config_default(&cfg);
    cfg.mount = mount;
    cfg.mode = mode;
    ck_assert_int_eq(axxb_init(&r->lapack, &cfg), AXXB_OK);
    ck_assert_int_eq(bi_axxb_init(&r->builtin, &cfg), AXXB_OK);
    r->tol = mode == AXXB_MODE_PAPER ? AGREE_TOL : ILL_POSED_TOL;
    r->pushes = r->calibrations = r->mismatches = r->over = 0;
    r->x = r->cond = r->resid = 0.0;
}

static double t_norm(const axxb_tf *T) {
    const double t[3] = {T->m[0][3], T->m[1][3], T->m[2][3]};
    return axxb__norm3(t);
}

/* Relative to |t_L|, or absolute for t_L = 0. */
static double t_rel(double d, const axxb_tf *L) { return t_norm(L) > 0.0 ? d / t_norm(L) : d; }

static double x_diff(const axxb_tf *L, const axxb_tf *B) {
    double d = 0.0, dt[3];
    int i, j;
    for (i = 0; i < 3; i++) {
        for (j = 0; j < 3; j++) d = max2(d, fabs(L->m[i][j] - B->m[i][j]));
        dt[i] = L->m[i][3] - B->m[i][3];
    }
    return max2(d, t_rel(axxb__norm3(dt), L));
}

/* fresh: the estimate was made by this push (not carried over from an earlier one). */
static void compare_estimates(stream_run *r, const axxb_estimate *L, const axxb_estimate *B,
                              int fresh) {
    double dx;
    if (L->status != B->status || L->calibrations != B->calibrations || L->sample != B->sample) {
        r->mismatches++;
        return;
    }
    if (L->status != AXXB_OK) return;
    dx = x_diff(&L->X, &B->X);
    r->over += fresh && dx > AGREE_TOL ? 1u : 0u;
    r->x = max2(r->x, dx);
    r->cond = max2(r->cond, rel_diff(L->pair_conditioning, B->pair_conditioning,
                                     L->pair_conditioning));
    r->resid = max2(r->resid, fabs(L->residual_rot_rad - B->residual_rot_rad));
    r->resid = max2(r->resid, t_rel(fabs(L->residual_trans_m - B->residual_trans_m), &L->X));
}

static void push_both(stream_run *r, const axxb_tf *T_bg, const axxb_tf *T_ct) {
    axxb_result rl, rb;
    axxb_status sl = axxb_push(&r->lapack, T_bg, T_ct, &rl);
    axxb_status sb = bi_axxb_push(&r->builtin, T_bg, T_ct, &rb);
    r->pushes++;
    if (sl != sb || (sl == AXXB_OK && (rl.outcome != rb.outcome ||
                                       rl.solve_status != rb.solve_status))) {
        r->mismatches++;
        if (getenv("AGREE_DEBUG"))
            printf("    sample %llu: lapack %s/%s builtin %s/%s cond %.3g\n",
                   (unsigned long long)rl.sample, axxb_outcome_name(rl.outcome),
                   axxb_status_name(rl.solve_status), axxb_outcome_name(rb.outcome),
                   axxb_status_name(rb.solve_status), rl.estimate.pair_conditioning);
        return;
    }
    if (sl != AXXB_OK) return;
    r->calibrations += rl.calibrated ? 1u : 0u;
    compare_estimates(r, &rl.estimate, &rb.estimate, rl.calibrated);
}

static const char *mode_name(axxb_mode mode) {
    return mode == AXXB_MODE_PAPER ? "paper" : "traditional";
}

/* Prints the run's line and holds it to its tolerance. */
static void expect_agreement(const char *name, axxb_mode mode, const stream_run *r) {
    printf("  %-34s %-11s %5llu samples %4llu calibrations  X %.1e  cond %.1e  resid %.1e",
           name, mode_name(mode), (unsigned long long)r->pushes,
           (unsigned long long)r->calibrations, r->x, r->cond, r->resid);
    if (r->over) printf("  (%llu past %g)", (unsigned long long)r->over, AGREE_TOL);
    if (r->mismatches) printf("  %llu DECISIONS DIFFER", (unsigned long long)r->mismatches);
    printf("\n");
    fflush(stdout);
    ck_assert_uint_eq(r->mismatches, 0);
    ck_assert_double_le(r->x, r->tol);
    ck_assert_double_le(r->cond, r->tol);
    ck_assert_double_le(r->resid, r->tol);
}

/* ---- pose stream files ------------------------------------------------------- */

/* Splits a line (comment already cut) into at most max numbers at spaces, tabs and
 * commas. Returns the count, or -1 when a field is not a number or there are more. */
static int parse_numbers(char *line, double *v, int max) {
    int n = 0;
    char *p = line;
    for (;;) {
        char *end;
        p += strspn(p, " \t,\r\n");
        if (*p == '\0') return n;
        if (n == max) return -1;
        v[n] = strtod(p, &end);
        if (end == p) return -1;
        n++;
        p = end;
    }
}

/* One line: 1 and the sample, 0 for a blank or comment line (noting the mount of a
 * "# mount:" line), -1 for a line that is not a valid sample. */
static int parse_line(char *line, axxb_mount *mount, axxb_tf *T_bg, axxb_tf *T_ct) {
    double v[16];
    char *hash = strchr(line, '#');
    int n;
    if (hash != NULL) {
        if (strncmp(hash, "# mount:", 8) == 0)
            *mount = strstr(hash, "eye-to-hand") ? AXXB_EYE_TO_HAND : AXXB_EYE_IN_HAND;
        *hash = '\0';
    }
    n = parse_numbers(line, v, 16);
    if (n == 0) return 0;
    if (n != 15 || axxb_tf_from_quat(T_bg, v + 1, v + 4, AXXB_DEFAULT_QUATERNION_TOL) != AXXB_OK ||
        axxb_tf_from_quat(T_ct, v + 8, v + 11, AXXB_DEFAULT_QUATERNION_TOL) != AXXB_OK)
        return -1;
    return 1;
}

/* The mount a file's header names (eye-in-hand when none does). */
static axxb_mount file_mount(FILE *f) {
    char line[1024];
    axxb_mount mount = AXXB_EYE_IN_HAND;
    axxb_tf a, b;
    while (fgets(line, sizeof line, f) != NULL && line[0] == '#')
        (void)parse_line(line, &mount, &a, &b);
    rewind(f);
    return mount;
}

static const char *base_name(const char *path) {
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

static void run_file(const char *path, axxb_mode mode) {
    static stream_run r;
    char line[1024];
    FILE *f = fopen(path, "r");
    axxb_mount mount;
    axxb_tf T_bg, T_ct;
    unsigned long skipped = 0;
    ck_assert_msg(f != NULL, "cannot open %s", path);
    mount = file_mount(f);
    run_init(&r, mount, mode);
    while (fgets(line, sizeof line, f) != NULL) {
        int k = parse_line(line, &mount, &T_bg, &T_ct);
        if (k > 0) push_both(&r, &T_bg, &T_ct);
        skipped += k < 0 ? 1u : 0u;
    }
    fclose(f);
    if (skipped)
        printf("    (%s: %lu lines not valid samples, skipped)\n", base_name(path), skipped);
    ck_assert_uint_gt(r.pushes, 0);
    expect_agreement(base_name(path), mode, &r);
}

static char **g_files;
static int g_nfiles;

START_TEST(test_stream_files_agree) {
    run_file(g_files[_i / 2], _i % 2 ? AXXB_MODE_TRADITIONAL : AXXB_MODE_PAPER);
}
END_TEST

/* ---- random streams made here -------------------------------------------------- */

/* A stream of n random robot poses for a random X; with noise > 0, every camera pose
 * is off by a random motion of up to `noise` rad and `noise` m. */
static void run_random_stream(uint64_t seed, axxb_mount mount, axxb_mode mode, double noise) {
    static stream_run r;
    tu_rng g;
    axxb_tf X, W;
    int i;
    char name[64];
    tu_rng_init(&g, seed);
    tu_random_tf(&g, &X, 0.2, 3.0, 0.2);
    tu_random_tf(&g, &W, 0.0, AXXB_PI, 1.0);
    run_init(&r, mount, mode);
    for (i = 0; i < 400; i++) {
        axxb_tf T_bg, T_ct, N;
        tu_random_tf(&g, &T_bg, 0.0, AXXB_PI, 0.4);
        tu_camera_pose(&T_ct, mount, &X, &W, &T_bg);
        if (noise > 0.0) {
            tu_random_tf(&g, &N, 0.0, noise, noise);
            axxb_tf_mul(&T_ct, &T_ct, &N);
        }
        push_both(&r, &T_bg, &T_ct);
    }
    snprintf(name, sizeof name, "random %s, noise %g", mount ? "eye-to-hand" : "eye-in-hand",
             noise);
    expect_agreement(name, mode, &r);
}

START_TEST(test_random_streams_agree) {
    static const double noise[3] = {0.0, 1e-3, 1e-2};
    uint64_t seed = tu_seed("agree-streams");
    run_random_stream(seed + (uint64_t)_i, (axxb_mount)(_i % 2), (axxb_mode)(_i / 2 % 2),
                      noise[_i / 4]);
}
END_TEST

int main(int argc, char **argv) {
    Suite *s = suite_create("backend-agreement");
    TCase *tc = tcase_create("agree");
    SRunner *sr;
    int failed;
    g_files = argv + 1;
    g_nfiles = argc - 1;
    printf("LAPACK vs builtin back end, tolerance %g relative\n", AGREE_TOL);
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, test_random_systems_agree);
    tcase_add_loop_test(tc, test_random_streams_agree, 0, 12);
    if (g_nfiles > 0) tcase_add_loop_test(tc, test_stream_files_agree, 0, 2 * g_nfiles);
    suite_add_tcase(s, tc);
    sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
