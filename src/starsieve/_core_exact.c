/*
 * Exact selection (ss_exact.c).
 */
#include "_core.h"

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

PyMethodDef ss_py_exact_methods[] = {
    {"exact_union", py_exact_union, METH_VARARGS,
     "exact_union(index, xyz, rank, r, n_best, only, first, count, work, chosen)"},
    {NULL, NULL, 0, NULL},
};
