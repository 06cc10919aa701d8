/*
 * upload_share.h - how much of the memory budget request bodies may hold,
 * per address and in all, so that uploads from a few addresses cannot
 * starve everyone else of the budget (budget.h).
 *
 * A body buffer's first UPLOAD_SMALL bytes are free of this rule: they are
 * reserved from the budget only, like any request's memory.  Its bytes past
 * UPLOAD_SMALL are "share bytes": all bodies together may hold at most half
 * of the budget in them (the other half is headroom for small requests and
 * the work of all), and the bodies of one client address at most
 * `per_address` (a sixteenth of the budget, at least one largest body).  So
 * N addresses each at their cap hold at most min(N x per_address, budget/2)
 * in share bytes, and a request with a body under UPLOAD_SMALL needs only
 * what that leaves.
 *
 * Threads: any (MHD's thread grows bodies, a worker may free a decoded
 * one).  Lock rule: one mutex guards the table and counters, held only to
 * update them; it calls nothing.  Lock order: a leaf.
 * Ownership: the table of addresses is allocated at create, sized for every
 * connection holding share bytes at once; nothing is allocated later.
 */
#ifndef MECANUM_UPLOAD_SHARE_H
#define MECANUM_UPLOAD_SHARE_H

#include <stddef.h>

#include "client_addr.h"

/* Body bytes that need no share: a request under this size is "small". */
#define UPLOAD_SMALL ((size_t)64 << 10)

typedef struct upload_share upload_share;

typedef struct upload_share_stats {
    size_t limit, per_address; /* share bytes in all, per address */
    size_t used;               /* share bytes held now */
    unsigned long long refusals;
} upload_share_stats;

/* For a budget of `budget_bytes` and bodies of at most max_body bytes, up
 * to `addresses` addresses holding share bytes at once (the connection
 * limit).  NULL when out of memory. */
upload_share *upload_share_create(size_t budget_bytes, size_t max_body, size_t addresses);
void upload_share_destroy(upload_share *u);

/* Share bytes of a body buffer of `cap` bytes. */
size_t upload_share_bytes(size_t cap);

/* Takes `bytes` more share bytes for `who`: 0, or -EAGAIN (counted) if its
 * address or all bodies would hold more than allowed. */
int upload_share_take(upload_share *u, const client_addr *who, size_t bytes);
/* Gives back `bytes` taken for `who`. */
void upload_share_give(upload_share *u, const client_addr *who, size_t bytes);

void upload_share_get_stats(upload_share *u, upload_share_stats *st);

#endif
