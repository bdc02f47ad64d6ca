/*
 * Breadth-first state-space exploration of place/transition nets.
 *
 * A marking is packed into W 64-bit words: each place owns a bit field
 * (fields never straddle words, and a one-word key leaves its top bit free).
 * Firing t adds a precomputed word delta to the packed key (kept sparse: only the
 * words t changes, so that a net of 100,000 places and transitions does not need a
 * 10^10-word table), which is exact
 * because enabling rules out borrows and the positive changes are checked
 * against their field's maximum first.  When a count would not fit, the kernel
 * stops with status OVERFLOW and names the place; the caller widens that field
 * and starts again ("promotion").
 *
 * States are kept in BFS order in one array (W words each).  Duplicates are
 * found with an open-addressing hash table.  For one-word keys (the common
 * case) the table holds the keys themselves, with the state index beside each
 * key only when edges or parents are kept, so a lookup touches one cache line;
 * the table slots of all successors of a state are prefetched before they are
 * probed.  Optionally the kernel keeps the edges (CSR: per state an offset,
 * per edge the target and the transition) and the BFS parent of every state.
 * No Python object is made per state.  Ctrl-C and a progress callback, checked
 * every so many states, stop it with what it has.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#ifdef __linux__
#include <sys/mman.h>
#endif

/* ------------------------------------------------------------ an owned buffer */

typedef struct {
    PyObject_HEAD
    void *data;
    Py_ssize_t size;
} Buffer;

static void Buffer_dealloc(Buffer *self) {
    free(self->data);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static int Buffer_getbuffer(Buffer *self, Py_buffer *view, int flags) {
    return PyBuffer_FillInfo(view, (PyObject *)self, self->data ? self->data : (void *)"",
                             self->size, 0, flags);
}

static PyBufferProcs Buffer_as_buffer = {(getbufferproc)Buffer_getbuffer, NULL};

static PyTypeObject BufferType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "petrikit.analysis._statespace.Buffer",
    .tp_basicsize = sizeof(Buffer),
    .tp_dealloc = (destructor)Buffer_dealloc,
    .tp_as_buffer = &Buffer_as_buffer,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "Memory filled by the explorer, exposed through the buffer protocol.",
};

static PyObject *wrap(void *data, Py_ssize_t size) {
    Buffer *b = PyObject_New(Buffer, &BufferType);
    if (!b) {
        free(data);
        return NULL;
    }
    b->data = data;
    b->size = size;
    return (PyObject *)b;
}

/* ------------------------------------------------------------ growable arrays */

typedef struct {
    unsigned char *data;
    size_t len, cap, item;
} vec;

static int vec_reserve(vec *v, size_t n) {
    if (n <= v->cap) return 0;
    size_t cap = v->cap ? v->cap : 1024;
    while (cap < n) cap += cap / 2 + 1;
    void *p = realloc(v->data, cap * v->item);
    if (!p) return -1;
    v->data = p;
    v->cap = cap;
    return 0;
}

#define AT(v, type, i) (((type *)(v).data)[i])

static int vec_push_u32(vec *v, uint32_t x) {
    if (vec_reserve(v, v->len + 1) < 0) return -1;
    AT(*v, uint32_t, v->len++) = x;
    return 0;
}

/* ------------------------------------------------------------ inputs */

typedef struct {
    Py_buffer view;
    const int64_t *data;
    Py_ssize_t len;
} ivec;

/* int64 and nothing else: 8-byte items are not enough (float64 is 8 bytes too) */
static int is_int64(const Py_buffer *view) {
    const char *f = view->format;
    if (f == NULL) return 0;
    if (*f == '@' || *f == '=' || *f == '<' || *f == '>' || *f == '!') ++f;
    return (f[0] == 'q' || f[0] == 'l') && f[1] == '\0' && view->itemsize == 8;
}

static int get_ivec(PyObject *obj, ivec *v, const char *name) {
    if (PyObject_GetBuffer(obj, &v->view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) return -1;
    if (v->view.ndim != 1 || !is_int64(&v->view)) {
        PyErr_Format(PyExc_TypeError, "%s must be a 1-D 64-bit integer array", name);
        PyBuffer_Release(&v->view);
        return -1;
    }
    v->data = (const int64_t *)v->view.buf;
    v->len = v->view.shape[0];
    return 0;
}

typedef struct {
    int W;
    Py_ssize_t n_trans, n_places;
    const int64_t *fword, *fshift, *fmax;
    const int64_t *in_ptr, *in_place, *in_w;
    const int64_t *up_ptr, *up_place, *up_val;
    const int64_t *d_ptr, *d_word;          /* per transition: the words it changes ... */
    const uint64_t *d_add;                  /* ... and what it adds to each (mod 2^64) */
    uint64_t *delta1;                       /* one-word keys: the whole delta of each t */
    const int64_t *h_ptr, *h_place, *h_w;   /* inhibitor arcs: enabled while count < w */
    /* stubborn sets (NULL: every enabled transition is fired): per place, the
       transitions taking from it (c_*) and those whose firing adds to it (i_*) */
    const int64_t *c_ptr, *c_tr, *i_ptr, *i_tr;
    const struct Goal *goal;                /* NULL: the sets keep every deadlock */
    const struct Sym *sym;                  /* NULL: every marking is its own class */
} Net;

/* A symmetry of the net: n blocks of k places each (block c holds the places of the
   c-th color of a sort used symmetrically), which a permutation of the colors moves
   as wholes.  Every stored marking is the least of its class: with SYM_PERMUTE the
   blocks sorted (every permutation of the colors), with SYM_ROTATE the least of the
   n rotations (the colors' cyclic order kept, as successor needs). */
typedef struct Sym {
    int kind;
    Py_ssize_t n, k;
    const int64_t *place;                   /* n * k place indexes, block by block */
    uint64_t *rows;                         /* scratch: n * k counts */
    Py_ssize_t *order;                      /* scratch: n block indexes */
} Sym;

enum { SYM_PERMUTE = 1, SYM_ROTATE = 2 };

/* A state formula that the stubborn sets are guided by (see goal_seeds), as a tree of
   nodes in array form: node 0 is the root, and a node's children come after it. */
typedef struct Goal {
    Py_ssize_t n_nodes;
    const int64_t *kind, *arg;              /* arg: a transition, or LEQ's bound */
    const int64_t *c_ptr, *child;           /* AND, OR: the children */
    const int64_t *t_ptr, *t_place, *t_coef;  /* LEQ: sum of coef * M(place) <= arg */
    const int64_t *s_ptr, *seed;            /* LEQ: the transitions that lower its sum */
} Goal;

enum { G_AND = 0, G_OR = 1, G_LEQ = 2, G_FIRE = 3, G_NOTFIRE = 4, G_DEAD = 5, G_ALIVE = 6,
       G_TRUE = 7, G_FALSE = 8, G_KINDS = 9 };

typedef struct {
    vec states, offsets, targets, labels, parents, via, dead;
    uint8_t *fired;
    int64_t *hi, *lo;            /* per place: most and fewest tokens in a stored state */
    uint64_t best_total;         /* most tokens in one stored state ... */
    int total_wrapped;           /* ... unless a sum could pass 2^64: Python sums then */
    long long n_edges, overflow_place, expanded, max_states, progress_every;
    long long max_bytes;         /* what the run may hold at its peak; 0: no ceiling */
    long long goal_at;           /* a stored state where the goal holds, or -1 */
    long long probed, probe_enabled, probe_kept;  /* a goal's first sets, measured */
    int status, keep_edges, keep_parents;
    PyObject *progress;
} Run;

enum { COMPLETE = 0, LIMIT = 1, OVERFLOW = 2, INTERRUPTED = 3, NOMEMORY = 4, PYERROR = 5,
       BUDGET = 6, MEMORY = 7, GOAL = 8, UNREDUCED = 9 };

/* A goal's stubborn sets are measured on the first PROBE_STATES states: when they
   keep nearly every enabled transition there, the guided run stops (UNREDUCED), for
   it would cost more per state than the plain exploration and save nothing. */
#define PROBE_STATES 4096

/* A vector's growth, in bytes, if it must hold n items (vec_reserve's rule). */
static size_t vec_growth(const vec *v, size_t n) {
    if (n <= v->cap) return 0;
    size_t cap = v->cap ? v->cap : 1024;
    while (cap < n) cap += cap / 2 + 1;
    return (cap - v->cap) * v->item;
}

static size_t vec_bytes(const vec *v) { return v->cap * v->item; }

/* What the run holds now: its growable arrays and the hash table. */
static size_t held_bytes(const Run *r, size_t table_bytes) {
    return vec_bytes(&r->states) + vec_bytes(&r->offsets) + vec_bytes(&r->targets) +
           vec_bytes(&r->labels) + vec_bytes(&r->parents) + vec_bytes(&r->via) +
           vec_bytes(&r->dead) + table_bytes;
}

/* Would the run pass its memory ceiling by storing one more state (and growing what
   that needs: the state array, the parents, the hash table, which is doubled while
   the old one is still held)?  Checked where the state limit is: a run that stops
   here is a run cut short by max_states, with reason "memory". */
static int over_memory(const Run *r, size_t table_bytes, int table_doubles) {
    if (r->max_bytes <= 0) return 0;
    size_t held = held_bytes(r, table_bytes);
    size_t more = vec_growth(&r->states, r->states.len + 1) +
                  (r->keep_parents ? vec_growth(&r->parents, r->parents.len + 1) +
                                     vec_growth(&r->via, r->via.len + 1) : 0) +
                  (table_doubles ? 2 * table_bytes : 0);
    return held + more > (size_t)r->max_bytes;
}

/* Would reserving room for m more edges pass the ceiling? */
static int edges_over_memory(const Run *r, size_t table_bytes, size_t m) {
    if (r->max_bytes <= 0 || !r->keep_edges) return 0;
    size_t held = held_bytes(r, table_bytes);
    size_t more = vec_growth(&r->targets, r->targets.len + m) +
                  vec_growth(&r->labels, r->labels.len + m) +
                  vec_growth(&r->offsets, r->offsets.len + 2);
    return held + more > (size_t)r->max_bytes;
}

/* Memory for a hash table.  A large one is probed at random, so that with 4 kB pages
   nearly every probe also misses the TLB: on Linux it asks for transparent huge
   pages (where they are enabled only on request, as by default).  free() frees it. */
#define HUGE_PAGE ((size_t)2 << 20)

static void *table_alloc(size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (bytes >= 2 * HUGE_PAGE) {
        void *p = NULL;
        if (posix_memalign(&p, HUGE_PAGE, bytes) != 0) return NULL;
        madvise(p, bytes, MADV_HUGEPAGE);   /* (advice: refused, it changes nothing) */
        return p;
    }
#endif
    return malloc(bytes);
}

static inline uint64_t mix(uint64_t h) {
    h ^= h >> 33;
    h *= 0xff51afd7ed558ccdULL;
    h ^= h >> 33;
    h *= 0xc4ceb9fe1a85ec53ULL;
    h ^= h >> 33;
    return h;
}

static inline uint64_t hash_key(const uint64_t *k, int w) {
    uint64_t h = 0x9E3779B97F4A7C15ULL;
    for (int i = 0; i < w; ++i) h = mix(h ^ k[i]) + (uint64_t)i;
    return h;
}

/* Key words a multi-word exploration copies between two check-ins within a state
   (about 32 MB, some milliseconds). */
#define WORK_PER_CHECK ((size_t)1 << 22)

/* Ctrl-C and the check-in callback; returns nonzero to stop.  The callback reports
   progress and polls the caller's budget: a true result stops with status BUDGET. */
static int check_in(Run *r) {
    if (PyErr_CheckSignals() < 0) {
        PyErr_Clear();
        r->status = INTERRUPTED;
        return 1;
    }
    if (r->progress != Py_None) {
        PyObject *res = PyObject_CallFunction(r->progress, "nL", (Py_ssize_t)r->states.len,
                                              r->n_edges);
        if (!res) {
            if (PyErr_ExceptionMatches(PyExc_KeyboardInterrupt)) {
                PyErr_Clear();
                r->status = INTERRUPTED;
            } else {
                r->status = PYERROR;
            }
            return 1;
        }
        int stop = PyObject_IsTrue(res);
        Py_DECREF(res);
        if (stop < 0) {
            r->status = PYERROR;
            return 1;
        }
        if (stop) {
            r->status = BUDGET;
            return 1;
        }
    }
    return 0;
}

/* Stop before state s is fully expanded: it counts as not expanded, and the edges
   recorded for it so far are dropped (the row of an unexpanded state is empty). */
static void unexpand(Run *r, size_t s) {
    r->expanded = (long long)s;
    if (!r->keep_edges) return;
    r->n_edges = AT(r->offsets, int64_t, s);
    r->targets.len = (size_t)r->n_edges;
    r->labels.len = (size_t)r->n_edges;
}

/* Record a new state's parent; 0 on success. */
static int note_parent(Run *r, size_t s, Py_ssize_t t) {
    if (!r->keep_parents) return 0;
    if (vec_push_u32(&r->parents, (uint32_t)s) < 0 || vec_push_u32(&r->via, (uint32_t)t) < 0)
        return -1;
    return 0;
}

static int note_edge(Run *r, uint32_t target, Py_ssize_t t) {
    r->fired[t] = 1;
    r->n_edges++;
    if (!r->keep_edges) return 0;
    if (vec_push_u32(&r->targets, target) < 0 || vec_push_u32(&r->labels, (uint32_t)t) < 0)
        return -1;
    return 0;
}

/* Before expanding state s: check in now and then, and open its row of edges.
   Returns nonzero to stop (interrupted, callback error, or out of memory). */
static int begin_state(Run *r, size_t s, size_t *next_report) {
    if (s >= *next_report) {
        *next_report += (size_t)r->progress_every;
        if (check_in(r)) return 1;
    }
    if (r->keep_edges) {
        if (vec_reserve(&r->offsets, s + 1) < 0) {
            r->status = NOMEMORY;
            return 1;
        }
        AT(r->offsets, int64_t, s) = r->n_edges;
        r->offsets.len = s + 1;
    }
    return 0;
}

/* Place p's count in the packed key. */
static inline uint64_t field_of(const Net *n, const uint64_t *key, int64_t p) {
    return (key[n->fword[p]] >> n->fshift[p]) & (uint64_t)n->fmax[p];
}

static inline int enabled_in(const Net *n, const uint64_t *key, Py_ssize_t t) {
    for (int64_t a = n->in_ptr[t]; a < n->in_ptr[t + 1]; ++a) {
        int64_t p = n->in_place[a];
        uint64_t c = field_of(n, key, p);
        if (c < (uint64_t)n->in_w[a]) return 0;
    }
    for (int64_t h = n->h_ptr[t]; h < n->h_ptr[t + 1]; ++h) {
        int64_t p = n->h_place[h];
        uint64_t c = field_of(n, key, p);
        if (c >= (uint64_t)n->h_w[h]) return 0;
    }
    return 1;
}

static inline int64_t overflows(const Net *n, const uint64_t *key, Py_ssize_t t) {
    for (int64_t a = n->up_ptr[t]; a < n->up_ptr[t + 1]; ++a) {
        int64_t p = n->up_place[a];
        uint64_t c = field_of(n, key, p);
        if (c + (uint64_t)n->up_val[a] > (uint64_t)n->fmax[p]) return p;
    }
    return -1;
}


/* ------------------------------------------------------------ symmetry */

static inline void set_field(const Net *n, uint64_t *key, int64_t p, uint64_t v) {
    uint64_t mask = (uint64_t)n->fmax[p] << n->fshift[p];
    key[n->fword[p]] = (key[n->fword[p]] & ~mask) | (v << n->fshift[p]);
}

static inline int row_cmp(const uint64_t *a, const uint64_t *b, Py_ssize_t k) {
    for (Py_ssize_t j = 0; j < k; ++j)
        if (a[j] != b[j]) return a[j] < b[j] ? -1 : 1;
    return 0;
}

/* The key made the least of its class (see Sym), in place. */
static void canonical(const Net *n, uint64_t *key) {
    const Sym *y = n->sym;
    const Py_ssize_t N = y->n, K = y->k;
    for (Py_ssize_t i = 0; i < N * K; ++i) y->rows[i] = field_of(n, key, y->place[i]);
    if (y->kind == SYM_PERMUTE) {
        /* insertion sort of the block indexes by their rows (N is small) */
        for (Py_ssize_t i = 0; i < N; ++i) {
            Py_ssize_t b = i, j = i;
            while (j > 0 && row_cmp(y->rows + y->order[j - 1] * K, y->rows + b * K, K) > 0) {
                y->order[j] = y->order[j - 1];
                --j;
            }
            y->order[j] = b;
        }
    } else {
        Py_ssize_t best = 0;
        for (Py_ssize_t r = 1; r < N; ++r) {
            int c = 0;
            for (Py_ssize_t i = 0; i < N && !c; ++i)
                c = row_cmp(y->rows + ((i + r) % N) * K, y->rows + ((i + best) % N) * K, K);
            if (c < 0) best = r;
        }
        for (Py_ssize_t i = 0; i < N; ++i) y->order[i] = (i + best) % N;
    }
    for (Py_ssize_t i = 0; i < N; ++i)
        for (Py_ssize_t j = 0; j < K; ++j)
            set_field(n, key, y->place[i * K + j], y->rows[y->order[i] * K + j]);
}

static inline uint64_t canonical1(const Net *n, uint64_t key) {
    canonical(n, &key);
    return key;
}

/* The closure of the len transitions in out (stamped in mark), for nets without
   inhibitor arcs (Valmari): "an enabled member brings every transition that takes from
   one of its input places" and "a disabled member brings every transition that adds to
   one input place it lacks tokens in".  Transitions outside the set can then neither
   disable a member nor enable a disabled one, so a sequence of them followed by a
   member can fire that member first, to the same marking.  Returns the set's size. */
static Py_ssize_t closure(const Net *n, const uint64_t *key, uint32_t *mark, uint32_t stamp,
                          Py_ssize_t *out, Py_ssize_t len) {
    Py_ssize_t head = 0;
    while (head < len) {
        Py_ssize_t t = out[head++];
        int64_t lacking = -1;
        for (int64_t a = n->in_ptr[t]; a < n->in_ptr[t + 1]; ++a) {
            int64_t p = n->in_place[a];
            uint64_t c = field_of(n, key, p);
            if (c < (uint64_t)n->in_w[a]) { lacking = p; break; }
        }
        /* each place's list is added once per set (marks after the transitions':
           "its takers are in", then "what adds to it is in") */
        if (lacking < 0) {
            for (int64_t a = n->in_ptr[t]; a < n->in_ptr[t + 1]; ++a) {
                int64_t p = n->in_place[a];
                if (mark[n->n_trans + p] == stamp) continue;
                mark[n->n_trans + p] = stamp;
                for (int64_t k = n->c_ptr[p]; k < n->c_ptr[p + 1]; ++k) {
                    int64_t u = n->c_tr[k];
                    if (mark[u] != stamp) { mark[u] = stamp; out[len++] = u; }
                }
            }
        } else if (mark[n->n_trans + n->n_places + lacking] != stamp) {
            mark[n->n_trans + n->n_places + lacking] = stamp;
            for (int64_t k = n->i_ptr[lacking]; k < n->i_ptr[lacking + 1]; ++k) {
                int64_t u = n->i_tr[k];
                if (mark[u] != stamp) { mark[u] = stamp; out[len++] = u; }
            }
        }
    }
    return len;
}

static inline void add_member(uint32_t *mark, uint32_t stamp, Py_ssize_t *out,
                              Py_ssize_t *len, Py_ssize_t t) {
    if (mark[t] != stamp) { mark[t] = stamp; out[(*len)++] = t; }
}

/* The goal's node i in the state key: 1 true, 0 false, -1 when a sum passes 2^63 (the
   state is then expanded in full). */
static int goal_value(const Net *n, const uint64_t *key, int64_t i) {
    const Goal *g = n->goal;
    switch (g->kind[i]) {
    case G_AND: case G_OR: {
        int want = g->kind[i] == G_OR, unknown = 0;
        for (int64_t c = g->c_ptr[i]; c < g->c_ptr[i + 1]; ++c) {
            int v = goal_value(n, key, g->child[c]);
            if (v == want) return want;
            if (v < 0) unknown = 1;
        }
        return unknown ? -1 : !want;
    }
    case G_LEQ: {
        int64_t sum = 0;
        for (int64_t k = g->t_ptr[i]; k < g->t_ptr[i + 1]; ++k) {
            int64_t p = g->t_place[k], term;
            int64_t c = (int64_t)field_of(n, key, p);
            if (__builtin_mul_overflow(c, g->t_coef[k], &term) ||
                __builtin_add_overflow(sum, term, &sum))
                return -1;
        }
        return sum <= g->arg[i];
    }
    case G_FIRE: return enabled_in(n, key, g->arg[i]);
    case G_NOTFIRE: return !enabled_in(n, key, g->arg[i]);
    case G_DEAD: case G_ALIVE: {
        int any = 0;
        for (Py_ssize_t t = 0; t < n->n_trans && !any; ++t) any = enabled_in(n, key, t);
        return g->kind[i] == G_ALIVE ? any : !any;
    }
    case G_TRUE: return 1;
    default: return 0;
    }
}

/* For node i, false in key: transitions of which every firing sequence that makes it
   true fires one (an "up set", Kristensen, Schmidt and Valmari 2006).  A false
   conjunction needs one false conjunct made true, a false disjunction any disjunct;
   a sum above its bound must be lowered; a disabled transition is its own seed (the
   closure brings what adds to a place it lacks); an enabled one must fire or lose a
   token of an input place, so it is its own seed too (the closure brings the
   transitions taking from its input places); a live state must disable one enabled
   transition. */
static void goal_seeds(const Net *n, const uint64_t *key, int64_t i, uint32_t *mark,
                       uint32_t stamp, Py_ssize_t *out, Py_ssize_t *len) {
    const Goal *g = n->goal;
    switch (g->kind[i]) {
    case G_AND:
        for (int64_t c = g->c_ptr[i]; c < g->c_ptr[i + 1]; ++c)
            if (goal_value(n, key, g->child[c]) == 0) {
                goal_seeds(n, key, g->child[c], mark, stamp, out, len);
                return;
            }
        return;
    case G_OR:
        for (int64_t c = g->c_ptr[i]; c < g->c_ptr[i + 1]; ++c)
            goal_seeds(n, key, g->child[c], mark, stamp, out, len);
        return;
    case G_LEQ:
        for (int64_t k = g->s_ptr[i]; k < g->s_ptr[i + 1]; ++k)
            add_member(mark, stamp, out, len, g->seed[k]);
        return;
    case G_FIRE: case G_NOTFIRE:
        add_member(mark, stamp, out, len, g->arg[i]);
        return;
    case G_DEAD:
        for (Py_ssize_t t = 0; t < n->n_trans; ++t)
            if (enabled_in(n, key, t)) { add_member(mark, stamp, out, len, t); return; }
        return;
    default:        /* ALIVE false: a dead state; FALSE: never true */
        return;
    }
}

enum { GOAL_HOLDS = -2 };

/* A stubborn set of the state key, written to out (members are stamped in mark);
   returns its size, 0 when no transition is enabled.  Without a goal it starts from
   the first enabled transition: firing only its enabled members keeps every
   reachable dead marking, and leaves a state dead exactly when it is.  With a goal it
   starts from the goal's up set, and then every firing sequence to a state where the
   goal holds starts, after reordering, with an enabled member: the reduced space
   reaches the goal exactly when the whole space does, with no cycle proviso (the
   argument shortens the sequence at each step).  Returns GOAL_HOLDS where the goal
   holds, and every transition where it cannot be told. */
static Py_ssize_t stubborn(const Net *n, const uint64_t *key, uint32_t *mark,
                           uint32_t stamp, Py_ssize_t *out) {
    Py_ssize_t len = 0;
    if (n->goal) {
        int v = goal_value(n, key, 0);
        if (v == 1) return GOAL_HOLDS;
        if (v < 0) {
            for (Py_ssize_t t = 0; t < n->n_trans; ++t) out[t] = t;
            return n->n_trans;
        }
        goal_seeds(n, key, 0, mark, stamp, out, &len);
        return closure(n, key, mark, stamp, out, len);
    }
    for (Py_ssize_t t = 0; t < n->n_trans; ++t)
        if (enabled_in(n, key, t)) { add_member(mark, stamp, out, &len, t); break; }
    if (len == 0) return 0;
    return closure(n, key, mark, stamp, out, len);
}

/* A stored state's stubborn set: a state where the goal holds is noted (the run stops
   before the next state) and gets no successors. */
static Py_ssize_t stubborn_of(const Net *n, Run *r, size_t s, const uint64_t *key,
                              uint32_t *mark, uint32_t stamp, Py_ssize_t *out) {
    Py_ssize_t len = stubborn(n, key, mark, stamp, out);
    if (len == GOAL_HOLDS) {
        if (r->goal_at < 0) r->goal_at = (long long)s;
        return 0;
    }
    if (n->goal && r->probed < PROBE_STATES) {
        for (Py_ssize_t t = 0; t < n->n_trans; ++t) r->probe_enabled += enabled_in(n, key, t);
        for (Py_ssize_t i = 0; i < len; ++i) r->probe_kept += enabled_in(n, key, out[i]);
        r->probed++;
    }
    return len;
}

/* Before the next state: has a guided run found its goal, or has its probe shown no
   gain (see PROBE_STATES)?  Then the run's status says which. */
static inline int goal_done(const Net *n, Run *r) {
    if (!n->goal) return 0;
    if (r->goal_at >= 0) r->status = GOAL;
    else if (r->probed == PROBE_STATES && r->probe_kept * 100 >= r->probe_enabled * 95)
        r->status = UNREDUCED;
    else return 0;
    return 1;
}

/* The stamps stubborn() keeps: one per transition, then two per place. */
#define MARKS(n) ((size_t)((n)->n_trans + 2 * (n)->n_places + 1))

/* The next stamp for stubborn(), clearing the marks when the counter wraps. */
static inline uint32_t next_stamp(uint32_t *stamp, uint32_t *mark, Py_ssize_t n_marks) {
    if (++*stamp == 0) {
        memset(mark, 0, sizeof(uint32_t) * (size_t)n_marks);
        *stamp = 1;
    }
    return *stamp;
}

/* Bound statistics of a newly stored state, kept as the exploration goes, so that
   nobody has to unpack the states afterwards. */
static inline void note_state(Run *r, const Net *n, const uint64_t *key) {
    uint64_t total = 0;    /* exact: the fields' maxima sum below 2^64 (else not kept) */
    for (Py_ssize_t p = 0; p < n->n_places; ++p) {
        int64_t c = (int64_t)field_of(n, key, p);
        total += (uint64_t)c;
        if (c > r->hi[p]) r->hi[p] = c;
        if (c < r->lo[p]) r->lo[p] = c;
    }
    if (total > r->best_total) r->best_total = total;
}

/* ------------------------------------------------------------ one-word keys */

#define NO_KEY 0xFFFFFFFFFFFFFFFFULL

/* One-word keys compare fields in place: with the field's mask and the arc weight
   shifted to its position, "count >= w" is one AND and one comparison, and
   "count + d overflows" is one AND, one addition and one comparison. */
typedef struct {
    uint64_t *in_mask, *in_need, *up_mask, *up_add, *h_mask, *h_need;
} Packed;

static int pack_arcs(const Net *n, Packed *k) {
    int64_t n_in = n->in_ptr[n->n_trans], n_up = n->up_ptr[n->n_trans];
    k->in_mask = malloc(sizeof(uint64_t) * (size_t)(n_in + 1));
    k->in_need = malloc(sizeof(uint64_t) * (size_t)(n_in + 1));
    k->up_mask = malloc(sizeof(uint64_t) * (size_t)(n_up + 1));
    k->up_add = malloc(sizeof(uint64_t) * (size_t)(n_up + 1));
    int64_t n_h = n->h_ptr[n->n_trans];
    k->h_mask = malloc(sizeof(uint64_t) * (size_t)(n_h + 1));
    k->h_need = malloc(sizeof(uint64_t) * (size_t)(n_h + 1));
    if (!k->in_mask || !k->in_need || !k->up_mask || !k->up_add || !k->h_mask || !k->h_need)
        return -1;
    for (int64_t h = 0; h < n_h; ++h) {
        int64_t p = n->h_place[h];
        k->h_mask[h] = (uint64_t)n->fmax[p] << n->fshift[p];
        /* a weight beyond the field is never reached: a need above the mask never holds */
        k->h_need[h] = (uint64_t)n->h_w[h] > (uint64_t)n->fmax[p]
                           ? k->h_mask[h] + 1 : (uint64_t)n->h_w[h] << n->fshift[p];
    }
    for (int64_t a = 0; a < n_in; ++a) {
        int64_t p = n->in_place[a];
        k->in_mask[a] = (uint64_t)n->fmax[p] << n->fshift[p];
        /* a weight beyond the field can never be met: it is kept as a need above the mask */
        k->in_need[a] = (uint64_t)n->in_w[a] > (uint64_t)n->fmax[p]
                            ? k->in_mask[a] + 1 : (uint64_t)n->in_w[a] << n->fshift[p];
    }
    for (int64_t a = 0; a < n_up; ++a) {
        int64_t p = n->up_place[a];
        k->up_mask[a] = (uint64_t)n->fmax[p] << n->fshift[p];
        k->up_add[a] = (uint64_t)n->up_val[a] > (uint64_t)n->fmax[p]
                           ? k->up_mask[a] + 1 : (uint64_t)n->up_val[a] << n->fshift[p];
    }
    return 0;
}

static void free_packed(Packed *k) {
    free(k->in_mask); free(k->in_need); free(k->up_mask); free(k->up_add);
    free(k->h_mask); free(k->h_need);
}

/* The successors of one packed state, their hashes, and a prefetch of each one's table
   slot; returns how many, or -1 after an overflow (the place is in *overflow). */
static inline Py_ssize_t expand_one_word(const Net *n, const Packed *k, uint64_t key,
                                         uint64_t *succ, uint64_t *hv, Py_ssize_t *tr,
                                         const unsigned char *table, size_t mask, size_t S,
                                         int64_t *overflow, const Py_ssize_t *only,
                                         Py_ssize_t n_only) {
    Py_ssize_t m = 0;
    Py_ssize_t count = only ? n_only : n->n_trans;
    for (Py_ssize_t i = 0; i < count; ++i) {
        Py_ssize_t t = only ? only[i] : i;
        int64_t a = n->in_ptr[t], end = n->in_ptr[t + 1];
        for (; a < end; ++a)
            if ((key & k->in_mask[a]) < k->in_need[a]) break;
        if (a < end) continue;
        int64_t h = n->h_ptr[t], h_end = n->h_ptr[t + 1];
        for (; h < h_end; ++h)
            if ((key & k->h_mask[h]) >= k->h_need[h]) break;
        if (h < h_end) continue;
        for (int64_t u = n->up_ptr[t]; u < n->up_ptr[t + 1]; ++u) {
            uint64_t field = key & k->up_mask[u];
            if (k->up_add[u] > k->up_mask[u] - field) {
                *overflow = n->up_place[u];
                return -1;
            }
        }
        succ[m] = key + n->delta1[t];
        if (n->sym) succ[m] = canonical1(n, succ[m]);
        hv[m] = mix(succ[m]);
        tr[m] = t;
        __builtin_prefetch(table + (hv[m] & mask) * S);
        ++m;
    }
    return m;
}

static void run_one_word(const Net *n, Run *r) {
    const int with_idx = r->keep_edges || r->keep_parents;
    const size_t S = with_idx ? 16 : 8;   /* slot: key, and index when needed */
    const size_t T1 = (size_t)(n->n_trans + 1);
    size_t size = 1 << 12;
    unsigned char *table = table_alloc(size * S);
    /* two sets of successor buffers: state s+1 is expanded (and its slots prefetched)
       before the successors of s are probed, so twice as many loads are in flight */
    uint64_t *succ = malloc(sizeof(uint64_t) * 2 * T1);
    uint64_t *hv = malloc(sizeof(uint64_t) * 2 * T1);
    Py_ssize_t *tr = malloc(sizeof(Py_ssize_t) * 2 * T1);
    size_t next_report = (size_t)r->progress_every;
    Packed pk = {NULL, NULL, NULL, NULL};
    /* stubborn sets: the members of the two buffered states' sets, and the stamps */
    Py_ssize_t *only = n->c_ptr ? malloc(sizeof(Py_ssize_t) * 2 * T1) : NULL;
    uint32_t *mark = n->c_ptr ? calloc(MARKS(n), sizeof(uint32_t)) : NULL;
    uint32_t stamp = 0;
    Py_ssize_t n_only[2] = {0, 0};
    if (!table || !succ || !hv || !tr || pack_arcs(n, &pk) < 0 ||
        (n->c_ptr && (!only || !mark))) {
        r->status = NOMEMORY;
        goto done;
    }
    for (size_t i = 0; i < size; ++i) *(uint64_t *)(table + i * S) = NO_KEY;
    {
        uint64_t k0 = AT(r->states, uint64_t, 0);
        size_t h = mix(k0) & (size - 1);
        *(uint64_t *)(table + h * S) = k0;
        if (with_idx) *(uint32_t *)(table + h * S + 8) = 0;
    }
    size_t s = 0, ready = (size_t)-1;   /* ready: the state already expanded in buffer nb */
    Py_ssize_t m_ready = 0;
    int cb = 0;                          /* buffer of the current state */
    for (; s < r->states.len; ++s) {
        if (goal_done(n, r)) break;
        if (begin_state(r, s, &next_report)) break;
        size_t mask = size - 1;
        Py_ssize_t m;
        int64_t ov = -1;
        if (ready == s) {
            cb ^= 1;
            m = m_ready;
        } else {
            uint64_t key = AT(r->states, uint64_t, s);
            if (only)
                n_only[cb] = stubborn_of(n, r, s, &key, mark,
                                         next_stamp(&stamp, mark, MARKS(n)), only + cb * T1);
            m = expand_one_word(n, &pk, key, succ + cb * T1, hv + cb * T1,
                                tr + cb * T1, table, mask, S, &ov,
                                only ? only + cb * T1 : NULL, n_only[cb]);
        }
        if (m >= 0 && s + 1 < r->states.len) {
            int nb = cb ^ 1;
            uint64_t key = AT(r->states, uint64_t, s + 1);
            if (only)
                n_only[nb] = stubborn_of(n, r, s + 1, &key, mark,
                                         next_stamp(&stamp, mark, MARKS(n)), only + nb * T1);
            m_ready = expand_one_word(n, &pk, key, succ + nb * T1,
                                      hv + nb * T1, tr + nb * T1, table, mask, S, &ov,
                                      only ? only + nb * T1 : NULL, n_only[nb]);
            ready = m_ready >= 0 ? s + 1 : (size_t)-1;
            if (m_ready < 0) m = -1;
        }
        if (m < 0) { r->overflow_place = ov; r->status = OVERFLOW; goto done; }
        uint64_t *succ_c = succ + cb * T1, *hv_c = hv + cb * T1;
        Py_ssize_t *tr_c = tr + cb * T1;
        if (edges_over_memory(r, size * S, (size_t)m)) { r->status = MEMORY; break; }
        /* (a goal's stubborn set may hold no enabled transition in a live state) */
        if (m == 0 && !n->goal && vec_push_u32(&r->dead, (uint32_t)s) < 0) {
            r->status = NOMEMORY;
            break;
        }
        if (r->keep_edges && (vec_reserve(&r->targets, r->targets.len + (size_t)m) < 0 ||
                              vec_reserve(&r->labels, r->labels.len + (size_t)m) < 0)) {
            r->status = NOMEMORY;
            break;
        }
        for (Py_ssize_t i = 0; i < m; ++i) {
            mask = size - 1;
            size_t h = hv_c[i] & mask;
            uint32_t found = 0xFFFFFFFFu;
            int hit = 0;
            for (;;) {
                uint64_t k = *(uint64_t *)(table + h * S);
                if (k == NO_KEY) break;
                if (k == succ_c[i]) {
                    hit = 1;
                    if (with_idx) found = *(uint32_t *)(table + h * S + 8);
                    break;
                }
                h = (h + 1) & mask;
            }
            if (!hit) {
                if ((long long)r->states.len >= r->max_states) {
                    unexpand(r, s);     /* s keeps no half of its edges */
                    r->status = LIMIT;
                    goto done;
                }
                if (over_memory(r, size * S, (r->states.len + 1) * 10 > size * 7)) {
                    unexpand(r, s);
                    r->status = MEMORY;
                    goto done;
                }
                size_t idx = r->states.len;
                if (vec_reserve(&r->states, idx + 1) < 0) { r->status = NOMEMORY; goto done; }
                AT(r->states, uint64_t, idx) = succ_c[i];
                note_state(r, n, &succ_c[i]);
                r->states.len = idx + 1;
                *(uint64_t *)(table + h * S) = succ_c[i];
                if (with_idx) *(uint32_t *)(table + h * S + 8) = (uint32_t)idx;
                found = (uint32_t)idx;
                if (note_parent(r, s, tr_c[i]) < 0) { r->status = NOMEMORY; goto done; }
                if (r->states.len * 10 > size * 7) { /* keep the load at most 0.7 */
                    size_t new_size = size * 2;
                    unsigned char *nt = table_alloc(new_size * S);
                    if (!nt) { r->status = NOMEMORY; goto done; }
                    for (size_t j = 0; j < new_size; ++j) *(uint64_t *)(nt + j * S) = NO_KEY;
                    for (size_t j = 0; j < size; ++j) {
                        uint64_t k = *(uint64_t *)(table + j * S);
                        if (k == NO_KEY) continue;
                        size_t h2 = mix(k) & (new_size - 1);
                        while (*(uint64_t *)(nt + h2 * S) != NO_KEY) h2 = (h2 + 1) & (new_size - 1);
                        memcpy(nt + h2 * S, table + j * S, S);
                    }
                    free(table);
                    table = nt;
                    size = new_size;
                }
            }
            r->fired[tr_c[i]] = 1;
            r->n_edges++;
            if (r->keep_edges) { /* room reserved above */
                AT(r->targets, uint32_t, r->targets.len++) = found;
                AT(r->labels, uint32_t, r->labels.len++) = (uint32_t)tr_c[i];
            }
        }
    }
    r->expanded = (long long)s;
done:
    free_packed(&pk);
    free(table);
    free(succ);
    free(hv);
    free(tr);
    free(only);
    free(mark);
}

/* ------------------------------------------------------------ multi-word keys */

/* Slots hold the whole key, and the state index after it when edges or parents are
   kept, so a probe touches one slot and never the state array; the slots of all
   successors of a state are prefetched before any is probed, as in the one-word case.
   Every word of a key leaves its top bit free, so a first word of NO_KEY marks a free
   slot. */
#define EMPTY 0xFFFFFFFFu

static inline uint32_t get_idx(const unsigned char *p) {
    uint32_t x;
    memcpy(&x, p, sizeof x);      /* slots of 8W + 4 bytes: the index may be unaligned */
    return x;
}

static inline void set_idx(unsigned char *p, uint32_t x) { memcpy(p, &x, sizeof x); }

static void run_general(const Net *n, Run *r) {
    const int W = n->W;
    const int with_idx = r->keep_edges || r->keep_parents;
    const size_t KB = sizeof(uint64_t) * (size_t)W;      /* key bytes */
    const size_t S = KB + (with_idx ? 4 : 0);             /* slot: key [, index] */
    const size_t T1 = (size_t)(n->n_trans + 1);
    size_t size = 1 << 12;
    unsigned char *table = table_alloc(size * S);
    uint64_t *succ = malloc(KB * T1);
    uint64_t *hv = malloc(sizeof(uint64_t) * T1);
    Py_ssize_t *tr = malloc(sizeof(Py_ssize_t) * T1);
    size_t next_report = (size_t)r->progress_every;
    size_t work = 0;                     /* key words copied since the last check-in */
    const size_t item = r->states.item;
    Py_ssize_t *only = n->c_ptr ? malloc(sizeof(Py_ssize_t) * T1) : NULL;
    uint32_t *mark = n->c_ptr ? calloc(MARKS(n), sizeof(uint32_t)) : NULL;
    uint32_t stamp = 0;
#define SLOT_FREE(tb, h) (*(const uint64_t *)((tb) + (h) * S) == NO_KEY)
#define CLEAR(tb, h) (*(uint64_t *)((tb) + (h) * S) = NO_KEY)
    if (!table || !succ || !hv || !tr || (n->c_ptr && (!only || !mark))) {
        r->status = NOMEMORY;
        goto done;
    }
    for (size_t i = 0; i < size; ++i) CLEAR(table, i);
    {
        size_t h = hash_key((const uint64_t *)r->states.data, W) & (size - 1);
        memcpy(table + h * S, r->states.data, KB);
        if (with_idx) set_idx(table + h * S + KB, 0);
    }
    size_t s = 0;
    for (; s < r->states.len; ++s) {
        if (goal_done(n, r)) break;
        if (begin_state(r, s, &next_report)) break;
        const uint64_t *key = (const uint64_t *)(r->states.data + s * item);
        size_t mask = size - 1;
        Py_ssize_t m = 0;
        Py_ssize_t count = only ? stubborn_of(n, r, s, key, mark,
                                              next_stamp(&stamp, mark, MARKS(n)), only)
                                : n->n_trans;
        for (Py_ssize_t i = 0; i < count; ++i) {
            Py_ssize_t t = only ? only[i] : i;
            if (!enabled_in(n, key, t)) continue;
            int64_t p = overflows(n, key, t);
            if (p >= 0) { r->overflow_place = p; r->status = OVERFLOW; goto done; }
            /* wide keys and many transitions make one state's successors slow to copy
               (100,000 of 25 kB is 2.5 GB): check in within the state too, before any
               of its successors is stored, so that it simply stays unexpanded */
            work += (size_t)W;
            if (work >= WORK_PER_CHECK) {
                work = 0;
                if (check_in(r)) { r->expanded = (long long)s; goto done; }
            }
            uint64_t *out = succ + (size_t)m * (size_t)W;
            memcpy(out, key, KB);
            for (int64_t d = n->d_ptr[t]; d < n->d_ptr[t + 1]; ++d)
                out[n->d_word[d]] += n->d_add[d];
            if (n->sym) canonical(n, out);
            hv[m] = hash_key(out, W);
            tr[m] = t;
            __builtin_prefetch(table + (hv[m] & mask) * S);
            ++m;
        }
        /* (a goal's stubborn set may hold no enabled transition in a live state) */
        if (m == 0 && !n->goal && vec_push_u32(&r->dead, (uint32_t)s) < 0) {
            r->status = NOMEMORY;
            break;
        }
        for (Py_ssize_t i = 0; i < m; ++i) {
            const uint64_t *cand = succ + (size_t)i * (size_t)W;
            work += (size_t)W;           /* (a stored successor is copied twice more) */
            if (work >= WORK_PER_CHECK) {
                work = 0;
                /* s stays unexpanded: the successors stored so far are new states
                   (reached, with their parents), its edges are taken back */
                if (check_in(r)) { unexpand(r, s); goto done; }
            }
            mask = size - 1;
            size_t h = hv[i] & mask;
            uint32_t found = EMPTY;
            int hit = 0;
            for (;;) {
                if (SLOT_FREE(table, h)) break;
                if (memcmp(table + h * S, cand, KB) == 0) {
                    hit = 1;
                    if (with_idx) found = get_idx(table + h * S + KB);
                    break;
                }
                h = (h + 1) & mask;
            }
            if (!hit) {
                if ((long long)r->states.len >= r->max_states) {
                    unexpand(r, s);     /* s keeps no half of its edges */
                    r->status = LIMIT;
                    goto done;
                }
                if (over_memory(r, size * S, (r->states.len + 1) * 10 > size * 7)) {
                    unexpand(r, s);
                    r->status = MEMORY;
                    goto done;
                }
                size_t idx = r->states.len;
                if (vec_reserve(&r->states, idx + 1) < 0) { r->status = NOMEMORY; goto done; }
                memcpy(r->states.data + idx * item, cand, item);
                note_state(r, n, cand);
                r->states.len = idx + 1;
                memcpy(table + h * S, cand, KB);
                if (with_idx) set_idx(table + h * S + KB, (uint32_t)idx);
                found = (uint32_t)idx;
                if (note_parent(r, s, tr[i]) < 0) { r->status = NOMEMORY; goto done; }
                if (r->states.len * 10 > size * 7) {
                    size_t new_size = size * 2;
                    unsigned char *nt = table_alloc(new_size * S);
                    if (!nt) { r->status = NOMEMORY; goto done; }
                    for (size_t j = 0; j < new_size; ++j) CLEAR(nt, j);
                    for (size_t j = 0; j < size; ++j) {
                        if (SLOT_FREE(table, j)) continue;
                        size_t h2 = hash_key((const uint64_t *)(table + j * S), W) &
                                    (new_size - 1);
                        while (!SLOT_FREE(nt, h2)) h2 = (h2 + 1) & (new_size - 1);
                        memcpy(nt + h2 * S, table + j * S, S);
                    }
                    free(table);
                    table = nt;
                    size = new_size;
                }
                /* the state array may have moved: key must be re-read */
                key = (const uint64_t *)(r->states.data + s * item);
            }
            if (edges_over_memory(r, size * S, 1)) {
                unexpand(r, s);
                r->status = MEMORY;
                goto done;
            }
            if (note_edge(r, found, tr[i]) < 0) { r->status = NOMEMORY; goto done; }
        }
    }
#undef SLOT_FREE
#undef CLEAR
    r->expanded = (long long)s;
done:
    free(table);
    free(succ);
    free(hv);
    free(tr);
    free(only);
    free(mark);
}

#include "_statespace_threads.h"

/* ------------------------------------------------------------ entry point */

static void free_run(Run *r) {
    free(r->states.data); free(r->offsets.data); free(r->targets.data); free(r->labels.data);
    free(r->parents.data); free(r->via.data); free(r->dead.data); free(r->fired);
    free(r->hi); free(r->lo);
}

/* What is wrong with a net's first 16 tables (field_word ... d_add, in explore's
   order) for keys of n_words words, or NULL: they come from Python, so every index is
   checked before it is trusted. */
static const char *table_problem(const ivec *v, int n_words) {
    Py_ssize_t P = v[0].len, T = v[4].len - 1;
    const char *bad = NULL;
    if (v[1].len != P || v[2].len != P) bad = "field arrays differ in length";
    else if (v[3].len != n_words) bad = "initial must have n_words words";
    else if (T < 0 || v[7].len != T + 1) bad = "in_ptr and up_ptr must have one entry per "
                                               "transition plus one";
    else if (v[10].len != T + 1 || v[10].data[0] != 0 || v[14].len != v[15].len)
        bad = "d_ptr must have one entry per transition plus one, from 0, and d_word "
              "and d_add one per entry";
    else if (v[5].len != v[6].len || v[8].len != v[9].len || v[12].len != v[13].len)
        bad = "arc arrays differ in length";
    else if (v[11].len != T + 1 || v[11].data[0] != 0)
        bad = "h_ptr must have one entry per transition plus one, from 0";
    for (Py_ssize_t p = 0; !bad && p < P; ++p)
        if (v[0].data[p] < 0 || v[0].data[p] >= n_words || v[1].data[p] < 0 ||
            v[1].data[p] > 63 || v[2].data[p] < 0 ||
            (uint64_t)v[2].data[p] > (UINT64_MAX >> v[1].data[p]) >> 1 ||
            (v[2].data[p] & (v[2].data[p] + 1)) != 0)
            /* a field is 2^k - 1 wide and leaves its word's top bit free for the
               carry of the overflow test */
            bad = "a place's field lies outside the key";
    for (Py_ssize_t t = 0; !bad && t < T; ++t) {
        if (v[4].data[t] < 0 || v[4].data[t] > v[4].data[t + 1] ||
            v[4].data[t + 1] > v[5].len || v[7].data[t] < 0 ||
            v[7].data[t] > v[7].data[t + 1] || v[7].data[t + 1] > v[8].len ||
            v[11].data[t] > v[11].data[t + 1] || v[11].data[t + 1] > v[12].len ||
            v[10].data[t] > v[10].data[t + 1] || v[10].data[t + 1] > v[14].len)
            bad = "arc offsets are not increasing within their arrays";
    }
    for (Py_ssize_t d = 0; !bad && d < v[14].len; ++d)
        if (v[14].data[d] < 0 || v[14].data[d] >= n_words)
            bad = "a change names a word outside the key";
    for (Py_ssize_t a = 0; !bad && a < v[5].len; ++a)
        if (v[5].data[a] < 0 || v[5].data[a] >= P || v[6].data[a] < 0)
            bad = "an input arc names no place or has a negative weight";
    for (Py_ssize_t a = 0; !bad && a < v[8].len; ++a)
        if (v[8].data[a] < 0 || v[8].data[a] >= P || v[9].data[a] < 0)
            bad = "an output change names no place or is negative";
    for (Py_ssize_t a = 0; !bad && a < v[12].len; ++a)
        if (v[12].data[a] < 0 || v[12].data[a] >= P || v[13].data[a] < 1)
            bad = "an inhibitor arc names no place or has a weight below 1";
    return bad;
}

/* What is wrong with a goal's arrays (v: kind, arg, c_ptr, child, t_ptr, t_place,
   t_coef, s_ptr, seed), or NULL.  Children come after their node, so that the tree
   has no cycle and every walk of it ends. */
static const char *goal_problem(const ivec *v, Py_ssize_t P, Py_ssize_t T) {
    Py_ssize_t N = v[0].len;
    if (N < 1 || v[1].len != N) return "goal kind and arg must have one entry per node";
    const ivec *ptrs[3] = {&v[2], &v[4], &v[7]}, *items[3] = {&v[3], &v[5], &v[8]};
    for (int k = 0; k < 3; ++k) {
        if (ptrs[k]->len != N + 1 || ptrs[k]->data[0] != 0 ||
            ptrs[k]->data[N] != items[k]->len)
            return "a goal's offsets must have one entry per node plus one, from 0 to the end";
        for (Py_ssize_t i = 0; i < N; ++i)
            if (ptrs[k]->data[i] > ptrs[k]->data[i + 1]) return "a goal's offsets decrease";
    }
    if (v[6].len != v[5].len) return "goal t_place and t_coef differ in length";
    for (Py_ssize_t i = 0; i < N; ++i) {
        int64_t kind = v[0].data[i];
        if (kind < 0 || kind >= G_KINDS) return "a goal node of no known kind";
        if ((kind == G_FIRE || kind == G_NOTFIRE) && (v[1].data[i] < 0 || v[1].data[i] >= T))
            return "a goal's transition is out of range";
        for (int64_t c = v[2].data[i]; c < v[2].data[i + 1]; ++c)
            if (v[3].data[c] <= i || v[3].data[c] >= N)
                return "a goal node's child must come after it";
    }
    for (Py_ssize_t k = 0; k < v[5].len; ++k)
        if (v[5].data[k] < 0 || v[5].data[k] >= P) return "a goal's place is out of range";
    for (Py_ssize_t k = 0; k < v[8].len; ++k)
        if (v[8].data[k] < 0 || v[8].data[k] >= T) return "a goal's seed is out of range";
    return NULL;
}

static PyObject *explore(PyObject *self, PyObject *args, PyObject *kw) {
    (void)self;
    static char *kwlist[] = {"n_words", "field_word", "field_shift", "field_max", "initial",
                             "in_ptr", "in_place", "in_w", "up_ptr", "up_place", "up_val",
                             "d_ptr", "h_ptr", "h_place", "h_w", "d_word", "d_add",
                             "max_states", "keep_edges", "keep_parents", "progress",
                             "progress_every", "max_bytes", "stub_c_ptr", "stub_c_tr",
                             "stub_i_ptr", "stub_i_tr", "goal", "symmetry", "threads", NULL};
    int n_words, keep_edges, keep_parents;
    long long max_states, progress_every, max_bytes = 0;
    PyObject *o[30] = {NULL}, *progress, *goal = NULL, *symmetry = NULL;
    int sym_kind = 0, threads = 1;
    Py_ssize_t sym_n = 0, sym_k = 0;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "iOOOOOOOOOOOOOOOOLppOL|LOOOOOOi", kwlist,
                                     &n_words, &o[0], &o[1], &o[2], &o[3], &o[4], &o[5], &o[6],
                                     &o[7], &o[8], &o[9], &o[10], &o[11], &o[12], &o[13],
                                     &o[14], &o[15], &max_states, &keep_edges, &keep_parents,
                                     &progress, &progress_every, &max_bytes, &o[16], &o[17],
                                     &o[18], &o[19], &goal, &symmetry, &threads))
        return NULL;
    if (threads < 1 || threads > 1024) {
        PyErr_SetString(PyExc_ValueError, "explore: threads must be from 1 to 1024");
        return NULL;
    }
    static const char *names[30] = {"field_word", "field_shift", "field_max", "initial",
                                    "in_ptr", "in_place", "in_w", "up_ptr", "up_place",
                                    "up_val", "d_ptr", "h_ptr", "h_place", "h_w", "d_word",
                                    "d_add", "stub_c_ptr", "stub_c_tr", "stub_i_ptr",
                                    "stub_i_tr", "goal kind", "goal arg", "goal c_ptr",
                                    "goal child", "goal t_ptr", "goal t_place", "goal t_coef",
                                    "goal s_ptr", "goal seed", "symmetry places"};
    int stub = o[16] != NULL && o[16] != Py_None;
    int has_goal = goal != NULL && goal != Py_None;
    if (has_goal && (!stub || !PyArg_ParseTuple(goal, "OOOOOOOOO;goal must be a tuple of 9 "
                                                "arrays", &o[20], &o[21], &o[22], &o[23],
                                                &o[24], &o[25], &o[26], &o[27], &o[28]))) {
        if (!PyErr_Occurred())
            PyErr_SetString(PyExc_ValueError, "explore: a goal needs the stubborn tables");
        return NULL;
    }
    int has_sym = symmetry != NULL && symmetry != Py_None;
    if (has_sym && (!PyArg_ParseTuple(symmetry, "innO;symmetry must be (kind, n, k, places)",
                                      &sym_kind, &sym_n, &sym_k, &o[29]))) {
        return NULL;
    }
    if (has_sym && (stub || has_goal)) {
        PyErr_SetString(PyExc_ValueError, "explore: symmetry and stubborn sets do not mix");
        return NULL;
    }
    int n_arrays = has_sym ? 30 : has_goal ? 29 : stub ? 20 : 16;
    ivec v[30];
    uint64_t *sym_rows = NULL;
    Py_ssize_t *sym_order = NULL;
    int got = 0;
    PyObject *result = NULL;
    uint64_t *delta1 = NULL;    /* freed at release */
    for (; got < n_arrays; ++got) {
        if (got >= 16 && (o[got] == NULL || o[got] == Py_None)) {
            memset(&v[got], 0, sizeof v[got]);   /* absent optional tables: no buffer */
            continue;
        }
        if (get_ivec(o[got], &v[got], names[got]) < 0) goto release;
    }
    if (n_words < 1 || max_states < 1 || max_states > 0xFFFFFFF0LL || progress_every < 1) {
        PyErr_SetString(PyExc_ValueError, "bad n_words, max_states or progress_every");
        goto release;
    }
    {   /* the tables come from Python: check every index before trusting it */
        Py_ssize_t P = v[0].len, T = v[4].len - 1;
        const char *bad = table_problem(v, n_words);
        if (!bad && stub && v[12].len)
            bad = "stubborn sets need a net without inhibitor arcs";
        for (int k = 16; !bad && stub && k < 20; k += 2) {
            const ivec *ptr = &v[k], *tr = &v[k + 1];
            if (ptr->len != P + 1 || ptr->data[0] != 0 || ptr->data[P] != tr->len)
                bad = "stub_*_ptr must have one entry per place plus one, from 0 to the end";
            for (Py_ssize_t p = 0; !bad && p < P; ++p)
                if (ptr->data[p] > ptr->data[p + 1]) bad = "stub_*_ptr must not decrease";
            for (Py_ssize_t i = 0; !bad && i < tr->len; ++i)
                if (tr->data[i] < 0 || tr->data[i] >= T) bad = "stub_*_tr names no transition";
        }
        if (!bad && has_goal) bad = goal_problem(v + 20, P, T);
        if (!bad && has_sym) {
            const ivec *pl = &v[29];
            if ((sym_kind != SYM_PERMUTE && sym_kind != SYM_ROTATE) || sym_n < 2 || sym_k < 1 ||
                sym_n > 4096 || pl->len != sym_n * sym_k)
                bad = "symmetry: a kind, at least two blocks, and n * k places";
            for (Py_ssize_t i = 0; !bad && i < pl->len; ++i)
                if (pl->data[i] < 0 || pl->data[i] >= P) bad = "symmetry: a place out of range";
            /* a count moves between the places of one column: their fields must match */
            for (Py_ssize_t i = 0; !bad && i < pl->len; ++i) {
                int64_t p = pl->data[i], q = pl->data[i % sym_k];
                if (v[2].data[p] != v[2].data[q]) bad = "symmetry: a column's fields differ";
            }
            if (!bad) {
                char *seen = calloc((size_t)(P > 0 ? P : 1), 1);
                if (!seen) { PyErr_NoMemory(); goto release; }
                for (Py_ssize_t i = 0; !bad && i < pl->len; ++i) {
                    if (seen[pl->data[i]]) bad = "symmetry: a place is in two spots";
                    seen[pl->data[i]] = 1;
                }
                free(seen);
            }
        }
        if (bad) {
            PyErr_Format(PyExc_ValueError, "explore: %s", bad);
            goto release;
        }
    }
    {
        Net net = {n_words, v[4].len - 1, v[0].len, v[0].data, v[1].data, v[2].data, v[4].data,
                   v[5].data, v[6].data, v[7].data, v[8].data, v[9].data, v[10].data,
                   v[14].data, (const uint64_t *)v[15].data, NULL, v[11].data, v[12].data,
                   v[13].data, stub ? v[16].data : NULL, stub ? v[17].data : NULL,
                   stub ? v[18].data : NULL, stub ? v[19].data : NULL, NULL, NULL};
        Goal goal_tree = {has_goal ? v[20].len : 0, has_goal ? v[20].data : NULL,
                          has_goal ? v[21].data : NULL, has_goal ? v[22].data : NULL,
                          has_goal ? v[23].data : NULL, has_goal ? v[24].data : NULL,
                          has_goal ? v[25].data : NULL, has_goal ? v[26].data : NULL,
                          has_goal ? v[27].data : NULL, has_goal ? v[28].data : NULL};
        if (has_goal) net.goal = &goal_tree;
        Sym sym = {sym_kind, sym_n, sym_k, has_sym ? v[29].data : NULL, NULL, NULL};
        if (has_sym) {
            sym_rows = malloc(sizeof(uint64_t) * (size_t)(sym_n * sym_k));
            sym_order = malloc(sizeof(Py_ssize_t) * (size_t)sym_n);
            if (!sym_rows || !sym_order) {
                PyErr_NoMemory();
                goto release;
            }
            sym.rows = sym_rows;
            sym.order = sym_order;
            net.sym = &sym;
        }
        if (n_words == 1) {     /* one-word keys: each transition's delta is one word */
            delta1 = calloc((size_t)(net.n_trans > 0 ? net.n_trans : 1), sizeof(uint64_t));
            if (!delta1) {
                PyErr_NoMemory();
                goto release;
            }
            for (Py_ssize_t t = 0; t < net.n_trans; ++t)
                for (int64_t d = net.d_ptr[t]; d < net.d_ptr[t + 1]; ++d)
                    delta1[t] += net.d_add[d];
            net.delta1 = delta1;
        }
        Run r;
        memset(&r, 0, sizeof r);
        r.states.item = sizeof(uint64_t) * (size_t)n_words;
        r.offsets.item = sizeof(int64_t);
        r.targets.item = r.labels.item = r.parents.item = r.via.item = r.dead.item =
            sizeof(uint32_t);
        r.overflow_place = -1;
        r.goal_at = -1;
        r.max_states = max_states;
        r.max_bytes = max_bytes;
        r.progress_every = progress_every;
        r.keep_edges = keep_edges;
        r.keep_parents = keep_parents;
        r.progress = progress;
        r.fired = calloc((size_t)(net.n_trans > 0 ? net.n_trans : 1), 1);
        if (!r.fired || vec_reserve(&r.states, 1) < 0) {
            free_run(&r);
            PyErr_NoMemory();
            goto release;
        }
        memcpy(r.states.data, v[3].data, r.states.item);
        if (net.sym) canonical(&net, (uint64_t *)r.states.data);
        r.hi = calloc((size_t)(net.n_places > 0 ? net.n_places : 1), sizeof(int64_t));
        r.lo = malloc(sizeof(int64_t) * (size_t)(net.n_places > 0 ? net.n_places : 1));
        if (!r.hi || !r.lo) {
            free_run(&r);
            PyErr_NoMemory();
            goto release;
        }
        for (Py_ssize_t p = 0; p < net.n_places; ++p) r.lo[p] = INT64_MAX;
        {   /* can a state's token sum pass 2^64?  Then Python sums the states exactly */
            uint64_t most = 0;
            for (Py_ssize_t p = 0; p < net.n_places; ++p)
                r.total_wrapped |= __builtin_add_overflow(most, (uint64_t)net.fmax[p], &most);
        }
        note_state(&r, &net, (const uint64_t *)r.states.data);
        r.states.len = 1;
        if (keep_parents && (vec_push_u32(&r.parents, 0xFFFFFFFFu) < 0 ||
                             vec_push_u32(&r.via, 0xFFFFFFFFu) < 0)) {
            free_run(&r);
            PyErr_NoMemory();
            goto release;
        }
        if (threads > 1 && !stub)   /* (stubborn sets and goals stay on one thread) */
            run_threads(&net, &r, threads);
        else if (n_words == 1)
            run_one_word(&net, &r);
        else
            run_general(&net, &r);
        if (r.status == PYERROR) {
            free_run(&r);
            goto release;
        }
        if (r.goal_at >= 0 && r.status == COMPLETE) r.status = GOAL;
        if (keep_edges && r.status != NOMEMORY) {
            /* close the CSR: states not expanded (limit, interruption) get no edges */
            if (vec_reserve(&r.offsets, r.states.len + 1) == 0) {
                for (size_t i = r.offsets.len; i <= r.states.len; ++i)
                    AT(r.offsets, int64_t, i) = r.n_edges;
                r.offsets.len = r.states.len + 1;
            } else {
                r.status = NOMEMORY;
            }
        }
        if (r.status == NOMEMORY) {
            free_run(&r);
            PyErr_NoMemory();
            goto release;
        }
        PyObject *st = wrap(r.states.data, (Py_ssize_t)(r.states.len * r.states.item));
        PyObject *fi = wrap(r.fired, (Py_ssize_t)net.n_trans);
        PyObject *de = wrap(r.dead.data, (Py_ssize_t)(r.dead.len * 4));
        PyObject *of = keep_edges ? wrap(r.offsets.data, (Py_ssize_t)(r.offsets.len * 8))
                                  : (free(r.offsets.data), Py_NewRef(Py_None));
        PyObject *ta = keep_edges ? wrap(r.targets.data, (Py_ssize_t)(r.targets.len * 4))
                                  : (free(r.targets.data), Py_NewRef(Py_None));
        PyObject *la = keep_edges ? wrap(r.labels.data, (Py_ssize_t)(r.labels.len * 4))
                                  : (free(r.labels.data), Py_NewRef(Py_None));
        PyObject *pa = keep_parents ? wrap(r.parents.data, (Py_ssize_t)(r.parents.len * 4))
                                    : (free(r.parents.data), Py_NewRef(Py_None));
        PyObject *vi = keep_parents ? wrap(r.via.data, (Py_ssize_t)(r.via.len * 4))
                                    : (free(r.via.data), Py_NewRef(Py_None));
        PyObject *hi = wrap(r.hi, (Py_ssize_t)(net.n_places * 8));
        PyObject *lo = wrap(r.lo, (Py_ssize_t)(net.n_places * 8));
        if (st && fi && de && of && ta && la && pa && vi && hi && lo)
            result = Py_BuildValue("{s:i,s:L,s:L,s:L,s:L,s:N,s:N,s:N,s:N,s:N,s:N,s:N,s:N,"
                                   "s:N,s:N,s:K,s:i,s:L}",
                                   "status", r.status, "states", (long long)r.states.len,
                                   "edges", r.n_edges, "expanded", r.expanded,
                                   "overflow_place", r.overflow_place, "keys", st, "fired", fi,
                                   "dead", de, "offsets", of, "targets", ta, "labels", la,
                                   "parents", pa, "via", vi, "place_max", hi, "place_min", lo,
                                   "max_total", (unsigned long long)r.best_total,
                                   "total_wrapped", r.total_wrapped, "goal_at", r.goal_at);
        else {
            Py_XDECREF(st); Py_XDECREF(fi); Py_XDECREF(de); Py_XDECREF(of);
            Py_XDECREF(ta); Py_XDECREF(la); Py_XDECREF(pa); Py_XDECREF(vi);
            Py_XDECREF(hi); Py_XDECREF(lo);
        }
    }
release:
    free(delta1);
    free(sym_rows);
    free(sym_order);
    for (int i = 0; i < got; ++i) PyBuffer_Release(&v[i].view);
    return result;
}


/* ---------------------------------------------------------------- fixpoints on graphs

   The CTL labeler's two loops (analysis/query/ctl.py), on a graph given as a CSR
   (offsets: int64[n + 1], nodes: int64[E]) of predecessors.  Each edge is looked at
   once; the arrays are the caller's and are written in place. */

static int graph_args(const Py_buffer *off, const Py_buffer *nodes, Py_ssize_t n) {
    if (off->len != (n + 1) * 8 || nodes->len % 8) {
        PyErr_SetString(PyExc_ValueError, "bad CSR buffers");
        return -1;
    }
    const int64_t *o = (const int64_t *)off->buf;
    const int64_t *v = (const int64_t *)nodes->buf;
    Py_ssize_t m = nodes->len / 8;
    if (o[0] != 0 || o[n] != m) { PyErr_SetString(PyExc_ValueError, "bad CSR offsets"); return -1; }
    for (Py_ssize_t i = 0; i < n; ++i)
        if (o[i] > o[i + 1]) { PyErr_SetString(PyExc_ValueError, "bad CSR offsets"); return -1; }
    for (Py_ssize_t e = 0; e < m; ++e)
        if (v[e] < 0 || v[e] >= n) { PyErr_SetString(PyExc_ValueError, "node out of range"); return -1; }
    return 0;
}

/* out (uint8[n], the seeds on entry): every node with a path of `allowed` nodes to a seed */
static PyObject *reach_back(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer off, pred, allowed, out;
    if (!PyArg_ParseTuple(args, "y*y*y*w*", &off, &pred, &allowed, &out)) return NULL;
    PyObject *result = NULL;
    Py_ssize_t n = out.len;
    int64_t *queue = NULL;
    if (allowed.len != n) { PyErr_SetString(PyExc_ValueError, "bad mask sizes"); goto end; }
    if (graph_args(&off, &pred, n) < 0) goto end;
    queue = malloc(sizeof(int64_t) * (size_t)(n > 0 ? n : 1));
    if (!queue) { PyErr_NoMemory(); goto end; }
    {
        const int64_t *o = (const int64_t *)off.buf, *v = (const int64_t *)pred.buf;
        const uint8_t *ok = (const uint8_t *)allowed.buf;
        uint8_t *z = (uint8_t *)out.buf;
        Py_ssize_t head = 0, tail = 0;
        for (Py_ssize_t s = 0; s < n; ++s) if (z[s]) queue[tail++] = s;
        while (head < tail) {
            int64_t s = queue[head++];
            for (int64_t e = o[s]; e < o[s + 1]; ++e) {
                int64_t p = v[e];
                if (ok[p] && !z[p]) { z[p] = 1; queue[tail++] = p; }
            }
        }
    }
    result = Py_None;
    Py_INCREF(result);
end:
    free(queue);
    PyBuffer_Release(&off); PyBuffer_Release(&pred); PyBuffer_Release(&allowed);
    PyBuffer_Release(&out);
    return result;
}

/* alive (uint8[n], the set on entry), count (int64[n]: successors inside it), keep
   (uint8[n]: may stay without one): the greatest subset where every node not kept has a
   successor inside -- EG -- peeled off backwards. */
static PyObject *peel(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer off, pred, keep, alive, count;
    if (!PyArg_ParseTuple(args, "y*y*y*w*w*", &off, &pred, &keep, &alive, &count)) return NULL;
    PyObject *result = NULL;
    Py_ssize_t n = alive.len;
    int64_t *queue = NULL;
    if (keep.len != n || count.len != n * 8) {
        PyErr_SetString(PyExc_ValueError, "bad mask sizes");
        goto end;
    }
    if (graph_args(&off, &pred, n) < 0) goto end;
    queue = malloc(sizeof(int64_t) * (size_t)(n > 0 ? n : 1));
    if (!queue) { PyErr_NoMemory(); goto end; }
    {
        const int64_t *o = (const int64_t *)off.buf, *v = (const int64_t *)pred.buf;
        const uint8_t *k = (const uint8_t *)keep.buf;
        uint8_t *a = (uint8_t *)alive.buf;
        int64_t *c = (int64_t *)count.buf;
        Py_ssize_t head = 0, tail = 0;
        for (Py_ssize_t s = 0; s < n; ++s)
            if (a[s] && c[s] <= 0 && !k[s]) { a[s] = 0; queue[tail++] = s; }
        while (head < tail) {
            int64_t s = queue[head++];
            for (int64_t e = o[s]; e < o[s + 1]; ++e) {
                int64_t p = v[e];
                if (a[p] && --c[p] <= 0 && !k[p]) { a[p] = 0; queue[tail++] = p; }
            }
        }
    }
    result = Py_None;
    Py_INCREF(result);
end:
    free(queue);
    PyBuffer_Release(&off); PyBuffer_Release(&pred); PyBuffer_Release(&keep);
    PyBuffer_Release(&alive); PyBuffer_Release(&count);
    return result;
}

/* ---------------------------------------------------------------- LTL product

   The product of a state space (forward CSR offsets/succ over n markings) with a
   Büchi automaton of k nodes (CSR edge_off/edge_to; labels: k rows of n bytes, 1 where
   the marking satisfies the node's label), explored breadth first from the (M0, q)
   in `starts` (q numbers).  Nodes get local numbers in the order they are found.
   Returned: ids (int64 per local node: marking * k + q), parent (int64, -1 for a
   start), the edges whose two ends lie in the same automaton component `comp[q] >= 0`
   (the only ones an accepting cycle can use), the first node found that ends a finite
   run (a dead marking read by a `final` node; -1 if none; the search stops there), and
   a status: 0 complete, 1 stopped by check(), 2 past max_nodes. */

typedef struct { int64_t *a; size_t len, cap; } I64Vec;

static int i64_push(I64Vec *v, int64_t x) {
    if (v->len == v->cap) {
        size_t cap = v->cap ? v->cap * 2 : 1024;
        int64_t *a = realloc(v->a, cap * sizeof(int64_t));
        if (!a) return -1;
        v->a = a;
        v->cap = cap;
    }
    v->a[v->len++] = x;
    return 0;
}

static PyObject *i64_bytes(I64Vec *v) {
    return PyBytes_FromStringAndSize((const char *)v->a, (Py_ssize_t)(v->len * sizeof(int64_t)));
}

static PyObject *product(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer off, succ, labels, dead, eoff, eto, starts, comp, final;
    int stutter;
    long long max_nodes;
    PyObject *check;
    if (!PyArg_ParseTuple(args, "y*y*y*y*y*y*y*y*y*pLO", &off, &succ, &labels, &dead, &eoff,
                          &eto, &starts, &comp, &final, &stutter, &max_nodes, &check))
        return NULL;
    PyObject *result = NULL;
    uint32_t *table = NULL;
    I64Vec ids = {0}, parent = {0}, es = {0}, ed = {0};
    Py_ssize_t n = dead.len, k = final.len;
    int status = 0;
    long long end = -1;
    if (k < 1 || labels.len != n * k || comp.len != k * 8 || eoff.len != (k + 1) * 8 ||
        eto.len % 8 || starts.len % 8 || (unsigned long long)n * (unsigned long long)k >= 0xFFFFFFFFull) {
        PyErr_SetString(PyExc_ValueError, "bad product buffers");
        goto end;
    }
    if (graph_args(&off, &succ, n) < 0) goto end;
    {
        const int64_t *eo = (const int64_t *)eoff.buf, *et = (const int64_t *)eto.buf;
        Py_ssize_t m = eto.len / 8;
        if (eo[0] != 0 || eo[k] != m) { PyErr_SetString(PyExc_ValueError, "bad automaton"); goto end; }
        for (Py_ssize_t q = 0; q < k; ++q)
            if (eo[q] > eo[q + 1]) { PyErr_SetString(PyExc_ValueError, "bad automaton"); goto end; }
        for (Py_ssize_t e = 0; e < m; ++e)
            if (et[e] < 0 || et[e] >= k) { PyErr_SetString(PyExc_ValueError, "bad automaton"); goto end; }
        const int64_t *st = (const int64_t *)starts.buf;
        for (Py_ssize_t i = 0; i < starts.len / 8; ++i)
            if (st[i] < 0 || st[i] >= k) { PyErr_SetString(PyExc_ValueError, "bad start"); goto end; }
    }
    /* calloc: the pages of the table that no node touches are never mapped */
    table = calloc((size_t)n * (size_t)k, sizeof(uint32_t));   /* local + 1, 0: unseen */
    if (!table) { PyErr_NoMemory(); goto end; }
    {
        const int64_t *o = (const int64_t *)off.buf, *v = (const int64_t *)succ.buf;
        const uint8_t *lab = (const uint8_t *)labels.buf, *dd = (const uint8_t *)dead.buf;
        const uint8_t *fin = (const uint8_t *)final.buf;
        const int64_t *eo = (const int64_t *)eoff.buf, *et = (const int64_t *)eto.buf;
        const int64_t *cp = (const int64_t *)comp.buf, *st = (const int64_t *)starts.buf;
        size_t work = 0;
        for (Py_ssize_t i = 0; i < starts.len / 8; ++i) {
            int64_t id = st[i];                 /* marking 0 */
            if (table[id]) continue;
            if (i64_push(&ids, id) < 0 || i64_push(&parent, -1) < 0) { PyErr_NoMemory(); goto end; }
            table[id] = (uint32_t)ids.len;
        }
        for (size_t head = 0; head < ids.len; ++head) {
            int64_t id = ids.a[head];
            int64_t s = id / k, q = id % k;
            if (dd[s] && fin[q] && !stutter) { end = (long long)head; break; }
            int64_t lo = o[s], hi = o[s + 1];
            int self_loop = stutter && dd[s];
            for (int64_t e = lo; e < hi + self_loop; ++e) {
                int64_t t = e < hi ? v[e] : s;
                for (int64_t a = eo[q]; a < eo[q + 1]; ++a) {
                    int64_t r = et[a];
                    if (!lab[r * n + t]) continue;
                    int64_t tid = t * k + r;
                    uint32_t loc = table[tid];
                    if (!loc) {
                        if ((long long)ids.len >= max_nodes) { status = 2; goto done; }
                        if (i64_push(&ids, tid) < 0 || i64_push(&parent, (int64_t)head) < 0) {
                            PyErr_NoMemory();
                            goto end;
                        }
                        loc = (uint32_t)ids.len;
                        table[tid] = loc;
                    }
                    if (cp[q] >= 0 && cp[q] == cp[r]) {
                        if (i64_push(&es, (int64_t)head) < 0 || i64_push(&ed, (int64_t)loc - 1) < 0) {
                            PyErr_NoMemory();
                            goto end;
                        }
                    }
                }
                if (++work >= (1u << 20)) {
                    work = 0;
                    PyObject *r = PyObject_CallNoArgs(check);
                    if (!r) goto end;
                    int stop = PyObject_IsTrue(r);
                    Py_DECREF(r);
                    if (stop < 0) goto end;
                    if (stop) { status = 1; goto done; }
                }
            }
        }
    }
done:
    {
        PyObject *a = i64_bytes(&ids), *b = i64_bytes(&parent), *c = i64_bytes(&es),
                 *d = i64_bytes(&ed);
        if (a && b && c && d) result = Py_BuildValue("(OOOOLi)", a, b, c, d, end, status);
        Py_XDECREF(a); Py_XDECREF(b); Py_XDECREF(c); Py_XDECREF(d);
    }
end:
    free(table);
    free(ids.a); free(parent.a); free(es.a); free(ed.a);
    PyBuffer_Release(&off); PyBuffer_Release(&succ); PyBuffer_Release(&labels);
    PyBuffer_Release(&dead); PyBuffer_Release(&eoff); PyBuffer_Release(&eto);
    PyBuffer_Release(&starts); PyBuffer_Release(&comp); PyBuffer_Release(&final);
    return result;
}

#include "_statespace_batch.h"

static PyMethodDef methods[] = {
    {"product", product, METH_VARARGS,
     "product(offsets, succ, labels, dead, edge_off, edge_to, starts, comp, final, "
     "stutter, max_nodes, check): the LTL product, breadth first"},
    {"reach_back", reach_back, METH_VARARGS,
     "reach_back(offsets, pred, allowed, out): backward closure through allowed nodes"},
    {"peel", peel, METH_VARARGS,
     "peel(offsets, pred, keep, alive, count): the EG greatest fixpoint, in place"},
    {"owners", owners, METH_VARARGS,
     "owners(keys, n_owners): the partition of each packed state, as uint32"},
    {"explore", (PyCFunction)(void (*)(void))explore, METH_VARARGS | METH_KEYWORDS,
     "Breadth-first exploration of a packed place/transition net."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_statespace",
                                    "C kernel of petrikit's reachability analysis.", -1,
                                    methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__statespace(void) {
    if (PyType_Ready(&BufferType) < 0 || PyType_Ready(&ExpanderType) < 0 ||
        PyType_Ready(&KeySetType) < 0)
        return NULL;
    PyObject *m = PyModule_Create(&module);
    if (m == NULL) return NULL;
    if (PyModule_AddObjectRef(m, "Expander", (PyObject *)&ExpanderType) < 0 ||
        PyModule_AddObjectRef(m, "KeySet", (PyObject *)&KeySetType) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    if (PyModule_AddIntConstant(m, "COMPLETE", COMPLETE) < 0 ||
        PyModule_AddIntConstant(m, "LIMIT", LIMIT) < 0 ||
        PyModule_AddIntConstant(m, "OVERFLOW", OVERFLOW) < 0 ||
        PyModule_AddIntConstant(m, "INTERRUPTED", INTERRUPTED) < 0 ||
        PyModule_AddIntConstant(m, "NOMEMORY", NOMEMORY) < 0 ||
        PyModule_AddIntConstant(m, "PYERROR", PYERROR) < 0 ||
        PyModule_AddIntConstant(m, "BUDGET", BUDGET) < 0 ||
        PyModule_AddIntConstant(m, "MEMORY", MEMORY) < 0 ||
        PyModule_AddIntConstant(m, "GOAL", GOAL) < 0 ||
        PyModule_AddIntConstant(m, "UNREDUCED", UNREDUCED) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
