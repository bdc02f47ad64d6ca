/*
 * The plain place/transition subset of PNML, scanned in C (see io/pnml_fast.py).
 *
 * scan(data) takes bytes that expat has already parsed without error (so they are
 * well formed, with no DTD) and returns the elements of a plain P/T net:
 *   (net_id, net_name, place_ids, place_names, place_markings, transition_ids,
 *    transition_names, arcs, n_arcs)
 * with arcs n_arcs int64 sources, then targets, then weights, as bytes (a place by its
 * index, a transition t as -1 - t); a label is None when absent, else the text of its
 * <text>, stripped as str.strip() would.  It returns None for anything outside
 * the subset that io/pnml_fast.py's Python reader accepts (another element, a
 * reference node, an arc type, petrikit's own part, a prefixed name, a comment, a
 * character reference, a processing instruction after the declaration): the caller
 * then reads the file the careful way.  It follows that reader rule for rule, and
 * the tests compare the two on the contest's models.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

enum { K_NONE, K_PNML, K_NET, K_PAGE, K_PLACE, K_TRANSITION, K_ARC, K_NAME, K_TEXT,
       K_MARKING, K_INSCRIPTION, K_GRAPHICS, K_TOOL, K_OTHER };

#define MAX_DEPTH 256

static int kind_of(const char *s, Py_ssize_t n) {
#define IS(lit) (n == (Py_ssize_t)sizeof(lit) - 1 && memcmp(s, lit, n) == 0)
    if (IS("pnml")) return K_PNML;
    if (IS("net")) return K_NET;
    if (IS("page")) return K_PAGE;
    if (IS("place")) return K_PLACE;
    if (IS("transition")) return K_TRANSITION;
    if (IS("arc")) return K_ARC;
    if (IS("name")) return K_NAME;
    if (IS("text")) return K_TEXT;
    if (IS("initialMarking")) return K_MARKING;
    if (IS("inscription")) return K_INSCRIPTION;
    if (IS("graphics")) return K_GRAPHICS;
    if (IS("toolspecific")) return K_TOOL;
    return K_OTHER;
#undef IS
}

static inline int is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

typedef struct { const char *s; Py_ssize_t n; int set; } Str;

static PyObject *str_or_none(Str v) {
    if (!v.set) Py_RETURN_NONE;
    return PyUnicode_DecodeUTF8(v.s, v.n, "strict");
}

/* A label's text as Python's str.strip() leaves it: the only whitespace XML allows
   unescaped is space, tab, LF and CR; a non-ASCII character at either end might be
   whitespace to Python (U+00A0 ...), so then the text is not stripped here (*unsure). */
static Str stripped(Str v, int *unsure) {
    if (!v.set) return v;
    while (v.n && is_space(v.s[0])) { ++v.s; --v.n; }
    while (v.n && is_space(v.s[v.n - 1])) --v.n;
    if (v.n && ((unsigned char)v.s[0] >= 0x80 || (unsigned char)v.s[v.n - 1] >= 0x80))
        *unsure = 1;
    return v;
}

typedef struct { int kind; Str id, a, b, c; } Rec;   /* a page, place, transition or arc */

typedef struct {
    Rec *recs;
    Py_ssize_t n_recs, cap;
    Str net_id, net_name;
    int nets;
    /* the record being read */
    int owner;                  /* K_PLACE, K_TRANSITION, K_ARC, or K_NONE */
    Str id, a, b, c;            /* place: name, marking; transition: name; arc: src, dst, ins */
    int label;                  /* the label being read, K_NONE outside one */
    Str value;                  /* its <text> */
    int in_text;
    int unsure;                 /* a text whose stripping is left to Python */
} Scan;

static int ends_with(Str v, const char *suffix) {
    Py_ssize_t n = v.n;
    while (n > 0 && v.s[n - 1] == '/') --n;
    Py_ssize_t k = (Py_ssize_t)strlen(suffix);
    return n >= k && memcmp(v.s + n - k, suffix, (size_t)k) == 0;
}

/* Close the record being read: keep it.  -1 when out of memory. */
static int keep(Scan *sc, int kind, Str id, Str a, Str b, Str c) {
    if (sc->n_recs == sc->cap) {
        Py_ssize_t cap = sc->cap ? sc->cap * 2 : 1024;
        Rec *more = realloc(sc->recs, sizeof(Rec) * (size_t)cap);
        if (!more) return -1;
        sc->recs = more;
        sc->cap = cap;
    }
    Rec r = {kind, id, a, b, c};
    sc->recs[sc->n_recs++] = r;
    return 0;
}

static int flush(Scan *sc) {
    if (sc->owner == K_NONE) return 0;
    if (sc->owner != K_ARC) {       /* an arc's a and b are its source and target ids */
        sc->a = stripped(sc->a, &sc->unsure);
        sc->b = stripped(sc->b, &sc->unsure);
    }
    sc->c = stripped(sc->c, &sc->unsure);
    int kind = sc->owner;
    sc->owner = K_NONE;
    return keep(sc, kind, sc->id, sc->a, sc->b, sc->c);
}

/* ------------------------------------------------------------ ids, by hashing */

static uint64_t hash_str(Str v) {
    uint64_t h = 1469598103934665603ULL;
    for (Py_ssize_t k = 0; k < v.n; ++k) h = (h ^ (unsigned char)v.s[k]) * 1099511628211ULL;
    return h;
}

typedef struct { Py_ssize_t *slot; size_t mask; const Rec *recs; } Index;

/* Every id into the table; 0, or 1 when one is used twice, -1 without memory. */
static int index_ids(Index *ix, const Rec *recs, Py_ssize_t n) {
    size_t size = 16;
    while (size < (size_t)n * 2 + 16) size <<= 1;
    ix->slot = malloc(sizeof(Py_ssize_t) * size);
    if (!ix->slot) return -1;
    for (size_t k = 0; k < size; ++k) ix->slot[k] = -1;
    ix->mask = size - 1;
    ix->recs = recs;
    for (Py_ssize_t r = 0; r < n; ++r) {
        size_t h = hash_str(recs[r].id) & ix->mask;
        while (ix->slot[h] >= 0) {
            Str o = recs[ix->slot[h]].id;
            if (o.n == recs[r].id.n && memcmp(o.s, recs[r].id.s, (size_t)o.n) == 0) return 1;
            h = (h + 1) & ix->mask;
        }
        ix->slot[h] = r;
    }
    return 0;
}

static Py_ssize_t find_id(const Index *ix, Str v) {
    size_t h = hash_str(v) & ix->mask;
    while (ix->slot[h] >= 0) {
        Str o = ix->recs[ix->slot[h]].id;
        if (o.n == v.n && memcmp(o.s, v.s, (size_t)o.n) == 0) return ix->slot[h];
        h = (h + 1) & ix->mask;
    }
    return -1;
}

/* An arc weight as the Python reader reads it: absent or empty is 1, else at most 18
   ASCII digits (anything else: -1, and the reader words the error). */
static int64_t weight_of(Str v) {
    if (!v.set || v.n == 0) return 1;
    if (v.n > 18) {
        Py_ssize_t z = 0;
        while (z < v.n && v.s[z] == '0') ++z;
        if (v.n - z > 18) return -1;
    }
    int64_t w = 0;
    for (Py_ssize_t k = 0; k < v.n; ++k) {
        if (v.s[k] < '0' || v.s[k] > '9') return -1;
        w = w * 10 + (v.s[k] - '0');
    }
    return w;
}

enum { OK = 0, OUTSIDE = 1, PYERR = 2 };

static PyObject *scan(PyObject *self, PyObject *arg) {
    (void)self;
    Py_buffer view;
    if (PyObject_GetBuffer(arg, &view, PyBUF_SIMPLE) < 0) return NULL;
    const char *d = view.buf;
    const Py_ssize_t n = view.len;
    Scan sc;
    memset(&sc, 0, sizeof sc);
    Index ix = {NULL, 0, NULL};
    int stack[MAX_DEPTH];
    int depth = 0, skip = 0, status = OK;
    PyObject *result = NULL;
    if (memchr(d, '&', (size_t)n)) { status = OUTSIDE; goto out; }   /* references */
    Py_ssize_t i = 0;
    if (n >= 3 && (unsigned char)d[0] == 0xEF && (unsigned char)d[1] == 0xBB &&
        (unsigned char)d[2] == 0xBF)
        i = 3;                                                      /* a UTF-8 BOM */
    while (i < n && is_space(d[i])) ++i;
    if (i + 5 <= n && memcmp(d + i, "<?xml", 5) == 0) {
        const char *end = NULL;
        for (Py_ssize_t k = i + 5; k + 1 < n; ++k)
            if (d[k] == '?' && d[k + 1] == '>') { end = d + k; break; }
        if (!end) { status = OUTSIDE; goto out; }
        Py_ssize_t stop = end - d;
        /* only UTF-8 (or ASCII, or nothing said): the slices are decoded as UTF-8 */
        const char *enc = NULL;
        for (Py_ssize_t k = i; k + 8 < stop; ++k)
            if (memcmp(d + k, "encoding", 8) == 0) { enc = d + k + 8; break; }
        if (enc) {
            while (enc < end && (is_space(*enc) || *enc == '=')) ++enc;
            if (enc < end && (*enc == '"' || *enc == '\'')) ++enc;
            if (!(strncasecmp(enc, "utf-8", 5) == 0 || strncasecmp(enc, "utf8", 4) == 0 ||
                  strncasecmp(enc, "us-ascii", 8) == 0 || strncasecmp(enc, "ascii", 5) == 0)) {
                /* another encoding (ISO-8859-1 ...) reads as UTF-8 only when all ASCII */
                for (Py_ssize_t k = 0; k < n; ++k)
                    if ((unsigned char)d[k] >= 0x80) { status = OUTSIDE; goto out; }
            }
        }
        i = stop + 2;
    }
    while (i < n) {
        if (d[i] != '<') {                       /* character data up to the next tag */
            const char *lt = memchr(d + i, '<', (size_t)(n - i));
            Py_ssize_t stop = lt ? lt - d : n;
            if (!skip && sc.in_text) {
                /* expat turns CR LF into LF: a CR here would read differently */
                if (sc.value.set || memchr(d + i, '\r', (size_t)(stop - i)))
                    { status = OUTSIDE; goto out; }
                sc.value.s = d + i;
                sc.value.n = stop - i;
                sc.value.set = 1;
            }
            i = stop;
            continue;
        }
        if (i + 1 >= n) { status = OUTSIDE; goto out; }
        char c1 = d[i + 1];
        if (c1 == '!' && i + 3 < n && d[i + 2] == '-' && d[i + 3] == '-') {
            /* a comment (expat checked it): skipped; one inside a <text> splits it into
               two runs of characters, which the check above refuses */
            Py_ssize_t k = i + 4;
            while (k + 2 < n && !(d[k] == '-' && d[k + 1] == '-' && d[k + 2] == '>')) ++k;
            if (k + 2 >= n) { status = OUTSIDE; goto out; }
            i = k + 3;
            continue;
        }
        if (c1 == '!' || c1 == '?') { status = OUTSIDE; goto out; }  /* CDATA, PIs */
        int closing = c1 == '/';
        Py_ssize_t j = i + 1 + closing;
        Py_ssize_t name_at = j;
        while (j < n && !is_space(d[j]) && d[j] != '>' && d[j] != '/') ++j;
        Py_ssize_t name_len = j - name_at;
        if (memchr(d + name_at, ':', (size_t)name_len)) { status = OUTSIDE; goto out; }
        int kind = kind_of(d + name_at, name_len);
        Str id = {0}, source = {0}, target = {0}, type = {0}, tool = {0};
        int empty = 0;
        /* the attributes (an end tag has none) */
        for (;;) {
            while (j < n && is_space(d[j])) ++j;
            if (j >= n) { status = OUTSIDE; goto out; }
            if (d[j] == '>') { ++j; break; }
            if (d[j] == '/') { empty = 1; j += 2; break; }
            Py_ssize_t an = j;
            while (j < n && d[j] != '=' && !is_space(d[j])) ++j;
            Py_ssize_t alen = j - an;
            while (j < n && (is_space(d[j]) || d[j] == '=')) ++j;
            if (j >= n || (d[j] != '"' && d[j] != '\'')) { status = OUTSIDE; goto out; }
            char q = d[j++];
            const char *end = memchr(d + j, q, (size_t)(n - j));
            if (!end) { status = OUTSIDE; goto out; }
            Str v = {d + j, end - (d + j), 1};
            j = end - d + 1;
            /* expat normalises tabs and line breaks in attribute values to spaces */
            for (Py_ssize_t k = 0; k < v.n; ++k)
                if (v.s[k] == '<' || v.s[k] == '\t' || v.s[k] == '\n' || v.s[k] == '\r')
                    { status = OUTSIDE; goto out; }
            if (alen == 2 && memcmp(d + an, "id", 2) == 0) id = v;
            else if (alen == 6 && memcmp(d + an, "source", 6) == 0) source = v;
            else if (alen == 6 && memcmp(d + an, "target", 6) == 0) target = v;
            else if (alen == 4 && memcmp(d + an, "type", 4) == 0) type = v;
            else if (alen == 4 && memcmp(d + an, "tool", 4) == 0) tool = v;
        }
        i = j;
        if (!closing) {                          /* ---------------- a start tag */
            if (skip) { skip += empty ? 0 : 1; continue; }
            int parent = depth ? stack[depth - 1] : K_NONE;
            if (kind == K_GRAPHICS || kind == K_TOOL) {
                if (sc.in_text) { status = OUTSIDE; goto out; }   /* text around it */
                if (kind == K_TOOL && tool.set && tool.n == 8 && memcmp(tool.s, "petrikit", 8) == 0)
                    { status = OUTSIDE; goto out; }         /* petrikit's own part */
                if (!empty) skip = 1;
                continue;
            }
            if (parent == K_NONE) {
                if (kind != K_PNML) { status = OUTSIDE; goto out; }
            } else if (parent == K_PNML) {
                if (kind != K_NET || ++sc.nets > 1 ||
                    !(ends_with(type, "ptnet") || ends_with(type, "PTNet") ||
                      ends_with(type, "pnmlcoremodel")))
                    { status = OUTSIDE; goto out; }
                sc.net_id = id;
            } else if ((parent == K_NET || parent == K_PAGE) &&
                       (kind == K_PAGE || kind == K_PLACE || kind == K_TRANSITION ||
                        kind == K_ARC)) {
                if (!id.set || id.n == 0) { status = OUTSIDE; goto out; }
                if (flush(&sc) < 0) { PyErr_NoMemory(); status = PYERR; goto out; }
                if (kind == K_PAGE) {
                    Str none = {0};
                    if (keep(&sc, K_PAGE, id, none, none, none) < 0)
                        { PyErr_NoMemory(); status = PYERR; goto out; }
                } else {
                    if (kind == K_ARC && (!source.set || !source.n || !target.set || !target.n))
                        { status = OUTSIDE; goto out; }
                    sc.owner = kind;
                    sc.id = id;
                    memset(&sc.a, 0, sizeof sc.a);
                    memset(&sc.b, 0, sizeof sc.b);
                    memset(&sc.c, 0, sizeof sc.c);
                    if (kind == K_ARC) { sc.a = source; sc.b = target; }
                }
            } else if ((kind == K_NAME || kind == K_MARKING || kind == K_INSCRIPTION) &&
                       (parent == K_PLACE || parent == K_TRANSITION || parent == K_ARC ||
                        ((parent == K_NET || parent == K_PAGE) && kind == K_NAME))) {
                int allowed = parent == K_PLACE ? (kind == K_NAME || kind == K_MARKING) :
                              parent == K_TRANSITION ? kind == K_NAME :
                              parent == K_ARC ? kind == K_INSCRIPTION : kind == K_NAME;
                if (!allowed) { status = OUTSIDE; goto out; }
                sc.label = kind;
                memset(&sc.value, 0, sizeof sc.value);
            } else if (kind == K_TEXT && (parent == K_NAME || parent == K_MARKING ||
                                          parent == K_INSCRIPTION) && sc.label != K_NONE) {
                if (sc.value.set) { status = OUTSIDE; goto out; }   /* two <text> */
                sc.in_text = 1;
            } else {
                status = OUTSIDE;
                goto out;
            }
            if (depth >= MAX_DEPTH) { status = OUTSIDE; goto out; }
            stack[depth++] = kind;
            if (!empty) continue;
            /* <x/>: closed at once, below */
        } else if (skip) {
            --skip;
            continue;
        }
        /* ------------------------------------------------------------ an end tag */
        if (depth == 0) { status = OUTSIDE; goto out; }
        int ending = stack[--depth];
        if (ending == K_TEXT) {
            sc.in_text = 0;
            if (!sc.value.set) { sc.value.s = d; sc.value.n = 0; sc.value.set = 1; }
        } else if (ending == K_NAME || ending == K_MARKING || ending == K_INSCRIPTION) {
            if (sc.label != K_NONE) {
                int owner = depth ? stack[depth - 1] : K_NONE;
                if (!sc.value.set && ending != K_NAME) { status = OUTSIDE; goto out; }
                if (owner == K_PLACE) {
                    if (ending == K_NAME) sc.a = sc.value; else sc.b = sc.value;
                } else if (owner == K_TRANSITION) {
                    sc.a = sc.value;
                } else if (owner == K_ARC) {
                    sc.c = sc.value;
                } else if (owner == K_NET) {
                    sc.net_name = sc.value;
                }
                sc.label = K_NONE;
                memset(&sc.value, 0, sizeof sc.value);
            }
        }
    }
    if (depth != 0 || skip) { status = OUTSIDE; goto out; }
    if (flush(&sc) < 0) { PyErr_NoMemory(); status = PYERR; goto out; }
    if (sc.nets != 1 || sc.unsure) { status = OUTSIDE; goto out; }
    sc.net_name = stripped(sc.net_name, &sc.unsure);
    if (sc.unsure) { status = OUTSIDE; goto out; }
    {
        int dup = index_ids(&ix, sc.recs, sc.n_recs);
        if (dup < 0) { PyErr_NoMemory(); status = PYERR; goto out; }
        if (dup) { status = OUTSIDE; goto out; }        /* an id twice: the reader says */
        Py_ssize_t n_p = 0, n_t = 0, n_a = 0;
        for (Py_ssize_t r = 0; r < sc.n_recs; ++r) {
            int k = sc.recs[r].kind;
            n_p += k == K_PLACE;
            n_t += k == K_TRANSITION;
            n_a += k == K_ARC;
        }
        /* per record: its index among the places (>= 0) or transitions (-1 - index) */
        int64_t *code = malloc(sizeof(int64_t) * (size_t)(sc.n_recs + 1));
        PyObject *codes = PyBytes_FromStringAndSize(NULL, (Py_ssize_t)(3 * n_a * 8));
        PyObject *p_ids = PyList_New(n_p), *p_names = PyList_New(n_p), *p_marks = PyList_New(n_p);
        PyObject *t_ids = PyList_New(n_t), *t_names = PyList_New(n_t);
        if (!code || !codes || !p_ids || !p_names || !p_marks || !t_ids || !t_names) {
            free(code);
            Py_XDECREF(codes); Py_XDECREF(p_ids); Py_XDECREF(p_names); Py_XDECREF(p_marks);
            Py_XDECREF(t_ids); Py_XDECREF(t_names);
            if (!PyErr_Occurred()) PyErr_NoMemory();
            status = PYERR;
            goto out;
        }
        int64_t *src = (int64_t *)PyBytes_AS_STRING(codes), *dst = src + n_a, *w = dst + n_a;
        Py_ssize_t ip = 0, it = 0, ia = 0;
        int bad = 0;
        for (Py_ssize_t r = 0; r < sc.n_recs && !bad; ++r) {
            const Rec *rec = &sc.recs[r];
            code[r] = INT64_MIN;
            if (rec->kind == K_PLACE) {
                code[r] = ip;
                PyObject *a = str_or_none(rec->id), *b = str_or_none(rec->a),
                         *c = str_or_none(rec->b);
                if (!a || !b || !c) { Py_XDECREF(a); Py_XDECREF(b); Py_XDECREF(c); bad = 2; break; }
                PyList_SET_ITEM(p_ids, ip, a);
                PyList_SET_ITEM(p_names, ip, b);
                PyList_SET_ITEM(p_marks, ip, c);
                ++ip;
            } else if (rec->kind == K_TRANSITION) {
                code[r] = -1 - it;
                PyObject *a = str_or_none(rec->id), *b = str_or_none(rec->a);
                if (!a || !b) { Py_XDECREF(a); Py_XDECREF(b); bad = 2; break; }
                PyList_SET_ITEM(t_ids, it, a);
                PyList_SET_ITEM(t_names, it, b);
                ++it;
            }
        }
        for (Py_ssize_t r = 0; r < sc.n_recs && !bad; ++r) {
            const Rec *rec = &sc.recs[r];
            if (rec->kind != K_ARC) continue;
            Py_ssize_t s_at = find_id(&ix, rec->a), d_at = find_id(&ix, rec->b);
            int64_t wt = weight_of(rec->c);
            if (s_at < 0 || d_at < 0 || code[s_at] == INT64_MIN || code[d_at] == INT64_MIN ||
                (code[s_at] >= 0) == (code[d_at] >= 0) || wt < 1) {
                bad = 1;                /* a reference, a page, two places, a 0 weight */
                break;
            }
            src[ia] = code[s_at];
            dst[ia] = code[d_at];
            w[ia] = wt;
            ++ia;
        }
        free(code);
        if (bad) {
            Py_DECREF(codes); Py_DECREF(p_ids); Py_DECREF(p_names); Py_DECREF(p_marks);
            Py_DECREF(t_ids); Py_DECREF(t_names);
            status = bad == 2 ? PYERR : OUTSIDE;
            goto out;
        }
        result = Py_BuildValue("(NNNNNNNNn)", str_or_none(sc.net_id), str_or_none(sc.net_name),
                               p_ids, p_names, p_marks, t_ids, t_names, codes, n_a);
    }
out:
    PyBuffer_Release(&view);
    free(sc.recs);
    free(ix.slot);
    if (status == PYERR) {
        if (PyErr_ExceptionMatches(PyExc_UnicodeDecodeError)) {   /* not UTF-8 after all */
            PyErr_Clear();
            Py_RETURN_NONE;
        }
        return NULL;
    }
    if (status == OUTSIDE) Py_RETURN_NONE;
    return result;
}

static PyMethodDef methods[] = {
    {"scan", scan, METH_O,
     "The plain P/T elements of a PNML document expat has accepted, or None."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_pnmlscan",
                                    "A C scanner for plain P/T PNML.", -1, methods};

PyMODINIT_FUNC PyInit__pnmlscan(void) { return PyModule_Create(&module); }
