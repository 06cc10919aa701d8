/*
 * budget.h - a memory budget in bytes, shared by everything a request holds.
 *
 * What it is for: admission by cost.  A request reserves what it will hold
 * (its upload buffer, its results while solving, its encoded response until
 * the last byte is sent) before holding it, and releases the same number of
 * bytes when that memory is gone.  The budget never allocates anything: it
 * is a counter with a limit, so a reservation is a promise, not a buffer.
 *
 * Threads: every function may be called from any thread (MHD's threads,
 * the workers, the sweep dispatcher) at any time between budget_create and
 * budget_destroy.
 *
 * Lock rule: one mutex guards `used`, `peak` and the counters; it is held
 * only to update them, never while calling out of this module, and no
 * other lock is taken while it is held (it is a leaf in the lock order).
 *
 * Ownership: the caller owns its reservations and must release exactly
 * what it reserved (budget_release of more than is in use is an invariant
 * failure).  budget_destroy with bytes still reserved is a leak report, not
 * a crash: it returns the bytes still in use.
 *
 * Default size: budget_default_bytes() is half of the memory this process
 * may use (cgroup v2 memory.max when set, else physical memory from
 * sysconf), capped at 4 GiB, at least 64 MiB.
 */
#ifndef MECANUM_BUDGET_H
#define MECANUM_BUDGET_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct budget budget;

typedef struct budget_stats {
    size_t limit;   /* bytes */
    size_t used;    /* bytes reserved now */
    size_t peak;    /* most bytes ever reserved at once */
    unsigned long long reservations, refusals;
} budget_stats;

/* Creates a budget of `limit` bytes (> 0). Returns NULL when out of memory,
 * when its mutex or condition variable cannot be initialised, or when
 * limit is 0. */
budget *budget_create(size_t limit);

/* Reserves `bytes` if they fit now (used + bytes <= limit): returns 0, or
 * -EAGAIN (counted as a refusal) without waiting.  0 bytes always fit. */
int budget_try_reserve(budget *b, size_t bytes);

/* Reserves `bytes`, waiting until they fit or timeout_ms passes (< 0: no
 * limit). Returns 0, -ETIMEDOUT, or -E2BIG at once when bytes > limit. */
int budget_reserve(budget *b, size_t bytes, long timeout_ms);

/* Counts `bytes` that are held already (a finished request's reply that
 * its work did not reserve), even past the limit: the count stays true,
 * and reservations wait until it is back under the limit. */
void budget_charge(budget *b, size_t bytes);

/* Gives back `bytes` earlier reserved and wakes waiting reservers. */
void budget_release(budget *b, size_t bytes);

/* True when `bytes` could ever fit (bytes <= limit). */
int budget_could_fit(const budget *b, size_t bytes);

size_t budget_used(budget *b);
size_t budget_limit(const budget *b);
void budget_get_stats(budget *b, budget_stats *st);

/* Frees the budget; returns the bytes still reserved (0 when balanced). */
size_t budget_destroy(budget *b);

/* Half of the cgroup limit or physical memory, clamped to [64 MiB, 4 GiB]. */
size_t budget_default_bytes(void);

/* The rule above, from given figures (for tests): `cgroup_max` is 0 when
 * no cgroup limit applies, `physical` is 0 when unknown. */
size_t budget_default_from(size_t cgroup_max, size_t physical);

#ifdef __cplusplus
}
#endif
#endif
