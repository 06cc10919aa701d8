/* job_id.c - see job_id.h. */
#include "job_id.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <sys/random.h>
#include <sys/types.h>

int job_id_new(char *id)
{
    unsigned char r[SWEEP_JOB_ID_LEN / 2];
    if (getrandom(r, sizeof r, 0) != (ssize_t)sizeof r)
        return -EIO;
    for (size_t i = 0; i < sizeof r; i++)
        snprintf(id + 2 * i, 3, "%02x", r[i]);
    return 0;
}

int job_token_equal(const char *want, const char *got)
{
    if (!got || strlen(want) != SWEEP_JOB_ID_LEN || strlen(got) != SWEEP_JOB_ID_LEN)
        return 0;
    unsigned char diff = 0;
    for (size_t i = 0; i < SWEEP_JOB_ID_LEN; i++)
        diff |= (unsigned char)(want[i] ^ got[i]);
    return diff == 0;
}

int job_id_valid(const char *p, size_t n)
{
    if (n != SWEEP_JOB_ID_LEN)
        return 0;
    for (size_t i = 0; i < n; i++)
        if (!((p[i] >= '0' && p[i] <= '9') || (p[i] >= 'a' && p[i] <= 'f')))
            return 0;
    return 1;
}
