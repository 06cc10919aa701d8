/* strict_http.c - see strict_http.h. */
#include "strict_http.h"

#include <stdint.h>
#include <string.h>
#include <strings.h>

#include "conn_guard.h"

static int has_encoded_nul(const char *uri)
{
    for (const char *p = strchr(uri, '%'); p; p = strchr(p + 1, '%'))
        if (p[1] == '0' && p[2] == '0')
            return 1;
    return 0;
}

void *strict_http_uri_log(void *cls, const char *uri, struct MHD_Connection *c)
{
    (void)cls;
    conn_track_set_target(conn_track_of(c), strlen(uri), has_encoded_nul(uri));
    return NULL;
}

static int is_tchar(unsigned char ch)
{
    return (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') ||
           (ch && strchr("!#$%&'*+-.^_`|~", ch));
}

static int token_ok(const char *s, size_t n)
{
    if (n == 0)
        return 0;
    for (size_t i = 0; i < n; i++)
        if (!is_tchar((unsigned char)s[i]))
            return 0;
    return 1;
}

/* field-value: VCHAR, obs-text, SP, HTAB (RFC 9110 5.5) */
static int value_ok(const char *s, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        unsigned char ch = (unsigned char)s[i];
        if ((ch < 0x20 && ch != '\t') || ch == 0x7f)
            return 0;
    }
    return 1;
}

typedef struct head_walk {
    uintptr_t expect;    /* where the next name must start */
    uintptr_t head_size; /* bounds a "later on the same line" move */
    const char *prev;    /* the previous header's name */
    size_t prev_len;
    strict_http_problem *p;
} head_walk;

static enum MHD_Result fail(head_walk *w, const char *field, size_t len, const char *message)
{
    w->p->field = field;
    w->p->field_len = len;
    w->p->message = message;
    return MHD_NO;
}

static enum MHD_Result walk_header(void *cls, enum MHD_ValueKind kind, const char *key, size_t key_size,
                                   const char *value, size_t value_size)
{
    (void)kind;
    head_walk *w = cls;
    const uintptr_t k = (uintptr_t)key;
    if (k != w->expect) {
        /* further on (or one early: a bare LF): the line before was wrong;
         * elsewhere: this name was folded into */
        const int after_prev = w->prev && k > w->expect - 2 && k - w->expect < w->head_size;
        return fail(w, after_prev ? w->prev : key, after_prev ? w->prev_len : key_size,
                    "a header line holds more than its name and value: a NUL, a bare LF or a folded line");
    }
    if (!token_ok(key, key_size))
        return fail(w, key, key_size, "a header name has whitespace or a character a name cannot have");
    if (!value_ok(value, value_size))
        return fail(w, key, key_size, "a header value has a control character (a bare CR?)");
    w->expect = (uintptr_t)value + value_size + 2;
    w->prev = key;
    w->prev_len = key_size;
    return MHD_YES;
}

static int target_ok(struct MHD_Connection *c, const char *method, const char *version)
{
    size_t raw_len;
    int encoded_nul;
    if (!conn_track_target(conn_track_of(c), &raw_len, &encoded_nul))
        return 1; /* no track (out of memory at accept): unchecked */
    const uintptr_t start = (uintptr_t)method + strlen(method) + 1, end = (uintptr_t)version - 1;
    return !encoded_nul && end >= start && end - start == raw_len;
}

int strict_http_check(struct MHD_Connection *c, const char *method, const char *url, const char *version,
                      strict_http_problem *p)
{
    (void)url; /* decoded in place: its length says nothing */
    static const char target[] = "request-target";
    if (!target_ok(c, method, version)) {
        p->field = target;
        p->field_len = sizeof target - 1;
        p->message = "the request target holds a NUL (raw or %00)";
        return 0;
    }
    const union MHD_ConnectionInfo *ci = MHD_get_connection_info(c, MHD_CONNECTION_INFO_REQUEST_HEADER_SIZE);
    if (!ci)
        return 1;
    head_walk w = {.expect = (uintptr_t)version + strlen(version) + 2, .head_size = ci->header_size, .p = p};
    p->message = NULL;
    MHD_get_connection_values_n(c, MHD_HEADER_KIND, walk_header, &w);
    if (p->message)
        return 0;
    if ((uintptr_t)method + ci->header_size != w.expect + 2) {
        if (w.prev) {
            fail(&w, w.prev, w.prev_len, "a header line holds more than its name and value: a NUL, a bare LF or a folded line");
        } else {
            p->field = target;
            p->field_len = sizeof target - 1;
            p->message = "the request line holds more than a method, a target and a version";
        }
        return 0;
    }
    return 1;
}
