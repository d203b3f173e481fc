/* The sim's per-step work in C (issue 21), on the mjModel / mjData the Python objects hold
 * (MjModel._address / MjData._address) and on preallocated float64 buffers: nothing allocated
 * per step. The Python reference of each function is named beside it; tests/test_fast_sim.py
 * holds them equal.
 *
 *   check(tau, limits) -> int     vsd_sim.commands.check_command's checks, in place: -1 if a
 *                                 value is not finite (tau unchanged), else each clamped to
 *                                 [-limit, limit]; 1 if any was, 0 if none
 *   step(model, data, tau)        vsd_core.physics.Physics.step: ctrl = tau, mj_step
 *   time_ns(data) -> int          round(data.time * 1e9), the sim's integer stamps
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>

#include <mujoco/mujoco.h>

/* A C-contiguous float64 buffer of n doubles (n < 0: any length, written to *n). */
static int
doubles(PyObject *obj, Py_buffer *view, Py_ssize_t *n, int writable, const char *what)
{
    int flags = PyBUF_FORMAT | PyBUF_C_CONTIGUOUS | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, view, flags) < 0)
        return -1;
    if (view->itemsize != 8 || !view->format || strcmp(view->format, "d") != 0
        || (*n >= 0 && view->len != 8 * *n)) {
        PyErr_Format(PyExc_ValueError, "%s: expected a float64 array%s", what,
                     *n >= 0 ? " of the arm's length" : "");
        PyBuffer_Release(view);
        return -1;
    }
    *n = view->len / 8;
    return 0;
}

static PyObject *
check(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 2) {
        PyErr_SetString(PyExc_TypeError, "check(tau, limits)");
        return NULL;
    }
    Py_buffer t, l;
    Py_ssize_t n = -1;
    if (doubles(args[0], &t, &n, 1, "tau") < 0)
        return NULL;
    if (doubles(args[1], &l, &n, 0, "limits") < 0) {
        PyBuffer_Release(&t);
        return NULL;
    }
    double *tau = t.buf;
    const double *limit = l.buf;
    long result = 0;
    for (Py_ssize_t i = 0; i < n; i++) {
        if (!isfinite(tau[i])) {
            result = -1;
            break;
        }
    }
    if (result == 0) {
        for (Py_ssize_t i = 0; i < n; i++) {
            /* np.minimum(np.maximum(tau, -limits), limits) */
            double v = tau[i];
            if (v < -limit[i])
                v = -limit[i];
            if (v > limit[i])
                v = limit[i];
            if (v != tau[i]) {
                tau[i] = v;
                result = 1;
            }
        }
    }
    PyBuffer_Release(&t);
    PyBuffer_Release(&l);
    return PyLong_FromLong(result);
}

static PyObject *
step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 3) {
        PyErr_SetString(PyExc_TypeError, "step(model_address, data_address, tau)");
        return NULL;
    }
    const mjModel *m = PyLong_AsVoidPtr(args[0]);
    if (!m && PyErr_Occurred())
        return NULL;
    mjData *d = PyLong_AsVoidPtr(args[1]);
    if (!d && PyErr_Occurred())
        return NULL;
    if (!m || !d) {
        PyErr_SetString(PyExc_ValueError, "step: null model or data");
        return NULL;
    }
    Py_buffer t;
    Py_ssize_t n = m->nu;
    if (doubles(args[2], &t, &n, 0, "tau") < 0)
        return NULL;
    memcpy(d->ctrl, t.buf, sizeof(mjtNum) * (size_t)m->nu);
    PyBuffer_Release(&t);
    mj_step(m, d);    /* Eq. (23), as Physics.step; MuJoCo's warnings land in d->warning */
    Py_RETURN_NONE;
}

static PyObject *
time_ns(PyObject *self, PyObject *arg)
{
    const mjData *d = PyLong_AsVoidPtr(arg);
    if (!d) {
        if (!PyErr_Occurred())
            PyErr_SetString(PyExc_ValueError, "time_ns: null data");
        return NULL;
    }
    /* Python's round(): to nearest, ties to even, as nearbyint in the default rounding mode */
    return PyLong_FromLongLong((long long)nearbyint(d->time * 1e9));
}

static PyMethodDef methods[] = {
    {"check", (PyCFunction)(void (*)(void))check, METH_FASTCALL,
     "check(tau, limits) -> -1 non-finite (tau unchanged), 1 clamped in place, 0 within limits"},
    {"step", (PyCFunction)(void (*)(void))step, METH_FASTCALL,
     "step(model._address, data._address, tau): ctrl = tau, mj_step"},
    {"time_ns", time_ns, METH_O, "time_ns(data._address) -> round(data.time * 1e9)"},
    {NULL}
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_step", "The sim's per-step work in C (vsd_sim.fast).", -1, methods,
};

PyMODINIT_FUNC
PyInit__step(void)
{
    return PyModule_Create(&module);
}
