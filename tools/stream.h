/*
 * stream.h -- the line reader and number parser of pose streams (DESIGN.md section 5).
 *
 * One job: turn bytes into lines and lines into numbers. It knows the stream syntax
 * (separators, '#' comments, blank lines, LF, CRLF or CR line ends) and nothing about poses,
 * layouts or the calibrator. axxb, the parse-only floor (bench/parse_floor.c) and the
 * fuzz target all read through it, so the floor measures exactly what axxb pays.
 *
 * Memory is constant: a reader owns one fixed buffer and holds at most one line of
 * STREAM_MAX_LINE bytes. A longer line is not truncated: it is consumed whole and
 * reported as STREAM_LONG_LINE with its first STREAM_MAX_LINE bytes and what the rest
 * held (stream_reader.cut), so the caller can report and skip it, or parse those bytes
 * when the rest is only blanks or comment.
 */
#ifndef AXXB_TOOLS_STREAM_H
#define AXXB_TOOLS_STREAM_H

#include <stddef.h>
#include <stdint.h>

/* The longest line accepted, in bytes without the line end. A sample of the widest
 * layout (25 numbers at %.17g) is under 700 bytes; this leaves room for comments and
 * padding while keeping the reader's buffer small. */
#ifndef STREAM_MAX_LINE
#define STREAM_MAX_LINE 65536
#endif

/* The most numbers a line is parsed into (the matrix layout needs 25). */
#define STREAM_MAX_FIELDS 25

/* Bytes asked of the read function at a time. Both sizes can be set smaller at
 * compile time (the fuzz target does) to reach the long-line paths with short inputs. */
#ifndef STREAM_CHUNK
#define STREAM_CHUNK 65536
#endif

/* Reads up to n bytes into buf. Returns the count (> 0), 0 at end of input, or -1 on
 * an error with errno set. It may return fewer bytes than asked (a pipe, a terminal):
 * the reader never waits for more than one read, so live streams flow line by line. */
typedef long (*stream_read_fn)(void *ctx, char *buf, size_t n);

typedef struct {
    stream_read_fn read;
    void *ctx;
    uint64_t line_no;  /* 1-based number of the line last returned */
    size_t start, end; /* unread bytes are buf[start, end) */
    int eof;           /* the read function returned 0 */
    int read_errno;    /* errno of a failed read, 0 if none */
    int after_cr;      /* the last line ended at a '\r': a '\n' next is its CRLF's */
    int no_line_end;   /* the line last returned ended with the input, not at a line end:
                          the format allows it, but it is also how a cut stream ends */
    int cut;           /* on STREAM_LONG_LINE: what the bytes not returned hold, a
                          stream_cut */
    int bom_settled;   /* the input's first bytes are known to be, or not to be, a
                          UTF-8 byte-order mark (dropped) */
    /* one full line, its terminator, a chunk, and a NUL after the last line */
    char buf[STREAM_MAX_LINE + 1 + STREAM_CHUNK + 1];
} stream_reader;

typedef enum {
    STREAM_LINE,      /* a line: NUL-terminated, without its line end */
    STREAM_LONG_LINE, /* a line over STREAM_MAX_LINE, consumed whole; its first
                         STREAM_MAX_LINE bytes are returned (NUL-terminated) */
    STREAM_END,       /* end of input */
    STREAM_READ_ERROR /* the read function failed; read_errno says why */
} stream_event;

/* What a long line's bytes past the STREAM_MAX_LINE returned hold, by the syntax
 * stream_parse reads. */
typedef enum {
    STREAM_CUT_BLANK,   /* separators, or the rest of a comment begun in the bytes
                           returned: those are the whole line's content */
    STREAM_CUT_COMMENT, /* separators, then a comment begun past the bytes returned:
                           every field is returned, the comment's text is not */
    STREAM_CUT_FIELDS   /* a field or the rest of one (or bytes a failed read never
                           gave): the line cannot be read */
} stream_cut;

/* r <- a reader over read(ctx, ...). The struct is large (~128 KiB): allocate it
 * statically or on the heap rather than on a small stack. */
void stream_init(stream_reader *r, stream_read_fn read, void *ctx);

/* The read function of a POSIX file descriptor; ctx points to the int fd. An
 * interrupted read is retried, and an fd in non-blocking mode with no data yet is
 * waited on (poll): neither is an error. */
long stream_read_fd(void *ctx, char *buf, size_t n);

/* The next line. *line and *len stay valid until the next call. The line may contain
 * NUL bytes (binary garbage); len counts them, and stream_parse rejects them. */
stream_event stream_next(stream_reader *r, const char **line, size_t *len);

/* What a line holds. */
typedef enum {
    STREAM_NUMBERS = 0,  /* *count numbers, at most STREAM_MAX_FIELDS */
    STREAM_EMPTY,        /* blank, or only a comment: nothing to do */
    STREAM_ERR_NUL,      /* a NUL byte (binary data) at byte *where */
    STREAM_ERR_TOKEN,    /* field *where (1-based) is not a number */
    STREAM_ERR_OVERFLOW, /* field *where is beyond the range of a double */
    STREAM_ERR_FIELDS    /* more than STREAM_MAX_FIELDS fields (*count = max + 1) */
} stream_parse_status;

/*
 * Parses line[0, len) (NUL-terminated at len, as stream_next returns it) into
 * numbers. Fields are separated by spaces, tabs or commas; '#' starts a comment
 * that runs to the end of the line. A field is a number when strtod (C locale)
 * consumes all of it: decimal and hexadecimal floats, "nan" and "inf" included
 * (finiteness is the caller's business: the library reports it). Underflow to zero
 * or a subnormal is accepted; overflow is STREAM_ERR_OVERFLOW.
 * On STREAM_ERR_TOKEN and STREAM_ERR_OVERFLOW, *where is the 1-based field number
 * and *tok, *tok_len delimit the offending field, for the message.
 */
stream_parse_status stream_parse(const char *line, size_t len, double out[STREAM_MAX_FIELDS],
                                 size_t *count, size_t *where, const char **tok,
                                 size_t *tok_len);

/* Is line[0, len) blank by the syntax stream_parse reads: separators only, up to its end
 * or a '#'? No number is looked at, so a line with a field that is not one is not. */
int stream_blank(const char *line, size_t len);

/* The room stream_parse_message needs. */
#define STREAM_MESSAGE_MAX 192

/* Writes into buf, and returns, what is wrong with a line stream_parse refused with st,
 * STREAM_ERR_NUL, _TOKEN or _OVERFLOW, from its *where, *tok, *tok_len: "field 3 is not
 * a number: \"x\"". One wording for every tool (python/axxb/_stream.py says it too);
 * STREAM_ERR_FIELDS is the caller's to say, for only it knows how many it wants. */
const char *stream_parse_message(char buf[STREAM_MESSAGE_MAX], stream_parse_status st,
                                 size_t where, const char *tok, size_t tok_len);

/* Writes into buf (size >= 4 * max + 8) a printable rendering of s[0, n): at most
 * max bytes of it, non-printable bytes as \xHH, and "..." when cut. For messages
 * that quote input which may be binary. Returns buf. */
char *stream_quote(char *buf, const char *s, size_t n, size_t max);

/* stream_quote for a name (a file's), whole: well-formed UTF-8 is kept as it is, but
 * for characters that would make the name read as another (C1 controls, line
 * separators, bidirectional overrides), so that "données.txt" is not "donn\xc3\xa9es.txt".
 * buf's size >= 4 * n + 8. */
char *stream_quote_name(char *buf, const char *s, size_t n);

/* Is c a field separator: a space, a tab or a comma? */
int stream_is_sep(char c);

/* Is line[0, len) a comment whose text, after '#' and separators, starts with key (ASCII
 * case ignored: "# Mount:" too)? A space in key stands for a run of separators. Then
 * *value points just after key, past separators. For headers such as "# mount:":
 * separators are those of the fields, so "#,mount:,eye-to-hand" of a comma-separated
 * file is a header as "# mount: eye-to-hand" is, and the numbers of a header are read by
 * stream_parse with commas too. */
int stream_comment_value(const char *line, size_t len, const char *key, const char **value);

#endif
