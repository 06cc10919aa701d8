/* thread_name.h - names the calling thread (Linux: prctl PR_SET_NAME, at
 * most 15 characters), so that `top -H`, `ps -L` and /proc/PID/task/N/comm
 * tell the server's threads apart and bench/redis.sh can charge CPU time to
 * each kind.  Set by each thread itself, first thing: a failure (never seen
 * on Linux) only leaves the inherited name. */
#ifndef MECANUM_THREAD_NAME_H
#define MECANUM_THREAD_NAME_H

#include <sys/prctl.h>

static inline void thread_name_set(const char *name)
{
    (void)prctl(PR_SET_NAME, name, 0, 0, 0);
}

#endif
