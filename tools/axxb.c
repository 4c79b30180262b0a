/*
 * axxb.c -- the pose-stream filter: samples in (DESIGN.md section 5), calibrations out
 * (JSON Lines, section 6, or a human table). Public API only.
 *
 * Every sample line goes: stream_next -> stream_parse -> pose_from_numbers ->
 * axxb_push. A line that fails any step is reported on stderr and skipped; the
 * library guarantees a refused sample leaves no trace, so the estimate equals the one
 * of the same stream without that line, bit for bit.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "args.h"
#include "axxb.h"
#include "pose.h"
#include "recording.h"
#include "stream.h"

#define EXIT_ESTIMATE 0
#define EXIT_NO_ESTIMATE 1
#define EXIT_USAGE 2
/* An input that could not be read, wholly or in part, is the unreadable FILE of a usage
 * error found late: the estimate is of the part read, and a script must not take it for
 * the whole. */
#define EXIT_INPUT 2

#define PI 3.14159265358979323846
#define DEG (PI / 180.0)

/* Modes by name. The fused estimator adds one row here. */
static const struct {
    const char *name;
    axxb_mode mode;
} modes[] = {
    {"paper", AXXB_MODE_PAPER},
    {"traditional", AXXB_MODE_TRADITIONAL},
    {"fused", AXXB_MODE_FUSED},
};
#define MODES (sizeof modes / sizeof modes[0])

/* Progress updates at most this often (seconds). */
#define PROGRESS_PERIOD 0.25
/* Progress to a file or a pipe (a log): whole lines, since a \r redraw there is one
 * line of updates run together, and fewer of them. */
#define PROGRESS_LOG_PERIOD 10.0

typedef struct {
    axxb_config cfg;
    int mount_auto; /* take the mount from the stream's "# mount:" header */
    pose_layout layout;
    double quat_tol;
    int quat_tol_given; /* read by the quat layout only */
    int text;
    int progress;
    int batch;      /* --batch: refine the final estimate over every sample used */
    char **files;
    int nfiles;
    unsigned mode_flags_given; /* bit k: mode_flags[k] was on the command line */
} options;

/* Flags that only some modes read (bit m: AXXB_MODE m reads it): given to another
 * mode they would be ignored without a word. */
#define READ_BY(m) (1u << (unsigned)(m))
static const struct {
    const char *name;
    unsigned modes;
} mode_flags[] = {
    {"--alpha-deg", READ_BY(AXXB_MODE_PAPER)},
    {"--beta-deg", READ_BY(AXXB_MODE_PAPER)},
    {"--search-cap", READ_BY(AXXB_MODE_PAPER)},
    {"--max-translation", READ_BY(AXXB_MODE_PAPER) | READ_BY(AXXB_MODE_FUSED)},
    {"--min-conditioning", READ_BY(AXXB_MODE_PAPER) | READ_BY(AXXB_MODE_TRADITIONAL)},
    {"--keyframe-deg", READ_BY(AXXB_MODE_FUSED)},
    {"--gate-beta-deg", READ_BY(AXXB_MODE_FUSED)},
    {"--gate-sigmas", READ_BY(AXXB_MODE_FUSED)},
    {"--no-refine", READ_BY(AXXB_MODE_FUSED)},
};
#define MODE_FLAGS (sizeof mode_flags / sizeof mode_flags[0])

typedef struct {
    const options *opt;
    axxb_calib calib;
    axxb_config cfg;         /* what calib was made with (its fields are private) */
    axxb_status status;      /* of the current estimate */
    int started;             /* axxb_init done with the final mount */
    int header_seen;         /* a "# mount:" header was read before the first sample */
    axxb_mount header_mount; /* what it said */
    uint64_t header_line;    /* and where: its line, */
    const char *header_file; /* the name of its input, as shown */
    int header_input;        /* and that input's number (a name may be given twice) */
    const char *file;        /* name of the input being read, for the JSON events */
    const char *shown;       /* and for stderr (args_input_name) */
    int input;               /* 1-based number of that input among the FILEs */
    uint64_t samples_read;   /* sample lines: used + skipped */
    uint64_t samples_used;   /* pushed into the calibrator */
    uint64_t lines_skipped;  /* reported on stderr */
    uint64_t read_errors;    /* inputs cut short by a failed read, or gone before read */
    uint64_t lines_of_layout[POSE_LAYOUTS]; /* sample lines by the layout of their count */
    uint64_t outcomes[AXXB_OUTCOME_COUNT];
    uint64_t restarts;
    uint64_t stream_changes; /* fused: changes of the stream reported so far */
    uint64_t x_changes;      /* and of X */
    double est_t; /* time of the sample that made the current estimate */
    double lo[3], hi[3]; /* the box of the robot's positions used (a unit check) */
    /* the last valid sample: where a final solve (axxb_refresh) is reported */
    const char *last_file, *last_shown;
    uint64_t last_line;
    double last_t;
    /* --batch: the samples used, and what the refinement made of them */
    recording rec;
    int rec_full;              /* memory ran out: the refinement is not made */
    int batch_tried;           /* the online estimate was ok: the refinement was made */
    uint64_t batch_from;       /* the first sample it was given (1, or segment_start) */
    axxb_status batch_status;  /* of axxb_refine_batch, when made */
    axxb_batch_info batch;
    /* progress */
    double t_start, t_last;
    int progress_dirty; /* a progress line is on stderr without its newline */
    int progress_tty;   /* stderr is a terminal: the line is redrawn in place */
} run;

/* ---- messages -------------------------------------------------------------------- */

static void progress_break(run *R) {
    if (R->progress_dirty) {
        fputc('\n', stderr);
        R->progress_dirty = 0;
    }
}

#define die_usage(...) args_die_usage("axxb", __VA_ARGS__)

/* `axxb: <file>:<line>: <reason>`; the line is skipped. */
/* "axxb: FILE:LINE: " and the message, on stderr, clear of the progress line. */
static void report(run *R, uint64_t line_no, const char *fmt, va_list ap) {
    progress_break(R);
    fprintf(stderr, "axxb: %s:%" PRIu64 ": ", R->shown, line_no);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
}

static void bad_line(run *R, uint64_t line_no, const char *fmt, ...) {
    va_list ap;
    /* a camera motion lost on the way breaks the chain (axxb_camera_input) */
    if (R->started) axxb_chain_break(&R->calib);
    R->samples_read++;
    R->lines_skipped++;
    va_start(ap, fmt);
    report(R, line_no, fmt, ap);
    va_end(ap);
}

/* A line that is used, with something the user should know ("warning: " is in fmt). */
static void warn_line(run *R, uint64_t line_no, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    report(R, line_no, fmt, ap);
    va_end(ap);
}

/* max |R^T R - I| of T's rotation block, axxb_tf_check's measure. */
static double orthonormality_error(const axxb_tf *T) {
    double e = 0.0;
    int i, j, k;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            double d = i == j ? -1.0 : 0.0;
            for (k = 0; k < 3; k++) d += T->m[k][i] * T->m[k][j];
            e = fmax(e, fabs(d));
        }
    return e;
}

/* No estimate, from a robot whose positions span far more than rule 3's d: the usual
 * cause is a stream in millimetres with d in metres, which refuses every motion. */
static void unit_hint(run *R) {
    double span = 0.0, d = R->cfg.max_translation_m;
    int i;
    if (R->samples_used < 2 || R->cfg.mode == AXXB_MODE_TRADITIONAL) return;
    for (i = 0; i < 3; i++) span = fmax(span, R->hi[i] - R->lo[i]);
    if (!(span > 10.0 * d)) return;
    progress_break(R);
    fprintf(stderr,
            "axxb: warning: the robot's positions span %g (in the stream's unit), and motions "
            "longer than --max-translation %g are not used: if the stream is in millimetres, "
            "give --max-translation %g\n",
            span, d, d * 1000.0);
}

/* Camera translations in another unit than the robot's contradict AX = XB at a known
 * scale, and an unknown scale fits them: worth a word when the translations are what no
 * X fits (not the rotations, which units leave alone, nor the gate's counts, which
 * overrule an X that fits when outliers are the most; unknown_scale never gets here). */
static void scale_hint(run *R, const axxb_estimate *e) {
    if (e->contradiction != AXXB_CONTRADICTION_TRANSLATIONS) return;
    progress_break(R);
    fputs("axxb: hint: no X fits these poses: if the camera's translations are in another "
          "unit than the robot's (millimetres against metres), --unknown-scale fits it; "
          "else check --mount and that no pose is inverted\n",
          stderr);
}

/* A stream no line of which has the layout's count of numbers, with lines of another
 * layout's: the wrong --layout, most likely (a line a report already, this says what
 * to do). */
static void layout_hint(run *R) {
    size_t i, best = 0;
    if (R->lines_of_layout[R->opt->layout] > 0) return;
    for (i = 1; i < POSE_LAYOUTS; i++)
        if (R->lines_of_layout[i] > R->lines_of_layout[best]) best = i;
    if (R->lines_of_layout[best] == 0) return;
    progress_break(R);
    fprintf(stderr,
            "axxb: hint: no line had the %zu numbers of --layout %s, %" PRIu64
            " had the %zu of --layout %s: give --layout %s\n",
            pose_layout_fields(R->opt->layout), pose_layout_name(R->opt->layout),
            R->lines_of_layout[best], pose_layout_fields((pose_layout)best),
            pose_layout_name((pose_layout)best), pose_layout_name((pose_layout)best));
}

/* ---- help ------------------------------------------------------------------------ */

static void print_help(void) {
    axxb_config d;
    axxb_config_default(&d);
    printf(
        "Usage: axxb [OPTION]... [FILE]...\n"
        "Online hand-eye calibration (AX = XB) of a pose stream. Reads FILEs in turn as\n"
        "one stream (none, or '-', is standard input) and writes calibrations as they\n"
        "are made, one JSON object a line, flushed at once (tail -f log | axxb works).\n"
        "\n"
        "Input: one sample a line; fields separated by spaces, tabs or commas; '#'\n"
        "starts a comment; blank lines, LF, CRLF or CR line ends and a missing final\n"
        "newline are fine.\n"
        "  quat   t  x y z qx qy qz qw  x y z qx qy qz qw       (default, 15 numbers)\n"
        "  rvec   t  x y z rx ry rz  x y z rx ry rz              (OpenCV tvec/rvec, 13)\n"
        "  matrix t  [R|t] row-major (12)  [R|t] row-major (12)  (25 numbers)\n"
        "The first pose is T_base_gripper, the second T_camera_target (as solvePnP\n"
        "gives it); metres and radians. A bad line (wrong field count, not a number,\n"
        "overflow, NaN or Inf, a translation coordinate beyond 1e30, non-unit or zero\n"
        "quaternion, rotation vector longer than 1e6 rad, non-rigid matrix, NUL bytes,\n"
        "longer than %d bytes with no '#' in them: a comment's length is free) is\n"
        "reported as 'axxb: FILE:LINE: reason' on stderr and skipped.\n"
        "\n"
        "Output (--format json): {\"event\":\"estimate\", ...} each time a calibration is\n"
        "made, with \"sample\" (1-based index among the samples used, i.e. not counting\n"
        "skipped bad lines, so a stream with bad lines mixed in gives the same events),\n"
        "\"file\" and \"line\" (where that sample is in the input), \"t\", \"status\" (\"ok\"),\n"
        "\"calibrations\", \"X\" (4x4 row-major), \"residual_rot_rad\", \"residual_trans_m\"\n"
        "and \"pair_conditioning\" (fused: also \"sigma_rot_rad\", \"sigma_trans_m\",\n"
        "\"consistency_rot_rad\", \"consistency_trans_m\" and \"samples_accepted\"); when\n"
        "an ok estimate stops being valid, an estimate event with the new status, its\n"
        "\"calibrations\" and \"X\" null (or the determined part) says so at once; then\n"
        "one {\"event\":\"summary\", ...} with the final \"X\" (null if none; in fused mode\n"
        "the determined part when status is no_axis_translation or parallel_axes, with\n"
        "\"unobservable_axis\", or no_rotation), \"status\" and the counts (fused: \"gate\").\n"
        "Fused statuses: ok, too_few_motions, no_axis_translation, parallel_axes,\n"
        "no_rotation, no_motion, inconsistent (the data contradict AX = XB: the wrong\n"
        "mount, an inverted transform, camera translations in another unit than the\n"
        "robot's, or mostly outliers; \"contradiction\" says which data: \"rotations\",\n"
        "\"translations\" or \"outliers\"), no_scale. Numbers are %%.17g;\n"
        "sigmas are null when unknown (an X fitted exactly by three samples).\n"
        "X is T_gripper_camera (eye-in-hand) or T_base_camera (eye-to-hand).\n"
        "With --unknown-scale, also \"scale\" (camera length unit per metre: camera\n"
        "translations are scale x metric ones; axxb-sim --scale L gives L) and\n"
        "\"sigma_scale\" (its 1-sigma, fused mode; 0 in the others); status no_scale\n"
        "when the camera translations never excite it (X then holds the rotation).\n"
        "With --camera-input motions, the summary counts \"chain_restarts\".\n"
        "Fused, camera poses: when the stream changes (4 samples in a row that the gate\n"
        "rejects agree with one another: the target or the camera moved), a warning on\n"
        "stderr, and calibration starts again from them; \"gate\" counts\n"
        "\"stream_changes\", \"x_changes\" (those whose samples the X held then did\n"
        "not fit) and \"segment_start\" (the first sample since; 0 before any change).\n"
        "With --batch, its \"X\" and sigmas are refined ones, \"batch\" says how, and\n"
        "the other fields (residuals, consistency, sample, t) stay the online X's.\n"
        "\n",
        STREAM_MAX_LINE);
    /* three calls: C99 promises string literals of 4095 bytes, no more */
    printf(
        "Options:\n"
        "  --mount auto|eye-in-hand|eye-to-hand\n"
        "                        camera on the gripper or fixed in the cell; auto (the\n"
        "                        default) takes it from the last '# mount: ...' header\n"
        "                        before the first valid sample, else eye-in-hand\n"
        "  --mode fused|paper|traditional\n"
        "                        fused (the default): every sample that passes the\n"
        "                        outlier gate in one joint solve, with its uncertainty;\n"
        "                        paper: the seed's motion selection (Algorithm I);\n"
        "                        traditional: Eq. (7) on consecutive motions, no\n"
        "                        selection. A flag below marked with modes is read by\n"
        "                        those only; given to another, axxb warns\n"
        "  --alpha-deg DEG       paper, rule 1: least angle between the axes of\n"
        "                        consecutive selected motions, degrees in [0, 90]\n"
        "                        (default %g)\n"
        "  --beta-deg DEG        paper, rule 2: least rotation of a motion, degrees in\n"
        "                        [0, 180] (default %g)\n"
        "  --max-translation M   paper and fused, rule 3: largest robot translation of a\n"
        "                        motion, metres, > 0 (default %g)\n"
        "  --search-cap N        paper: samples searched for one motion before the\n"
        "                        search restarts from the current sample, >= 1\n"
        "                        (default %" PRIu32 ")\n"
        "  --orthonormal-tol TOL largest |R^T R - I| entry accepted (then re-\n"
        "                        orthonormalised), in [0, 0.1] (default %g)\n"
        "  --min-conditioning C  paper and traditional: a motion pair whose rotation\n"
        "                        system has sigma_8 below C times its largest possible\n"
        "                        value (2 sqrt 2) is degenerate, in [1e-7, 1)\n"
        "                        (default %g)\n"
        "  --keyframe-deg DEG    fused: rotation from the newest keyframe that makes a\n"
        "                        sample a keyframe of the gate, in (0, 180] (default %g)\n"
        "  --gate-beta-deg DEG   fused: least rotation of a motion the gate tests on the\n"
        "                        screw invariants, in [0, 180] (default %g)\n"
        "  --gate-sigmas K       fused: width of the gate's tests in robust standard\n"
        "                        deviations, in [3, 100], 0 for no gate (default %g)\n"
        "  --no-refine           fused: stop at the separable solution, without the\n"
        "                        joint Gauss-Newton refinement\n"
        "  --unknown-scale       camera translations known up to one unknown scale\n"
        "                        (structure from motion, monocular odometry): the\n"
        "                        scale is estimated with X (paper, traditional: the\n"
        "                        seed's Algorithm II)\n"
        "  --camera-input poses|motions\n"
        "                        the camera columns are T_camera_target (default) or\n"
        "                        the camera motion from the previous sample,\n"
        "                        T_camera(k-1)_camera(k) (first line's ignored); a bad\n"
        "                        line breaks the chain of motions: the next good one\n"
        "                        starts a new chain (fused: the estimate starts again)\n",
        d.min_axis_angle_rad / DEG, d.min_rotation_rad / DEG,
        d.max_translation_m, d.search_cap, d.orthonormal_tol, d.min_pair_conditioning,
        d.fused_keyframe_rotation_rad / DEG, d.fused_min_rotation_rad / DEG,
        d.fused_gate_sigmas);
    printf(
        "  --layout quat|rvec|matrix\n"
        "                        input layout (default quat)\n"
        "  --quat-tol TOL        largest | |q| - 1 | accepted, then q is normalised;\n"
        "                        beyond it the line is rejected, >= 0 (default %g:\n"
        "                        quaternions printed with 6 or more decimals pass)\n"
        "  --format json|text    JSON Lines (default) or a human table\n"
        "  --batch               fused, camera poses, known scale: at the end, refine the\n"
        "                        final estimate over every sample used since the\n"
        "                        stream's last change (all, without one) by maximum\n"
        "                        likelihood (axxb_refine_batch; from 50 samples), and\n"
        "                        report it in the summary with the noise it measured\n"
        "                        (\"batch\": status ok, too_few_motions, no_start,\n"
        "                        solver_failed or out_of_memory); keeps the samples in\n"
        "                        memory, 256 bytes each\n"
        "  --progress            a live status line on stderr (samples/s, motions\n"
        "                        accepted and rejected, status), a few updates a second;\n"
        "                        to a file or pipe, a line every 10 s\n"
        "  --help                this help\n"
        "  --version             the version\n"
        "\n"
        "Exit status: 0 an estimate was produced, 1 the input ended without one (or\n"
        "the output could not be written), 2 usage error (bad flag, unreadable FILE) or\n"
        "a read error on an input (the summary, of the part read, counts \"read_errors\").\n",
        AXXB_DEFAULT_QUATERNION_TOL);
}

/* ---- options --------------------------------------------------------------------- */

static const char *need(const char *flag, const char *value) {
    if (value == NULL) die_usage("%s needs a value", flag);
    return value;
}

static double number_in(const char *flag, const char *value, double lo, double hi,
                        int open_lo, int open_hi) {
    double v;
    need(flag, value);
    open_hi |= isinf(hi); /* args_double takes finite numbers only */
    if (!args_double(value, &v) || v < lo || v > hi || (open_lo && v == lo) ||
        (open_hi && v == hi))
        die_usage("%s: expected a finite number in %c%g, %g%c, got '%s'", flag,
                  open_lo ? '(' : '[', lo, hi, open_hi ? ')' : ']', value);
    return v;
}

/* A flag in degrees, as the radians the library takes. An open low end: the library's
 * "> 0" is in radians (axxb_config: at least the least positive double), and degrees so
 * few that they round to 0 radians would pass here, to be refused there as "the options"
 * by no name. */
static double degrees_in(const char *flag, const char *value, double lo, double hi,
                         int open_lo) {
    double rad = number_in(flag, value, lo, hi, open_lo, 0) * DEG;
    if (open_lo && !(rad > lo * DEG)) {
        double least = lo; /* the fewest degrees that are more than lo in radians */
        while (!(least * DEG > lo * DEG)) least = nextafter(least, hi);
        die_usage("%s: expected a finite number in (%g, %g] that is more than %g in radians, "
                  "as the library needs: %.5g or more, got '%s'",
                  flag, lo, hi, lo * DEG, least, value);
    }
    return rad;
}

static void parse_mode(options *o, const char *value) {
    size_t i;
    need("--mode", value);
    for (i = 0; i < MODES; i++)
        if (strcmp(value, modes[i].name) == 0) {
            o->cfg.mode = modes[i].mode;
            return;
        }
    die_usage("--mode: unknown mode '%s'", value);
}

static const char *mode_name(axxb_mode mode) {
    size_t i;
    for (i = 0; i < MODES; i++)
        if (modes[i].mode == mode) return modes[i].name;
    return "unknown";
}

static void parse_mount(options *o, const char *value) {
    need("--mount", value);
    o->mount_auto = strcmp(value, "auto") == 0;
    if (!o->mount_auto && !pose_mount_parse(value, &o->cfg.mount))
        die_usage("--mount: expected auto, eye-in-hand or eye-to-hand, got '%s'", value);
}

/* One flag with a value at argv[*i]. Returns 0 when argv[*i] is none of them. */
static int parse_valued(options *o, int argc, char **argv, int *i) {
    const char *v;
    uint64_t u;
    if (args_match(argc, argv, i, "--mount", &v)) {
        parse_mount(o, v);
    } else if (args_match(argc, argv, i, "--mode", &v)) {
        parse_mode(o, v);
    } else if (args_match(argc, argv, i, "--alpha-deg", &v)) {
        o->cfg.min_axis_angle_rad = number_in("--alpha-deg", v, 0, 90, 0, 0) * DEG;
    } else if (args_match(argc, argv, i, "--beta-deg", &v)) {
        o->cfg.min_rotation_rad = number_in("--beta-deg", v, 0, 180, 0, 0) * DEG;
    } else if (args_match(argc, argv, i, "--max-translation", &v)) {
        o->cfg.max_translation_m = number_in("--max-translation", v, 0, HUGE_VAL, 1, 0);
    } else if (args_match(argc, argv, i, "--search-cap", &v)) {
        if (!args_u64(need("--search-cap", v), 1, UINT32_MAX, &u))
            die_usage("--search-cap: expected an integer in [1, %" PRIu32 "], got '%s'",
                      UINT32_MAX, v);
        o->cfg.search_cap = (uint32_t)u;
    } else if (args_match(argc, argv, i, "--orthonormal-tol", &v)) {
        o->cfg.orthonormal_tol = number_in("--orthonormal-tol", v, 0, POSE_MAX_ORTHONORMAL_TOL, 0, 0);
    } else if (args_match(argc, argv, i, "--min-conditioning", &v)) {
        o->cfg.min_pair_conditioning = number_in("--min-conditioning", v, 1e-7, 1, 0, 1);
    } else if (args_match(argc, argv, i, "--keyframe-deg", &v)) {
        o->cfg.fused_keyframe_rotation_rad = degrees_in("--keyframe-deg", v, 0, 180, 1);
    } else if (args_match(argc, argv, i, "--gate-beta-deg", &v)) {
        o->cfg.fused_min_rotation_rad = number_in("--gate-beta-deg", v, 0, 180, 0, 0) * DEG;
    } else if (args_match(argc, argv, i, "--gate-sigmas", &v)) {
        double k;
        need("--gate-sigmas", v);
        /* one message for every value refused: the range has a hole */
        if (!args_double(v, &k) ||
            !(k == 0.0 || (k >= AXXB_GATE_SIGMAS_MIN && k <= AXXB_GATE_SIGMAS_MAX)))
            die_usage("--gate-sigmas: expected 0 (the gate off) or a number in [%g, %g] (a "
                      "narrower gate shrinks its own noise scales), got '%s'",
                      AXXB_GATE_SIGMAS_MIN, AXXB_GATE_SIGMAS_MAX, v);
        o->cfg.fused_gate_sigmas = k;
    } else if (args_match(argc, argv, i, "--camera-input", &v)) {
        need("--camera-input", v);
        if (strcmp(v, "poses") != 0 && strcmp(v, "motions") != 0)
            die_usage("--camera-input: expected poses or motions, got '%s'", v);
        o->cfg.camera_input = strcmp(v, "motions") == 0 ? AXXB_CAMERA_MOTIONS : AXXB_CAMERA_POSES;
    } else if (args_match(argc, argv, i, "--quat-tol", &v)) {
        o->quat_tol = number_in("--quat-tol", v, 0, HUGE_VAL, 0, 0);
        o->quat_tol_given = 1;
    } else if (args_match(argc, argv, i, "--layout", &v)) {
        if (!pose_layout_parse(need("--layout", v), &o->layout))
            die_usage("--layout: expected quat, rvec or matrix, got '%s'", v);
    } else if (args_match(argc, argv, i, "--format", &v)) {
        need("--format", v);
        if (strcmp(v, "json") != 0 && strcmp(v, "text") != 0)
            die_usage("--format: expected json or text, got '%s'", v);
        o->text = strcmp(v, "text") == 0;
    } else {
        return 0;
    }
    return 1;
}

static void parse_options(options *o, int argc, char **argv) {
    int i, only_files = 0;
    axxb_config_default(&o->cfg);
    o->mount_auto = 1;
    o->layout = POSE_LAYOUT_QUAT;
    o->quat_tol = AXXB_DEFAULT_QUATERNION_TOL;
    o->text = o->progress = 0;
    o->files = argv + argc; /* filled in place below */
    o->nfiles = 0;
    o->mode_flags_given = 0;
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        size_t k;
        for (k = 0; k < MODE_FLAGS && !only_files; k++)
            if (args_names(a, mode_flags[k].name)) o->mode_flags_given |= 1u << k;
        if (only_files || a[0] != '-' || strcmp(a, "-") == 0) {
            argv[o->nfiles++] = argv[i]; /* files collect at the front of argv */
        } else if (strcmp(a, "--") == 0) {
            only_files = 1;
        } else if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            print_help();
            args_flush_stdout("axxb");
            exit(EXIT_ESTIMATE);
        } else if (strcmp(a, "--version") == 0) {
            printf("axxb %s\n", AXXB_VERSION_STRING);
            args_flush_stdout("axxb");
            exit(EXIT_ESTIMATE);
        } else if (strcmp(a, "--batch") == 0) {
            o->batch = 1;
        } else if (strcmp(a, "--progress") == 0) {
            o->progress = 1;
        } else if (strcmp(a, "--no-refine") == 0) {
            o->cfg.fused_refine = 0;
        } else if (strcmp(a, "--unknown-scale") == 0) {
            o->cfg.unknown_scale = 1;
        } else if (!parse_valued(o, argc, argv, &i)) {
            die_usage("unknown option '%s'", a);
        }
    }
    o->files = argv;
    /* the refinement's model: metric camera poses, and the fused mode's gated start */
    if (o->batch && (o->cfg.mode != AXXB_MODE_FUSED || o->cfg.unknown_scale ||
                     o->cfg.camera_input == AXXB_CAMERA_MOTIONS))
        die_usage("--batch refines the fused mode's estimate of camera poses at a known "
                  "scale: not with %s",
                  o->cfg.mode != AXXB_MODE_FUSED ? "--mode paper or traditional"
                  : o->cfg.unknown_scale         ? "--unknown-scale"
                                                 : "--camera-input motions");
}

static void warn_unread_flags(const options *o) {
    size_t k;
    for (k = 0; k < MODE_FLAGS; k++)
        if ((o->mode_flags_given >> k & 1u) && !(mode_flags[k].modes & READ_BY(o->cfg.mode)))
            fprintf(stderr, "axxb: warning: %s has no effect in --mode %s\n", mode_flags[k].name,
                    mode_name(o->cfg.mode));
    if (o->quat_tol_given && o->layout != POSE_LAYOUT_QUAT)
        fprintf(stderr, "axxb: warning: --quat-tol has no effect with --layout %s (no "
                "quaternions)\n", pose_layout_name(o->layout));
}

/* Checks every input before reading any, so a misspelt name is a usage error (exit 2)
 * rather than a late surprise after the other files streamed. stat and access, not
 * open: opening a named pipe would wait for its writer. */
static void check_files(const options *o) {
    int i;
    for (i = 0; i < o->nfiles; i++) {
        struct stat st;
        const char *f = o->files[i];
        if (strcmp(f, "-") == 0) continue;
        if (stat(f, &st) != 0 || access(f, R_OK) != 0)
            die_usage("cannot open '%s': %s", args_input_name(f), strerror(errno));
        if (S_ISDIR(st.st_mode)) die_usage("'%s' is a directory", args_input_name(f));
    }
}

/* ---- output ---------------------------------------------------------------------- */

/* %.17g, or null for what JSON cannot hold: the infinite sigmas of an X fitted
 * exactly by three samples (axxb.h), and insurance. */
static void json_num(double v) {
    /* the bottom row of X is exactly 0 0 0 1: spare printf those */
    if (v == 0.0 && !signbit(v))
        putchar('0');
    else if (v == 1.0)
        putchar('1');
    else if (isfinite(v))
        printf("%.17g", v);
    else
        fputs("null", stdout);
}

/* The length of the well-formed UTF-8 sequence at s (1-4), or 0: a stray continuation
 * byte, a truncated or overlong sequence, a surrogate or a code point past U+10FFFF. */
static int utf8_length(const unsigned char *s) {
    int n = s[0] < 0x80 ? 1 : s[0] >= 0xC2 && s[0] <= 0xDF ? 2 : s[0] >= 0xE0 && s[0] <= 0xEF ? 3
            : s[0] >= 0xF0 && s[0] <= 0xF4 ? 4 : 0, i;
    for (i = 1; i < n; i++)
        if ((s[i] & 0xC0) != 0x80) return 0;
    if (n == 3 && ((s[0] == 0xE0 && s[1] < 0xA0) || (s[0] == 0xED && s[1] >= 0xA0))) return 0;
    if (n == 4 && ((s[0] == 0xF0 && s[1] < 0x90) || (s[0] == 0xF4 && s[1] >= 0x90))) return 0;
    return n;
}

/* A JSON string. File names are bytes: one that is not UTF-8 would make the whole line
 * invalid JSON, so each byte of a malformed sequence becomes U+FFFD. */
static void json_str(const char *s) {
    const unsigned char *p = (const unsigned char *)s;
    putchar('"');
    while (*p) {
        int n = utf8_length(p);
        if (n == 0) {
            fputs("\\ufffd", stdout);
            p++;
        } else if (*p == '"' || *p == '\\') {
            printf("\\%c", *p++);
        } else if (*p < 0x20) {
            printf("\\u%04x", *p++);
        } else {
            fwrite(p, 1, (size_t)n, stdout);
            p += n;
        }
    }
    putchar('"');
}

static void json_X(const axxb_tf *X) {
    int r, c;
    putchar('[');
    for (r = 0; r < 4; r++) {
        if (r) putchar(',');
        putchar('[');
        for (c = 0; c < 4; c++) {
            if (c) putchar(',');
            json_num(X->m[r][c]);
        }
        putchar(']');
    }
    putchar(']');
}

/* ,"name":value */
static void json_field(const char *name, double v) {
    printf(",\"%s\":", name);
    json_num(v);
}

static void json_quality(const axxb_config *cfg, const axxb_estimate *e) {
    if (cfg->unknown_scale) {
        json_field("scale", e->scale);
        json_field("sigma_scale", e->sigma_scale);
    }
    json_field("residual_rot_rad", e->residual_rot_rad);
    json_field("residual_trans_m", e->residual_trans_m);
    json_field("pair_conditioning", e->pair_conditioning);
    /* only the fused mode reports an uncertainty; the library leaves it 0 elsewhere, and
     * it is finite whenever the status is ok, which is when this is called */
    if (e->sigma_rot_rad > 0.0 || e->sigma_trans_m > 0.0) {
        json_field("sigma_rot_rad", e->sigma_rot_rad);
        json_field("sigma_trans_m", e->sigma_trans_m);
        json_field("consistency_rot_rad", e->consistency_rot_rad);
        json_field("consistency_trans_m", e->consistency_trans_m);
        printf(",\"samples_accepted\":%" PRIu64, e->samples_accepted);
    }
}

/* Fused mode: X holds the part the data determine (axxb.h, axxb_estimate.status). */
static int partly_determined(const axxb_estimate *e) {
    return e->status == AXXB_ERR_PARALLEL_AXES || e->status == AXXB_ERR_NO_AXIS_TRANSLATION ||
           e->status == AXXB_ERR_NO_ROTATION || e->status == AXXB_ERR_NO_SCALE;
}

static int has_axis(const axxb_estimate *e) {
    return e->status == AXXB_ERR_PARALLEL_AXES || e->status == AXXB_ERR_NO_AXIS_TRANSLATION;
}

/* The statuses whose rotations were judged against their noise, of about
 * residual_rot_rad (axxb.h): a user told no_motion of a robot that turned needs to see
 * that it was. */
static int judged_against_noise(const axxb_estimate *e) {
    return (e->status == AXXB_ERR_PARALLEL_AXES || e->status == AXXB_ERR_NO_ROTATION ||
            e->status == AXXB_ERR_NO_MOTION) &&
           isfinite(e->residual_rot_rad);
}

static void text_header(const axxb_config *cfg) {
    printf("%8s %16s %5s %11s %11s  %10s %10s %10s  %10s %10s %10s %10s", "sample", "t",
           "calib", "res_rot_deg", "res_trans_m", "x", "y", "z", "qx", "qy", "qz", "qw");
    if (cfg->unknown_scale) printf("  %12s %11s", "scale", "sigma_scale");
    putchar('\n');
}

static void text_estimate(const axxb_config *cfg, const axxb_estimate *e, double t) {
    double p[3], q[4];
    axxb_tf_to_quat(p, q, &e->X);
    printf("%8" PRIu64 " %16.6f %5" PRIu64 " %11.4g %11.4g  %10.6f %10.6f %10.6f  %10.6f "
           "%10.6f %10.6f %10.6f",
           e->sample, t, e->calibrations, e->residual_rot_rad / DEG, e->residual_trans_m, p[0],
           p[1], p[2], q[0], q[1], q[2], q[3]);
    if (cfg->unknown_scale) printf("  %12.6g %11.4g", e->scale, e->sigma_scale);
    putchar('\n');
}

/* Events are flushed as they happen (tail -f log | axxb). With SIGPIPE ignored, a
 * reader that went away shows only as a failed write: stop there, or a live input
 * would be read for ever. */
static void flush_events(void) {
    args_flush_stdout("axxb"); /* its exit status, 1, is EXIT_NO_ESTIMATE's, as --help says */
}

/* The JSON and text token of what contradicts AX = XB (axxb_contradiction). */
static const char *contradiction_name(axxb_contradiction c) {
    switch (c) {
    case AXXB_CONTRADICTION_NONE: break;
    case AXXB_CONTRADICTION_ROTATIONS: return "rotations";
    case AXXB_CONTRADICTION_TRANSLATIONS: return "translations";
    case AXXB_CONTRADICTION_OUTLIERS: return "outliers";
    }
    return "none";
}

/* "status" and, when inconsistent, "contradiction", as an event's or the summary's
 * keys. */
static void json_status(const axxb_estimate *e) {
    printf(",\"status\":\"%s\"", axxb_status_name(e->status));
    if (e->status == AXXB_ERR_INCONSISTENT)
        printf(",\"contradiction\":\"%s\"", contradiction_name(e->contradiction));
}

/* An estimate event up to its "X": key, for the X to follow. */
static void json_event_head(const run *R, uint64_t sample, const axxb_estimate *e, double t,
                            uint64_t line_no) {
    printf("{\"event\":\"estimate\",\"sample\":%" PRIu64 ",\"file\":", sample);
    json_str(R->file);
    printf(",\"line\":%" PRIu64 ",\"t\":", line_no);
    json_num(t);
    json_status(e);
    printf(",\"calibrations\":%" PRIu64 ",\"X\":", e->calibrations);
}

static void emit_estimate(run *R, const axxb_estimate *e, double t, uint64_t line_no) {
    R->est_t = t;
    progress_break(R); /* a progress line on a terminal shared with stdout ends first */
    if (R->opt->text) {
        text_estimate(&R->cfg, e, t);
    } else {
        json_event_head(R, e->sample, e, t, line_no);
        json_X(&e->X);
        json_quality(&R->cfg, e);
        fputs("}\n", stdout);
    }
    flush_events();
}

/* The estimate was ok and is not any more (the data came to contradict it, say): said
 * at once, as an estimate event with that status, so that a live stream's reader stops
 * using the last X; its X is the part determined, or null. */
static void emit_lost(run *R, const axxb_estimate *e, double t, uint64_t line_no) {
    progress_break(R);
    if (R->opt->text) {
        printf("%8" PRIu64 " %16.6f  status %s", R->samples_used, t,
               axxb_status_name(e->status));
        if (e->status == AXXB_ERR_INCONSISTENT)
            printf(" (%s)", contradiction_name(e->contradiction));
        fputs(": X withdrawn, until the data determine it again\n", stdout);
    } else {
        json_event_head(R, R->samples_used, e, t, line_no);
        if (partly_determined(e))
            json_X(&e->X);
        else
            fputs("null", stdout);
        fputs("}\n", stdout);
    }
    flush_events();
}

/* The events of what a push or the final solve changed: a new calibration, or an ok
 * estimate (was) that is ok no more. */
static void emit_change(run *R, const axxb_estimate *e, int calibrated, axxb_status was,
                        double t, uint64_t line_no) {
    if (calibrated)
        emit_estimate(R, e, t, line_no);
    else if (was == AXXB_OK && e->status != AXXB_OK)
        emit_lost(R, e, t, line_no);
}

/* Motion counts are the seed's selection's: in fused mode a calibrated outcome is a
 * sample, not a motion, and the gate's counts are reported instead. */
static uint64_t motions_accepted(const run *R) {
    if (R->cfg.mode == AXXB_MODE_FUSED) return 0;
    return R->outcomes[AXXB_OUTCOME_FIRST_MOTION] + R->outcomes[AXXB_OUTCOME_CALIBRATED] +
           R->outcomes[AXXB_OUTCOME_DEGENERATE];
}

static uint64_t motions_rejected(const run *R) {
    return R->outcomes[AXXB_OUTCOME_REJECT_ROTATION] +
           R->outcomes[AXXB_OUTCOME_REJECT_TRANSLATION] + R->outcomes[AXXB_OUTCOME_REJECT_AXIS];
}

static uint64_t gate_accepted(const run *R) {
    axxb_estimate e;
    (void)axxb_estimate_get(&R->calib, &e);
    return e.samples_accepted;
}

static uint64_t gate_rejected(const run *R) {
    return R->outcomes[AXXB_OUTCOME_REJECT_SCREW] + R->outcomes[AXXB_OUTCOME_REJECT_RESIDUAL];
}

static const axxb_outcome rejections[] = {AXXB_OUTCOME_REJECT_ROTATION,
                                          AXXB_OUTCOME_REJECT_TRANSLATION,
                                          AXXB_OUTCOME_REJECT_AXIS};

/* ---- --batch ---------------------------------------------------------------------- */

/* *e <- the final estimate refined over the samples used, when it is ok and the
 * refinement succeeds (R->batch_status says; unchanged otherwise). */
static void batch_refine(run *R, axxb_estimate *e) {
    /* the samples since the stream's last change: the model has one X and one Y */
    size_t from = e->segment_start > 0 ? (size_t)(e->segment_start - 1u) : 0;
    memset(&R->batch, 0, sizeof R->batch);
    R->batch_from = (uint64_t)from + 1u;
    R->batch_tried = !R->rec_full && e->status == AXXB_OK;
    R->batch_status = R->batch_tried
                          ? axxb_refine_batch(e, R->cfg.mount, R->rec.robot + from,
                                              R->rec.camera + from, R->rec.n - from, &R->batch)
                          : e->status;
}

/* What the refinement was over, for the text summary. */
static void text_refined_over(const run *R) {
    if (R->batch_from > 1u)
        printf("refined over the samples since the stream's last change (from sample %" PRIu64
               " on; ", R->batch_from);
    else
        printf("refined over all samples (");
}

/* The summary's "batch" object: the refinement's status, what it measured, its counts.
 * "no_start": the online estimate was not ok; "out_of_memory": the samples did not fit. */
static void json_batch(const run *R) {
    const axxb_batch_info *b = &R->batch;
    printf(",\"batch\":{\"status\":\"%s\"",
           R->rec_full       ? "out_of_memory"
           : !R->batch_tried ? "no_start"
                             : axxb_status_name(R->batch_status));
    if (R->batch_tried && R->batch_status == AXXB_OK) {
        json_field("robot_rot_rad", b->robot_rot_rad);
        json_field("camera_rot_rad", b->camera_rot_rad);
        json_field("trans_m", b->trans_m);
    }
    printf(",\"samples_used\":%" PRIu64 ",\"samples_rejected\":%" PRIu64
           ",\"samples_repeated\":%" PRIu64 ",\"iterations\":%d}",
           b->samples_used, b->samples_rejected, b->samples_repeated, b->iterations);
}

static void text_batch(const run *R) {
    const axxb_batch_info *b = &R->batch;
    if (R->rec_full)
        printf("  batch: not refined: out of memory for the samples\n");
    else if (!R->batch_tried)
        printf("  batch: not refined: no estimate to start from\n");
    else if (R->batch_status == AXXB_ERR_TOO_FEW_MOTIONS)
        printf("  batch: not refined: %" PRIu64 " samples in the fit, it needs 50\n",
               b->samples_used);
    else if (R->batch_status == AXXB_OK) {
        printf("  batch: ");
        text_refined_over(R);
        printf("%" PRIu64 " in the fit, %" PRIu64 " left out, %" PRIu64 " repeats); noise a "
               "axis: robot %.4g deg, camera %.4g deg, translation %.4g m\n",
               b->samples_used, b->samples_rejected, b->samples_repeated,
               b->robot_rot_rad / DEG, b->camera_rot_rad / DEG, b->trans_m);
    } else
        printf("  batch: not refined: %s (%" PRIu64 " samples in the fit)\n",
               axxb_strerror(R->batch_status), b->samples_used);
}

static void json_summary(const run *R, const axxb_estimate *e) {
    size_t i;
    int ok = e->status == AXXB_OK;
    fputs("{\"event\":\"summary\"", stdout);
    json_status(e);
    fputs(",\"X\":", stdout);
    if (ok || partly_determined(e))
        json_X(&e->X);
    else
        fputs("null", stdout);
    if (has_axis(e))
        printf(",\"unobservable_axis\":[%.17g,%.17g,%.17g]", e->unobservable_axis[0],
               e->unobservable_axis[1], e->unobservable_axis[2]);
    if (judged_against_noise(e)) printf(",\"residual_rot_rad\":%.17g", e->residual_rot_rad);
    if (ok) {
        printf(",\"sample\":%" PRIu64 ",\"t\":", e->sample);
        json_num(R->est_t);
    } else {
        fputs(",\"sample\":null,\"t\":null", stdout);
    }
    printf(",\"calibrations\":%" PRIu64, e->calibrations);
    if (ok) json_quality(&R->cfg, e);
    printf(",\"mount\":\"%s\",\"mode\":\"%s\",\"samples_read\":%" PRIu64
           ",\"samples_used\":%" PRIu64 ",\"lines_skipped\":%" PRIu64,
           pose_mount_name(R->cfg.mount), mode_name(R->cfg.mode), R->samples_read,
           R->samples_used, R->lines_skipped);
    /* only when there were: a summary of a complete input is as it always was */
    if (R->read_errors > 0) printf(",\"read_errors\":%" PRIu64, R->read_errors);
    printf(",\"motions_accepted\":%" PRIu64 ",\"motions_rejected\":{", motions_accepted(R));
    for (i = 0; i < sizeof rejections / sizeof rejections[0]; i++)
        printf("%s\"%s\":%" PRIu64, i ? "," : "", axxb_outcome_name(rejections[i]),
               R->outcomes[rejections[i]]);
    printf("},\"degenerate_pairs\":%" PRIu64 ",\"search_restarts\":%" PRIu64,
           R->outcomes[AXXB_OUTCOME_DEGENERATE], R->restarts);
    if (R->cfg.mode == AXXB_MODE_FUSED) {
        printf(",\"gate\":{\"samples_accepted\":%" PRIu64 ",\"pending\":%" PRIu64
               ",\"rejected_screw\":%" PRIu64 ",\"rejected_residual\":%" PRIu64
               ",\"keyframes_evicted\":%" PRIu64 ",\"pending_dropped\":%" PRIu64
               ",\"repeats\":%" PRIu64 ",\"stats_restarts\":%" PRIu64,
               e->samples_accepted, R->outcomes[AXXB_OUTCOME_PENDING], e->rejected_screw,
               e->rejected_residual, e->keyframes_evicted, e->pending_dropped,
               R->outcomes[AXXB_OUTCOME_REPEAT], e->stats_restarts);
        if (R->cfg.camera_input == AXXB_CAMERA_POSES) /* the change watch's */
            printf(",\"stream_changes\":%" PRIu64 ",\"x_changes\":%" PRIu64
                   ",\"segment_start\":%" PRIu64, e->stream_changes, e->x_changes,
                   e->segment_start);
        fputc('}', stdout);
    }
    if (R->cfg.camera_input == AXXB_CAMERA_MOTIONS)
        printf(",\"chain_restarts\":%" PRIu64, e->chain_restarts);
    if (R->opt->batch) json_batch(R);
    fputs("}\n", stdout);
}

static void text_X(const axxb_tf *X) {
    int r;
    for (r = 0; r < 4; r++)
        printf("    [ %12.9f %12.9f %12.9f %12.9f ]\n", X->m[r][0], X->m[r][1], X->m[r][2],
               X->m[r][3]);
}

/* Which of the strerror's causes of inconsistent it is, with the numbers. */
static void text_contradiction(const axxb_estimate *e) {
    switch (e->contradiction) {
    case AXXB_CONTRADICTION_NONE: break;
    case AXXB_CONTRADICTION_ROTATIONS:
        printf("  (no X fits the rotations: at the best X they disagree by %.3g deg RMS a\n"
               "   component, past any pose sensor's noise: the wrong --mount, or a pose"
               " inverted)\n",
               e->residual_rot_rad / DEG);
        break;
    case AXXB_CONTRADICTION_TRANSLATIONS:
        printf("  (the rotations fit, to %.3g deg RMS a component, and no X fits the"
               " translations,\n   %.3g mm RMS a component: camera translations in another"
               " unit than the robot's,\n   quaternions in another order than x y z w, or,"
               " every rotation about one axis,\n   the wrong --mount)\n",
               e->residual_rot_rad / DEG, e->residual_trans_m * 1000.0);
        break;
    case AXXB_CONTRADICTION_OUTLIERS:
        printf("  (the gate rejected %" PRIu64 " samples and accepted %" PRIu64
               ": the X of those it accepted, which the rest contradict, is not claimed)\n",
               e->rejected_screw + e->rejected_residual, e->samples_accepted);
        break;
    }
}

static void text_summary(const run *R, const axxb_estimate *e) {
    size_t i;
    printf("summary: status %s, %" PRIu64 " calibrations (%s, %s)\n",
           axxb_status_name(e->status), e->calibrations, pose_mount_name(R->cfg.mount),
           mode_name(R->cfg.mode));
    printf("  samples read %" PRIu64 ", used %" PRIu64 ", lines skipped %" PRIu64 "\n",
           R->samples_read, R->samples_used, R->lines_skipped);
    if (R->read_errors > 0)
        printf("  read errors %" PRIu64 ": the input was read in part only, and this is of "
               "that part\n", R->read_errors);
    if (R->cfg.mode != AXXB_MODE_FUSED) {
        printf("  motions accepted %" PRIu64 ", rejected", motions_accepted(R));
        for (i = 0; i < sizeof rejections / sizeof rejections[0]; i++)
            printf("%s %s %" PRIu64, i ? "," : "",
                   axxb_outcome_name(rejections[i]) + strlen("reject_"),
                   R->outcomes[rejections[i]]);
        printf("; degenerate pairs %" PRIu64 ", search restarts %" PRIu64 "\n",
               R->outcomes[AXXB_OUTCOME_DEGENERATE], R->restarts);
    } else
        printf("  gate: samples accepted %" PRIu64 ", pending %" PRIu64 ", rejected screw %"
               PRIu64 ", rejected residual %" PRIu64 ", keyframes evicted %" PRIu64
               ", pending dropped %" PRIu64 ", repeats %" PRIu64
               ", statistics restarts %" PRIu64 "\n",
               e->samples_accepted, R->outcomes[AXXB_OUTCOME_PENDING], e->rejected_screw,
               e->rejected_residual, e->keyframes_evicted, e->pending_dropped,
               R->outcomes[AXXB_OUTCOME_REPEAT], e->stats_restarts);
    if (R->cfg.mode == AXXB_MODE_FUSED && e->stream_changes > 0)
        printf("  stream changes %" PRIu64 " (X changed in %" PRIu64 "): the statistics hold"
               " samples from sample %" PRIu64 " on\n",
               e->stream_changes, e->x_changes, e->segment_start);
    if (e->status != AXXB_OK) {
        printf("  no estimate: %s\n", axxb_strerror(e->status));
        if (judged_against_noise(e))
            printf("  (rotation residual %.4g deg a component: a spread of the rotations under"
                   " about 100\n   times its square is taken for noise)\n",
                   e->residual_rot_rad / DEG);
        text_contradiction(e);
        if (e->status == AXXB_ERR_TOO_FEW_MOTIONS && R->cfg.mode == AXXB_MODE_FUSED) {
            if (R->samples_used < 3)
                printf("  (%" PRIu64 " samples used: an estimate needs three at least)\n",
                       R->samples_used);
            else if (R->samples_used - R->outcomes[AXXB_OUTCOME_REPEAT] < 3)
                printf("  (%" PRIu64 " of the %" PRIu64 " samples repeat the one before, bit for"
                       " bit: the robot and the camera\n   did not move between them)\n",
                       R->outcomes[AXXB_OUTCOME_REPEAT], R->samples_used);
            else if (e->samples_accepted == 0 && R->outcomes[AXXB_OUTCOME_PENDING] > 0)
                printf("  (the outlier gate tests a sample on its motions from earlier ones"
                       " that rotate by\n   --gate-beta-deg (%g deg) or more, from about 6"
                       " samples on, or on rotation angles alone\n   once %d samples none of"
                       " which rotates so have come; it uses no sample it could not\n   test:"
                       " --gate-sigmas 0 uses them untested)\n",
                       R->cfg.fused_min_rotation_rad / DEG, AXXB_RING_CAP);
        }
        if (!partly_determined(e)) return;
        printf("  the part the data determine (%s):\n",
               e->status == AXXB_ERR_NO_AXIS_TRANSLATION ? "all but the translation along the axis"
               : e->status == AXXB_ERR_PARALLEL_AXES     ? "the rotation, but about the axis"
                                                         : "the rotation");
        text_X(&e->X);
        if (has_axis(e))
            printf("  unobservable: %s (%.6f %.6f %.6f)\n",
                   e->status == AXXB_ERR_PARALLEL_AXES
                       ? "rotation about, translation across and along"
                       : "translation along",
                   e->unobservable_axis[0], e->unobservable_axis[1], e->unobservable_axis[2]);
        return;
    }
    if (R->batch_tried && R->batch_status == AXXB_OK) {
        printf("  X = %s, ", pose_x_name(R->cfg.mount));
        text_refined_over(R);
        printf("the online estimate's from sample %" PRIu64 ", t %.6f):\n", e->sample, R->est_t);
    } else
        printf("  X = %s, from sample %" PRIu64 " (t %.6f):\n", pose_x_name(R->cfg.mount),
               e->sample, R->est_t);
    text_X(&e->X);
    if (R->cfg.unknown_scale)
        printf("  scale %.9g (camera units per metre), sigma %.4g\n", e->scale, e->sigma_scale);
    if (R->cfg.camera_input == AXXB_CAMERA_MOTIONS)
        printf("  camera motion chain restarts %" PRIu64 "\n", e->chain_restarts);
    if (R->cfg.mode == AXXB_MODE_FUSED)
        printf("  sigma %.4g deg, %.4g m; consistency %.4g deg, %.4g m\n",
               e->sigma_rot_rad / DEG, e->sigma_trans_m, e->consistency_rot_rad / DEG,
               e->consistency_trans_m);
    else
        printf("  residuals %.4g deg, %.4g m; pair conditioning %.3g\n",
               e->residual_rot_rad / DEG, e->residual_trans_m, e->pair_conditioning);
}

/* ---- progress -------------------------------------------------------------------- */

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void progress_draw(run *R, double now) {
    double dt = now - R->t_start;
    double rate = dt > 0 ? (double)R->samples_read / dt : 0.0;
    /* the options' mode: R->cfg and the calibrator are set at the first valid sample */
    int fused = R->opt->cfg.mode == AXXB_MODE_FUSED;
    uint64_t accepted = fused ? (R->started ? gate_accepted(R) : 0) : motions_accepted(R);
    uint64_t rejected = fused ? gate_rejected(R) : motions_rejected(R);
    fprintf(stderr,
            "%saxxb: %" PRIu64 " samples, %.0f samples/s, %s accepted %" PRIu64
            " rejected %" PRIu64 ", status %s%s",
            R->progress_tty ? "\r" : "", R->samples_read, rate, fused ? "gate" : "motions",
            accepted, rejected, axxb_status_name(R->status), R->progress_tty ? "   " : "\n");
    R->t_last = now;
    R->progress_dirty = R->progress_tty;
}

static void progress_tick(run *R) {
    double now;
    if (!R->opt->progress) return;
    now = now_s();
    if (now - R->t_last >= (R->progress_tty ? PROGRESS_PERIOD : PROGRESS_LOG_PERIOD))
        progress_draw(R, now);
}

/* ---- samples --------------------------------------------------------------------- */

/* The calibrator is made at the first sample: only then is the mount final (a
 * "# mount:" header may come first). */
static void start(run *R) {
    axxb_config cfg = R->opt->cfg;
    if (R->opt->mount_auto) cfg.mount = R->header_seen ? R->header_mount : AXXB_EYE_IN_HAND;
    if (axxb_init(&R->calib, &cfg) != AXXB_OK) { /* checked in main: cannot happen */
        fputs("axxb: configuration refused by the library\n", stderr);
        exit(EXIT_USAGE);
    }
    R->cfg = cfg;
    R->status = AXXB_ERR_TOO_FEW_MOTIONS;
    R->started = 1;
}

/* A "# mount: eye-to-hand ..." header: remembered before the first sample (the last
 * one counts), checked against the mount in use after it. The value is the word after
 * "mount:"; a word that names no mount is reported, not passed over: a typo there
 * would otherwise calibrate the wrong mount without a word. `cut`: the line went on
 * past len (a long line), so a word that reaches len may be the start of a longer one. */
static void header_line(run *R, const char *line, size_t len, uint64_t line_no, int cut) {
    const char *v, *end = line + len;
    char word[16], q[4 * 24 + 8];
    size_t n = 0;
    axxb_mount m;
    axxb_mount in_use;
    if (!stream_comment_value(line, len, "mount:", &v)) return;
    while (v + n < end && !stream_is_sep(v[n])) n++;
    if (cut && v + n == end) {
        warn_line(R, line_no, "warning: the header's mount is cut at the line limit of %d "
                  "bytes; ignored", STREAM_MAX_LINE);
        return;
    }
    if (n < sizeof word) {
        memcpy(word, v, n);
        word[n] = '\0';
    }
    if (n >= sizeof word || !pose_mount_parse(word, &m)) {
        warn_line(R, line_no,
                  "warning: unknown mount '%s' in the header (expected eye-in-hand or "
                  "eye-to-hand); ignored",
                  stream_quote(q, v, n, 24));
        return;
    }
    if (!R->started && R->opt->mount_auto) {
        /* the earlier header by its line in this input, by file and line in another:
         * a bare line number would point into the wrong file */
        if (R->header_seen && m != R->header_mount && R->header_input == R->input)
            warn_line(R, line_no,
                      "warning: the stream said %s (line %" PRIu64
                      "), this header says %s; the later one counts",
                      pose_mount_name(R->header_mount), R->header_line, pose_mount_name(m));
        else if (R->header_seen && m != R->header_mount)
            warn_line(R, line_no,
                      "warning: the stream said %s (%s:%" PRIu64
                      "), this header says %s; the later one counts",
                      pose_mount_name(R->header_mount), R->header_file, R->header_line,
                      pose_mount_name(m));
        R->header_seen = 1;
        R->header_mount = m;
        R->header_line = line_no;
        R->header_file = R->shown;
        R->header_input = R->input;
        return;
    }
    in_use = R->started ? R->cfg.mount : R->opt->cfg.mount;
    if (m != in_use)
        warn_line(R, line_no, "warning: the stream says %s, the calibration runs %s",
                  pose_mount_name(m), pose_mount_name(in_use));
}

/* Which pose of a sample the library refuses, and why (axxb_push applies this check). */
static axxb_status check_poses(const run *R, const axxb_tf *T_bg, const axxb_tf *T_ct,
                               pose_which *which) {
    double tol = R->opt->cfg.orthonormal_tol;
    axxb_status st = axxb_tf_check(T_bg, tol);
    *which = st != AXXB_OK ? POSE_ROBOT : POSE_CAMERA;
    return st != AXXB_OK ? st : axxb_tf_check(T_ct, tol);
}

static void push_sample(run *R, const double *v, uint64_t line_no) {
    axxb_tf T_bg, T_ct;
    axxb_result res;
    pose_which which;
    double t;
    axxb_status st;
    int i;
    if (!isfinite(v[0])) {
        bad_line(R, line_no, "time t is not finite");
        return;
    }
    st = pose_from_numbers(R->opt->layout, v, R->opt->quat_tol, &t, &T_bg, &T_ct, &which);
    /* A refused line before the first sample must not end the header: the mount is
     * fixed by the first sample the library takes. */
    if (st == AXXB_OK && !R->started) st = check_poses(R, &T_bg, &T_ct, &which);
    if (st == AXXB_OK) {
        if (!R->started) start(R);
        st = axxb_push(&R->calib, &T_bg, &T_ct, &res);
        /* push does not say which pose it refused: ask the same check again */
        if (st != AXXB_OK) (void)check_poses(R, &T_bg, &T_ct, &which);
    }
    if (st != AXXB_OK) {
        double off = st == AXXB_ERR_NOT_ORTHONORMAL
                         ? orthonormality_error(which == POSE_ROBOT ? &T_bg : &T_ct)
                         : 0.0;
        if (off > 0.0 && off <= 1e-3)
            bad_line(R, line_no, "%s: %s (off by %.2g: rounding? a matrix printed with 6 "
                     "decimals can be 1.7e-6 off, with 5 1.7e-5; --orthonormal-tol takes such)",
                     pose_which_name(which), axxb_strerror(st), off);
        else if (st == AXXB_ERR_NOT_UNIT_QUATERNION) {
            double norm = pose_quaternion_norm(v, which);
            /* refused whatever the tolerance: "off by 1" within a --quat-tol of 1 or
             * more read as a contradiction (a tracker that lost the target writes one) */
            if (norm == 0.0)
                bad_line(R, line_no, "%s: quaternion is zero (norm 0): no rotation, whatever "
                         "--quat-tol", pose_which_name(which));
            else
                bad_line(R, line_no, "%s: %s (norm %.9g, off by %.2g; --quat-tol is %g)",
                         pose_which_name(which), axxb_strerror(st), norm, fabs(norm - 1.0),
                         R->opt->quat_tol);
        } else
            bad_line(R, line_no, "%s: %s", pose_which_name(which), axxb_strerror(st));
        return;
    }
    for (i = 0; i < 3; i++) {
        double x = T_bg.m[i][3];
        if (R->samples_used == 0 || x < R->lo[i]) R->lo[i] = x;
        if (R->samples_used == 0 || x > R->hi[i]) R->hi[i] = x;
    }
    if (R->opt->batch && !R->rec_full && !recording_add(&R->rec, &T_bg, &T_ct)) {
        R->rec_full = 1;
        fprintf(stderr, "axxb: --batch: out of memory after %lu samples: the final "
                "estimate will not be refined\n", (unsigned long)R->rec.n);
        recording_free(&R->rec); /* of no use now, and the run goes on */
    }
    R->samples_read++;
    R->samples_used++;
    R->last_file = R->file;
    R->last_shown = R->shown;
    R->last_line = line_no;
    R->last_t = t;
    R->outcomes[res.outcome]++;
    if (res.search_restarted) R->restarts++;
    if (res.estimate.stream_changes > R->stream_changes) {
        int x_changed = res.estimate.x_changes > R->x_changes;
        R->stream_changes = res.estimate.stream_changes;
        R->x_changes = res.estimate.x_changes;
        warn_line(R, line_no, "warning: the stream changed: the %d samples the gate rejected "
                  "last (from sample %" PRIu64 " on) agree with one another, not with the "
                  "samples before (%s); calibrating again from them, no estimate until "
                  "they make one", AXXB_WATCH_CAP, res.estimate.segment_start,
                  x_changed ? "X no longer fits them: the camera moved?"
                            : "X still fits them: the target or the base frame moved?");
    }
    emit_change(R, &res.estimate, res.calibrated, R->status, t, line_no);
    R->status = res.estimate.status;
}

/* `cut`: a long line, of which line[0, len) is all that holds fields (stream_cut). */
static void handle_line(run *R, const char *line, size_t len, uint64_t line_no, int cut) {
    double v[STREAM_MAX_FIELDS];
    size_t n = 0, where = 0, tok_len = 0, want = pose_layout_fields(R->opt->layout);
    const char *tok = NULL;
    char msg[STREAM_MESSAGE_MAX];
    stream_parse_status st = stream_parse(line, len, v, &n, &where, &tok, &tok_len);
    switch (st) {
    case STREAM_EMPTY: header_line(R, line, len, line_no, cut); return;
    case STREAM_NUMBERS: break;
    case STREAM_ERR_NUL:
    case STREAM_ERR_TOKEN:
    case STREAM_ERR_OVERFLOW:
        bad_line(R, line_no, "%s", stream_parse_message(msg, st, where, tok, tok_len));
        return;
    case STREAM_ERR_FIELDS:
        bad_line(R, line_no, "expected %zu numbers (--layout %s), found more than %d", want,
                 pose_layout_name(R->opt->layout), STREAM_MAX_FIELDS);
        return;
    }
    {
        pose_layout of;
        if (pose_layout_of_fields(n, &of)) R->lines_of_layout[of]++;
    }
    if (n != want) {
        bad_line(R, line_no, "expected %zu numbers (--layout %s), found %zu", want,
                 pose_layout_name(R->opt->layout), n);
        return;
    }
    push_sample(R, v, line_no);
}

/* Only separators and comment, however long: nothing to read, nothing lost. */
static int blank_line(const stream_reader *rd, stream_event ev, const char *line, size_t len) {
    return (ev != STREAM_LONG_LINE || rd->cut != STREAM_CUT_FIELDS) && stream_blank(line, len);
}

static void read_input(run *R, int fd) {
    static stream_reader rd; /* ~128 KiB: not for the stack */
    const char *line;
    size_t len;
    stream_init(&rd, stream_read_fd, &fd);
    for (;;) {
        stream_event ev = stream_next(&rd, &line, &len);
        /* a sample cut mid-number reads as a good one (a shorter number), and a
         * missing final line end is legal: said, not refused */
        if ((ev == STREAM_LINE || ev == STREAM_LONG_LINE) && rd.no_line_end &&
            !blank_line(&rd, ev, line, len))
            warn_line(R, rd.line_no, "warning: the last line has no line end: the input "
                      "may have been cut short (the line is read as it is)");
        switch (ev) {
        case STREAM_LINE:
            handle_line(R, line, len, rd.line_no, 0);
            progress_tick(R);
            break;
        case STREAM_LONG_LINE:
            /* what is cut is blanks or comment, which have no length limit (a logger's
             * long note after a good sample cost the sample, a line of padding broke a
             * motion chain); a header is read from the bytes kept (a long one was
             * dropped, and the other mount calibrated) */
            if (rd.cut == STREAM_CUT_FIELDS)
                bad_line(R, rd.line_no, "line longer than %d bytes", STREAM_MAX_LINE);
            else if (rd.cut == STREAM_CUT_COMMENT && stream_blank(line, len))
                warn_line(R, rd.line_no, "warning: a comment begins past the line limit of "
                          "%d bytes: not read (were it a header, it is not seen)",
                          STREAM_MAX_LINE);
            else
                handle_line(R, line, len, rd.line_no, 1);
            progress_tick(R);
            break;
        case STREAM_READ_ERROR:
            progress_break(R);
            fprintf(stderr, "axxb: %s: read error: %s\n", R->shown, strerror(rd.read_errno));
            R->read_errors++;
            break;
        case STREAM_END: return;
        }
    }
}

static void read_file(run *R, const char *path) {
    int fd;
    R->input++;
    R->shown = args_input_name(path);
    if (strcmp(path, "-") == 0) {
        R->file = "<stdin>";
        read_input(R, STDIN_FILENO);
        return;
    }
    R->file = path;
    fd = open(path, O_RDONLY);
    if (fd < 0) { /* it opened in check_files: it went away since */
        progress_break(R);
        fprintf(stderr, "axxb: cannot open '%s': %s\n", R->shown, strerror(errno));
        R->read_errors++;
        return;
    }
    read_input(R, fd);
    close(fd);
}

int main(int argc, char **argv) {
    static options opt;
    static run R; /* the calibrator is large and lives as long as the program */
    axxb_estimate est;
    int i;

    parse_options(&opt, argc, argv);
    if (axxb_init(&R.calib, &opt.cfg) != AXXB_OK) die_usage("the library refused the options");
    /* A zero tolerance is legal, and refuses every line a decimal print gives */
    if (opt.layout == POSE_LAYOUT_QUAT && opt.quat_tol == 0.0)
        fputs("axxb: warning: --quat-tol 0 accepts only quaternions of exactly unit norm, "
              "which printed decimals rarely are\n", stderr);
    if (opt.cfg.orthonormal_tol == 0.0)
        fputs("axxb: warning: --orthonormal-tol 0 accepts only rotation blocks orthonormal "
              "to the last bit, which printed or computed ones rarely are\n", stderr);
    check_files(&opt);
    warn_unread_flags(&opt);
    R.opt = &opt;
    R.status = AXXB_ERR_TOO_FEW_MOTIONS;
    R.t_start = R.t_last = opt.progress ? now_s() : 0.0;
    R.progress_tty = isatty(STDERR_FILENO);
    if (opt.text) text_header(&opt.cfg);

    if (opt.nfiles == 0) {
        read_file(&R, "-");
    } else {
        for (i = 0; i < opt.nfiles; i++) read_file(&R, opt.files[i]);
    }
    if (!R.started) start(&R);
    /* fused mode defers solves (axxb_refresh): the end of the input is where the last
     * samples must count; a solve made here is a calibration like any other */
    axxb_estimate_get(&R.calib, &est);
    {
        uint64_t before = est.calibrations;
        axxb_status was = R.status;
        (void)axxb_refresh(&R.calib); /* a failure leaves the estimate as it was */
        R.status = axxb_estimate_get(&R.calib, &est);
        if (R.last_file != NULL) { /* events are of the last valid sample */
            R.file = R.last_file;
            R.shown = R.last_shown;
            emit_change(&R, &est, est.calibrations > before, was, R.last_t, R.last_line);
        }
    }

    if (opt.progress) {
        progress_draw(&R, now_s());
        progress_break(&R);
    }
    if (opt.batch) batch_refine(&R, &est);
    if (est.status != AXXB_OK) unit_hint(&R);
    scale_hint(&R, &est);
    layout_hint(&R);
    if (opt.text) {
        text_summary(&R, &est);
        if (opt.batch) text_batch(&R);
    } else
        json_summary(&R, &est);
    flush_events();
    recording_free(&R.rec);
    if (R.read_errors > 0) return EXIT_INPUT;
    return est.status == AXXB_OK ? EXIT_ESTIMATE : EXIT_NO_ESTIMATE;
}
