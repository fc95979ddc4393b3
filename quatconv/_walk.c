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
} Track;

/* Interpolation weights of one segment, computed once per candidate rather than once per point. */
typedef struct {
    double q0[4], q1[4]; /* rotations: q1 in q0's hemisphere */
    double phi, inv_sin;
    int nlerp;
    double t0, inv_dt;
    const double *v0, *v1; /* vectors */
} Segment;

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
    if (tr->rotation) {
        double dot = got[0] * ref[0] + got[1] * ref[1] + got[2] * ref[2] + got[3] * ref[3];
        double sign = dot < 0 ? -1.0 : 1.0, sq = 0;
        for (int c = 0; c < 4; c++) {
            double d = got[c] - sign * ref[c];
            sq += d * d;
        }
        return sqrt(sq);
    }
    double worst = 0;
    for (int c = 0; c < tr->dim; c++) {
        double d = fabs(got[c] - ref[c]);
        if (d > worst || d != d) worst = d; /* NaN counts as over any bound */
    }
    return worst;
}

static inline int point_fits(const Track *tr, const Segment *sg, Py_ssize_t i) {
    double err = point_error(tr, sg, i);
    if (tr->rotation) return err * err <= tr->limit_sq;
    return err <= tr->limit;
}

/* Whether segment [s, e] meets the bound at every point strictly inside it. Every 8th point is looked at
 * first: a candidate past the answer usually fails somewhere in its middle, and so is rejected after an
 * eighth of the work. */
static int fits(const Track *tr, Py_ssize_t s, Py_ssize_t e) {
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
        return 1;
    }
    for (Py_ssize_t i = first; i <= last; i++)
        if (!point_fits(tr, &sg, i)) return 0;
    return 1;
}

/* The furthest end e in (s, last] with [s, e] meeting the bound, assuming (as a greedy walk must) that a
 * segment that fails does not fit again further on. [s, s + 1] always fits: it reproduces the keys.
 * Search: the previous segment's length is the first guess (lengths change slowly along a track), then
 * galloping away from it, then bisection: O(L log L) point checks for a segment of L keys, O(1) checks of
 * three points for a key that must stay. */
static Py_ssize_t reach(const Track *tr, Py_ssize_t s, Py_ssize_t last, Py_ssize_t guess) {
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
    int rotation, step;
    double limit, min_dot, nlerp_phi;
    if (!PyArg_ParseTuple(args, "y*y*y*y*w*ppddd", &times, &values, &points, &ref, &keep, &rotation, &step,
                          &limit, &min_dot, &nlerp_phi))
        return NULL;
    Track tr;
    PyObject *result = NULL;
    if (!parse_track(&tr, &times, &values, &points, &ref, rotation, step)) goto done;
    if (keep.len != tr.n) {
        PyErr_SetString(PyExc_ValueError, "_walk.walk: keep must have one byte per key");
        goto done;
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
        Py_ssize_t e = reach(&tr, s, tr.n - 1, guess);
        kept[e] = 1;
        count++;
        guess = e - s;
        s = e;
    }
    Py_END_ALLOW_THREADS
    result = PyLong_FromSsize_t(count);
done:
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
    Track tr;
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
    double *err = out.buf;
    Py_BEGIN_ALLOW_THREADS
    memset(err, 0, (size_t)out.len);
    Segment sg;
    for (Py_ssize_t j = 0; j < nk; j++) {
        /* At a kept key: the stored value against the source, a segment of length 0. */
        Track at_key = tr;
        at_key.step = 1;
        segment_init(&at_key, k[j], k[j], &sg);
        err[2 * k[j]] = point_error(&at_key, &sg, 2 * k[j]);
        if (j + 1 < nk) {
            segment_init(&tr, k[j], k[j + 1], &sg);
            for (Py_ssize_t i = 2 * k[j] + 1; i < 2 * k[j + 1]; i++) err[i] = point_error(&tr, &sg, i);
        }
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

static PyMethodDef methods[] = {
    {"walk", walk, METH_VARARGS,
     "walk(times, values, points, ref, keep, rotation, step, limit, min_dot, nlerp_phi) -> keys kept\n\n"
     "Greedy reduction of one track: sets keep[k] = 1 for the kept keys (first and last always)."},
    {"errors", errors, METH_VARARGS,
     "errors(times, values, points, ref, kept, out, rotation, step, nlerp_phi) -> None\n\n"
     "Error at every check point of the kept keys (int64 indices) interpolated: chord or abs difference."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_walk", "Keyframe reduction's inner loop.", -1,
                                    methods};

PyMODINIT_FUNC PyInit__walk(void) { return PyModule_Create(&module); }
