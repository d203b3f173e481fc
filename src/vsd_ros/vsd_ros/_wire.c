/* The 1 kHz CDR codecs in C (issue 21): vsd_ros.wire's encoders and decoders of messages with
 * a std_msgs/Header first and fixed strings and lengths (JointState, EffortCommand), the
 * numbers written into / read out of a template of the Python layout's bytes.
 *
 * Codec(template, fixed, arrays): `template` is a whole message of the layout as the Python
 * encoder writes it (strings, lengths, zero padding, any numbers); `fixed` the (offset, length)
 * regions every message of the layout holds (encapsulation, length words, strings); `arrays`
 * the (offset, count) of each float64 array, in the order encode / decode_into take them.
 * The stamp is the header's: int32 sec at byte 4, uint32 nanosec at byte 8 (little endian,
 * as the template's encapsulation says). Holds to vsd_ros.wire byte for byte: tests/test_fast_wire.py.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <string.h>

#define MAX_ARRAYS 8
#define MAX_FIXED 64

typedef struct {
    PyObject_HEAD
    PyObject *template_;           /* bytes: the layout's message */
    Py_ssize_t size;
    int n_arrays, n_fixed;
    Py_ssize_t array_off[MAX_ARRAYS], array_n[MAX_ARRAYS];
    Py_ssize_t fixed_off[MAX_FIXED], fixed_len[MAX_FIXED];
} Codec;

static int
pairs(PyObject *seq, int max, Py_ssize_t *a, Py_ssize_t *b, Py_ssize_t size, const char *what)
{
    PyObject *fast = PySequence_Fast(seq, what);
    if (!fast)
        return -1;
    Py_ssize_t n = PySequence_Fast_GET_SIZE(fast);
    if (n > max) {
        PyErr_Format(PyExc_ValueError, "%s: at most %d", what, max);
        Py_DECREF(fast);
        return -1;
    }
    for (Py_ssize_t i = 0; i < n; i++) {
        if (!PyArg_ParseTuple(PySequence_Fast_GET_ITEM(fast, i), "nn", &a[i], &b[i])) {
            Py_DECREF(fast);
            return -1;
        }
        if (a[i] < 0 || b[i] < 0 || a[i] + b[i] > size) {
            PyErr_Format(PyExc_ValueError, "%s: region %zd outside the message", what, i);
            Py_DECREF(fast);
            return -1;
        }
    }
    Py_DECREF(fast);
    return (int)n;
}

static int
Codec_init(Codec *self, PyObject *args, PyObject *kwds)
{
    PyObject *template_, *fixed, *arrays;
    if (!PyArg_ParseTuple(args, "SOO", &template_, &fixed, &arrays))
        return -1;
    Py_ssize_t size = PyBytes_GET_SIZE(template_);
    if (size < 12) {
        PyErr_SetString(PyExc_ValueError, "template: shorter than encapsulation + stamp");
        return -1;
    }
    int n_fixed = pairs(fixed, MAX_FIXED, self->fixed_off, self->fixed_len, size, "fixed");
    if (n_fixed < 0)
        return -1;
    int n_arrays = pairs(arrays, MAX_ARRAYS, self->array_off, self->array_n, size, "arrays");
    if (n_arrays < 0)
        return -1;
    for (int i = 0; i < n_arrays; i++) {      /* (offset, count): count doubles must fit */
        if (self->array_off[i] + 8 * self->array_n[i] > size) {
            PyErr_Format(PyExc_ValueError, "arrays: array %d outside the message", i);
            return -1;
        }
    }
    Py_INCREF(template_);
    Py_XSETREF(self->template_, template_);
    self->size = size;
    self->n_fixed = n_fixed;
    self->n_arrays = n_arrays;
    return 0;
}

static void
Codec_dealloc(Codec *self)
{
    Py_XDECREF(self->template_);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

/* n doubles of `obj` to `out`: a C-contiguous float64 buffer (numpy, array('d')) copied
 * whole, else any sequence of numbers (tuple, list) element by element. */
static int
doubles_from(PyObject *obj, char *out, Py_ssize_t n, int which)
{
    if (PyObject_CheckBuffer(obj)) {
        Py_buffer view;
        if (PyObject_GetBuffer(obj, &view, PyBUF_FORMAT | PyBUF_C_CONTIGUOUS) == 0) {
            int ok = view.itemsize == 8 && view.format && strcmp(view.format, "d") == 0
                     && view.len == 8 * n;
            if (ok)
                memcpy(out, view.buf, (size_t)(8 * n));
            PyBuffer_Release(&view);
            if (ok)
                return 0;
        } else {
            PyErr_Clear();
        }
    }
    PyObject *fast = PySequence_Fast(obj, "a sequence of floats");
    if (!fast)
        return -1;
    if (PySequence_Fast_GET_SIZE(fast) != n) {
        PyErr_Format(PyExc_ValueError, "array %d: expected %zd values, got %zd", which, n,
                     PySequence_Fast_GET_SIZE(fast));
        Py_DECREF(fast);
        return -1;
    }
    PyObject **items = PySequence_Fast_ITEMS(fast);
    for (Py_ssize_t i = 0; i < n; i++) {
        double v = PyFloat_AsDouble(items[i]);
        if (v == -1.0 && PyErr_Occurred()) {
            Py_DECREF(fast);
            return -1;
        }
        memcpy(out + 8 * i, &v, 8);
    }
    Py_DECREF(fast);
    return 0;
}

/* encode(sec, nanosec, *arrays) -> bytes: the template with this stamp and these numbers. */
static PyObject *
Codec_encode(Codec *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 2 + self->n_arrays) {
        PyErr_Format(PyExc_TypeError, "encode takes sec, nanosec and %d arrays", self->n_arrays);
        return NULL;
    }
    long long sec = PyLong_AsLongLong(args[0]);
    if (sec == -1 && PyErr_Occurred())
        return NULL;
    long long nanosec = PyLong_AsLongLong(args[1]);
    if (nanosec == -1 && PyErr_Occurred())
        return NULL;
    if (sec < INT32_MIN || sec > INT32_MAX || nanosec < 0 || nanosec > UINT32_MAX) {
        /* struct.error in the Python encoder: the same class of complaint */
        PyErr_SetString(PyExc_OverflowError, "stamp out of range of int32 sec / uint32 nanosec");
        return NULL;
    }
    PyObject *out = PyBytes_FromStringAndSize(PyBytes_AS_STRING(self->template_), self->size);
    if (!out)
        return NULL;
    char *buf = PyBytes_AS_STRING(out);
    int32_t s = (int32_t)sec;
    uint32_t ns = (uint32_t)nanosec;
    memcpy(buf + 4, &s, 4);      /* little endian: the build host's order (checked at import) */
    memcpy(buf + 8, &ns, 4);
    for (int i = 0; i < self->n_arrays; i++) {
        if (doubles_from(args[2 + i], buf + self->array_off[i], self->array_n[i], i) < 0) {
            Py_DECREF(out);
            return NULL;
        }
    }
    return out;
}

/* decode_into(data, *arrays) -> (sec, nanosec), or None when `data` is not of this layout
 * (size, strings or lengths differ: the caller decodes it the general way). Each array: a
 * writable C-contiguous float64 buffer of its count. */
static PyObject *
Codec_decode_into(Codec *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 1 + self->n_arrays) {
        PyErr_Format(PyExc_TypeError, "decode_into takes data and %d arrays", self->n_arrays);
        return NULL;
    }
    Py_buffer data;
    if (PyObject_GetBuffer(args[0], &data, PyBUF_SIMPLE) < 0)
        return NULL;
    const char *d = data.buf, *t = PyBytes_AS_STRING(self->template_);
    int match = data.len == self->size;
    for (int i = 0; match && i < self->n_fixed; i++)
        match = memcmp(d + self->fixed_off[i], t + self->fixed_off[i], (size_t)self->fixed_len[i]) == 0;
    if (!match) {
        PyBuffer_Release(&data);
        Py_RETURN_NONE;
    }
    for (int i = 0; i < self->n_arrays; i++) {
        Py_buffer view;
        if (PyObject_GetBuffer(args[1 + i], &view, PyBUF_WRITABLE | PyBUF_FORMAT | PyBUF_C_CONTIGUOUS) < 0) {
            PyBuffer_Release(&data);
            return NULL;
        }
        int ok = view.itemsize == 8 && view.format && strcmp(view.format, "d") == 0
                 && view.len == 8 * self->array_n[i];
        if (ok)
            memcpy(view.buf, d + self->array_off[i], (size_t)view.len);
        PyBuffer_Release(&view);
        if (!ok) {
            PyBuffer_Release(&data);
            PyErr_Format(PyExc_ValueError, "array %d: expected a float64 buffer of %zd", i,
                         self->array_n[i]);
            return NULL;
        }
    }
    int32_t s;
    uint32_t ns;
    memcpy(&s, d + 4, 4);
    memcpy(&ns, d + 8, 4);
    PyBuffer_Release(&data);
    return Py_BuildValue("(lk)", (long)s, (unsigned long)ns);
}

static PyMethodDef Codec_methods[] = {
    {"encode", (PyCFunction)(void (*)(void))Codec_encode, METH_FASTCALL,
     "encode(sec, nanosec, *arrays) -> bytes of the message."},
    {"decode_into", (PyCFunction)(void (*)(void))Codec_decode_into, METH_FASTCALL,
     "decode_into(data, *arrays) -> (sec, nanosec), or None if data is not of this layout."},
    {NULL}
};

static PyObject *
Codec_size(Codec *self, void *closure)
{
    return PyLong_FromSsize_t(self->size);
}

static PyGetSetDef Codec_getset[] = {
    {"size", (getter)Codec_size, NULL, "bytes per message", NULL},
    {NULL}
};

static PyTypeObject CodecType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "vsd_ros._wire.Codec",
    .tp_doc = "Encoder / decoder of one fixed CDR layout (see the module source).",
    .tp_basicsize = sizeof(Codec),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Codec_init,
    .tp_dealloc = (destructor)Codec_dealloc,
    .tp_methods = Codec_methods,
    .tp_getset = Codec_getset,
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_wire", "vsd_ros.wire's 1 kHz codecs in C.", -1, NULL,
};

PyMODINIT_FUNC
PyInit__wire(void)
{
    const uint16_t one = 1;
    if (*(const uint8_t *)&one != 1) {    /* CDR little endian is written as host order */
        PyErr_SetString(PyExc_ImportError, "vsd_ros._wire needs a little-endian host");
        return NULL;
    }
    if (PyType_Ready(&CodecType) < 0)
        return NULL;
    PyObject *m = PyModule_Create(&module);
    if (!m)
        return NULL;
    Py_INCREF(&CodecType);
    if (PyModule_AddObject(m, "Codec", (PyObject *)&CodecType) < 0) {
        Py_DECREF(&CodecType);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
