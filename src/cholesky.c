/*
 * cholesky.c -- a small dense Cholesky factorisation, for the symmetric positive
 * definite systems that need many right-hand sides of one matrix (the fused solve's
 * covariance and inverse iteration, the batch refinement's per-sample whitening and
 * covariance): the back end (axxb__lsq_solve) destroys its matrix on every solve.
 */
#include <math.h>
#include <stddef.h>

#include "internal.h"

int axxb__cholesky(double *A, int ld, int n) {
    int i, j, k;
    for (j = 0; j < n; j++) {
        double d = AXXB__EL(A, ld, j, j);
        for (k = 0; k < j; k++) d -= AXXB__EL(A, ld, j, k) * AXXB__EL(A, ld, j, k);
        if (!(d > 0.0)) return -1;
        d = sqrt(d);
        AXXB__EL(A, ld, j, j) = d;
        for (i = j + 1; i < n; i++) {
            double s = AXXB__EL(A, ld, i, j);
            for (k = 0; k < j; k++) s -= AXXB__EL(A, ld, i, k) * AXXB__EL(A, ld, j, k);
            AXXB__EL(A, ld, i, j) = s / d;
        }
    }
    return 0;
}

void axxb__cholesky_forward(const double *L, int ld, int n, double x[]) {
    int i, k;
    for (i = 0; i < n; i++) {
        for (k = 0; k < i; k++) x[i] -= AXXB__EL(L, ld, i, k) * x[k];
        x[i] /= AXXB__EL(L, ld, i, i);
    }
}

void axxb__cholesky_solve(const double *L, int ld, int n, double x[]) {
    int i, k;
    axxb__cholesky_forward(L, ld, n, x);
    for (i = n - 1; i >= 0; i--) {
        for (k = i + 1; k < n; k++) x[i] -= AXXB__EL(L, ld, k, i) * x[k];
        x[i] /= AXXB__EL(L, ld, i, i);
    }
}
