/*
 * Cell-cap tables (ss_cellcap.c): a field answered from its cell's list.
 */
#include "_core.h"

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

PyMethodDef ss_py_cellcap_methods[] = {
    {"cellcap_geometry", py_cellcap_geometry, METH_VARARGS,
     "cellcap_geometry(level, out): cell centres and radii"},
    {"cellcap_build", py_cellcap_build, METH_VARARGS,
     "cellcap_build(index, level, r, rank, order, scratch, start, n_inner, star, xyz) -> entries needed"},
    {"cellcap_count", py_cellcap_count, METH_VARARGS,
     "cellcap_count(table, ra, dec, r, counts)"},
    {"cellcap_rect_count", py_cellcap_rect_count, METH_VARARGS,
     "cellcap_rect_count(table, ra, dec, roll, half_x, half_y, counts): rectangle counts from the cell caps"},
    {"cellcap_brightest_union", py_cellcap_brightest_union, METH_VARARGS,
     "cellcap_brightest_union(table, ra, dec, r, n, chosen, counts)"},
    {"cellcap_cone", py_cellcap_cone, METH_VARARGS,
     "cellcap_cone(table, ra, dec, r, sorted, offsets, out) -> done"},
    {NULL, NULL, 0, NULL},
};
