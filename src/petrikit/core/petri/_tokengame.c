/*
 * The token game of plain immediate nets, in C: petrikit's runner hands a
 * whole batch of firings to this kernel when the net has no colors, no time,
 * no events and the conflict policy is the built-in priority or random one.
 *
 * Only transitions that share a place with the fired one are re-checked
 * (incremental enabling); the enabled set is a bitset over transitions sorted
 * by (priority descending, definition order), so the candidates of the
 * highest priority are the set bits of the first non-empty priority group.
 * The random policy draws with splitmix64 and Lemire's multiply-shift, the
 * same arithmetic as RandomPolicy in runner.py, so both paths give the same
 * firing sequence for the same seed.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    Py_buffer view;
    int64_t *data;
    Py_ssize_t len;
} vec;

enum { BUDGET = 0, DEAD = 1, OVERFLOW = 2 };

/* int64 and nothing else: 8-byte items are not enough (float64 is 8 bytes too) */
static int is_int64(const Py_buffer *view) {
    const char *f = view->format;
    if (f == NULL) return 0;
    if (*f == '@' || *f == '=' || *f == '<' || *f == '>' || *f == '!') ++f;
    return (f[0] == 'q' || f[0] == 'l') && f[1] == '\0' && view->itemsize == 8;
}

static int get_vec(PyObject *obj, vec *v, int writable, const char *name) {
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, &v->view, flags) < 0) return -1;
    if (v->view.ndim != 1 || !is_int64(&v->view)) {
        PyErr_Format(PyExc_TypeError, "%s must be a 1-D int64 array", name);
        PyBuffer_Release(&v->view);
        return -1;
    }
    v->data = (int64_t *)v->view.buf;
    v->len = v->view.shape[0];
    return 0;
}

static inline uint64_t splitmix64(uint64_t *state) {
    uint64_t z = (*state += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

static inline uint64_t below(uint64_t *state, uint64_t n) {
    return (uint64_t)(((__uint128_t)splitmix64(state) * n) >> 64);
}

/* position of the k-th (0-based) set bit in [start, end) of the bitset */
static int64_t select_bit(const uint64_t *bits, int64_t start, int64_t end, uint64_t k) {
    int64_t w = start >> 6, last = (end - 1) >> 6;
    for (; w <= last; ++w) {
        uint64_t word = bits[w];
        if (w == (start >> 6)) word &= ~0ULL << (start & 63);
        if (w == last && (end & 63)) word &= (1ULL << (end & 63)) - 1;
        uint64_t c = (uint64_t)__builtin_popcountll(word);
        if (k < c) {
            while (k--) word &= word - 1;
            return (w << 6) + __builtin_ctzll(word);
        }
        k -= c;
    }
    return -1;
}

static PyObject *run(PyObject *self, PyObject *args) {
    PyObject *o[16], *trace_obj;
    int policy;
    unsigned long long state_in;
    long long max_steps;
    if (!PyArg_ParseTuple(args, "OOOOOOOOOOOOOOOOiKLO", &o[0], &o[1], &o[2], &o[3], &o[4],
                          &o[5], &o[6], &o[7], &o[8], &o[9], &o[10], &o[11], &o[12], &o[13],
                          &o[14], &o[15], &policy, &state_in, &max_steps, &trace_obj))
        return NULL;
    static const char *names[16] = {"counts", "in_ptr", "in_place", "in_w", "d_ptr", "d_place",
                                    "d_val", "a_ptr", "a_t", "pos_of", "trans_at", "group_of",
                                    "group_start", "h_ptr", "h_place", "h_w"};
    vec v[16];
    vec trace;
    int have_trace = trace_obj != Py_None;
    int got = 0;
    PyObject *result = NULL;
    for (; got < 16; ++got)
        if (get_vec(o[got], &v[got], got == 0, names[got]) < 0) goto done;
    if (have_trace && get_vec(trace_obj, &trace, 1, "trace") < 0) goto done;
    if (have_trace && trace.len < max_steps) {
        PyErr_SetString(PyExc_ValueError, "trace is shorter than max_steps");
        PyBuffer_Release(&trace.view);
        goto done;
    }
    {   /* the tables come from Python: check every length and index before trusting it */
        const char *bad = NULL;
        Py_ssize_t P = v[0].len, T = v[9].len;
        int64_t G = v[12].len - 1;
        if (max_steps < 0) bad = "max_steps is negative";
        else if (policy != 0 && policy != 1) bad = "policy must be 0 (priority) or 1 (random)";
        else if (v[1].len != T + 1 || v[4].len != T + 1 || v[7].len != T + 1 ||
                 v[13].len != T + 1)
            bad = "in_ptr, d_ptr, a_ptr and h_ptr need one entry per transition plus one";
        else if (v[14].len != v[15].len) bad = "inhibitor arrays differ in length";
        else if (v[10].len != T || v[11].len != T) bad = "trans_at and group_of need one "
                                                        "entry per transition";
        else if (v[2].len != v[3].len || v[5].len != v[6].len) bad = "arc arrays differ in "
                                                                     "length";
        else if (G < 0 || (T > 0 && G < 1)) bad = "group_start is too short";
        for (int k = 1; !bad && k <= 13; k += 3) {        /* in_ptr, d_ptr, a_ptr, h_ptr */
            if (k == 10) continue;
            const int64_t *ptr = v[k].data;
            Py_ssize_t end = v[k + 1].len;
            if (ptr[0] != 0) bad = "an offset array must start at 0";
            for (Py_ssize_t t = 0; !bad && t < T; ++t)
                if (ptr[t] > ptr[t + 1] || ptr[t + 1] > end)
                    bad = "offsets are not increasing within their arrays";
        }
        for (Py_ssize_t i = 0; !bad && i < v[2].len; ++i)
            if (v[2].data[i] < 0 || v[2].data[i] >= P || v[3].data[i] < 0)
                bad = "an input arc names no place or has a negative weight";
        for (Py_ssize_t i = 0; !bad && i < v[5].len; ++i)
            if (v[5].data[i] < 0 || v[5].data[i] >= P) bad = "a change names no place";
        for (Py_ssize_t i = 0; !bad && i < v[14].len; ++i)
            if (v[14].data[i] < 0 || v[14].data[i] >= P || v[15].data[i] < 1)
                bad = "an inhibitor arc names no place or has a weight below 1";
        for (Py_ssize_t i = 0; !bad && i < v[8].len; ++i)
            if (v[8].data[i] < 0 || v[8].data[i] >= T) bad = "an affected entry names no "
                                                             "transition";
        for (Py_ssize_t t = 0; !bad && t < T; ++t)
            if (v[9].data[t] < 0 || v[9].data[t] >= T || v[10].data[t] < 0 ||
                v[10].data[t] >= T || v[9].data[v[10].data[t]] != t ||
                v[11].data[t] < 0 || v[11].data[t] >= G)
                bad = "pos_of, trans_at and group_of do not describe one ordering";
        for (int64_t g = 0; !bad && g < G; ++g)
            if (v[12].data[g] > v[12].data[g + 1]) bad = "group_start is not increasing";
        if (!bad && G >= 0 && (v[12].data[0] != 0 || v[12].data[G] != T))
            bad = "group_start must run from 0 to the number of transitions";
        for (int64_t g = 0; !bad && g < G; ++g)
            for (int64_t pos = v[12].data[g]; !bad && pos < v[12].data[g + 1]; ++pos)
                if (v[11].data[pos] != g) bad = "group_of disagrees with group_start";
        for (Py_ssize_t p = 0; !bad && p < P; ++p)
            if (v[0].data[p] < 0) bad = "a count is negative";
        if (bad) {
            PyErr_Format(PyExc_ValueError, "run: %s", bad);
            if (have_trace) PyBuffer_Release(&trace.view);
            goto done;
        }
    }
    {
        int64_t *counts = v[0].data, *in_ptr = v[1].data, *in_place = v[2].data,
                *in_w = v[3].data, *d_ptr = v[4].data, *d_place = v[5].data, *d_val = v[6].data,
                *a_ptr = v[7].data, *a_t = v[8].data, *pos_of = v[9].data,
                *trans_at = v[10].data, *group_of = v[11].data, *group_start = v[12].data,
                *h_ptr = v[13].data, *h_place = v[14].data, *h_w = v[15].data;
        int64_t nt = v[9].len, ng = v[12].len - 1;
        int64_t nwords = (nt + 63) / 64 + 1;
        uint64_t *bits = calloc((size_t)nwords, sizeof(uint64_t));
        int64_t *gcount = calloc((size_t)(ng > 0 ? ng : 1), sizeof(int64_t));
        uint64_t state = (uint64_t)state_in;
        long long fired = 0;
        int status = BUDGET;  /* BUDGET used up, DEAD (nothing enabled), count OVERFLOW */
        if (!bits || !gcount) {
            free(bits);
            free(gcount);
            PyErr_NoMemory();
            if (have_trace) PyBuffer_Release(&trace.view);
            goto done;
        }
        Py_BEGIN_ALLOW_THREADS
        for (int64_t t = 0; t < nt; ++t) {
            int ok = 1;
            for (int64_t a = in_ptr[t]; a < in_ptr[t + 1]; ++a)
                if (counts[in_place[a]] < in_w[a]) { ok = 0; break; }
            for (int64_t h = h_ptr[t]; ok && h < h_ptr[t + 1]; ++h)
                if (counts[h_place[h]] >= h_w[h]) ok = 0;
            if (ok) {
                int64_t pos = pos_of[t];
                bits[pos >> 6] |= 1ULL << (pos & 63);
                gcount[group_of[pos]]++;
            }
        }
        while (fired < max_steps) {
            int64_t g = 0;
            while (g < ng && gcount[g] == 0) ++g;
            if (g == ng) { status = DEAD; break; }
            int64_t pos;
            if (policy == 1 && gcount[g] > 1)
                pos = select_bit(bits, group_start[g], group_start[g + 1],
                                 below(&state, (uint64_t)gcount[g]));
            else
                pos = select_bit(bits, group_start[g], group_start[g + 1], 0);
            int64_t t = trans_at[pos];
            int overflow = 0;
            for (int64_t d = d_ptr[t]; d < d_ptr[t + 1]; ++d) {
                if (d_val[d] > 0 && counts[d_place[d]] > INT64_MAX - d_val[d]) overflow = 1;
            }
            if (overflow) { status = OVERFLOW; break; }
            for (int64_t d = d_ptr[t]; d < d_ptr[t + 1]; ++d) counts[d_place[d]] += d_val[d];
            if (have_trace) trace.data[fired] = t;
            ++fired;
            for (int64_t a = a_ptr[t]; a < a_ptr[t + 1]; ++a) {
                int64_t u = a_t[a];
                int ok = 1;
                for (int64_t i = in_ptr[u]; i < in_ptr[u + 1]; ++i)
                    if (counts[in_place[i]] < in_w[i]) { ok = 0; break; }
                for (int64_t h = h_ptr[u]; ok && h < h_ptr[u + 1]; ++h)
                    if (counts[h_place[h]] >= h_w[h]) ok = 0;
                int64_t p2 = pos_of[u];
                uint64_t mask = 1ULL << (p2 & 63);
                int was = (bits[p2 >> 6] & mask) != 0;
                if (ok && !was) { bits[p2 >> 6] |= mask; gcount[group_of[p2]]++; }
                else if (!ok && was) { bits[p2 >> 6] &= ~mask; gcount[group_of[p2]]--; }
            }
        }
        Py_END_ALLOW_THREADS
        free(bits);
        free(gcount);
        if (have_trace) PyBuffer_Release(&trace.view);
        result = Py_BuildValue("LKi", fired, (unsigned long long)state, status);
    }
done:
    for (int i = 0; i < got; ++i) PyBuffer_Release(&v[i].view);
    return result;
}

static PyMethodDef methods[] = {
    {"run", run, METH_VARARGS, "Fire up to max_steps transitions of a plain immediate net."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_tokengame",
                                    "C kernel of petrikit's token game.", -1, methods};

PyMODINIT_FUNC PyInit__tokengame(void) {
    PyObject *m = PyModule_Create(&module);
    if (m == NULL) return NULL;
    if (PyModule_AddIntConstant(m, "BUDGET", BUDGET) < 0 ||
        PyModule_AddIntConstant(m, "DEAD", DEAD) < 0 ||
        PyModule_AddIntConstant(m, "OVERFLOW", OVERFLOW) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
