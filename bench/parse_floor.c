/*
 * parse_floor.c -- the parse-only floor of the CLI benchmark: reads the same lines
 * with the same routines as axxb (tools/stream.c) and converts the same numbers, and
 * does nothing else. axxb's time over this one is what calibrating costs.
 *
 *   parse_floor [FILE]    prints the lines, sample lines and a checksum of the numbers
 *
 * The checksum keeps the compiler from dropping the conversions as dead code.
 */
#define _POSIX_C_SOURCE 200809L

#include <fcntl.h>
#include <inttypes.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "stream.h"

int main(int argc, char **argv) {
    static stream_reader rd;
    double v[STREAM_MAX_FIELDS], sum = 0.0;
    uint64_t samples = 0;
    const char *line, *tok;
    size_t len, n, where, tok_len, i;
    stream_event ev;
    int fd = STDIN_FILENO;
    if (argc > 1 && strcmp(argv[1], "-") != 0) {
        fd = open(argv[1], O_RDONLY);
        if (fd < 0) {
            perror(argv[1]);
            return 2;
        }
    }
    stream_init(&rd, stream_read_fd, &fd);
    while ((ev = stream_next(&rd, &line, &len)) != STREAM_END) {
        if (ev != STREAM_LINE) continue;
        if (stream_parse(line, len, v, &n, &where, &tok, &tok_len) != STREAM_NUMBERS) continue;
        samples++;
        for (i = 0; i < n; i++) sum += v[i];
    }
    printf("parse_floor: %" PRIu64 " lines, %" PRIu64 " sample lines, checksum %.17g\n",
           rd.line_no, samples, sum);
    return 0;
}
