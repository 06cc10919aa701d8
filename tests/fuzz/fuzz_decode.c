/*
 * libFuzzer target: the request decoder (api/request.c) on arbitrary bytes,
 * as simulate and as compare.  Build: scripts/test-hardening.sh (clang,
 * -fsanitize=fuzzer,address,undefined).
 */
#include <stddef.h>
#include <stdint.h>

#include "request.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    api_limits lim;
    api_limits_default(&lim);
    for (int kind = 0; kind < 2; kind++) {
        api_request req;
        api_error err;
        (void)api_request_decode((const char *)data, size, (api_kind)kind, &lim, &req, &err);
        api_request_free(&req);
    }
    return 0;
}
