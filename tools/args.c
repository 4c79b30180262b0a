/*
 * args.c -- see args.h.
 */
#include "args.h"
#include "stream.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int args_names(const char *arg, const char *name) {
    size_t n = strlen(name);
    return strncmp(arg, name, n) == 0 && (arg[n] == '\0' || arg[n] == '=');
}

int args_match(int argc, char **argv, int *i, const char *name, const char **value) {
    const char *a = argv[*i];
    size_t n = strlen(name);
    if (!args_names(a, name)) return 0;
    if (a[n] == '=') {
        *value = a + n + 1;
        return 1;
    }
    if (*i + 1 < argc) {
        *i += 1;
        *value = argv[*i];
    } else {
        *value = NULL;
    }
    return 1;
}

int args_double(const char *s, double *out) {
    char *end;
    double v;
    if (*s == '\0') return 0;
    v = strtod(s, &end);
    /* ERANGE on underflow comes with the nearest subnormal or 0, which is the value
     * meant (the stream reader takes it so too); on overflow v is inf, refused below */
    if (*end != '\0' || !isfinite(v)) return 0;
    *out = v;
    return 1;
}

int args_u64(const char *s, uint64_t lo, uint64_t hi, uint64_t *out) {
    char *end;
    unsigned long long v;
    if (*s < '0' || *s > '9') return 0; /* strtoull would take "-1" as a huge value */
    errno = 0;
    v = strtoull(s, &end, 10);
    if (*end != '\0' || errno == ERANGE || v < lo || v > hi) return 0;
    *out = (uint64_t)v;
    return 1;
}

void args_flush_stdout(const char *prog) {
    /* errno is not cleared first: when only ferror tells (the write that failed was
     * earlier, and stdio dropped what it held), the cause is still in errno, since the
     * output calls after it set errno only when they fail too */
    if (fflush(stdout) == 0 && !ferror(stdout)) return;
    if (errno != 0)
        fprintf(stderr, "%s: write error: %s\n", prog, strerror(errno));
    else
        fprintf(stderr, "%s: write error\n", prog);
    exit(1);
}

void args_die_usage(const char *prog, const char *fmt, ...) {
    va_list ap;
    fprintf(stderr, "%s: ", prog);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fprintf(stderr, "\nTry '%s --help'.\n", prog);
    exit(2);
}

/* Every name made, kept reachable from here: they live as long as the program, and
 * LeakSanitizer (the CLI tests run axxb under it) sees that they are not lost. */
typedef struct shown_name {
    struct shown_name *next;
    char text[1]; /* 4 * strlen + 8 bytes, stream_quote's room */
} shown_name;
static shown_name *shown_names;

const char *args_input_name(const char *path) {
    size_t n = strlen(path);
    shown_name *s;
    if (strcmp(path, "-") == 0) return "<stdin>";
    s = malloc(sizeof *s + 4 * n + 8);
    if (s == NULL) return "(name not shown: out of memory)";
    s->next = shown_names;
    shown_names = s;
    return stream_quote_name(s->text, path, n);
}
