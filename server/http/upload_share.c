/* upload_share.c - see upload_share.h. */
#include "upload_share.h"

#include <errno.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "base/lock_order.h"
#include "model/invariant.h"

typedef struct holder {
    uint8_t bytes[16];
    size_t held; /* 0: the slot is free */
} holder;

struct upload_share {
    ms_mutex lock;
    size_t limit, per_address, used;
    unsigned long long refusals;
    holder *table; /* searched from an address's hash on (a freed slot does not end
                    * the search); nslots a power of 2, at least twice the addresses */
    size_t nslots;
};

upload_share *upload_share_create(size_t budget_bytes, size_t max_body, size_t addresses)
{
    upload_share *u = calloc(1, sizeof *u);
    if (!u)
        return NULL;
    u->limit = budget_bytes / 2;
    u->per_address = budget_bytes / 16;
    if (u->per_address < upload_share_bytes(max_body))
        u->per_address = upload_share_bytes(max_body);
    if (u->per_address > u->limit)
        u->per_address = u->limit;
    u->nslots = 64;
    while (u->nslots < 2 * addresses)
        u->nslots *= 2;
    u->table = calloc(u->nslots, sizeof *u->table);
    if (!u->table || ms_mutex_init(&u->lock, LOCK_LEAF, "upload share") != 0) {
        free(u->table);
        free(u);
        return NULL;
    }
    return u;
}

void upload_share_destroy(upload_share *u)
{
    if (!u)
        return;
    ms_mutex_destroy(&u->lock);
    free(u->table);
    free(u);
}

size_t upload_share_bytes(size_t cap)
{
    return cap > UPLOAD_SMALL ? cap - UPLOAD_SMALL : 0;
}

static size_t home_of(const upload_share *u, const uint8_t bytes[16])
{
    uint32_t h = 2166136261u; /* FNV-1a */
    for (int i = 0; i < 16; i++)
        h = (h ^ bytes[i]) * 16777619u;
    return h & (u->nslots - 1);
}

/* Under the lock: who's slot, or with `claim` a free one for it; NULL if
 * none (not held, or the table is full). */
static holder *find(upload_share *u, const uint8_t bytes[16], int claim)
{
    const size_t home = home_of(u, bytes);
    holder *free_slot = NULL;
    for (size_t k = 0; k < u->nslots; k++) {
        holder *h = &u->table[(home + k) & (u->nslots - 1)];
        if (h->held > 0 && memcmp(h->bytes, bytes, 16) == 0)
            return h;
        if (h->held == 0 && !free_slot)
            free_slot = h;
    }
    if (claim && free_slot)
        memcpy(free_slot->bytes, bytes, 16);
    return claim ? free_slot : NULL;
}

int upload_share_take(upload_share *u, const client_addr *who, size_t bytes)
{
    if (bytes == 0)
        return 0;
    int rc = -EAGAIN;
    ms_mutex_lock(&u->lock);
    holder *h = u->used + bytes <= u->limit ? find(u, who->bytes, 1) : NULL;
    if (h && h->held + bytes <= u->per_address) {
        h->held += bytes;
        u->used += bytes;
        rc = 0;
    } else {
        u->refusals++;
    }
    ms_mutex_unlock(&u->lock);
    return rc;
}

void upload_share_give(upload_share *u, const client_addr *who, size_t bytes)
{
    if (bytes == 0)
        return;
    ms_mutex_lock(&u->lock);
    holder *h = find(u, who->bytes, 0);
    const int taken = h && h->held >= bytes && u->used >= bytes;
    MS_INVARIANT(taken); /* only what was taken comes back */
    if (taken) {
        h->held -= bytes;
        u->used -= bytes;
    }
    ms_mutex_unlock(&u->lock);
}

void upload_share_get_stats(upload_share *u, upload_share_stats *st)
{
    ms_mutex_lock(&u->lock);
    *st = (upload_share_stats){.limit = u->limit, .per_address = u->per_address, .used = u->used,
                               .refusals = u->refusals};
    ms_mutex_unlock(&u->lock);
}
