/* clock.h - monotonic seconds, for the server's timings and deadlines. */
#ifndef MECANUM_CLOCK_H
#define MECANUM_CLOCK_H

#include <time.h>

static inline double clock_mono_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

#endif
