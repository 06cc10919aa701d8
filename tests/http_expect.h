/*
 * http_expect.h - one request whose status and error code are checked, for
 * the C tests that talk HTTP.  Include after check.h: it counts into that
 * file's CHECK counters.
 */
#ifndef MECANUM_HTTP_EXPECT_H
#define MECANUM_HTTP_EXPECT_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "http_client.h"

/* Sends the request; checks the status and, unless code is NULL, the JSON
 * error code, and that a 503 says when to retry (a Retry-After of at least
 * 1 s: README, every 503 carries one).  Prints what came instead.  Returns
 * 1 if all matched. */
static inline int expect_reply(int port, const char *method, const char *path, const char *body,
                               const char *const *headers, long status, const char *code)
{
    http_reply r;
    const int sent = http_request(port, method, path, body, headers, &r) == 0;
    CHECK(sent);
    if (!sent) {
        fprintf(stderr, "%s %s: no reply\n", method, path);
        return 0;
    }
    char got[64];
    http_error_code(&r, got, sizeof got);
    char retry[16] = "";
    const int retry_ok = r.status != 503 || (http_header(&r, "Retry-After", retry, sizeof retry) == 0 && atoi(retry) >= 1);
    const int ok = r.status == status && (!code || strcmp(got, code) == 0) && retry_ok;
    if (!retry_ok)
        fprintf(stderr, "%s %s: a 503 without a Retry-After of 1 s or more\n", method, path);
    if (!ok)
        fprintf(stderr, "%s %s: got %ld %s, want %ld %s: %.200s\n", method, path, r.status, got, status,
                code ? code : "(any code)", r.body);
    CHECK(ok);
    http_reply_free(&r);
    return ok;
}

#endif
