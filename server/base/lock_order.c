/* lock_order.c - see lock_order.h. */
#include "lock_order.h"

#include <stdio.h>
#include <stdlib.h>

int ms_mutex_init(ms_mutex *mu, lock_rank rank, const char *name)
{
    mu->rank = rank;
    mu->name = name;
    return pthread_mutex_init(&mu->m, NULL);
}

void ms_mutex_destroy(ms_mutex *mu)
{
    pthread_mutex_destroy(&mu->m);
}

#if MECANUM_CHECKED

/* The locks this thread holds, in the order taken.  Deeper nesting than
 * this is itself a broken rule (there are two nesting ranks). */
#define HELD_MAX 4
static _Thread_local const ms_mutex *held[HELD_MAX];
static _Thread_local int nheld;

static void order_broken(const char *what, const ms_mutex *mu, const ms_mutex *other)
{
    if (other)
        fprintf(stderr, "lock order: %s \"%s\" (rank %d) while holding \"%s\" (rank %d); see server/README.md\n",
                what, mu->name, (int)mu->rank, other->name, (int)other->rank);
    else
        fprintf(stderr, "lock order: %s \"%s\" (rank %d)\n", what, mu->name, (int)mu->rank);
    abort();
}

/* Before blocking: an inversion is reported even when it did not deadlock. */
static void check_acquire(const ms_mutex *mu)
{
    for (int i = 0; i < nheld; i++)
        if (held[i]->rank >= mu->rank)
            order_broken(held[i] == mu ? "taking again" : "taking", mu, held[i]);
    if (nheld == HELD_MAX)
        order_broken("too deep a nesting taking", mu, held[nheld - 1]);
}

static void forget(const ms_mutex *mu)
{
    for (int i = nheld - 1; i >= 0; i--)
        if (held[i] == mu) {
            for (int j = i; j + 1 < nheld; j++)
                held[j] = held[j + 1];
            nheld--;
            return;
        }
    order_broken("releasing a lock this thread does not hold:", mu, NULL);
}

void ms_mutex_lock(ms_mutex *mu)
{
    check_acquire(mu);
    if (pthread_mutex_lock(&mu->m) != 0)
        order_broken("pthread_mutex_lock failed on", mu, NULL);
    held[nheld++] = mu;
}

void ms_mutex_unlock(ms_mutex *mu)
{
    forget(mu);
    if (pthread_mutex_unlock(&mu->m) != 0)
        order_broken("pthread_mutex_unlock failed on", mu, NULL);
}

int ms_mutex_held(const ms_mutex *mu)
{
    for (int i = 0; i < nheld; i++)
        if (held[i] == mu)
            return 1;
    return 0;
}

/* The wait releases and retakes mu: the record stays, since the thread
 * takes nothing else meanwhile and holds mu again on return. */
int ms_cond_wait(pthread_cond_t *c, ms_mutex *mu)
{
    if (!ms_mutex_held(mu))
        order_broken("waiting on a condition without holding", mu, NULL);
    return pthread_cond_wait(c, &mu->m);
}

int ms_cond_timedwait(pthread_cond_t *c, ms_mutex *mu, const struct timespec *until)
{
    if (!ms_mutex_held(mu))
        order_broken("waiting on a condition without holding", mu, NULL);
    return pthread_cond_timedwait(c, &mu->m, until);
}

#endif
