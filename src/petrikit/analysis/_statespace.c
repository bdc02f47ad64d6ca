/*
 * Breadth-first state-space exploration of place/transition nets.
 *
 * A marking is packed into W 64-bit words: each place owns a bit field
 * (fields never straddle words).  Firing t adds a precomputed word delta to
 * the packed key, which is exact because enabling rules out borrows and the
 * positive changes are checked against their field's maximum first.  When a
 * count would not fit, the kernel stops with status OVERFLOW and names the
 * place; the caller widens that field and starts again ("promotion").
 *
 * States are kept in BFS order in one array (W words each); an open-addressing
 * table of 32-bit indices finds duplicates.  Optionally the kernel keeps the
 * edges (CSR: per state an offset, per edge the target and the transition) and
 * the BFS parent of every state (for shortest traces).  No Python object is
 * made per state.  The kernel checks for Ctrl-C and calls a progress callback
 * every few hundred thousand states; both stop it with what it has.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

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

/* ------------------------------------------------------------ inputs */

typedef struct {
    Py_buffer view;
    const int64_t *data;
    Py_ssize_t len;
} ivec;

static int get_ivec(PyObject *obj, ivec *v, const char *name) {
    if (PyObject_GetBuffer(obj, &v->view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) return -1;
    if (v->view.itemsize != 8 || v->view.ndim != 1) {
        PyErr_Format(PyExc_TypeError, "%s must be a 1-D 64-bit integer array", name);
        PyBuffer_Release(&v->view);
        return -1;
    }
    v->data = (const int64_t *)v->view.buf;
    v->len = v->view.shape[0];
    return 0;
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

#define EMPTY 0xFFFFFFFFu

enum { COMPLETE = 0, LIMIT = 1, OVERFLOW = 2, INTERRUPTED = 3, NOMEMORY = 4 };

static PyObject *explore(PyObject *self, PyObject *args, PyObject *kw) {
    static char *kwlist[] = {"n_words", "field_word", "field_shift", "field_max", "initial",
                             "in_ptr", "in_place", "in_w", "up_ptr", "up_place", "up_val",
                             "delta", "max_states", "keep_edges", "keep_parents",
                             "progress", "progress_every", NULL};
    int n_words, keep_edges, keep_parents;
    long long max_states, progress_every;
    PyObject *o[12], *progress;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "iOOOOOOOOOOOLppOL", kwlist, &n_words, &o[0],
                                     &o[1], &o[2], &o[3], &o[4], &o[5], &o[6], &o[7], &o[8],
                                     &o[9], &o[10], &max_states, &keep_edges, &keep_parents,
                                     &progress, &progress_every))
        return NULL;
    static const char *names[11] = {"field_word", "field_shift", "field_max", "initial",
                                    "in_ptr", "in_place", "in_w", "up_ptr", "up_place",
                                    "up_val", "delta"};
    ivec v[11];
    int got = 0;
    PyObject *result = NULL;
    for (; got < 11; ++got)
        if (get_ivec(o[got], &v[got], names[got]) < 0) goto release;
    if (n_words < 1 || max_states < 1 || max_states > 0xFFFFFFF0LL) {
        PyErr_SetString(PyExc_ValueError, "bad n_words or max_states");
        goto release;
    }
    {
        const int64_t *fword = v[0].data, *fshift = v[1].data, *fmax = v[2].data;
        const uint64_t *initial = (const uint64_t *)v[3].data;
        const int64_t *in_ptr = v[4].data, *in_place = v[5].data, *in_w = v[6].data;
        const int64_t *up_ptr = v[7].data, *up_place = v[8].data, *up_val = v[9].data;
        const uint64_t *delta = (const uint64_t *)v[10].data;
        Py_ssize_t n_trans = v[4].len - 1;
        const int W = n_words;

        vec states = {NULL, 0, 0, sizeof(uint64_t) * (size_t)W};
        vec offsets = {NULL, 0, 0, sizeof(int64_t)};
        vec targets = {NULL, 0, 0, sizeof(uint32_t)};
        vec labels = {NULL, 0, 0, sizeof(uint32_t)};
        vec parents = {NULL, 0, 0, sizeof(uint32_t)};
        vec via = {NULL, 0, 0, sizeof(uint32_t)};
        vec dead = {NULL, 0, 0, sizeof(uint32_t)};
        uint8_t *fired = calloc((size_t)(n_trans > 0 ? n_trans : 1), 1);
        size_t table_size = 1 << 12;
        uint32_t *table = malloc(table_size * sizeof(uint32_t));
        uint64_t *succ = malloc(sizeof(uint64_t) * (size_t)W);
        long long n_edges = 0, overflow_place = -1, expanded = 0;
        int status = COMPLETE;
        size_t next_report = (size_t)progress_every;
        if (!table || !succ || !fired || vec_reserve(&states, 1) < 0) {
            status = NOMEMORY;
            goto finish;
        }
        memset(table, 0xFF, table_size * sizeof(uint32_t));
        memcpy(states.data, initial, states.item);
        states.len = 1;
        table[hash_key(initial, W) & (table_size - 1)] = 0;
        if (keep_parents) {
            if (vec_reserve(&parents, 1) < 0 || vec_reserve(&via, 1) < 0) {
                status = NOMEMORY;
                goto finish;
            }
            ((uint32_t *)parents.data)[0] = EMPTY;
            ((uint32_t *)via.data)[0] = EMPTY;
            parents.len = via.len = 1;
        }
        for (size_t s = 0; s < states.len; expanded = (long long)++s) {
            if (s >= next_report) {
                next_report += (size_t)progress_every;
                if (PyErr_CheckSignals() < 0) {
                    PyErr_Clear();
                    status = INTERRUPTED;
                    break;
                }
                if (progress != Py_None) {
                    PyObject *r = PyObject_CallFunction(progress, "nL", (Py_ssize_t)states.len,
                                                        n_edges);
                    if (!r) {
                        if (PyErr_ExceptionMatches(PyExc_KeyboardInterrupt)) {
                            PyErr_Clear();
                            status = INTERRUPTED;
                            break;
                        }
                        goto fail;
                    }
                    Py_DECREF(r);
                }
            }
            if (keep_edges) {
                if (vec_reserve(&offsets, s + 1) < 0) { status = NOMEMORY; break; }
                ((int64_t *)offsets.data)[s] = n_edges;
                offsets.len = s + 1;
            }
            const uint64_t *key = (const uint64_t *)(states.data + s * states.item);
            int any = 0;
            for (Py_ssize_t t = 0; t < n_trans; ++t) {
                int ok = 1;
                for (int64_t a = in_ptr[t]; a < in_ptr[t + 1]; ++a) {
                    int64_t p = in_place[a];
                    uint64_t c = (key[fword[p]] >> fshift[p]) & (uint64_t)fmax[p];
                    if (c < (uint64_t)in_w[a]) { ok = 0; break; }
                }
                if (!ok) continue;
                any = 1;
                for (int64_t a = up_ptr[t]; a < up_ptr[t + 1]; ++a) {
                    int64_t p = up_place[a];
                    uint64_t c = (key[fword[p]] >> fshift[p]) & (uint64_t)fmax[p];
                    if (c + (uint64_t)up_val[a] > (uint64_t)fmax[p]) {
                        overflow_place = p;
                        status = OVERFLOW;
                        goto finish;
                    }
                }
                for (int w = 0; w < W; ++w) succ[w] = key[w] + delta[t * W + w];
                /* look the successor up; insert it if new */
                size_t mask = table_size - 1, h = hash_key(succ, W) & mask;
                uint32_t found = EMPTY;
                while (table[h] != EMPTY) {
                    const uint64_t *other = (const uint64_t *)(states.data + (size_t)table[h] *
                                                               states.item);
                    if (memcmp(other, succ, states.item) == 0) { found = table[h]; break; }
                    h = (h + 1) & mask;
                }
                if (found == EMPTY) {
                    if ((long long)states.len >= max_states) {
                        status = LIMIT;
                        goto finish;
                    }
                    size_t idx = states.len;
                    if (vec_reserve(&states, idx + 1) < 0) { status = NOMEMORY; goto finish; }
                    key = (const uint64_t *)(states.data + s * states.item); /* may move */
                    memcpy(states.data + idx * states.item, succ, states.item);
                    states.len = idx + 1;
                    table[h] = (uint32_t)idx;
                    found = (uint32_t)idx;
                    if (keep_parents) {
                        if (vec_reserve(&parents, idx + 1) < 0 || vec_reserve(&via, idx + 1) < 0) {
                            status = NOMEMORY;
                            goto finish;
                        }
                        ((uint32_t *)parents.data)[idx] = (uint32_t)s;
                        ((uint32_t *)via.data)[idx] = (uint32_t)t;
                        parents.len = via.len = idx + 1;
                    }
                    if (states.len * 10 > table_size * 7) { /* grow the table: load <= 0.7 */
                        size_t new_size = table_size * 2;
                        uint32_t *nt = malloc(new_size * sizeof(uint32_t));
                        if (!nt) { status = NOMEMORY; goto finish; }
                        memset(nt, 0xFF, new_size * sizeof(uint32_t));
                        for (size_t i = 0; i < states.len; ++i) {
                            const uint64_t *k2 = (const uint64_t *)(states.data + i * states.item);
                            size_t h2 = hash_key(k2, W) & (new_size - 1);
                            while (nt[h2] != EMPTY) h2 = (h2 + 1) & (new_size - 1);
                            nt[h2] = (uint32_t)i;
                        }
                        free(table);
                        table = nt;
                        table_size = new_size;
                    }
                }
                fired[t] = 1;
                if (keep_edges) {
                    size_t e = (size_t)n_edges;
                    if (vec_reserve(&targets, e + 1) < 0 || vec_reserve(&labels, e + 1) < 0) {
                        status = NOMEMORY;
                        goto finish;
                    }
                    ((uint32_t *)targets.data)[e] = found;
                    ((uint32_t *)labels.data)[e] = (uint32_t)t;
                    targets.len = labels.len = e + 1;
                }
                ++n_edges;
            }
            if (!any) {
                if (vec_reserve(&dead, dead.len + 1) < 0) { status = NOMEMORY; break; }
                ((uint32_t *)dead.data)[dead.len++] = (uint32_t)s;
            }
        }
    finish:
        if (keep_edges) {
            /* close the CSR: states not expanded (limit, interruption) get no edges */
            if (vec_reserve(&offsets, states.len + 1) == 0) {
                for (size_t i = offsets.len; i <= states.len; ++i)
                    ((int64_t *)offsets.data)[i] = n_edges;
                offsets.len = states.len + 1;
            } else {
                status = NOMEMORY;
            }
        }
        if (status == NOMEMORY) {
            free(states.data); free(offsets.data); free(targets.data); free(labels.data);
            free(parents.data); free(via.data); free(dead.data); free(fired); free(table);
            free(succ);
            PyErr_NoMemory();
            goto release;
        }
        free(table);
        free(succ);
        {
            long long n_states = (long long)states.len;
            PyObject *st = wrap(states.data, (Py_ssize_t)(states.len * states.item));
            PyObject *fi = wrap(fired, (Py_ssize_t)n_trans);
            PyObject *de = wrap(dead.data, (Py_ssize_t)(dead.len * dead.item));
            PyObject *of = keep_edges ? wrap(offsets.data, (Py_ssize_t)(offsets.len * 8))
                                      : (free(offsets.data), Py_NewRef(Py_None));
            PyObject *ta = keep_edges ? wrap(targets.data, (Py_ssize_t)(targets.len * 4))
                                      : (free(targets.data), Py_NewRef(Py_None));
            PyObject *la = keep_edges ? wrap(labels.data, (Py_ssize_t)(labels.len * 4))
                                      : (free(labels.data), Py_NewRef(Py_None));
            PyObject *pa = keep_parents ? wrap(parents.data, (Py_ssize_t)(parents.len * 4))
                                        : (free(parents.data), Py_NewRef(Py_None));
            PyObject *vi = keep_parents ? wrap(via.data, (Py_ssize_t)(via.len * 4))
                                        : (free(via.data), Py_NewRef(Py_None));
            if (st && fi && de && of && ta && la && pa && vi)
                result = Py_BuildValue("{s:i,s:L,s:L,s:L,s:L,s:N,s:N,s:N,s:N,s:N,s:N,s:N,s:N}",
                                       "status", status, "states", n_states, "edges", n_edges,
                                       "expanded", expanded,
                                       "overflow_place", overflow_place, "keys", st,
                                       "fired", fi, "dead", de, "offsets", of, "targets", ta,
                                       "labels", la, "parents", pa, "via", vi);
            else {
                Py_XDECREF(st); Py_XDECREF(fi); Py_XDECREF(de); Py_XDECREF(of);
                Py_XDECREF(ta); Py_XDECREF(la); Py_XDECREF(pa); Py_XDECREF(vi);
            }
        }
        goto release;
    fail:
        free(states.data); free(offsets.data); free(targets.data); free(labels.data);
        free(parents.data); free(via.data); free(dead.data); free(fired); free(table); free(succ);
    }
release:
    for (int i = 0; i < got; ++i) PyBuffer_Release(&v[i].view);
    return result;
}

static PyMethodDef methods[] = {
    {"explore", (PyCFunction)(void (*)(void))explore, METH_VARARGS | METH_KEYWORDS,
     "Breadth-first exploration of a packed place/transition net."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_statespace",
                                    "C kernel of petrikit's reachability analysis.", -1,
                                    methods};

PyMODINIT_FUNC PyInit__statespace(void) {
    if (PyType_Ready(&BufferType) < 0) return NULL;
    return PyModule_Create(&module);
}
