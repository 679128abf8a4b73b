/*
 * Identification (ss_lis.c, ss_track.c): lost in space and tracking on an opened image.
 */
#include "_core.h"

#include <time.h> /* after Python.h, which sets the POSIX level clock_gettime needs */

/* lis_params(...) is a tuple: (focal, width, height, sigma, noise_steps, tol_px, match_px, rms_px, ftol0, ftol1, n_passes,
 * pattern, deep, max_triads, max_pyramids, max_false) */
static int parse_lis(PyObject *t, ss_lis_params *p)
{
    ss_lis_defaults(p);
    return PyArg_ParseTuple(t, "diididddddiiiiid", &p->focal_px, &p->width_px, &p->height_px,
                            &p->centroid_noise_px, &p->noise_steps, &p->tolerance_px, &p->match_radius_px, &p->rms_limit_px, &p->focal_tolerance[0],
                            &p->focal_tolerance[1], &p->n_passes, &p->pattern_stars, &p->deep_pattern_stars,
                            &p->max_triads, &p->max_pyramids, &p->max_false_probability)
               ? 0
               : -1;
}

/* lis_defaults() -> (centroid_noise_px, noise_steps, focal_tolerance0, focal_tolerance1, n_passes, pattern_stars,
 * deep_pattern_stars, max_triads, max_pyramids, max_false_probability): the core's own defaults */
static PyObject *py_lis_defaults(PyObject *self, PyObject *args)
{
    ss_lis_params p;
    (void)self;
    (void)args;
    ss_lis_defaults(&p);
    return Py_BuildValue("diddiiiiid", p.centroid_noise_px, p.noise_steps, p.focal_tolerance[0], p.focal_tolerance[1], p.n_passes,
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

/* A frame's arrays as the core takes them: x and y float64 of one length, record int64 of it, work int64
 * (both written). -1 with the exception set. */
static int check_frame(PyArrayObject *x, PyArrayObject *y, PyArrayObject *rec, PyArrayObject *work)
{
    npy_intp n = PyArray_SIZE(x);
    return check(x, NPY_FLOAT64, -1, 0, "x") || check(y, NPY_FLOAT64, n, 0, "y") ||
                   check(rec, NPY_INT64, n, 1, "record") || check(work, NPY_INT64, -1, 1, "work")
               ? -1
               : 0;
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
    if (check_frame(x, y, rec, work)) return NULL;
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
    if (check_frame(x, y, rec, work)) return NULL;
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

PyMethodDef ss_py_identify_methods[] = {
    {"lis_defaults", py_lis_defaults, METH_NOARGS,
     "lis_defaults() -> the core's ss_lis_defaults as a tuple"},
    {"lis_work_size", py_lis_work_size, METH_VARARGS,
     "lis_work_size(handle, params) -> int64 entries"},
    {"identify_lis", py_identify_lis, METH_VARARGS,
     "identify_lis(handle, params, x, y, record, work) -> (solved, R, focal, matches, p_false, triads, pyramids, "
     "steps)"},
    {"identify_track", py_identify_track, METH_VARARGS,
     "identify_track(handle, params, R_prior, sigma_deg, x, y, record, work) -> as identify_lis + C seconds"},
    {NULL, NULL, 0, NULL},
};
