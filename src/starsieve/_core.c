/*
 * Thin numpy binding of the starsieve C core (core/src). Python validates and allocates (starsieve.sky.mesh
 * and the modules that call it); the binding checks buffer types and sizes once more, releases the GIL and
 * calls the core. One part a core file (_core_mesh.c, _core_index.c, _core_cellcap.c, _core_exact.c,
 * _core_roll.c, _core_image.c, _core_identify.c, _core_pixels.c); this file makes the module of their tables.
 */
#define SS_PY_CORE_MAIN
#include "_core.h"

PyObject *ss_py_core_error;

int raise_status(int st)
{
    PyErr_Format(ss_py_core_error, "starsieve core: %s (status %d)", ss_status_message(st), st);
    return -1;
}

/* a C-contiguous, aligned, writeable-if-asked array of the given type and size (-1: any) */
int check(PyArrayObject *a, int type, npy_intp size, int writeable, const char *name)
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

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_core", "starsieve C core binding", -1, NULL,
                                    NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__core(void)
{
    import_array();
    PyObject *m = PyModule_Create(&module);
    if (!m) return NULL;
    PyMethodDef *tables[] = {ss_py_mesh_methods, ss_py_index_methods, ss_py_cellcap_methods, ss_py_exact_methods,
                             ss_py_roll_methods, ss_py_image_methods, ss_py_identify_methods, ss_py_pixels_methods};
    for (size_t k = 0; k < sizeof tables / sizeof tables[0]; k++)
        if (PyModule_AddFunctions(m, tables[k]) < 0) {
            Py_DECREF(m);
            return NULL;
        }
    ss_py_core_error = PyErr_NewException("starsieve._core.CoreError", PyExc_ValueError, NULL);
    Py_XINCREF(ss_py_core_error);
    if (PyModule_AddObject(m, "CoreError", ss_py_core_error) < 0) {
        Py_XDECREF(ss_py_core_error);
        Py_DECREF(m);
        return NULL;
    }
    /* the core's constants Python reads, never copies (tests/test_core_constants.py) */
    struct {
        const char *name;
        double value;
    } floats[] = {{"PAT_DISK_FILL", SS_PAT_DISK_FILL},
                  {"LIS_NOISE_STEP", SS_LIS_NOISE_STEP},
                  {"LIS_MAX_FOCAL_TOLERANCE", SS_LIS_MAX_FOCAL_TOLERANCE},
                  {"LIS_BAND_TOLERANCE", SS_LIS_BAND_TOLERANCE},
                  {"LIS_MAX_PIXEL_DEG", SS_LIS_MAX_PIXEL_DEG},
                  {"LIS_MAX_FIELD_DEG", SS_LIS_MAX_FIELD_DEG},
                  {"MATCH_GATE", SS_MATCH_GATE},
                  {"MATCH_FLOOR_PX", SS_MATCH_FLOOR_PX},
                  {"SECOND_LOOK_SIGMA", SS_SECOND_LOOK_SIGMA}};
    for (size_t k = 0; k < sizeof floats / sizeof floats[0]; k++)
        if (PyModule_AddObject(m, floats[k].name, PyFloat_FromDouble(floats[k].value)) < 0) {
            Py_DECREF(m);
            return NULL;
        }
    PyModule_AddIntConstant(m, "LIS_MAX_NOISE_STEPS", SS_LIS_MAX_NOISE_STEPS);
    PyModule_AddIntConstant(m, "LIS_MAX_CENTROIDS", SS_LIS_MAX_CENTROIDS);
    PyModule_AddIntConstant(m, "SECOND_LOOK_STARS", SS_SECOND_LOOK_STARS);
    PyModule_AddIntConstant(m, "CAMERA_UNDISTORT_STEPS", SS_CAMERA_UNDISTORT_STEPS);
    PyModule_AddIntConstant(m, "MAX_LEVEL", SS_MAX_LEVEL);
    PyModule_AddIntConstant(m, "CELLCAP_GEOMETRY", SS_CELLCAP_GEOMETRY);
    PyModule_AddIntConstant(m, "ROLL_MAX_EDGES", SS_ROLL_MAX_EDGES);
    PyModule_AddIntConstant(m, "LIS_MAX_PATTERN", SS_LIS_MAX_PATTERN);
    return m;
}
