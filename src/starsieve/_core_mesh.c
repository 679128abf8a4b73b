/*
 * The mesh (ss_mesh.c, ss_cap.c): locating directions, cell shapes and codes, the cells of a cap.
 */
#include "_core.h"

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

PyMethodDef ss_py_mesh_methods[] = {
    {"locate", py_locate, METH_VARARGS,
     "locate(level, ra, dec, out): cell ids into out"},
    {"cell_info", py_cell_info, METH_VARARGS,
     "cell_info(level, cells, code, bounds, vertices, area)"},
    {"cap_cells", py_cap_cells, METH_VARARGS,
     "cap_cells(level, ra, dec, r, out) -> total count"},
    {"locate_vec", py_locate_vec, METH_VARARGS,
     "locate_vec(level, xyz, out): cell ids of vectors into out"},
    {NULL, NULL, 0, NULL},
};
