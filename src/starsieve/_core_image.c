/*
 * The catalog image (ss_image.c): opened once and kept, its header, queries and pairs, its CRC.
 */
#include "_core.h"

/* ---- an opened image kept for many calls (the matcher's database) ---- */

typedef struct {
    ss_image img, tier;
    ss_patterns patterns;
    PyObject *owner;         /* the bytes the image points into */
    PyObject *pattern_owner; /* ... and those its pattern table does (or NULL) */
    PyObject *tier_owner;    /* ... and those of its verification tier (or NULL) */
    int is_flight;           /* opened by ss_flight_open: the images are fl's, in the buffer `view` holds */
    ss_flight fl;
    Py_buffer view;
} image_handle;

static void handle_free(PyObject *cap)
{
    image_handle *h = (image_handle *)PyCapsule_GetPointer(cap, "starsieve.image");
    if (!h) return;
    Py_XDECREF(h->owner);
    Py_XDECREF(h->pattern_owner);
    Py_XDECREF(h->tier_owner);
    if (h->is_flight) PyBuffer_Release(&h->view);
    PyMem_Free(h);
}

/* image_handle(bytes[, (table, bits, longest_run, patterns, fov_min_deg, fov_max_deg) or None[, tier]]) ->
 * capsule: the image validated once, with its pattern table attached (table: the 2^bits uint32 keys then the
 * 4 x 2^bits uint32 records, native order; ss_patterns_attach checks it) and its verification tier (the bytes
 * of another image: ss_tier_attach) */
static PyObject *py_image_handle(PyObject *self, PyObject *args)
{
    PyObject *bytes, *pat = NULL, *table = NULL, *tier = NULL;
    (void)self;
    if (!PyArg_ParseTuple(args, "O!|OO!", &PyBytes_Type, &bytes, &pat, &PyBytes_Type, &tier)) return NULL;
    if (pat == Py_None) pat = NULL;
    if (pat && !PyTuple_Check(pat)) {
        PyErr_SetString(PyExc_TypeError, "image_handle: the pattern table is a tuple or None");
        return NULL;
    }
    image_handle *h = PyMem_Malloc(sizeof *h);
    if (!h) return PyErr_NoMemory();
    memset(h, 0, sizeof *h);
    int st = ss_image_open(PyBytes_AS_STRING(bytes), (size_t)PyBytes_GET_SIZE(bytes), &h->img);
    if (!st && tier) {
        st = ss_image_open(PyBytes_AS_STRING(tier), (size_t)PyBytes_GET_SIZE(tier), &h->tier);
        if (!st) st = ss_tier_attach(&h->img, &h->tier);
    }
    if (!st && pat) {
        long long n_pat;
        if (!PyArg_ParseTuple(pat, "O!iiLdd", &PyBytes_Type, &table, &h->patterns.bits, &h->patterns.longest_run,
                              &n_pat, &h->patterns.fov_min_deg, &h->patterns.fov_max_deg)) {
            PyMem_Free(h);
            return NULL;
        }
        h->patterns.patterns = (int64_t)n_pat;
        if (h->patterns.bits < 4 || h->patterns.bits > 28 ||
            PyBytes_GET_SIZE(table) != (Py_ssize_t)20 * ((Py_ssize_t)1 << h->patterns.bits)) {
            st = SS_EDOMAIN;
        } else {
            const uint32_t *t = (const uint32_t *)(const void *)PyBytes_AS_STRING(table);
            h->patterns.keys = t;
            h->patterns.stars = t + ((size_t)1 << h->patterns.bits);
            st = ss_patterns_attach(&h->img, &h->patterns);
        }
    }
    if (st) {
        PyMem_Free(h);
        return raise_status(st), NULL;
    }
    Py_INCREF(bytes);
    h->owner = bytes;
    Py_XINCREF(table);
    h->pattern_owner = table;
    Py_XINCREF(tier);
    h->tier_owner = tier;
    PyObject *cap = PyCapsule_New(h, "starsieve.image", handle_free);
    if (!cap) {
        Py_DECREF(bytes);
        Py_XDECREF(table);
        Py_XDECREF(tier);
        PyMem_Free(h);
    }
    return cap;
}

const ss_image *handle_image(PyObject *cap)
{
    image_handle *h = (image_handle *)PyCapsule_GetPointer(cap, "starsieve.image");
    return h ? (h->is_flight ? &h->fl.nav : &h->img) : NULL;
}

/* flight_handle(buffer) -> capsule: a flight image opened in place by ss_flight_open (every part checked, the
 * tier and the pattern table attached to the navigation image), the buffer held while the capsule lives: what
 * solve_pixels, identify and identify_track take as the image handle_image gives */
static PyObject *py_flight_handle(PyObject *self, PyObject *args)
{
    PyObject *obj;
    (void)self;
    if (!PyArg_ParseTuple(args, "O", &obj)) return NULL;
    image_handle *h = PyMem_Malloc(sizeof *h);
    if (!h) return PyErr_NoMemory();
    memset(h, 0, sizeof *h);
    if (PyObject_GetBuffer(obj, &h->view, PyBUF_SIMPLE) < 0) {
        PyMem_Free(h);
        return NULL;
    }
    int st;
    /* the buffer is held and the handle not yet shared: the check of every part (its CRC over the whole
     * image) runs without the GIL, beside the caller's other threads (the run's sha256) */
    Py_BEGIN_ALLOW_THREADS
    st = ss_flight_open(h->view.buf, (size_t)h->view.len, &h->fl);
    Py_END_ALLOW_THREADS
    if (st) {
        PyBuffer_Release(&h->view);
        PyMem_Free(h);
        return raise_status(st), NULL;
    }
    h->is_flight = 1;
    PyObject *cap = PyCapsule_New(h, "starsieve.image", handle_free);
    if (!cap) {
        PyBuffer_Release(&h->view);
        PyMem_Free(h);
    }
    return cap;
}

/* flight_search(capsule, width_px) -> {focal_px, focal_tolerance, fov_min_deg, fov_max_deg, stars, tier_stars,
 * tier_mag_limit, patterns, size}: ss_flight_search's one search over the flight image's range on a detector
 * width_px across, and what the image holds */
static PyObject *py_flight_search(PyObject *self, PyObject *args)
{
    PyObject *cap;
    int width;
    (void)self;
    if (!PyArg_ParseTuple(args, "Oi", &cap, &width)) return NULL;
    image_handle *h = (image_handle *)PyCapsule_GetPointer(cap, "starsieve.image");
    if (!h) return NULL;
    if (!h->is_flight) {
        PyErr_SetString(PyExc_TypeError, "flight_search: a handle of flight_handle()");
        return NULL;
    }
    double f = 0.0, tol = 0.0;
    int st = ss_flight_search(&h->fl, width, &f, &tol);
    if (st) return raise_status(st), NULL;
    const ss_flight *fl = &h->fl;
    return Py_BuildValue("{s:d,s:d,s:d,s:d,s:I,s:I,s:d,s:L,s:I}", "focal_px", f, "focal_tolerance", tol, "fov_min_deg",
                         (double)fl->fov_min_deg, "fov_max_deg", (double)fl->fov_max_deg, "stars", fl->nav.n_stars,
                         "tier_stars", fl->nav.tier ? fl->tier.n_stars : 0u, "tier_mag_limit",
                         (double)fl->tier_mag_limit, "patterns", (long long)(fl->nav.patterns ? fl->patterns.patterns : 0),
                         "size", fl->size);
}

/* handle_ids(capsule, out): the catalog id of every record the solver numbers (the image's, then its tier's) into
 * out (int64, writeable, that many); their count */
static PyObject *py_handle_ids(PyObject *self, PyObject *args)
{
    PyObject *cap;
    PyArrayObject *out;
    (void)self;
    if (!PyArg_ParseTuple(args, "OO!", &cap, &PyArray_Type, &out)) return NULL;
    const ss_image *img = handle_image(cap);
    if (!img) return NULL;
    int64_t n = (int64_t)img->n_stars + (img->tier ? (int64_t)img->tier->n_stars : 0);
    if (check(out, NPY_INT64, (npy_intp)n, 1, "out")) return NULL;
    int64_t *o = I64(out);
    for (int64_t k = 0; k < n; k++) {
        uint64_t id = 0;
        int st = ss_image_star(img, k, &id, NULL, NULL, NULL);
        if (st) return raise_status(st), NULL;
        o[k] = (int64_t)id;
    }
    return PyLong_FromLongLong((long long)n);
}


/* an opened image's header as a dict */
static PyObject *header_dict(const ss_image *im)
{
    const ss_image img = *im;
    return Py_BuildValue("{s:I,s:I,s:i,s:I,s:d,s:d,s:d,s:d,s:d,s:d,s:I,s:I,s:y#,s:y,s:i,s:I,s:I,s:d,s:d,"
                            "s:i,s:I,s:I,s:d}",
                            "size", img.size, "stars", img.n_stars, "level", img.level, "cells",
                            (unsigned)ss_mesh_n_cells(img.level), "epoch_yr", img.epoch_yr, "fov_x_deg",
                            (double)img.fov_x_deg, "fov_y_deg", (double)img.fov_y_deg, "mag_limit",
                            (double)img.mag_limit, "min_sep_deg", (double)img.min_sep_deg, "radius_deg",
                            (double)img.radius_deg, "stars_per_fov", img.stars_per_fov, "min_stars", img.min_stars,
                            "source_sha256", (const char *)img.source_sha256, (Py_ssize_t)32, "source_name",
                            img.source_name, "version", img.version, "pairs", img.n_pairs, "pair_bins", img.n_bins,
                            "pair_min_deg", (double)img.pair_min_deg, "pair_max_deg", (double)img.pair_max_deg,
                            "cap_level", img.cap_level, "cap_cells", img.n_cap_cells, "cap_entries",
                            img.n_cap_entries, "cap_radius_deg", (double)img.cap_radius_deg);
}

/* image_open(buffer) -> (status, message, header dict or None) */
static PyObject *py_image_open(PyObject *self, PyObject *args)
{
    Py_buffer view;
    ss_image img;
    (void)self;
    if (!PyArg_ParseTuple(args, "y*", &view)) return NULL;
    int st = ss_image_open(view.buf, (size_t)view.len, &img);
    PyObject *hdr = Py_None;
    Py_INCREF(Py_None);
    if (st == SS_OK) {
        Py_DECREF(Py_None);
        hdr = header_dict(&img);
    }
    PyBuffer_Release(&view);
    if (!hdr) return NULL;
    return Py_BuildValue("isN", st, ss_status_message(st), hdr);
}

/* flight_open(buffer) -> (status, message, dict or None): the flight image checked by ss_flight_open; the dict
 * holds its size, range, tier and patterns, and "nav" (and "tier") the images' headers */
static PyObject *py_flight_open(PyObject *self, PyObject *args)
{
    Py_buffer view;
    (void)self;
    if (!PyArg_ParseTuple(args, "y*", &view)) return NULL;
    ss_flight *fl = PyMem_Malloc(sizeof *fl);
    if (!fl) {
        PyBuffer_Release(&view);
        return PyErr_NoMemory();
    }
    int st = ss_flight_open(view.buf, (size_t)view.len, fl);
    PyObject *out = Py_None;
    Py_INCREF(Py_None);
    if (st == SS_OK) {
        PyObject *nav = header_dict(&fl->nav), *tier = fl->nav.tier ? header_dict(&fl->tier) : Py_None;
        if (!fl->nav.tier) Py_INCREF(Py_None);
        Py_DECREF(Py_None);
        out = (nav && tier) ? Py_BuildValue("{s:I,s:d,s:d,s:d,s:I,s:L,s:i,s:i,s:N,s:N}", "size", fl->size,
                                            "fov_min_deg", (double)fl->fov_min_deg, "fov_max_deg",
                                            (double)fl->fov_max_deg, "tier_mag_limit", (double)fl->tier_mag_limit,
                                            "tier_stars", fl->nav.tier ? fl->tier.n_stars : 0u, "patterns",
                                            (long long)(fl->nav.patterns ? fl->patterns.patterns : 0),
                                            "pattern_bits", fl->nav.patterns ? fl->patterns.bits : 0,
                                            "longest_run", fl->nav.patterns ? fl->patterns.longest_run : 0,
                                            "nav", nav, "tier", tier)
                            : NULL; /* (Py_BuildValue consumes both N, failing or not) */
        if (!nav || !tier) { /* one of them failed: the other is still ours */
            Py_XDECREF(nav);
            if (tier != Py_None) Py_XDECREF(tier);
            else Py_DECREF(Py_None);
        }
    }
    PyMem_Free(fl);
    PyBuffer_Release(&view);
    if (!out) return NULL;
    return Py_BuildValue("isN", st, ss_status_message(st), out);
}

/* image_pairs(buffer, lo_deg, hi_deg) -> (first, last): the k-vector's candidate pairs for the range */
static PyObject *py_image_pairs(PyObject *self, PyObject *args)
{
    Py_buffer view;
    double lo, hi;
    ss_image img;
    (void)self;
    if (!PyArg_ParseTuple(args, "y*dd", &view, &lo, &hi)) return NULL;
    int64_t first = 0, last = 0;
    int st = ss_image_open(view.buf, (size_t)view.len, &img);
    if (!st) st = ss_image_pair_range(&img, lo, hi, &first, &last);
    PyBuffer_Release(&view);
    if (st) return raise_status(st), NULL;
    return Py_BuildValue("LL", (long long)first, (long long)last);
}

/* image_query(buffer, ra, dec, r, n, offsets, out): cones (n = 0; n = -1 through the cell caps) or the n
 * brightest of each centre, record indices; returns records written */
static PyObject *py_image_query(PyObject *self, PyObject *args)
{
    Py_buffer view;
    PyArrayObject *ra, *dec, *offsets, *out;
    double r;
    long long nb;
    ss_image img;
    (void)self;
    if (!PyArg_ParseTuple(args, "y*O!O!dLO!O!", &view, &PyArray_Type, &ra, &PyArray_Type, &dec, &r, &nb,
                          &PyArray_Type, &offsets, &PyArray_Type, &out))
        return NULL;
    npy_intp m = PyArray_SIZE(ra);
    int st = SS_OK;
    if (check(ra, NPY_FLOAT64, -1, 0, "ra") || check(dec, NPY_FLOAT64, m, 0, "dec") ||
        check(offsets, NPY_INT64, m + 1, 1, "offsets") || check(out, NPY_INT64, -1, 1, "out"))
        st = 1;
    if (!st) {
        st = ss_image_open(view.buf, (size_t)view.len, &img);
        if (st) raise_status(st);
    }
    if (st) {
        PyBuffer_Release(&view);
        return NULL;
    }
    int64_t cap = PyArray_SIZE(out), used = 0;
    Py_BEGIN_ALLOW_THREADS
    I64(offsets)[0] = 0;
    for (npy_intp k = 0; k < m && !st; k++) {
        int64_t cnt = 0;
        if (nb > 0) {
            st = cap - used >= nb ? ss_image_brightest(&img, F64(ra)[k], F64(dec)[k], r, nb, I64(out) + used, &cnt)
                                  : SS_ETRUNC;
        } else if (nb < 0) { /* through the cell caps */
            st = ss_image_caps_cone(&img, F64(ra)[k], F64(dec)[k], r, I64(out) + used, cap - used, &cnt);
        } else {
            st = ss_image_cone(&img, F64(ra)[k], F64(dec)[k], r, I64(out) + used, cap - used, &cnt);
        }
        used += cnt;
        I64(offsets)[k + 1] = used;
    }
    Py_END_ALLOW_THREADS
    PyBuffer_Release(&view);
    if (st) return raise_status(st), NULL;
    return PyLong_FromLongLong((long long)used);
}

static PyObject *py_crc32(PyObject *self, PyObject *args)
{
    Py_buffer view;
    (void)self;
    if (!PyArg_ParseTuple(args, "y*", &view)) return NULL;
    uint32_t c = ss_crc32(view.buf, (size_t)view.len);
    PyBuffer_Release(&view);
    return PyLong_FromUnsignedLong(c);
}

PyMethodDef ss_py_image_methods[] = {
    {"image_handle", py_image_handle, METH_VARARGS,
     "image_handle(bytes) -> an opened image"},
    {"flight_handle", py_flight_handle, METH_VARARGS,
     "flight_handle(buffer) -> capsule: a flight image opened in place (ss_flight_open), for solve_pixels"},
    {"flight_search", py_flight_search, METH_VARARGS,
     "flight_search(capsule, width_px) -> dict: ss_flight_search's focal length and tolerance, and the parts"},
    {"handle_ids", py_handle_ids, METH_VARARGS, "handle_ids(capsule, out) -> n: the catalog id of each record"},
    {"flight_open", py_flight_open, METH_VARARGS,
     "flight_open(bytes) -> (status, message, dict or None)"},
    {"image_open", py_image_open, METH_VARARGS,
     "image_open(buffer) -> (status, message, header or None)"},
    {"image_pairs", py_image_pairs, METH_VARARGS,
     "image_pairs(buffer, lo_deg, hi_deg) -> (first, last)"},
    {"image_query", py_image_query, METH_VARARGS,
     "image_query(buffer, ra, dec, r, n, offsets, out) -> used"},
    {"crc32", py_crc32, METH_VARARGS,
     "crc32(buffer) -> CRC-32 of the core"},
    {NULL, NULL, 0, NULL},
};
