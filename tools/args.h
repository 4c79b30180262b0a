/*
 * args.h -- strict command-line value parsing shared by the tools: a flag's value is
 * taken whole or refused, never half-read (strtod's "3abc" is an error, not 3); and the
 * ways every tool ends, the same for all of them.
 */
#ifndef AXXB_TOOLS_ARGS_H
#define AXXB_TOOLS_ARGS_H

#include <stdint.h>

/* Is arg the flag `name`, alone or as "--name=value"? */
int args_names(const char *arg, const char *name);

/* Does argv[*i] name the flag `name` ("--name" or "--name=value")? Then *value is
 * the value (after '=', or argv[*i + 1], and *i advances past it), or NULL when the
 * flag has none. For flags that take a value. */
int args_match(int argc, char **argv, int *i, const char *name, const char **value);

/* s, whole, as a finite double. Returns 0 when it is not one. */
int args_double(const char *s, double *out);

/* s, whole, as a decimal integer in [lo, hi]. Returns 0 when it is not one. */
int args_u64(const char *s, uint64_t lo, uint64_t hi, uint64_t *out);

/* How the FILE operand path is named on stderr: "<stdin>" for "-", else path with
 * stream_quote_name's escapes (control bytes, '\\' and bytes of no well-formed, safe
 * UTF-8 character, as \xHH): a newline in a name forged a message line of its own, an ESC recoloured the terminal. The
 * string lives as long as the program (call it once a name, or on the way out). */
const char *args_input_name(const char *path);

/* "PROG: <message>" and "Try 'PROG --help'." on stderr, then exit status 2 (usage
 * error), the same for every tool. */
void args_die_usage(const char *prog, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 2, 3), noreturn))
#endif
    ;

/* Flushes stdout; when that or an earlier write to it failed, says "PROG: write error:
 * <why>" on stderr and exits with status 1. Every output goes through it before the
 * program ends (--help and --version too): with SIGPIPE ignored, or on a full disk, a
 * failed write shows nowhere else. */
void args_flush_stdout(const char *prog);

#endif
