/*
 * The certificate's minimum over roll (ss_roll.c).
 */
#include "_core.h"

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

/* fewest_over_roll_polygon(g, margin, offsets, stars, xyz, normals, fewest, roll): the same for a convex
 * polygon field (normals: (edges, 3) inward unit normals, camera frame) */
static PyObject *py_fewest_over_roll_polygon(PyObject *self, PyObject *args)
{
    PyArrayObject *g, *margin, *offsets, *stars, *xyz, *normals, *fewest, *roll;
    (void)self;
    if (!PyArg_ParseTuple(args, "O!O!O!O!O!O!O!O!", &PyArray_Type, &g, &PyArray_Type, &margin, &PyArray_Type,
                          &offsets, &PyArray_Type, &stars, &PyArray_Type, &xyz, &PyArray_Type, &normals,
                          &PyArray_Type, &fewest, &PyArray_Type, &roll))
        return NULL;
    npy_intp m = PyArray_SIZE(margin);
    if (check(margin, NPY_FLOAT64, -1, 0, "margin") || check(g, NPY_FLOAT64, 3 * m, 0, "g") ||
        check(offsets, NPY_INT64, m + 1, 0, "offsets") || check(stars, NPY_INT64, -1, 0, "stars") ||
        check(xyz, NPY_FLOAT64, -1, 0, "xyz") || check(normals, NPY_FLOAT64, -1, 0, "normals") ||
        check(fewest, NPY_INT64, m, 1, "fewest") || check(roll, NPY_FLOAT64, m, 1, "roll"))
        return NULL;
    const int64_t *off = I64(offsets);
    if (PyArray_SIZE(xyz) % 3 || PyArray_SIZE(normals) % 3) {
        PyErr_SetString(PyExc_ValueError, "xyz, normals: expected 3 n elements");
        return NULL;
    }
    if (off[m] != (int64_t)PyArray_SIZE(stars)) {
        PyErr_SetString(PyExc_ValueError, "offsets: the last offset is not the number of stars");
        return NULL;
    }
    int edges = (int)(PyArray_SIZE(normals) / 3);
    int64_t widest = 0;
    for (npy_intp q = 0; q < m; q++)
        if (off[q + 1] - off[q] > widest) widest = off[q + 1] - off[q];
    int64_t size = 4 * (int64_t)(edges + 2) * widest + 1;
    ss_roll_event *work = PyMem_Malloc((size_t)size * sizeof *work);
    if (!work) return PyErr_NoMemory();
    int64_t done;
    int st;
    Py_BEGIN_ALLOW_THREADS
    st = ss_fewest_over_roll_polygon((int64_t)m, F64(g), F64(margin), off, I64(stars), (int64_t)(PyArray_SIZE(xyz) / 3),
                                     F64(xyz), edges, F64(normals), work, size, I64(fewest), F64(roll), &done);
    Py_END_ALLOW_THREADS
    PyMem_Free(work);
    if (st) return raise_status(st), NULL;
    Py_RETURN_NONE;
}

PyMethodDef ss_py_roll_methods[] = {
    {"fewest_over_roll_polygon", py_fewest_over_roll_polygon, METH_VARARGS,
     "fewest_over_roll_polygon(g, margin, offsets, stars, xyz, normals, fewest, roll)"},
    {"fewest_over_roll", py_fewest_over_roll, METH_VARARGS,
     "fewest_over_roll(g, margin, offsets, stars, xyz, half_x_rad, half_y_rad, fewest, roll)"},
    {NULL, NULL, 0, NULL},
};
