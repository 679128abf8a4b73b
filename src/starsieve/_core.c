/*
 * Thin numpy binding of the starsieve C core (core/src). Python validates
 * and allocates (src/starsieve/mesh.py); these functions check buffer
 * types and sizes once more, release the GIL and call the core.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <time.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

#include "starsieve.h"

static PyObject *CoreError;

static int raise_status(int st)
{
    PyErr_Format(CoreError, "starsieve core: %s (status %d)", ss_status_message(st), st);
    return -1;
}

/* a C-contiguous, aligned, writeable-if-asked array of the given type and size (-1: any) */
static int check(PyArrayObject *a, int type, npy_intp size, int writeable, const char *name)
{
    if (PyArray_TYPE(a) != type || !PyArray_IS_C_CONTIGUOUS(a) || !PyArray_ISALIGNED(a) ||
        (writeable && !PyArray_ISWRITEABLE(a))) {
        PyErr_Format(PyExc_TypeError, "%s: expected a contiguous%s %s array", name, writeable ? " writeable" : "",
                     type == NPY_FLOAT64 ? "float64" : type == NPY_INT64 ? "int64" : type == NPY_INT32 ? "int32" : "bool");
        return -1;
    }
    if (size >= 0 && PyArray_SIZE(a) != size) {
        PyErr_Format(PyExc_ValueError, "%s: expected %zd elements, got %zd", name, (Py_ssize_t)size,
                     (Py_ssize_t)PyArray_SIZE(a));
        return -1;
    }
    return 0;
}

#define F64(a) ((double *)PyArray_DATA(a))
#define I64(a) ((int64_t *)PyArray_DATA(a))

static PyObject *py_locate(PyObject *self, PyObject *args)
{
    int level;
    PyArrayObject *ra, *dec, *out;
    (void)self;
    if (!PyArg_ParseTuple(args, "iO!O!O!", &level, &PyArray_Type, &ra, &PyArray_Type, &dec, &PyArray_Type, &out))
        return NULL;
    npy_intp n = PyArray_SIZE(ra);
    if (check(ra, NPY_FLOAT64, -1, 0, "ra") || check(dec, NPY_FLOAT64, n, 0, "dec") ||
        check(out, NPY_INT64, n, 1, "out"))
        return NULL;
    int st;
    int64_t done = 0;
    Py_BEGIN_ALLOW_THREADS
    st = ss_mesh_locate_batch(level, (int64_t)n, F64(ra), F64(dec), I64(out), &done);
    Py_END_ALLOW_THREADS
    if (st && st != SS_EDOMAIN) return raise_status(st), NULL;
    /* the index of the first bad direction, or -1 */
    return PyLong_FromLongLong(st ? (long long)done : -1LL);
}

static PyObject *py_cell_info(PyObject *self, PyObject *args)
{
    /* code, bounds, vertices and area of each cell, into caller arrays */
    int level;
    PyArrayObject *cells, *code, *bounds, *verts, *area;
    (void)self;
    if (!PyArg_ParseTuple(args, "iO!O!O!O!O!", &level, &PyArray_Type, &cells, &PyArray_Type, &code, &PyArray_Type,
                          &bounds, &PyArray_Type, &verts, &PyArray_Type, &area))
        return NULL;
    npy_intp n = PyArray_SIZE(cells);
    if (check(cells, NPY_INT64, -1, 0, "cells") || check(code, NPY_INT64, 3 * n, 1, "code") ||
        check(bounds, NPY_FLOAT64, 4 * n, 1, "bounds") || check(verts, NPY_FLOAT64, 6 * n, 1, "vertices") ||
        check(area, NPY_FLOAT64, n, 1, "area"))
        return NULL;
    int st = SS_OK;
    Py_BEGIN_ALLOW_THREADS
    for (npy_intp i = 0; i < n && st == SS_OK; i++) {
        int o, la, lo;
        int64_t c = I64(cells)[i];
        double *b = F64(bounds) + 4 * i, *v = F64(verts) + 6 * i;
        st = ss_mesh_code(level, c, &o, &la, &lo);
        if (!st) st = ss_mesh_bounds(level, c, b, b + 1, b + 2, b + 3);
        if (!st) st = ss_mesh_vertices(level, c, v, v + 3);
        if (!st) st = ss_mesh_area(level, c, F64(area) + i);
        I64(code)[3 * i] = o;
        I64(code)[3 * i + 1] = la;
        I64(code)[3 * i + 2] = lo;
    }
    Py_END_ALLOW_THREADS
    if (st) return raise_status(st), NULL;
    Py_RETURN_NONE;
}

static PyObject *py_cap_cells(PyObject *self, PyObject *args)
{
    int level;
    double ra, dec, r;
    PyArrayObject *out;
    (void)self;
    if (!PyArg_ParseTuple(args, "idddO!", &level, &ra, &dec, &r, &PyArray_Type, &out)) return NULL;
    if (check(out, NPY_INT64, -1, 1, "out")) return NULL;
    int64_t count = 0;
    int st = ss_mesh_cap_cells(level, ra, dec, r, I64(out), (int64_t)PyArray_SIZE(out), &count);
    if (st && st != SS_ETRUNC) return raise_status(st), NULL;
    return PyLong_FromLongLong((long long)count);
}

/* ---- index ---- */

typedef struct {
    PyArrayObject *start, *id, *ra, *xyz, *mag, *xyz32;
} index_arrays;

static int parse_index(PyObject *tuple, int *level, index_arrays *a, ss_index *ix)
{
    a->xyz32 = NULL;
    if (!PyArg_ParseTuple(tuple, "iO!O!O!O!O!|O!", level, &PyArray_Type, &a->start, &PyArray_Type, &a->id,
                          &PyArray_Type, &a->ra, &PyArray_Type, &a->xyz, &PyArray_Type, &a->mag, &PyArray_Type,
                          &a->xyz32))
        return -1;
    int64_t nc = ss_mesh_n_cells(*level);
    if (!nc) return raise_status(SS_ELEVEL);
    npy_intp n = PyArray_SIZE(a->id);
    if (check(a->start, NPY_INT64, nc + 1, 0, "cell_start") || check(a->id, NPY_INT64, -1, 0, "star_id") ||
        check(a->ra, NPY_FLOAT64, n, 0, "ra_sorted") || check(a->xyz, NPY_FLOAT64, 3 * n, 0, "xyz") ||
        check(a->mag, NPY_FLOAT64, n, 0, "mag_sorted") ||
        (a->xyz32 && check(a->xyz32, NPY_FLOAT32, 3 * n, 0, "xyz32")))
        return -1;
    ix->level = *level;
    ix->n_stars = n;
    ix->cell_start = I64(a->start);
    ix->star_id = I64(a->id);
    ix->ra_deg = F64(a->ra);
    ix->xyz = F64(a->xyz);
    ix->mag = F64(a->mag);
    ix->xyz32 = a->xyz32 ? (const float *)PyArray_DATA(a->xyz32) : NULL;
    /* offsets must stay inside the arrays: checked once per call, O(cells) */
    const int64_t *s = ix->cell_start;
    if (s[0] != 0 || s[nc] != n) return raise_status(SS_EUNSORTED);
    for (int64_t k = 0; k < nc; k++)
        if (s[k + 1] < s[k]) return raise_status(SS_EUNSORTED);
    return 0;
}

static PyObject *py_index_build(PyObject *self, PyObject *args)
{
    PyObject *ixargs;
    PyArrayObject *ra, *dec, *mag;
    index_arrays a;
    int level;
    (void)self;
    if (!PyArg_ParseTuple(args, "O!O!O!O!", &PyTuple_Type, &ixargs, &PyArray_Type, &ra, &PyArray_Type, &dec,
                          &PyArray_Type, &mag))
        return NULL;
    if (!PyArg_ParseTuple(ixargs, "iO!O!O!O!O!", &level, &PyArray_Type, &a.start, &PyArray_Type, &a.id,
                          &PyArray_Type, &a.ra, &PyArray_Type, &a.xyz, &PyArray_Type, &a.mag))
        return NULL;
    int64_t nc = ss_mesh_n_cells(level);
    if (!nc) return raise_status(SS_ELEVEL), NULL;
    npy_intp n = PyArray_SIZE(ra);
    if (check(ra, NPY_FLOAT64, -1, 0, "ra") || check(dec, NPY_FLOAT64, n, 0, "dec") ||
        check(mag, NPY_FLOAT64, n, 0, "mag") || check(a.start, NPY_INT64, nc + 1, 1, "cell_start") ||
        check(a.id, NPY_INT64, n, 1, "star_id") || check(a.ra, NPY_FLOAT64, n, 1, "ra_sorted") ||
        check(a.xyz, NPY_FLOAT64, 3 * n, 1, "xyz") || check(a.mag, NPY_FLOAT64, n, 1, "mag_sorted"))
        return NULL;
    ss_index ix;
    int st;
    Py_BEGIN_ALLOW_THREADS
    st = ss_index_build(level, n, F64(ra), F64(dec), F64(mag), I64(a.start), I64(a.id), F64(a.ra), F64(a.xyz),
                        F64(a.mag), &ix);
    Py_END_ALLOW_THREADS
    if (st) return raise_status(st), NULL;
    Py_RETURN_NONE;
}

static PyObject *py_index_attach_f32(PyObject *self, PyObject *args)
{
    /* (index, out): the index's unit vectors into out[3 n] in single precision, x, y then z */
    PyObject *ixargs;
    PyArrayObject *out;
    index_arrays a;
    ss_index ix;
    int level;
    (void)self;
    if (!PyArg_ParseTuple(args, "O!O!", &PyTuple_Type, &ixargs, &PyArray_Type, &out)) return NULL;
    if (parse_index(ixargs, &level, &a, &ix)) return NULL;
    if (check(out, NPY_FLOAT32, 3 * ix.n_stars, 1, "out")) return NULL;
    int st;
    Py_BEGIN_ALLOW_THREADS
    st = ss_index_attach_f32(&ix, (float *)PyArray_DATA(out));
    Py_END_ALLOW_THREADS
    if (st) return raise_status(st), NULL;
    Py_RETURN_NONE;
}

static PyObject *stats_tuple(const ss_query_stats *s)
{
    return Py_BuildValue("LLL", (long long)s->cells, (long long)s->candidates, (long long)s->hits);
}

static PyObject *py_cone_batch(PyObject *self, PyObject *args)
{
    /* (index, ra, dec, r, sorted, offsets, out) -> (done, stats); done < m: out was too small */
    PyObject *ixargs;
    PyArrayObject *ra, *dec, *off, *out;
    double r;
    int sorted;
    index_arrays a;
    ss_index ix;
    int level;
    (void)self;
    if (!PyArg_ParseTuple(args, "O!O!O!dpO!O!", &PyTuple_Type, &ixargs, &PyArray_Type, &ra, &PyArray_Type, &dec, &r,
                          &sorted, &PyArray_Type, &off, &PyArray_Type, &out))
        return NULL;
    if (parse_index(ixargs, &level, &a, &ix)) return NULL;
    npy_intp m = PyArray_SIZE(ra);
    if (check(ra, NPY_FLOAT64, -1, 0, "ra") || check(dec, NPY_FLOAT64, m, 0, "dec") ||
        check(off, NPY_INT64, m + 1, 1, "offsets") || check(out, NPY_INT64, -1, 1, "out"))
        return NULL;
    ss_query_stats s = {0, 0, 0};
    int64_t done = 0;
    int st;
    Py_BEGIN_ALLOW_THREADS
    st = ss_index_cone_batch(&ix, m, F64(ra), F64(dec), r, sorted, I64(off), I64(out), (int64_t)PyArray_SIZE(out), &done, &s);
    Py_END_ALLOW_THREADS
    if (st && st != SS_ETRUNC) return raise_status(st), NULL;
    return Py_BuildValue("LN", (long long)done, stats_tuple(&s));
}

static PyObject *py_count_batch(PyObject *self, PyObject *args)
{
    PyObject *ixargs;
    PyArrayObject *ra, *dec, *out;
    double r;
    index_arrays a;
    ss_index ix;
    int level;
    (void)self;
    if (!PyArg_ParseTuple(args, "O!O!O!dO!", &PyTuple_Type, &ixargs, &PyArray_Type, &ra, &PyArray_Type, &dec, &r,
                          &PyArray_Type, &out))
        return NULL;
    if (parse_index(ixargs, &level, &a, &ix)) return NULL;
    npy_intp m = PyArray_SIZE(ra);
    if (check(ra, NPY_FLOAT64, -1, 0, "ra") || check(dec, NPY_FLOAT64, m, 0, "dec") ||
        check(out, NPY_INT64, m, 1, "counts"))
        return NULL;
    ss_query_stats s = {0, 0, 0};
    int st;
    Py_BEGIN_ALLOW_THREADS
    st = ss_index_count_batch(&ix, m, F64(ra), F64(dec), r, I64(out), &s);
    Py_END_ALLOW_THREADS
    if (st) return raise_status(st), NULL;
    return stats_tuple(&s);
}

static PyObject *py_index_pair_count(PyObject *self, PyObject *args)
{
    PyObject *ixargs;
    double r;
    index_arrays a;
    ss_index ix;
    int level;
    (void)self;
    if (!PyArg_ParseTuple(args, "O!d", &PyTuple_Type, &ixargs, &r)) return NULL;
    if (parse_index(ixargs, &level, &a, &ix)) return NULL;
    ss_query_stats s = {0, 0, 0};
    int64_t pairs = 0;
    int st;
    Py_BEGIN_ALLOW_THREADS
    st = ss_index_pair_count(&ix, r, &pairs, &s);
    Py_END_ALLOW_THREADS
    if (st) return raise_status(st), NULL;
    return Py_BuildValue("LN", (long long)pairs, stats_tuple(&s));
}

static PyObject *py_rect_count_batch(PyObject *self, PyObject *args)
{
    PyObject *ixargs;
    PyArrayObject *ra, *dec, *roll, *out;
    double hx, hy;
    index_arrays a;
    ss_index ix;
    int level;
    (void)self;
    if (!PyArg_ParseTuple(args, "O!O!O!O!ddO!", &PyTuple_Type, &ixargs, &PyArray_Type, &ra, &PyArray_Type, &dec,
                          &PyArray_Type, &roll, &hx, &hy, &PyArray_Type, &out))
        return NULL;
    if (parse_index(ixargs, &level, &a, &ix)) return NULL;
    npy_intp m = PyArray_SIZE(ra);
    if (check(ra, NPY_FLOAT64, -1, 0, "ra") || check(dec, NPY_FLOAT64, m, 0, "dec") ||
        check(roll, NPY_FLOAT64, m, 0, "roll") || check(out, NPY_INT64, m, 1, "counts"))
        return NULL;
    ss_query_stats s = {0, 0, 0};
    int st;
    Py_BEGIN_ALLOW_THREADS
    st = ss_index_rect_count_batch(&ix, m, F64(ra), F64(dec), F64(roll), hx, hy, I64(out), &s);
    Py_END_ALLOW_THREADS
    if (st) return raise_status(st), NULL;
    return stats_tuple(&s);
}

static PyObject *py_brightest_batch(PyObject *self, PyObject *args)
{
    PyObject *ixargs;
    PyArrayObject *ra, *dec, *out, *counts;
    double r;
    long long nb;
    index_arrays a;
    ss_index ix;
    int level;
    (void)self;
    if (!PyArg_ParseTuple(args, "O!O!O!dLO!O!", &PyTuple_Type, &ixargs, &PyArray_Type, &ra, &PyArray_Type, &dec, &r,
                          &nb, &PyArray_Type, &out, &PyArray_Type, &counts))
        return NULL;
    if (parse_index(ixargs, &level, &a, &ix)) return NULL;
    npy_intp m = PyArray_SIZE(ra);
    if (nb < 1) return raise_status(SS_EDOMAIN), NULL;
    if (check(ra, NPY_FLOAT64, -1, 0, "ra") || check(dec, NPY_FLOAT64, m, 0, "dec") ||
        check(out, NPY_INT64, m * (npy_intp)nb, 1, "out") || check(counts, NPY_INT64, m, 1, "counts"))
        return NULL;
    ss_query_stats s = {0, 0, 0};
    int st;
    Py_BEGIN_ALLOW_THREADS
    st = ss_index_brightest_batch(&ix, m, F64(ra), F64(dec), r, (int64_t)nb, I64(out), I64(counts), &s);
    Py_END_ALLOW_THREADS
    if (st) return raise_status(st), NULL;
    return stats_tuple(&s);
}

static PyObject *py_brightest_union(PyObject *self, PyObject *args)
{
    /* brightest_union(index, ra, dec, r, n, chosen, counts, order, group_start) */
    PyObject *ixargs;
    PyArrayObject *ra, *dec, *chosen, *counts, *order, *group_start;
    double r;
    long long nb;
    index_arrays a;
    ss_index ix;
    int level;
    (void)self;
    if (!PyArg_ParseTuple(args, "O!O!O!dLO!O!O!O!", &PyTuple_Type, &ixargs, &PyArray_Type, &ra, &PyArray_Type, &dec,
                          &r, &nb, &PyArray_Type, &chosen, &PyArray_Type, &counts, &PyArray_Type, &order,
                          &PyArray_Type, &group_start))
        return NULL;
    if (parse_index(ixargs, &level, &a, &ix)) return NULL;
    npy_intp m = PyArray_SIZE(ra);
    if (nb < 1 || nb > (long long)1 << 40) return raise_status(SS_EDOMAIN), NULL;
    if (check(ra, NPY_FLOAT64, -1, 0, "ra") || check(dec, NPY_FLOAT64, m, 0, "dec") ||
        check(counts, NPY_INT64, m, 1, "counts") || check(order, NPY_INT64, m, 0, "order") ||
        check(group_start, NPY_INT64, -1, 0, "group_start"))
        return NULL;
    if (PyArray_SIZE(group_start) < 1) {
        PyErr_SetString(PyExc_ValueError, "group_start: expected at least one element");
        return NULL;
    }
    if (check(chosen, NPY_BOOL, (npy_intp)ix.n_stars, 1, "chosen")) return NULL;
    /* a shared list never holds more than every star */
    int64_t cap = (int64_t)nb > ix.n_stars ? (int64_t)nb : ix.n_stars;
    int64_t *work = PyMem_Malloc((size_t)(cap > 0 ? cap : 1) * sizeof(int64_t));
    if (!work) return PyErr_NoMemory();
    ss_query_stats s = {0, 0, 0};
    int st;
    Py_BEGIN_ALLOW_THREADS
    st = ss_index_brightest_union_grouped(&ix, m, F64(ra), F64(dec), I64(order), PyArray_SIZE(group_start) - 1,
                                          I64(group_start), r, (int64_t)nb, work, cap,
                                          (unsigned char *)PyArray_DATA(chosen), I64(counts), &s);
    Py_END_ALLOW_THREADS
    PyMem_Free(work);
    if (st) return raise_status(st), NULL;
    return stats_tuple(&s);
}

/* ---- cell caps ---- */

typedef struct {
    PyArrayObject *start, *inner, *star, *xyz;
} cellcap_arrays;

/* (level, radius, start, n_inner, star, xyz): types and sizes checked here, O(1); offsets, counts and
 * entries were checked once (ss_cellcap_check) when the table was built, and its arrays are read-only
 * from Python */
static int parse_cellcap(PyObject *tuple, cellcap_arrays *a, ss_cellcap *t)
{
    int level, by_rank;
    double radius;
    if (!PyArg_ParseTuple(tuple, "idpO!O!O!O!", &level, &radius, &by_rank, &PyArray_Type, &a->start, &PyArray_Type,
                          &a->inner, &PyArray_Type, &a->star, &PyArray_Type, &a->xyz))
        return -1;
    int64_t nc = ss_mesh_n_cells(level);
    if (!nc) return raise_status(SS_ELEVEL);
    if (check(a->start, NPY_INT64, nc + 1, 0, "start") || check(a->inner, NPY_INT64, nc, 0, "n_inner") ||
        check(a->xyz, NPY_FLOAT64, -1, 0, "xyz"))
        return -1;
    if (check(a->star, NPY_INT32, -1, 0, "star")) return -1;
    const int64_t *s = I64(a->start), *in = I64(a->inner);
    if (s[0] != 0 || s[nc] != (int64_t)PyArray_SIZE(a->star) || PyArray_SIZE(a->xyz) % 3 ||
        PyArray_ISWRITEABLE(a->start) || PyArray_ISWRITEABLE(a->inner) || PyArray_ISWRITEABLE(a->star) ||
        PyArray_ISWRITEABLE(a->xyz))
        return raise_status(SS_EUNSORTED);
    t->level = level;
    t->by_rank = by_rank;
    t->radius_deg = radius;
    t->n_stars = (int64_t)PyArray_SIZE(a->xyz) / 3;
    t->start = s;
    t->n_inner = in;
    t->star = (const int32_t *)PyArray_DATA(a->star);
    t->xyz = F64(a->xyz);
    return 0;
}

static PyObject *py_cellcap_geometry(PyObject *self, PyObject *args)
{
    PyArrayObject *out;
    int level;
    (void)self;
    if (!PyArg_ParseTuple(args, "iO!", &level, &PyArray_Type, &out)) return NULL;
    int64_t nc = ss_mesh_n_cells(level);
    if (!nc) return raise_status(SS_ELEVEL), NULL;
    if (check(out, NPY_FLOAT64, SS_CELLCAP_GEOMETRY * nc, 1, "geometry")) return NULL;
    int st;
    Py_BEGIN_ALLOW_THREADS
    st = ss_cellcap_geometry(level, F64(out));
    Py_END_ALLOW_THREADS
    if (st) return raise_status(st), NULL;
    Py_RETURN_NONE;
}

static PyObject *py_cellcap_build(PyObject *self, PyObject *args)
{
    /* (index, level, geometry, r, rank or None, order or None, scratch, start, n_inner, star, xyz) -> entries
     * needed (star too small: call again) */
    PyObject *ixargs, *rank_o, *order_o;
    PyArrayObject *geom, *scratch, *start, *inner, *star, *xyz, *rank = NULL, *order = NULL;
    int level, ixlevel;
    double r;
    index_arrays a;
    ss_index ix;
    (void)self;
    if (!PyArg_ParseTuple(args, "O!iO!dOOO!O!O!O!O!", &PyTuple_Type, &ixargs, &level, &PyArray_Type, &geom, &r,
                          &rank_o, &order_o,
                          &PyArray_Type, &scratch, &PyArray_Type, &start, &PyArray_Type, &inner, &PyArray_Type, &star,
                          &PyArray_Type, &xyz))
        return NULL;
    if (parse_index(ixargs, &ixlevel, &a, &ix)) return NULL;
    if ((rank_o == Py_None) != (order_o == Py_None)) {
        PyErr_SetString(PyExc_TypeError, "rank and order: both arrays or both None");
        return NULL;
    }
    if (rank_o != Py_None) {
        if (!PyArray_Check(rank_o) || !PyArray_Check(order_o)) {
            PyErr_SetString(PyExc_TypeError, "rank and order: expected arrays");
            return NULL;
        }
        rank = (PyArrayObject *)rank_o;
        order = (PyArrayObject *)order_o;
        if (check(rank, NPY_INT64, ix.n_stars, 0, "rank") || check(order, NPY_INT64, ix.n_stars, 0, "order"))
            return NULL;
    }
    int64_t nc = ss_mesh_n_cells(level);
    if (!nc) return raise_status(SS_ELEVEL), NULL;
    if (check(scratch, NPY_INT64, ix.n_stars, 1, "scratch") || check(start, NPY_INT64, nc + 1, 1, "start") ||
        check(inner, NPY_INT64, nc, 1, "n_inner") || check(xyz, NPY_FLOAT64, 3 * ix.n_stars, 1, "xyz") ||
        check(geom, NPY_FLOAT64, SS_CELLCAP_GEOMETRY * nc, 0, "geometry"))
        return NULL;
    if (check(star, NPY_INT32, -1, 1, "star")) return NULL;
    ss_cellcap t;
    int64_t need = 0;
    int st;
    Py_BEGIN_ALLOW_THREADS
    st = ss_cellcap_build(&ix, level, F64(geom), r, rank ? I64(rank) : NULL, order ? I64(order) : NULL, I64(scratch),
                          I64(start), I64(inner), (int32_t *)PyArray_DATA(star), (int64_t)PyArray_SIZE(star),
                          F64(xyz), &need, &t);
    if (!st) st = ss_cellcap_check(&t);
    Py_END_ALLOW_THREADS
    if (st && st != SS_ETRUNC) return raise_status(st), NULL;
    return PyLong_FromLongLong((long long)need);
}

static PyObject *py_cellcap_count(PyObject *self, PyObject *args)
{
    PyObject *targs;
    PyArrayObject *ra, *dec, *out;
    double r;
    cellcap_arrays a;
    ss_cellcap t;
    (void)self;
    if (!PyArg_ParseTuple(args, "O!O!O!dO!", &PyTuple_Type, &targs, &PyArray_Type, &ra, &PyArray_Type, &dec, &r,
                          &PyArray_Type, &out))
        return NULL;
    if (parse_cellcap(targs, &a, &t)) return NULL;
    npy_intp m = PyArray_SIZE(ra);
    if (check(ra, NPY_FLOAT64, -1, 0, "ra") || check(dec, NPY_FLOAT64, m, 0, "dec") ||
        check(out, NPY_INT64, m, 1, "counts"))
        return NULL;
    int st;
    Py_BEGIN_ALLOW_THREADS
    st = ss_cellcap_count_batch(&t, m, F64(ra), F64(dec), r, I64(out));
    Py_END_ALLOW_THREADS
    if (st) return raise_status(st), NULL;
    Py_RETURN_NONE;
}

static PyObject *py_cellcap_rect_count(PyObject *self, PyObject *args)
{
    PyObject *targs;
    PyArrayObject *ra, *dec, *roll, *out;
    double hx, hy;
    cellcap_arrays a;
    ss_cellcap t;
    (void)self;
    if (!PyArg_ParseTuple(args, "O!O!O!O!ddO!", &PyTuple_Type, &targs, &PyArray_Type, &ra, &PyArray_Type, &dec,
                          &PyArray_Type, &roll, &hx, &hy, &PyArray_Type, &out))
        return NULL;
    if (parse_cellcap(targs, &a, &t)) return NULL;
    npy_intp m = PyArray_SIZE(ra);
    if (check(ra, NPY_FLOAT64, -1, 0, "ra") || check(dec, NPY_FLOAT64, m, 0, "dec") ||
        check(roll, NPY_FLOAT64, m, 0, "roll") || check(out, NPY_INT64, m, 1, "counts"))
        return NULL;
    int st;
    Py_BEGIN_ALLOW_THREADS
    st = ss_cellcap_rect_count_batch(&t, m, F64(ra), F64(dec), F64(roll), hx, hy, I64(out));
    Py_END_ALLOW_THREADS
    if (st) return raise_status(st), NULL;
    Py_RETURN_NONE;
}

static PyObject *py_cellcap_brightest_union(PyObject *self, PyObject *args)
{
    /* (table, ra, dec, r, n, chosen, counts) */
    PyObject *targs;
    PyArrayObject *ra, *dec, *chosen, *counts;
    double r;
    long long nb;
    cellcap_arrays a;
    ss_cellcap t;
    (void)self;
    if (!PyArg_ParseTuple(args, "O!O!O!dLO!O!", &PyTuple_Type, &targs, &PyArray_Type, &ra, &PyArray_Type, &dec, &r,
                          &nb, &PyArray_Type, &chosen, &PyArray_Type, &counts))
        return NULL;
    if (parse_cellcap(targs, &a, &t)) return NULL;
    npy_intp m = PyArray_SIZE(ra);
    if (check(ra, NPY_FLOAT64, -1, 0, "ra") || check(dec, NPY_FLOAT64, m, 0, "dec") ||
        check(counts, NPY_INT64, m, 1, "counts"))
        return NULL;
    if (check(chosen, NPY_BOOL, (npy_intp)t.n_stars, 1, "chosen")) return NULL;
    int st;
    Py_BEGIN_ALLOW_THREADS
    st = ss_cellcap_brightest_union(&t, m, F64(ra), F64(dec), r, (int64_t)nb, (unsigned char *)PyArray_DATA(chosen),
                                    I64(counts));
    Py_END_ALLOW_THREADS
    if (st) return raise_status(st), NULL;
    Py_RETURN_NONE;
}

static PyObject *py_cellcap_cone(PyObject *self, PyObject *args)
{
    /* (table, ra, dec, r, sorted, offsets, out) -> done; done < m: out was too small */
    PyObject *targs;
    PyArrayObject *ra, *dec, *off, *out;
    double r;
    int sorted;
    cellcap_arrays a;
    ss_cellcap t;
    (void)self;
    if (!PyArg_ParseTuple(args, "O!O!O!dpO!O!", &PyTuple_Type, &targs, &PyArray_Type, &ra, &PyArray_Type, &dec, &r,
                          &sorted, &PyArray_Type, &off, &PyArray_Type, &out))
        return NULL;
    if (parse_cellcap(targs, &a, &t)) return NULL;
    npy_intp m = PyArray_SIZE(ra);
    if (check(ra, NPY_FLOAT64, -1, 0, "ra") || check(dec, NPY_FLOAT64, m, 0, "dec") ||
        check(off, NPY_INT64, m + 1, 1, "offsets") || check(out, NPY_INT64, -1, 1, "out"))
        return NULL;
    int64_t done = 0;
    int st;
    Py_BEGIN_ALLOW_THREADS
    st = ss_cellcap_cone_batch(&t, m, F64(ra), F64(dec), r, sorted, I64(off), I64(out), (int64_t)PyArray_SIZE(out),
                               &done);
    Py_END_ALLOW_THREADS
    if (st && st != SS_ETRUNC) return raise_status(st), NULL;
    return PyLong_FromLongLong((long long)done);
}

static PyObject *py_exact_union(PyObject *self, PyObject *args)
{
    /* (index, xyz, rank, r, n_best, only or None, first, count, work, chosen) */
    PyObject *ixargs, *only_o;
    PyArrayObject *xyz, *rank, *work, *chosen, *only = NULL;
    double r;
    long long nb, first, count;
    index_arrays a;
    ss_index ix;
    int level;
    (void)self;
    if (!PyArg_ParseTuple(args, "O!O!O!dLOLLO!O!", &PyTuple_Type, &ixargs, &PyArray_Type, &xyz, &PyArray_Type, &rank,
                          &r, &nb, &only_o, &first, &count, &PyArray_Type, &work, &PyArray_Type, &chosen))
        return NULL;
    if (parse_index(ixargs, &level, &a, &ix)) return NULL;
    if (check(xyz, NPY_FLOAT64, 3 * ix.n_stars, 0, "xyz") || check(rank, NPY_INT64, ix.n_stars, 0, "rank") ||
        check(work, NPY_INT64, -1, 1, "work"))
        return NULL;
    if (only_o != Py_None) {
        if (!PyArray_Check(only_o)) {
            PyErr_SetString(PyExc_TypeError, "only: expected an array or None");
            return NULL;
        }
        only = (PyArrayObject *)only_o;
        if (check(only, NPY_BOOL, ix.n_stars, 0, "only")) return NULL;
    }
    if (check(chosen, NPY_BOOL, (npy_intp)ix.n_stars, 1, "chosen")) return NULL;
    int st;
    Py_BEGIN_ALLOW_THREADS
    st = ss_exact_union(&ix, F64(xyz), I64(rank), r, (int64_t)nb, only ? (unsigned char *)PyArray_DATA(only) : NULL,
                        (int64_t)first, (int64_t)count, I64(work), (int64_t)PyArray_SIZE(work),
                        (unsigned char *)PyArray_DATA(chosen));
    Py_END_ALLOW_THREADS
    if (st) return raise_status(st), NULL;
    Py_RETURN_NONE;
}

/* fewest_over_roll(g, margin, offsets, stars, xyz, half_x_rad, half_y_rad, fewest, roll): the work buffer
 * sized here from the largest cone */
static PyObject *py_fewest_over_roll(PyObject *self, PyObject *args)
{
    PyArrayObject *g, *margin, *offsets, *stars, *xyz, *fewest, *roll;
    double hx, hy;
    (void)self;
    if (!PyArg_ParseTuple(args, "O!O!O!O!O!ddO!O!", &PyArray_Type, &g, &PyArray_Type, &margin, &PyArray_Type,
                          &offsets, &PyArray_Type, &stars, &PyArray_Type, &xyz, &hx, &hy, &PyArray_Type, &fewest,
                          &PyArray_Type, &roll))
        return NULL;
    npy_intp m = PyArray_SIZE(margin);
    if (check(margin, NPY_FLOAT64, -1, 0, "margin") || check(g, NPY_FLOAT64, 3 * m, 0, "g") ||
        check(offsets, NPY_INT64, m + 1, 0, "offsets") || check(stars, NPY_INT64, -1, 0, "stars") ||
        check(xyz, NPY_FLOAT64, -1, 0, "xyz") || check(fewest, NPY_INT64, m, 1, "fewest") ||
        check(roll, NPY_FLOAT64, m, 1, "roll"))
        return NULL;
    const int64_t *off = I64(offsets);
    if (PyArray_SIZE(xyz) % 3) {
        PyErr_SetString(PyExc_ValueError, "xyz: expected 3 n elements");
        return NULL;
    }
    if (off[m] != (int64_t)PyArray_SIZE(stars)) {
        PyErr_SetString(PyExc_ValueError, "offsets: the last offset is not the number of stars");
        return NULL;
    }
    int64_t widest = 0;
    for (npy_intp q = 0; q < m; q++)
        if (off[q + 1] - off[q] > widest) widest = off[q + 1] - off[q];
    int64_t size = 8 * widest + 1;
    ss_roll_event *work = PyMem_Malloc((size_t)size * sizeof *work);
    if (!work) return PyErr_NoMemory();
    int64_t done;
    int st;
    Py_BEGIN_ALLOW_THREADS
    st = ss_fewest_over_roll((int64_t)m, F64(g), F64(margin), off, I64(stars), (int64_t)(PyArray_SIZE(xyz) / 3),
                             F64(xyz), hx, hy, work, size, I64(fewest), F64(roll), &done);
    Py_END_ALLOW_THREADS
    PyMem_Free(work);
    if (st) return raise_status(st), NULL;
    Py_RETURN_NONE;
}

/* ---- an opened image kept for many calls (the matcher's database) ---- */

typedef struct {
    ss_image img;
    PyObject *owner; /* the bytes the image points into */
} image_handle;

static void handle_free(PyObject *cap)
{
    image_handle *h = (image_handle *)PyCapsule_GetPointer(cap, "starsieve.image");
    if (!h) return;
    Py_XDECREF(h->owner);
    PyMem_Free(h);
}

/* image_handle(bytes) -> capsule: the image validated once */
static PyObject *py_image_handle(PyObject *self, PyObject *args)
{
    PyObject *bytes;
    (void)self;
    if (!PyArg_ParseTuple(args, "O!", &PyBytes_Type, &bytes)) return NULL;
    image_handle *h = PyMem_Malloc(sizeof *h);
    if (!h) return PyErr_NoMemory();
    int st = ss_image_open(PyBytes_AS_STRING(bytes), (size_t)PyBytes_GET_SIZE(bytes), &h->img);
    if (st) {
        PyMem_Free(h);
        return raise_status(st), NULL;
    }
    Py_INCREF(bytes);
    h->owner = bytes;
    PyObject *cap = PyCapsule_New(h, "starsieve.image", handle_free);
    if (!cap) {
        Py_DECREF(bytes);
        PyMem_Free(h);
    }
    return cap;
}

static const ss_image *handle_image(PyObject *cap)
{
    image_handle *h = (image_handle *)PyCapsule_GetPointer(cap, "starsieve.image");
    return h ? &h->img : NULL;
}

/* lis_params(...) is a tuple: (focal, width, height, sigma, tol_px, match_px, rms_px, ftol0, ftol1, n_passes,
 * pattern, deep, max_triads, max_pyramids, max_false) */
static int parse_lis(PyObject *t, ss_lis_params *p)
{
    ss_lis_defaults(p);
    return PyArg_ParseTuple(t, "diiddddddiiiiid", &p->focal_px, &p->width_px, &p->height_px, &p->centroid_noise_px,
                            &p->tolerance_px, &p->match_radius_px, &p->rms_limit_px, &p->focal_tolerance[0],
                            &p->focal_tolerance[1], &p->n_passes, &p->pattern_stars, &p->deep_pattern_stars,
                            &p->max_triads, &p->max_pyramids, &p->max_false_probability)
               ? 0
               : -1;
}

/* lis_defaults() -> (centroid_noise_px, focal_tolerance0, focal_tolerance1, n_passes, pattern_stars,
 * deep_pattern_stars, max_triads, max_pyramids, max_false_probability): the core's own defaults */
static PyObject *py_lis_defaults(PyObject *self, PyObject *args)
{
    ss_lis_params p;
    (void)self;
    (void)args;
    ss_lis_defaults(&p);
    return Py_BuildValue("dddiiiiid", p.centroid_noise_px, p.focal_tolerance[0], p.focal_tolerance[1], p.n_passes,
                         p.pattern_stars, p.deep_pattern_stars, p.max_triads, p.max_pyramids, p.max_false_probability);
}

/* lis_work_size(handle, params) -> int */
static PyObject *py_lis_work_size(PyObject *self, PyObject *args)
{
    PyObject *cap, *pt;
    ss_lis_params p;
    (void)self;
    if (!PyArg_ParseTuple(args, "OO!", &cap, &PyTuple_Type, &pt)) return NULL;
    const ss_image *img = handle_image(cap);
    if (!img || parse_lis(pt, &p)) return NULL;
    return PyLong_FromLongLong((long long)ss_lis_work_size(img, &p));
}

/* identify_lis(handle, params, x, y, record, work) -> (solved, R tuple, focal, matches, p_false, triads, pyramids,
 * steps) */
static PyObject *py_identify_lis(PyObject *self, PyObject *args)
{
    PyObject *cap, *pt;
    PyArrayObject *x, *y, *rec, *work;
    ss_lis_params p;
    (void)self;
    if (!PyArg_ParseTuple(args, "OO!O!O!O!O!", &cap, &PyTuple_Type, &pt, &PyArray_Type, &x, &PyArray_Type, &y,
                          &PyArray_Type, &rec, &PyArray_Type, &work))
        return NULL;
    const ss_image *img = handle_image(cap);
    if (!img || parse_lis(pt, &p)) return NULL;
    npy_intp n = PyArray_SIZE(x);
    if (check(x, NPY_FLOAT64, -1, 0, "x") || check(y, NPY_FLOAT64, n, 0, "y") || check(rec, NPY_INT64, n, 1, "record") ||
        check(work, NPY_INT64, -1, 1, "work"))
        return NULL;
    ss_lis_result r;
    int st;
    Py_BEGIN_ALLOW_THREADS
    st = ss_identify_lis(img, &p, n, F64(x), F64(y), I64(rec), &r, I64(work), (int64_t)PyArray_SIZE(work));
    Py_END_ALLOW_THREADS
    if (st) return raise_status(st), NULL;
    return Py_BuildValue("i(ddddddddd)dLdLLL", r.solved, r.R[0], r.R[1], r.R[2], r.R[3], r.R[4], r.R[5], r.R[6],
                         r.R[7], r.R[8], r.focal_px, (long long)r.matches, r.false_probability, (long long)r.triads,
                         (long long)r.pyramids, (long long)r.steps);
}

/* identify_track(handle, params, R_prior (9), sigma_deg, x, y, record, work) -> as identify_lis */
static PyObject *py_identify_track(PyObject *self, PyObject *args)
{
    PyObject *cap, *pt;
    PyArrayObject *x, *y, *rec, *work;
    double R0[9], sigma;
    ss_lis_params p;
    (void)self;
    if (!PyArg_ParseTuple(args, "OO!(ddddddddd)dO!O!O!O!", &cap, &PyTuple_Type, &pt, &R0[0], &R0[1], &R0[2], &R0[3],
                          &R0[4], &R0[5], &R0[6], &R0[7], &R0[8], &sigma, &PyArray_Type, &x, &PyArray_Type, &y,
                          &PyArray_Type, &rec, &PyArray_Type, &work))
        return NULL;
    const ss_image *img = handle_image(cap);
    if (!img || parse_lis(pt, &p)) return NULL;
    npy_intp n = PyArray_SIZE(x);
    if (check(x, NPY_FLOAT64, -1, 0, "x") || check(y, NPY_FLOAT64, n, 0, "y") || check(rec, NPY_INT64, n, 1, "record") ||
        check(work, NPY_INT64, -1, 1, "work"))
        return NULL;
    ss_lis_result r;
    int st;
    struct timespec t0, t1;
    Py_BEGIN_ALLOW_THREADS
    clock_gettime(CLOCK_MONOTONIC, &t0);
    st = ss_identify_track(img, &p, R0, sigma, n, F64(x), F64(y), I64(rec), &r, I64(work), (int64_t)PyArray_SIZE(work));
    clock_gettime(CLOCK_MONOTONIC, &t1);
    Py_END_ALLOW_THREADS
    if (st) return raise_status(st), NULL;
    double secs = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    return Py_BuildValue("i(ddddddddd)dLdLLd", r.solved, r.R[0], r.R[1], r.R[2], r.R[3], r.R[4], r.R[5], r.R[6],
                         r.R[7], r.R[8], r.focal_px, (long long)r.matches, r.false_probability, (long long)r.triads,
                         (long long)r.pyramids, secs);
}

static PyObject *py_locate_vec(PyObject *self, PyObject *args)
{
    int level;
    PyArrayObject *xyz, *out;
    (void)self;
    if (!PyArg_ParseTuple(args, "iO!O!", &level, &PyArray_Type, &xyz, &PyArray_Type, &out)) return NULL;
    npy_intp n = PyArray_SIZE(out);
    if (check(xyz, NPY_FLOAT64, 3 * n, 0, "xyz") || check(out, NPY_INT64, n, 1, "out")) return NULL;
    int st = SS_OK;
    Py_BEGIN_ALLOW_THREADS
    for (npy_intp i = 0; i < n && st == SS_OK; i++) st = ss_mesh_locate_vec(level, F64(xyz) + 3 * i, I64(out) + i);
    Py_END_ALLOW_THREADS
    if (st) return raise_status(st), NULL;
    Py_RETURN_NONE;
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
        hdr = Py_BuildValue("{s:I,s:I,s:i,s:I,s:d,s:d,s:d,s:d,s:d,s:d,s:I,s:I,s:y#,s:y,s:i,s:I,s:I,s:d,s:d,"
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
    PyBuffer_Release(&view);
    if (!hdr) return NULL;
    return Py_BuildValue("isN", st, ss_status_message(st), hdr);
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

static PyMethodDef methods[] = {
    {"cellcap_build", py_cellcap_build, METH_VARARGS,
     "cellcap_build(index, level, r, rank, order, scratch, start, n_inner, star, xyz) -> entries needed"},
    {"cellcap_brightest_union", py_cellcap_brightest_union, METH_VARARGS,
     "cellcap_brightest_union(table, ra, dec, r, n, chosen, counts)"},
    {"cellcap_count", py_cellcap_count, METH_VARARGS, "cellcap_count(table, ra, dec, r, counts)"},
    {"cellcap_cone", py_cellcap_cone, METH_VARARGS, "cellcap_cone(table, ra, dec, r, sorted, offsets, out) -> done"},
    {"exact_union", py_exact_union, METH_VARARGS,
     "exact_union(index, xyz, rank, r, n_best, only, first, count, work, chosen)"},
    {"image_handle", py_image_handle, METH_VARARGS, "image_handle(bytes) -> an opened image"},
    {"lis_defaults", py_lis_defaults, METH_NOARGS, "lis_defaults() -> the core's ss_lis_defaults as a tuple"},
    {"lis_work_size", py_lis_work_size, METH_VARARGS, "lis_work_size(handle, params) -> int64 entries"},
    {"identify_lis", py_identify_lis, METH_VARARGS,
     "identify_lis(handle, params, x, y, record, work) -> (solved, R, focal, matches, p_false, triads, pyramids, "
     "steps)"},
    {"identify_track", py_identify_track, METH_VARARGS,
     "identify_track(handle, params, R_prior, sigma_deg, x, y, record, work) -> as identify_lis + C seconds"},
    {"locate_vec", py_locate_vec, METH_VARARGS, "locate_vec(level, xyz, out): cell ids of vectors into out"},
    {"image_open", py_image_open, METH_VARARGS, "image_open(buffer) -> (status, message, header or None)"},
    {"image_query", py_image_query, METH_VARARGS, "image_query(buffer, ra, dec, r, n, offsets, out) -> used"},
    {"image_pairs", py_image_pairs, METH_VARARGS, "image_pairs(buffer, lo_deg, hi_deg) -> (first, last)"},
    {"crc32", py_crc32, METH_VARARGS, "crc32(buffer) -> CRC-32 of the core"},
    {"locate", py_locate, METH_VARARGS, "locate(level, ra, dec, out): cell ids into out"},
    {"cell_info", py_cell_info, METH_VARARGS, "cell_info(level, cells, code, bounds, vertices, area)"},
    {"cap_cells", py_cap_cells, METH_VARARGS, "cap_cells(level, ra, dec, r, out) -> total count"},
    {"index_build", py_index_build, METH_VARARGS, "index_build(index_arrays, ra, dec, mag)"},
    {"index_attach_f32", py_index_attach_f32, METH_VARARGS, "index_attach_f32(index_arrays, out)"},
    {"fewest_over_roll", py_fewest_over_roll, METH_VARARGS,
     "fewest_over_roll(g, margin, offsets, stars, xyz, half_x_rad, half_y_rad, fewest, roll)"},
    {"cone_batch", py_cone_batch, METH_VARARGS, "cone_batch(index, ra, dec, r, offsets, out) -> (done, stats)"},
    {"count_batch", py_count_batch, METH_VARARGS, "count_batch(index, ra, dec, r, counts) -> stats"},
    {"index_pair_count", py_index_pair_count, METH_VARARGS, "index_pair_count(index, r) -> (pairs, stats)"},
    {"cellcap_geometry", py_cellcap_geometry, METH_VARARGS, "cellcap_geometry(level, out): cell centres and radii"},
    {"cellcap_rect_count", py_cellcap_rect_count, METH_VARARGS,
     "cellcap_rect_count(table, ra, dec, roll, half_x, half_y, counts): rectangle counts from the cell caps"},
    {"rect_count_batch", py_rect_count_batch, METH_VARARGS,
     "rect_count_batch(index, ra, dec, roll, half_x, half_y, counts) -> stats"},
    {"brightest_batch", py_brightest_batch, METH_VARARGS,
     "brightest_batch(index, ra, dec, r, n, out, counts) -> stats"},
    {"brightest_union", py_brightest_union, METH_VARARGS,
     "brightest_union(index, ra, dec, r, n, chosen, counts, order, group_start) -> stats"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_core", "starsieve C core binding", -1, methods,
                                    NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__core(void)
{
    import_array();
    PyObject *m = PyModule_Create(&module);
    if (!m) return NULL;
    CoreError = PyErr_NewException("starsieve._core.CoreError", PyExc_ValueError, NULL);
    Py_XINCREF(CoreError);
    if (PyModule_AddObject(m, "CoreError", CoreError) < 0) {
        Py_XDECREF(CoreError);
        Py_DECREF(m);
        return NULL;
    }
    PyModule_AddIntConstant(m, "MAX_LEVEL", SS_MAX_LEVEL);
    PyModule_AddIntConstant(m, "CELLCAP_GEOMETRY", SS_CELLCAP_GEOMETRY);
    return m;
}
