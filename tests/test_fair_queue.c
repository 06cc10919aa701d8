/*
 * Deficit round robin (server/sched/fair_queue.h): expected orders worked out by
 * hand from the algorithm's definition, and DRR's fairness bound on a long
 * random run: two clients that stay backlogged are served costs that differ
 * by less than quantum + 2 x the largest entry (Shreedhar & Varghese 1996,
 * Lemma 2), whatever each queued (costs drawn at or above the quantum, so
 * what is charged is what is served).
 *
 * fq_place (a waiting request's own place) against a brute-force model:
 * textbook DRR written out here on plain arrays (no fast-forward), whose
 * every pop is checked against fq_pop, and whose state is copied and popped
 * until the entry comes out to count what comes first.
 */
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "sched/fair_queue.h"

typedef struct tagged {
    fq_entry e; /* first */
    char client;
    int seq;
} tagged;

/* Pops everything, writing "A1 B1 ..." (client + seq) into out. */
static void drain(fair_queue *q, char *out, size_t cap)
{
    out[0] = '\0';
    fq_entry *e;
    while ((e = fq_pop(q, NULL))) {
        tagged *t = (tagged *)e;
        size_t n = strlen(out);
        snprintf(out + n, cap - n, "%s%c%d", n ? " " : "", t->client, t->seq);
    }
}

static void push(fair_queue *q, tagged *t, char client, int seq, size_t cost)
{
    *t = (tagged){.e.cost = cost, .client = client, .seq = seq};
    char key[2] = {client, 0};
    CHECK(fq_push(q, key, &t->e) == 0);
}

/* Quantum 10: A queues na entries of cost ca, then B nb of cb; the order. */
static void two_clients(tagged *t, int na, size_t ca, int nb, size_t cb, char *order, size_t cap)
{
    fair_queue *q = fq_create(10);
    for (int i = 0; i < na; i++)
        push(q, &t[i], 'A', i, ca);
    for (int i = 0; i < nb; i++)
        push(q, &t[na + i], 'B', i, cb);
    drain(q, order, cap);
    fq_destroy(q);
}


/* ---- the brute-force DRR model for fq_place ---- */
enum { REF_CLIENTS = 6, REF_DEPTH = 64 };
typedef struct ref_client {
    char key;
    int ids[REF_DEPTH];
    size_t costs[REF_DEPTH];
    int head, tail; /* FIFO in ids/costs[head..tail) */
    size_t deficit;
    int in_turn;
} ref_client;
typedef struct ref_queue {
    ref_client c[REF_CLIENTS]; /* in round order */
    int n, turn;
    size_t quantum;
} ref_queue;

static size_t ref_charge(const ref_queue *r, size_t cost)
{
    return cost > r->quantum ? cost : r->quantum;
}

static void ref_push(ref_queue *r, char key, int id, size_t cost)
{
    int at = -1;
    for (int i = 0; i < r->n; i++)
        if (r->c[i].key == key)
            at = i;
    if (at < 0) { /* joins just before whoever's turn it is: the round's end */
        at = r->n ? r->turn : 0;
        memmove(&r->c[at + 1], &r->c[at], (size_t)(r->n - at) * sizeof r->c[0]);
        r->c[at] = (ref_client){.key = key};
        if (r->n)
            r->turn++;
        r->n++;
    }
    ref_client *c = &r->c[at];
    c->ids[c->tail] = id;
    c->costs[c->tail++] = cost;
}

/* Textbook DRR: visit in turn, add a quantum per visit, serve while the head
 * fits; an emptied client leaves and forgets its deficit. Returns the id. */
static int ref_pop(ref_queue *r)
{
    if (r->n == 0)
        return -1;
    for (;;) {
        ref_client *c = &r->c[r->turn];
        if (!c->in_turn) {
            c->deficit += r->quantum;
            c->in_turn = 1;
        }
        size_t ch = ref_charge(r, c->costs[c->head]);
        if (ch <= c->deficit) {
            int id = c->ids[c->head++];
            c->deficit -= ch;
            if (c->head == c->tail) {
                memmove(&r->c[r->turn], &r->c[r->turn + 1], (size_t)(r->n - r->turn - 1) * sizeof r->c[0]);
                if (--r->n == r->turn)
                    r->turn = 0;
            } else if (ref_charge(r, c->costs[c->head]) > c->deficit) {
                c->in_turn = 0;
                r->turn = (r->turn + 1) % r->n;
            }
            return id;
        }
        c->in_turn = 0;
        r->turn = (r->turn + 1) % r->n;
    }
}

/* Entries the model pops before id (on a copy), or -1 if it never comes. */
static long ref_place(const ref_queue *r, int id)
{
    static ref_queue copy;
    copy = *r;
    for (long k = 0;; k++) {
        int got = ref_pop(&copy);
        if (got < 0)
            return -1;
        if (got == id)
            return k;
    }
}

/* Random pushes and pops of 2..6 clients with costs 0..5 quanta; after every
 * step, each waiting entry's fq_place equals the model's count. */
static void place_against_model(unsigned rounds)
{
    enum { ENTRIES = REF_CLIENTS * REF_DEPTH };
    static tagged t[ENTRIES];
    static ref_queue r;
    static char waiting_client[ENTRIES]; /* 0: not waiting */
    const size_t quantum = 10;
    int next_id = 0, mismatches = 0, pops_differ = 0, checked = 0;
    for (unsigned run = 0; run < rounds; run++) {
        fair_queue *q = fq_create(quantum);
        r = (ref_queue){.quantum = quantum};
        memset(waiting_client, 0, sizeof waiting_client);
        next_id = 0;
        const int clients = 2 + (int)check_uniform(0, REF_CLIENTS - 1.0001);
        for (int step = 0; step < 120 && next_id < ENTRIES; step++) {
            if (check_uniform(0, 1) < 0.6) {
                char key = (char)('a' + (int)check_uniform(0, clients - 0.0001));
                int per = 0;
                for (int i = 0; i < r.n; i++)
                    if (r.c[i].key == key)
                        per = r.c[i].tail;
                if (per >= REF_DEPTH)
                    continue;
                size_t cost = (size_t)check_uniform(0, 5.0 * quantum);
                int id = next_id++;
                t[id] = (tagged){.e.cost = cost, .client = key, .seq = id};
                snprintf(t[id].e.id, sizeof t[id].e.id, "r%d", id);
                char k2[2] = {key, 0};
                CHECK(fq_push(q, k2, &t[id].e) == 0);
                ref_push(&r, key, id, cost);
                waiting_client[id] = key;
            } else {
                tagged *got = (tagged *)fq_pop(q, NULL);
                int want = ref_pop(&r);
                if ((got ? got->seq : -1) != want)
                    pops_differ++;
                if (got)
                    waiting_client[got->seq] = 0;
            }
            for (int id = 0; id < next_id; id++) {
                char key[2] = {waiting_client[id] ? waiting_client[id] : t[id].client, 0};
                long want = waiting_client[id] ? ref_place(&r, id) : -1;
                if (fq_place(q, key, t[id].e.id) != want)
                    mismatches++;
                checked++;
            }
        }
        fq_destroy(q);
    }
    CHECK(pops_differ == 0);  /* the model is DRR as fq_pop does it */
    CHECK(mismatches == 0);
    CHECK(checked > 10000);
}

/* fq_pop_except passes one client over; fq_push_front puts a popped entry
 * back first in its client's FIFO (the turn, passed on by the pop, stays
 * where it went). */
static void except_and_push_front(tagged *t)
{
    char order[128], key[FQ_KEY_MAX + 1];
    fair_queue *q = fq_create(10);
    for (int i = 0; i < 3; i++)
        push(q, &t[i], 'A', i, 10);
    CHECK(fq_pop_except(q, "A", key) == NULL); /* only A waits */
    CHECK(fq_pop_except(q, "nobody", key) == &t[0].e && strcmp(key, "A") == 0);
    for (int i = 0; i < 2; i++)
        push(q, &t[3 + i], 'B', i, 10);
    CHECK(fq_pop_except(q, "A", key) == &t[3].e && strcmp(key, "B") == 0);
    CHECK(fq_length(q) == 3 && fq_cost(q) == 30);
    fq_entry *e = fq_pop(q, key); /* A1 by the round */
    CHECK(e == &t[1].e && fq_push_front(q, key, e) == 0);
    CHECK(fq_length(q) == 3 && fq_cost(q) == 30);
    drain(q, order, sizeof order);
    CHECK(strcmp(order, "B1 A1 A2") == 0); /* the turn had passed to B: it keeps it */
    /* a client whose only entry was popped and put back is served again */
    push(q, &t[5], 'C', 0, 10);
    e = fq_pop(q, key);
    CHECK(e == &t[5].e && fq_length(q) == 0 && fq_push_front(q, key, e) == 0);
    CHECK(fq_pop(q, key) == &t[5].e && strcmp(key, "C") == 0 && fq_pop(q, key) == NULL);
    fq_destroy(q);
}

static int is_entry(const fq_entry *e, const void *ctx)
{
    return e == ctx;
}

/* fq_remove takes out one waiting entry wherever it is in its client's
 * FIFO; the others keep their order; a client left with none leaves the
 * round, and an entry not waiting (popped, or another client's) is not
 * found. */
static void removal(tagged *t)
{
    char order[128], key[FQ_KEY_MAX + 1];
    fair_queue *q = fq_create(10);
    for (int i = 0; i < 3; i++)
        push(q, &t[i], 'A', i, 10);
    push(q, &t[3], 'B', 0, 10);
    CHECK(fq_remove(q, "B", is_entry, &t[1].e) == NULL); /* A's, not B's */
    CHECK(fq_remove(q, "A", is_entry, &t[1].e) == &t[1].e);
    CHECK(fq_length(q) == 3 && fq_cost(q) == 30);
    CHECK(fq_remove(q, "B", is_entry, &t[3].e) == &t[3].e); /* B leaves the round */
    CHECK(fq_remove(q, "B", is_entry, &t[3].e) == NULL);
    fq_entry *e = fq_pop(q, key);
    CHECK(e == &t[0].e && fq_remove(q, "A", is_entry, e) == NULL); /* popped: not waiting */
    push(q, &t[4], 'C', 0, 10);
    CHECK(fq_remove(q, "A", is_entry, &t[2].e) == &t[2].e && fq_length(q) == 1);
    drain(q, order, sizeof order);
    CHECK(strcmp(order, "C0") == 0);
    fq_destroy(q);
    /* fq_replace: the new entry takes the old one's place, the client its
     * turn; the cost follows the new entry */
    q = fq_create(10);
    push(q, &t[0], 'A', 0, 10);
    push(q, &t[1], 'B', 0, 10);
    push(q, &t[2], 'B', 1, 10);
    t[3] = (tagged){.e.cost = 30, .client = 'A', .seq = 9};
    CHECK(fq_replace(q, "B", is_entry, &t[0].e, &t[3].e) == NULL); /* A's entry, not B's */
    CHECK(fq_replace(q, "A", is_entry, &t[0].e, &t[3].e) == &t[0].e);
    CHECK(fq_length(q) == 3 && fq_cost(q) == 50);
    t[4] = (tagged){.e.cost = 10, .client = 'B', .seq = 8};
    CHECK(fq_replace(q, "B", is_entry, &t[2].e, &t[4].e) == &t[2].e); /* the tail */
    drain(q, order, sizeof order);
    /* A keeps the turn it had, but its new head costs 3 quanta: it is
     * served after three turns, B meanwhile (with t[0], A0 came first) */
    CHECK(strcmp(order, "B0 B8 A9") == 0);
    fq_destroy(q);
}

int main(void)
{
    CHECK(fq_create(0) == NULL);
    char order[512];
    tagged t[64];
    except_and_push_front(t);
    removal(t);

    /* Equal costs, quantum = one entry: strict alternation. */
    fair_queue *q = fq_create(10);
    for (int i = 0; i < 3; i++)
        push(q, &t[i], 'A', i, 10);
    for (int i = 0; i < 3; i++)
        push(q, &t[3 + i], 'B', i, 10);
    CHECK(fq_length(q) == 6 && fq_cost(q) == 60);
    drain(q, order, sizeof order);
    CHECK(strcmp(order, "A0 B0 A1 B1 A2 B2") == 0);
    CHECK(fq_length(q) == 0 && fq_cost(q) == 0);

    fq_destroy(q);
    /* Entries of two quanta: A waits a turn, so does B; then they alternate. */
    two_clients(t, 4, 20, 3, 20, order, sizeof order);
    CHECK(strcmp(order, "A0 B0 A1 B1 A2 B2 A3") == 0);
    /* Entries cheaper than a quantum (or free) are charged one: one per
     * turn, so a client sending free entries cannot keep the turn. */
    two_clients(t, 4, 0, 2, 3, order, sizeof order);
    CHECK(strcmp(order, "A0 B0 A1 B1 A2 A3") == 0);

    /* A heavy client (cost 100, quantum 10) queued five; a light client
     * arriving after the first heavy one was taken is served next: the
     * heavy client has 10 per turn, the light one needs 1. */
    q = fq_create(10);
    for (int i = 0; i < 5; i++)
        push(q, &t[i], 'H', i, 100);
    fq_entry *e = fq_pop(q, order);
    CHECK(e == &t[0].e && strcmp(order, "H") == 0); /* alone: fast-forwarded */
    for (int i = 0; i < 3; i++)
        push(q, &t[5 + i], 'L', i, 1);
    size_t n, c;
    fq_client_load(q, "H", &n, &c);
    CHECK(n == 4 && c == 400);
    fq_client_load(q, "L", &n, &c);
    CHECK(n == 3 && c == 3);
    fq_client_load(q, "nobody", &n, &c);
    CHECK(n == 0 && c == 0);
    /* ahead of a new light entry: L's own 3, and min(4, 3 + 1) of H's */
    CHECK(fq_entries_ahead(q, "L") == 7);
    /* ahead of a new heavy entry: H's own 4, and all 3 of L's */
    CHECK(fq_entries_ahead(q, "H") == 7);
    /* a new client: one of each client's */
    CHECK(fq_entries_ahead(q, "N") == 2);
    drain(q, order, sizeof order);
    CHECK(strcmp(order, "L0 L1 L2 H1 H2 H3 H4") == 0);
    fq_destroy(q);

    /* Long keys are cut, not overrun; NULL is the empty key. */
    q = fq_create(1);
    char longkey[200];
    memset(longkey, 'k', sizeof longkey - 1);
    longkey[sizeof longkey - 1] = '\0';
    t[0] = (tagged){.e.cost = 1};
    t[1] = (tagged){.e.cost = 1};
    CHECK(fq_push(q, longkey, &t[0].e) == 0 && fq_push(q, NULL, &t[1].e) == 0);
    char key[FQ_KEY_MAX + 1];
    CHECK(fq_pop(q, key) == &t[0].e && strlen(key) == FQ_KEY_MAX);
    CHECK(fq_pop(q, key) == &t[1].e && key[0] == '\0');
    CHECK(fq_pop(q, key) == NULL);
    fq_destroy(q);

    /* Fairness bound on a random run: 4 clients kept backlogged with costs
     * in [1, 1000]; after every pop, served cost of any two differs by less
     * than quantum + 2 x 1000. */
    enum { CLIENTS = 4, DEPTH = 8, POPS = 20000 };
    const size_t quantum = 300, max_cost = 1000;
    q = fq_create(quantum);
    static tagged pool_of[CLIENTS][DEPTH];
    size_t served[CLIENTS] = {0};
    for (int k = 0; k < CLIENTS; k++)
        for (int d = 0; d < DEPTH; d++) {
            pool_of[k][d] = (tagged){.e.cost = (size_t)check_uniform((double)quantum, (double)max_cost),
                                     .client = (char)('a' + k), .seq = d};
            char kk[2] = {(char)('a' + k), 0};
            CHECK(fq_push(q, kk, &pool_of[k][d].e) == 0);
        }
    int worst_ok = 1;
    for (int i = 0; i < POPS; i++) {
        tagged *got = (tagged *)fq_pop(q, NULL);
        int k = got->client - 'a';
        served[k] += got->e.cost;
        /* refill the same slot so every client stays backlogged */
        got->e.cost = (size_t)check_uniform((double)quantum, (double)max_cost);
        char kk[2] = {got->client, 0};
        if (fq_push(q, kk, &got->e) != 0)
            worst_ok = 0;
        for (int a = 0; a < CLIENTS; a++)
            for (int b = 0; b < CLIENTS; b++)
                if (served[a] > served[b] + quantum + 2 * max_cost)
                    worst_ok = 0;
    }
    CHECK(worst_ok);
    fq_destroy(q);

    /* A request's own place, worked by hand (quantum 10): H queued four of
     * cost 30, then L two of cost 10.  Round 1: H has 10 (needs 30), L 10
     * (L0).  Round 2: H 20, L 10 (L1; L leaves).  Round 3: H 30 (H0); then
     * H alone.  So L0 L1 H0 H1 H2 H3, where FIFO by arrival says H0 first. */
    q = fq_create(10);
    for (int i = 0; i < 4; i++) {
        push(q, &t[i], 'H', i, 30);
        snprintf(t[i].e.id, sizeof t[i].e.id, "h%d", i);
    }
    for (int i = 0; i < 2; i++) {
        push(q, &t[4 + i], 'L', i, 10);
        snprintf(t[4 + i].e.id, sizeof t[4 + i].e.id, "l%d", i);
    }
    CHECK(fq_place(q, "L", "l0") == 0);
    CHECK(fq_place(q, "L", "l1") == 1);
    CHECK(fq_place(q, "H", "h0") == 2);
    CHECK(fq_place(q, "H", "h3") == 5);
    CHECK(fq_place(q, "H", "l0") == -1); /* another client's id is not found */
    CHECK(fq_place(q, "L", "nope") == -1);
    CHECK(fq_place(q, "L", "") == -1);
    CHECK(fq_place(q, "nobody", "l0") == -1);
    drain(q, order, sizeof order);
    CHECK(strcmp(order, "L0 L1 H0 H1 H2 H3") == 0);
    CHECK(fq_place(q, "H", "h3") == -1); /* popped: not waiting */
    fq_destroy(q);

    place_against_model(200);
    return check_summary("test_fair_queue");
}
