/*
 * libFuzzer target: the whole request handler (decode, simulate, encode as
 * JSON and CSV; api/handler.c), body in, response out, no sockets.  The
 * limits are the server's, tightened so that one input costs milliseconds
 * (samples <= 2000, t_end <= 20 s, 20000 steps, 50 ms wall clock).
 */
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

#include "handler.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    api_limits lim;
    api_limits_default(&lim);
    lim.max_samples = 2000;
    lim.max_t_end = 20;
    lim.max_steps = 20000;
    lim.deadline_s = 0.05;
    for (int kind = 0; kind < 2; kind++)
        for (int csv = 0; csv < 2; csv++) {
            api_response r;
            if (api_handle((api_kind)kind, (const char *)data, size, &lim, csv ? API_CSV : API_JSON, &r) == 0) {
                if (!r.body || r.status < 200 || r.status > 599)
                    abort(); /* every answer has a body and a real status */
                api_response_free(&r);
            }
        }
    return 0;
}
