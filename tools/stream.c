/*
 * stream.c -- bytes to lines, lines to numbers. See stream.h.
 */
#define _POSIX_C_SOURCE 200809L

#include "stream.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

void stream_init(stream_reader *r, stream_read_fn read, void *ctx) {
    r->read = read;
    r->ctx = ctx;
    r->line_no = 0;
    r->start = r->end = 0;
    r->eof = 0;
    r->read_errno = 0;
    r->after_cr = 0;
    r->no_line_end = 0;
    r->bom_settled = 0;
}

long stream_read_fd(void *ctx, char *buf, size_t n) {
    int fd = *(const int *)ctx;
    for (;;) {
        ssize_t got = read(fd, buf, n);
        if (got >= 0) return (long)got;
        if (errno == EAGAIN || errno == EWOULDBLOCK) {
            /* A non-blocking descriptor (a stdin some launcher left O_NONBLOCK) has no
             * data yet: that is a live stream waiting, not an error. poll blocks where
             * read would not; its own failure (other than EINTR) is the error. */
            struct pollfd p;
            p.fd = fd;
            p.events = POLLIN;
            p.revents = 0;
            if (poll(&p, 1, -1) < 0 && errno != EINTR) return -1;
        } else if (errno != EINTR) {
            return -1;
        }
    }
}

static int is_sep(char c) { return c == ' ' || c == '\t' || c == ','; }

int stream_is_sep(char c) { return is_sep(c); }

/* Reads the bytes [p, end) of a long line past the ones it returns into r->cut, one piece
 * at a time as they pass, from STREAM_CUT_BLANK; settled at the first byte that is not
 * a separator. */
static void scan_cut(stream_reader *r, const char *p, const char *end) {
    for (; p < end && r->cut == STREAM_CUT_BLANK; p++)
        if (*p == '#')
            r->cut = STREAM_CUT_COMMENT;
        else if (!is_sep(*p))
            r->cut = STREAM_CUT_FIELDS;
}

/* A '#' among the bytes returned makes all the rest comment, whatever it holds. */
static void settle_cut(stream_reader *r, const char *kept) {
    if (memchr(kept, '#', STREAM_MAX_LINE) != NULL) r->cut = STREAM_CUT_BLANK;
}

/* The room kept free at the end of buf for the NUL after a last line that has no
 * line end. */
#define CAP (sizeof(((stream_reader *)0)->buf) - 1)

/* One read into the free tail of the buffer. Called only when the unread bytes hold
 * no line end and at most STREAM_MAX_LINE + 1 bytes, so after moving them to the
 * front at least a chunk is free. */
static void fill(stream_reader *r) {
    long got;
    if (CAP - r->end < STREAM_CHUNK && r->start > 0) {
        memmove(r->buf, r->buf + r->start, r->end - r->start);
        r->end -= r->start;
        r->start = 0;
    }
    got = r->read(r->ctx, r->buf + r->end, CAP - r->end);
    if (got > 0)
        r->end += (size_t)got;
    else if (got == 0)
        r->eof = 1;
    else
        r->read_errno = errno ? errno : EIO;
}

/* The first line end in [from, to): a '\n' or a '\r', whichever comes first (a '\n'
 * right after a '\r' is the second half of a CRLF: stream_next skips it). memchr for
 * '\n', then for '\r' before it, in a window that doubles: unbounded, the '\n' scan
 * crossed the whole buffer for every line of lone '\r's (4 MB of them took 10 s, as
 * many '\n's 0.3 s). The work is at most twice the line's length plus a window, and
 * memchr keeps '\n' lines as fast as they were (a byte loop cost 9% of the parse). */
static const char *line_end(const char *from, const char *to) {
    size_t window = 64;
    while (from < to) {
        const char *stop = (size_t)(to - from) > window ? from + window : to;
        const char *nl = memchr(from, '\n', (size_t)(stop - from));
        const char *cr = memchr(from, '\r', (size_t)((nl != NULL ? nl : stop) - from));
        if (cr != NULL) return cr;
        if (nl != NULL) return nl;
        from = stop;
        window *= 2;
    }
    return NULL;
}

/* Drops a UTF-8 byte-order mark at the start of the input (Windows editors write one;
 * it hid a first-line "# mount:" header). Before any line is cut, so that a first line
 * too long for the buffer loses it as a short one does, however the reads fall: 0 while
 * the bytes so far are the start of one and more may come. */
static int settle_bom(stream_reader *r) {
    static const char bom[3] = {'\xEF', '\xBB', '\xBF'};
    size_t k = r->end - r->start;
    if (k < 3 && memcmp(r->buf + r->start, bom, k) == 0 && !r->eof && !r->read_errno) return 0;
    if (k >= 3 && memcmp(r->buf + r->start, bom, 3) == 0) r->start += 3;
    r->bom_settled = 1;
    return 1;
}

/* Returns buf[s, e) as the next line and makes `next` the first unread byte. */
static stream_event emit(stream_reader *r, size_t s, size_t e, size_t next, const char **line,
                         size_t *len) {
    stream_event ev = STREAM_LINE;
    r->no_line_end = next == e; /* else next is past the line end */
    if (e - s > STREAM_MAX_LINE) { /* it fitted in the buffer, but the limit is the limit */
        r->cut = STREAM_CUT_BLANK;
        scan_cut(r, r->buf + s + STREAM_MAX_LINE, r->buf + e);
        settle_cut(r, r->buf + s);
        e = s + STREAM_MAX_LINE;
        ev = STREAM_LONG_LINE;
    }
    r->buf[e] = '\0';
    r->start = next;
    r->line_no++;
    *line = r->buf + s;
    *len = e - s;
    return ev;
}

/* The unread bytes are a line longer than STREAM_MAX_LINE with no end in sight. Keep
 * its first STREAM_MAX_LINE bytes at the front for the caller and read the rest into
 * the space behind them, discarding it, until its line end (or the end of input). */
static stream_event skip_long(stream_reader *r, const char **line, size_t *len) {
    const size_t scratch = STREAM_MAX_LINE + 1;
    r->cut = STREAM_CUT_BLANK;
    scan_cut(r, r->buf + r->start + STREAM_MAX_LINE, r->buf + r->end); /* moved over next */
    memmove(r->buf, r->buf + r->start, STREAM_MAX_LINE);
    r->buf[STREAM_MAX_LINE] = '\0';
    r->start = r->end = scratch;
    while (!r->eof && !r->read_errno) {
        const char *nl;
        r->start = r->end = scratch;
        fill(r); /* start > 0 and the tail holds a chunk: no move, prefix intact */
        nl = line_end(r->buf + r->start, r->buf + r->end);
        scan_cut(r, r->buf + r->start, nl != NULL ? nl : r->buf + r->end);
        if (nl != NULL) {
            r->start = (size_t)(nl - r->buf) + 1;
            r->after_cr = *nl == '\r';
            break;
        }
    }
    r->no_line_end = r->eof; /* the loop stops at eof only when no line end came */
    if (r->read_errno && r->cut == STREAM_CUT_BLANK) r->cut = STREAM_CUT_FIELDS; /* unread */
    settle_cut(r, r->buf);
    if (r->eof || r->read_errno) r->start = r->end;
    r->line_no++;
    *line = r->buf;
    *len = STREAM_MAX_LINE;
    return STREAM_LONG_LINE;
}

/* Lines end at a '\n', a "\r\n" or a lone '\r' (files from old Mac editors and some
 * serial-port loggers end lines so), as Python's universal newlines end them. A line
 * is returned as soon as its '\r' is read: whether a '\n' follows is settled on the
 * next call (after_cr), so that a live stream never waits a line for it. */
stream_event stream_next(stream_reader *r, const char **line, size_t *len) {
    size_t scanned = 0; /* bytes after start known to hold no line end */
    for (;;) {
        const char *from = r->buf + r->start + scanned;
        const char *nl;
        if (!r->bom_settled && !settle_bom(r)) {
            fill(r);
            continue;
        }
        if (r->after_cr && r->start < r->end) { /* nothing scanned yet: scanned is 0 */
            r->after_cr = 0;
            if (r->buf[r->start] == '\n') r->start++;
            continue;
        }
        nl = line_end(from, r->buf + r->end);
        if (nl != NULL) {
            size_t e = (size_t)(nl - r->buf);
            r->after_cr = *nl == '\r';
            return emit(r, r->start, e, e + 1, line, len);
        }
        scanned = r->end - r->start;
        if (scanned > STREAM_MAX_LINE) return skip_long(r, line, len);
        if (r->eof) {
            if (scanned == 0) return STREAM_END;
            return emit(r, r->start, r->end, r->end, line, len);
        }
        if (r->read_errno) {
            /* A line cut by a failed read is not a sample: drop it. Reported once (eof
             * ends the next call), with read_errno kept for the caller's message. */
            r->start = r->end;
            r->eof = 1;
            return STREAM_READ_ERROR;
        }
        fill(r);
    }
}

int stream_blank(const char *line, size_t len) {
    size_t i = 0;
    while (i < len && is_sep(line[i])) i++;
    return i == len || line[i] == '#';
}

/* strtod skips leading white space of every kind (\v, \f, \r...): only a field that
 * starts like a number is handed to it, so such bytes inside a line stay errors. */
static int starts_number(char c) {
    return (c >= '0' && c <= '9') || c == '+' || c == '-' || c == '.' || c == 'i' ||
           c == 'I' || c == 'n' || c == 'N';
}

stream_parse_status stream_parse(const char *line, size_t len, double out[STREAM_MAX_FIELDS],
                                 size_t *count, size_t *where, const char **tok,
                                 size_t *tok_len) {
    const char *p = line, *end = line + len;
    const char *nul = memchr(line, '\0', len);
    size_t n = 0;
    if (nul != NULL) {
        *where = (size_t)(nul - line) + 1;
        return STREAM_ERR_NUL;
    }
    for (;;) {
        const char *q;
        char *stop;
        double v;
        while (p < end && is_sep(*p)) p++;
        if (p == end || *p == '#') break;
        for (q = p; q < end && !is_sep(*q) && *q != '#'; q++) {
        }
        if (n == STREAM_MAX_FIELDS) {
            *count = n + 1;
            return STREAM_ERR_FIELDS;
        }
        *where = n + 1;
        *tok = p;
        *tok_len = (size_t)(q - p);
        if (!starts_number(*p)) return STREAM_ERR_TOKEN;
        errno = 0;
        v = strtod(p, &stop);
        if (stop != q) return STREAM_ERR_TOKEN;
        if (errno == ERANGE && isinf(v)) return STREAM_ERR_OVERFLOW;
        out[n++] = v;
        p = q;
    }
    *count = n;
    return n == 0 ? STREAM_EMPTY : STREAM_NUMBERS;
}

/* The length of the UTF-8 sequence at s[0, n) when it is well formed (shortest form,
 * no surrogates) and its character is safe to show on a terminal, else 0: the C1
 * controls (U+0080-U+009F: 0x9b is a CSI on some terminals), the line and paragraph
 * separators and the bidirectional overrides and isolates, which make a name read
 * other than it is ("Trojan Source"). */
static size_t shown_utf8(const unsigned char *s, size_t n) {
    size_t len, i;
    unsigned long cp;
    if (s[0] >= 0xc2 && s[0] <= 0xdf) len = 2, cp = s[0] & 0x1fu;
    else if (s[0] >= 0xe0 && s[0] <= 0xef) len = 3, cp = s[0] & 0x0fu;
    else if (s[0] >= 0xf0 && s[0] <= 0xf4) len = 4, cp = s[0] & 0x07u;
    else return 0;
    if (len > n) return 0;
    for (i = 1; i < len; i++) {
        if ((s[i] & 0xc0) != 0x80) return 0;
        cp = cp << 6 | (s[i] & 0x3fu);
    }
    if ((len == 3 && cp < 0x800) || (len == 4 && (cp < 0x10000 || cp > 0x10ffff)) ||
        (cp >= 0xd800 && cp <= 0xdfff) || cp < 0xa0 || cp == 0x2028 || cp == 0x2029 ||
        (cp >= 0x202a && cp <= 0x202e) || (cp >= 0x2066 && cp <= 0x2069))
        return 0;
    return len;
}

static char *quote(char *buf, const char *s, size_t n, size_t max, int keep_utf8) {
    static const char hex[] = "0123456789abcdef";
    size_t i, o = 0, len;
    for (i = 0; i < n && i < max; i++) {
        unsigned char c = (unsigned char)s[i];
        if (c >= 0x20 && c < 0x7f && c != '\\') {
            buf[o++] = (char)c;
        } else if (keep_utf8 && (len = shown_utf8((const unsigned char *)s + i, n - i)) > 0) {
            memcpy(buf + o, s + i, len);
            o += len;
            i += len - 1;
        } else {
            buf[o++] = '\\';
            buf[o++] = 'x';
            buf[o++] = hex[c >> 4];
            buf[o++] = hex[c & 15];
        }
    }
    if (i < n) {
        memcpy(buf + o, "...", 3);
        o += 3;
    }
    buf[o] = '\0';
    return buf;
}

char *stream_quote(char *buf, const char *s, size_t n, size_t max) {
    return quote(buf, s, n, max, 0);
}

char *stream_quote_name(char *buf, const char *s, size_t n) {
    return quote(buf, s, n, n, 1);
}

const char *stream_parse_message(char buf[STREAM_MESSAGE_MAX], stream_parse_status st,
                                 size_t where, const char *tok, size_t tok_len) {
    char q[4 * 24 + 8];
    switch (st) {
    case STREAM_ERR_NUL:
        snprintf(buf, STREAM_MESSAGE_MAX, "NUL byte at byte %zu (binary data?)", where);
        break;
    case STREAM_ERR_TOKEN:
        snprintf(buf, STREAM_MESSAGE_MAX, "field %zu is not a number: \"%s\"", where,
                 stream_quote(q, tok, tok_len, 24));
        break;
    case STREAM_ERR_OVERFLOW:
        snprintf(buf, STREAM_MESSAGE_MAX, "field %zu is out of the range of a double: \"%s\"",
                 where, stream_quote(q, tok, tok_len, 24));
        break;
    case STREAM_NUMBERS:
    case STREAM_EMPTY:
    case STREAM_ERR_FIELDS: buf[0] = '\0'; break; /* no error, or the caller's to say */
    }
    return buf;
}

int stream_comment_value(const char *line, size_t len, const char *key, const char **value) {
    const char *p = line, *end = line + len;
    while (p < end && is_sep(*p)) p++;
    if (p == end || *p != '#') return 0;
    p++;
    while (p < end && is_sep(*p)) p++;
    for (; *key != '\0'; key++) {
        if (*key == ' ') { /* a run of one or more separators */
            if (p == end || !is_sep(*p)) return 0;
            while (p < end && is_sep(*p)) p++;
            continue;
        }
        /* "# Mount:" is a mount header too: ASCII case ignored */
        if (p == end || tolower((unsigned char)*p) != tolower((unsigned char)*key)) return 0;
        p++;
    }
    while (p < end && is_sep(*p)) p++;
    *value = p;
    return 1;
}
