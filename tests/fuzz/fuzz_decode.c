/*
 * libFuzzer target: the request decoder (api/request.c) on arbitrary bytes,
 * as simulate and as compare, and the sweep decoder (api/sweep.c, whose
 * JSON Pointers walk and grow the base tree).  Build: scripts/test-hardening.sh (clang,
 * -fsanitize=fuzzer,address,undefined).
 */
#include <stddef.h>
#include <stdint.h>

#include "request.h"
#include "sweep.h"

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
    sweep sw;
    api_error err;
    if (sweep_decode((const char *)data, size, &lim, 64, &sw, &err) == 0)
        sweep_free(&sw);
    return 0;
}
