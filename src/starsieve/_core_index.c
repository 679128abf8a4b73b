/*
 * The catalog index (ss_index.c): cones, counts, true fields, brightest stars, pairs.
 */
#include "_core.h"

int parse_index(PyObject *tuple, int *level, index_arrays *a, ss_index *ix)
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

PyMethodDef ss_py_index_methods[] = {
    {"index_build", py_index_build, METH_VARARGS,
     "index_build(index_arrays, ra, dec, mag)"},
    {"index_attach_f32", py_index_attach_f32, METH_VARARGS,
     "index_attach_f32(index_arrays, out)"},
    {"cone_batch", py_cone_batch, METH_VARARGS,
     "cone_batch(index, ra, dec, r, offsets, out) -> (done, stats)"},
    {"count_batch", py_count_batch, METH_VARARGS,
     "count_batch(index, ra, dec, r, counts) -> stats"},
    {"index_pair_count", py_index_pair_count, METH_VARARGS,
     "index_pair_count(index, r) -> (pairs, stats)"},
    {"rect_count_batch", py_rect_count_batch, METH_VARARGS,
     "rect_count_batch(index, ra, dec, roll, half_x, half_y, counts) -> stats"},
    {"brightest_batch", py_brightest_batch, METH_VARARGS,
     "brightest_batch(index, ra, dec, r, n, out, counts) -> stats"},
    {"brightest_union", py_brightest_union, METH_VARARGS,
     "brightest_union(index, ra, dec, r, n, chosen, counts, order, group_start) -> stats"},
    {NULL, NULL, 0, NULL},
};
