/* tpv_sym._sampled_ext: CPython binding of tpv_sampled_step for Controller(backend="c").
 *
 * Why an extension: through ctypes the foreign call alone costs about 1 us, more than
 * the whole overhead budget (< 1 us per Controller.step beyond the C).  Here
 * one C method does what Controller.step does: copy x and ref into the Controller's
 * arrays, call tpv_sampled_step, keep the health bookkeeping (code, steps, t, first
 * fault) and return (thrust, a fresh float64 array of the torque).
 *
 * Built at first use by tpv_sym/flight/controller.py (_extension): the #include of
 * tpv_sampled.c below is replaced by the generated source (codegen.write_sampled, the
 * bytes of generated/tpv_sampled.c), and the result is compiled into the checksummed
 * cache of tpv_sym/build/compiled.py against this interpreter's and NumPy's headers, with
 * -fvisibility=hidden (only PyInit__sampled_ext exported: the generated helpers are inlined).
 *
 * Inputs: a 1-D C-contiguous float64 buffer of the right length is copied directly,
 * and so is a list or tuple of Python floats or ints; anything else (a float32 or strided
 * array, a dict or tpv_sym.Reference for ref, bad input) goes to the Python converter
 * given at construction, convert(t, value, which) with which = 0 (x) or 1 (ref), which
 * returns such a buffer or raises ParameterError.  So the checks and the messages live
 * in one place (controller.py) and nothing here guesses.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <structmember.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>
#include <math.h>
#include <string.h>

#include "tpv_sampled.c"

/* the sizes of x, xc, ref, par and telemetry, read from the generated function's sparsity */
/* from controller.py's build flags: the quaternion tolerance and the health code beyond the law's */
#if !defined(TPV_QUAT_TOL) || !defined(TPV_BAD_QUATERNION)
#error "build with -DTPV_QUAT_TOL=... -DTPV_BAD_QUATERNION=... (tpv_sym/flight/controller.py)"
#endif
#define NX ((Py_ssize_t)tpv_sampled_sparsity_in(0)[0])
#define NXC ((Py_ssize_t)tpv_sampled_sparsity_in(1)[0])
#define NREF ((Py_ssize_t)tpv_sampled_sparsity_in(2)[0])
#define NPAR ((Py_ssize_t)tpv_sampled_sparsity_in(3)[0])
#define NTEL ((Py_ssize_t)tpv_sampled_sparsity_out(4)[0])

typedef struct {
    PyObject_HEAD
    Py_buffer x, xc, ref, par, tel;   /* views of the Controller's arrays (held until dealloc) */
    int have_views;
    double Ts;
    PyObject *convert;                /* convert(t, value, which) -> float64 buffer */
    long long steps;
    int code;                         /* health code of the last step */
    PyObject *t;                      /* t of the last step (None after reset) */
    int fault_code;                   /* first unhealthy code since reset, -1 if none */
    PyObject *fault_t;
} Stepper;

static int is_f64(const Py_buffer *b, Py_ssize_t n) {
    const char *f = b->format;
    if (b->ndim != 1 || b->itemsize != 8 || b->shape == NULL || b->shape[0] != n || f == NULL) return 0;
    if (f[0] == '@' || f[0] == '=') ++f;
#if PY_LITTLE_ENDIAN
    else if (f[0] == '<') ++f;
#endif
    return f[0] == 'd' && f[1] == '\0';
}

/* Copy a 1-D C-contiguous float64 buffer of n items; 1 done, 0 not such a buffer. */
static int copy_buffer(PyObject *obj, double *dst, Py_ssize_t n) {
    Py_buffer b;
    int ok;
    if (PyObject_GetBuffer(obj, &b, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) != 0) {
        PyErr_Clear();
        return 0;
    }
    ok = is_f64(&b, n);
    if (ok) memmove(dst, b.buf, (size_t)n * sizeof(double));
    PyBuffer_Release(&b);
    return ok;
}

/* Copy a list or tuple of n Python floats/ints (or their subclasses); 1 done, 0 not such a sequence. */
static int copy_sequence(PyObject *obj, double *dst, Py_ssize_t n) {
    PyObject **items;
    Py_ssize_t i;
    if (PySequence_Fast_GET_SIZE(obj) != n) return 0;
    items = PySequence_Fast_ITEMS(obj);
    for (i = 0; i < n; ++i) {
        PyObject *v = items[i];
        if (PyFloat_Check(v)) {            /* float and its subclasses (numpy.float64) */
            dst[i] = PyFloat_AS_DOUBLE(v);
        } else if (PyLong_Check(v)) {
            dst[i] = PyLong_AsDouble(v);
            if (dst[i] == -1.0 && PyErr_Occurred()) { PyErr_Clear(); return 0; }
        } else {
            return 0;
        }
    }
    return 1;
}

static int fill(Stepper *s, PyObject *t, PyObject *obj, double *dst, Py_ssize_t n, int which) {
    PyObject *a;
    int ok;
    if (PyArray_Check(obj)) {            /* NumPy directly: cheaper than its buffer export */
        PyArrayObject *arr = (PyArrayObject *)obj;
        if (PyArray_TYPE(arr) == NPY_DOUBLE && PyArray_NDIM(arr) == 1 && PyArray_DIM(arr, 0) == n
            && PyArray_ISCARRAY_RO(arr) && PyArray_ISNOTSWAPPED(arr)) {
            memmove(dst, PyArray_DATA(arr), (size_t)n * sizeof(double));
            return 0;
        }
    } else if (PyList_CheckExact(obj) || PyTuple_CheckExact(obj)) {
        if (copy_sequence(obj, dst, n)) return 0;
    } else if (PyObject_CheckBuffer(obj) && copy_buffer(obj, dst, n)) {
        return 0;
    }
    a = PyObject_CallFunction(s->convert, "OOi", t, obj, which);
    if (a == NULL) return -1;
    ok = copy_buffer(a, dst, n);
    Py_DECREF(a);
    if (!ok) {
        PyErr_Format(PyExc_RuntimeError, "tpv_sym._sampled_ext: the converter returned no float64 vector of %zd", n);
        return -1;
    }
    return 0;
}

static void set_obj(PyObject **slot, PyObject *v) {
    PyObject *old = *slot;
    Py_XINCREF(v);
    *slot = v;
    Py_XDECREF(old);
}

static PyObject *Stepper_step(Stepper *s, PyObject *const *args, Py_ssize_t nargs, PyObject *kwnames) {
    static const char *const names[3] = {"t", "x", "ref"};
    PyObject *a[3] = {NULL, NULL, NULL}, *G, *T, *out;
    Py_ssize_t i, j, nkw = kwnames ? PyTuple_GET_SIZE(kwnames) : 0;
    double thrust, x[NX], ref[NREF], nq;
    npy_intp three = 3;
    int code, bad_q;
    if (!s->have_views) {
        PyErr_SetString(PyExc_TypeError, "Stepper is not initialised");
        return NULL;
    }
    if (nargs > 3) {
        PyErr_Format(PyExc_TypeError, "step(t, x, ref) takes 3 arguments (%zd given)", nargs);
        return NULL;
    }
    for (i = 0; i < nargs; ++i) a[i] = args[i];
    for (i = 0; i < nkw; ++i) {
        PyObject *k = PyTuple_GET_ITEM(kwnames, i);
        for (j = 0; j < 3; ++j)
            if (PyUnicode_CompareWithASCIIString(k, names[j]) == 0) break;
        if (j == 3 || a[j] != NULL) {
            PyErr_Format(PyExc_TypeError, "step(t, x, ref): unexpected or repeated argument %R", k);
            return NULL;
        }
        a[j] = args[nargs + i];
    }
    if (!a[0] || !a[1] || !a[2]) {
        PyErr_SetString(PyExc_TypeError, "step(t, x, ref) takes 3 arguments");
        return NULL;
    }
    /* x and ref into this call's own arrays: a converter written in Python (a dict, a Reference)
     * lets another thread run, which must not overwrite them; from here to the bookkeeping the
     * GIL is held, so each step of a Controller shared by threads is whole */
    if (fill(s, a[0], a[1], x, NX, 0) || fill(s, a[0], a[2], ref, NREF, 1))
        return NULL;
    G = PyArray_SimpleNew(1, &three, NPY_DOUBLE);      /* the torque: a fresh array each call */
    if (G == NULL) return NULL;
    nq = sqrt(x[6] * x[6] + x[7] * x[7] + x[8] * x[8] + x[9] * x[9]);
    bad_q = fabs(nq - 1.0) > TPV_QUAT_TOL;            /* a NaN norm is left to the law (non_finite) */
    if (bad_q) x[6] = x[7] = x[8] = x[9] = NAN;        /* the law's hold command, xc unchanged */
    memcpy(s->x.buf, x, sizeof x);
    memcpy(s->ref.buf, ref, sizeof ref);
    code = tpv_sampled_step(x, (double *)s->xc.buf, ref,
                            (const double *)s->par.buf, s->Ts, &thrust, (double *)PyArray_DATA((PyArrayObject *)G),
                            (double *)s->tel.buf);
    if (bad_q && code != 0) code = TPV_BAD_QUATERNION;
    T = PyFloat_FromDouble(thrust);
    out = T ? PyTuple_New(2) : NULL;
    if (out == NULL) {
        Py_XDECREF(T);
        Py_DECREF(G);
        return NULL;
    }
    PyTuple_SET_ITEM(out, 0, T);
    PyTuple_SET_ITEM(out, 1, G);
    set_obj(&s->t, a[0]);
    s->steps += 1;
    s->code = code;
    if (code != 0 && s->fault_code < 0) {
        s->fault_code = code;
        set_obj(&s->fault_t, a[0]);
    }
    return out;
}

static PyObject *Stepper_reset(Stepper *s, PyObject *unused) {
    (void)unused;
    set_obj(&s->t, Py_None);
    set_obj(&s->fault_t, Py_None);
    s->steps = 0;
    s->code = 0;
    s->fault_code = -1;
    Py_RETURN_NONE;
}

static int view(PyObject *obj, Py_buffer *b, Py_ssize_t n, const char *name) {
    if (PyObject_GetBuffer(obj, b, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_WRITABLE) != 0) return -1;
    if (!is_f64(b, n)) {
        PyBuffer_Release(b);
        PyErr_Format(PyExc_ValueError, "Stepper: %s must be a writable C-contiguous float64 array of %zd", name, n);
        return -1;
    }
    return 0;
}

static int Stepper_init(Stepper *s, PyObject *args, PyObject *kw) {
    static char *kwlist[] = {"x", "xc", "ref", "par", "tel", "Ts", "convert", NULL};
    PyObject *x, *xc, *ref, *par, *tel, *convert;
    double Ts;
    if (s->have_views) {
        PyErr_SetString(PyExc_TypeError, "Stepper is already initialised");
        return -1;
    }
    if (!PyArg_ParseTupleAndKeywords(args, kw, "OOOOOdO", kwlist, &x, &xc, &ref, &par, &tel, &Ts, &convert))
        return -1;
    if (!PyCallable_Check(convert)) {
        PyErr_SetString(PyExc_TypeError, "Stepper: convert must be callable");
        return -1;
    }
    if (view(x, &s->x, NX, "x")) return -1;
    if (view(xc, &s->xc, NXC, "xc")) goto fail_x;
    if (view(ref, &s->ref, NREF, "ref")) goto fail_xc;
    if (view(par, &s->par, NPAR, "par")) goto fail_ref;
    if (view(tel, &s->tel, NTEL, "tel")) goto fail_par;
    s->have_views = 1;
    s->Ts = Ts;
    set_obj(&s->convert, convert);
    Stepper_reset(s, NULL);
    Py_DECREF(Py_None);                 /* Stepper_reset's return value */
    return 0;
fail_par:
    PyBuffer_Release(&s->par);
fail_ref:
    PyBuffer_Release(&s->ref);
fail_xc:
    PyBuffer_Release(&s->xc);
fail_x:
    PyBuffer_Release(&s->x);
    return -1;
}

static void Stepper_dealloc(Stepper *s) {
    if (s->have_views) {
        PyBuffer_Release(&s->x);
        PyBuffer_Release(&s->xc);
        PyBuffer_Release(&s->ref);
        PyBuffer_Release(&s->par);
        PyBuffer_Release(&s->tel);
    }
    Py_XDECREF(s->convert);
    Py_XDECREF(s->t);
    Py_XDECREF(s->fault_t);
    Py_TYPE(s)->tp_free((PyObject *)s);
}

static PyMethodDef Stepper_methods[] = {
    {"step", (PyCFunction)(void (*)(void))Stepper_step, METH_FASTCALL | METH_KEYWORDS,
     "step(t, x, ref) -> (thrust, torque): one sample of tpv_sampled_step (tpv_sym.Controller.step)."},
    {"reset", (PyCFunction)Stepper_reset, METH_NOARGS, "Clear t, steps, the health code and the first fault."},
    {NULL, NULL, 0, NULL}};

static PyMemberDef Stepper_members[] = {
    {"steps", T_LONGLONG, offsetof(Stepper, steps), READONLY, "steps since reset"},
    {"code", T_INT, offsetof(Stepper, code), READONLY, "health code of the last step"},
    {"t", T_OBJECT, offsetof(Stepper, t), READONLY, "t of the last step (None after reset)"},
    {"fault_code", T_INT, offsetof(Stepper, fault_code), READONLY, "first unhealthy code since reset, -1 if none"},
    {"fault_t", T_OBJECT, offsetof(Stepper, fault_t), READONLY, "t of the first unhealthy step"},
    {"Ts", T_DOUBLE, offsetof(Stepper, Ts), READONLY, "sample period [s]"},
    {NULL, 0, 0, 0, NULL}};

static PyTypeObject StepperType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "tpv_sym._sampled_ext.Stepper",
    .tp_basicsize = sizeof(Stepper),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "Stepper(x, xc, ref, par, tel, Ts, convert): tpv_sampled_step on the given float64 arrays.",
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Stepper_init,
    .tp_dealloc = (destructor)Stepper_dealloc,
    .tp_methods = Stepper_methods,
    .tp_members = Stepper_members,
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_sampled_ext",
                                    "CPython binding of tpv_sampled_step (tpv_sym/flight/controller.py).", -1,
                                    NULL, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__sampled_ext(void) {
    PyObject *m;
    import_array();
    if (PyType_Ready(&StepperType) < 0) return NULL;
    m = PyModule_Create(&module);
    if (m == NULL) return NULL;
    Py_INCREF(&StepperType);
    if (PyModule_AddObject(m, "Stepper", (PyObject *)&StepperType) < 0) {
        Py_DECREF(&StepperType);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
