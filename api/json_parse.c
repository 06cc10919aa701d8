/* json_parse.c - see json_parse.h for why parsing goes through one lock. */
#include "json_parse.h"

#include <errno.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

static pthread_mutex_t parse_lock = PTHREAD_MUTEX_INITIALIZER;

static int is_space(char c)
{
    return c == ' ' || c == '\t' || c == '\n' || c == '\r';
}

int api_json_parse(const char *text, size_t len, const char *what, cJSON **out, api_error *err)
{
    *out = NULL;
    /* cJSON wants a NUL-terminated buffer it may read one past the end of. */
    char *copy = malloc(len + 1);
    if (!copy) {
        api_error_set(err, 500, "internal", NULL, "out of memory");
        return -ENOMEM;
    }
    memcpy(copy, text, len);
    copy[len] = '\0';
    const char *end = NULL;
    const int saved_errno = errno;
    errno = 0;
    pthread_mutex_lock(&parse_lock);
    cJSON *root = cJSON_ParseWithLengthOpts(copy, len, &end, 0);
    pthread_mutex_unlock(&parse_lock);
    const int oom = !root && errno == ENOMEM;
    errno = saved_errno;
    int rc = 0;
    if (oom) {
        api_error_set(err, 500, "internal", NULL, "out of memory");
        rc = -ENOMEM;
    } else if (!root) {
        size_t at = end && end >= copy ? (size_t)(end - copy) : 0;
        api_error_set(err, 400, "invalid_json", NULL, "the %s is not valid JSON (error near byte %zu)", what, at);
        rc = -EINVAL;
    } else {
        while (end && *end && is_space(*end))
            end++;
        if (!end || end != copy + len) {
            api_error_set(err, 400, "invalid_json", NULL, "the %s has extra text after the JSON value (at byte %zu)",
                          what, end ? (size_t)(end - copy) : 0);
            cJSON_Delete(root);
            root = NULL;
            rc = -EINVAL;
        }
    }
    free(copy);
    *out = root;
    return rc;
}
