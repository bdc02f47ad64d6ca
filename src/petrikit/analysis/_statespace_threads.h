/*
 * Breadth-first exploration on several threads (included by _statespace.c, whose
 * Net, Run, vec, expansion and hashing helpers it uses).
 *
 * The hash table is cut into one partition per thread, by the high bits of a key's
 * hash: thread j alone writes partition j, so no slot needs a lock.  The states are
 * expanded a chunk at a time, and a chunk never crosses a BFS level (the states of a
 * chunk are all at one distance d from M0, so every state they discover is at d + 1,
 * and each one's parent is on a shortest trace, as in the single-threaded run).  A
 * chunk goes through three phases, with a barrier after each:
 *
 *   1. expand: thread i expands its slice of the chunk and drops each successor
 *      (key, hash, parent, transition) in the bucket of the partition that owns it;
 *   2. insert: thread j probes every bucket addressed to it, in thread order, into
 *      its partition; a key it had not seen becomes one of its new states;
 *   3. commit: thread 0 has given each partition's new states their indexes (after
 *      the states stored so far, partition 0's first) and each thread's rows of edges
 *      their place; each thread copies its new states (and parents) into the shared
 *      arrays, takes the bound statistics, and with edges writes its slice's rows,
 *      its successors resolved into state indexes.
 *
 * Thread 0 is the caller's thread: between chunks it commits the edges, checks the
 * state and memory limits, and takes the GIL back to check in (budget, Ctrl-C).  The
 * other threads never touch Python.  The states and their order depend on the number
 * of threads only: the same net and threads give the same arrays.
 */
#include <pthread.h>

/* A barrier whose count can be lowered while threads wait at it (pthread_barrier_t's
   cannot): if a thread fails to start, the ones started are let go. */
#define BARRIER_SPINS 2000    /* pauses: some microseconds */

static inline void cpu_relax(void) {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#elif defined(__aarch64__)
    __asm__ __volatile__("yield");
#endif
}

typedef struct {
    pthread_mutex_t lock;
    pthread_cond_t turn;
    unsigned count, waiting, generation;
} Barrier;

static int barrier_init(Barrier *b, unsigned count) {
    b->count = count;
    b->waiting = b->generation = 0;
    if (pthread_mutex_init(&b->lock, NULL) != 0) return -1;
    if (pthread_cond_init(&b->turn, NULL) != 0) {
        pthread_mutex_destroy(&b->lock);
        return -1;
    }
    return 0;
}

static void barrier_release(Barrier *b) {   /* with the lock held */
    b->waiting = 0;
    __atomic_store_n(&b->generation, b->generation + 1, __ATOMIC_RELEASE);
    pthread_cond_broadcast(&b->turn);
}

/* The last thread to arrive lets the others go.  A waiting thread spins a little
   first (a chunk's phases are short, and waking from the condition costs tens of
   microseconds), then sleeps. */
static void barrier_wait(Barrier *b) {
    pthread_mutex_lock(&b->lock);
    unsigned gen = b->generation;
    if (++b->waiting >= b->count) {
        barrier_release(b);
        pthread_mutex_unlock(&b->lock);
        return;
    }
    pthread_mutex_unlock(&b->lock);
    for (int spin = 0; spin < BARRIER_SPINS; ++spin) {
        if (__atomic_load_n(&b->generation, __ATOMIC_ACQUIRE) != gen) return;
        cpu_relax();
    }
    pthread_mutex_lock(&b->lock);
    while (gen == b->generation) pthread_cond_wait(&b->turn, &b->lock);
    pthread_mutex_unlock(&b->lock);
}

static void barrier_lower(Barrier *b, unsigned count) {
    pthread_mutex_lock(&b->lock);
    b->count = count;
    if (b->waiting >= count) barrier_release(b);
    pthread_mutex_unlock(&b->lock);
}

static void barrier_destroy(Barrier *b) {
    pthread_cond_destroy(&b->turn);
    pthread_mutex_destroy(&b->lock);
}

/* An index in a partition's slot that a chunk's insert phase gave a new state: its
   place among that partition's new states, until the commit phase makes it final. */
#define PROVISIONAL 0x80000000u

/* States a thread expands in one chunk: few enough that the buckets it fills (about
   ten successors a state, 16 bytes each) stay in its cache until they are read, many
   enough that the five barriers of a chunk cost little. */
#ifndef CHUNK_STATES
#define CHUNK_STATES 4096
#endif

typedef struct {
    vec keys, hash, from, via, found;   /* found: the index a successor resolved to */
} Bucket;

typedef struct {
    unsigned char *slots;
    size_t size, used;
} Partition;

struct Pool;

typedef struct {
    struct Pool *pool;
    int id;
    Net net;                  /* a copy, with its own symmetry scratch */
    Sym sym;
    Bucket *out;              /* phase 1: one bucket per partition */
    vec owner, counts;        /* with edges: each successor's partition, per state how many */
    vec dead;                 /* the chunk's states without successors */
    vec newly;                /* transitions first fired in this chunk */
    uint8_t *chunk_fired;
    long long chunk_edges;
    int64_t overflow;
    int failed;               /* out of memory */
    int over;                 /* would pass its share of the memory ceiling */
    /* the same two, in the insert phase: a thread that is slow to leave the barrier
       before it still reads failed and over, so that phase writes these, which only
       thread 0 reads, after the phase */
    int ins_failed, ins_over;
    size_t grown;             /* bytes it has added in this chunk */
    Partition part;           /* phase 2: this thread's partition ... */
    vec nkeys, nfrom, nvia;   /* ... and the new states it found in the chunk */
    int64_t *hi, *lo;         /* bound statistics of the states it owns */
    uint64_t best_total;
} Worker;

typedef struct Pool {
    const Net *net;
    Run *r;
    const Packed *pk;
    int N, with_idx;
    size_t S, KB;
    Barrier barrier;
    Worker *w;
    size_t chunk_lo, chunk_hi;  /* the chunk: states [lo, hi) */
    size_t *base;               /* per partition: the index of its first new state */
    size_t *ebase;              /* with edges, per thread: where its rows go (N + 1) */
    size_t joined;              /* states expanded and joined to the run */
    size_t level_end, next_report;
    size_t share;               /* bytes each thread may add within a chunk */
    PyThreadState *saved;       /* thread 0's, while the GIL is released */
    int stop;
} Pool;

/* The partition of a hash: its high 32 bits scaled to [0, N) (the low bits pick the
   slot within the partition). */
static inline size_t owner_of(uint64_t h, int N) {
    return (size_t)(((h >> 32) * (uint64_t)N) >> 32);
}

static inline uint64_t key_hash(const uint64_t *key, int W) {
    return W == 1 ? mix(key[0]) : hash_key(key, W);
}

/* Would growing by more bytes pass this thread's share of the memory ceiling (the
   room left when the chunk began, split between the threads)?  Then it is over, and
   the run stops with status MEMORY before the chunk joins, as the one-thread kernel
   stops before the growth that would pass. */
static inline int over_share(Worker *w, size_t more, int *over) {
    if (w->grown + more > w->pool->share) {
        *over = 1;
        return 1;
    }
    w->grown += more;
    return 0;
}

/* Room in every bucket for m more successors; 0 on success. */
static int buckets_reserve(Worker *w, size_t m, int keep_from, int keep_via) {
    for (int j = 0; j < w->pool->N; ++j) {
        Bucket *b = &w->out[j];
        size_t n = b->hash.len + m;
        if (n <= b->keys.cap) continue;
        size_t more = vec_growth(&b->keys, n) + (w->net.W > 1 ? vec_growth(&b->hash, n) : 0) +
                      (keep_from ? vec_growth(&b->from, n) : 0) +
                      (keep_via ? vec_growth(&b->via, n) : 0);
        if (over_share(w, more, &w->over)) return -1;
        if (vec_reserve(&b->keys, n) < 0 || (w->net.W > 1 && vec_reserve(&b->hash, n) < 0) ||
            (keep_from && vec_reserve(&b->from, n) < 0) ||
            (keep_via && vec_reserve(&b->via, n) < 0))
            return -1;
    }
    return 0;
}

/* Phase 1: expand states [a, b) into the buckets. */
static inline __attribute__((always_inline)) void expand_with(Worker *w, size_t a, size_t b,
                                                              const int W) {
    Pool *pool = w->pool;
    const Net *n = &w->net;
    Run *r = pool->r;
    const int N = pool->N;
    const size_t KB = 8 * (size_t)W;
    uint64_t *succ = malloc(KB);
    for (int j = 0; j < N; ++j) {
        Bucket *bk = &w->out[j];
        bk->hash.len = 0;   /* (hash.len counts every array of the bucket) */
    }
    w->owner.len = w->counts.len = w->dead.len = 0;
    w->chunk_edges = 0;
    w->grown = 0;
    const int keep_from = r->keep_parents, keep_via = r->keep_parents || r->keep_edges;
    if (!succ) { w->failed = 1; return; }
    for (size_t s = a; s < b; ++s) {
        const uint64_t *key = (const uint64_t *)(r->states.data + s * KB);
        uint32_t m = 0;
        if (buckets_reserve(w, (size_t)n->n_trans, keep_from, keep_via) < 0) {
            w->failed = !w->over;
            goto out;
        }
        for (Py_ssize_t t = 0; t < n->n_trans; ++t) {
            if (W == 1) {
                const Packed *k = pool->pk;
                uint64_t k0 = key[0];
                int64_t i = n->in_ptr[t], end = n->in_ptr[t + 1];
                for (; i < end; ++i)
                    if ((k0 & k->in_mask[i]) < k->in_need[i]) break;
                if (i < end) continue;
                int64_t h = n->h_ptr[t], h_end = n->h_ptr[t + 1];
                for (; h < h_end; ++h)
                    if ((k0 & k->h_mask[h]) >= k->h_need[h]) break;
                if (h < h_end) continue;
                int64_t u = n->up_ptr[t], u_end = n->up_ptr[t + 1];
                for (; u < u_end; ++u)
                    if (k->up_add[u] > k->up_mask[u] - (k0 & k->up_mask[u])) break;
                if (u < u_end) { w->overflow = n->up_place[u]; goto out; }
                succ[0] = k0 + n->delta1[t];
            } else {
                if (!enabled_in(n, key, t)) continue;
                int64_t p = overflows(n, key, t);
                if (p >= 0) { w->overflow = p; goto out; }
                memcpy(succ, key, KB);
                for (int64_t d = n->d_ptr[t]; d < n->d_ptr[t + 1]; ++d)
                    succ[n->d_word[d]] += n->d_add[d];
            }
            if (n->sym) canonical(n, succ);
            uint64_t h = key_hash(succ, W);
            size_t o = owner_of(h, N);
            Bucket *bk = &w->out[o];
            size_t at = bk->hash.len++;   /* (room reserved above) */
            if (W == 1) AT(bk->keys, uint64_t, at) = succ[0];
            else memcpy(bk->keys.data + at * KB, succ, KB);
            if (W > 1) AT(bk->hash, uint64_t, at) = h;
            if (keep_from) AT(bk->from, uint32_t, at) = (uint32_t)s;
            if (keep_via) AT(bk->via, uint32_t, at) = (uint32_t)t;
            if (r->keep_edges && vec_push_u32(&w->owner, (uint32_t)o) < 0) {
                w->failed = 1;
                goto out;
            }
            if (!w->chunk_fired[t]) {
                w->chunk_fired[t] = 1;
                if (vec_push_u32(&w->newly, (uint32_t)t) < 0) { w->failed = 1; goto out; }
            }
            ++m;
        }
        w->chunk_edges += m;
        if ((m == 0 && vec_push_u32(&w->dead, (uint32_t)s) < 0) ||
            (r->keep_edges && vec_push_u32(&w->counts, m) < 0)) {
            w->failed = 1;
            goto out;
        }
    }
out:
    free(succ);
}

/* (the three phases are kept out of line, so that each shows by name in a profile) */
__attribute__((noinline)) static void expand_slice(Worker *w, size_t a, size_t b) {
    if (w->net.W == 1)
        expand_with(w, a, b, 1);
    else if (w->net.W == 2)
        expand_with(w, a, b, 2);
    else
        expand_with(w, a, b, w->net.W);
}

static int partition_grow(Partition *pt, size_t S, int W) {
    size_t new_size = pt->size * 2;
    unsigned char *nt = table_alloc(new_size * S);
    if (!nt) return -1;
    for (size_t j = 0; j < new_size; ++j) *(uint64_t *)(nt + j * S) = NO_KEY;
    for (size_t j = 0; j < pt->size; ++j) {
        const unsigned char *slot = pt->slots + j * S;
        if (*(const uint64_t *)slot == NO_KEY) continue;
        size_t h = key_hash((const uint64_t *)slot, W) & (new_size - 1);
        while (*(uint64_t *)(nt + h * S) != NO_KEY) h = (h + 1) & (new_size - 1);
        memcpy(nt + h * S, slot, S);
    }
    free(pt->slots);
    pt->slots = nt;
    pt->size = new_size;
    return 0;
}

/* The slot of key in the partition: where it is, or the free slot it would take. */
static inline size_t probe(const Partition *pt, const uint64_t *key, uint64_t h, size_t S,
                           size_t KB, int W, int *hit) {
    size_t mask = pt->size - 1, i = h & mask;
    for (;;) {
        const unsigned char *slot = pt->slots + i * S;
        uint64_t first = *(const uint64_t *)slot;
        if (first == NO_KEY) { *hit = 0; return i; }
        if (first == key[0] && (W == 1 || memcmp(slot, key, KB) == 0)) { *hit = 1; return i; }
        i = (i + 1) & mask;
    }
}

/* Slots prefetched ahead of the probe. */
#define AHEAD 16

static inline uint64_t bucket_hash(const Bucket *bk, size_t k, size_t KB, int W) {
    (void)KB;
    return W == 1 ? mix(AT(bk->keys, uint64_t, k)) : AT(bk->hash, uint64_t, k);
}

/* Phase 2: insert every bucket addressed to this thread's partition. */
static inline __attribute__((always_inline)) void insert_with(Worker *w, const int W) {
    Pool *pool = w->pool;
    Run *r = pool->r;
    const size_t S = pool->S, KB = 8 * (size_t)W;
    Partition *pt = &w->part;
    w->nkeys.len = w->nfrom.len = w->nvia.len = 0;
    for (int i = 0; i < pool->N && !w->ins_failed && !w->ins_over; ++i) {
        Bucket *bk = &pool->w[i].out[w->id];
        size_t n = bk->hash.len;
        if (r->keep_edges && (over_share(w, vec_growth(&bk->found, n), &w->ins_over) ||
                              vec_reserve(&bk->found, n) < 0)) {
            w->ins_failed = !w->ins_over;
            break;
        }
        /* one-word keys carry no hash (it is cheaper to mix again than to store it):
           a ring keeps the hashes of the keys whose slots are being prefetched */
        uint64_t ring[AHEAD];
        for (size_t k = 0; k < n && k < AHEAD; ++k) ring[k] = bucket_hash(bk, k, KB, W);
        for (size_t k = 0; k < n; ++k) {
            uint64_t h = ring[k % AHEAD];
            if (k + AHEAD < n) {
                uint64_t ahead = bucket_hash(bk, k + AHEAD, KB, W);
                ring[k % AHEAD] = ahead;
                __builtin_prefetch(pt->slots + (ahead & (pt->size - 1)) * S);
            }
            const uint64_t *key = (const uint64_t *)(bk->keys.data + k * KB);
            int hit;
            size_t i_slot = probe(pt, key, h, S, KB, W, &hit);
            uint32_t found;
            if (hit) {
                found = pool->with_idx ? get_idx(pt->slots + i_slot * S + KB) : 0;
            } else {
                size_t local = w->nkeys.len;
                if (over_share(w, vec_growth(&w->nkeys, local + 1) +
                                  (r->keep_parents ? 2 * vec_growth(&w->nfrom, local + 1) : 0),
                               &w->ins_over))
                    break;
                if (vec_reserve(&w->nkeys, local + 1) < 0 ||
                    (r->keep_parents && (vec_push_u32(&w->nfrom, AT(bk->from, uint32_t, k)) < 0 ||
                                         vec_push_u32(&w->nvia, AT(bk->via, uint32_t, k)) < 0))) {
                    w->ins_failed = 1;
                    break;
                }
                memcpy(w->nkeys.data + local * KB, key, KB);
                w->nkeys.len = local + 1;
                found = PROVISIONAL | (uint32_t)local;
                memcpy(pt->slots + i_slot * S, key, KB);
                if (pool->with_idx) set_idx(pt->slots + i_slot * S + KB, found);
                if (++pt->used * 10 > pt->size * 7) {
                    /* the doubled table is made while the old one is held */
                    if (over_share(w, 2 * pt->size * S, &w->ins_over)) break;
                    if (partition_grow(pt, S, W) < 0) {
                        w->ins_failed = 1;
                        break;
                    }
                }
            }
            if (r->keep_edges) AT(bk->found, uint32_t, k) = found;
        }
    }
}

/* (one- and two-word keys get loops of their own, with the key's width a constant) */
__attribute__((noinline)) static void insert_buckets(Worker *w) {
    if (w->net.W == 1)
        insert_with(w, 1);
    else if (w->net.W == 2)
        insert_with(w, 2);
    else
        insert_with(w, w->net.W);
}

/* Phase 3: store this thread's new states where thread 0 put them, and resolve its
   slice's successors (edges) into final indexes. */
static inline __attribute__((always_inline)) void commit_with(Worker *w, const int W) {
    Pool *pool = w->pool;
    Run *r = pool->r;
    const Net *n = &w->net;
    const size_t S = pool->S, KB = 8 * (size_t)W, base = pool->base[w->id];
    size_t count = w->nkeys.len;
    memcpy(r->states.data + base * KB, w->nkeys.data, count * KB);
    if (r->keep_parents) {
        memcpy(r->parents.data + base * 4, w->nfrom.data, count * 4);
        memcpy(r->via.data + base * 4, w->nvia.data, count * 4);
    }
    for (size_t i = 0; i < count; ++i) {
        const uint64_t *key = (const uint64_t *)(w->nkeys.data + i * KB);
        uint64_t total = 0;
        for (Py_ssize_t p = 0; p < n->n_places; ++p) {
            int64_t c = (int64_t)field_of(n, key, p);
            total += (uint64_t)c;
            if (c > w->hi[p]) w->hi[p] = c;
            if (c < w->lo[p]) w->lo[p] = c;
        }
        if (total > w->best_total) w->best_total = total;
        if (pool->with_idx) {
            int hit;
            size_t slot = probe(&w->part, key, key_hash(key, W), S, KB, W, &hit);
            set_idx(w->part.slots + slot * S + KB, (uint32_t)(base + i));
        }
    }
    if (r->keep_edges) {
        /* the slice's rows go straight where thread 0 put them (pool->ebase) */
        size_t *at = calloc((size_t)pool->N, sizeof(size_t));
        if (!at) { w->failed = 1; return; }
        uint32_t *target = (uint32_t *)r->targets.data + pool->ebase[w->id];
        uint32_t *label = (uint32_t *)r->labels.data + pool->ebase[w->id];
        for (size_t k = 0; k < w->owner.len; ++k) {
            uint32_t o = AT(w->owner, uint32_t, k);
            Bucket *bk = &w->out[o];
            size_t pos = at[o]++;
            uint32_t f = AT(bk->found, uint32_t, pos);
            if (f & PROVISIONAL) f = (uint32_t)(pool->base[o] + (f & ~PROVISIONAL));
            target[k] = f;
            label[k] = AT(bk->via, uint32_t, pos);
        }
        free(at);
        int64_t e = (int64_t)pool->ebase[w->id];
        size_t lo = pool->chunk_lo, span = pool->chunk_hi - lo;
        size_t s0 = lo + span * (size_t)w->id / (size_t)pool->N;
        for (size_t k = 0; k < w->counts.len; ++k) {
            AT(r->offsets, int64_t, s0 + k) = e;
            e += AT(w->counts, uint32_t, k);
        }
    }
}

__attribute__((noinline)) static void commit_chunk(Worker *w) {
    if (w->net.W == 1)
        commit_with(w, 1);
    else if (w->net.W == 2)
        commit_with(w, 2);
    else
        commit_with(w, w->net.W);
}

/* What the pool holds now, in bytes: the run's arrays, the partitions, the buffers. */
static size_t pool_bytes(const Pool *pool) {
    size_t held = held_bytes(pool->r, 0);
    for (int i = 0; i < pool->N; ++i) {
        const Worker *w = &pool->w[i];
        held += w->part.size * pool->S + vec_bytes(&w->nkeys) + vec_bytes(&w->nfrom) +
                vec_bytes(&w->nvia) +
                vec_bytes(&w->owner) + vec_bytes(&w->counts);
        for (int j = 0; j < pool->N; ++j)
            held += vec_bytes(&w->out[j].keys) + vec_bytes(&w->out[j].hash) +
                    vec_bytes(&w->out[j].from) + vec_bytes(&w->out[j].via) +
                    vec_bytes(&w->out[j].found);
    }
    return held;
}

/* Thread 0, after the insert phase: stop (limit, memory, failure), or give each
   partition's new states their indexes and make room for them.  0: go on. */
static int plan_commit(Pool *pool) {
    Run *r = pool->r;
    size_t fresh = 0, edges = 0;
    for (int j = 0; j < pool->N; ++j) {
        if (pool->w[j].failed || pool->w[j].ins_failed) { r->status = NOMEMORY; return 1; }
        if (pool->w[j].ins_over) { r->status = MEMORY; return 1; }
        pool->base[j] = r->states.len + fresh;
        fresh += pool->w[j].nkeys.len;
        edges += pool->w[j].owner.len;
    }
    if ((long long)(r->states.len + fresh) > r->max_states) { r->status = LIMIT; return 1; }
    if (r->max_bytes > 0) {
        size_t more = vec_growth(&r->states, r->states.len + fresh) +
                      (r->keep_parents ? 2 * vec_growth(&r->parents, r->parents.len + fresh) : 0) +
                      (r->keep_edges ? vec_growth(&r->targets, r->targets.len + edges) +
                                           vec_growth(&r->labels, r->labels.len + edges) +
                                           vec_growth(&r->offsets, pool->chunk_hi + 1) : 0);
        if (pool_bytes(pool) + more > (size_t)r->max_bytes) { r->status = MEMORY; return 1; }
    }
    if (vec_reserve(&r->states, r->states.len + fresh) < 0 ||
        (r->keep_parents && (vec_reserve(&r->parents, r->parents.len + fresh) < 0 ||
                             vec_reserve(&r->via, r->via.len + fresh) < 0)) ||
        (r->keep_edges && (vec_reserve(&r->targets, r->targets.len + edges) < 0 ||
                           vec_reserve(&r->labels, r->labels.len + edges) < 0 ||
                           vec_reserve(&r->offsets, pool->chunk_hi + 1) < 0))) {
        r->status = NOMEMORY;
        return 1;
    }
    pool->ebase[0] = r->targets.len;     /* where each thread's rows of edges go */
    for (int j = 0; j < pool->N; ++j) pool->ebase[j + 1] = pool->ebase[j] + pool->w[j].owner.len;
    return 0;
}

/* Thread 0, after the commit phase: the chunk's edges, dead states, fired transitions
   and new states join the run.  Nonzero: out of memory. */
static int join_chunk(Pool *pool) {
    Run *r = pool->r;
    size_t fresh = 0;
    for (int i = 0; i < pool->N; ++i) {
        Worker *w = &pool->w[i];
        if (w->failed) return -1;
        fresh += w->nkeys.len;
        r->n_edges += w->chunk_edges;
        for (size_t k = 0; k < w->dead.len; ++k)
            if (vec_push_u32(&r->dead, AT(w->dead, uint32_t, k)) < 0) return -1;
        for (size_t k = 0; k < w->newly.len; ++k) {
            uint32_t t = AT(w->newly, uint32_t, k);
            r->fired[t] = 1;
            w->chunk_fired[t] = 0;
        }
        w->newly.len = 0;
    }
    if (r->keep_edges) {    /* (the rows were written in the commit phase) */
        r->targets.len = r->labels.len = pool->ebase[pool->N];
        r->offsets.len = pool->chunk_hi;
    }
    r->states.len += fresh;
    if (r->keep_parents) r->parents.len = r->via.len = r->states.len;
    r->expanded = (long long)pool->chunk_hi;
    return 0;
}

/* Thread 0 between chunks: join the chunk just stored, check in now and then (with
   the GIL), then choose the next chunk, or set pool->stop when the run ends. */
static void next_chunk(Pool *pool) {
    Run *r = pool->r;
    if (pool->joined < pool->chunk_hi && join_chunk(pool) < 0) {
        r->status = NOMEMORY;
        pool->stop = 1;
        return;
    }
    pool->joined = pool->chunk_hi;
    size_t s = pool->chunk_hi;
    if (s >= pool->next_report) {
        pool->next_report = s + (size_t)r->progress_every;
        PyEval_RestoreThread(pool->saved);
        int stop = check_in(r);
        pool->saved = PyEval_SaveThread();
        if (stop) { pool->stop = 1; return; }
    }
    if (s >= r->states.len) { pool->stop = 1; return; }
    if (s >= pool->level_end) pool->level_end = r->states.len;
    pool->share = (size_t)-1;
    if (r->max_bytes > 0) {
        size_t held = pool_bytes(pool);
        pool->share = held < (size_t)r->max_bytes ? ((size_t)r->max_bytes - held) / (size_t)pool->N
                                                  : 0;
    }
    /* at most CHUNK_STATES a thread, within one level */
    size_t most = (size_t)CHUNK_STATES * (size_t)pool->N;
    pool->chunk_lo = s;
    pool->chunk_hi = pool->level_end - s < most ? pool->level_end : s + most;
}

static void worker_loop(Worker *w) {
    Pool *pool = w->pool;
    const int N = pool->N;
    for (;;) {
        if (w->id == 0) next_chunk(pool);
        barrier_wait(&pool->barrier);          /* A: the chunk is chosen */
        if (pool->stop) break;
        size_t lo = pool->chunk_lo, span = pool->chunk_hi - lo;
        expand_slice(w, lo + span * (size_t)w->id / (size_t)N,
                     lo + span * (size_t)(w->id + 1) / (size_t)N);
        barrier_wait(&pool->barrier);          /* B: every bucket is full */
        int broken = 0;
        for (int i = 0; i < N; ++i)
            broken |= pool->w[i].overflow >= 0 || pool->w[i].failed || pool->w[i].over;
        if (broken) {
            if (w->id == 0) {
                for (int i = 0; i < N; ++i)
                    if (pool->w[i].over) pool->r->status = MEMORY;
                for (int i = 0; i < N; ++i)
                    if (pool->w[i].failed) pool->r->status = NOMEMORY;
                for (int i = 0; i < N && pool->r->status == COMPLETE; ++i)
                    if (pool->w[i].overflow >= 0) {
                        pool->r->status = OVERFLOW;
                        pool->r->overflow_place = pool->w[i].overflow;
                        break;
                    }
            }
            break;
        }
        insert_buckets(w);
        barrier_wait(&pool->barrier);          /* C: every key is placed */
        if (w->id == 0) pool->stop = plan_commit(pool);
        barrier_wait(&pool->barrier);          /* D: the indexes are given */
        if (pool->stop) break;
        commit_chunk(w);
        barrier_wait(&pool->barrier);          /* E: the chunk is stored */
    }
}

static void *worker_main(void *arg) {
    worker_loop((Worker *)arg);
    return NULL;
}

static void free_worker(Worker *w, int N) {
    if (w->out)
        for (int j = 0; j < N; ++j) {
            free(w->out[j].keys.data); free(w->out[j].hash.data); free(w->out[j].from.data);
            free(w->out[j].via.data); free(w->out[j].found.data);
        }
    free(w->out); free(w->owner.data); free(w->counts.data); free(w->dead.data);
    free(w->newly.data); free(w->chunk_fired); free(w->part.slots); free(w->nkeys.data);
    free(w->nfrom.data); free(w->nvia.data);
    free(w->hi); free(w->lo); free(w->sym.rows); free(w->sym.order);
}

static void worker_vecs(Worker *w, int N, size_t KB) {
    for (int j = 0; j < N; ++j) {
        Bucket *b = &w->out[j];
        b->keys.item = KB;
        b->hash.item = sizeof(uint64_t);
        b->from.item = b->via.item = b->found.item = sizeof(uint32_t);
    }
    w->owner.item = w->counts.item = w->dead.item = w->newly.item = sizeof(uint32_t);
    w->nkeys.item = KB;
    w->nfrom.item = w->nvia.item = sizeof(uint32_t);
}

/* The run on N threads (the caller's among them, which holds the GIL on entry and
   on return).  Stubborn sets and goals are not explored here (explore runs them on
   one thread). */
static void run_threads(const Net *n, Run *r, int N) {
    const int W = n->W;
    Pool pool;
    memset(&pool, 0, sizeof pool);
    pool.net = n;
    pool.r = r;
    pool.N = N;
    pool.with_idx = r->keep_edges;
    pool.KB = sizeof(uint64_t) * (size_t)W;
    pool.S = pool.KB + (pool.with_idx ? 4 : 0);
    pool.level_end = 1;
    pool.next_report = (size_t)r->progress_every;
    Packed pk = {NULL, NULL, NULL, NULL, NULL, NULL};
    pool.pk = &pk;
    pool.w = calloc((size_t)N, sizeof(Worker));
    pool.base = calloc((size_t)N, sizeof(size_t));
    pool.ebase = calloc((size_t)N + 1, sizeof(size_t));
    pthread_t *tid = calloc((size_t)N, sizeof(pthread_t));
    int started = 0, ok = pool.w && pool.base && pool.ebase && tid && (W != 1 || pack_arcs(n, &pk) == 0);
    for (int i = 0; ok && i < N; ++i) {
        Worker *w = &pool.w[i];
        w->pool = &pool;
        w->id = i;
        w->net = *n;
        w->overflow = -1;
        w->out = calloc((size_t)N, sizeof(Bucket));
        w->chunk_fired = calloc((size_t)(n->n_trans > 0 ? n->n_trans : 1), 1);
        w->hi = calloc((size_t)(n->n_places > 0 ? n->n_places : 1), sizeof(int64_t));
        w->lo = malloc(sizeof(int64_t) * (size_t)(n->n_places > 0 ? n->n_places : 1));
        w->part.size = 1 << 10;
        w->part.slots = table_alloc(w->part.size * pool.S);
        if (!w->out || !w->chunk_fired || !w->hi || !w->lo || !w->part.slots) { ok = 0; break; }
        worker_vecs(w, N, pool.KB);
        for (Py_ssize_t p = 0; p < n->n_places; ++p) w->lo[p] = INT64_MAX;
        for (size_t j = 0; j < w->part.size; ++j)
            *(uint64_t *)(w->part.slots + j * pool.S) = NO_KEY;
        if (n->sym) {   /* canonical() writes the symmetry's scratch: one per thread */
            w->sym = *n->sym;
            w->sym.rows = malloc(sizeof(uint64_t) * (size_t)(n->sym->n * n->sym->k));
            w->sym.order = malloc(sizeof(Py_ssize_t) * (size_t)n->sym->n);
            if (!w->sym.rows || !w->sym.order) { ok = 0; break; }
            w->net.sym = &w->sym;
        }
    }
    if (ok) {   /* M0 goes into its partition, as state 0 */
        const uint64_t *k0 = (const uint64_t *)r->states.data;
        uint64_t h = key_hash(k0, W);
        Partition *pt = &pool.w[owner_of(h, N)].part;
        int hit;
        size_t slot = probe(pt, k0, h, pool.S, pool.KB, W, &hit);
        memcpy(pt->slots + slot * pool.S, k0, pool.KB);
        if (pool.with_idx) set_idx(pt->slots + slot * pool.S + pool.KB, 0);
        pt->used = 1;
        ok = barrier_init(&pool.barrier, (unsigned)N) == 0;
    }
    if (!ok) {
        r->status = NOMEMORY;
        goto done;
    }
    pool.saved = PyEval_SaveThread();
    for (started = 1; started < N; ++started)
        if (pthread_create(&tid[started], NULL, worker_main, &pool.w[started]) != 0) break;
    if (started < N) {
        /* fewer threads than asked: the ones started wait at the first barrier, for N;
           they are told to stop, and the barrier is lowered to let them go */
        r->status = NOMEMORY;
        pool.stop = 1;
        barrier_lower(&pool.barrier, (unsigned)started);
        barrier_wait(&pool.barrier);
        for (int i = 1; i < started; ++i) pthread_join(tid[i], NULL);
        PyEval_RestoreThread(pool.saved);
        barrier_destroy(&pool.barrier);
        goto done;
    }
    worker_loop(&pool.w[0]);
    for (int i = 1; i < N; ++i) pthread_join(tid[i], NULL);
    PyEval_RestoreThread(pool.saved);
    barrier_destroy(&pool.barrier);
    r->expanded = (long long)pool.joined;
    for (int i = 0; i < N; ++i) {
        for (Py_ssize_t p = 0; p < n->n_places; ++p) {
            if (pool.w[i].hi[p] > r->hi[p]) r->hi[p] = pool.w[i].hi[p];
            if (pool.w[i].lo[p] < r->lo[p]) r->lo[p] = pool.w[i].lo[p];
        }
        if (pool.w[i].best_total > r->best_total) r->best_total = pool.w[i].best_total;
    }
done:
    for (int i = 0; pool.w && i < N; ++i) free_worker(&pool.w[i], N);
    free(pool.w);
    free(pool.base);
    free(pool.ebase);
    free(tid);
    free_packed(&pk);
}
