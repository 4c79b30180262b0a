/*
 * solve.c -- the least-squares back end over LAPACK.
 *
 * One interface (axxb__lsq_solve in internal.h), one file per back end. This one calls
 * LAPACKE_dgelss_work: column-major storage and caller-provided workspace are the
 * only LAPACKE path that never calls malloc. dgelss is the SVD driver: slower than the
 * QR driver dgels by a few microseconds at 24 x 12, but it hands back the singular
 * values, and those are what the callers judge conditioning by (LAPACK's info only
 * says whether the SVD converged, not whether the answer means anything).
 */
#include <lapacke.h>

#include "internal.h"

#define WORK_LEN ((lapack_int)(sizeof(((axxb_lsq_ws *)0)->work) / sizeof(double)))

/* dgelss needs lwork >= 3 min(m,n) + max(2 min(m,n), max(m,n), nrhs); at the largest
 * system, 24 x 12, that is 60. */
typedef char axxb__work_is_large_enough[WORK_LEN >= 3 * 12 + 24 ? 1 : -1];

axxb_status axxb__lsq_solve(axxb_lsq_ws *ws, int m, int n, double x[]) {
    lapack_int rank = 0, info;
    int i;

    AXXB_ASSERT(n >= 1 && n <= AXXB_LSQ_MAX_COLS && m >= n && m <= AXXB_LSQ_MAX_ROWS);
    /* rcond = -1: singular values below machine precision count as zero, which makes
     * the solution the minimum-norm one on exactly rank-deficient systems; the callers
     * reject those by the singular values anyway. */
    info = LAPACKE_dgelss_work(LAPACK_COL_MAJOR, (lapack_int)m, (lapack_int)n, 1, ws->a,
                               (lapack_int)m, ws->b, (lapack_int)m, ws->s, -1.0, &rank,
                               ws->work, WORK_LEN);
    if (info != 0) return AXXB_ERR_SOLVER;
    /* LAPACK does not look for NaN: a NaN in the system comes back as NaN singular
     * values or a NaN solution, with info = 0. (x - x == 0) fails for NaN and Inf. */
    for (i = 0; i < n; i++)
        if (!(ws->s[i] - ws->s[i] == 0.0) || !(ws->b[i] - ws->b[i] == 0.0))
            return AXXB_ERR_SOLVER;
    for (i = 0; i < n; i++) x[i] = ws->b[i];
    return AXXB_OK;
}
