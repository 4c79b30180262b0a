/*
 * push_cost.c -- what one axxb_push costs, by what the sample did.
 *
 *   push_cost STREAM [REPS]
 *
 * Loads a pose stream (the default layout: t, T_base_gripper x y z qx qy qz qw,
 * T_camera_target x y z qx qy qz qw; '#' comments; the mount from a '# mount:'
 * header) into memory, then for each mode (paper, traditional, fused) replays it REPS times
 * (default 301) through a fresh calibrator, timing every push on its own with
 * clock_gettime(CLOCK_MONOTONIC). The stream is deterministic, so sample k does the
 * same thing in every replay; its cost is the median of its REPS timings, less the
 * median cost of an empty timer pair. Printed per mode and outcome: the number of
 * samples with that outcome and the median (and 90th percentile) over them of their
 * per-sample medians. "calibration event" is outcome calibrated (paper, traditional: a
 * pair solved by Eq. (7); fused: a sample accepted and the statistics solved again);
 * "no calibration event" is every other outcome pooled. A last row per mode
 * gives the mean cost per sample of a whole untimed replay (best of REPS), which
 * includes no timer at all: a check on the per-push numbers.
 *
 * Built against build/libaxxb.a (public API only) by bench/bench.mk. Prints a
 * Markdown table on stdout.
 */
#define _POSIX_C_SOURCE 199309L

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "axxb.h"

#define MAX_SAMPLES 20000
#define MAX_REPS 2001

static axxb_tf T_bg[MAX_SAMPLES], T_ct[MAX_SAMPLES];
static size_t n_samples;
static axxb_mount mount = AXXB_EYE_IN_HAND;

static double now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The q-quantile of v[0..n) (sorts v). */
static double quantile(double *v, size_t n, double q) {
    size_t i;
    if (n == 0) return 0.0;
    qsort(v, n, sizeof v[0], cmp_double);
    i = (size_t)(q * (double)(n - 1) + 0.5);
    return v[i];
}

static void load(const char *path) {
    FILE *f = fopen(path, "r");
    char line[4096];
    if (f == NULL) {
        perror(path);
        exit(2);
    }
    while (fgets(line, sizeof line, f) != NULL) {
        double v[15];
        char *p = line, *end;
        int k;
        if (line[0] == '#') {
            if (strncmp(line, "# mount: eye-to-hand", 20) == 0) mount = AXXB_EYE_TO_HAND;
            continue;
        }
        for (k = 0; k < 15; k++) {
            while (*p == ' ' || *p == '\t' || *p == ',') p++;
            v[k] = strtod(p, &end);
            if (end == p) break;
            p = end;
        }
        if (k == 0) continue; /* blank */
        if (k != 15 || n_samples == MAX_SAMPLES) {
            fprintf(stderr, "push_cost: %s: bad line or too many samples\n", path);
            exit(2);
        }
        if (axxb_tf_from_quat(&T_bg[n_samples], v + 1, v + 4, 1e-6) != AXXB_OK ||
            axxb_tf_from_quat(&T_ct[n_samples], v + 8, v + 11, 1e-6) != AXXB_OK) {
            fprintf(stderr, "push_cost: %s: bad pose\n", path);
            exit(2);
        }
        n_samples++;
    }
    fclose(f);
}

static double timer_overhead(void) {
    static double d[100001];
    size_t i;
    for (i = 0; i < 100001; i++) {
        double t0 = now_ns();
        d[i] = now_ns() - t0;
    }
    return quantile(d, 100001, 0.5);
}

static void measure(axxb_mode mode, int reps, double overhead) {
    static double per_rep[MAX_REPS];
    static double med[MAX_SAMPLES];
    static double pool[MAX_SAMPLES];
    static int outcome[MAX_SAMPLES];
    static double *t = NULL;
    axxb_config cfg;
    axxb_calib c;
    axxb_result r;
    size_t k, m;
    int rep, o;
    double best = 0.0;
    const char *mode_name = mode == AXXB_MODE_PAPER         ? "paper"
                            : mode == AXXB_MODE_TRADITIONAL ? "traditional"
                                                            : "fused";

    if (t == NULL) t = malloc(sizeof(double) * (size_t)reps * n_samples);
    if (t == NULL) exit(3);
    axxb_config_default(&cfg);
    cfg.mount = mount;
    cfg.mode = mode;
    for (rep = 0; rep < reps; rep++) {
        if (axxb_init(&c, &cfg) != AXXB_OK) exit(3);
        for (k = 0; k < n_samples; k++) {
            double t0 = now_ns();
            axxb_status s = axxb_push(&c, &T_bg[k], &T_ct[k], &r);
            double t1 = now_ns();
            if (s != AXXB_OK) exit(3);
            t[(size_t)rep * n_samples + k] = t1 - t0;
            if (rep == 0)
                outcome[k] = (int)r.outcome;
            else if (outcome[k] != (int)r.outcome)
                exit(4); /* not deterministic: cannot happen */
        }
    }
    for (k = 0; k < n_samples; k++) {
        for (rep = 0; rep < reps; rep++) per_rep[rep] = t[(size_t)rep * n_samples + k];
        med[k] = quantile(per_rep, (size_t)reps, 0.5) - overhead;
    }
    /* untimed whole replays */
    for (rep = 0; rep < reps; rep++) {
        double t0, dt;
        axxb_init(&c, &cfg);
        t0 = now_ns();
        for (k = 0; k < n_samples; k++) axxb_push(&c, &T_bg[k], &T_ct[k], &r);
        dt = (now_ns() - t0) / (double)n_samples;
        if (rep == 0 || dt < best) best = dt;
    }
    /* the two pooled rows, then each outcome, then the untimed mean */
    for (o = -2; o < AXXB_OUTCOME_COUNT; o++) {
        const char *name;
        m = 0;
        for (k = 0; k < n_samples; k++) {
            int calib = outcome[k] == AXXB_OUTCOME_CALIBRATED;
            if ((o == -2 && calib) || (o == -1 && !calib) || o == outcome[k]) pool[m++] = med[k];
        }
        if (m == 0) continue;
        name = o == -2 ? "**calibration event**"
             : o == -1 ? "**no calibration event**"
                       : axxb_outcome_name((axxb_outcome)o);
        {
            double p50, p90;
            size_t n = m;
            p50 = quantile(pool, n, 0.5);
            p90 = quantile(pool, n, 0.9);
            printf("| %s | %s | %zu | %.0f | %.0f |\n", mode_name, name, n, p50, p90);
        }
    }
    printf("| %s | all samples: mean of a whole untimed replay (best of %d) | %zu | %.0f | |\n",
           mode_name, reps, n_samples, best);
}

int main(int argc, char **argv) {
    int reps = 301;
    double overhead;
    if (argc < 2 || argc > 3) {
        fprintf(stderr, "usage: push_cost STREAM [REPS]\n");
        return 2;
    }
    if (argc == 3) reps = atoi(argv[2]);
    if (reps < 1 || reps > MAX_REPS) {
        fprintf(stderr, "push_cost: REPS in 1..%d\n", MAX_REPS);
        return 2;
    }
    load(argv[1]);
    overhead = timer_overhead();
    printf("Stream %s: %zu samples, %s; %d replays per mode; timer pair overhead %.0f ns "
           "(subtracted).\n\n",
           argv[1], n_samples, mount == AXXB_EYE_IN_HAND ? "eye-in-hand" : "eye-to-hand", reps,
           overhead);
    printf("| mode | outcome of the push | samples | median ns | p90 ns |\n"
           "|---|---|---:|---:|---:|\n");
    measure(AXXB_MODE_PAPER, reps, overhead);
    measure(AXXB_MODE_TRADITIONAL, reps, overhead);
    measure(AXXB_MODE_FUSED, reps, overhead);
    return 0;
}
