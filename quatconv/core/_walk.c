/* The inner loop of keyframe reduction (quatconv/reduce.py), compiled: the greedy walk and the error at
 * every check point, for one track.
 *
 * Why C: the walk checks each candidate segment against every source point inside it, several candidates
 * per kept key. In numpy each point costs ~100-150 ns (a dozen temporary arrays), and a million-key track
 * needs tens of millions of point checks; here a point is a few multiplies, two sines and no allocation,
 * and a failing candidate stops at its first point over the bound.
 *
 * Plain C99 against the Python C API; arrays come in through the buffer protocol (numpy arrays,
 * C-contiguous float64 / uint8 / int64), so building needs no numpy headers.
 *
 * Layout (reduce.py builds it): n keys, times[n], values[n * dim]; check points 2n - 1, key k at 2k and the
 * midpoint after it at 2k + 1: points[2n - 1] (times) and ref[(2n - 1) * dim] (the source there).
 * Segment [s, e] is checked at the points strictly inside it, 2s + 1 .. 2e - 1.
 *
 * Error: rotations, the chord |got - ref| between sign-aligned unit quaternions (2 sin(angle / 4)),
 * compared squared with the limit's square; otherwise the largest |component difference|.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

typedef struct {
    Py_ssize_t n;
    int dim;
    int rotation; /* values are unit quaternions (x, y, z, w) */
    int step;     /* STEP: the start key's value is held */
    const double *times, *values, *points, *ref;
    double limit;      /* chord (rotations) or absolute difference */
    double limit_sq;   /* limit * limit, for rotations */
    double min_dot;    /* rotations, LINEAR: |q_s . q_e| must exceed this (the largest step allowed) */
    double nlerp_phi;  /* below this angle between the quaternions slerp is normalized lerp */
    double *scratch;   /* walk with errors: the errors of the candidate being checked, by point index */
    double *err;       /* walk with errors: the errors of the kept segments, by point index */
    Py_ssize_t fitted; /* walk with errors: the end of the last candidate that fitted */
} Track;

/* Interpolation weights of one segment, computed once per candidate rather than once per point. */
typedef struct {
    double q0[4], q1[4]; /* rotations: q1 in q0's hemisphere */
    double phi, inv_sin;
    int nlerp;
    double t0, inv_dt;
    const double *v0, *v1; /* vectors */
} Segment;

/* The value halfway between keys a and b: held (STEP), the mean (LINEAR vectors), or (a + b) / |a + b| with
 * b in a's hemisphere (LINEAR rotations: slerp at 0.5, whose two weights are equal; |a + b| >= sqrt 2). */
static inline void halfway(const double *a, const double *b, int dim, int rotation, int step, double *mid) {
    if (step) {
        for (int c = 0; c < dim; c++) mid[c] = a[c];
    } else if (rotation) {
        double dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
        double sign = dot < 0 ? -1.0 : 1.0, norm = 0;
        for (int c = 0; c < 4; c++) {
            mid[c] = a[c] + sign * b[c];
            norm += mid[c] * mid[c];
        }
        norm = sqrt(norm);
        for (int c = 0; c < 4; c++) mid[c] /= norm;
    } else {
        for (int c = 0; c < dim; c++) mid[c] = 0.5 * a[c] + 0.5 * b[c]; /* no overflow near DBL_MAX */
    }
}

/* The chord (rotations, sign-aligned) or largest |component difference| between two values. */
static inline double distance(const double *got, const double *ref, int dim, int rotation) {
    if (rotation) {
        double dot = got[0] * ref[0] + got[1] * ref[1] + got[2] * ref[2] + got[3] * ref[3];
        double sign = dot < 0 ? -1.0 : 1.0, sq = 0;
        for (int c = 0; c < 4; c++) {
            double d = got[c] - sign * ref[c];
            sq += d * d;
        }
        return sqrt(sq);
    }
    double worst = 0;
    for (int c = 0; c < dim; c++) {
        double d = fabs(got[c] - ref[c]);
        if (d > worst || d != d) worst = d; /* NaN counts as over any bound */
    }
    return worst;
}

static void segment_init(const Track *tr, Py_ssize_t s, Py_ssize_t e, Segment *sg) {
    sg->t0 = tr->times[s];
    sg->inv_dt = 1.0 / (tr->times[e] - sg->t0);
    sg->v0 = tr->values + s * tr->dim;
    sg->v1 = tr->values + e * tr->dim;
    if (!tr->rotation || tr->step) return;
    const double *a = sg->v0, *b = sg->v1;
    double dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
    double sign = dot < 0 ? -1.0 : 1.0;
    double dn = 0, dp = 0;
    for (int i = 0; i < 4; i++) {
        sg->q0[i] = a[i];
        sg->q1[i] = sign * b[i];
        double m = sg->q1[i] - a[i], p = sg->q1[i] + a[i];
        dn += m * m;
        dp += p * p;
    }
    /* The angle from the two chords: accurate for tiny and large angles alike (as interpolate.slerp). */
    sg->phi = 2.0 * atan2(sqrt(dn), sqrt(dp));
    sg->nlerp = sg->phi < tr->nlerp_phi;
    sg->inv_sin = sg->nlerp ? 1.0 : 1.0 / sin(sg->phi);
}

/* Error at check point i of segment sg: the chord for rotations, else the largest |difference|. */
static inline double point_error(const Track *tr, const Segment *sg, Py_ssize_t i) {
    const double *ref = tr->ref + i * tr->dim;
    double got[4];
    if (tr->step) {
        for (int c = 0; c < tr->dim; c++) got[c] = sg->v0[c];
    } else {
        double u = (tr->points[i] - sg->t0) * sg->inv_dt;
        if (tr->rotation) {
            double a, b;
            if (sg->nlerp) {
                a = 1.0 - u;
                b = u;
            } else {
                a = sin((1.0 - u) * sg->phi) * sg->inv_sin;
                b = sin(u * sg->phi) * sg->inv_sin;
            }
            double norm = 0;
            for (int c = 0; c < 4; c++) {
                got[c] = a * sg->q0[c] + b * sg->q1[c];
                norm += got[c] * got[c];
            }
            if (sg->nlerp) {
                norm = 1.0 / sqrt(norm);
                for (int c = 0; c < 4; c++) got[c] *= norm;
            }
        } else {
            for (int c = 0; c < tr->dim; c++) got[c] = sg->v0[c] + u * (sg->v1[c] - sg->v0[c]);
        }
    }
    return distance(got, ref, tr->dim, tr->rotation);
}

static inline int point_fits(const Track *tr, const Segment *sg, Py_ssize_t i) {
    double err = point_error(tr, sg, i);
    if (tr->scratch) tr->scratch[i] = err;
    if (tr->rotation) return err * err <= tr->limit_sq;
    return err <= tr->limit;
}

/* Whether segment [s, e] meets the bound at every point strictly inside it. Every 8th point is looked at
 * first: a candidate past the answer usually fails somewhere in its middle, and so is rejected after an
 * eighth of the work. */
static int fits(Track *tr, Py_ssize_t s, Py_ssize_t e) {
    if (tr->rotation && !tr->step) {
        const double *a = tr->values + s * 4, *b = tr->values + e * 4;
        double dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
        if (!(fabs(dot) > tr->min_dot)) return 0;
    }
    Segment sg;
    segment_init(tr, s, e, &sg);
    Py_ssize_t first = 2 * s + 1, last = 2 * e - 1;
    if (last - first >= 32) {
        for (Py_ssize_t i = first + 4; i <= last; i += 8)
            if (!point_fits(tr, &sg, i)) return 0;
        for (Py_ssize_t i = first; i <= last; i++)
            if ((i - first) % 8 != 4 && !point_fits(tr, &sg, i)) return 0;
    } else {
        for (Py_ssize_t i = first; i <= last; i++)
            if (!point_fits(tr, &sg, i)) return 0;
    }
    if (tr->scratch) {
        /* Ends only grow on success, so the last candidate that fitted is the segment kept. */
        memcpy(tr->err + first, tr->scratch + first, (size_t)(last - first + 1) * sizeof(double));
        tr->fitted = e;
    }
    return 1;
}

/* The errors inside a kept segment that no successful check recorded ([s, s + 1], never checked). */
static void record_segment(Track *tr, Py_ssize_t s, Py_ssize_t e) {
    Segment sg;
    segment_init(tr, s, e, &sg);
    for (Py_ssize_t i = 2 * s + 1; i < 2 * e; i++) tr->err[i] = point_error(tr, &sg, i);
}

/* The error at kept key k: its stored value against the reference there. */
static void record_key(const Track *tr, Py_ssize_t k) {
    Track at_key = *tr;
    at_key.step = 1;
    Segment sg;
    segment_init(&at_key, k, k, &sg);
    tr->err[2 * k] = point_error(&at_key, &sg, 2 * k);
}

/* The furthest end e in (s, last] with [s, e] meeting the bound, assuming (as a greedy walk must) that a
 * segment that fails does not fit again further on. [s, s + 1] always fits: it reproduces the keys.
 * Search: the previous segment's length is the first guess (lengths change slowly along a track), then
 * galloping away from it, then bisection: O(L log L) point checks for a segment of L keys, O(1) checks of
 * three points for a key that must stay. */
static Py_ssize_t reach(Track *tr, Py_ssize_t s, Py_ssize_t last, Py_ssize_t guess) {
    if (s + 1 >= last) return last;
    Py_ssize_t lo = s + 1, hi = last + 1; /* lo fits; hi fails (last + 1: none known) */
    Py_ssize_t g = s + (guess < 2 ? 2 : guess);
    if (g > last) g = last;
    if (fits(tr, s, g)) {
        lo = g;
        for (Py_ssize_t inc = 1; lo < last; inc *= 2) {
            Py_ssize_t e = lo + inc > last ? last : lo + inc;
            if (!fits(tr, s, e)) {
                hi = e;
                break;
            }
            lo = e;
        }
        if (lo == last) return last;
    } else {
        hi = g;
        for (Py_ssize_t inc = 1; hi - inc > lo; inc *= 2) {
            Py_ssize_t e = hi - inc;
            if (fits(tr, s, e)) {
                lo = e;
                break;
            }
            hi = e;
        }
    }
    while (hi - lo > 1) {
        Py_ssize_t m = lo + (hi - lo) / 2;
        if (fits(tr, s, m))
            lo = m;
        else
            hi = m;
    }
    return lo;
}

static int parse_track(Track *tr, Py_buffer *times, Py_buffer *values, Py_buffer *points, Py_buffer *ref,
                       int rotation, int step) {
    Py_ssize_t n = times->len / (Py_ssize_t)sizeof(double);
    if (n < 2) {
        PyErr_SetString(PyExc_ValueError, "_walk: a track needs at least 2 keys");
        return 0;
    }
    if (values->len % (n * (Py_ssize_t)sizeof(double))) {
        PyErr_SetString(PyExc_ValueError, "_walk: values do not divide into one row per key");
        return 0;
    }
    int dim = (int)(values->len / (n * (Py_ssize_t)sizeof(double)));
    if (dim < 1 || dim > 4 || (rotation && dim != 4)) {
        PyErr_Format(PyExc_ValueError, "_walk: expected 1-4 components per key (4 for rotations), got %d", dim);
        return 0;
    }
    if (points->len != (2 * n - 1) * (Py_ssize_t)sizeof(double) ||
        ref->len != (2 * n - 1) * dim * (Py_ssize_t)sizeof(double)) {
        PyErr_SetString(PyExc_ValueError, "_walk: expected 2n - 1 check points and reference rows");
        return 0;
    }
    tr->n = n;
    tr->dim = dim;
    tr->rotation = rotation;
    tr->step = step;
    tr->times = times->buf;
    tr->values = values->buf;
    tr->points = points->buf;
    tr->ref = ref->buf;
    return 1;
}

static PyObject *walk(PyObject *self, PyObject *args) {
    Py_buffer times, values, points, ref, keep;
    PyObject *err_obj = Py_None;
    Py_buffer err = {0};
    int rotation, step;
    double limit, min_dot, nlerp_phi;
    if (!PyArg_ParseTuple(args, "y*y*y*y*w*ppddd|O", &times, &values, &points, &ref, &keep, &rotation, &step,
                          &limit, &min_dot, &nlerp_phi, &err_obj))
        return NULL;
    Track tr = {0};
    PyObject *result = NULL;
    if (err_obj != Py_None && PyObject_GetBuffer(err_obj, &err, PyBUF_WRITABLE | PyBUF_C_CONTIGUOUS) < 0) {
        err.obj = NULL;
        goto done;
    }
    if (!parse_track(&tr, &times, &values, &points, &ref, rotation, step)) goto done;
    if (keep.len != tr.n) {
        PyErr_SetString(PyExc_ValueError, "_walk.walk: keep must have one byte per key");
        goto done;
    }
    if (err.obj) {
        if (err.len != (2 * tr.n - 1) * (Py_ssize_t)sizeof(double)) {
            PyErr_SetString(PyExc_ValueError, "_walk.walk: expected 2n - 1 error outputs");
            goto done;
        }
        tr.scratch = PyMem_RawMalloc((size_t)err.len);
        if (!tr.scratch) {
            PyErr_NoMemory();
            goto done;
        }
        tr.err = err.buf;
    }
    tr.limit = limit;
    tr.limit_sq = limit * limit;
    tr.min_dot = min_dot;
    tr.nlerp_phi = nlerp_phi;
    uint8_t *kept = keep.buf;
    Py_ssize_t count = 1;
    Py_BEGIN_ALLOW_THREADS
    memset(kept, 0, (size_t)tr.n);
    kept[0] = 1;
    Py_ssize_t s = 0, guess = 2;
    while (s < tr.n - 1) {
        tr.fitted = -1;
        Py_ssize_t e = reach(&tr, s, tr.n - 1, guess);
        if (tr.err) {
            if (tr.fitted != e) record_segment(&tr, s, e);
            record_key(&tr, s);
        }
        kept[e] = 1;
        count++;
        guess = e - s;
        s = e;
    }
    if (tr.err) record_key(&tr, s);
    Py_END_ALLOW_THREADS
    result = PyLong_FromSsize_t(count);
done:
    PyMem_RawFree(tr.scratch);
    if (err.obj) PyBuffer_Release(&err);
    PyBuffer_Release(&times);
    PyBuffer_Release(&values);
    PyBuffer_Release(&points);
    PyBuffer_Release(&ref);
    PyBuffer_Release(&keep);
    return result;
}

static PyObject *errors(PyObject *self, PyObject *args) {
    Py_buffer times, values, points, ref, kept, out;
    int rotation, step;
    double nlerp_phi;
    if (!PyArg_ParseTuple(args, "y*y*y*y*y*w*ppd", &times, &values, &points, &ref, &kept, &out, &rotation,
                          &step, &nlerp_phi))
        return NULL;
    Track tr = {0};
    PyObject *result = NULL;
    if (!parse_track(&tr, &times, &values, &points, &ref, rotation, step)) goto done;
    Py_ssize_t nk = kept.len / (Py_ssize_t)sizeof(int64_t);
    if (out.len != (2 * tr.n - 1) * (Py_ssize_t)sizeof(double) || nk < 1) {
        PyErr_SetString(PyExc_ValueError, "_walk.errors: expected 2n - 1 outputs and at least one kept key");
        goto done;
    }
    const int64_t *k = kept.buf;
    for (Py_ssize_t j = 0; j < nk; j++) {
        if (k[j] < 0 || k[j] >= tr.n || (j && k[j] <= k[j - 1])) {
            PyErr_SetString(PyExc_ValueError, "_walk.errors: kept keys must be increasing key indices");
            goto done;
        }
    }
    tr.nlerp_phi = nlerp_phi;
    tr.err = out.buf;
    Py_BEGIN_ALLOW_THREADS
    memset(tr.err, 0, (size_t)out.len);
    for (Py_ssize_t j = 0; j < nk; j++) {
        record_key(&tr, k[j]);
        if (j + 1 < nk) record_segment(&tr, k[j], k[j + 1]);
    }
    Py_END_ALLOW_THREADS
    result = Py_NewRef(Py_None);
done:
    PyBuffer_Release(&times);
    PyBuffer_Release(&values);
    PyBuffer_Release(&points);
    PyBuffer_Release(&ref);
    PyBuffer_Release(&kept);
    PyBuffer_Release(&out);
    return result;
}

static int check_layout(Py_buffer *values, Py_ssize_t n, int rotation, Py_ssize_t out_len, Py_ssize_t row,
                        int *dim) {
    /* n comes from the caller: bound it by the buffer before multiplying with it. */
    *dim = n > 1 && n <= values->len / (Py_ssize_t)sizeof(double)
               ? (int)(values->len / (n * (Py_ssize_t)sizeof(double)))
               : 0;
    if (n < 2 || *dim < 1 || *dim > 4 || (rotation && *dim != 4) ||
        values->len != n * *dim * (Py_ssize_t)sizeof(double) ||
        out_len != (2 * n - 1) * (row ? *dim : 1) * (Py_ssize_t)sizeof(double)) {
        PyErr_SetString(PyExc_ValueError, "_walk: expected n >= 2 keys of 1-4 components and 2n - 1 rows");
        return 0;
    }
    return 1;
}

/* A LINEAR or STEP track's values at its check points: out[2k] = key k, out[2k + 1] = halfway(k, k + 1). */
static PyObject *check_values(PyObject *self, PyObject *args) {
    Py_buffer values, out;
    int rotation, step, dim;
    Py_ssize_t n;
    if (!PyArg_ParseTuple(args, "y*w*npp", &values, &out, &n, &rotation, &step)) return NULL;
    PyObject *result = NULL;
    if (!check_layout(&values, n, rotation, out.len, 1, &dim)) goto done;
    const double *v = values.buf;
    double *ref = out.buf;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t k = 0; k < n; k++) {
        memcpy(ref + 2 * k * dim, v + k * dim, (size_t)dim * sizeof(double));
        if (k + 1 < n) halfway(v + k * dim, v + (k + 1) * dim, dim, rotation, step, ref + (2 * k + 1) * dim);
    }
    Py_END_ALLOW_THREADS
    result = Py_NewRef(Py_None);
done:
    PyBuffer_Release(&values);
    PyBuffer_Release(&out);
    return result;
}

/* How far a LINEAR or STEP track's own curve is from target at its check points (keys and midpoints):
 * chord or largest |difference| into out (2n - 1), without trigonometry (see halfway). */
static PyObject *curve_errors(PyObject *self, PyObject *args) {
    Py_buffer values, target, out;
    int rotation, step, dim;
    Py_ssize_t n;
    if (!PyArg_ParseTuple(args, "y*y*w*npp", &values, &target, &out, &n, &rotation, &step)) return NULL;
    PyObject *result = NULL;
    if (!check_layout(&values, n, rotation, out.len, 0, &dim)) goto done;
    if (target.len != (2 * n - 1) * dim * (Py_ssize_t)sizeof(double)) {
        PyErr_SetString(PyExc_ValueError, "_walk.curve_errors: expected 2n - 1 target rows");
        goto done;
    }
    const double *v = values.buf, *t = target.buf;
    double *err = out.buf;
    Py_BEGIN_ALLOW_THREADS
    double mid[4];
    for (Py_ssize_t k = 0; k < n; k++) {
        err[2 * k] = distance(v + k * dim, t + 2 * k * dim, dim, rotation);
        if (k + 1 == n) break;
        halfway(v + k * dim, v + (k + 1) * dim, dim, rotation, step, mid);
        err[2 * k + 1] = distance(mid, t + (2 * k + 1) * dim, dim, rotation);
    }
    Py_END_ALLOW_THREADS
    result = Py_NewRef(Py_None);
done:
    PyBuffer_Release(&values);
    PyBuffer_Release(&target);
    PyBuffer_Release(&out);
    return result;
}

static PyMethodDef methods[] = {
    {"walk", walk, METH_VARARGS,
     "walk(times, values, points, ref, keep, rotation, step, limit, min_dot, nlerp_phi, err=None) -> keys kept\n\n"
     "Greedy reduction of one track: sets keep[k] = 1 for the kept keys (first and last always); with err\n"
     "(float64, 2n - 1), also the error at every check point of the result, as errors() gives it."},
    {"errors", errors, METH_VARARGS,
     "errors(times, values, points, ref, kept, out, rotation, step, nlerp_phi) -> None\n\n"
     "Error at every check point of the kept keys (int64 indices) interpolated: chord or abs difference."},
    {"check_values", check_values, METH_VARARGS,
     "check_values(values, out, n, rotation, step) -> None\n\n"
     "A LINEAR or STEP track's values at its keys (rows 2k) and halfway between them (rows 2k + 1)."},
    {"curve_errors", curve_errors, METH_VARARGS,
     "curve_errors(values, target, out, n, rotation, step) -> None\n\n"
     "Chord or abs difference of a LINEAR or STEP track's curve from target at its keys and midpoints."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_walk", "Keyframe reduction's inner loop.", -1,
                                    methods};

PyMODINIT_FUNC PyInit__walk(void) { return PyModule_Create(&module); }
