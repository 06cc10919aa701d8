/* budget.c - see budget.h for the threads, the lock rule and ownership. */
#include "budget.h"

#include <errno.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "base/clock.h"
#include "base/lock_order.h"
#include "model/invariant.h"

struct budget {
    ms_mutex lock;
    pthread_cond_t freed; /* broadcast on every release */
    size_t limit, used, peak;
    unsigned long long reservations, refusals;
};

budget *budget_create(size_t limit)
{
    if (limit == 0)
        return NULL;
    budget *b = calloc(1, sizeof *b);
    if (!b)
        return NULL;
    if (ms_mutex_init(&b->lock, LOCK_LEAF, "budget") != 0) {
        free(b);
        return NULL;
    }
    if (clock_cond_init(&b->freed) != 0) { /* timed reserves are monotonic */
        ms_mutex_destroy(&b->lock);
        free(b);
        return NULL;
    }
    b->limit = limit;
    return b;
}

/* Takes `bytes` if they fit; lock held. */
static int take_locked(budget *b, size_t bytes)
{
    if (b->used > b->limit || bytes > b->limit - b->used) /* over it after a budget_charge */
        return 0;
    b->used += bytes;
    if (b->used > b->peak)
        b->peak = b->used;
    b->reservations++;
    return 1;
}

int budget_try_reserve(budget *b, size_t bytes)
{
    ms_mutex_lock(&b->lock);
    int ok = take_locked(b, bytes);
    if (!ok)
        b->refusals++;
    ms_mutex_unlock(&b->lock);
    return ok ? 0 : -EAGAIN;
}

int budget_reserve(budget *b, size_t bytes, long timeout_ms)
{
    if (bytes > b->limit)
        return -E2BIG;
    struct timespec until;
    clock_deadline_after_ms(&until, timeout_ms < 0 ? 0 : timeout_ms);
    int rc = 0;
    ms_mutex_lock(&b->lock);
    while (!take_locked(b, bytes)) {
        int w = timeout_ms < 0 ? ms_cond_wait(&b->freed, &b->lock)
                               : ms_cond_timedwait(&b->freed, &b->lock, &until);
        if (w == ETIMEDOUT && !take_locked(b, bytes)) {
            b->refusals++;
            rc = -ETIMEDOUT;
            break;
        }
        if (w == ETIMEDOUT)
            break; /* took it on the last try */
    }
    ms_mutex_unlock(&b->lock);
    return rc;
}

void budget_charge(budget *b, size_t bytes)
{
    if (bytes == 0)
        return;
    ms_mutex_lock(&b->lock);
    b->used += bytes;
    if (b->used > b->peak)
        b->peak = b->used;
    b->reservations++;
    ms_mutex_unlock(&b->lock);
}

void budget_release(budget *b, size_t bytes)
{
    if (bytes == 0)
        return;
    ms_mutex_lock(&b->lock);
    MS_INVARIANT(bytes <= b->used);
    b->used -= bytes <= b->used ? bytes : b->used; /* release build: clamp */
    pthread_cond_broadcast(&b->freed);
    ms_mutex_unlock(&b->lock);
}

int budget_could_fit(const budget *b, size_t bytes)
{
    return bytes <= b->limit; /* the limit never changes */
}

size_t budget_used(budget *b)
{
    ms_mutex_lock(&b->lock);
    size_t u = b->used;
    ms_mutex_unlock(&b->lock);
    return u;
}

size_t budget_limit(const budget *b)
{
    return b->limit;
}

void budget_get_stats(budget *b, budget_stats *st)
{
    ms_mutex_lock(&b->lock);
    st->limit = b->limit;
    st->used = b->used;
    st->peak = b->peak;
    st->reservations = b->reservations;
    st->refusals = b->refusals;
    ms_mutex_unlock(&b->lock);
}

size_t budget_destroy(budget *b)
{
    if (!b)
        return 0;
    size_t left = b->used;
    pthread_cond_destroy(&b->freed);
    ms_mutex_destroy(&b->lock);
    free(b);
    return left;
}

#define BUDGET_MIN ((size_t)64 << 20)
#define BUDGET_MAX ((size_t)4 << 30)

size_t budget_default_from(size_t cgroup_max, size_t physical)
{
    size_t avail = physical;
    if (cgroup_max != 0 && (avail == 0 || cgroup_max < avail))
        avail = cgroup_max;
    size_t half = avail / 2;
    if (half < BUDGET_MIN)
        return BUDGET_MIN;
    return half > BUDGET_MAX ? BUDGET_MAX : half;
}

/* cgroup v2's memory.max in bytes; 0 when absent or "max". */
static size_t cgroup_memory_max(void)
{
    FILE *f = fopen("/sys/fs/cgroup/memory.max", "r");
    if (!f)
        return 0;
    char line[64] = {0};
    size_t v = 0;
    if (fgets(line, sizeof line, f) && strncmp(line, "max", 3) != 0) {
        char *end;
        unsigned long long x = strtoull(line, &end, 10);
        if (end != line)
            v = (size_t)x;
    }
    fclose(f);
    return v;
}

static size_t physical_memory(void)
{
    long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
    if (pages <= 0 || page <= 0)
        return 0;
    return (size_t)pages * (size_t)page;
}

size_t budget_default_bytes(void)
{
    return budget_default_from(cgroup_memory_max(), physical_memory());
}
