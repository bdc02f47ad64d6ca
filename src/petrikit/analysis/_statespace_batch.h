/*
 * Exploration by batches, for a state space spread over processes or machines
 * (petrikit.analysis.distributed; included by _statespace.c).  Two types:
 *
 *   Expander(n_words, field_word, ..., d_add): a net's tables, as explore takes them;
 *     expand(keys, n_owners) gives the successors of a batch of packed states,
 *     grouped by the partition that owns them (in their order within a group), each
 *     with its source row and transition, and each source's number of successors
 *     (0: a dead state).
 *   KeySet(n_words): an open-addressing set of packed states; add(keys) stores a batch
 *     and says which keys were new (a key twice in one batch is new once).
 *
 * The partition of a key is the one the threaded kernel uses (owner_of), so one hash
 * decides both.  Neither type calls back into Python, and both release the GIL.
 */

typedef struct {
    PyObject_HEAD
    Net net;
    Packed pk;
    int64_t *arrays[16];       /* owned copies of the tables */
    Py_ssize_t lens[16];
    uint64_t *delta1;
} Expander;

static void Expander_dealloc(Expander *self) {
    for (int i = 0; i < 16; ++i) free(self->arrays[i]);
    free(self->delta1);
    free_packed(&self->pk);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static int Expander_init(Expander *self, PyObject *args, PyObject *kw) {
    static char *kwlist[] = {"n_words", "field_word", "field_shift", "field_max", "initial",
                             "in_ptr", "in_place", "in_w", "up_ptr", "up_place", "up_val",
                             "d_ptr", "h_ptr", "h_place", "h_w", "d_word", "d_add", NULL};
    static const char *names[16] = {"field_word", "field_shift", "field_max", "initial",
                                    "in_ptr", "in_place", "in_w", "up_ptr", "up_place",
                                    "up_val", "d_ptr", "h_ptr", "h_place", "h_w", "d_word",
                                    "d_add"};
    int n_words;
    PyObject *o[16];
    if (self->arrays[0]) {
        PyErr_SetString(PyExc_TypeError, "Expander is initialised once");
        return -1;
    }
    if (!PyArg_ParseTupleAndKeywords(args, kw, "iOOOOOOOOOOOOOOOO", kwlist, &n_words, &o[0],
                                     &o[1], &o[2], &o[3], &o[4], &o[5], &o[6], &o[7], &o[8],
                                     &o[9], &o[10], &o[11], &o[12], &o[13], &o[14], &o[15]))
        return -1;
    ivec v[16];
    int got = 0, rc = -1;
    for (; got < 16; ++got)
        if (get_ivec(o[got], &v[got], names[got]) < 0) goto release;
    if (n_words < 1 || n_words > 1 << 16) {
        PyErr_SetString(PyExc_ValueError, "Expander: bad n_words");
        goto release;
    }
    const char *bad = table_problem(v, n_words);
    if (bad) {
        PyErr_Format(PyExc_ValueError, "Expander: %s", bad);
        goto release;
    }
    for (int i = 0; i < 16; ++i) {
        self->lens[i] = v[i].len;
        self->arrays[i] = malloc(sizeof(int64_t) * (size_t)(v[i].len > 0 ? v[i].len : 1));
        if (!self->arrays[i]) { PyErr_NoMemory(); goto release; }
        memcpy(self->arrays[i], v[i].data, sizeof(int64_t) * (size_t)v[i].len);
    }
    int64_t **a = self->arrays;
    Net net = {n_words, v[4].len - 1, v[0].len, a[0], a[1], a[2], a[4], a[5], a[6], a[7],
               a[8], a[9], a[10], a[14], (const uint64_t *)a[15], NULL, a[11], a[12], a[13],
               NULL, NULL, NULL, NULL, NULL, NULL};
    self->net = net;
    if (n_words == 1) {
        self->delta1 = calloc((size_t)(net.n_trans > 0 ? net.n_trans : 1), sizeof(uint64_t));
        if (!self->delta1 || pack_arcs(&self->net, &self->pk) < 0) {
            PyErr_NoMemory();
            goto release;
        }
        for (Py_ssize_t t = 0; t < net.n_trans; ++t)
            for (int64_t d = net.d_ptr[t]; d < net.d_ptr[t + 1]; ++d)
                self->delta1[t] += net.d_add[d];
        self->net.delta1 = self->delta1;
    }
    rc = 0;
release:
    for (int i = 0; i < got; ++i) PyBuffer_Release(&v[i].view);
    return rc;
}

/* keys: a C-contiguous uint64 (or int64) buffer of whole keys */
static int get_keys(PyObject *obj, Py_buffer *view, int W, Py_ssize_t *n) {
    if (PyObject_GetBuffer(obj, view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) return -1;
    if (view->itemsize != 8 || view->len % (8 * W)) {
        PyErr_Format(PyExc_ValueError, "keys must be 64-bit words, %d a key", W);
        PyBuffer_Release(view);
        return -1;
    }
    *n = view->len / (8 * W);
    return 0;
}

static PyObject *Expander_expand(Expander *self, PyObject *args) {
    PyObject *obj;
    int n_owners;
    const Net *n = &self->net;
    const int W = n->W;
    if (!self->arrays[0]) {
        PyErr_SetString(PyExc_TypeError, "Expander is not initialised");
        return NULL;
    }
    if (!PyArg_ParseTuple(args, "Oi", &obj, &n_owners)) return NULL;
    if (n_owners < 1) {
        PyErr_SetString(PyExc_ValueError, "expand: n_owners must be at least 1");
        return NULL;
    }
    Py_buffer view;
    Py_ssize_t rows;
    if (get_keys(obj, &view, W, &rows) < 0) return NULL;
    const uint64_t *keys = view.buf;
    const size_t KB = 8 * (size_t)W;
    vec succ = {NULL, 0, 0, KB}, src = {NULL, 0, 0, 4}, via = {NULL, 0, 0, 4},
        own = {NULL, 0, 0, 4}, deg = {NULL, 0, 0, 4};
    int64_t overflow = -1;
    int failed = 0;
    size_t total = 0, kept = 0;
    vec gsucc = {NULL, 0, 0, KB}, gsrc = {NULL, 0, 0, 4}, gvia = {NULL, 0, 0, 4};
    uint64_t *cuts = calloc((size_t)n_owners + 1, sizeof(uint64_t));
    Py_BEGIN_ALLOW_THREADS
    if (vec_reserve(&deg, (size_t)rows) < 0) failed = 1;
    for (Py_ssize_t s = 0; s < rows && !failed && overflow < 0; ++s) {
        const uint64_t *key = keys + (size_t)s * (size_t)W;
        uint32_t m = 0;
        if (vec_reserve(&succ, succ.len + (size_t)n->n_trans) < 0 ||
            vec_reserve(&src, src.len + (size_t)n->n_trans) < 0 ||
            vec_reserve(&via, via.len + (size_t)n->n_trans) < 0 ||
            vec_reserve(&own, own.len + (size_t)n->n_trans) < 0) {
            failed = 1;
            break;
        }
        for (Py_ssize_t t = 0; t < n->n_trans; ++t) {
            if (!enabled_in(n, key, t)) continue;
            int64_t p = overflows(n, key, t);
            if (p >= 0) { overflow = p; break; }
            uint64_t *out = (uint64_t *)(succ.data + succ.len * KB);
            memcpy(out, key, KB);
            for (int64_t d = n->d_ptr[t]; d < n->d_ptr[t + 1]; ++d)
                out[n->d_word[d]] += n->d_add[d];
            AT(own, uint32_t, own.len++) = (uint32_t)owner_of(key_hash(out, W), n_owners);
            AT(src, uint32_t, src.len++) = (uint32_t)s;
            AT(via, uint32_t, via.len++) = (uint32_t)t;
            succ.len++;
            ++m;
        }
        AT(deg, uint32_t, s) = m;
    }
    /* grouped by owner (a counting sort, stable: the owner's KeySet keeps a key's first
       occurrence, so its parent is the first that reached it) */
    total = succ.len;
    if (!failed && overflow < 0) {
        if (!cuts || vec_reserve(&gsucc, total) < 0 || vec_reserve(&gsrc, total) < 0 ||
            vec_reserve(&gvia, total) < 0) {
            failed = 1;
        } else {
            for (size_t i = 0; i < total; ++i) cuts[AT(own, uint32_t, i) + 1]++;
            for (int o = 0; o < n_owners; ++o) cuts[o + 1] += cuts[o];
            uint64_t *at = malloc(sizeof(uint64_t) * (size_t)n_owners);
            if (!at) {
                failed = 1;
            } else {
                memcpy(at, cuts, sizeof(uint64_t) * (size_t)n_owners);
                for (size_t i = 0; i < total; ++i) {
                    size_t j = (size_t)at[AT(own, uint32_t, i)]++;
                    memcpy(gsucc.data + j * KB, succ.data + i * KB, KB);
                    AT(gsrc, uint32_t, j) = AT(src, uint32_t, i);
                    AT(gvia, uint32_t, j) = AT(via, uint32_t, i);
                }
                kept = total;
                free(at);
            }
        }
    }
    Py_END_ALLOW_THREADS
    PyBuffer_Release(&view);
    PyObject *result = NULL;
    if (failed) {
        PyErr_NoMemory();
    } else {
        PyObject *a = wrap(gsucc.data, (Py_ssize_t)(kept * KB));
        PyObject *b = wrap(gsrc.data, (Py_ssize_t)(kept * 4));
        PyObject *c = wrap(gvia.data, (Py_ssize_t)(kept * 4));
        PyObject *d = wrap(cuts, (Py_ssize_t)(((size_t)n_owners + 1) * 8));
        PyObject *e = wrap(deg.data, (Py_ssize_t)(rows * 4));
        gsucc.data = gsrc.data = gvia.data = deg.data = NULL;
        cuts = NULL;
        if (a && b && c && d && e)
            result = Py_BuildValue("{s:N,s:N,s:N,s:N,s:N,s:L,s:L}", "succ", a, "src", b,
                                   "via", c, "cuts", d, "degree", e, "edges", (long long)total,
                                   "overflow", (long long)overflow);
        else {
            Py_XDECREF(a); Py_XDECREF(b); Py_XDECREF(c); Py_XDECREF(d); Py_XDECREF(e);
        }
    }
    free(succ.data); free(src.data); free(via.data); free(own.data); free(deg.data);
    free(gsucc.data); free(gsrc.data); free(gvia.data); free(cuts);
    return result;
}

static PyMethodDef Expander_methods[] = {
    {"expand", (PyCFunction)Expander_expand, METH_VARARGS,
     "expand(keys, n_owners) -> {succ, src, via, cuts, degree, edges, overflow}: the "
     "successors grouped by owner (owner o's are rows cuts[o]:cuts[o + 1])"},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject ExpanderType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "petrikit.analysis._statespace.Expander",
    .tp_basicsize = sizeof(Expander),
    .tp_dealloc = (destructor)Expander_dealloc,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "A net's successor function on batches of packed states.",
    .tp_methods = Expander_methods,
    .tp_init = (initproc)Expander_init,
    .tp_new = PyType_GenericNew,
};

/* ------------------------------------------------------------ a set of keys */

typedef struct {
    PyObject_HEAD
    Partition part;
    int W;
} KeySet;

static void KeySet_dealloc(KeySet *self) {
    free(self->part.slots);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static int KeySet_init(KeySet *self, PyObject *args, PyObject *kw) {
    static char *kwlist[] = {"n_words", NULL};
    int W;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "i", kwlist, &W)) return -1;
    if (W < 1 || W > 1 << 16) {
        PyErr_SetString(PyExc_ValueError, "KeySet: bad n_words");
        return -1;
    }
    free(self->part.slots);
    self->W = W;
    self->part.size = 1 << 10;
    self->part.used = 0;
    self->part.slots = table_alloc(self->part.size * 8 * (size_t)W);
    if (!self->part.slots) {
        PyErr_NoMemory();
        return -1;
    }
    for (size_t j = 0; j < self->part.size; ++j)
        *(uint64_t *)(self->part.slots + j * 8 * (size_t)W) = NO_KEY;
    return 0;
}

static PyObject *KeySet_add(KeySet *self, PyObject *obj) {
    if (!self->part.slots) {
        PyErr_SetString(PyExc_TypeError, "KeySet is not initialised");
        return NULL;
    }
    const int W = self->W;
    const size_t KB = 8 * (size_t)W;
    Py_buffer view;
    Py_ssize_t rows;
    if (get_keys(obj, &view, W, &rows) < 0) return NULL;
    for (Py_ssize_t i = 0; i < rows; ++i)
        if (((const uint64_t *)view.buf)[(size_t)i * (size_t)W] == NO_KEY) {
            PyBuffer_Release(&view);
            PyErr_SetString(PyExc_ValueError, "KeySet.add: a key's first word is all ones");
            return NULL;
        }
    uint8_t *fresh = malloc((size_t)(rows > 0 ? rows : 1));
    int failed = !fresh;
    Py_BEGIN_ALLOW_THREADS
    Partition *pt = &self->part;
    const uint64_t *base = view.buf;
    uint64_t ring[AHEAD];      /* the hashes of the keys whose slots are prefetched */
    for (Py_ssize_t i = 0; i < rows && i < AHEAD; ++i) {
        ring[i] = key_hash(base + (size_t)i * (size_t)W, W);
        __builtin_prefetch(pt->slots + (ring[i] & (pt->size - 1)) * KB);
    }
    for (Py_ssize_t i = 0; i < rows && !failed; ++i) {
        const uint64_t *key = base + (size_t)i * (size_t)W;
        uint64_t h = ring[i % AHEAD];
        if (i + AHEAD < rows) {
            uint64_t ahead = key_hash(base + (size_t)(i + AHEAD) * (size_t)W, W);
            ring[i % AHEAD] = ahead;
            __builtin_prefetch(pt->slots + (ahead & (pt->size - 1)) * KB);
        }
        int hit;
        size_t slot = probe(pt, key, h, KB, KB, W, &hit);
        fresh[i] = !hit;
        if (hit) continue;
        memcpy(pt->slots + slot * KB, key, KB);
        if (++pt->used * 10 > pt->size * 7 && partition_grow(pt, KB, W) < 0) failed = 1;
    }
    Py_END_ALLOW_THREADS
    PyBuffer_Release(&view);
    if (failed) {
        free(fresh);
        return PyErr_NoMemory();
    }
    return wrap(fresh, rows);
}

static Py_ssize_t KeySet_len(KeySet *self) { return (Py_ssize_t)self->part.used; }

static PyObject *KeySet_nbytes(KeySet *self, void *closure) {
    (void)closure;
    return PyLong_FromSize_t(self->part.size * 8 * (size_t)self->W);
}

static PyMethodDef KeySet_methods[] = {
    {"add", (PyCFunction)KeySet_add, METH_O,
     "add(keys) -> uint8 per key: 1 where it was not in the set (stored now)"},
    {NULL, NULL, 0, NULL},
};

static PyGetSetDef KeySet_getset[] = {
    {"nbytes", (getter)KeySet_nbytes, NULL, "bytes the table holds", NULL},
    {NULL, NULL, NULL, NULL, NULL},
};

static PySequenceMethods KeySet_as_sequence = {.sq_length = (lenfunc)KeySet_len};

static PyTypeObject KeySetType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "petrikit.analysis._statespace.KeySet",
    .tp_basicsize = sizeof(KeySet),
    .tp_dealloc = (destructor)KeySet_dealloc,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "A set of packed states (open addressing).",
    .tp_methods = KeySet_methods,
    .tp_getset = KeySet_getset,
    .tp_as_sequence = &KeySet_as_sequence,
    .tp_init = (initproc)KeySet_init,
    .tp_new = PyType_GenericNew,
};

/* owners(keys, n_owners): the partition of each key (uint32), as Expander.expand and
   the threaded kernel give it. */
static PyObject *owners(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *obj;
    int n_owners;
    Py_buffer view;
    if (!PyArg_ParseTuple(args, "Oi", &obj, &n_owners)) return NULL;
    if (n_owners < 1) {
        PyErr_SetString(PyExc_ValueError, "owners: n_owners must be at least 1");
        return NULL;
    }
    if (PyObject_GetBuffer(obj, &view, PyBUF_C_CONTIGUOUS | PyBUF_ND) < 0) return NULL;
    if (view.ndim != 2 || view.itemsize != 8 || view.shape[1] < 1) {
        PyBuffer_Release(&view);
        PyErr_SetString(PyExc_ValueError, "owners: keys must be a 2-D array of 64-bit words");
        return NULL;
    }
    Py_ssize_t rows = view.shape[0];
    int W = (int)view.shape[1];
    uint32_t *out = malloc(sizeof(uint32_t) * (size_t)(rows > 0 ? rows : 1));
    if (!out) {
        PyBuffer_Release(&view);
        return PyErr_NoMemory();
    }
    for (Py_ssize_t i = 0; i < rows; ++i)
        out[i] = (uint32_t)owner_of(key_hash((const uint64_t *)view.buf + (size_t)i * (size_t)W,
                                             W), n_owners);
    PyBuffer_Release(&view);
    return wrap(out, rows * 4);
}
