/* outbuf.c - see outbuf.h. */
#include "outbuf.h"

#include "dtoa.h"
#include "../model/bulk.h"
#include "../model/invariant.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void outbuf_init(outbuf *b, size_t max)
{
    memset(b, 0, sizeof *b);
    b->max = max;
}

void outbuf_free(outbuf *b)
{
    if (!b)
        return;
    bulk_free(b->data);
    b->data = NULL;
    b->len = b->cap = 0;
}

int outbuf_reserve(outbuf *b, size_t n)
{
    if (b->failed)
        return -ENOMEM;
    if (n < b->cap - b->len)
        return 0;
    size_t need = b->len + n + 1; /* room for a final NUL */
    if (need < b->len || (b->max && need > b->max + 1)) {
        b->failed = 1;
        return -ENOMEM;
    }
    size_t cap = b->cap ? b->cap : 256;
    while (cap < need)
        cap = cap > ((size_t)-1) / 2 ? need : cap * 2;
    if (b->max && cap > b->max + 1)
        cap = b->max + 1;
    char *p = bulk_realloc(b->data, cap, b->len);
    if (!p) {
        b->failed = 1;
        return -ENOMEM;
    }
    b->data = p;
    b->cap = cap;
    return 0;
}

void outbuf_append(outbuf *b, const char *s, size_t n)
{
    if (n == 0) /* s may then be an empty buffer's NULL data: memcpy must not see it */
        return;
    if (outbuf_reserve(b, n) != 0)
        return;
    memcpy(b->data + b->len, s, n);
    b->len += n;
}

void outbuf_puts(outbuf *b, const char *s)
{
    outbuf_append(b, s, strlen(s));
}

void outbuf_putc(outbuf *b, char c)
{
    if (outbuf_reserve(b, 1) != 0)
        return;
    b->data[b->len++] = c;
}

void outbuf_printf(outbuf *b, const char *fmt, ...)
{
    char small[256];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(small, sizeof small, fmt, ap);
    va_end(ap);
    if (n < 0) {
        b->failed = 1;
        return;
    }
    if ((size_t)n < sizeof small) {
        outbuf_append(b, small, (size_t)n);
        return;
    }
    if (outbuf_reserve(b, (size_t)n) != 0)
        return;
    va_start(ap, fmt);
    vsnprintf(b->data + b->len, (size_t)n + 1, fmt, ap);
    va_end(ap);
    b->len += (size_t)n;
}

void outbuf_json_string(outbuf *b, const char *s)
{
    static const char hex[] = "0123456789abcdef";
    outbuf_putc(b, '"');
    for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
        switch (*p) {
        case '"': outbuf_append(b, "\\\"", 2); break;
        case '\\': outbuf_append(b, "\\\\", 2); break;
        case '\n': outbuf_append(b, "\\n", 2); break;
        case '\r': outbuf_append(b, "\\r", 2); break;
        case '\t': outbuf_append(b, "\\t", 2); break;
        default:
            if (*p < 0x20) {
                char e[6] = {'\\', 'u', '0', '0', hex[*p >> 4], hex[*p & 15]};
                outbuf_append(b, e, 6);
            } else {
                outbuf_putc(b, (char)*p);
            }
        }
    }
    outbuf_putc(b, '"');
}

void outbuf_double(outbuf *b, double v, int csv)
{
    outbuf_doubles_strided(b, &v, 1, 1, 0, csv);
}

void outbuf_doubles(outbuf *b, const double *v, size_t n, char sep, int csv)
{
    outbuf_doubles_strided(b, v, 1, n, sep, csv);
}

void outbuf_doubles_strided(outbuf *b, const double *v, size_t stride, size_t n, char sep, int csv)
{
    outbuf_doubles_digits(b, v, stride, n, sep, csv, 0);
}

void outbuf_doubles_digits(outbuf *b, const double *v, size_t stride, size_t n, char sep, int csv,
                           int digits)
{
    /* one reservation for the worst case, then straight into the buffer;
     * + DTOA_BUFSIZE: the scratch dtoa_digits may use after the last number */
    const int maxlen = dtoa_maxlen(digits);
    if (n == 0 || outbuf_reserve(b, n * (size_t)(maxlen + 1) + DTOA_BUFSIZE) != 0)
        return;
    char *p = b->data + b->len;
    for (size_t i = 0; i < n; i++, v += stride) {
        if (i)
            *p++ = sep;
        if (isfinite(*v)) {
            const int len = dtoa_digits(p, *v, digits);
            /* the reservation holds only if every number keeps to the bound */
            MS_INVARIANT(len <= maxlen);
            if (len > maxlen) {
                b->failed = 1;
                return;
            }
            p += len;
        } else if (!csv) {
            memcpy(p, "null", 4), p += 4;
        }
    }
    b->len = (size_t)(p - b->data);
}

int outbuf_failed(const outbuf *b)
{
    return b->failed;
}

char *outbuf_steal(outbuf *b, size_t *len)
{
    if (b->failed || outbuf_reserve(b, 0) != 0) {
        outbuf_free(b);
        return NULL;
    }
    b->data[b->len] = '\0';
    char *p = b->data;
    if (len)
        *len = b->len;
    b->data = NULL;
    b->len = b->cap = 0;
    return p;
}
