/* mwmr-fmi native FMI layer: the in-process Python binding of the slave interface (mwmr_slave.h).
 *
 * Each operation calls the method of the same name of the FMU's Python slave (fmus.slave.Slave, the Protocol
 * that fmus.adapter.BlockSlave satisfies) with the GIL held, and forwards the slave's queued log messages after
 * it.  A Python exception fails the operation with its text; a KeyboardInterrupt (a Ctrl-C that the host's
 * Python delivered inside the FMU's code) fails it as MWMR_INTERRUPTED and is handed back to the host's
 * interpreter (PyErr_SetInterrupt: the host's next Python code raises it).  The interpreter is the host's, or
 * one mwmr_python.c starts; the binding keeps nothing per process or per library: the boot module's functions
 * are referenced by each slave.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mwmr_names.h"
#include "mwmr_platform.h"
#include "mwmr_python.h"
#include "mwmr_slave.h"

/* The Python methods, in the order of the slave interface's operations (create is boot's load). */
enum {
    M_SET, M_GET, M_INIT, M_STEP, M_GET_STATE, M_SET_STATE, M_SERIALIZE, M_DESERIALIZE, M_FREE_STATE, M_RESET, M_FREE,
    M_N
};
static const char *const METHODS[M_N] = {"set_values", "get_values",      "initialise",        "step",
                                         "get_state",  "set_state",       "serialize_state",   "deserialize_state",
                                         "free_state", "reset",           "free"};

/* This copy's binding of the C-API, at every call (a slave keeps no pointer into the binary: mwmr_slave.h). */
#define PY (mwmr_python_bound())

struct mwmr_slave {
    void *sink;
    const mwmr_pyapi *py; /* this copy's binding, set by enter() for the operation under way only (the next
                             operation may come through another copy of the binary: it sets it again) */
    PyObj *obj, *queue, *drain, *methods[M_N];
    PyObj *input_list; /* reused between steps */
    char **strings;    /* the strings of the last get_values of strings */
    size_t n_strings;
};

struct mwmr_slave_state {
    PyObj *obj, *free_state; /* the state, and its slave's free_state (a state may outlive its instance) */
};

/* A state of the slave s holding obj (a new reference, taken over); NULL out of memory. GIL held. */
static mwmr_slave_state *new_state(mwmr_slave *s, PyObj *obj) {
    mwmr_slave_state *st = malloc(sizeof *st);
    if (!st) {
        s->py->Py_DecRef(obj);
        return NULL;
    }
    st->obj = obj;
    st->free_state = s->methods[M_FREE_STATE];
    s->py->Py_IncRef(st->free_state);
    return st;
}

static void logf_(mwmr_slave *s, mwmr_status st, const char *fmt, ...) {
    char text[4096];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    mwmr_slave_log(s->sink, st, NULL, text);
}

/* Take the GIL; 0 (logged) when the interpreter is gone (the host's Python finalised at exit). */
static int enter(mwmr_slave *s, int *g, const char *op) {
    const mwmr_pyapi *py = s->py = PY;
    if (!mwmr_python_alive(py)) {
        logf_(s, MWMR_ERROR, "%s: the Python interpreter of this process has been finalised", op);
        return 0;
    }
    *g = py->PyGILState_Ensure();
    return 1;
}

/* Forward the slave's queued log messages (pythonfmu's Fmi2Slave.log appends to log_queue) and empty it. */
static void drain(mwmr_slave *s) {
    const mwmr_pyapi *py = s->py;
    if (!s->queue || !s->drain) return;
    mwmr_ssize n = py->PyList_Size(s->queue);
    if (n <= 0) {
        if (n < 0) py->PyErr_Clear();
        return;
    }
    PyObj *msgs = py->PyObject_CallFunctionObjArgs(s->drain, s->queue, NULL);
    if (!msgs) {
        char *e = mwmr_python_error(py, NULL);
        logf_(s, MWMR_ERROR, "the FMU's log messages could not be read: %s", e ? e : "?");
        free(e);
        return;
    }
    mwmr_ssize k = py->PyList_Size(msgs);
    for (mwmr_ssize i = 0; i < k; i++) {
        PyObj *m = py->PyList_GetItem(msgs, i);
        long status = py->PyLong_AsLong(py->PyTuple_GetItem(m, 0));
        const char *cat = py->PyUnicode_AsUTF8AndSize(py->PyTuple_GetItem(m, 1), NULL);
        const char *text = py->PyUnicode_AsUTF8AndSize(py->PyTuple_GetItem(m, 2), NULL);
        if (status < MWMR_OK || status > MWMR_ERROR) status = MWMR_ERROR;
        if (text) mwmr_slave_log(s->sink, (mwmr_status)status, cat, text);
    }
    py->PyErr_Clear();
    py->Py_DecRef(msgs);
}

/* The pending Python exception of a failed operation, logged naming it; MWMR_INTERRUPTED for a KeyboardInterrupt
 * (handed back to the host's interpreter). */
static mwmr_status failed(mwmr_slave *s, const char *op) {
    int interrupted = 0;
    char *e = mwmr_python_error(s->py, &interrupted);
    drain(s);
    if (interrupted) {
        logf_(s, MWMR_INTERRUPTED, "%s " MWMR_INTERRUPTED_TEXT ": a Ctrl-C or SIGINT reached the FMU's code); the "
                                   "instance's computation is incomplete", op);
        mwmr_python_hand_back_interrupt(s->py);
    } else {
        logf_(s, MWMR_ERROR, "%s: %s", op, e ? e : "the Python call failed");
    }
    free(e);
    return interrupted ? MWMR_INTERRUPTED : MWMR_ERROR;
}

/* Call method m with up to four arguments (NULL-terminated); the result (new reference) or NULL. */
static PyObj *call(mwmr_slave *s, int m, PyObj *a, PyObj *b, PyObj *c, PyObj *d) {
    return s->py->PyObject_CallFunctionObjArgs(s->methods[m], a, b, c, d, NULL);
}

static PyObj *vr_list(const mwmr_pyapi *py, const unsigned int vr[], size_t n) {
    PyObj *list = py->PyList_New((mwmr_ssize)n);
    for (size_t i = 0; list && i < n; i++) py->PyList_SetItem(list, (mwmr_ssize)i, py->PyLong_FromLong((long)vr[i]));
    return list;
}

static void release(mwmr_slave *s) {
    const mwmr_pyapi *py = s->py = PY;
    PyObj **objs[] = {&s->obj, &s->queue, &s->drain, &s->input_list};
    for (size_t i = 0; i < sizeof objs / sizeof objs[0]; i++) {
        if (*objs[i]) py->Py_DecRef(*objs[i]);
        *objs[i] = NULL;
    }
    for (int m = 0; m < M_N; m++) {
        if (s->methods[m]) py->Py_DecRef(s->methods[m]);
        s->methods[m] = NULL;
    }
}

static void free_strings(mwmr_slave *s) {
    for (size_t i = 0; i < s->n_strings; i++) free(s->strings[i]);
    free(s->strings);
    s->strings = NULL;
    s->n_strings = 0;
}

/* Make the Python slave (boot's load); 0, or -1 logged. GIL held. */
static int make(mwmr_slave *s, const mwmr_slave_args *a) {
    const mwmr_pyapi *py = s->py = PY;
    char why[1024];
    PyObj *globals = mwmr_python_boot(py, a->resources, MWMR_BOOT_FILE, why, sizeof why);
    if (!globals && py->PyErr_Occurred()) return failed(s, "fmi2Instantiate: the FMU's start-up code"), -1;
    if (!globals) return logf_(s, MWMR_ERROR, "fmi2Instantiate: %s.fmu: %s", a->model->model_identifier, why), -1;
    PyObj *load = py->PyDict_GetItemString(globals, "load");
    s->drain = py->PyDict_GetItemString(globals, "drain");
    if (s->drain) py->Py_IncRef(s->drain);
    PyObj *args[7] = {py->PyUnicode_DecodeFSDefault(a->resources), py->PyUnicode_FromString(a->model->package),
                      py->PyUnicode_FromString(a->model->model_identifier),
                      py->PyUnicode_FromString(a->model->requirements),
                      py->PyUnicode_FromString(a->model->pip_requirements), py->PyUnicode_FromString(a->instance_name),
                      py->PyBool_FromLong(a->visible)};
    int ok = load != NULL;
    for (int i = 0; i < 7; i++) ok = ok && args[i];
    s->obj = ok ? py->PyObject_CallFunctionObjArgs(load, args[0], args[1], args[2], args[3], args[4], args[5], args[6],
                                                   NULL)
                : NULL;
    for (int i = 0; i < 7; i++)
        if (args[i]) py->Py_DecRef(args[i]);
    py->Py_DecRef(globals);
    if (!s->obj) return failed(s, "fmi2Instantiate"), -1;
    s->queue = py->PyObject_GetAttrString(s->obj, "log_queue");
    for (int m = 0; s->queue && m < M_N; m++)
        if (!(s->methods[m] = py->PyObject_GetAttrString(s->obj, METHODS[m]))) break;
    if (!s->queue || !s->drain || !s->methods[M_N - 1]) {
        failed(s, "fmi2Instantiate: the FMU's Python slave lacks an operation of the slave interface");
        return -1;
    }
    drain(s);
    return 0;
}

static mwmr_slave *py_create(const mwmr_slave_args *a) {
    char why[4096];
    why[0] = '\0';
    const mwmr_pyapi *py = mwmr_python(a->resources, a->model, why, sizeof why);
    if (!py) {
        mwmr_slave_log(a->sink, MWMR_ERROR, NULL, why);
        return NULL;
    }
    mwmr_slave *s = calloc(1, sizeof *s);
    if (!s) return NULL;
    s->sink = a->sink;
    s->py = py;
    int g = py->PyGILState_Ensure();
    int rc = make(s, a);
    if (rc) release(s);
    py->PyGILState_Release(g);
    if (rc) {
        free(s);
        return NULL;
    }
    return s;
}

static mwmr_status py_set_values(mwmr_slave *s, mwmr_phase phase, enum mwmr_type type, const unsigned int vr[],
                                 size_t n, const void *values) {
    const mwmr_pyapi *py = s->py = PY;
    int g;
    if (!enter(s, &g, "set")) return MWMR_ERROR;
    PyObj *vals = py->PyList_New((mwmr_ssize)n);
    for (size_t k = 0; vals && k < n; k++) {
        PyObj *x = type == MWMR_REAL      ? py->PyFloat_FromDouble(((const double *)values)[k])
                   : type == MWMR_INTEGER ? py->PyLong_FromLong(((const int *)values)[k])
                   : type == MWMR_BOOLEAN ? py->PyBool_FromLong(((const int *)values)[k])
                                          : py->PyUnicode_FromString(((const char *const *)values)[k]);
        if (!x) break;
        py->PyList_SetItem(vals, (mwmr_ssize)k, x);
    }
    PyObj *vrs = vr_list(py, vr, n), *ph = py->PyLong_FromLong(phase), *ty = py->PyLong_FromLong(type);
    PyObj *r = (vals && vrs && ph && ty && !py->PyErr_Occurred()) ? call(s, M_SET, ph, ty, vrs, vals) : NULL;
    PyObj *objs[] = {vals, vrs, ph, ty, r};
    for (int i = 0; i < 5; i++)
        if (objs[i]) py->Py_DecRef(objs[i]);
    mwmr_status st = r ? MWMR_OK : failed(s, "set");
    drain(s);
    py->PyGILState_Release(g);
    return st;
}

/* One returned value into out[k]: 0, or -1 with a Python exception. */
static int put(mwmr_slave *s, enum mwmr_type type, PyObj *item, void *out, size_t k) {
    const mwmr_pyapi *py = s->py;
    if (type == MWMR_REAL) {
        double v = py->PyFloat_AsDouble(item);
        if (v == -1.0 && py->PyErr_Occurred()) return -1;
        ((double *)out)[k] = v;
    } else if (type == MWMR_INTEGER) {
        long v = py->PyLong_AsLong(item);
        if (v == -1 && py->PyErr_Occurred()) return -1;
        ((int *)out)[k] = (int)v;
    } else if (type == MWMR_BOOLEAN) {
        int v = py->PyObject_IsTrue(item);
        if (v < 0) return -1;
        ((int *)out)[k] = v ? 1 : 0;
    } else {
        PyObj *str = py->PyObject_Str(item);
        const char *text = str ? py->PyUnicode_AsUTF8AndSize(str, NULL) : NULL;
        char *copy = text ? malloc(strlen(text) + 1) : NULL;
        if (copy) strcpy(copy, text);
        if (str) py->Py_DecRef(str);
        if (!copy) return -1;
        s->strings[s->n_strings++] = copy;
        ((const char **)out)[k] = copy;
    }
    return 0;
}

/* A returned list of n values into out; 0, or -1 (logged). */
static int take_list(mwmr_slave *s, const char *op, PyObj *list, enum mwmr_type type, size_t n, void *out) {
    const mwmr_pyapi *py = s->py;
    mwmr_ssize got = py->PyList_Size(list);
    if (got != (mwmr_ssize)n) {
        py->PyErr_Clear();
        logf_(s, MWMR_ERROR, "%s: the FMU's Python slave returned %s for %zu values", op,
              got < 0 ? "no list" : "another count", n);
        return -1;
    }
    for (size_t k = 0; k < n; k++)
        if (put(s, type, py->PyList_GetItem(list, (mwmr_ssize)k), out, k)) return failed(s, op), -1;
    return 0;
}

static mwmr_status py_get_values(mwmr_slave *s, mwmr_phase phase, enum mwmr_type type, const unsigned int vr[],
                                 size_t n, void *values) {
    const mwmr_pyapi *py = s->py = PY;
    int g;
    if (!enter(s, &g, "get")) return MWMR_ERROR;
    if (type == MWMR_STRING) {
        free_strings(s);
        s->strings = calloc(n ? n : 1, sizeof *s->strings);
    }
    PyObj *vrs = vr_list(py, vr, n), *ph = py->PyLong_FromLong(phase), *ty = py->PyLong_FromLong(type);
    PyObj *r = (vrs && ph && ty && (type != MWMR_STRING || s->strings)) ? call(s, M_GET, ph, ty, vrs, NULL) : NULL;
    mwmr_status st = !r ? failed(s, "get") : take_list(s, "get", r, type, n, values) ? MWMR_ERROR : MWMR_OK;
    PyObj *objs[] = {vrs, ph, ty, r};
    for (int i = 0; i < 4; i++)
        if (objs[i]) py->Py_DecRef(objs[i]);
    drain(s);
    py->PyGILState_Release(g);
    return st;
}

/* The outputs list of initialise/step (Real outputs, then Integer outputs, in model order) into the caches. */
static mwmr_status take_outputs(mwmr_slave *s, const char *op, PyObj *r, double reals[], int integers[]) {
    const mwmr_model *m = &MWMR_MODEL;
    const mwmr_pyapi *py = s->py;
    mwmr_ssize got = py->PyList_Size(r);
    if (got != m->n_real_outputs + m->n_int_outputs) {
        py->PyErr_Clear();
        logf_(s, MWMR_ERROR, "%s: the FMU's Python slave returned no list of its %d outputs", op,
              m->n_real_outputs + m->n_int_outputs);
        return MWMR_ERROR;
    }
    for (int i = 0; i < m->n_real_outputs; i++)
        if (put(s, MWMR_REAL, py->PyList_GetItem(r, i), reals, (size_t)m->real_outputs[i])) return failed(s, op);
    for (int i = 0; i < m->n_int_outputs; i++)
        if (put(s, MWMR_INTEGER, py->PyList_GetItem(r, m->n_real_outputs + i), integers, (size_t)m->int_outputs[i]))
            return failed(s, op);
    return MWMR_OK;
}

static mwmr_status py_initialise(mwmr_slave *s, double start_time, double reals[], int integers[]) {
    const mwmr_pyapi *py = s->py = PY;
    int g;
    if (!enter(s, &g, "fmi2ExitInitializationMode")) return MWMR_ERROR;
    PyObj *t = py->PyFloat_FromDouble(start_time);
    PyObj *r = t ? call(s, M_INIT, t, NULL, NULL, NULL) : NULL;
    mwmr_status st = r ? take_outputs(s, "fmi2ExitInitializationMode", r, reals, integers)
                       : failed(s, "fmi2ExitInitializationMode");
    if (t) py->Py_DecRef(t);
    if (r) py->Py_DecRef(r);
    drain(s);
    py->PyGILState_Release(g);
    return st;
}

static mwmr_status py_step(mwmr_slave *s, double t, double h, int inputs_changed, double reals[], int integers[]) {
    const mwmr_pyapi *py = s->py = PY;
    const mwmr_model *m = &MWMR_MODEL;
    int g;
    if (!enter(s, &g, "fmi2DoStep")) return MWMR_ERROR;
    PyObj *inputs = py->None;
    if (inputs_changed && m->n_inputs) { /* a new list: the slave keeps the one it is given */
        inputs = py->PyList_New(m->n_inputs);
        for (int i = 0; inputs && i < m->n_inputs; i++)
            py->PyList_SetItem(inputs, i, py->PyFloat_FromDouble(reals[m->inputs[i]]));
    } else {
        py->Py_IncRef(inputs);
    }
    PyObj *tt = py->PyFloat_FromDouble(t), *hh = py->PyFloat_FromDouble(h);
    PyObj *r = inputs && tt && hh ? call(s, M_STEP, tt, hh, inputs, NULL) : NULL;
    mwmr_status st;
    if (!r)
        st = failed(s, "fmi2DoStep");
    else if (py->PyList_Size(r) < 0) { /* not a list: False, the step refused before anything was integrated */
        py->PyErr_Clear();
        st = MWMR_DISCARD;
    } else
        st = take_outputs(s, "fmi2DoStep", r, reals, integers);
    PyObj *objs[] = {inputs, tt, hh, r};
    for (int i = 0; i < 4; i++)
        if (objs[i]) py->Py_DecRef(objs[i]);
    drain(s);
    py->PyGILState_Release(g);
    return st;
}

static mwmr_status py_get_state(mwmr_slave *s, mwmr_phase phase, mwmr_slave_state **out) {
    const mwmr_pyapi *py = s->py = PY;
    int g;
    if (!enter(s, &g, "fmi2GetFMUstate")) return MWMR_ERROR;
    PyObj *ph = py->PyLong_FromLong(phase);
    PyObj *r = ph ? call(s, M_GET_STATE, ph, NULL, NULL, NULL) : NULL;
    if (ph) py->Py_DecRef(ph);
    mwmr_status st = r ? MWMR_OK : failed(s, "fmi2GetFMUstate");
    if (st == MWMR_OK && !(*out = new_state(s, r))) st = MWMR_ERROR;
    drain(s);
    py->PyGILState_Release(g);
    return st;
}

static mwmr_status py_set_state(mwmr_slave *s, mwmr_phase phase, const mwmr_slave_state *state) {
    const mwmr_pyapi *py = s->py = PY;
    int g;
    if (!enter(s, &g, "fmi2SetFMUstate")) return MWMR_ERROR;
    PyObj *ph = py->PyLong_FromLong(phase);
    PyObj *r = ph ? call(s, M_SET_STATE, ph, state->obj, NULL, NULL) : NULL;
    if (ph) py->Py_DecRef(ph);
    if (r) py->Py_DecRef(r);
    mwmr_status st = r ? MWMR_OK : failed(s, "fmi2SetFMUstate");
    drain(s);
    py->PyGILState_Release(g);
    return st;
}

static mwmr_status py_serialize(mwmr_slave *s, const mwmr_slave_state *state, char **bytes, size_t *n) {
    const mwmr_pyapi *py = s->py = PY;
    int g;
    if (!enter(s, &g, "fmi2SerializeFMUstate")) return MWMR_ERROR;
    PyObj *b = call(s, M_SERIALIZE, state->obj, NULL, NULL, NULL);
    char *data = NULL;
    mwmr_ssize len = 0;
    mwmr_status st = MWMR_OK;
    if (!b || py->PyBytes_AsStringAndSize(b, &data, &len) < 0)
        st = failed(s, "fmi2SerializeFMUstate");
    else if (!(*bytes = malloc((size_t)len + 1)))
        st = MWMR_ERROR;
    else {
        memcpy(*bytes, data, (size_t)len);
        *n = (size_t)len;
    }
    if (b) py->Py_DecRef(b);
    drain(s);
    py->PyGILState_Release(g);
    return st;
}

static mwmr_status py_deserialize(mwmr_slave *s, const char *bytes, size_t n, mwmr_slave_state **out) {
    const mwmr_pyapi *py = s->py = PY;
    int g;
    if (!enter(s, &g, "fmi2DeSerializeFMUstate")) return MWMR_ERROR;
    PyObj *b = py->PyBytes_FromStringAndSize(bytes, (mwmr_ssize)n);
    PyObj *r = b ? call(s, M_DESERIALIZE, b, NULL, NULL, NULL) : NULL;
    if (b) py->Py_DecRef(b);
    mwmr_status st = r ? MWMR_OK : failed(s, "fmi2DeSerializeFMUstate");
    if (st == MWMR_OK && !(*out = new_state(s, r))) st = MWMR_ERROR;
    drain(s);
    py->PyGILState_Release(g);
    return st;
}

static void py_free_state(mwmr_slave_state *state) {
    const mwmr_pyapi *py = PY;
    if (mwmr_python_alive(py)) {
        int g = py->PyGILState_Ensure();
        PyObj *r = py->PyObject_CallFunctionObjArgs(state->free_state, state->obj, NULL);
        if (r) py->Py_DecRef(r);
        else py->PyErr_Clear(); /* nothing to report to: the state is gone either way */
        py->Py_DecRef(state->obj);
        py->Py_DecRef(state->free_state);
        py->PyGILState_Release(g);
    }
    free(state);
}

static mwmr_status py_reset(mwmr_slave *s) {
    int g;
    if (!enter(s, &g, "fmi2Reset")) return MWMR_ERROR;
    PyObj *r = call(s, M_RESET, NULL, NULL, NULL, NULL);
    if (r) PY->Py_DecRef(r);
    mwmr_status st = r ? MWMR_OK : failed(s, "fmi2Reset");
    drain(s);
    PY->PyGILState_Release(g);
    return st;
}

static void py_free(mwmr_slave *s) {
    if (mwmr_python_alive(PY)) {
        int g = PY->PyGILState_Ensure();
        PyObj *r = call(s, M_FREE, NULL, NULL, NULL, NULL);
        if (r) PY->Py_DecRef(r);
        else PY->PyErr_Clear();
        release(s);
        PY->PyGILState_Release(g);
    }
    free_strings(s);
    free(s);
}

const mwmr_slave_ops MWMR_PYTHON_SLAVE = {
    "in-process Python", py_create,  py_set_values, py_get_values, py_initialise,  py_step,   py_get_state,
    py_set_state,        py_serialize, py_deserialize, py_free_state, py_reset, py_free,
};
