/*
 * fuzz_batch.c -- libFuzzer target for axxb_refine_batch.
 *
 * Input: byte 0 picks the mount and the noise level (1 to 1e-11 rad and m, or none);
 * byte 1 the number of samples (50 to 177); then X, the chain's constant Y, the start's
 * error and per sample the robot pose, its noise and, by marker bytes, an outlier
 * camera pose, a NaN, a huge coordinate or an exact repeat of the previous sample. The
 * input runs out into zeros. The chains are consistent up to the noise, so the fit's ok
 * path is reached as well as its failures.
 *
 * Beyond "no crash, no sanitizer report, no hang" it checks:
 *   - on AXXB_OK: X a rigid transform, the covariance finite with a non-negative
 *     diagonal and the sigmas its traces' roots, the counts adding up to n and at least
 *     50 in the fit;
 *   - on any other status: the estimate untouched, bit for bit;
 *   - the same input gives the same bits twice.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "axxb.h"

typedef struct {
    const uint8_t *p;
    size_t n;
} cursor;

static int next(cursor *c) {
    if (c->n == 0) return 0;
    c->n--;
    return *c->p++;
}

/* a signed value in [-1, 1) */
static double unit(cursor *c) { return ((double)next(c) - 128.0) / 128.0; }

static void pose(cursor *c, axxb_tf *T, double rot, double trans) {
    double r[3], t[3];
    int i;
    for (i = 0; i < 3; i++) r[i] = rot * unit(c);
    for (i = 0; i < 3; i++) t[i] = trans * unit(c);
    if (axxb_tf_from_rvec(T, t, r) != AXXB_OK) abort(); /* |r| < 6 rad */
}

/* T <- T perturbed by noise from the input, sigma a component */
static void perturb(cursor *c, axxb_tf *T, double sigma) {
    axxb_tf D, out;
    if (sigma == 0.0) return;
    pose(c, &D, sigma, sigma);
    axxb_tf_mul(&out, T, &D);
    *T = out;
}

#define MAX_N 177

/* est <- the start built from the input, *start <- a copy of it, then the refinement */
static axxb_status refine(uint8_t mode, const uint8_t *data, size_t size, axxb_estimate *est,
                          axxb_estimate *start, axxb_batch_info *info, size_t *n_out) {
    static axxb_tf A[MAX_N], B[MAX_N];
    cursor c;
    axxb_tf X, Y, Xinv, Linv, T;
    axxb_mount mount = (mode & 1) ? AXXB_EYE_TO_HAND : AXXB_EYE_IN_HAND;
    int level = (mode >> 1) % 13;
    double sigma = level == 12 ? 0.0 : pow(10.0, -(double)level);
    size_t n, i;
    c.p = data;
    c.n = size;
    n = 50 + (size_t)next(&c) % (MAX_N - 49);
    pose(&c, &X, 3.0, 1.0);
    pose(&c, &Y, 3.0, 1.0);
    axxb_tf_inv(&Xinv, &X);
    for (i = 0; i < n; i++) {
        int marker = next(&c);
        pose(&c, &A[i], 3.0, 0.8);
        /* eye-in-hand: Y = A X B; eye-to-hand: Y = A^-1 X B */
        if (mount == AXXB_EYE_IN_HAND) {
            axxb_tf_inv(&Linv, &A[i]);
            axxb_tf_mul(&T, &Linv, &Y);
        } else
            axxb_tf_mul(&T, &A[i], &Y);
        axxb_tf_mul(&B[i], &Xinv, &T);
        perturb(&c, &A[i], sigma);
        perturb(&c, &B[i], 2.0 * sigma);
        if (marker == 255) pose(&c, &B[i], 3.0, 2.0);        /* an outlier */
        if (marker == 254) B[i].m[1][1] = NAN;                /* invalid */
        if (marker == 253) A[i].m[0][3] = 1e31;               /* beyond 1e30 */
        if (marker == 252 && i > 0) {                         /* a repeat */
            A[i] = A[i - 1];
            B[i] = B[i - 1];
        }
    }
    memset(est, 0, sizeof *est);
    est->status = AXXB_OK;
    est->X = X;
    {
        /* the start: up to 0.3 rad and 0.1 m off, often much less */
        double scale = ldexp(1.0, -(next(&c) % 24));
        axxb_tf D, out;
        pose(&c, &D, 0.3 * scale, 0.1 * scale);
        axxb_tf_mul(&out, &est->X, &D);
        est->X = out;
    }
    *n_out = n;
    *start = *est;
    return axxb_refine_batch(est, mount, A, B, n, info);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    axxb_estimate est, again, start;
    axxb_batch_info info, info2;
    axxb_status st, st2;
    size_t n, n2;
    int i;
    if (size < 1) return 0;
    st = refine(data[0], data + 1, size - 1, &est, &start, &info, &n);
    st2 = refine(data[0], data + 1, size - 1, &again, &start, &info2, &n2);
    if (st != st2 || memcmp(&est, &again, sizeof est) != 0) abort();
    if (st == AXXB_OK) {
        double tr = 0.0, tt = 0.0;
        if (axxb_tf_check(&est.X, 1e-6) != AXXB_OK) abort();
        for (i = 0; i < 36; i++)
            if (!isfinite(est.cov[i / 6][i % 6])) abort();
        for (i = 0; i < 3; i++) {
            if (!(est.cov[i][i] >= 0.0) || !(est.cov[3 + i][3 + i] >= 0.0)) abort();
            tr += est.cov[i][i];
            tt += est.cov[3 + i][3 + i];
        }
        if (est.sigma_rot_rad != sqrt(tr) || est.sigma_trans_m != sqrt(tt)) abort();
        if (info.samples_used + info.samples_rejected + info.samples_invalid +
                info.samples_repeated !=
            n)
            abort();
        if (info.samples_used < 50) abort();
        if (!(info.robot_rot_rad > 0.0) || !(info.camera_rot_rad > 0.0) || !(info.trans_m > 0.0))
            abort();
    } else if (memcmp(&est, &start, sizeof est) != 0) {
        abort(); /* a failure leaves the estimate as it was */
    }
    return 0;
}
