/*
 * The camera (ss_camera.c) and stars from pixels (ss_find.c). Parameters cross by name, once: camera(...) and
 * find_params(...) take keywords and return the core's struct as bytes, which every call then hands back
 * whole (no per-call parsing of a dozen fields).
 */
#include "_core.h"

/* The struct a bytes object holds, checked for its size; NULL with TypeError set. */
static const void *struct_of(PyObject *b, size_t size, const char *what)
{
    if (!PyBytes_Check(b) || (size_t)PyBytes_GET_SIZE(b) != size) {
        PyErr_Format(PyExc_TypeError, "%s: expected the bytes %s() returns", what, what);
        return NULL;
    }
    return PyBytes_AS_STRING(b);
}

const ss_camera *camera_of(PyObject *b) { return (const ss_camera *)struct_of(b, sizeof(ss_camera), "camera"); }

/* camera(width_px, height_px, focal_px, cx_px=0, cy_px=0, k1=0, k2=0) -> bytes (an ss_camera, checked) */
static PyObject *py_camera(PyObject *self, PyObject *args, PyObject *kw)
{
    static char *names[] = {"width_px", "height_px", "focal_px", "cx_px", "cy_px", "k1", "k2", NULL};
    ss_camera c = {0, 0, 0.0, 0.0, 0.0, 0.0, 0.0};
    (void)self;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "iid|dddd", names, &c.width_px, &c.height_px, &c.focal_px, &c.cx_px,
                                     &c.cy_px, &c.k1, &c.k2))
        return NULL;
    int st = ss_camera_check(&c);
    if (st) return raise_status(st), NULL;
    return PyBytes_FromStringAndSize((const char *)&c, sizeof c);
}

/* camera_undistort(camera, x, y, xp, yp): xp, yp (float64, written) the pinhole pixels of x, y */
static PyObject *py_camera_undistort(PyObject *self, PyObject *args)
{
    PyObject *cb;
    PyArrayObject *x, *y, *xp, *yp;
    (void)self;
    if (!PyArg_ParseTuple(args, "OO!O!O!O!", &cb, &PyArray_Type, &x, &PyArray_Type, &y, &PyArray_Type, &xp,
                          &PyArray_Type, &yp))
        return NULL;
    const ss_camera *c = camera_of(cb);
    npy_intp n = PyArray_SIZE(x);
    if (!c || check(x, NPY_FLOAT64, -1, 0, "x") || check(y, NPY_FLOAT64, n, 0, "y") ||
        check(xp, NPY_FLOAT64, n, 1, "xp") || check(yp, NPY_FLOAT64, n, 1, "yp"))
        return NULL;
    int st;
    Py_BEGIN_ALLOW_THREADS
    st = ss_camera_undistort(c, (int64_t)n, F64(x), F64(y), F64(xp), F64(yp));
    Py_END_ALLOW_THREADS
    if (st) return raise_status(st), NULL;
    Py_RETURN_NONE;
}

/* camera_project(camera, d, margin_px, x, y, seen): each camera-frame direction d[i] (float64, n x 3) through
 * ss_camera_pixel into x, y (NaN behind the camera) and ss_camera_sees's answer into seen (uint8) */
static PyObject *py_camera_project(PyObject *self, PyObject *args)
{
    PyObject *cb;
    PyArrayObject *d, *x, *y, *seen;
    double margin;
    (void)self;
    if (!PyArg_ParseTuple(args, "OO!dO!O!O!", &cb, &PyArray_Type, &d, &margin, &PyArray_Type, &x, &PyArray_Type, &y,
                          &PyArray_Type, &seen))
        return NULL;
    const ss_camera *c = camera_of(cb);
    npy_intp n = PyArray_SIZE(x);
    if (!c || check(d, NPY_FLOAT64, 3 * n, 0, "d") || check(x, NPY_FLOAT64, -1, 1, "x") ||
        check(y, NPY_FLOAT64, n, 1, "y") || check(seen, NPY_UINT8, n, 1, "seen"))
        return NULL;
    const double *dv = F64(d);
    double *xo = F64(x), *yo = F64(y);
    unsigned char *so = (unsigned char *)PyArray_DATA(seen);
    Py_BEGIN_ALLOW_THREADS
    for (npy_intp i = 0; i < n; i++) {
        xo[i] = yo[i] = NAN;
        ss_camera_pixel(c, dv + 3 * i, xo + i, yo + i);
        double sx, sy;
        so[i] = (unsigned char)ss_camera_sees(c, dv + 3 * i, margin, &sx, &sy);
    }
    Py_END_ALLOW_THREADS
    Py_RETURN_NONE;
}

/* camera_directions(camera, x, y, d): the unit camera-frame direction of each pixel (ss_camera_direction) into
 * d (float64, n x 3) */
static PyObject *py_camera_directions(PyObject *self, PyObject *args)
{
    PyObject *cb;
    PyArrayObject *x, *y, *d;
    (void)self;
    if (!PyArg_ParseTuple(args, "OO!O!O!", &cb, &PyArray_Type, &x, &PyArray_Type, &y, &PyArray_Type, &d)) return NULL;
    const ss_camera *c = camera_of(cb);
    npy_intp n = PyArray_SIZE(x);
    if (!c || check(x, NPY_FLOAT64, -1, 0, "x") || check(y, NPY_FLOAT64, n, 0, "y") ||
        check(d, NPY_FLOAT64, 3 * n, 1, "d"))
        return NULL;
    const double *xv = F64(x), *yv = F64(y);
    double *dv = F64(d);
    Py_BEGIN_ALLOW_THREADS
    for (npy_intp i = 0; i < n; i++) ss_camera_direction(c, xv[i], yv[i], dv + 3 * i);
    Py_END_ALLOW_THREADS
    Py_RETURN_NONE;
}

/* camera_fields(camera, focal_px, narrowest_deg, widest_deg) -> the core's field conversions by name: the
 * camera's field across its width at focal_px and the focal length of that field back, the reach of its
 * pinhole at focal_px, and the focal range of the fields narrowest .. widest across its width */
static PyObject *py_camera_fields(PyObject *self, PyObject *args)
{
    PyObject *cb;
    double f, narrow, wide;
    (void)self;
    if (!PyArg_ParseTuple(args, "Oddd", &cb, &f, &narrow, &wide)) return NULL;
    const ss_camera *c = camera_of(cb);
    if (!c) return NULL;
    if (!(f > 0.0 && narrow > 0.0 && narrow <= wide && wide < 180.0)) return raise_status(SS_EDOMAIN), NULL;
    double field = ss_camera_field_deg(f, c->width_px), focal = 0.0, tol = 0.0;
    ss_camera_focal_range(narrow, wide, c->width_px, &focal, &tol);
    return Py_BuildValue("{s:d,s:d,s:d,s:d,s:d}", "field_deg", field, "focal_px", ss_camera_focal_px(field, c->width_px),
                         "reach_deg", ss_camera_reach_deg(c, f), "range_focal_px", focal, "range_tolerance", tol);
}

/* find_params(threshold_sigma=3, min_pixels=3, background_box=64, min_width_px=0.3, max_elongation=4,
 * max_stars=50, saturation=0) -> bytes (an ss_find_params; the core's defaults for what is not given) */
static PyObject *py_find_params(PyObject *self, PyObject *args, PyObject *kw)
{
    static char *names[] = {"threshold_sigma", "min_pixels", "background_box", "min_width_px", "max_elongation",
                            "max_stars", "saturation", NULL};
    ss_find_params p;
    (void)self;
    ss_find_defaults(&p);
    if (!PyArg_ParseTupleAndKeywords(args, kw, "|diiddid", names, &p.threshold_sigma, &p.min_pixels,
                                     &p.background_box, &p.min_width_px, &p.max_elongation, &p.max_stars,
                                     &p.saturation))
        return NULL;
    return PyBytes_FromStringAndSize((const char *)&p, sizeof p);
}

/* find_work_size(width, height, params) -> int64 entries (0: a frame outside the bounds) */
static PyObject *py_find_work_size(PyObject *self, PyObject *args)
{
    int w, h;
    PyObject *pb;
    (void)self;
    if (!PyArg_ParseTuple(args, "iiO", &w, &h, &pb)) return NULL;
    const ss_find_params *p = (const ss_find_params *)struct_of(pb, sizeof(ss_find_params), "find_params");
    if (!p) return NULL;
    return PyLong_FromLongLong((long long)ss_find_work_size(w, h, p));
}

/* The core's pixel type of a 2-D frame (uint8, uint16 or float64, C-contiguous); -1 with TypeError set. */
static int pixel_type(PyArrayObject *a)
{
    int t = PyArray_TYPE(a);
    if (PyArray_NDIM(a) != 2 || !PyArray_IS_C_CONTIGUOUS(a) || !PyArray_ISALIGNED(a) ||
        (t != NPY_UINT8 && t != NPY_UINT16 && t != NPY_FLOAT64)) {
        PyErr_SetString(PyExc_TypeError, "pixels: expected a contiguous 2-D uint8, uint16 or float64 array");
        return -1;
    }
    return t == NPY_UINT8 ? SS_PIXEL_U8 : t == NPY_UINT16 ? SS_PIXEL_U16 : SS_PIXEL_F64;
}

/* The stars array: a contiguous structured array whose items are ss_star (32 bytes). */
static int check_stars(PyArrayObject *s)
{
    if (PyArray_NDIM(s) != 1 || !PyArray_IS_C_CONTIGUOUS(s) || !PyArray_ISWRITEABLE(s) ||
        PyArray_ITEMSIZE(s) != (npy_intp)sizeof(ss_star)) {
        PyErr_SetString(PyExc_TypeError, "stars: expected a contiguous writeable 1-D array of ss_star records");
        return -1;
    }
    return 0;
}

/* find_stars(pixels, params, stars, work) -> {found, detections, rejected, background, background_rms} */
static PyObject *py_find_stars(PyObject *self, PyObject *args)
{
    PyArrayObject *pix, *stars, *work;
    PyObject *pb;
    (void)self;
    if (!PyArg_ParseTuple(args, "O!OO!O!", &PyArray_Type, &pix, &pb, &PyArray_Type, &stars, &PyArray_Type, &work))
        return NULL;
    const ss_find_params *p = (const ss_find_params *)struct_of(pb, sizeof(ss_find_params), "find_params");
    int type = pixel_type(pix);
    if (!p || type < 0 || check_stars(stars) || check(work, NPY_INT64, -1, 1, "work")) return NULL;
    npy_intp h = PyArray_DIM(pix, 0), w = PyArray_DIM(pix, 1);
    if (h > 65536 || w > 65536) return raise_status(SS_EDOMAIN), NULL;
    ss_find_result r;
    int st;
    Py_BEGIN_ALLOW_THREADS
    st = ss_find_stars(PyArray_DATA(pix), type, (int)w, (int)h, (int64_t)w, p, (ss_star *)PyArray_DATA(stars),
                       (int64_t)PyArray_SIZE(stars), &r, I64(work), (int64_t)PyArray_SIZE(work));
    Py_END_ALLOW_THREADS
    if (st) return raise_status(st), NULL;
    return Py_BuildValue("{s:L,s:L,s:L,s:d,s:d}", "found", (long long)r.found, "detections", (long long)r.detections,
                         "rejected", (long long)r.rejected, "background", r.background, "background_rms",
                         r.background_rms);
}

PyMethodDef ss_py_pixels_methods[] = {
    {"camera", (PyCFunction)(void (*)(void))py_camera, METH_VARARGS | METH_KEYWORDS,
     "camera(width_px, height_px, focal_px, cx_px=0, cy_px=0, k1=0, k2=0) -> bytes: the core's ss_camera, checked"},
    {"camera_undistort", py_camera_undistort, METH_VARARGS,
     "camera_undistort(camera, x, y, xp, yp): the pinhole pixels of x, y into xp, yp"},
    {"camera_project", py_camera_project, METH_VARARGS,
     "camera_project(camera, d, margin_px, x, y, seen): directions through the camera (ss_camera_pixel, _sees)"},
    {"camera_directions", py_camera_directions, METH_VARARGS,
     "camera_directions(camera, x, y, d): the directions of pixels (ss_camera_direction)"},
    {"camera_fields", py_camera_fields, METH_VARARGS,
     "camera_fields(camera, focal_px, narrowest_deg, widest_deg) -> dict: the core's field conversions"},
    {"find_params", (PyCFunction)(void (*)(void))py_find_params, METH_VARARGS | METH_KEYWORDS,
     "find_params(threshold_sigma, min_pixels, background_box, min_width_px, max_elongation, max_stars, "
     "saturation) -> bytes: the core's ss_find_params"},
    {"find_work_size", py_find_work_size, METH_VARARGS, "find_work_size(width, height, params) -> int64 entries"},
    {"find_stars", py_find_stars, METH_VARARGS,
     "find_stars(pixels, params, stars, work) -> {found, detections, rejected, background, background_rms}"},
    {NULL, NULL, 0, NULL},
};
