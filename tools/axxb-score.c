/*
 * axxb-score.c -- compares axxb's final estimate with the reference a stream names.
 *
 *   axxb-score [--max-rot-deg D] [--max-trans-m M] STREAM [OUTPUT]
 *
 * STREAM is a pose stream with a "# reference T_...: x y z qx qy qz qw" header (as
 * axxb-sim writes and some files of ../shared/data/real carry); OUTPUT is axxb's JSON
 * Lines (standard input when absent or '-'). It prints the final estimate, the
 * reference and the difference. Exit status: 0 the estimate is within the bounds given
 * (or none were given), 1 it is not, or there is no estimate, or the output could not
 * be written; 2 usage error, no reference or a malformed one, or an input that could not
 * be read (an OUTPUT without axxb's JSON summary too). It exists for `make demo` and the
 * CLI tests.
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
#include <unistd.h>

#include "args.h"
#include "axxb.h"
#include "stream.h"

#define PI 3.14159265358979323846

static void die(int code, const char *fmt, ...) {
    va_list ap;
    fputs("axxb-score: ", stderr);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
    exit(code);
}

static int open_input(const char *path) {
    int fd;
    if (strcmp(path, "-") == 0) return STDIN_FILENO;
    fd = open(path, O_RDONLY);
    if (fd < 0) die(2, "cannot open '%s': %s", args_input_name(path), strerror(errno));
    return fd;
}

/* A failed read is said as such, exit 2: a stream or an output read in part would
 * say "no reference" or "no summary" of a file that has them. */
static void read_failed(const char *path, const stream_reader *rd) {
    die(2, "%s: read error: %s", args_input_name(path), strerror(rd->read_errno));
}

/* "FILE:LINE: malformed reference: ..." and exit 2: a header read in part would score
 * against another X (a missing 7th number read as 0). */
static void malformed(const char *path, uint64_t line_no, const char *fmt, ...) {
    char why[STREAM_MESSAGE_MAX + 64]; /* the longest: a parse message */
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(why, sizeof why, fmt, ap);
    va_end(ap);
    die(2, "%s:%" PRIu64 ": malformed reference: %s", args_input_name(path), line_no, why);
}

/* X <- the 7 numbers of a reference header, s[0, n) (NUL-terminated at n), by the
 * stream's syntax: separators blanks or commas, '#' a comment. */
static void parse_reference(const char *path, uint64_t line_no, const char *s, size_t n,
                            axxb_tf *X) {
    double p[STREAM_MAX_FIELDS];
    size_t count = 0, where = 0, tok_len = 0;
    const char *tok = NULL;
    char msg[STREAM_MESSAGE_MAX];
    int i;
    stream_parse_status st = stream_parse(s, n, p, &count, &where, &tok, &tok_len);
    switch (st) {
    case STREAM_NUMBERS:
    case STREAM_EMPTY: break;
    case STREAM_ERR_NUL:
    case STREAM_ERR_TOKEN:
    case STREAM_ERR_OVERFLOW:
        malformed(path, line_no, "%s", stream_parse_message(msg, st, where, tok, tok_len));
        break;
    case STREAM_ERR_FIELDS: break; /* count is over 7: said below */
    }
    if (count != 7)
        malformed(path, line_no, "expected 7 numbers (x y z qx qy qz qw), found %s%zu",
                  count > STREAM_MAX_FIELDS ? "more than " : "",
                  count > STREAM_MAX_FIELDS ? (size_t)STREAM_MAX_FIELDS : count);
    for (i = 0; i < 7; i++)
        if (!isfinite(p[i])) malformed(path, line_no, "field %d is not finite: %g", i + 1, p[i]);
    if (axxb_tf_from_quat(X, p, p + 3, AXXB_DEFAULT_QUATERNION_TOL) != AXXB_OK)
        malformed(path, line_no, "the quaternion's norm is %.9g, not 1 within %g",
                  sqrt(p[3] * p[3] + p[4] * p[4] + p[5] * p[5] + p[6] * p[6]),
                  AXXB_DEFAULT_QUATERNION_TOL);
}

/* The reference of the stream's first header: *name <- "T_gripper_camera" or similar. */
static int read_reference(const char *path, axxb_tf *X, char name[64]) {
    static stream_reader rd;
    const char *line, *v;
    size_t len;
    int fd = open_input(path), found = 0;
    stream_event ev;
    stream_init(&rd, stream_read_fd, &fd);
    while (!found && (ev = stream_next(&rd, &line, &len)) != STREAM_END) {
        const char *end = line + len;
        size_t n;
        if (ev == STREAM_READ_ERROR) read_failed(path, &rd);
        if (ev != STREAM_LINE || !stream_comment_value(line, len, "reference ", &v)) continue;
        for (n = 0; n < 63 && v + n < end && v[n] != ':'; n++) name[n] = v[n];
        name[n] = '\0';
        if (v + n == end || v[n] != ':') continue; /* prose: "# reference frames ..." */
        parse_reference(path, rd.line_no, v + n + 1, (size_t)(end - (v + n + 1)), X);
        found = 1;
    }
    if (fd != STDIN_FILENO) close(fd);
    return found;
}

/* Copies the last summary line of axxb's output into buf. */
static int read_summary(const char *path, char *buf, size_t cap) {
    static stream_reader rd;
    const char *line;
    size_t len;
    int fd = open_input(path), found = 0;
    stream_event ev;
    stream_init(&rd, stream_read_fd, &fd);
    while ((ev = stream_next(&rd, &line, &len)) != STREAM_END) {
        if (ev == STREAM_READ_ERROR) read_failed(path, &rd);
        if (ev != STREAM_LINE || strstr(line, "\"event\":\"summary\"") == NULL) continue;
        if (len >= cap) len = cap - 1;
        memcpy(buf, line, len);
        buf[len] = '\0';
        found = 1;
    }
    if (fd != STDIN_FILENO) close(fd);
    return found;
}

/* The 16 numbers of "X":[[..],[..],[..],[..]], or 0 when X is null or absent. */
static int summary_X(const char *s, axxb_tf *X) {
    const char *p = strstr(s, "\"X\":");
    int i;
    if (p == NULL) return 0;
    p += 4;
    if (strncmp(p, "null", 4) == 0) return 0;
    for (i = 0; i < 16; i++) {
        char *end;
        while (*p == '[' || *p == ',' || *p == ']' || *p == ' ') p++;
        X->m[i / 4][i % 4] = strtod(p, &end);
        if (end == p) return 0;
        p = end;
    }
    return 1;
}

/* The text of "key":"value" or "key":number, for display. */
static void field(const char *s, const char *key, char *out, size_t cap) {
    const char *p = strstr(s, key);
    size_t n = 0;
    out[0] = '\0';
    if (p == NULL) return;
    p += strlen(key);
    if (*p == '"') p++;
    while (p[n] != '\0' && p[n] != '"' && p[n] != ',' && p[n] != '}' && n + 1 < cap) n++;
    memcpy(out, p, n);
    out[n] = '\0';
}

static void print_pose(const char *label, const axxb_tf *T) {
    double t[3], q[4];
    axxb_tf_to_quat(t, q, T);
    printf("  %-10s x y z %11.6f %11.6f %11.6f m   qx qy qz qw %9.6f %9.6f %9.6f %9.6f\n", label,
           t[0], t[1], t[2], q[0], q[1], q[2], q[3]);
}

#define USAGE "usage: axxb-score [--max-rot-deg D] [--max-trans-m M] STREAM [OUTPUT]"
#define HELP                                                                                \
    "Compares axxb's final estimate (the summary of its JSON Lines in OUTPUT, standard\n"  \
    "input when absent or '-') with the X that STREAM's '# reference ...' header names,\n" \
    "and prints both and the difference.\n"                                                \
    "  --max-rot-deg D   exit 1 when the rotation error is above D degrees\n"             \
    "  --max-trans-m M   exit 1 when the translation error is above M metres\n"           \
    "Exit status: 0 within the bounds given (or none given), 1 over one or no estimate\n"  \
    "(a status other than ok, even with part of X) or the output could not be written,\n" \
    "2 usage error, no reference in STREAM or a malformed one, a reference of the\n"    \
    "other mount than axxb's summary, or an input that could not be read (an OUTPUT\n"  \
    "without axxb's JSON summary, or a summary of status ok without an X).\n"

int main(int argc, char **argv) {
    static char summary[1 << 16];
    const char *stream = NULL, *output = "-", *v;
    double max_rot_deg = -1.0, max_trans = -1.0, rot, trans;
    axxb_tf X_ref, X;
    char name[64], status[32], calibs[32], mount[32];
    int i, files = 0, over;

    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            printf("%s\n%s", USAGE, HELP);
            args_flush_stdout("axxb-score");
            return 0;
        } else if (args_match(argc, argv, &i, "--max-rot-deg", &v)) {
            if (v == NULL || !args_double(v, &max_rot_deg) || max_rot_deg < 0.0)
                die(2, "--max-rot-deg: a number of degrees >= 0");
        } else if (args_match(argc, argv, &i, "--max-trans-m", &v)) {
            if (v == NULL || !args_double(v, &max_trans) || max_trans < 0.0)
                die(2, "--max-trans-m: a number of metres >= 0");
        } else if (argv[i][0] == '-' && argv[i][1] != '\0') {
            die(2, "unknown option '%s'\n%s", argv[i], USAGE);
        } else if (files == 0) {
            stream = argv[i];
            files++;
        } else if (files == 1) {
            output = argv[i];
            files++;
        } else {
            die(2, "%s", USAGE);
        }
    }
    if (stream == NULL) die(2, "%s", USAGE);
    if (!read_reference(stream, &X_ref, name))
        die(2, "%s: no '# reference' header", args_input_name(stream));
    /* an input that is not axxb's JSON Lines (its text format, an empty file) is one that
     * could not be read, as --help says: not a failed estimate */
    if (!read_summary(output, summary, sizeof summary))
        die(2, "%s: no summary: not axxb's JSON Lines output (--format json)",
            args_input_name(output));
    field(summary, "\"status\":", status, sizeof status);
    field(summary, "\"calibrations\":", calibs, sizeof calibs);
    field(summary, "\"mount\":", mount, sizeof mount);
    /* an X of the other mount is another transform: comparing them is a usage error */
    if ((strcmp(name, "T_gripper_camera") == 0 && strcmp(mount, "eye-to-hand") == 0) ||
        (strcmp(name, "T_base_camera") == 0 && strcmp(mount, "eye-in-hand") == 0))
        die(2, "%s: the reference is %s, but axxb ran %s", args_input_name(stream), name, mount);
    if (strcmp(status, "ok") != 0) {
        /* a part of X (the rotation, say) is no estimate: that is a fail, whatever the
         * bounds, and the part is shown only for what it is worth */
        printf("no estimate (status %s)\n", status);
        if (summary_X(summary, &X)) {
            axxb_tf_distance(&rot, &trans, &X, &X_ref);
            printf("  the part determined, against %s: rotation %.4g deg\n", name,
                   rot * 180.0 / PI);
        }
        args_flush_stdout("axxb-score");
        return 1;
    }
    if (!summary_X(summary, &X))
        die(2, "%s: a summary of status ok without an X", args_input_name(output));
    axxb_tf_distance(&rot, &trans, &X, &X_ref);
    printf("%s after %s calibrations (status %s):\n", name, calibs, status);
    print_pose("estimate", &X);
    print_pose("reference", &X_ref);
    printf("  error      rotation %.4g deg, translation %.4g mm\n", rot * 180.0 / PI,
           trans * 1000.0);
    over = 0;
    if (max_rot_deg >= 0.0 && !(rot * 180.0 / PI <= max_rot_deg)) {
        printf("  over the bound: rotation error above %g deg\n", max_rot_deg);
        over = 1;
    }
    if (max_trans >= 0.0 && !(trans <= max_trans)) {
        printf("  over the bound: translation error above %g m\n", max_trans);
        over = 1;
    }
    args_flush_stdout("axxb-score");
    return over;
}
