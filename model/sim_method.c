/* sim_method.c - see sim_method.h. */
#include "sim_method.h"

#include <errno.h>
#include <string.h>

static const char *const method_names[SIM_METHOD_COUNT] = {
    [SIM_ADAMS] = "adams", [SIM_BDF] = "bdf", [SIM_ERK] = "erk",
    [SIM_VERNER87] = "verner87", [SIM_AUTO] = "auto",
};

const char *sim_method_name(sim_method m)
{
    return (unsigned)m < SIM_METHOD_COUNT ? method_names[m] : NULL;
}

int sim_method_parse(const char *name, sim_method *m)
{
    for (int i = 0; i < SIM_METHOD_COUNT; i++) {
        if (strcmp(name, method_names[i]) == 0) {
            *m = (sim_method)i;
            return 0;
        }
    }
    return -EINVAL;
}
