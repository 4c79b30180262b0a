/*
 * solve.c -- the least-squares back end over LAPACK.
 *
 * One interface (internal.h), one file per back end. Only LAPACKE's *_work functions
 * with column-major storage and caller-provided workspace never call malloc, so those
 * are the only ones used.
 *
 * Least squares by QR (dgels) with dtrcon's condition estimate of the triangular
 * factor, and the eigenvalues of the pair's normal matrix by dsyev: at the sizes of
 * Eq. (7) this is about three times faster than the SVD driver dgelss, whose singular
 * values the callers would otherwise read their conditioning from. LAPACK's info only
 * says whether a factorisation broke down, not whether the answer means anything:
 * the callers judge that from rcond and the eigenvalues.
 */
#include <lapacke.h>

#include "internal.h"

#define WORK_LEN ((lapack_int)(sizeof(((axxb_lsq_ws *)0)->work) / sizeof(double)))

/* dgels needs lwork >= mn + max(mn, nrhs), dtrcon 3n, dsyev 3n - 1: 36 at most here. */
typedef char axxb__work_is_large_enough[WORK_LEN >= 3 * AXXB_LSQ_MAX_COLS ? 1 : -1];
/* iwork is declared int32_t in axxb.h, which cannot include lapacke.h. */
typedef char axxb__iwork_matches_lapack_int[sizeof(lapack_int) == sizeof(int32_t) ? 1 : -1];

axxb_status axxb__lsq_solve(axxb_lsq_ws *ws, int m, int n, double x[], double *rcond) {
    lapack_int info;
    int i;

    AXXB_ASSERT(n >= 1 && n <= AXXB_LSQ_MAX_COLS && m >= n && m <= AXXB_LSQ_MAX_ROWS);
    /* LAPACK does not look for NaN: it would come back inside the solution. */
    if (!axxb__all_finite(ws->a, m * n) || !axxb__all_finite(ws->b, m)) return AXXB_ERR_SOLVER;
    info = LAPACKE_dgels_work(LAPACK_COL_MAJOR, 'N', (lapack_int)m, (lapack_int)n, 1, ws->a,
                              (lapack_int)m, ws->b, (lapack_int)m, ws->work, WORK_LEN);
    if (info < 0) return AXXB_ERR_SOLVER;
    if (info > 0) {
        /* an exactly zero diagonal in R: singular, no solution was computed */
        *rcond = 0.0;
        for (i = 0; i < n; i++) x[i] = 0.0;
        return AXXB_OK;
    }
    /* R is the upper triangle of ws->a now; its condition number is A's. */
    info = LAPACKE_dtrcon_work(LAPACK_COL_MAJOR, '1', 'U', 'N', (lapack_int)n, ws->a,
                               (lapack_int)m, rcond, ws->work, (lapack_int *)ws->iwork);
    if (info != 0 || !axxb__all_finite(ws->b, n)) return AXXB_ERR_SOLVER;
    for (i = 0; i < n; i++) x[i] = ws->b[i];
    return AXXB_OK;
}

axxb_status axxb__psd_eigenvalues(axxb_lsq_ws *ws, int n) {
    lapack_int info;
    int i;

    AXXB_ASSERT(n >= 1 && n <= AXXB_LSQ_MAX_COLS);
    if (!axxb__all_finite(ws->a, n * n)) return AXXB_ERR_SOLVER;
    info = LAPACKE_dsyev_work(LAPACK_COL_MAJOR, 'N', 'U', (lapack_int)n, ws->a, (lapack_int)n,
                              ws->b, ws->work, WORK_LEN);
    if (info != 0) return AXXB_ERR_SOLVER;
    /* dsyev sorts ascending; the interface promises descending */
    for (i = 0; i < n; i++) ws->s[i] = ws->b[n - 1 - i];
    return AXXB_OK;
}
