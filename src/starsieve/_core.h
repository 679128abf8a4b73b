/*
 * What the parts of the numpy binding of the starsieve C core share (src/starsieve/_core*.c): the numpy
 * C-API (one table for all parts), the core's error, the checks of every array handed in, and the
 * structures two parts read. Each part binds one file of the core and lists its functions in a table
 * that _core.c adds to the module.
 */
#ifndef SS_PY_CORE_H
#define SS_PY_CORE_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#define PY_ARRAY_UNIQUE_SYMBOL starsieve_core_ARRAY_API
#ifndef SS_PY_CORE_MAIN
#define NO_IMPORT_ARRAY
#endif
#include <numpy/arrayobject.h>

#include "starsieve.h"

extern PyObject *ss_py_core_error;

/* Set CoreError for a core status; returns -1. */
int raise_status(int st);

/* A C-contiguous, aligned, writeable-if-asked array of the given type and size (-1: any), else -1 with
 * TypeError or ValueError set. */
int check(PyArrayObject *a, int type, npy_intp size, int writeable, const char *name);

#define F64(a) ((double *)PyArray_DATA(a))
#define I64(a) ((int64_t *)PyArray_DATA(a))

/* An index handed in as a tuple of arrays (_core_index.c). */
typedef struct {
    PyArrayObject *start, *id, *ra, *xyz, *mag, *xyz32;
} index_arrays;
int parse_index(PyObject *tuple, int *level, index_arrays *a, ss_index *ix);

/* The image an image_handle capsule holds (_core_image.c), or NULL with an error set. */
const ss_image *handle_image(PyObject *cap);

extern PyMethodDef ss_py_mesh_methods[];
extern PyMethodDef ss_py_index_methods[];
extern PyMethodDef ss_py_cellcap_methods[];
extern PyMethodDef ss_py_exact_methods[];
extern PyMethodDef ss_py_roll_methods[];
extern PyMethodDef ss_py_image_methods[];
extern PyMethodDef ss_py_identify_methods[];
extern PyMethodDef ss_py_pixels_methods[];

/* The ss_camera a camera() bytes object holds (_core_pixels.c), or NULL with TypeError set. */
const ss_camera *camera_of(PyObject *b);

#endif /* SS_PY_CORE_H */
