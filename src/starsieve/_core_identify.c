/*
 * Identification on an opened image: the search's and the solve's parameters by name, a frame's centroids to its
 * attitude (ss_solve_centroids: the lens, the search, the fit) and tracking (ss_identify_track); pixels to
 * attitude (ss_solve_pixels).
 */
#include "_core.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <time.h> /* after Python.h, which sets the POSIX level clock_gettime needs */

/* The ss_lis_params a lis_params() bytes object holds; NULL with TypeError set. */
static const ss_lis_params *lis_of(PyObject *b)
{
    if (!PyBytes_Check(b) || PyBytes_GET_SIZE(b) != (Py_ssize_t)sizeof(ss_lis_params)) {
        PyErr_SetString(PyExc_TypeError, "params: expected the bytes lis_params() returns");
        return NULL;
    }
    return (const ss_lis_params *)PyBytes_AS_STRING(b);
}

/* lis_params(centroid_noise_px=..., noise_steps=..., tolerance_px=0,
 * match_radius_px=0, rms_limit_px=0, focal_tolerance=(f0[, f1]), pattern_stars=..., deep_pattern_stars=...,
 * max_triads=..., max_pyramids=..., max_false_probability=...) -> bytes: the core's ss_lis_params, its
 * defaults (ss_lis_defaults) for what is not given; the number of passes is focal_tolerance's length */
static PyObject *py_lis_params(PyObject *self, PyObject *args, PyObject *kw)
{
    static char *names[] = {"centroid_noise_px", "noise_steps", "tolerance_px",
                            "match_radius_px", "rms_limit_px", "focal_tolerance", "pattern_stars",
                            "deep_pattern_stars", "max_triads", "max_pyramids", "max_false_probability", NULL};
    ss_lis_params p;
    PyObject *ftol = NULL;
    (void)self;
    ss_lis_defaults(&p);
    if (!PyArg_ParseTupleAndKeywords(args, kw, "|didddO!iiiid", names, &p.centroid_noise_px, &p.noise_steps, &p.tolerance_px, &p.match_radius_px,
                                     &p.rms_limit_px, &PyTuple_Type, &ftol, &p.pattern_stars, &p.deep_pattern_stars,
                                     &p.max_triads, &p.max_pyramids, &p.max_false_probability))
        return NULL;
    if (ftol) {
        Py_ssize_t k = PyTuple_GET_SIZE(ftol);
        if (k < 1 || k > 2) {
            PyErr_SetString(PyExc_ValueError, "focal_tolerance: one or two passes");
            return NULL;
        }
        p.n_passes = (int)k;
        for (Py_ssize_t i = 0; i < k; i++) {
            p.focal_tolerance[i] = PyFloat_AsDouble(PyTuple_GET_ITEM(ftol, i));
            if (PyErr_Occurred()) return NULL;
        }
    }
    return PyBytes_FromStringAndSize((const char *)&p, sizeof p);
}

/* lis_defaults() -> {centroid_noise_px, noise_steps, focal_tolerance (a pass each), pattern_stars,
 * deep_pattern_stars, max_triads, max_pyramids, max_false_probability}: the core's own defaults, by name */
static PyObject *py_lis_defaults(PyObject *self, PyObject *args)
{
    ss_lis_params p;
    (void)self;
    (void)args;
    ss_lis_defaults(&p);
    PyObject *passes = p.n_passes == 2 ? Py_BuildValue("(dd)", p.focal_tolerance[0], p.focal_tolerance[1])
                                       : Py_BuildValue("(d)", p.focal_tolerance[0]);
    if (!passes) return NULL;
    return Py_BuildValue("{s:d,s:i,s:N,s:i,s:i,s:i,s:i,s:d}", "centroid_noise_px", p.centroid_noise_px, "noise_steps",
                         p.noise_steps, "focal_tolerance", passes, "pattern_stars", p.pattern_stars,
                         "deep_pattern_stars", p.deep_pattern_stars, "max_triads", p.max_triads, "max_pyramids",
                         p.max_pyramids, "max_false_probability", p.max_false_probability);
}

/* lis_bands(focal_px, focal_tolerance) -> [(centre focal, tolerance), ...]: the core's bands of a pass
 * (ss_lis_bands, ss_lis_band), in the order it searches them */
static PyObject *py_lis_bands(PyObject *self, PyObject *args)
{
    double f, t;
    (void)self;
    if (!PyArg_ParseTuple(args, "dd", &f, &t)) return NULL;
    int bands = ss_lis_bands(t);
    PyObject *out = PyList_New(bands);
    if (!out) return NULL;
    for (int b = 0; b < bands; b++) {
        double tb, fb = ss_lis_band(f, t, b, &tb);
        PyObject *item = Py_BuildValue("(dd)", fb, tb);
        if (!item) {
            Py_DECREF(out);
            return NULL;
        }
        PyList_SET_ITEM(out, b, item);
    }
    return out;
}

/* lis_work_size(handle, camera, params) -> int */
static PyObject *py_lis_work_size(PyObject *self, PyObject *args)
{
    PyObject *cap, *cb, *pb;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOO", &cap, &cb, &pb)) return NULL;
    const ss_image *img = handle_image(cap);
    const ss_camera *cam = camera_of(cb);
    if (!cam) return NULL;
    const ss_lis_params *p = lis_of(pb);
    if (!img || !p) return NULL;
    return PyLong_FromLongLong((long long)ss_lis_work_size(img, cam, p));
}

/* An attitude R (row-major 9) as a 3 x 3 float64 array (a new reference), or None when not solved. */
static PyObject *rotation_or_none(int solved, const double R[9])
{
    if (!solved) Py_RETURN_NONE;
    npy_intp dims[2] = {3, 3};
    PyObject *a = PyArray_SimpleNew(2, dims, NPY_FLOAT64);
    if (a) memcpy(PyArray_DATA((PyArrayObject *)a), R, 9 * sizeof(double));
    return a;
}

/* The search's result by name: {solved, R, focal_px, matches, false_probability, triads, pyramids, steps,
 * lost_in_space}. */
static PyObject *lis_dict(const ss_lis_result *r)
{
    return Py_BuildValue("{s:O,s:N,s:d,s:L,s:d,s:L,s:L,s:L,s:O}", "solved", r->solved ? Py_True : Py_False, "R",
                         rotation_or_none(r->solved, r->R), "focal_px", r->focal_px, "matches", (long long)r->matches,
                         "false_probability", r->false_probability, "triads", (long long)r->triads, "pyramids",
                         (long long)r->pyramids, "steps", (long long)r->steps, "lost_in_space",
                         r->lost_in_space ? Py_True : Py_False);
}

/* A solve's result by name: the search's (lis), the finder's (find), the refit's (refit) and the whole's. */
static PyObject *solve_dict(const ss_solve_result *r)
{
    PyObject *find = Py_BuildValue("{s:L,s:L,s:L,s:d,s:d}", "found", (long long)r->find.found, "detections",
                                   (long long)r->find.detections, "rejected", (long long)r->find.rejected,
                                   "background", r->find.background, "background_rms", r->find.background_rms);
    PyObject *refit = Py_BuildValue("{s:i,s:d,s:d,s:d,s:d,s:d,s:d,s:d,s:d,s:L}", "order", r->refit.order, "focal_px",
                                    r->refit.focal_px, "k1", r->refit.k1, "k2", r->refit.k2, "sigma_focal_px",
                                    r->refit.sigma_focal_px, "sigma_k1", r->refit.sigma_k1, "sigma_k2",
                                    r->refit.sigma_k2, "rms_start_px", r->refit.rms_start_px, "rms_px",
                                    r->refit.rms_px, "matches", (long long)r->refit.matches);
    PyObject *lis = lis_dict(&r->lis);
    if (!find || !refit || !lis) {
        Py_XDECREF(find), Py_XDECREF(refit), Py_XDECREF(lis);
        return NULL;
    }
    int told = r->covariance[0] > 0.0; /* a covariance the matches gave (zero where they gave none) */
    return Py_BuildValue("{s:O,s:N,s:d,s:d,s:d,s:L,s:L,s:d,s:O,s:N,s:d,s:N,s:N,s:N}", "solved",
                         r->solved ? Py_True : Py_False, "R", rotation_or_none(r->solved, r->R), "focal_px",
                         r->focal_px, "k1", r->k1, "k2", r->k2, "stars", (long long)r->stars, "matches",
                         (long long)r->matches, "false_probability", r->false_probability, "second_look",
                         r->second_look ? Py_True : Py_False, "covariance", rotation_or_none(told, r->covariance),
                         "noise_px", r->noise_px, "find", find, "lis", lis, "refit", refit);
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

/* The ss_solve_params a solve_params() bytes object holds; NULL with TypeError set. */
static const ss_solve_params *solve_of(PyObject *b)
{
    if (!PyBytes_Check(b) || PyBytes_GET_SIZE(b) != (Py_ssize_t)sizeof(ss_solve_params)) {
        PyErr_SetString(PyExc_TypeError, "params: expected the bytes solve_params() returns");
        return NULL;
    }
    return (const ss_solve_params *)PyBytes_AS_STRING(b);
}

/* identify_track(handle, camera, params, R_prior (9), sigma_deg, x, y, record, work) -> the search's result by name
 * (lis_dict) and seconds: the core's time alone */
static PyObject *py_identify_track(PyObject *self, PyObject *args)
{
    PyObject *cap, *cb, *pb;
    PyArrayObject *x, *y, *rec, *work;
    double R0[9], sigma;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOO(ddddddddd)dO!O!O!O!", &cap, &cb, &pb, &R0[0], &R0[1], &R0[2], &R0[3], &R0[4],
                          &R0[5], &R0[6], &R0[7], &R0[8], &sigma, &PyArray_Type, &x, &PyArray_Type, &y, &PyArray_Type,
                          &rec, &PyArray_Type, &work))
        return NULL;
    const ss_image *img = handle_image(cap);
    const ss_camera *cam = camera_of(cb);
    const ss_lis_params *pp = lis_of(pb);
    if (!img || !cam || !pp) return NULL;
    npy_intp n = PyArray_SIZE(x);
    if (check_frame(x, y, rec, work)) return NULL;
    ss_lis_result r;
    int st;
    struct timespec t0, t1;
    Py_BEGIN_ALLOW_THREADS
    clock_gettime(CLOCK_MONOTONIC, &t0);
    st = ss_identify_track(img, cam, pp, R0, sigma, n, F64(x), F64(y), I64(rec), &r, I64(work),
                           (int64_t)PyArray_SIZE(work));
    clock_gettime(CLOCK_MONOTONIC, &t1);
    Py_END_ALLOW_THREADS
    if (st) return raise_status(st), NULL;
    double secs = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    PyObject *out = lis_dict(&r), *t = PyFloat_FromDouble(secs);
    if (!out || !t || PyDict_SetItemString(out, "seconds", t) < 0) {
        Py_XDECREF(out), Py_XDECREF(t);
        return NULL;
    }
    Py_DECREF(t);
    return out;
}

static PyObject *py_solve_params(PyObject *self, PyObject *args, PyObject *kw)
{
    static char *names[] = {"camera", "find", "lis", "refit_terms", "refit_radius_px", NULL};
    PyObject *cb, *fb, *lb;
    ss_solve_params p;
    (void)self;
    ss_solve_defaults(&p);
    if (!PyArg_ParseTupleAndKeywords(args, kw, "OOO|id", names, &cb, &fb, &lb, &p.refit_terms, &p.refit_radius_px))
        return NULL;
    const ss_camera *cam = camera_of(cb);
    const ss_lis_params *lis = lis_of(lb);
    if (!cam || !lis) return NULL;
    if (!PyBytes_Check(fb) || PyBytes_GET_SIZE(fb) != (Py_ssize_t)sizeof(ss_find_params)) {
        PyErr_SetString(PyExc_TypeError, "find: expected the bytes find_params() returns");
        return NULL;
    }
    p.camera = *cam;
    memcpy(&p.find, PyBytes_AS_STRING(fb), sizeof p.find);
    p.lis = *lis;
    return PyBytes_FromStringAndSize((const char *)&p, sizeof p);
}

/* solve_work_size(handle, params) -> int64 entries (0: a bad camera) */
static PyObject *py_solve_work_size(PyObject *self, PyObject *args)
{
    PyObject *cap, *pb;
    (void)self;
    if (!PyArg_ParseTuple(args, "OO", &cap, &pb)) return NULL;
    const ss_image *img = handle_image(cap);
    const ss_solve_params *p = solve_of(pb);
    if (!img || !p) return NULL;
    return PyLong_FromLongLong((long long)ss_solve_work_size(img, p));
}

/* solve_pixels(handle, params, pixels, stars, record, work) -> the solve's result by name (solve_dict) */
static PyObject *py_solve_pixels(PyObject *self, PyObject *args)
{
    PyObject *cap, *pb;
    PyArrayObject *pix, *stars, *rec, *work;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOO!O!O!O!", &cap, &pb, &PyArray_Type, &pix, &PyArray_Type, &stars, &PyArray_Type,
                          &rec, &PyArray_Type, &work))
        return NULL;
    const ss_image *img = handle_image(cap);
    const ss_solve_params *p = solve_of(pb);
    if (!img || !p) return NULL;
    int t = PyArray_TYPE(pix);
    if (PyArray_NDIM(pix) != 2 || !PyArray_IS_C_CONTIGUOUS(pix) || !PyArray_ISALIGNED(pix) ||
        (t != NPY_UINT8 && t != NPY_UINT16 && t != NPY_FLOAT64)) {
        PyErr_SetString(PyExc_TypeError, "pixels: expected a contiguous 2-D uint8, uint16 or float64 array");
        return NULL;
    }
    int type = t == NPY_UINT8 ? SS_PIXEL_U8 : t == NPY_UINT16 ? SS_PIXEL_U16 : SS_PIXEL_F64;
    if (PyArray_NDIM(stars) != 1 || !PyArray_IS_C_CONTIGUOUS(stars) || !PyArray_ISWRITEABLE(stars) ||
        PyArray_ITEMSIZE(stars) != (npy_intp)sizeof(ss_star)) {
        PyErr_SetString(PyExc_TypeError, "stars: expected a contiguous writeable 1-D array of ss_star records");
        return NULL;
    }
    npy_intp cap_n = PyArray_SIZE(stars);
    if (check(rec, NPY_INT64, cap_n, 1, "record") || check(work, NPY_INT64, -1, 1, "work")) return NULL;
    npy_intp h = PyArray_DIM(pix, 0), w = PyArray_DIM(pix, 1);
    if (h > 65536 || w > 65536) return raise_status(SS_EDOMAIN), NULL;
    ss_solve_result r;
    int st;
    Py_BEGIN_ALLOW_THREADS
    st = ss_solve_pixels(img, p, PyArray_DATA(pix), type, (int)w, (int)h, (int64_t)w, (ss_star *)PyArray_DATA(stars),
                         (int64_t)cap_n, I64(rec), &r, I64(work), (int64_t)PyArray_SIZE(work));
    Py_END_ALLOW_THREADS
    if (st) return raise_status(st), NULL;
    return solve_dict(&r);
}

/* One centroid's brightness and place in the caller's frame, for the stable sort of a frame brightest first. */
typedef struct {
    double mag;
    npy_intp at;
} by_mag;

static int by_mag_cmp(const void *a, const void *b)
{
    const by_mag *p = a, *q = b;
    return p->mag < q->mag ? -1 : p->mag > q->mag ? 1 : p->at < q->at ? -1 : p->at > q->at;
}

/* A 1-D float64 array of obj (a new reference), NULL with ValueError set. */
static PyArrayObject *column(PyObject *obj, const char *name)
{
    PyArrayObject *a = (PyArrayObject *)PyArray_FROMANY(obj, NPY_FLOAT64, 1, 1, NPY_ARRAY_CARRAY_RO);
    if (!a) {
        PyErr_Clear();
        PyErr_Format(PyExc_ValueError, "%s must be a 1-D array of numbers", name);
    }
    return a;
}

/* solve_frame(handle, params, x, y, mag or None, work) -> the solve's result by name (solve_dict; None for a
 * frame of fewer than 3 centroids) with ids, ra_deg, dec_deg, roll_deg and seconds: ss_solve_centroids on a
 * frame's raw centroids in any order, all of a Solver's call but its own dict: the frame checked (one length,
 * finite), sorted brightest first (stable) and cut to the core's SS_LIS_MAX_CENTROIDS, the catalog id of each
 * centroid in the caller's order (0: unmatched), the attitude's angles, and the core's time alone. */
static PyObject *py_solve_frame(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 6 || !PyArray_Check(args[5])) {
        PyErr_SetString(PyExc_TypeError, "solve_frame(handle, params, x, y, mag, work)");
        return NULL;
    }
    const ss_image *img = handle_image(args[0]);
    const ss_solve_params *p = solve_of(args[1]);
    PyArrayObject *work = (PyArrayObject *)args[5];
    if (!img || !p || check(work, NPY_INT64, -1, 1, "work")) return NULL;
    PyArrayObject *x = column(args[2], "x"), *y = x ? column(args[3], "y") : NULL, *m = NULL;
    PyObject *ids = NULL, *out = NULL;
    by_mag *order = NULL;
    if (!y) goto done;
    if (args[4] != Py_None && !(m = column(args[4], "mag"))) goto done;
    npy_intp n = PyArray_SIZE(x);
    if (PyArray_SIZE(y) != n || (m && PyArray_SIZE(m) != n)) {
        PyErr_SetString(PyExc_ValueError, "x, y and mag must be 1-D arrays of one length");
        goto done;
    }
    const double *xs = F64(x), *ys = F64(y), *ms = m ? F64(m) : NULL;
    int sorted = 1;
    for (npy_intp i = 0; i < n; i++) {
        if (!isfinite(xs[i]) || !isfinite(ys[i]) || (ms && !isfinite(ms[i]))) {
            PyErr_SetString(PyExc_ValueError, "centroids must be finite numbers");
            goto done;
        }
        if (ms && i > 0 && ms[i] < ms[i - 1]) sorted = 0;
    }
    if (!(ids = PyArray_ZEROS(1, &n, NPY_INT64, 0))) goto done;
    if (n < 3) {
        out = Py_BuildValue("{s:O,s:O}", "result", Py_None, "ids", ids);
        goto done;
    }
    npy_intp k = n < SS_LIS_MAX_CENTROIDS ? n : SS_LIS_MAX_CENTROIDS;
    double fx[SS_LIS_MAX_CENTROIDS], fy[SS_LIS_MAX_CENTROIDS];
    int64_t rec[SS_LIS_MAX_CENTROIDS];
    npy_intp at[SS_LIS_MAX_CENTROIDS];
    if (!sorted) {
        if (!(order = PyMem_Malloc((size_t)n * sizeof *order))) {
            PyErr_NoMemory();
            goto done;
        }
        for (npy_intp i = 0; i < n; i++) order[i].mag = ms[i], order[i].at = i;
        qsort(order, (size_t)n, sizeof *order, by_mag_cmp);
    }
    for (npy_intp i = 0; i < k; i++) {
        at[i] = order ? order[i].at : i;
        fx[i] = xs[at[i]], fy[i] = ys[at[i]];
    }
    ss_solve_result r;
    int st;
    struct timespec t0, t1;
    Py_BEGIN_ALLOW_THREADS
    clock_gettime(CLOCK_MONOTONIC, &t0);
    st = ss_solve_centroids(img, p, (int64_t)k, fx, fy, rec, &r, I64(work), (int64_t)PyArray_SIZE(work));
    clock_gettime(CLOCK_MONOTONIC, &t1);
    Py_END_ALLOW_THREADS
    if (st) {
        raise_status(st);
        goto done;
    }
    double secs = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    int64_t *id = (int64_t *)PyArray_DATA((PyArrayObject *)ids);
    for (npy_intp i = 0; i < k; i++) {
        uint64_t cid;
        double xyz[3], mag;
        unsigned flags;
        if (rec[i] >= 0 && ss_image_star(img, rec[i], &cid, xyz, &mag, &flags) == SS_OK) id[at[i]] = (int64_t)cid;
    }
    double ra = 0.0, dec = 0.0, roll = 0.0;
    if (r.solved) ss_attitude_angles(r.R, &ra, &dec, &roll);
    PyObject *res = solve_dict(&r);
    if (!res) goto done;
    out = Py_BuildValue("{s:N,s:O,s:d,s:d,s:d,s:d}", "result", res, "ids", ids, "ra_deg", ra, "dec_deg", dec,
                        "roll_deg", roll, "seconds", secs);
done:
    PyMem_Free(order);
    Py_XDECREF(ids);
    Py_XDECREF(x), Py_XDECREF(y), Py_XDECREF(m);
    return out;
}

PyMethodDef ss_py_identify_methods[] = {
    {"lis_bands", py_lis_bands, METH_VARARGS, "lis_bands(focal_px, focal_tolerance) -> the core's bands of a pass"},
    {"lis_defaults", py_lis_defaults, METH_NOARGS,
     "lis_defaults() -> the core's ss_lis_defaults by name"},
    {"lis_params", (PyCFunction)(void (*)(void))py_lis_params, METH_VARARGS | METH_KEYWORDS,
     "lis_params(**options) -> bytes: the core's ss_lis_params by name"},
    {"solve_params", (PyCFunction)(void (*)(void))py_solve_params, METH_VARARGS | METH_KEYWORDS,
     "solve_params(camera, find, lis, refit_terms=-1, refit_radius_px=0) -> bytes: the core's ss_solve_params"},
    {"solve_work_size", py_solve_work_size, METH_VARARGS, "solve_work_size(handle, params) -> int64 entries"},
    {"solve_frame", (PyCFunction)(void (*)(void))py_solve_frame, METH_FASTCALL,
     "solve_frame(handle, params, x, y, mag, work) -> {result (the solve's by name, or None), ids, ra_deg, dec_deg, "
     "roll_deg, seconds}"},
    {"solve_pixels", py_solve_pixels, METH_VARARGS,
     "solve_pixels(handle, params, pixels, stars, record, work) -> the solve's result by name: solved, R, focal_px, "
     "k1, k2, stars, matches, false_probability, second_look, covariance (3 x 3, rad^2, or None), noise_px, "
     "find {...}, lis {...}, refit {...}"},
    {"lis_work_size", py_lis_work_size, METH_VARARGS,
     "lis_work_size(handle, camera, params) -> int64 entries"},
    {"identify_track", py_identify_track, METH_VARARGS,
     "identify_track(handle, camera, params, R_prior, sigma_deg, x, y, record, work) -> the search's result by name: "
     "solved, "
     "R, focal_px, matches, false_probability, triads, pyramids, steps, lost_in_space, seconds"},
    {NULL, NULL, 0, NULL},
};
