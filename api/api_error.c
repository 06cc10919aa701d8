/* api_error.c - see api_error.h. */
#include "api_error.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

void api_error_set(api_error *e, int status, const char *code, const char *field,
                   const char *fmt, ...)
{
    e->status = status;
    snprintf(e->code, sizeof e->code, "%s", code);
    snprintf(e->field, sizeof e->field, "%s", field ? field : "");
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(e->message, sizeof e->message, fmt, ap);
    va_end(ap);
}

void api_error_from_sim(api_error *e, int rc, const char *message)
{
    switch (rc) {
    case -EINVAL: api_error_set(e, 422, "invalid_value", NULL, "%s", message); break;
    case -E2BIG: api_error_set(e, 422, "step_limit", "solver.max_steps", "%s", message); break;
    case -ETIMEDOUT: api_error_set(e, 504, "deadline_exceeded", NULL, "%s", message); break;
    case -ECANCELED: api_error_set(e, 409, "cancelled", NULL, "%s", message); break;
    case -EDOM: api_error_set(e, 422, "solver_failed", NULL, "%s", message); break;
    case -ENOMEM: api_error_set(e, 500, "internal", NULL, "out of memory"); break;
    default: api_error_set(e, 500, "internal", NULL, "unexpected failure (%d)", rc); break;
    }
}

void api_error_write_json_object(outbuf *b, const api_error *e)
{
    outbuf_puts(b, "{\"code\":");
    outbuf_json_string(b, e->code);
    outbuf_puts(b, ",\"message\":");
    outbuf_json_string(b, e->message);
    if (e->field[0]) {
        outbuf_puts(b, ",\"field\":");
        outbuf_json_string(b, e->field);
    }
    outbuf_putc(b, '}');
}

void api_error_write_json(outbuf *b, const api_error *e)
{
    outbuf_puts(b, "{\"error\":");
    api_error_write_json_object(b, e);
    outbuf_putc(b, '}');
}
