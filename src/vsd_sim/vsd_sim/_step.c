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
 *   CommandAge(dt_ns, max_age_ns, held, applied)
 *                                 vsd_sim.command_age.CommandAge with the held torque copied
 *                                 into `held` (float64, n) and the applied one into `applied`
 *                                 (returned by for_step), the ages into a reused buffer
 *                                 (take_ages() -> bytes of float64 s); its methods hold the GIL
 *                                 throughout, so offer (executor thread) and for_step (the
 *                                 real-time thread) each see the other's whole update
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <structmember.h>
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

/* ---- CommandAge ------------------------------------------------------------------------ */
typedef struct {
    PyObject_HEAD
    long long dt_ns, max_age_ns, floor_ns, held_stamp;
    int have, applied_once;
    Py_ssize_t n;
    PyObject *applied_obj;          /* the array for_step hands out */
    Py_buffer held, applied;
    double *ages;
    Py_ssize_t n_ages, cap_ages;
    long long expired_commands, out_of_order, skipped_states, late_commands, expired_steps;
} CommandAge;

static PyObject *S_HELD, *S_EXPIRED, *S_OUT_OF_ORDER;

static int
CommandAge_init(CommandAge *self, PyObject *args, PyObject *kwds)
{
    PyObject *held, *applied;
    if (!PyArg_ParseTuple(args, "LLOO", &self->dt_ns, &self->max_age_ns, &held, &applied))
        return -1;
    if (self->dt_ns <= 0) {
        PyErr_SetString(PyExc_ValueError, "dt_ns must be positive");
        return -1;
    }
    Py_ssize_t n = -1;
    if (doubles(held, &self->held, &n, 1, "held") < 0)
        return -1;
    if (doubles(applied, &self->applied, &n, 1, "applied") < 0) {
        PyBuffer_Release(&self->held);
        return -1;
    }
    self->n = n;
    Py_INCREF(applied);
    self->applied_obj = applied;
    self->floor_ns = -1;
    self->cap_ages = 4096;
    self->ages = PyMem_Malloc(sizeof(double) * (size_t)self->cap_ages);
    if (!self->ages) {
        PyErr_NoMemory();
        return -1;
    }
    return 0;
}

static void
CommandAge_dealloc(CommandAge *self)
{
    if (self->applied_obj) {
        PyBuffer_Release(&self->held);
        PyBuffer_Release(&self->applied);
        Py_DECREF(self->applied_obj);
    }
    PyMem_Free(self->ages);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

/* offer(stamp_ns, tau, now_ns) -> 'held' | 'expired' | 'out of order' */
static PyObject *
CommandAge_offer(CommandAge *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 3) {
        PyErr_SetString(PyExc_TypeError, "offer(stamp_ns, tau, now_ns)");
        return NULL;
    }
    long long stamp = PyLong_AsLongLong(args[0]);
    if (stamp == -1 && PyErr_Occurred())
        return NULL;
    long long now = PyLong_AsLongLong(args[2]);
    if (now == -1 && PyErr_Occurred())
        return NULL;
    if ((self->have && stamp <= self->held_stamp) || stamp < self->floor_ns || stamp > now) {
        self->out_of_order++;
        Py_INCREF(S_OUT_OF_ORDER);
        return S_OUT_OF_ORDER;
    }
    if (now - stamp > self->max_age_ns) {
        self->expired_commands++;
        Py_INCREF(S_EXPIRED);
        return S_EXPIRED;
    }
    Py_buffer t;
    Py_ssize_t n = self->n;
    if (doubles(args[1], &t, &n, 0, "tau") < 0)
        return NULL;
    if (self->have) {
        /* Python's // floors; the stamps only grow here, so C's truncation is the same */
        long long gap = (stamp - self->held_stamp) / self->dt_ns - 1;
        if (gap > 0)
            self->skipped_states += gap;
    }
    memcpy(self->held.buf, t.buf, (size_t)(8 * n));
    PyBuffer_Release(&t);
    self->held_stamp = stamp;
    self->have = 1;
    self->applied_once = 0;
    Py_INCREF(S_HELD);
    return S_HELD;
}

/* for_step(now_ns) -> (applied, age_ns) | (None, age_ns) expired | (None, None) none yet */
static PyObject *
CommandAge_for_step(CommandAge *self, PyObject *arg)
{
    long long now = PyLong_AsLongLong(arg);
    if (now == -1 && PyErr_Occurred())
        return NULL;
    if (!self->have)
        return Py_BuildValue("(OO)", Py_None, Py_None);
    long long age = now - self->held_stamp;
    if (age > self->max_age_ns) {
        self->expired_steps++;
        return Py_BuildValue("(OL)", Py_None, age);
    }
    if (!self->applied_once) {
        self->applied_once = 1;
        if (age >= self->dt_ns)
            self->late_commands++;
    }
    if (self->n_ages == self->cap_ages) {
        double *grown = PyMem_Realloc(self->ages, sizeof(double) * (size_t)(2 * self->cap_ages));
        if (!grown)
            return PyErr_NoMemory();
        self->ages = grown;
        self->cap_ages *= 2;
    }
    self->ages[self->n_ages++] = (double)age * 1e-9;
    memcpy(self->applied.buf, self->held.buf, (size_t)(8 * self->n));
    return Py_BuildValue("(OL)", self->applied_obj, age);
}

static PyObject *
CommandAge_clear(CommandAge *self, PyObject *const *args, Py_ssize_t nargs)
{
    long long floor_ns = -1;
    if (nargs > 1) {
        PyErr_SetString(PyExc_TypeError, "clear(floor_ns=-1)");
        return NULL;
    }
    if (nargs == 1) {
        floor_ns = PyLong_AsLongLong(args[0]);
        if (floor_ns == -1 && PyErr_Occurred())
            return NULL;
    }
    self->have = 0;
    self->floor_ns = floor_ns;
    Py_RETURN_NONE;
}

static PyObject *
CommandAge_age_ns(CommandAge *self, PyObject *arg)
{
    long long now = PyLong_AsLongLong(arg);
    if (now == -1 && PyErr_Occurred())
        return NULL;
    if (!self->have)
        Py_RETURN_NONE;
    return PyLong_FromLongLong(now - self->held_stamp);
}

static PyObject *
CommandAge_take_ages(CommandAge *self, PyObject *unused)
{
    PyObject *out = PyBytes_FromStringAndSize((const char *)self->ages, (Py_ssize_t)(8 * self->n_ages));
    if (out)
        self->n_ages = 0;
    return out;
}

static PyObject *
CommandAge_held_stamp_ns(CommandAge *self, void *closure)
{
    if (!self->have)
        Py_RETURN_NONE;
    return PyLong_FromLongLong(self->held_stamp);
}

static PyMethodDef CommandAge_methods[] = {
    {"offer", (PyCFunction)(void (*)(void))CommandAge_offer, METH_FASTCALL, "as CommandAge.offer"},
    {"for_step", (PyCFunction)CommandAge_for_step, METH_O, "as CommandAge.for_step"},
    {"clear", (PyCFunction)(void (*)(void))CommandAge_clear, METH_FASTCALL, "as CommandAge.clear"},
    {"age_ns", (PyCFunction)CommandAge_age_ns, METH_O, "as CommandAge.age_ns"},
    {"take_ages", (PyCFunction)CommandAge_take_ages, METH_NOARGS,
     "the ages (s) since the last call as float64 bytes; resets"},
    {NULL}
};

#define COUNTER(name) {#name, T_LONGLONG, offsetof(CommandAge, name), 0, NULL}
static PyMemberDef CommandAge_members[] = {
    {"dt_ns", T_LONGLONG, offsetof(CommandAge, dt_ns), READONLY, NULL},
    {"max_age_ns", T_LONGLONG, offsetof(CommandAge, max_age_ns), 0, NULL},
    COUNTER(expired_commands), COUNTER(out_of_order), COUNTER(skipped_states),
    COUNTER(late_commands), COUNTER(expired_steps),
    {NULL}
};

static PyGetSetDef CommandAge_getset[] = {
    {"held_stamp_ns", (getter)CommandAge_held_stamp_ns, NULL, "stamp of the held command (None before the first)", NULL},
    {NULL}
};

static PyTypeObject CommandAgeType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "vsd_sim._step.CommandAge",
    .tp_doc = "vsd_sim.command_age.CommandAge's rules on preallocated buffers (see the module source).",
    .tp_basicsize = sizeof(CommandAge),
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_BASETYPE,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)CommandAge_init,
    .tp_dealloc = (destructor)CommandAge_dealloc,
    .tp_methods = CommandAge_methods,
    .tp_members = CommandAge_members,
    .tp_getset = CommandAge_getset,
};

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
    S_HELD = PyUnicode_InternFromString("held");
    S_EXPIRED = PyUnicode_InternFromString("expired");
    S_OUT_OF_ORDER = PyUnicode_InternFromString("out of order");
    if (!S_HELD || !S_EXPIRED || !S_OUT_OF_ORDER || PyType_Ready(&CommandAgeType) < 0)
        return NULL;
    PyObject *m = PyModule_Create(&module);
    if (!m)
        return NULL;
    Py_INCREF(&CommandAgeType);
    if (PyModule_AddObject(m, "CommandAge", (PyObject *)&CommandAgeType) < 0) {
        Py_DECREF(&CommandAgeType);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
