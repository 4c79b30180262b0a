/*
 * fuzz_stream.c -- libFuzzer target for the line reader, the number parser and the
 * push path: bytes -> stream_next -> stream_parse -> pose_from_numbers -> axxb_push.
 *
 * Input: byte 0 picks the layout, mount, mode (paper, traditional, fused), the unknown
 * scale and the camera input form; byte 1 the size of the reads the
 * reader gets (1..256 bytes), so that lines split across reads at every offset; the
 * rest is the stream. Built with a tiny STREAM_MAX_LINE (tools.mk) so that long
 * lines are reachable.
 *
 * Beyond "no crash, no sanitizer report" it checks:
 *   - every line returned is NUL-terminated at its length, within the limit;
 *   - the reader returns the same lines, and says the same of a last line without a
 *     line end and of what a long line's cut held, whatever the read sizes (the stream read in one piece gives the same
 *     sequence: incremental equals one-shot);
 *   - a header's value (stream_comment_value) starts within its line, and the same
 *     whatever the read sizes;
 *   - a line quoted as a name (stream_quote_name) fits its buffer and is well-formed
 *     UTF-8 with no control, C1 control, line separator or bidirectional override;
 *   - a calibration is always a finite rigid transform.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "axxb.h"
#include "pose.h"
#include "stream.h"

typedef struct {
    const uint8_t *p;
    size_t n, chunk;
} memory_input;

static long memory_read(void *ctx, char *buf, size_t n) {
    memory_input *m = ctx;
    size_t k = m->n < n ? m->n : n;
    if (k > m->chunk) k = m->chunk;
    memcpy(buf, m->p, k);
    m->p += k;
    m->n -= k;
    return (long)k;
}

static uint64_t fnv(uint64_t h, const void *p, size_t n) {
    const unsigned char *b = p;
    size_t i;
    for (i = 0; i < n; i++) h = (h ^ b[i]) * 0x100000001b3ULL;
    return h;
}

/* Where a header's value starts, if the line is one: within the line, whatever its
 * bytes (a key with a space, which matches a run of separators, and one without). */
static uint64_t header(uint64_t h, const char *line, size_t len) {
    static const char *const keys[] = {"mount:", "reference "};
    size_t k;
    for (k = 0; k < 2; k++) {
        const char *v = NULL;
        size_t at = (size_t)-1;
        if (stream_comment_value(line, len, keys[k], &v)) {
            if (v < line || v > line + len) abort();
            at = (size_t)(v - line);
        }
        h = fnv(h, &at, sizeof at);
    }
    return h;
}

/* stream_quote_name's promise, on any bytes: within 4 n + 8, and nothing a terminal would
 * act on or show as other than it is. */
static void quoted_name(const char *line, size_t len) {
    static char q[4 * STREAM_MAX_LINE + 8];
    const unsigned char *p = (const unsigned char *)stream_quote_name(q, line, len);
    size_t n = strlen(q), i, k;
    if (n > 4 * len + 8) abort();
    for (i = 0; i < n; i += k) {
        unsigned long cp;
        k = p[i] < 0x80 ? 1 : p[i] >= 0xc2 && p[i] <= 0xdf ? 2 : p[i] >= 0xe0 && p[i] <= 0xef ? 3
            : p[i] >= 0xf0 && p[i] <= 0xf4 ? 4 : 0;
        if (k == 0 || i + k > n) abort();
        cp = k == 1 ? p[i] : p[i] & (0x7fu >> k);
        for (size_t j = 1; j < k; j++) {
            if ((p[i + j] & 0xc0) != 0x80) abort();
            cp = cp << 6 | (p[i + j] & 0x3fu);
        }
        if (cp < 0x20 || (cp >= 0x7f && cp < 0xa0) || cp == 0x2028 || cp == 0x2029 ||
            (cp >= 0x202a && cp <= 0x202e) || (cp >= 0x2066 && cp <= 0x2069) ||
            (cp >= 0xd800 && cp <= 0xdfff) || cp > 0x10ffff)
            abort();
    }
}

/* Reads the whole stream with reads of `chunk` bytes, pushing samples when c is not
 * NULL. Returns a hash of the sequence of events and lines. */
static uint64_t run(const uint8_t *data, size_t size, size_t chunk, pose_layout layout,
                    axxb_calib *c) {
    static stream_reader rd;
    memory_input m;
    const char *line, *tok;
    size_t len, n, where, tok_len;
    stream_event ev;
    uint64_t h = 0xcbf29ce484222325ULL;
    m.p = data;
    m.n = size;
    m.chunk = chunk;
    stream_init(&rd, memory_read, &m);
    while ((ev = stream_next(&rd, &line, &len)) != STREAM_END) {
        double v[STREAM_MAX_FIELDS], t;
        axxb_tf bg, ct;
        axxb_result res;
        pose_which which;
        if (ev == STREAM_READ_ERROR) abort(); /* memory never fails */
        if (len > STREAM_MAX_LINE || line[len] != '\0') abort();
        h = fnv(h, &ev, sizeof ev);
        h = fnv(h, line, len);
        h = fnv(h, &rd.no_line_end, sizeof rd.no_line_end);
        if (ev == STREAM_LONG_LINE) h = fnv(h, &rd.cut, sizeof rd.cut);
        h = header(h, line, len);
        quoted_name(line, len);
        if (ev != STREAM_LINE || c == NULL) continue;
        if (stream_parse(line, len, v, &n, &where, &tok, &tok_len) != STREAM_NUMBERS) continue;
        if (n != pose_layout_fields(layout)) continue;
        if (pose_from_numbers(layout, v, AXXB_DEFAULT_QUATERNION_TOL, &t, &bg, &ct, &which) !=
            AXXB_OK)
            continue;
        if (axxb_push(c, &bg, &ct, &res) != AXXB_OK) continue;
        if (res.calibrated &&
            (res.estimate.status != AXXB_OK || axxb_tf_check(&res.estimate.X, 1e-6) != AXXB_OK))
            abort();
    }
    return h;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    static axxb_calib c;
    axxb_config cfg;
    pose_layout layout;
    size_t chunk;
    if (size < 2) return 0;
    layout = (pose_layout)(data[0] % 3);
    chunk = (size_t)data[1] + 1;
    axxb_config_default(&cfg);
    cfg.mount = (data[0] & 4) ? AXXB_EYE_TO_HAND : AXXB_EYE_IN_HAND;
    cfg.mode = (axxb_mode)((data[0] >> 3) % 3); /* paper, traditional, fused */
    cfg.unknown_scale = (data[0] & 32) != 0;
    cfg.camera_input = (data[0] & 64) ? AXXB_CAMERA_MOTIONS : AXXB_CAMERA_POSES;
    if (axxb_init(&c, &cfg) != AXXB_OK) abort();
    if (run(data + 2, size - 2, chunk, layout, &c) !=
        run(data + 2, size - 2, (size_t)1 << 20, layout, NULL))
        abort();
    return 0;
}
