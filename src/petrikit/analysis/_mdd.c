/*
 * Multi-valued decision diagrams for sets of markings, built by saturation.
 *
 * One place per level: level l (1..K, K at the top) holds the token count of one
 * place, and a node at level l has one child per count (its children are nodes of
 * level l - 1, or the terminal at level 0).  Node 0 is the empty set and node 1 the
 * terminal "one"; a node's children always have smaller ids than the node, because a
 * node is entered in the unique table only after its children are.  Diagrams are
 * quasi-reduced (no level is skipped) and canonical: trailing empty children are
 * trimmed and equal nodes are one node, so two sets are equal exactly when their ids
 * are.  Nodes are never freed: a forest lives as long as one analysis.
 *
 * A place/transition event acts on each level by itself (it is "Kronecker
 * consistent"): at a level it touches it needs pre <= i (and i < inh for an
 * inhibitor arc) and moves i to i - pre + post; the levels between the highest it
 * touches (top) and the lowest (bot) it leaves alone.  Saturation (Ciardo,
 * Marmorstein and Siminiceanu, 2001) fires every event whose top is level k to a
 * fixpoint in each node of level k after saturating the node's children, with
 * RecFire below it; local state spaces are found on the fly and a count above the
 * place's cap stops the run with status UNBOUNDED.
 *
 * Operation caches are lossy (a clash overwrites), which costs time, never an answer.
 * A run stops with status MEMORY at max_nodes, and polls a Python callback (which
 * keeps the caller's deadline and memory budget) every check_every new nodes; the
 * long operations release the GIL, so Ctrl-C reaches the caller's thread.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

enum { OK = 0, BUDGET = 1, MEMORY = 2, UNBOUNDED = 3, INTERRUPTED = 4, PYERROR = 5,
       NOMEMORY = 6 };
enum { OP_UNION = 1, OP_INTERSECT, OP_MINUS, OP_FIRE, OP_IMAGE, OP_ENABLED, OP_DISABLED,
       OP_LINEAR, OP_PREIMAGE };

typedef struct {
    int64_t op;     /* operation, with the event or the filter's generation */
    int64_t b;      /* second operand, or a partial sum */
    int32_t a;
    int32_t r;
} Entry;

typedef struct {
    int level;
    int32_t size, cap;
    int32_t *c;
} Temp;

typedef struct {
    PyObject_HEAD
    int K, E;
    int32_t *cap;                 /* per level: the most tokens allowed */
    int32_t *maxval;              /* per level: the largest count any node has */
    int32_t *ev_ptr, *ent_level, *ent_pre, *ent_post, *ent_inh;
    int32_t *top_ptr, *top_ev;    /* the events by their top level */
    int32_t *lvl, *sz;
    int64_t *off;
    int64_t n_nodes, cap_nodes;
    int32_t *kids;
    int64_t n_kids, cap_kids;
    int32_t *uniq;
    int64_t uniq_mask;
    Entry *cache;
    int64_t cache_mask;
    int64_t generation;
    int64_t *weight, *min_rest, *max_rest, bound;   /* the current linear filter */
    int64_t max_nodes, check_every, since_check, max_cache, cache_puts, work;
    int status, bad_level, bad_value;
    PyObject *check;
} Forest;

/* ------------------------------------------------------------------ hashing */

static inline uint64_t mix(uint64_t h) {
    h ^= h >> 33; h *= 0xff51afd7ed558ccdULL;
    h ^= h >> 33; h *= 0xc4ceb9fe1a85ec53ULL;
    h ^= h >> 33;
    return h;
}

static uint64_t hash_node(int level, const int32_t *c, int32_t n) {
    uint64_t h = mix((uint64_t)level * 0x9E3779B97F4A7C15ULL + (uint64_t)n);
    for (int32_t i = 0; i < n; ++i) h = mix(h ^ ((uint64_t)(uint32_t)c[i] + 0x9E37ULL * i));
    return h;
}

static inline uint64_t hash_op(int64_t op, int32_t a, int64_t b) {
    return mix((uint64_t)op * 0x9E3779B97F4A7C15ULL ^ mix((uint64_t)(uint32_t)a) ^
               ((uint64_t)b * 0xC2B2AE3D27D4EB4FULL));
}

static int poll(Forest *f);

/* A hit gives the result; a miss is counted as work, and every so much work the
   callback is polled (an operation can run long without making a node): then *r is
   -1 and the caller stops. */
static inline int cache_get(Forest *f, int64_t op, int32_t a, int64_t b, int32_t *r) {
    Entry *e = &f->cache[hash_op(op, a, b) & f->cache_mask];
    if (e->op == op && e->a == a && e->b == b) { *r = e->r; return 1; }
    if (++f->work >= ((int64_t)1 << 20)) {
        f->work = 0;
        if (f->status != OK || poll(f)) { *r = -1; return 1; }
    }
    return 0;
}

/* A lossy cache that thrashes makes the recursive operations recompute whole
   sub-diagrams, exponentially in the worst case: the cache doubles (keeping its
   entries) whenever it has taken twice its size in new entries, up to max_cache. */
static void grow_cache(Forest *f) {
    int64_t n = (f->cache_mask + 1) * 2;
    Entry *c = calloc((size_t)n, sizeof(Entry));
    if (!c) { f->max_cache = f->cache_mask + 1; return; }   /* keep the one we have */
    for (int64_t i = 0; i <= f->cache_mask; ++i) {
        Entry *e = &f->cache[i];
        if (e->op) c[hash_op(e->op, e->a, e->b) & (uint64_t)(n - 1)] = *e;
    }
    free(f->cache); f->cache = c; f->cache_mask = n - 1;
    f->cache_puts = 0;
}

static inline void cache_put(Forest *f, int64_t op, int32_t a, int64_t b, int32_t r) {
    Entry *e = &f->cache[hash_op(op, a, b) & f->cache_mask];
    e->op = op; e->a = a; e->b = b; e->r = r;
    if (++f->cache_puts > 2 * (f->cache_mask + 1) && f->cache_mask + 1 < f->max_cache)
        grow_cache(f);
}

/* ------------------------------------------------------------ run control */

static int fail(Forest *f, int status) {
    if (f->status == OK) f->status = status;
    return -1;
}

/* Poll the callback (with the GIL): nonzero means stop. */
static int poll(Forest *f) {
    f->since_check = 0;
    if (f->check == NULL || f->check == Py_None) return 0;
    PyGILState_STATE g = PyGILState_Ensure();
    int stop = 0;
    if (PyErr_CheckSignals() < 0) {
        PyErr_Clear();
        fail(f, INTERRUPTED); stop = 1;
    } else {
        PyObject *res = PyObject_CallFunction(f->check, "L", (long long)f->n_nodes);
        if (res == NULL) {
            if (PyErr_ExceptionMatches(PyExc_KeyboardInterrupt)) { PyErr_Clear(); fail(f, INTERRUPTED); }
            else { PyErr_Clear(); fail(f, PYERROR); }
            stop = 1;
        } else {
            int t = PyObject_IsTrue(res);
            Py_DECREF(res);
            if (t != 0) { fail(f, BUDGET); stop = 1; }
        }
    }
    PyGILState_Release(g);
    return stop;
}

/* ------------------------------------------------------------ nodes */

static int temp_set(Forest *f, Temp *t, int32_t j, int32_t v) {
    if (j >= t->cap) {
        int32_t n = t->cap ? t->cap : 4;
        while (n <= j) n *= 2;
        int32_t *c = realloc(t->c, sizeof(int32_t) * (size_t)n);
        if (!c) return fail(f, NOMEMORY);
        memset(c + t->cap, 0, sizeof(int32_t) * (size_t)(n - t->cap));
        t->c = c; t->cap = n;
    }
    t->c[j] = v;
    if (j >= t->size) t->size = j + 1;
    return 0;
}

static inline int32_t temp_get(const Temp *t, int32_t j) { return j < t->size ? t->c[j] : 0; }

static int grow_unique(Forest *f) {
    int64_t n = (f->uniq_mask + 1) * 2;
    int32_t *u = calloc((size_t)n, sizeof(int32_t));
    if (!u) return fail(f, NOMEMORY);
    for (int64_t id = 2; id < f->n_nodes; ++id) {
        uint64_t h = hash_node(f->lvl[id], f->kids + f->off[id], f->sz[id]) & (uint64_t)(n - 1);
        while (u[h]) h = (h + 1) & (uint64_t)(n - 1);
        u[h] = (int32_t)id;
    }
    free(f->uniq); f->uniq = u; f->uniq_mask = n - 1;
    return 0;
}

/* The canonical node for a temp (which is freed): 0 when it is empty. */
static int32_t check_in(Forest *f, Temp *t) {
    int32_t n = t->size;
    while (n > 0 && t->c[n - 1] == 0) --n;
    if (n == 0) { free(t->c); t->c = NULL; return 0; }
    uint64_t h = hash_node(t->level, t->c, n) & (uint64_t)f->uniq_mask;
    for (;;) {
        int32_t id = f->uniq[h];
        if (id == 0) break;
        if (f->lvl[id] == t->level && f->sz[id] == n &&
            memcmp(f->kids + f->off[id], t->c, sizeof(int32_t) * (size_t)n) == 0) {
            free(t->c); t->c = NULL;
            return id;
        }
        h = (h + 1) & (uint64_t)f->uniq_mask;
    }
    if (f->n_nodes >= f->max_nodes) { free(t->c); t->c = NULL; return fail(f, MEMORY); }
    if (++f->since_check >= f->check_every && poll(f)) { free(t->c); t->c = NULL; return -1; }
    if (f->n_nodes >= f->cap_nodes) {
        int64_t m = f->cap_nodes * 2;
        int32_t *l = realloc(f->lvl, sizeof(int32_t) * (size_t)m);
        if (l) f->lvl = l;
        int32_t *s = realloc(f->sz, sizeof(int32_t) * (size_t)m);
        if (s) f->sz = s;
        int64_t *o = realloc(f->off, sizeof(int64_t) * (size_t)m);
        if (o) f->off = o;
        if (!l || !s || !o) { free(t->c); t->c = NULL; return fail(f, NOMEMORY); }
        f->cap_nodes = m;
    }
    if (f->n_kids + n > f->cap_kids) {
        int64_t m = f->cap_kids * 2;
        while (f->n_kids + n > m) m *= 2;
        int32_t *k = realloc(f->kids, sizeof(int32_t) * (size_t)m);
        if (!k) { free(t->c); t->c = NULL; return fail(f, NOMEMORY); }
        f->kids = k; f->cap_kids = m;
    }
    int32_t id = (int32_t)f->n_nodes++;
    f->lvl[id] = t->level; f->sz[id] = n; f->off[id] = f->n_kids;
    memcpy(f->kids + f->n_kids, t->c, sizeof(int32_t) * (size_t)n);
    f->n_kids += n;
    if (n - 1 > f->maxval[t->level]) f->maxval[t->level] = n - 1;
    f->uniq[h] = id;
    free(t->c); t->c = NULL;
    if (2 * f->n_nodes > f->uniq_mask && grow_unique(f) < 0) return -1;
    return id;
}

#define KID(f, q, i) ((f)->kids[(f)->off[q] + (i)])

/* ------------------------------------------------------------ set operations */

static int32_t set_union(Forest *f, int32_t a, int32_t b) {
    if (a == 0) return b;
    if (b == 0 || a == b) return a;
    if (a > b) { int32_t x = a; a = b; b = x; }
    int32_t r;
    if (cache_get(f, OP_UNION, a, b, &r)) return r;
    int32_t na = f->sz[a], nb = f->sz[b], n = na > nb ? na : nb;
    Temp t = {f->lvl[a], 0, 0, NULL};
    for (int32_t i = 0; i < n; ++i) {
        int32_t x = i < na ? KID(f, a, i) : 0, y = i < nb ? KID(f, b, i) : 0;
        int32_t u = set_union(f, x, y);
        if (u < 0 || (u && temp_set(f, &t, i, u) < 0)) { free(t.c); return -1; }
    }
    r = check_in(f, &t);
    if (r >= 0) cache_put(f, OP_UNION, a, b, r);
    return r;
}

static int32_t set_intersect(Forest *f, int32_t a, int32_t b) {
    if (a == 0 || b == 0) return 0;
    if (a == b) return a;
    if (a > b) { int32_t x = a; a = b; b = x; }
    int32_t r;
    if (cache_get(f, OP_INTERSECT, a, b, &r)) return r;
    int32_t n = f->sz[a] < f->sz[b] ? f->sz[a] : f->sz[b];
    Temp t = {f->lvl[a], 0, 0, NULL};
    for (int32_t i = 0; i < n; ++i) {
        int32_t u = set_intersect(f, KID(f, a, i), KID(f, b, i));
        if (u < 0 || (u && temp_set(f, &t, i, u) < 0)) { free(t.c); return -1; }
    }
    r = check_in(f, &t);
    if (r >= 0) cache_put(f, OP_INTERSECT, a, b, r);
    return r;
}

static int32_t set_minus(Forest *f, int32_t a, int32_t b) {
    if (a == 0 || a == b) return 0;
    if (b == 0) return a;
    int32_t r;
    if (cache_get(f, OP_MINUS, a, b, &r)) return r;
    int32_t na = f->sz[a], nb = f->sz[b];
    Temp t = {f->lvl[a], 0, 0, NULL};
    for (int32_t i = 0; i < na; ++i) {
        int32_t x = KID(f, a, i);
        int32_t u = i < nb ? set_minus(f, x, KID(f, b, i)) : x;
        if (u < 0 || (u && temp_set(f, &t, i, u) < 0)) { free(t.c); return -1; }
    }
    r = check_in(f, &t);
    if (r >= 0) cache_put(f, OP_MINUS, a, b, r);
    return r;
}

/* ------------------------------------------------------------ events */

static inline int bot_of(const Forest *f, int e) { return f->ent_level[f->ev_ptr[e + 1] - 1]; }

/* The entry of event e at level l, from entry index ent on (entries run downwards):
   its pre, post and inh, and the entry index for the level below. */
static inline int local(const Forest *f, int e, int l, int ent, int32_t *pre, int32_t *post,
                        int32_t *inh) {
    if (ent < f->ev_ptr[e + 1] && f->ent_level[ent] == l) {
        *pre = f->ent_pre[ent]; *post = f->ent_post[ent]; *inh = f->ent_inh[ent];
        return ent + 1;
    }
    *pre = 0; *post = 0; *inh = 0;
    return ent;
}

static int saturate(Forest *f, Temp *s);

/* The successors by e of the markings of q (level l), saturated when `sat`;
   `backward` gives the predecessors instead. */
static int32_t fire(Forest *f, int e, int l, int32_t q, int ent, int sat, int backward) {
    if (l < bot_of(f, e)) return q;
    int64_t op = ((int64_t)e << 4) | (sat ? OP_FIRE : backward ? OP_PREIMAGE : OP_IMAGE);
    int32_t r;
    if (cache_get(f, op, q, 0, &r)) return r;
    int32_t pre, post, inh;
    int next = local(f, e, l, ent, &pre, &post, &inh);
    if (backward) { int32_t x = pre; pre = post; post = x; }
    Temp t = {l, 0, 0, NULL};
    int32_t n = f->sz[q];
    for (int32_t i = pre; i < n; ++i) {
        int32_t child = KID(f, q, i);
        if (!child) continue;
        if (!backward && inh && i >= inh) break;
        int32_t j = i - pre + post;
        if (backward && ((inh && j >= inh) || j > f->cap[l])) break;  /* no such marking */
        int32_t g = fire(f, e, l - 1, child, next, sat, backward);
        if (g < 0) { free(t.c); return -1; }
        if (!g) continue;
        if (j > f->cap[l]) {
            free(t.c);
            if (f->status == OK) { f->bad_level = l; f->bad_value = j; }
            return fail(f, UNBOUNDED);
        }
        int32_t u = set_union(f, g, temp_get(&t, j));
        if (u < 0 || temp_set(f, &t, j, u) < 0) { free(t.c); return -1; }
    }
    if (sat && t.size && saturate(f, &t) < 0) { free(t.c); return -1; }
    r = check_in(f, &t);
    if (r >= 0) cache_put(f, op, q, 0, r);
    return r;
}

/* Fire every event whose top is s's level to a fixpoint in s (its children are
   saturated, and unions of saturated sets are saturated). */
static int saturate(Forest *f, Temp *s) {
    int k = s->level, changed = 1;
    while (changed) {
        changed = 0;
        for (int32_t x = f->top_ptr[k]; x < f->top_ptr[k + 1]; ++x) {
            int e = f->top_ev[x], ent = f->ev_ptr[e];
            int32_t pre = f->ent_pre[ent], post = f->ent_post[ent], inh = f->ent_inh[ent];
            int again = 1;
            while (again) {
                again = 0;
                for (int32_t i = pre; i < s->size; ++i) {
                    int32_t child = s->c[i];
                    if (!child) continue;
                    if (inh && i >= inh) break;
                    int32_t g = fire(f, e, k - 1, child, ent + 1, 1, 0);
                    if (g < 0) return -1;
                    if (!g) continue;
                    int32_t j = i - pre + post;
                    if (j > f->cap[k]) {
                        if (f->status == OK) { f->bad_level = k; f->bad_value = j; }
                        return fail(f, UNBOUNDED);
                    }
                    int32_t cur = temp_get(s, j), u = set_union(f, g, cur);
                    if (u < 0) return -1;
                    if (u != cur) {
                        if (temp_set(f, s, j, u) < 0) return -1;
                        again = changed = 1;
                    }
                }
            }
        }
        if (f->top_ptr[k + 1] - f->top_ptr[k] <= 1) break;   /* one event: closed already */
    }
    return 0;
}

/* The markings of q (level l) that enable e (want = 1) or do not (want = 0). */
static int32_t enabled(Forest *f, int e, int l, int32_t q, int ent, int want) {
    if (l < bot_of(f, e)) return want ? q : 0;
    int64_t op = ((int64_t)e << 4) | (want ? OP_ENABLED : OP_DISABLED);
    int32_t r;
    if (cache_get(f, op, q, 0, &r)) return r;
    int32_t pre, post, inh;
    int touched = ent < f->ev_ptr[e + 1] && f->ent_level[ent] == l;
    int next = local(f, e, l, ent, &pre, &post, &inh);
    Temp t = {l, 0, 0, NULL};
    for (int32_t i = 0; i < f->sz[q]; ++i) {
        int32_t child = KID(f, q, i);
        if (!child) continue;
        int ok = !touched || (i >= pre && (!inh || i < inh));
        int32_t g = ok ? enabled(f, e, l - 1, child, next, want) : (want ? 0 : child);
        if (g < 0 || (g && temp_set(f, &t, i, g) < 0)) { free(t.c); return -1; }
    }
    r = check_in(f, &t);
    if (r >= 0) cache_put(f, op, q, 0, r);
    return r;
}

/* The markings of `within` from which a marking of `target` (a subset of within) can
   be reached: a backward fixpoint, chaining the events' predecessor images bottom-up
   (each event applied until it adds nothing before the next). */
static int32_t backward_reach(Forest *f, int32_t target, int32_t within) {
    int32_t b = target;
    int changed = 1;
    while (changed) {
        changed = 0;
        for (int32_t x = 0; x < f->E; ++x) {
            int e = f->top_ev[x];
            for (;;) {
                int32_t p = fire(f, e, f->K, b, f->ev_ptr[e], 0, 1);
                if (p < 0) return -1;
                p = set_intersect(f, p, within);
                if (p < 0) return -1;
                int32_t u = set_union(f, b, p);
                if (u < 0) return -1;
                if (u == b) break;
                b = u;
                changed = 1;
            }
        }
    }
    return b;
}

static inline int64_t sat_add(int64_t a, int64_t b) {
    int64_t r;
    if (__builtin_add_overflow(a, b, &r)) return a > 0 ? INT64_MAX / 4 : INT64_MIN / 4;
    return r;
}

/* The markings of q (level l) whose weighted sum, `partial` above, is at most bound. */
static int32_t linear(Forest *f, int l, int32_t q, int64_t partial) {
    if (q == 0) return 0;
    if (sat_add(partial, f->max_rest[l]) <= f->bound) return q;
    if (sat_add(partial, f->min_rest[l]) > f->bound) return 0;
    int64_t op = (f->generation << 4) | OP_LINEAR;
    int32_t r;
    if (cache_get(f, op, q, partial, &r)) return r;
    Temp t = {l, 0, 0, NULL};
    for (int32_t i = 0; i < f->sz[q]; ++i) {
        int32_t child = KID(f, q, i);
        if (!child) continue;
        int64_t term;
        if (__builtin_mul_overflow(f->weight[l], (int64_t)i, &term))
            term = f->weight[l] > 0 ? INT64_MAX / 4 : INT64_MIN / 4;
        int32_t g = linear(f, l - 1, child, sat_add(partial, term));
        if (g < 0 || (g && temp_set(f, &t, i, g) < 0)) { free(t.c); return -1; }
    }
    r = check_in(f, &t);
    if (r >= 0) cache_put(f, op, q, partial, r);
    return r;
}

/* ------------------------------------------------------------ Python type */

static void Forest_dealloc(Forest *f) {
    free(f->cap); free(f->maxval); free(f->ev_ptr); free(f->ent_level); free(f->ent_pre);
    free(f->ent_post); free(f->ent_inh); free(f->top_ptr); free(f->top_ev); free(f->lvl);
    free(f->sz); free(f->off); free(f->kids); free(f->uniq); free(f->cache);
    free(f->weight); free(f->min_rest); free(f->max_rest);
    Py_TYPE(f)->tp_free((PyObject *)f);
}

static int32_t *copy_ints(PyObject *o, Py_ssize_t *n) {
    Py_buffer v;
    if (PyObject_GetBuffer(o, &v, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) return NULL;
    if (v.itemsize != 4) {
        PyBuffer_Release(&v);
        PyErr_SetString(PyExc_TypeError, "expected an int32 array");
        return NULL;
    }
    *n = v.len / 4;
    int32_t *out = malloc(v.len ? (size_t)v.len : 4);
    if (out) memcpy(out, v.buf, (size_t)v.len);
    PyBuffer_Release(&v);
    if (!out) PyErr_NoMemory();
    return out;
}

static int Forest_init(Forest *f, PyObject *args, PyObject *kw) {
    static char *kwlist[] = {"cap", "ev_ptr", "ent_level", "ent_pre", "ent_post", "ent_inh",
                             "max_nodes", "max_cache", NULL};
    PyObject *o[6];
    long long max_nodes, max_cache = (long long)1 << 25;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "OOOOOOL|L", kwlist, &o[0], &o[1], &o[2], &o[3],
                                     &o[4], &o[5], &max_nodes, &max_cache))
        return -1;
    Py_ssize_t n_cap, n_ptr, n_ent, n;
    if (!(f->cap = copy_ints(o[0], &n_cap)) || !(f->ev_ptr = copy_ints(o[1], &n_ptr)) ||
        !(f->ent_level = copy_ints(o[2], &n_ent)) || !(f->ent_pre = copy_ints(o[3], &n)) ||
        !(f->ent_post = copy_ints(o[4], &n)) || !(f->ent_inh = copy_ints(o[5], &n)))
        return -1;
    f->K = (int)n_cap - 1;
    f->E = (int)n_ptr - 1;
    if (f->K < 1 || f->E < 0 || f->ev_ptr[f->E] != n_ent || max_nodes < 4 ||
        max_nodes > INT32_MAX) {
        PyErr_SetString(PyExc_ValueError, "bad forest description");
        return -1;
    }
    for (int e = 0; e < f->E; ++e) {
        if (f->ev_ptr[e + 1] <= f->ev_ptr[e]) {
            PyErr_SetString(PyExc_ValueError, "an event touches no level");
            return -1;
        }
        for (int32_t x = f->ev_ptr[e]; x < f->ev_ptr[e + 1]; ++x) {
            if (f->ent_level[x] < 1 || f->ent_level[x] > f->K ||
                (x > f->ev_ptr[e] && f->ent_level[x] >= f->ent_level[x - 1]) ||
                f->ent_pre[x] < 0 || f->ent_post[x] < 0 || f->ent_inh[x] < 0) {
                PyErr_SetString(PyExc_ValueError, "bad event entries");
                return -1;
            }
        }
    }
    f->top_ptr = calloc((size_t)f->K + 2, sizeof(int32_t));
    f->top_ev = malloc(sizeof(int32_t) * (size_t)(f->E + 1));
    f->maxval = calloc((size_t)f->K + 1, sizeof(int32_t));
    f->weight = calloc((size_t)f->K + 1, sizeof(int64_t));
    f->min_rest = calloc((size_t)f->K + 1, sizeof(int64_t));
    f->max_rest = calloc((size_t)f->K + 1, sizeof(int64_t));
    f->cap_nodes = 1 << 16; f->cap_kids = 1 << 18;
    f->lvl = malloc(sizeof(int32_t) * (size_t)f->cap_nodes);
    f->sz = malloc(sizeof(int32_t) * (size_t)f->cap_nodes);
    f->off = malloc(sizeof(int64_t) * (size_t)f->cap_nodes);
    f->kids = malloc(sizeof(int32_t) * (size_t)f->cap_kids);
    f->uniq_mask = (1 << 17) - 1;
    f->uniq = calloc((size_t)f->uniq_mask + 1, sizeof(int32_t));
    f->cache_mask = (1 << 16) - 1;
    if (max_cache < (1 << 16)) max_cache = 1 << 16;
    f->cache = calloc((size_t)f->cache_mask + 1, sizeof(Entry));
    if (!f->top_ptr || !f->top_ev || !f->maxval || !f->weight || !f->min_rest ||
        !f->max_rest || !f->lvl || !f->sz || !f->off || !f->kids || !f->uniq || !f->cache) {
        PyErr_NoMemory();
        return -1;
    }
    for (int e = 0; e < f->E; ++e) f->top_ptr[f->ent_level[f->ev_ptr[e]] + 1]++;
    for (int k = 0; k <= f->K; ++k) f->top_ptr[k + 1] += f->top_ptr[k];
    int32_t *fill = calloc((size_t)f->K + 1, sizeof(int32_t));
    if (!fill) { PyErr_NoMemory(); return -1; }
    for (int e = 0; e < f->E; ++e) {
        int k = f->ent_level[f->ev_ptr[e]];
        f->top_ev[f->top_ptr[k] + fill[k]++] = e;
    }
    free(fill);
    f->lvl[0] = f->lvl[1] = 0;
    f->sz[0] = f->sz[1] = 0;
    f->off[0] = f->off[1] = 0;
    f->n_nodes = 2;
    f->max_nodes = max_nodes;
    f->check_every = 1 << 16;
    f->max_cache = max_cache;
    return 0;
}

/* Reset the run state and take the callback for one operation. */
static void begin(Forest *f, PyObject *check) {
    f->status = OK; f->bad_level = 0; f->bad_value = 0; f->since_check = 0;
    f->check = check;
}

static PyObject *finish(Forest *f, int32_t r) {
    f->check = NULL;
    if (f->status == NOMEMORY) return PyErr_NoMemory();
    if (r < 0) return Py_BuildValue("(ii(ii))", f->status, -1, f->bad_level, f->bad_value);
    return Py_BuildValue("(ii(ii))", OK, r, 0, 0);
}

static int valid(Forest *f, long long q) {
    if (q < 0 || q >= f->n_nodes) {
        PyErr_Format(PyExc_ValueError, "no node %lld in this forest", q);
        return 0;
    }
    return 1;
}

/* A node id for a set of whole markings (the empty set, or a node of the top level);
   else a ValueError. */
static int whole(Forest *f, long long q) {
    if (!valid(f, q)) return 0;
    if (q == 1 || (q > 1 && f->lvl[q] != f->K)) {
        PyErr_SetString(PyExc_ValueError, "not a set of whole markings");
        return 0;
    }
    return 1;
}

static PyObject *Forest_generate(Forest *f, PyObject *args) {
    PyObject *initial, *check;
    if (!PyArg_ParseTuple(args, "OO", &initial, &check)) return NULL;
    Py_ssize_t n;
    int32_t *m0 = copy_ints(initial, &n);
    if (!m0) return NULL;
    if (n != f->K + 1) { free(m0); PyErr_SetString(PyExc_ValueError, "one count per level"); return NULL; }
    begin(f, check);
    int32_t q = 1;
    int reached = 0;
    Py_BEGIN_ALLOW_THREADS
    for (int l = 1; l <= f->K && q >= 0; ++l) {
        if (m0[l] < 0 || m0[l] > f->cap[l]) {
            f->bad_level = l; f->bad_value = m0[l]; q = fail(f, UNBOUNDED);
            break;
        }
        reached = l;
        Temp t = {l, 0, 0, NULL};
        if (temp_set(f, &t, m0[l], q) < 0 || saturate(f, &t) < 0) { free(t.c); q = -1; break; }
        q = check_in(f, &t);
    }
    Py_END_ALLOW_THREADS
    /* stopped: how far up the levels it had come, for a caller choosing between orders */
    if (q < 0 && f->status != UNBOUNDED) { f->bad_level = reached; f->bad_value = 0; }
    free(m0);
    return finish(f, q);
}

static PyObject *binary(Forest *f, PyObject *args, int op) {
    long long a, b;
    PyObject *check = Py_None;
    if (!PyArg_ParseTuple(args, "LL|O", &a, &b, &check) || !valid(f, a) || !valid(f, b)) return NULL;
    if (a > 1 && b > 1 && f->lvl[a] != f->lvl[b]) {
        PyErr_SetString(PyExc_ValueError, "the two sets are not on one level");
        return NULL;
    }
    begin(f, check);
    int32_t r;
    Py_BEGIN_ALLOW_THREADS
    r = op == OP_UNION ? set_union(f, (int32_t)a, (int32_t)b)
        : op == OP_INTERSECT ? set_intersect(f, (int32_t)a, (int32_t)b)
        : set_minus(f, (int32_t)a, (int32_t)b);
    Py_END_ALLOW_THREADS
    return finish(f, r);
}

static PyObject *Forest_union(Forest *f, PyObject *a) { return binary(f, a, OP_UNION); }
static PyObject *Forest_intersect(Forest *f, PyObject *a) { return binary(f, a, OP_INTERSECT); }
static PyObject *Forest_minus(Forest *f, PyObject *a) { return binary(f, a, OP_MINUS); }

static int top_of(Forest *f, long long q) { return q > 1 ? f->lvl[q] : 0; }

/* kind: 0 image, 1 enabled, 2 disabled, 3 preimage */
static PyObject *by_event(Forest *f, PyObject *args, int kind) {
    long long q;
    int e;
    PyObject *check = Py_None;
    if (!PyArg_ParseTuple(args, "Li|O", &q, &e, &check) || !whole(f, q)) return NULL;
    if (e < 0 || e >= f->E) { PyErr_Format(PyExc_ValueError, "no event %d", e); return NULL; }
    begin(f, check);
    int32_t r = 0;
    Py_BEGIN_ALLOW_THREADS
    if (q)
        r = kind == 0 ? fire(f, e, f->K, (int32_t)q, f->ev_ptr[e], 0, 0)
            : kind == 3 ? fire(f, e, f->K, (int32_t)q, f->ev_ptr[e], 0, 1)
            : enabled(f, e, f->K, (int32_t)q, f->ev_ptr[e], kind == 1);
    Py_END_ALLOW_THREADS
    (void)top_of;
    return finish(f, r);
}

static PyObject *Forest_image(Forest *f, PyObject *a) { return by_event(f, a, 0); }
static PyObject *Forest_preimage(Forest *f, PyObject *a) { return by_event(f, a, 3); }
static PyObject *Forest_enabled(Forest *f, PyObject *a) { return by_event(f, a, 1); }
static PyObject *Forest_disabled(Forest *f, PyObject *a) { return by_event(f, a, 2); }

/* The markings of `within` with a successor in q (EX q). */
static int32_t some_successor_in(Forest *f, int32_t q, int32_t within) {
    int32_t r = 0;
    for (int e = 0; e < f->E; ++e) {
        int32_t p = fire(f, e, f->K, q, f->ev_ptr[e], 0, 1);
        if (p < 0) return -1;
        r = set_union(f, r, p);
        if (r < 0) return -1;
    }
    return set_intersect(f, r, within);
}

/* The markings one firing leads to from q (every event's image, not saturated). */
static int32_t successors(Forest *f, int32_t q) {
    int32_t r = 0;
    for (int e = 0; e < f->E; ++e) {
        int32_t p = fire(f, e, f->K, q, f->ev_ptr[e], 0, 0);
        if (p < 0) return -1;
        r = set_union(f, r, p);
        if (r < 0) return -1;
    }
    return r;
}

static PyObject *Forest_post(Forest *f, PyObject *args) {
    long long q;
    PyObject *check = Py_None;
    if (!PyArg_ParseTuple(args, "L|O", &q, &check) || !whole(f, q)) return NULL;
    begin(f, check);
    int32_t r;
    Py_BEGIN_ALLOW_THREADS
    r = q ? successors(f, (int32_t)q) : 0;
    Py_END_ALLOW_THREADS
    return finish(f, r);
}

/* The first event (in index order) by which some marking of `within` leads into q, and
   those markings: (status, node, (event, 0)); event -1 when there is none. */
static PyObject *Forest_predecessor(Forest *f, PyObject *args) {
    long long q, within;
    PyObject *check = Py_None;
    if (!PyArg_ParseTuple(args, "LL|O", &q, &within, &check) || !whole(f, q) ||
        !whole(f, within))
        return NULL;
    begin(f, check);
    int32_t r = 0;
    int found = -1;
    Py_BEGIN_ALLOW_THREADS
    for (int e = 0; e < f->E && q && within && r == 0; ++e) {
        int32_t p = fire(f, e, f->K, (int32_t)q, f->ev_ptr[e], 0, 1);
        if (p >= 0) p = set_intersect(f, p, (int32_t)within);
        if (p < 0) { r = -1; break; }
        if (p) { r = p; found = e; }
    }
    Py_END_ALLOW_THREADS
    if (r < 0) return finish(f, r);
    return Py_BuildValue("(ii(ii))", OK, r, found, 0);
}

/* (q, within[, check]) -> op(q, within), or the empty set when q is empty. */
static PyObject *within_op(Forest *f, PyObject *args,
                           int32_t (*op)(Forest *, int32_t, int32_t)) {
    long long q, within;
    PyObject *check = Py_None;
    if (!PyArg_ParseTuple(args, "LL|O", &q, &within, &check) || !whole(f, q) ||
        !whole(f, within))
        return NULL;
    begin(f, check);
    int32_t r;
    Py_BEGIN_ALLOW_THREADS
    r = q ? op(f, (int32_t)q, (int32_t)within) : 0;
    Py_END_ALLOW_THREADS
    return finish(f, r);
}

static PyObject *Forest_ex(Forest *f, PyObject *a) { return within_op(f, a, some_successor_in); }
static PyObject *Forest_backward(Forest *f, PyObject *a) { return within_op(f, a, backward_reach); }

/* linear(q, weights (int64 per level), bound): the markings with sum w*m <= bound. */
static PyObject *Forest_linear(Forest *f, PyObject *args) {
    long long q, bound;
    Py_buffer w;
    PyObject *check = Py_None;
    if (!PyArg_ParseTuple(args, "Ly*L|O", &q, &w, &bound, &check)) return NULL;
    if (!valid(f, q) || w.len != (Py_ssize_t)sizeof(int64_t) * (f->K + 1)) {
        PyBuffer_Release(&w);
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "one int64 weight per level");
        return NULL;
    }
    memcpy(f->weight, w.buf, (size_t)w.len);
    PyBuffer_Release(&w);
    f->min_rest[0] = f->max_rest[0] = 0;
    for (int l = 1; l <= f->K; ++l) {
        int64_t term;
        if (__builtin_mul_overflow(f->weight[l], (int64_t)f->maxval[l], &term))
            term = f->weight[l] > 0 ? INT64_MAX / 4 : INT64_MIN / 4;
        f->min_rest[l] = sat_add(f->min_rest[l - 1], term < 0 ? term : 0);
        f->max_rest[l] = sat_add(f->max_rest[l - 1], term > 0 ? term : 0);
    }
    f->bound = bound;
    f->generation++;
    begin(f, check);
    int32_t r;
    Py_BEGIN_ALLOW_THREADS
    r = q > 1 ? linear(f, f->K, (int32_t)q, 0) : (int32_t)q;
    Py_END_ALLOW_THREADS
    return finish(f, r);
}

/* The levels' counts of one marking of q (the smallest at each level), or None. */
static PyObject *Forest_pick(Forest *f, PyObject *args) {
    long long q;
    if (!PyArg_ParseTuple(args, "L", &q) || !valid(f, q)) return NULL;
    if (q == 0) Py_RETURN_NONE;
    PyObject *out = PyList_New(0);
    while (out && q > 1) {
        int32_t i = 0;
        while (KID(f, q, i) == 0) ++i;
        PyObject *v = PyLong_FromLong(i);
        if (!v || PyList_Append(out, v) < 0) { Py_XDECREF(v); Py_DECREF(out); return NULL; }
        Py_DECREF(v);
        q = KID(f, q, i);
    }
    return out;   /* top level first */
}

/* The diagram of one marking (count per level, index 0 unused). */
static PyObject *Forest_single(Forest *f, PyObject *args) {
    PyObject *m;
    if (!PyArg_ParseTuple(args, "O", &m)) return NULL;
    Py_ssize_t n;
    int32_t *v = copy_ints(m, &n);
    if (!v) return NULL;
    if (n != f->K + 1) { free(v); PyErr_SetString(PyExc_ValueError, "one count per level"); return NULL; }
    begin(f, NULL);
    int32_t q = 1;
    for (int l = 1; l <= f->K && q >= 0; ++l) {
        if (v[l] < 0 || v[l] > f->cap[l]) { q = -2; break; }
        Temp t = {l, 0, 0, NULL};
        if (temp_set(f, &t, v[l], q) < 0) { free(t.c); q = -1; break; }
        q = check_in(f, &t);
    }
    free(v);
    if (q == -2) { PyErr_SetString(PyExc_ValueError, "a count out of range"); return NULL; }
    return finish(f, q);
}

/* Whether the marking (count per level, index 0 unused) is in q. */
static PyObject *Forest_contains(Forest *f, PyObject *args) {
    long long q;
    PyObject *m;
    if (!PyArg_ParseTuple(args, "LO", &q, &m) || !valid(f, q)) return NULL;
    Py_ssize_t n;
    int32_t *v = copy_ints(m, &n);
    if (!v) return NULL;
    if (n != f->K + 1) { free(v); PyErr_SetString(PyExc_ValueError, "one count per level"); return NULL; }
    for (int l = f->K; l >= 1 && q > 1; --l) {
        if (f->lvl[q] != l) { q = 0; break; }
        q = (v[l] >= 0 && v[l] < f->sz[q]) ? KID(f, q, v[l]) : 0;
    }
    free(v);
    return PyBool_FromLong(q == 1);
}

/* The node table (level, size, offset, children) as bytes, for counting. */
static PyObject *Forest_export(Forest *f, PyObject *noargs) {
    (void)noargs;
    return Py_BuildValue("(y#y#y#y#)", (const char *)f->lvl, (Py_ssize_t)(4 * f->n_nodes),
                         (const char *)f->sz, (Py_ssize_t)(4 * f->n_nodes),
                         (const char *)f->off, (Py_ssize_t)(8 * f->n_nodes),
                         (const char *)f->kids, (Py_ssize_t)(4 * f->n_kids));
}

static PyObject *Forest_nodes(Forest *f, void *closure) {
    (void)closure;
    return PyLong_FromLongLong(f->n_nodes - 2);
}

/* Keep only the diagram of `root`: the nodes under it get new ids (in the same order,
   so children still come before parents), the rest is freed, the unique table is
   rebuilt and the cache starts small again.  Every other node id is invalid after. */
static int32_t compact(Forest *f, int32_t root) {
    if (root <= 1) return root;
    int64_t n = f->n_nodes;
    int32_t *renamed = calloc((size_t)n, sizeof(int32_t));
    if (!renamed) return fail(f, NOMEMORY);
    renamed[root] = -1;                       /* marked; ids come below */
    for (int64_t id = root; id >= 2; --id) {
        if (!renamed[id]) continue;
        for (int32_t i = 0; i < f->sz[id]; ++i) {
            int32_t c = KID(f, id, i);
            if (c > 1) renamed[c] = -1;
        }
    }
    int64_t kept = 2, kids = 0;
    for (int64_t id = 2; id <= root; ++id)
        if (renamed[id]) { renamed[id] = (int32_t)kept++; kids += f->sz[id]; }
    renamed[0] = 0; renamed[1] = 1;
    int64_t cap_nodes = kept < 1024 ? 1024 : kept, cap_kids = kids < 4096 ? 4096 : kids;
    int32_t *lvl = malloc(sizeof(int32_t) * (size_t)cap_nodes);
    int32_t *sz = malloc(sizeof(int32_t) * (size_t)cap_nodes);
    int64_t *off = malloc(sizeof(int64_t) * (size_t)cap_nodes);
    int32_t *kid = malloc(sizeof(int32_t) * (size_t)cap_kids);
    int64_t mask = 1024;
    while (mask < 2 * kept) mask *= 2;
    int32_t *uniq = calloc((size_t)mask, sizeof(int32_t));
    Entry *cache = calloc((size_t)1 << 16, sizeof(Entry));
    if (!lvl || !sz || !off || !kid || !uniq || !cache) {
        free(renamed); free(lvl); free(sz); free(off); free(kid); free(uniq); free(cache);
        return fail(f, NOMEMORY);
    }
    lvl[0] = lvl[1] = 0; sz[0] = sz[1] = 0; off[0] = off[1] = 0;
    memset(f->maxval, 0, sizeof(int32_t) * (size_t)(f->K + 1));
    int64_t at = 0;
    for (int64_t id = 2; id <= root; ++id) {
        int32_t to = renamed[id];
        if (!to) continue;
        lvl[to] = f->lvl[id]; sz[to] = f->sz[id]; off[to] = at;
        for (int32_t i = 0; i < f->sz[id]; ++i) kid[at + i] = renamed[KID(f, id, i)];
        if (sz[to] - 1 > f->maxval[lvl[to]]) f->maxval[lvl[to]] = sz[to] - 1;
        uint64_t h = hash_node(lvl[to], kid + at, sz[to]) & (uint64_t)(mask - 1);
        while (uniq[h]) h = (h + 1) & (uint64_t)(mask - 1);
        uniq[h] = to;
        at += sz[to];
    }
    int32_t out = renamed[root];
    free(renamed);
    free(f->lvl); free(f->sz); free(f->off); free(f->kids); free(f->uniq); free(f->cache);
    f->lvl = lvl; f->sz = sz; f->off = off; f->kids = kid; f->uniq = uniq; f->cache = cache;
    f->n_nodes = kept; f->cap_nodes = cap_nodes; f->n_kids = kids; f->cap_kids = cap_kids;
    f->uniq_mask = mask - 1; f->cache_mask = (1 << 16) - 1; f->cache_puts = 0;
    return out;
}

static PyObject *Forest_compact(Forest *f, PyObject *args) {
    long long root;
    if (!PyArg_ParseTuple(args, "L", &root) || !valid(f, root)) return NULL;
    f->status = OK;
    int32_t out = compact(f, (int32_t)root);
    if (out < 0) return PyErr_NoMemory();
    return PyLong_FromLong(out);
}

static PyObject *Forest_limit(Forest *f, PyObject *args) {
    long long n;
    if (!PyArg_ParseTuple(args, "L", &n)) return NULL;
    if (n < 4 || n > INT32_MAX) {
        PyErr_SetString(PyExc_ValueError, "a node ceiling is between 4 and 2**31 - 1");
        return NULL;
    }
    f->max_nodes = n;
    Py_RETURN_NONE;
}

static PyObject *Forest_level(Forest *f, PyObject *args) {
    long long q;
    if (!PyArg_ParseTuple(args, "L", &q) || !valid(f, q)) return NULL;
    return PyLong_FromLong(f->lvl[q]);
}

static PyMethodDef Forest_methods[] = {
    {"generate", (PyCFunction)Forest_generate, METH_VARARGS,
     "generate(initial, check) -> (status, root, (level, count)): the reachable set; "
     "when it stops, level is the place past its cap (UNBOUNDED) or the level it was "
     "saturating."},
    {"union", (PyCFunction)Forest_union, METH_VARARGS, "union(a, b[, check])"},
    {"intersect", (PyCFunction)Forest_intersect, METH_VARARGS, "intersect(a, b[, check])"},
    {"minus", (PyCFunction)Forest_minus, METH_VARARGS, "minus(a, b[, check])"},
    {"image", (PyCFunction)Forest_image, METH_VARARGS, "image(q, event[, check])"},
    {"preimage", (PyCFunction)Forest_preimage, METH_VARARGS, "preimage(q, event[, check])"},
    {"enabled", (PyCFunction)Forest_enabled, METH_VARARGS, "enabled(q, event[, check])"},
    {"disabled", (PyCFunction)Forest_disabled, METH_VARARGS, "disabled(q, event[, check])"},
    {"post", (PyCFunction)Forest_post, METH_VARARGS,
     "post(q[, check]): the markings one firing leads to from q"},
    {"predecessor", (PyCFunction)Forest_predecessor, METH_VARARGS,
     "predecessor(q, within[, check]) -> (status, node, (event, 0))"},
    {"ex", (PyCFunction)Forest_ex, METH_VARARGS,
     "ex(q, within[, check]): the markings of within with a successor in q"},
    {"backward", (PyCFunction)Forest_backward, METH_VARARGS,
     "backward(target, within[, check]): the markings of within that reach target"},
    {"linear", (PyCFunction)Forest_linear, METH_VARARGS, "linear(q, weights, bound[, check])"},
    {"pick", (PyCFunction)Forest_pick, METH_VARARGS, "pick(q) -> counts, top level first"},
    {"contains", (PyCFunction)Forest_contains, METH_VARARGS, "contains(q, counts)"},
    {"single", (PyCFunction)Forest_single, METH_VARARGS,
     "single(counts) -> (status, node, _): the diagram of one marking"},
    {"export", (PyCFunction)Forest_export, METH_NOARGS, "export() -> (level, size, off, kids)"},
    {"level", (PyCFunction)Forest_level, METH_VARARGS, "level(q)"},
    {"limit", (PyCFunction)Forest_limit, METH_VARARGS, "limit(max_nodes): a new node ceiling"},
    {"compact", (PyCFunction)Forest_compact, METH_VARARGS,
     "compact(root) -> root: keep root's diagram only (every other node id is invalid)"},
    {NULL, NULL, 0, NULL}};

static PyGetSetDef Forest_getset[] = {
    {"nodes", (getter)Forest_nodes, NULL, "nodes made so far", NULL},
    {NULL, NULL, NULL, NULL, NULL}};

static PyTypeObject ForestType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "petrikit.analysis._mdd.Forest",
    .tp_basicsize = sizeof(Forest),
    .tp_dealloc = (destructor)Forest_dealloc,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "Decision diagrams over one net's places, built by saturation.",
    .tp_methods = Forest_methods,
    .tp_getset = Forest_getset,
    .tp_init = (initproc)Forest_init,
    .tp_new = PyType_GenericNew,
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_mdd",
                                    "Decision diagrams and saturation for petrikit.", -1,
                                    NULL, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__mdd(void) {
    if (PyType_Ready(&ForestType) < 0) return NULL;
    PyObject *m = PyModule_Create(&module);
    if (m == NULL) return NULL;
    Py_INCREF(&ForestType);
    if (PyModule_AddObject(m, "Forest", (PyObject *)&ForestType) < 0 ||
        PyModule_AddIntConstant(m, "OK", OK) < 0 ||
        PyModule_AddIntConstant(m, "BUDGET", BUDGET) < 0 ||
        PyModule_AddIntConstant(m, "MEMORY", MEMORY) < 0 ||
        PyModule_AddIntConstant(m, "UNBOUNDED", UNBOUNDED) < 0 ||
        PyModule_AddIntConstant(m, "INTERRUPTED", INTERRUPTED) < 0 ||
        PyModule_AddIntConstant(m, "PYERROR", PYERROR) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
