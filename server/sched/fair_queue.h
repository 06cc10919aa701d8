/*
 * fair_queue.h - deficit round robin over per-client FIFOs, weighted by cost.
 *
 * Each entry has a cost (bytes it will hold, see budget.h) and belongs to a
 * client (a short string key the server layer gives: the peer address, or
 * the address a trusted proxy reports).  fq_pop serves clients in turn
 * (Shreedhar & Varghese's deficit round robin): every turn a client's
 * deficit grows by `quantum` and it is served while its oldest entry costs
 * no more than its deficit.  Over time every client with work waiting gets
 * the same cost per round, so one client sending heavy requests delays a
 * light client by at most one of its entries, however many it queued.
 * An entry is charged at least one quantum: entries cheaper than that are
 * served one per turn (plain round robin), and free ones cannot let one
 * client keep the turn.
 * A client whose queue empties leaves the round and forgets its deficit.
 * When no waiting entry fits any deficit, all deficits jump by the whole
 * number of quanta the cheapest-to-complete client still needs, so a pop is
 * O(clients), never O(cost / quantum).
 *
 * Threads: none.  Not thread-safe: the owner (pool.c) holds its own lock
 * around every call.
 *
 * Ownership: entries are intrusive (embed an fq_entry); the queue links
 * them and never frees them.  It allocates one record per client with work
 * waiting (fq_push may fail with -ENOMEM) and frees it when the client's
 * queue empties, but for one spare kept for the next client to join.  An entry's id is a fixed array inside the entry: nothing
 * is allocated or kept per id.
 */
#ifndef MECANUM_FAIR_QUEUE_H
#define MECANUM_FAIR_QUEUE_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Longest client key kept; longer keys are cut (an IPv6 text is 45). */
#define FQ_KEY_MAX 63

/* Longest request id an entry may carry (see fq_place). */
#define FQ_ID_MAX 64

typedef struct fq_entry {
    struct fq_entry *next; /* private */
    size_t cost;
    char id[FQ_ID_MAX + 1]; /* the request's own id, or "" (fq_place) */
} fq_entry;

typedef struct fair_queue fair_queue;

/* quantum > 0: the cost a client may send per turn. NULL when out of memory. */
fair_queue *fq_create(size_t quantum);
void fq_destroy(fair_queue *q); /* entries still queued are dropped, not freed */

/* Appends e (e->cost set) to the client's FIFO. Returns 0 or -ENOMEM. */
int fq_push(fair_queue *q, const char *client, fq_entry *e);

/* The next entry in fair order, or NULL when empty. If key is not NULL the
 * entry's client is copied there (FQ_KEY_MAX + 1 bytes). */
fq_entry *fq_pop(fair_queue *q, char *key);

/* fq_pop among the clients other than `except`: their next entry in fair
 * order.  `except` is passed over (its turn in the round under way is
 * lost, its deficit kept).  NULL when no other client has an entry. */
fq_entry *fq_pop_except(fair_queue *q, const char *except, char *key);

/* Puts back e, which fq_pop returned: first in its client's FIFO, with its
 * charge given back (a client whose FIFO had emptied joins the round anew,
 * at its end).  The turn the pop passed on stays where it went: the
 * client is served after the one whose turn came next.  Returns 0 or
 * -ENOMEM; right after that pop, 0 (the record of the last client to
 * leave is kept). */
int fq_push_front(fair_queue *q, const char *client, fq_entry *e);

/* Takes out of the client's FIFO its first entry for which match(e, ctx)
 * is nonzero, and returns it (NULL: none).  The entry was never charged:
 * the client's deficit is unchanged, and a client whose FIFO empties
 * leaves the round as after a pop.  O(the client's entries). */
fq_entry *fq_remove(fair_queue *q, const char *client, int (*match)(const fq_entry *e, const void *ctx),
                    const void *ctx);

/* Puts `with` in the place of the client's first entry for which
 * match(e, ctx) is nonzero, and returns that entry (NULL: none, nothing
 * changed).  The client keeps its place in the round and its deficit:
 * `with` is served when the entry it replaces would have been (by its own
 * cost).  O(the client's entries). */
fq_entry *fq_replace(fair_queue *q, const char *client, int (*match)(const fq_entry *e, const void *ctx),
                     const void *ctx, fq_entry *with);

size_t fq_length(const fair_queue *q); /* entries waiting */
size_t fq_cost(const fair_queue *q);   /* their total cost */

/* Entries and cost the client has waiting (0, 0 for an unknown client). */
void fq_client_load(const fair_queue *q, const char *client, size_t *entries, size_t *cost);

/*
 * Entries fair order serves before a new entry from `client` starts, when
 * clients take turns entry by entry: all the client has waiting, and from
 * every other client what it has waiting, up to one more than that.
 * Divided by the drain rate (entries per second), the new entry's expected
 * wait.  Counted in entries, not cost: how long an entry takes depends on
 * its t_end and solver far more than on the bytes it holds.
 */
size_t fq_entries_ahead(const fair_queue *q, const char *client);

/*
 * The place of the waiting entry of `client` whose id is `id` (non-empty):
 * how many entries fq_pop will return before it, or -1 if the client has no
 * such entry waiting (it was popped, or never queued).  The first match in
 * the client's FIFO counts.
 *
 * What is exact: the DRR order of what waits NOW, in closed form (no pops
 * simulated).  Every entry is charged at least a quantum and a client's
 * deficit before its visit is below its head's charge, so a visit pops at
 * most one entry and no quantum is left half used between calls.  With
 * deficit d, a client has popped by the end of round r (r = 1: the round
 * starting at whoever's turn it is) its first j entries, j the largest with
 * charge(1..j) <= d + r * quantum.  The entry goes in the first round R in
 * which its own prefix fits; before it come its client's earlier entries,
 * what the clients before it in the round order have popped by round R and
 * what those after it have popped by round R - 1.  fq_pop's fast-forward
 * only skips rounds in which nothing fits, so it does not change the order.
 * Entries that arrive later can only add to what comes before it (a new
 * client joins at the round's end, and may still be served before an entry
 * several rounds away); none leave but by fq_pop.  So the place is exact if
 * nothing else arrives, a lower bound otherwise.  O(entries
 * waiting), no allocation.
 */
long fq_place(const fair_queue *q, const char *client, const char *id);

#ifdef __cplusplus
}
#endif
#endif
