/* fair_queue.c - see fair_queue.h for the order, threads and ownership. */
#include "fair_queue.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "model/invariant.h"

typedef struct fq_client {
    char key[FQ_KEY_MAX + 1];
    fq_entry *head, *tail;
    size_t entries, cost;
    size_t deficit;
    int in_turn; /* got its quantum for the current turn */
    struct fq_client *next; /* the round: a circular list */
} fq_client;

struct fair_queue {
    size_t quantum;
    fq_client *turn; /* whose turn it is; NULL when empty */
    size_t clients, entries, cost;
    fq_client *spare; /* the record of the last client to leave, kept for the next to
                       * join: fq_push_front right after a pop cannot fail */
};

fair_queue *fq_create(size_t quantum)
{
    if (quantum == 0)
        return NULL;
    fair_queue *q = calloc(1, sizeof *q);
    if (q)
        q->quantum = quantum;
    return q;
}

static void copy_key(char *dst, const char *src)
{
    size_t n = src ? strnlen(src, FQ_KEY_MAX) : 0;
    memcpy(dst, src ? src : "", n);
    dst[n] = '\0';
}

static fq_client *find(const fair_queue *q, const char *client)
{
    char key[FQ_KEY_MAX + 1];
    copy_key(key, client);
    fq_client *c = q->turn;
    for (size_t i = 0; i < q->clients; i++, c = c->next)
        if (strcmp(c->key, key) == 0)
            return c;
    return NULL;
}

void fq_destroy(fair_queue *q)
{
    if (!q)
        return;
    while (q->clients--) {
        fq_client *c = q->turn;
        q->turn = c->next;
        free(c);
    }
    free(q->spare);
    free(q);
}

int fq_push(fair_queue *q, const char *client, fq_entry *e)
{
    fq_client *c = find(q, client);
    if (!c) {
        c = q->spare ? q->spare : calloc(1, sizeof *c);
        if (!c)
            return -ENOMEM;
        q->spare = NULL;
        memset(c, 0, sizeof *c);
        copy_key(c->key, client);
        if (!q->turn) { /* joins the round just before whoever's turn it is */
            c->next = c;
            q->turn = c;
        } else {
            fq_client *last = q->turn;
            while (last->next != q->turn)
                last = last->next;
            last->next = c;
            c->next = q->turn;
        }
        q->clients++;
    }
    e->next = NULL;
    if (c->tail)
        c->tail->next = e;
    else
        c->head = e;
    c->tail = e;
    c->entries++;
    c->cost += e->cost;
    q->entries++;
    q->cost += e->cost;
    return 0;
}

/* Removes c (its queue is empty) from the round; if it had the turn, the
 * turn passes to the next client. */
static void leave(fair_queue *q, fq_client *c)
{
    if (q->clients == 1) {
        q->turn = NULL;
    } else {
        fq_client *prev = c;
        while (prev->next != c)
            prev = prev->next;
        prev->next = c->next;
        if (q->turn == c)
            q->turn = c->next;
    }
    q->clients--;
    if (q->spare)
        free(c);
    else
        q->spare = c;
}

static void leave_round(fair_queue *q)
{
    leave(q, q->turn);
}

/* What an entry costs a client's deficit: at least one quantum, so every
 * entry ends a turn's worth of credit and cheap (or free) entries from one
 * client cannot be served without end while others wait. */
static size_t charge(const fair_queue *q, const fq_entry *e)
{
    return e->cost > q->quantum ? e->cost : q->quantum;
}

static fq_entry *take_head(fair_queue *q, fq_client *c)
{
    fq_entry *e = c->head;
    c->head = e->next;
    if (!c->head)
        c->tail = NULL;
    MS_INVARIANT(c->entries > 0 && c->cost >= e->cost && c->deficit >= charge(q, e));
    c->entries--;
    c->cost -= e->cost;
    c->deficit -= charge(q, e);
    q->entries--;
    q->cost -= e->cost;
    e->next = NULL;
    return e;
}

/* No head fits any deficit after a full round: add the whole quanta the
 * nearest client still lacks (minus the one its next turn will bring). */
static void fast_forward(fair_queue *q)
{
    size_t need = (size_t)-1;
    fq_client *c = q->turn;
    for (size_t i = 0; i < q->clients; i++, c = c->next) {
        size_t lack = charge(q, c->head) - c->deficit; /* > 0: it did not fit */
        size_t quanta = (lack + q->quantum - 1) / q->quantum;
        if (quanta < need)
            need = quanta;
    }
    if (need <= 1)
        return;
    for (size_t i = 0; i < q->clients; i++, c = c->next)
        c->deficit += (need - 1) * q->quantum;
}

/* fq_pop, passing over `skip` (NULL: none). */
static fq_entry *pop_skipping(fair_queue *q, const fq_client *skip, char *key)
{
    if (skip && q->clients == 1)
        return NULL; /* every client in the round has an entry: only skip has */
    while (q->turn) {
        for (size_t i = 0; i < q->clients; i++) {
            fq_client *c = q->turn;
            if (c == skip) {
                q->turn = c->next;
                continue;
            }
            if (!c->in_turn) {
                c->deficit += q->quantum;
                c->in_turn = 1;
            }
            if (charge(q, c->head) <= c->deficit) {
                fq_entry *e = take_head(q, c);
                if (key)
                    copy_key(key, c->key);
                if (!c->head) {
                    leave_round(q);
                } else if (charge(q, c->head) > c->deficit) {
                    c->in_turn = 0; /* turn over: the next one is someone else's */
                    q->turn = c->next;
                }
                return e;
            }
            c->in_turn = 0;
            q->turn = c->next;
        }
        fast_forward(q);
    }
    return NULL;
}

fq_entry *fq_pop(fair_queue *q, char *key)
{
    return pop_skipping(q, NULL, key);
}

fq_entry *fq_pop_except(fair_queue *q, const char *except, char *key)
{
    return pop_skipping(q, find(q, except), key);
}

int fq_push_front(fair_queue *q, const char *client, fq_entry *e)
{
    fq_client *c = find(q, client);
    if (!c)
        return fq_push(q, client, e);
    e->next = c->head;
    c->head = e;
    c->entries++;
    c->cost += e->cost;
    c->deficit += charge(q, e);
    q->entries++;
    q->cost += e->cost;
    return 0;
}

fq_entry *fq_remove(fair_queue *q, const char *client, int (*match)(const fq_entry *e, const void *ctx),
                    const void *ctx)
{
    fq_client *c = find(q, client);
    if (!c)
        return NULL;
    fq_entry *prev = NULL;
    for (fq_entry *e = c->head; e; prev = e, e = e->next) {
        if (!match(e, ctx))
            continue;
        if (prev)
            prev->next = e->next;
        else
            c->head = e->next;
        if (c->tail == e)
            c->tail = prev;
        e->next = NULL;
        c->entries--;
        c->cost -= e->cost;
        q->entries--;
        q->cost -= e->cost;
        if (!c->head)
            leave(q, c); /* never charged: its deficit goes with it, as after a pop */
        return e;
    }
    return NULL;
}

fq_entry *fq_replace(fair_queue *q, const char *client, int (*match)(const fq_entry *e, const void *ctx),
                     const void *ctx, fq_entry *with)
{
    fq_client *c = find(q, client);
    if (!c)
        return NULL;
    for (fq_entry **link = &c->head; *link; link = &(*link)->next) {
        fq_entry *e = *link;
        if (!match(e, ctx))
            continue;
        with->next = e->next;
        *link = with;
        if (c->tail == e)
            c->tail = with;
        e->next = NULL;
        c->cost = c->cost - e->cost + with->cost;
        q->cost = q->cost - e->cost + with->cost;
        return e;
    }
    return NULL;
}

size_t fq_length(const fair_queue *q)
{
    return q->entries;
}

size_t fq_cost(const fair_queue *q)
{
    return q->cost;
}

void fq_client_load(const fair_queue *q, const char *client, size_t *entries, size_t *cost)
{
    const fq_client *c = find(q, client);
    *entries = c ? c->entries : 0;
    *cost = c ? c->cost : 0;
}

size_t fq_entries_ahead(const fair_queue *q, const char *client)
{
    const fq_client *mine = find(q, client);
    const size_t own = mine ? mine->entries : 0;
    size_t ahead = own;
    const fq_client *c = q->turn;
    for (size_t i = 0; i < q->clients; i++, c = c->next)
        if (c != mine)
            ahead += c->entries < own + 1 ? c->entries : own + 1;
    return ahead;
}

/* Entries of c popped by the end of round r (1 = the round under way; see
 * fq_place in the header): the longest prefix whose charges fit its deficit
 * plus r quanta. */
static size_t popped_by_round(const fair_queue *q, const fq_client *c, size_t r)
{
    const size_t allowance = c->deficit + r * q->quantum;
    size_t n = 0, spent = 0;
    for (const fq_entry *x = c->head; x; x = x->next) {
        spent += charge(q, x);
        if (spent > allowance)
            break;
        n++;
    }
    return n;
}

/* The first round in which c's entries whose charges add up to `prefix`
 * have all been popped. */
static size_t round_of(const fair_queue *q, const fq_client *c, size_t prefix)
{
    if (prefix <= c->deficit + q->quantum)
        return 1;
    return 1 + (prefix - c->deficit - 1) / q->quantum;
}

long fq_place(const fair_queue *q, const char *client, const char *id)
{
    if (!id || !id[0])
        return -1;
    const fq_client *mine = find(q, client);
    if (!mine)
        return -1;
    /* Between calls no client holds a granted quantum: a visit pops at most
     * one entry (see the header), so the turn passes after every pop. */
    MS_INVARIANT(!q->turn->in_turn);
    size_t own = 0, prefix = 0;
    const fq_entry *x = mine->head;
    for (; x; x = x->next, own++) {
        prefix += charge(q, x);
        if (strcmp(x->id, id) == 0)
            break;
    }
    if (!x)
        return -1;
    const size_t round = round_of(q, mine, prefix);
    size_t ahead = own;
    int before_mine = 1; /* in the round order from q->turn */
    const fq_client *c = q->turn;
    for (size_t i = 0; i < q->clients; i++, c = c->next) {
        if (c == mine) {
            before_mine = 0;
            continue;
        }
        ahead += popped_by_round(q, c, before_mine ? round : round - 1);
    }
    return (long)ahead;
}
