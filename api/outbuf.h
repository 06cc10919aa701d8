/*
 * outbuf.h - a growable byte buffer for building responses (JSON, CSV).
 *
 * Writes never fail half-way silently: on allocation failure, or when the
 * buffer would exceed its cap, the buffer enters a sticky error state, further
 * writes are ignored, and outbuf_failed() reports it.  Callers check once at
 * the end.
 *
 * Ownership: the buffer owns `data`, bulk memory (model/bulk.h: warm on a
 * server worker); outbuf_free() releases it (accepts NULL); outbuf_steal()
 * hands it to the caller, who releases it with bulk_free(), never free().
 */
#ifndef MECANUM_OUTBUF_H
#define MECANUM_OUTBUF_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct outbuf {
    char *data;
    size_t len, cap;
    size_t max; /* 0: no cap */
    int failed;
} outbuf;

/* An empty buffer that refuses to grow past max bytes (0: unlimited). */
void outbuf_init(outbuf *b, size_t max);
void outbuf_free(outbuf *b);
/* Makes room for n more bytes; returns 0 or -ENOMEM (and sets failed). */
int outbuf_reserve(outbuf *b, size_t n);
void outbuf_append(outbuf *b, const char *s, size_t n);
void outbuf_puts(outbuf *b, const char *s);
void outbuf_putc(outbuf *b, char c);
void outbuf_printf(outbuf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* A JSON string literal, quoted and escaped. */
void outbuf_json_string(outbuf *b, const char *s);
/*
 * A double in the shortest decimal form that reads back to the same value
 * (dtoa.h); non-finite values as `null` (JSON has no NaN/Infinity) or as an
 * empty field when csv is nonzero.
 */
void outbuf_double(outbuf *b, double v, int csv);
/* n doubles as above, separated by sep, written with one reservation. */
void outbuf_doubles(outbuf *b, const double *v, size_t n, char sep, int csv);
/* The same for v[0], v[stride], ..., v[(n - 1) stride] (a CSV row). */
void outbuf_doubles_strided(outbuf *b, const double *v, size_t stride, size_t n, char sep, int csv);
/* The same with at most `digits` significant digits (dtoa_digits; 0: shortest). */
void outbuf_doubles_digits(outbuf *b, const double *v, size_t stride, size_t n, char sep, int csv,
                           int digits);
int outbuf_failed(const outbuf *b);
/* NUL-terminates, returns the data (caller bulk_free()s it), and resets *b. NULL if failed. */
char *outbuf_steal(outbuf *b, size_t *len);

#ifdef __cplusplus
}
#endif
#endif
