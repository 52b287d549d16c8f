/* mwmr-fmi native FMI layer: the FMI 2.0 co-simulation functions of every mwmr FMU, written from the FMI 2.0.4
 * standard (sections 2.1 and 4.2), driving the FMU's Python slave object (fmus.adapter.BlockSlave, a
 * pythonfmu Fmi2Slave) in the host's Python or in one this layer starts (mwmr_python.c).
 *
 * What it checks before Python sees a call, and answers with fmi2Error and a message naming the function:
 * - the component: NULL, never instantiated, or already freed (a registry of live instances);
 * - the state machine of section 4.2.4 (the table of allowed calls per state), named in the message;
 * - value references: unknown, of another type, not settable in this state (an output; a fixed parameter
 *   after initialisation; an input before initialisation mode), each named with its variable; the valid
 *   values of the call are still read or written;
 * - arguments: NULL arrays, non-finite inputs, a non-finite or non-positive step, a communication point
 *   that does not continue the last one (within MWMR_TIME_TOLERANCE of the step), unknown log categories;
 * - outputs: a non-finite output after a step or initialisation is an fmi2Error naming it;
 * - FMU states: only states made by this library are accepted; a serialized state carries a header (magic,
 *   format version, model, GUID, size) that is checked before its content is decoded;
 * - fmi2Instantiate: type, GUID, instance name, callbacks, resource location; NULL with a message otherwise.
 * A Python exception becomes fmi2Error with its message; an error of the computation (initialisation, a step,
 * a restored state) also puts the instance into the error state (4.2.4: only fmi2Get*, fmi2SetFMUstate,
 * fmi2Reset and fmi2FreeInstance then). Refused arguments and calls leave the instance as it was.
 * Log messages go to the host's logger at once and are not kept; warnings and errors always reach it (2.1.5:
 * "function logger was called"), other messages only while logging is on for their category.
 */
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "mwmr_model.h"
#include "mwmr_platform.h"
#include "mwmr_python.h"

/* A communication point continues the previous one (t_next) when |t - t_next| <= MWMR_TIME_TOLERANCE *
 * max(h, |t_next| * DBL_EPSILON): hosts accumulate time in floating point (ecos: 0.09999999999999999 after
 * ten steps of 0.01) or round it to integer nanoseconds (libcosim), both far inside a millionth of a step. */
#define MWMR_TIME_TOLERANCE 1e-6
/* Messages of one call about individual value references beyond this count are summarised. */
#define MWMR_MAX_VR_MESSAGES 8
/* Version of the serialized FMU state layout (the header below). */
#define MWMR_STATE_FORMAT 1
#define MWMR_STATE_MAGIC "MWMRFMU2"
#define MWMR_INSTANCE_MAGIC 0x4d574d52u /* "MWMR" */

typedef enum {
    S_INSTANTIATED,
    S_INIT_MODE,
    S_STEP_COMPLETE,
    S_STEP_FAILED,
    S_TERMINATED,
    S_ERROR,
    S_N_STATES
} fsm_state;

static const char *const STATE_NAMES[S_N_STATES] = {
    "instantiated", "initializationMode", "stepComplete", "stepFailed", "terminated", "error"};

/* The allowed states of each function (section 4.2.4's table; stepInProgress and stepCanceled never occur:
 * every fmi2DoStep here is synchronous), as bit masks. */
#define B(s) (1u << (s))
#define ALL_BUT_START (B(S_INSTANTIATED) | B(S_INIT_MODE) | B(S_STEP_COMPLETE) | B(S_STEP_FAILED) | B(S_TERMINATED) | B(S_ERROR))
#define GET_STATES (B(S_INIT_MODE) | B(S_STEP_COMPLETE) | B(S_STEP_FAILED) | B(S_TERMINATED) | B(S_ERROR))
#define SET_STATES (B(S_INSTANTIATED) | B(S_INIT_MODE) | B(S_STEP_COMPLETE))
#define STATUS_STATES (B(S_STEP_COMPLETE) | B(S_STEP_FAILED) | B(S_TERMINATED))

typedef struct instance instance;

/* An FMU state of this library: the Python slave's state, the layer's own fields, its serialized bytes once
 * asked for. */
typedef struct fmu_state {
    uint32_t magic;
    fsm_state state;
    int setup_done, stop_defined;
    double start_time, stop_time, t_next, last_time;
    PyObj *py; /* the slave's _get_fmu_state() */
    char *bytes;
    size_t nbytes;
    struct fmu_state *next;
} fmu_state;

struct instance {
    uint32_t magic;
    char *name;
    char *resources;
    int visible;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
    int logging_on;
    unsigned int categories_on; /* bit i: MWMR_MODEL.categories[i] enabled */
    fsm_state state;
    int setup_done, stop_defined;
    double start_time, stop_time, t_next, last_time;
    double *reals;     /* per variable index: inputs (the values set) and outputs (the values computed) */
    int *integers;     /* per variable index: Integer outputs */
    int inputs_dirty;  /* inputs set since they were last handed to Python */
    int outputs_valid; /* reals/integers hold the outputs of the last computation */
    int warned;        /* a warning was logged during the current call */
    const mwmr_pyapi *py;
    PyObj *slave, *queue;
    PyObj *set_real, *get_real, *get_integer, *do_step;
    PyObj *fmi_step; /* the slave's _fmi_step (inputs, do_step, Real outputs in one call), or NULL */
    PyObj *input_vrs, *real_output_vrs, *int_output_vrs; /* lists of value references */
    char **strings;    /* the strings of the last fmi2GetString */
    size_t n_strings;
};

/* ---- the model's derived lists ------------------------------------------------------------------------- */
static int n_inputs_, n_real_outputs_, n_int_outputs_;
static int *inputs_, *real_outputs_, *int_outputs_; /* variable indices */
static int lists_ready_ = 0;

static int build_lists(void) {
    mwmr_lock();
    if (lists_ready_) {
        mwmr_unlock();
        return 0;
    }
    const mwmr_model *m = &MWMR_MODEL;
    inputs_ = calloc((size_t)m->n_vars + 1, sizeof(int));
    real_outputs_ = calloc((size_t)m->n_vars + 1, sizeof(int));
    int_outputs_ = calloc((size_t)m->n_vars + 1, sizeof(int));
    if (!inputs_ || !real_outputs_ || !int_outputs_) {
        free(inputs_), free(real_outputs_), free(int_outputs_);
        inputs_ = real_outputs_ = int_outputs_ = NULL;
        mwmr_unlock();
        return -1;
    }
    for (int i = 0; i < m->n_vars; i++) {
        const mwmr_var *v = &m->vars[i];
        if (v->causality == MWMR_INPUT) inputs_[n_inputs_++] = i;
        if (v->causality == MWMR_OUTPUT && v->type == MWMR_REAL) real_outputs_[n_real_outputs_++] = i;
        if (v->causality == MWMR_OUTPUT && v->type == MWMR_INTEGER) int_outputs_[n_int_outputs_++] = i;
    }
    lists_ready_ = 1;
    mwmr_unlock();
    return 0;
}

/* ---- the registries of live instances and states (every pointer a host hands back is looked up) --------- */
static instance **instances_ = NULL;
static size_t n_instances_ = 0, cap_instances_ = 0;
static fmu_state *states_ = NULL;

static int register_instance(instance *c) {
    mwmr_lock();
    if (n_instances_ == cap_instances_) {
        size_t cap = cap_instances_ ? 2 * cap_instances_ : 16;
        instance **grown = realloc(instances_, cap * sizeof *grown);
        if (!grown) {
            mwmr_unlock();
            return -1;
        }
        instances_ = grown;
        cap_instances_ = cap;
    }
    instances_[n_instances_++] = c;
    mwmr_unlock();
    return 0;
}

static int unregister_instance(instance *c) {
    int found = 0;
    mwmr_lock();
    for (size_t i = 0; i < n_instances_; i++)
        if (instances_[i] == c) {
            instances_[i] = instances_[--n_instances_];
            found = 1;
            break;
        }
    if (!n_instances_) {
        free(instances_);
        instances_ = NULL;
        cap_instances_ = 0;
    }
    mwmr_unlock();
    return found;
}

static instance *lookup(fmi2Component c) {
    instance *out = NULL;
    if (!c) return NULL;
    mwmr_lock();
    for (size_t i = 0; i < n_instances_; i++)
        if (instances_[i] == (instance *)c) {
            out = instances_[i];
            break;
        }
    mwmr_unlock();
    return out;
}

static int state_known(fmu_state *s) {
    int found = 0;
    mwmr_lock();
    for (fmu_state *p = states_; p; p = p->next)
        if (p == s) {
            found = 1;
            break;
        }
    mwmr_unlock();
    return found;
}

static void state_register(fmu_state *s) {
    mwmr_lock();
    s->next = states_;
    states_ = s;
    mwmr_unlock();
}

static void state_unregister(fmu_state *s) {
    mwmr_lock();
    for (fmu_state **p = &states_; *p; p = &(*p)->next)
        if (*p == s) {
            *p = s->next;
            break;
        }
    mwmr_unlock();
}

/* ---- logging ------------------------------------------------------------------------------------------ */
static int category_index(const char *category) {
    for (int i = 0; category && i < MWMR_MODEL.n_categories; i++)
        if (strcmp(MWMR_MODEL.categories[i], category) == 0) return i;
    return -1;
}

/* One message to the host: '%' doubled, since the logger reads the message as a printf format. */
static void emit(instance *c, fmi2Status status, const char *category, const char *text) {
    if (status == fmi2Warning) c->warned = 1;
    if (status == fmi2OK) {
        int i = category_index(category);
        if (!c->logging_on || (i >= 0 && !(c->categories_on & (1u << i)))) return;
    }
    size_t n = 0;
    for (const char *p = text; *p; p++) n += (*p == '%') ? 2 : 1;
    char *escaped = malloc(n + 1);
    if (!escaped) return;
    char *q = escaped;
    for (const char *p = text; *p; p++) {
        *q++ = *p;
        if (*p == '%') *q++ = '%';
    }
    *q = '\0';
    if (c->logger)
        c->logger(c->env, c->name, status, category, escaped);
    else
        fprintf(stderr, "%s: %s\n", c->name, text);
    free(escaped);
}

static const char *status_category(fmi2Status status) {
    switch (status) {
        case fmi2Warning: return "logStatusWarning";
        case fmi2Discard: return "logStatusDiscard";
        case fmi2Error: return "logStatusError";
        case fmi2Fatal: return "logStatusFatal";
        default: return "logAll";
    }
}

static void logf_(instance *c, fmi2Status status, const char *fmt, ...) {
    char stack[1024];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(stack, sizeof stack, fmt, ap);
    va_end(ap);
    if (n < 0) return;
    if ((size_t)n < sizeof stack) {
        emit(c, status, status_category(status), stack);
        return;
    }
    char *heap = malloc((size_t)n + 1);
    if (!heap) return;
    va_start(ap, fmt);
    vsnprintf(heap, (size_t)n + 1, fmt, ap);
    va_end(ap);
    emit(c, status, status_category(status), heap);
    free(heap);
}

/* ---- Python helpers (every one with the GIL held) ------------------------------------------------------- */
static PyObj *boot_ = NULL; /* the globals of resources/mwmr_boot.py, once per process and library */

/* The pending Python exception as text ("TypeName: message"), cleared; "" if none. Caller frees. */
static char *py_error_text(const mwmr_pyapi *py) {
    if (!py->PyErr_Occurred()) return NULL;
    PyObj *type = NULL, *value = NULL, *tb = NULL;
    py->PyErr_Fetch(&type, &value, &tb);
    py->PyErr_NormalizeException(&type, &value, &tb);
    const char *tname = "Exception", *msg = "";
    PyObj *name = type ? py->PyObject_GetAttrString(type, "__name__") : NULL;
    PyObj *str = value ? py->PyObject_Str(value) : NULL;
    if (name) tname = py->PyUnicode_AsUTF8AndSize(name, NULL);
    if (str) msg = py->PyUnicode_AsUTF8AndSize(str, NULL);
    if (!tname) tname = "Exception";
    if (!msg) msg = "";
    py->PyErr_Clear();
    size_t n = strlen(tname) + strlen(msg) + 3;
    char *out = malloc(n);
    if (out) snprintf(out, n, "%s: %s", tname, msg);
    if (name) py->Py_DecRef(name);
    if (str) py->Py_DecRef(str);
    if (type) py->Py_DecRef(type);
    if (value) py->Py_DecRef(value);
    if (tb) py->Py_DecRef(tb);
    return out;
}

/* Forward the slave's queued log messages (pythonfmu's Fmi2Slave.log appends to log_queue) and empty it. */
static void drain(instance *c) {
    const mwmr_pyapi *py = c->py;
    if (!c->queue) return;
    mwmr_ssize n = py->PyList_Size(c->queue);
    if (n <= 0) {
        if (n < 0) py->PyErr_Clear();
        return;
    }
    PyObj *fn = py->PyDict_GetItemString(boot_, "drain");
    PyObj *msgs = fn ? py->PyObject_CallFunctionObjArgs(fn, c->queue, NULL) : NULL;
    if (!msgs) {
        char *e = py_error_text(py);
        emit(c, fmi2Error, "logStatusError", e ? e : "the FMU's log messages could not be read");
        free(e);
        return;
    }
    mwmr_ssize k = py->PyList_Size(msgs);
    for (mwmr_ssize i = 0; i < k; i++) {
        PyObj *m = py->PyList_GetItem(msgs, i);
        long status = py->PyLong_AsLong(py->PyTuple_GetItem(m, 0));
        const char *cat = py->PyUnicode_AsUTF8AndSize(py->PyTuple_GetItem(m, 1), NULL);
        const char *text = py->PyUnicode_AsUTF8AndSize(py->PyTuple_GetItem(m, 2), NULL);
        if (status < fmi2OK || status > fmi2Fatal) status = fmi2Error;
        if (text) emit(c, (fmi2Status)status, cat ? cat : status_category((fmi2Status)status), text);
    }
    py->PyErr_Clear();
    py->Py_DecRef(msgs);
}

/* The Python exception of a failed call, logged as an error naming the function. */
static fmi2Status py_failed(instance *c, const char *fn) {
    char *e = py_error_text(c->py);
    drain(c);
    logf_(c, fmi2Error, "%s: %s", fn, e ? e : "the Python call failed");
    free(e);
    return fmi2Error;
}

static PyObj *vr_list(const mwmr_pyapi *py, const fmi2ValueReference *vr, size_t n) {
    PyObj *list = py->PyList_New((mwmr_ssize)n);
    for (size_t i = 0; list && i < n; i++) py->PyList_SetItem(list, (mwmr_ssize)i, py->PyLong_FromLong((long)vr[i]));
    return list;
}

static PyObj *index_vr_list(const mwmr_pyapi *py, const int *idx, int n) {
    PyObj *list = py->PyList_New(n);
    for (int i = 0; list && i < n; i++)
        py->PyList_SetItem(list, i, py->PyLong_FromLong((long)MWMR_MODEL.vars[idx[i]].vr));
    return list;
}

/* A method of the slave, called with args (NULL-terminated); new reference or NULL with an exception. */
static PyObj *call_method(instance *c, const char *method, PyObj *a, PyObj *b, PyObj *d) {
    const mwmr_pyapi *py = c->py;
    PyObj *fn = py->PyObject_GetAttrString(c->slave, method);
    if (!fn) return NULL;
    PyObj *r = py->PyObject_CallFunctionObjArgs(fn, a, b, d, NULL);
    py->Py_DecRef(fn);
    return r;
}

/* The inputs as a new Python list of floats, in value-reference order (NULL with an exception). */
static PyObj *input_list(instance *c) {
    const mwmr_pyapi *py = c->py;
    PyObj *values = py->PyList_New(n_inputs_);
    for (int i = 0; values && i < n_inputs_; i++)
        py->PyList_SetItem(values, i, py->PyFloat_FromDouble(c->reals[inputs_[i]]));
    return values;
}

/* Hand the inputs set since the last hand-over to the slave (set_real with every input). */
static int push_inputs(instance *c) {
    const mwmr_pyapi *py = c->py;
    if (!c->inputs_dirty || !n_inputs_) return 0;
    PyObj *values = input_list(c);
    PyObj *r = values ? py->PyObject_CallFunctionObjArgs(c->set_real, c->input_vrs, values, NULL) : NULL;
    if (values) py->Py_DecRef(values);
    if (!r) return -1;
    py->Py_DecRef(r);
    c->inputs_dirty = 0;
    return 0;
}

/* Read a list of numbers returned by Python into dst (doubles, or ints when ints != NULL). */
static int read_numbers(instance *c, PyObj *list, const int *idx, int n, double *reals, int *ints) {
    const mwmr_pyapi *py = c->py;
    mwmr_ssize got = py->PyList_Size(list);
    if (got != n) {
        py->PyErr_Clear();
        return -1;
    }
    for (int i = 0; i < n; i++) {
        PyObj *item = py->PyList_GetItem(list, i);
        if (ints) {
            long v = py->PyLong_AsLong(item);
            if (v == -1 && py->PyErr_Occurred()) return -1;
            ints[idx ? idx[i] : i] = (int)v;
        } else {
            double v = py->PyFloat_AsDouble(item);
            if (v == -1.0 && py->PyErr_Occurred()) return -1;
            reals[idx ? idx[i] : i] = v;
        }
    }
    return 0;
}

/* fmi2Error naming the first Real output in the cache that is not finite (the values stay, for diagnostics). */
static fmi2Status check_outputs(instance *c, const char *fn) {
    for (int i = 0; i < n_real_outputs_; i++) {
        double v = c->reals[real_outputs_[i]];
        if (!isfinite(v)) {
            const mwmr_var *var = &MWMR_MODEL.vars[real_outputs_[i]];
            logf_(c, fmi2Error, "%s: output %s (value reference %u) is %g: the computation left the range of "
                                "finite numbers (inputs or parameters out of their physical range?)",
                  fn, var->name, var->vr, v);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

/* Take the output list ``r`` (a new reference, released here) that the slave's ``source`` returned into the Real
 * (``integer`` 0) or Integer caches. */
static fmi2Status take_outputs(instance *c, const char *fn, const char *source, PyObj *r, int integer) {
    const mwmr_pyapi *py = c->py;
    if (!r) return py_failed(c, fn);
    int n = integer ? n_int_outputs_ : n_real_outputs_;
    int bad = integer ? read_numbers(c, r, int_outputs_, n, NULL, c->integers)
                      : read_numbers(c, r, real_outputs_, n, c->reals, NULL);
    py->Py_DecRef(r);
    if (!bad) return fmi2OK;
    if (py->PyErr_Occurred()) return py_failed(c, fn);
    logf_(c, fmi2Error, "%s: the FMU's %s returned no list of %d outputs", fn, source, n);
    return fmi2Error;
}

static fmi2Status fetch_int_outputs(instance *c, const char *fn) {
    if (!n_int_outputs_) return fmi2OK;
    return take_outputs(c, fn, "get_integer",
                        c->py->PyObject_CallFunctionObjArgs(c->get_integer, c->int_output_vrs, NULL), 1);
}

/* Fetch every output from the slave into the caches and check that each Real one is finite. */
static fmi2Status fetch_outputs(instance *c, const char *fn) {
    fmi2Status s = fmi2OK;
    if (n_real_outputs_)
        s = take_outputs(c, fn, "get_real", c->py->PyObject_CallFunctionObjArgs(c->get_real, c->real_output_vrs, NULL),
                         0);
    if (s == fmi2OK) s = fetch_int_outputs(c, fn);
    if (s != fmi2OK) return s;
    c->outputs_valid = 1;
    return check_outputs(c, fn);
}

/* ---- entering a call --------------------------------------------------------------------------------- */
#define ENTER(fn, allowed)                                                                                  \
    instance *c = lookup(comp);                                                                             \
    if (!c) return unknown_component(comp, fn);                                                             \
    c->warned = 0;                                                                                          \
    if (!((allowed) & B(c->state))) return wrong_state(c, fn);

static fmi2Status unknown_component(fmi2Component comp, const char *fn) {
    fprintf(stderr, "%s FMU: %s refused: %s\n", MWMR_MODEL.model_identifier, fn,
            comp ? "the component is not a live instance of this FMU (never instantiated, or already freed)"
                 : "the component is NULL");
    return fmi2Error;
}

static fmi2Status wrong_state(instance *c, const char *fn) {
    logf_(c, fmi2Error, "%s is not allowed in state %s (FMI 2.0.4, section 4.2.4)", fn, STATE_NAMES[c->state]);
    return fmi2Error;
}

/* Take the GIL of a live interpreter; 0 if the interpreter is gone (the host's Python finalised at exit). */
static int gil(instance *c, int *g, const char *fn) {
    if (!mwmr_python_alive(c->py)) {
        logf_(c, fmi2Fatal, "%s: the Python interpreter of this process has been finalised", fn);
        return 0;
    }
    *g = c->py->PyGILState_Ensure();
    return 1;
}

static fmi2Status done(instance *c, fmi2Status s) {
    return (s == fmi2OK && c->warned) ? fmi2Warning : s;
}

/* ---- fmi2 common functions ------------------------------------------------------------------------------ */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t n, const fmi2String cats[]) {
    ENTER("fmi2SetDebugLogging", ALL_BUT_START);
    if (n && !cats) {
        logf_(c, fmi2Error, "fmi2SetDebugLogging: %zu categories but no array", n);
        return fmi2Error;
    }
    unsigned int mask = 0;
    for (size_t i = 0; i < n; i++) {
        int k = category_index(cats[i]);
        if (k < 0) {
            logf_(c, fmi2Error, "fmi2SetDebugLogging: unknown log category %s%s%s", cats[i] ? "'" : "",
                  cats[i] ? cats[i] : "NULL", cats[i] ? "'" : "");
            return fmi2Error;
        }
        mask |= 1u << k;
    }
    if (!n) mask = ~0u;
    if (loggingOn) {
        c->logging_on = 1;
        c->categories_on = n ? (c->categories_on | mask) : ~0u;
    } else {
        c->categories_on = n ? (c->categories_on & ~mask) : 0u;
        c->logging_on = c->categories_on != 0;
    }
    return fmi2OK;
}

/* The resources folder from the resource URI (file:///p, file:/p, file://localhost/p; %XX decoded), or NULL. */
static char *resources_from_uri(const char *uri) {
    const char *p;
    if (!uri) return NULL;
    if (strncmp(uri, "file://localhost/", 17) == 0)
        p = uri + 16;
    else if (strncmp(uri, "file:///", 8) == 0)
        p = uri + 7;
    else if (strncmp(uri, "file:/", 6) == 0 && uri[6] != '/')
        p = uri + 5;
    else
        return NULL;
    size_t n = strlen(p);
    char *out = malloc(n + 1), *q = out;
    if (!out) return NULL;
    for (size_t i = 0; i < n; i++) {
        if (p[i] == '%' && i + 2 < n + 0 + 1 && p[i + 1] && p[i + 2]) {
            char hex[3] = {p[i + 1], p[i + 2], 0};
            char *end;
            long v = strtol(hex, &end, 16);
            if (*end || v <= 0) {
                free(out);
                return NULL;
            }
            *q++ = (char)v;
            i += 2;
        } else {
            *q++ = p[i];
        }
    }
    *q = '\0';
    while (q > out + 1 && q[-1] == '/') *--q = '\0';
    return out;
}

/* The resources folder beside this binary (binaries/<platform>/X.so -> resources), or NULL. */
static char *resources_from_self(void) {
    char path[4096];
    if (mwmr_self_path(path, sizeof path)) return NULL;
    for (int up = 0; up < 2; up++) {
        char *slash = strrchr(path, MWMR_PATH_SEP);
        if (!slash) return NULL;
        *slash = '\0';
    }
    char *slash = strrchr(path, MWMR_PATH_SEP);
    if (!slash) return NULL;
    size_t n = (size_t)(slash - path) + strlen("/resources") + 1;
    char *out = malloc(n);
    if (out) snprintf(out, n, "%.*s%cresources", (int)(slash - path), path, MWMR_PATH_SEP);
    return out;
}

static void free_python(instance *c) {
    const mwmr_pyapi *py = c->py;
    PyObj **objs[] = {&c->slave, &c->queue, &c->set_real, &c->get_real, &c->get_integer, &c->do_step, &c->fmi_step,
                      &c->input_vrs, &c->real_output_vrs, &c->int_output_vrs};
    for (size_t i = 0; i < sizeof objs / sizeof objs[0]; i++) {
        if (*objs[i] && py) py->Py_DecRef(*objs[i]);
        *objs[i] = NULL;
    }
}

static void free_strings(instance *c) {
    for (size_t i = 0; i < c->n_strings; i++) free(c->strings[i]);
    free(c->strings);
    c->strings = NULL;
    c->n_strings = 0;
}

/* Load the boot module (once) and make the slave; 0 on success, else logged. GIL held. */
static int make_slave(instance *c, const char *fn) {
    const mwmr_pyapi *py = c->py;
    if (!boot_) {
        char path[4096];
        snprintf(path, sizeof path, "%s%cmwmr_boot.py", c->resources, MWMR_PATH_SEP);
        char *text = mwmr_read_file(path, NULL);
        if (!text) {
            logf_(c, fmi2Error, "%s: %s cannot be read (is the resource location right?)", fn, path);
            return -1;
        }
        PyObj *builtins = py->PyImport_ImportModule("builtins");
        PyObj *exec = builtins ? py->PyObject_GetAttrString(builtins, "exec") : NULL;
        PyObj *globals = py->PyDict_New();
        PyObj *src = py->PyUnicode_FromString(text);
        PyObj *r = (exec && globals && src) ? py->PyObject_CallFunctionObjArgs(exec, src, globals, NULL) : NULL;
        free(text);
        if (src) py->Py_DecRef(src);
        if (exec) py->Py_DecRef(exec);
        if (builtins) py->Py_DecRef(builtins);
        if (!r) {
            if (globals) py->Py_DecRef(globals);
            py_failed(c, fn);
            return -1;
        }
        py->Py_DecRef(r);
        if (boot_) /* another thread made it while this one ran the text (Python may switch threads there) */
            py->Py_DecRef(globals);
        else
            boot_ = globals;
    }
    PyObj *load = py->PyDict_GetItemString(boot_, "load");
    PyObj *a[6];
    a[0] = py->PyUnicode_FromString(c->resources);
    a[1] = py->PyUnicode_FromString(MWMR_MODEL.package);
    a[2] = py->PyUnicode_FromString(MWMR_MODEL.model_identifier);
    a[3] = py->PyUnicode_FromString(MWMR_MODEL.requirements);
    a[4] = py->PyUnicode_FromString(c->name);
    a[5] = py->PyBool_FromLong(c->visible);
    PyObj *slave = load ? py->PyObject_CallFunctionObjArgs(load, a[0], a[1], a[2], a[3], a[4], a[5], NULL) : NULL;
    for (int i = 0; i < 6; i++)
        if (a[i]) py->Py_DecRef(a[i]);
    if (!slave) {
        py_failed(c, fn);
        return -1;
    }
    c->slave = slave;
    c->queue = py->PyObject_GetAttrString(slave, "log_queue");
    c->set_real = py->PyObject_GetAttrString(slave, "set_real");
    c->get_real = py->PyObject_GetAttrString(slave, "get_real");
    c->get_integer = py->PyObject_GetAttrString(slave, "get_integer");
    c->do_step = py->PyObject_GetAttrString(slave, "do_step");
    c->fmi_step = py->PyObject_GetAttrString(slave, "_fmi_step"); /* optional: the three calls in one */
    if (!c->fmi_step) py->PyErr_Clear();
    c->input_vrs = index_vr_list(py, inputs_, n_inputs_);
    c->real_output_vrs = index_vr_list(py, real_outputs_, n_real_outputs_);
    c->int_output_vrs = index_vr_list(py, int_outputs_, n_int_outputs_);
    if (!c->queue || !c->set_real || !c->get_real || !c->get_integer || !c->do_step || !c->input_vrs ||
        !c->real_output_vrs || !c->int_output_vrs) {
        py_failed(c, fn);
        free_python(c);
        return -1;
    }
    drain(c);
    return 0;
}

/* The caches and the layer's fields as after fmi2Instantiate. */
static void reset_fields(instance *c) {
    const mwmr_model *m = &MWMR_MODEL;
    for (int i = 0; i < m->n_vars; i++) {
        c->reals[i] = m->vars[i].start_real;
        c->integers[i] = m->vars[i].start_integer;
    }
    c->state = S_INSTANTIATED;
    c->setup_done = c->stop_defined = 0;
    c->start_time = c->stop_time = c->t_next = c->last_time = 0.0;
    c->inputs_dirty = 1;
    c->outputs_valid = 0;
}

static void free_instance_memory(instance *c) {
    free_strings(c);
    free(c->reals);
    free(c->integers);
    free(c->resources);
    free(c->name);
    c->magic = 0;
    free(c);
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String location,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible, fmi2Boolean loggingOn) {
    const mwmr_model *m = &MWMR_MODEL;
    instance probe;
    memset(&probe, 0, sizeof probe);
    probe.name = (char *)(name && *name ? name : m->model_identifier);
    probe.logger = functions ? functions->logger : NULL;
    probe.env = functions ? functions->componentEnvironment : NULL;
    const char *why = NULL;
    char whybuf[512];
    if (!name || !*name)
        why = "the instance name is NULL or empty";
    else if (type != fmi2CoSimulation) {
        snprintf(whybuf, sizeof whybuf, "fmuType %d is not fmi2CoSimulation (%d): this FMU implements co-simulation "
                                        "only", (int)type, (int)fmi2CoSimulation);
        why = whybuf;
    } else if (!guid || strcmp(guid, m->guid) != 0) {
        snprintf(whybuf, sizeof whybuf, "GUID %s does not match the FMU's %s (modelDescription.xml of another build?)",
                 guid ? guid : "NULL", m->guid);
        why = whybuf;
    } else if (!functions || !functions->logger)
        why = "the callback functions or their logger are NULL";
    if (why) {
        logf_(&probe, fmi2Error, "fmi2Instantiate: %s", why);
        return NULL;
    }
    instance *c = build_lists() ? NULL : calloc(1, sizeof *c);
    if (!c) {
        logf_(&probe, fmi2Error, "fmi2Instantiate: out of memory");
        return NULL;
    }
    c->magic = MWMR_INSTANCE_MAGIC;
    c->name = malloc(strlen(name) + 1);
    c->reals = calloc((size_t)m->n_vars + 1, sizeof(double));
    c->integers = calloc((size_t)m->n_vars + 1, sizeof(int));
    c->logger = functions->logger;
    c->env = functions->componentEnvironment;
    c->logging_on = loggingOn ? 1 : 0;
    c->categories_on = loggingOn ? ~0u : 0u;
    c->visible = visible ? 1 : 0;
    if (!c->name || !c->reals || !c->integers) {
        free_instance_memory(c);
        return NULL;
    }
    strcpy(c->name, name);
    c->resources = resources_from_uri(location);
    if (!c->resources) {
        c->resources = resources_from_self();
        if (!c->resources) {
            logf_(c, fmi2Error, "fmi2Instantiate: the resource location %s is no file URI and the FMU's own folder "
                                "cannot be found", location ? location : "NULL");
            free_instance_memory(c);
            return NULL;
        }
        logf_(c, fmi2Warning, "fmi2Instantiate: the resource location %s is no file URI; using %s",
              location ? location : "NULL", c->resources);
    }
    char pywhy[2048];
    pywhy[0] = '\0';
    c->py = mwmr_python(c->resources, pywhy, sizeof pywhy);
    if (!c->py) {
        logf_(c, fmi2Error, "fmi2Instantiate: no Python for the FMU's code: %s", pywhy);
        free_instance_memory(c);
        return NULL;
    }
    int g = c->py->PyGILState_Ensure();
    int rc = make_slave(c, "fmi2Instantiate");
    c->py->PyGILState_Release(g);
    if (rc) {
        free_instance_memory(c);
        return NULL;
    }
    reset_fields(c);
    if (register_instance(c)) {
        g = c->py->PyGILState_Ensure();
        free_python(c);
        c->py->PyGILState_Release(g);
        free_instance_memory(c);
        return NULL;
    }
    return c;
}

void fmi2FreeInstance(fmi2Component comp) {
    instance *c = lookup(comp);
    if (!c) {
        unknown_component(comp, "fmi2FreeInstance");
        return;
    }
    unregister_instance(c);
    if (mwmr_python_alive(c->py)) {
        int g = c->py->PyGILState_Ensure();
        free_python(c);
        c->py->PyGILState_Release(g);
    }
    free_instance_memory(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean tolDefined, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDefined, fmi2Real stop) {
    ENTER("fmi2SetupExperiment", B(S_INSTANTIATED));
    if (!isfinite(start) || (stopDefined && (!isfinite(stop) || stop < start)) || (tolDefined && !(tol > 0))) {
        logf_(c, fmi2Error, "fmi2SetupExperiment: startTime %g, stopTime %g (defined: %d), tolerance %g (defined: %d):"
                            " the start time must be finite, a defined stop time finite and not before it, a defined "
                            "tolerance positive", start, stop, (int)stopDefined, tol, (int)tolDefined);
        return fmi2Error;
    }
    int g;
    if (!gil(c, &g, "fmi2SetupExperiment")) return fmi2Fatal;
    PyObj *a = c->py->PyFloat_FromDouble(start);
    PyObj *b = stopDefined ? c->py->PyFloat_FromDouble(stop) : (c->py->Py_IncRef(c->py->None), c->py->None);
    PyObj *d = tolDefined ? c->py->PyFloat_FromDouble(tol) : (c->py->Py_IncRef(c->py->None), c->py->None);
    PyObj *r = call_method(c, "setup_experiment", a, b, d);
    c->py->Py_DecRef(a);
    c->py->Py_DecRef(b);
    c->py->Py_DecRef(d);
    fmi2Status s = fmi2OK;
    if (!r)
        s = py_failed(c, "fmi2SetupExperiment");
    else {
        c->py->Py_DecRef(r);
        drain(c);
        c->setup_done = 1;
        c->start_time = start;
        c->stop_defined = stopDefined ? 1 : 0;
        c->stop_time = stop;
    }
    c->py->PyGILState_Release(g);
    return done(c, s);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    ENTER("fmi2EnterInitializationMode", B(S_INSTANTIATED));
    if (!c->setup_done) {
        logf_(c, fmi2Error, "fmi2EnterInitializationMode: call fmi2SetupExperiment first (FMI 2.0.4, 2.1.6: it "
                            "defines the start time)");
        return fmi2Error;
    }
    int g;
    if (!gil(c, &g, "fmi2EnterInitializationMode")) return fmi2Fatal;
    PyObj *r = call_method(c, "enter_initialization_mode", NULL, NULL, NULL);
    fmi2Status s = fmi2OK;
    if (!r)
        s = py_failed(c, "fmi2EnterInitializationMode");
    else {
        c->py->Py_DecRef(r);
        drain(c);
        c->state = S_INIT_MODE;
    }
    c->py->PyGILState_Release(g);
    return done(c, s);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    ENTER("fmi2ExitInitializationMode", B(S_INIT_MODE));
    int g;
    if (!gil(c, &g, "fmi2ExitInitializationMode")) return fmi2Fatal;
    fmi2Status s = fmi2OK;
    PyObj *r = NULL;
    if (push_inputs(c) || !(r = call_method(c, "exit_initialization_mode", NULL, NULL, NULL)))
        s = py_failed(c, "fmi2ExitInitializationMode");
    else {
        c->py->Py_DecRef(r);
        drain(c);
        s = fetch_outputs(c, "fmi2ExitInitializationMode");
    }
    drain(c);
    c->py->PyGILState_Release(g);
    if (s == fmi2OK) {
        c->state = S_STEP_COMPLETE;
        c->t_next = c->last_time = c->start_time;
    } else {
        c->state = S_ERROR;
    }
    return done(c, s);
}

fmi2Status fmi2Terminate(fmi2Component comp) {
    ENTER("fmi2Terminate", B(S_STEP_COMPLETE) | B(S_STEP_FAILED));
    int g;
    if (!gil(c, &g, "fmi2Terminate")) return fmi2Fatal;
    PyObj *r = call_method(c, "terminate", NULL, NULL, NULL);
    fmi2Status s = fmi2OK;
    if (!r) {
        s = py_failed(c, "fmi2Terminate");
        c->state = S_ERROR;
    } else {
        c->py->Py_DecRef(r);
        drain(c);
        c->state = S_TERMINATED;
    }
    c->py->PyGILState_Release(g);
    return done(c, s);
}

fmi2Status fmi2Reset(fmi2Component comp) {
    ENTER("fmi2Reset", ALL_BUT_START);
    int g;
    if (!gil(c, &g, "fmi2Reset")) return fmi2Fatal;
    free_python(c);
    int rc = make_slave(c, "fmi2Reset");
    c->py->PyGILState_Release(g);
    reset_fields(c);
    if (rc) {
        c->state = S_ERROR;
        return fmi2Error;
    }
    return done(c, fmi2OK);
}

/* ---- value references ------------------------------------------------------------------------------------ */
static const char *TYPE_NAMES[] = {"Real", "Integer", "Boolean", "String"};
static const char *CAUSALITY_NAMES[] = {"parameter", "calculatedParameter", "input", "output", "local",
                                        "independent"};

/* The variable of vr if it has type t, else NULL with a message (counted in *nbad). */
static const mwmr_var *var_of(instance *c, const char *fn, fmi2ValueReference vr, enum mwmr_type t, int *nbad) {
    const mwmr_model *m = &MWMR_MODEL;
    const mwmr_var *v = (vr < m->n_vr_index && m->vr_index[vr] >= 0) ? &m->vars[m->vr_index[vr]] : NULL;
    if (v && v->type == t) return v;
    if ((*nbad)++ < MWMR_MAX_VR_MESSAGES) {
        if (!v)
            logf_(c, fmi2Error, "%s: unknown value reference %u (this FMU has %d variables)", fn, vr, m->n_vars);
        else
            logf_(c, fmi2Error, "%s: value reference %u is %s, a %s, not a %s", fn, vr, v->name, TYPE_NAMES[v->type],
                  TYPE_NAMES[t]);
    }
    return NULL;
}

/* Whether v may be read in the current state. 4.2.4's condition 2 allows only outputs (and initial unknowns) in
 * initialisation mode; this layer also answers for inputs and parameters there, whose values are known (the
 * values set, or the start values): OSP libcosim reads every variable in initialisation mode and stops on a
 * refusal. Deliberately lenient, and the only such deviation. */
static int gettable(instance *c, const mwmr_var *v) {
    return c->state != S_INIT_MODE || v->causality == MWMR_OUTPUT || v->causality == MWMR_INPUT ||
           v->causality == MWMR_PARAMETER;
}

/* Whether v may be set in the current state (4.2.4, conditions 1, 3 and 6). */
static int settable(instance *c, const mwmr_var *v, const char **why) {
    if (v->variability == MWMR_CONSTANT || v->causality == MWMR_OUTPUT || v->causality == MWMR_CALCULATED_PARAMETER ||
        v->causality == MWMR_INDEPENDENT) {
        *why = "it is never settable";
        return 0;
    }
    switch (c->state) {
        case S_INSTANTIATED:
            *why = "only variables with initial = exact or approx are settable before initialisation mode";
            return v->initial == MWMR_EXACT || v->initial == MWMR_APPROX;
        case S_INIT_MODE:
            *why = "only inputs and variables with initial = exact are settable in initialisation mode";
            return v->initial == MWMR_EXACT || v->causality == MWMR_INPUT;
        default:
            *why = "after initialisation only inputs and tunable parameters are settable";
            return v->causality == MWMR_INPUT || (v->causality == MWMR_PARAMETER && v->variability == MWMR_TUNABLE);
    }
}

static void summarise(instance *c, const char *fn, int nbad) {
    if (nbad > MWMR_MAX_VR_MESSAGES)
        logf_(c, fmi2Error, "%s: %d more refused value references", fn, nbad - MWMR_MAX_VR_MESSAGES);
}

#define CHECK_ARRAYS(fn, vr, nvr, value)                                                                  \
    if (nvr && (!(vr) || !(value))) {                                                                     \
        logf_(c, fmi2Error, "%s: %zu value references but a NULL array of %s", fn, nvr,                    \
              !(vr) ? "value references" : "values");                                                     \
        return fmi2Error;                                                                                 \
    }

/* Ask the slave's getter `method` for the given variable indices; hands each value to put(i, item). */
typedef int (*put_fn)(instance *c, size_t pos, PyObj *item, void *out);

static fmi2Status py_get(instance *c, const char *fn, const char *method, const fmi2ValueReference *vr,
                         const size_t *pos, size_t n, put_fn put, void *out) {
    const mwmr_pyapi *py = c->py;
    if (!n) return fmi2OK;
    int g;
    if (!gil(c, &g, fn)) return fmi2Fatal;
    fmi2Status s = fmi2OK;
    fmi2ValueReference *sub = malloc(n * sizeof *sub);
    for (size_t i = 0; sub && i < n; i++) sub[i] = vr[pos[i]];
    PyObj *list = sub ? vr_list(py, sub, n) : NULL;
    free(sub);
    PyObj *r = list ? call_method(c, method, list, NULL, NULL) : NULL;
    if (list) py->Py_DecRef(list);
    if (!r)
        s = py_failed(c, fn);
    else {
        mwmr_ssize k = py->PyList_Size(r);
        if (k != (mwmr_ssize)n) {
            py->PyErr_Clear();
            logf_(c, fmi2Error, "%s: the FMU's %s returned %ld values for %zu value references", fn, method, (long)k, n);
            s = fmi2Error;
        }
        for (size_t i = 0; s == fmi2OK && i < n; i++)
            if (put(c, pos[i], py->PyList_GetItem(r, (mwmr_ssize)i), out)) s = py_failed(c, fn);
        py->Py_DecRef(r);
        drain(c);
    }
    py->PyGILState_Release(g);
    return s;
}

static int put_real(instance *c, size_t pos, PyObj *item, void *out) {
    double v = c->py->PyFloat_AsDouble(item);
    if (v == -1.0 && c->py->PyErr_Occurred()) return -1;
    ((fmi2Real *)out)[pos] = v;
    return 0;
}

static int put_integer(instance *c, size_t pos, PyObj *item, void *out) {
    long v = c->py->PyLong_AsLong(item);
    if (v == -1 && c->py->PyErr_Occurred()) return -1;
    ((fmi2Integer *)out)[pos] = (fmi2Integer)v;
    return 0;
}

static int put_boolean(instance *c, size_t pos, PyObj *item, void *out) {
    int v = c->py->PyObject_IsTrue(item);
    if (v < 0) return -1;
    ((fmi2Boolean *)out)[pos] = v ? fmi2True : fmi2False;
    return 0;
}

static int put_string(instance *c, size_t pos, PyObj *item, void *out) {
    PyObj *str = c->py->PyObject_Str(item);
    const char *text = str ? c->py->PyUnicode_AsUTF8AndSize(str, NULL) : NULL;
    if (!text) {
        if (str) c->py->Py_DecRef(str);
        return -1;
    }
    char *copy = malloc(strlen(text) + 1);
    if (copy) strcpy(copy, text);
    c->py->Py_DecRef(str);
    if (!copy) return -1;
    c->strings[c->n_strings++] = copy;
    ((fmi2String *)out)[pos] = copy;
    return 0;
}

/* The common part of the four getters: check every reference (invalid ones are named and their values set to
 * a neutral value), serve inputs and computed outputs from the caches, the rest from the slave. */
static fmi2Status get_values(instance *c, const char *fn, enum mwmr_type t, const fmi2ValueReference vr[], size_t nvr,
                             void *value) {
    int nbad = 0;
    size_t npy = 0;
    size_t *pos = nvr ? malloc(nvr * sizeof *pos) : NULL;
    if (nvr && !pos) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) {
        const mwmr_var *v = var_of(c, fn, vr[i], t, &nbad);
        if (v && !gettable(c, v)) {
            if (nbad++ < MWMR_MAX_VR_MESSAGES)
                logf_(c, fmi2Error, "%s: %s (value reference %u, a %s) cannot be read in state %s (4.2.4: only outputs"
                                    " and initial unknowns)", fn, v->name, vr[i], CAUSALITY_NAMES[v->causality],
                      STATE_NAMES[c->state]);
            v = NULL;
        }
        int idx = v ? MWMR_MODEL.vr_index[vr[i]] : -1;
        int cached = v && (v->causality == MWMR_INPUT || (v->causality == MWMR_OUTPUT && c->outputs_valid &&
                                                           c->state != S_INIT_MODE));
        if (t == MWMR_REAL) {
            if (!v) ((fmi2Real *)value)[i] = NAN;
            else if (cached) ((fmi2Real *)value)[i] = c->reals[idx];
        } else if (t == MWMR_INTEGER) {
            if (!v) ((fmi2Integer *)value)[i] = 0;
            else if (cached && v->causality == MWMR_OUTPUT) ((fmi2Integer *)value)[i] = c->integers[idx];
            else if (cached) cached = 0;
        } else if (t == MWMR_BOOLEAN) {
            if (!v) ((fmi2Boolean *)value)[i] = fmi2False;
            cached = 0;
        } else {
            if (!v) ((fmi2String *)value)[i] = "";
            cached = 0;
        }
        if (v && !cached) pos[npy++] = i;
    }
    summarise(c, fn, nbad);
    fmi2Status s = fmi2OK;
    if (npy) {
        static const char *const GETTERS[] = {"get_real", "get_integer", "get_boolean", "get_string"};
        static const put_fn PUTS[] = {put_real, put_integer, put_boolean, put_string};
        int g;
        if (t == MWMR_STRING) {
            free_strings(c);
            c->strings = calloc(npy, sizeof *c->strings);
            if (!c->strings) {
                free(pos);
                return fmi2Error;
            }
        }
        if (c->state == S_INIT_MODE && c->inputs_dirty) {
            if (!gil(c, &g, fn)) {
                free(pos);
                return fmi2Fatal;
            }
            if (push_inputs(c)) s = py_failed(c, fn);
            c->py->PyGILState_Release(g);
        }
        if (s == fmi2OK) s = py_get(c, fn, GETTERS[t], vr, pos, npy, PUTS[t], value);
        if (s == fmi2OK && t == MWMR_REAL)
            for (size_t k = 0; k < npy; k++) {
                const mwmr_var *v = &MWMR_MODEL.vars[MWMR_MODEL.vr_index[vr[pos[k]]]];
                double x = ((fmi2Real *)value)[pos[k]];
                if (v->causality == MWMR_OUTPUT && !isfinite(x)) {
                    logf_(c, fmi2Error, "%s: output %s (value reference %u) is %g", fn, v->name, v->vr, x);
                    s = fmi2Error;
                }
            }
    }
    free(pos);
    if (s == fmi2OK && nbad) s = fmi2Error;
    return done(c, s);
}

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    ENTER("fmi2GetReal", GET_STATES);
    CHECK_ARRAYS("fmi2GetReal", vr, nvr, value);
    /* the hot path: every value cached, each reference valid */
    if (c->outputs_valid && c->state != S_INIT_MODE) {
        const mwmr_model *m = &MWMR_MODEL;
        size_t i = 0;
        for (; i < nvr; i++) {
            int idx = vr[i] < m->n_vr_index ? m->vr_index[vr[i]] : -1;
            if (idx < 0 || m->vars[idx].type != MWMR_REAL ||
                (m->vars[idx].causality != MWMR_OUTPUT && m->vars[idx].causality != MWMR_INPUT))
                break;
            value[i] = c->reals[idx];
        }
        if (i == nvr) return fmi2OK;
    }
    return get_values(c, "fmi2GetReal", MWMR_REAL, vr, nvr, value);
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    ENTER("fmi2GetInteger", GET_STATES);
    CHECK_ARRAYS("fmi2GetInteger", vr, nvr, value);
    return get_values(c, "fmi2GetInteger", MWMR_INTEGER, vr, nvr, value);
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    ENTER("fmi2GetBoolean", GET_STATES);
    CHECK_ARRAYS("fmi2GetBoolean", vr, nvr, value);
    return get_values(c, "fmi2GetBoolean", MWMR_BOOLEAN, vr, nvr, value);
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    ENTER("fmi2GetString", GET_STATES);
    CHECK_ARRAYS("fmi2GetString", vr, nvr, value);
    return get_values(c, "fmi2GetString", MWMR_STRING, vr, nvr, (void *)value);
}

/* The common part of the four setters: check every reference and value; inputs go to the cache (handed to the
 * slave before it next computes), parameters to the slave's setter at once. Valid values are set even when
 * others of the call are refused. */
static fmi2Status set_values(instance *c, const char *fn, enum mwmr_type t, const fmi2ValueReference vr[], size_t nvr,
                             const void *value) {
    int nbad = 0;
    size_t npy = 0;
    size_t *pos = nvr ? malloc(nvr * sizeof *pos) : NULL;
    if (nvr && !pos) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) {
        const mwmr_var *v = var_of(c, fn, vr[i], t, &nbad);
        const char *why = "";
        if (!v) continue;
        if (!settable(c, v, &why)) {
            if (nbad++ < MWMR_MAX_VR_MESSAGES)
                logf_(c, fmi2Error, "%s: %s (value reference %u, %s, variability %s) cannot be set in state %s: %s", fn,
                      v->name, vr[i], CAUSALITY_NAMES[v->causality],
                      v->variability == MWMR_FIXED ? "fixed" : v->variability == MWMR_TUNABLE ? "tunable" : "other",
                      STATE_NAMES[c->state], why);
            continue;
        }
        if (t == MWMR_STRING && !((const fmi2String *)value)[i]) {
            if (nbad++ < MWMR_MAX_VR_MESSAGES) logf_(c, fmi2Error, "%s: the value of %s is NULL", fn, v->name);
            continue;
        }
        if (t == MWMR_REAL && v->causality == MWMR_INPUT) {
            double x = ((const fmi2Real *)value)[i];
            if (!isfinite(x)) {
                if (nbad++ < MWMR_MAX_VR_MESSAGES)
                    logf_(c, fmi2Error, "%s: input %s (value reference %u) refused: %g is not a finite number", fn,
                          v->name, vr[i], x);
                continue;
            }
            c->reals[MWMR_MODEL.vr_index[vr[i]]] = x;
            c->inputs_dirty = 1;
            continue;
        }
        pos[npy++] = i;
    }
    summarise(c, fn, nbad);
    fmi2Status s = fmi2OK;
    if (npy) {
        static const char *const SETTERS[] = {"set_real", "set_integer", "set_boolean", "set_string"};
        const mwmr_pyapi *py = c->py;
        int g;
        if (!gil(c, &g, fn)) {
            free(pos);
            return fmi2Fatal;
        }
        fmi2ValueReference *sub = malloc(npy * sizeof *sub);
        PyObj *vals = py->PyList_New((mwmr_ssize)npy);
        for (size_t k = 0; sub && vals && k < npy; k++) {
            size_t i = pos[k];
            sub[k] = vr[i];
            PyObj *x = t == MWMR_REAL      ? py->PyFloat_FromDouble(((const fmi2Real *)value)[i])
                       : t == MWMR_INTEGER ? py->PyLong_FromLong(((const fmi2Integer *)value)[i])
                       : t == MWMR_BOOLEAN ? py->PyBool_FromLong(((const fmi2Boolean *)value)[i])
                                           : py->PyUnicode_FromString(((const fmi2String *)value)[i]);
            py->PyList_SetItem(vals, (mwmr_ssize)k, x);
        }
        PyObj *list = sub && vals ? vr_list(py, sub, npy) : NULL;
        free(sub);
        PyObj *r = list ? call_method(c, SETTERS[t], list, vals, NULL) : NULL;
        if (list) py->Py_DecRef(list);
        if (vals) py->Py_DecRef(vals);
        if (!r)
            s = py_failed(c, fn);
        else {
            py->Py_DecRef(r);
            drain(c);
        }
        py->PyGILState_Release(g);
    }
    free(pos);
    if (s == fmi2OK && nbad) s = fmi2Error;
    return done(c, s);
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    ENTER("fmi2SetReal", SET_STATES);
    CHECK_ARRAYS("fmi2SetReal", vr, nvr, value);
    /* the hot path: inputs only, each finite */
    if (c->state == S_STEP_COMPLETE) {
        const mwmr_model *m = &MWMR_MODEL;
        size_t i = 0;
        for (; i < nvr; i++) {
            int idx = vr[i] < m->n_vr_index ? m->vr_index[vr[i]] : -1;
            if (idx < 0 || m->vars[idx].causality != MWMR_INPUT || m->vars[idx].type != MWMR_REAL ||
                !isfinite(value[i]))
                break;
        }
        if (i == nvr) {
            for (i = 0; i < nvr; i++) c->reals[m->vr_index[vr[i]]] = value[i];
            c->inputs_dirty = c->inputs_dirty || nvr > 0;
            return fmi2OK;
        }
    }
    return set_values(c, "fmi2SetReal", MWMR_REAL, vr, nvr, value);
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    ENTER("fmi2SetInteger", SET_STATES);
    CHECK_ARRAYS("fmi2SetInteger", vr, nvr, value);
    return set_values(c, "fmi2SetInteger", MWMR_INTEGER, vr, nvr, value);
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    ENTER("fmi2SetBoolean", SET_STATES);
    CHECK_ARRAYS("fmi2SetBoolean", vr, nvr, value);
    return set_values(c, "fmi2SetBoolean", MWMR_BOOLEAN, vr, nvr, value);
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    ENTER("fmi2SetString", SET_STATES);
    CHECK_ARRAYS("fmi2SetString", vr, nvr, value);
    return set_values(c, "fmi2SetString", MWMR_STRING, vr, nvr, (const void *)value);
}

/* ---- FMU states ------------------------------------------------------------------------------------------ */
#define STATES_ALLOWED ALL_BUT_START

static void state_free(instance *c, fmu_state *s) {
    if (s->py && mwmr_python_alive(c->py)) {
        int g = c->py->PyGILState_Ensure();
        c->py->Py_DecRef(s->py);
        c->py->PyGILState_Release(g);
    }
    free(s->bytes);
    s->magic = 0;
    free(s);
}

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *out) {
    ENTER("fmi2GetFMUstate", STATES_ALLOWED);
    if (!out) {
        logf_(c, fmi2Error, "fmi2GetFMUstate: the FMUstate pointer is NULL");
        return fmi2Error;
    }
    fmu_state *old = *out;
    if (old && !state_known(old)) {
        logf_(c, fmi2Error, "fmi2GetFMUstate: *FMUstate is neither NULL nor a state of this FMU");
        return fmi2Error;
    }
    int g;
    if (!gil(c, &g, "fmi2GetFMUstate")) return fmi2Fatal;
    fmi2Status s = fmi2OK;
    PyObj *py = NULL;
    if (push_inputs(c) || !(py = call_method(c, "_get_fmu_state", NULL, NULL, NULL))) s = py_failed(c, "fmi2GetFMUstate");
    drain(c);
    c->py->PyGILState_Release(g);
    if (s != fmi2OK) return s;
    fmu_state *st = old ? old : calloc(1, sizeof *st);
    if (!st) {
        g = c->py->PyGILState_Ensure();
        c->py->Py_DecRef(py);
        c->py->PyGILState_Release(g);
        return fmi2Error;
    }
    if (old) {
        g = c->py->PyGILState_Ensure();
        if (old->py) c->py->Py_DecRef(old->py);
        c->py->PyGILState_Release(g);
        free(old->bytes);
        old->bytes = NULL;
        old->nbytes = 0;
    }
    st->magic = MWMR_INSTANCE_MAGIC;
    st->state = c->state;
    st->setup_done = c->setup_done;
    st->stop_defined = c->stop_defined;
    st->start_time = c->start_time;
    st->stop_time = c->stop_time;
    st->t_next = c->t_next;
    st->last_time = c->last_time;
    st->py = py;
    if (!old) state_register(st);
    *out = st;
    return done(c, fmi2OK);
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state) {
    ENTER("fmi2SetFMUstate", STATES_ALLOWED);
    fmu_state *st = state;
    if (!st || !state_known(st)) {
        logf_(c, fmi2Error, "fmi2SetFMUstate: %s", st ? "not a state of this FMU (another FMU's, freed, or never made)"
                                                      : "the state is NULL");
        return fmi2Error;
    }
    int g;
    if (!gil(c, &g, "fmi2SetFMUstate")) return fmi2Fatal;
    fmi2Status s = fmi2OK;
    PyObj *r = call_method(c, "_set_fmu_state", st->py, NULL, NULL);
    if (!r)
        s = py_failed(c, "fmi2SetFMUstate");
    else {
        c->py->Py_DecRef(r);
        drain(c);
        /* the inputs of the state, then its outputs (when it was past initialisation) */
        PyObj *in = n_inputs_ ? c->py->PyObject_CallFunctionObjArgs(c->get_real, c->input_vrs, NULL) : NULL;
        if (n_inputs_ && (!in || read_numbers(c, in, inputs_, n_inputs_, c->reals, NULL)))
            s = py_failed(c, "fmi2SetFMUstate");
        if (in) c->py->Py_DecRef(in);
        c->inputs_dirty = 0;
        c->outputs_valid = 0;
        if (s == fmi2OK && st->state != S_INSTANTIATED && st->state != S_INIT_MODE && st->state != S_ERROR)
            s = fetch_outputs(c, "fmi2SetFMUstate");
    }
    c->py->PyGILState_Release(g);
    if (s != fmi2OK) {
        c->state = S_ERROR;
        return s;
    }
    c->state = st->state;
    c->setup_done = st->setup_done;
    c->stop_defined = st->stop_defined;
    c->start_time = st->start_time;
    c->stop_time = st->stop_time;
    c->t_next = st->t_next;
    c->last_time = st->last_time;
    return done(c, fmi2OK);
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    ENTER("fmi2FreeFMUstate", STATES_ALLOWED);
    if (!state || !*state) return fmi2OK;
    fmu_state *st = *state;
    if (!state_known(st)) {
        logf_(c, fmi2Error, "fmi2FreeFMUstate: not a state of this FMU (another FMU's, freed, or never made)");
        return fmi2Error;
    }
    state_unregister(st);
    state_free(c, st);
    *state = NULL;
    return fmi2OK;
}

/* The serialized form: a header of fixed size, then the slave's own bytes (_fmu_state_to_bytes). */
typedef struct {
    char magic[8];
    uint32_t format, header_size;
    uint64_t total_size;
    char model[64];
    char guid[64];
    int32_t state, setup_done, stop_defined, reserved;
    double start_time, stop_time, t_next, last_time;
} state_header;

static fmi2Status serialize(instance *c, fmu_state *st, const char *fn) {
    if (st->bytes) return fmi2OK;
    int g;
    if (!gil(c, &g, fn)) return fmi2Fatal;
    const mwmr_pyapi *py = c->py;
    fmi2Status s = fmi2OK;
    PyObj *b = call_method(c, "_fmu_state_to_bytes", st->py, NULL, NULL);
    char *data = NULL;
    mwmr_ssize n = 0;
    if (!b || py->PyBytes_AsStringAndSize(b, &data, &n) < 0)
        s = py_failed(c, fn);
    else {
        state_header h;
        memset(&h, 0, sizeof h);
        memcpy(h.magic, MWMR_STATE_MAGIC, 8);
        h.format = MWMR_STATE_FORMAT;
        h.header_size = (uint32_t)sizeof h;
        h.total_size = (uint64_t)(sizeof h + (size_t)n);
        snprintf(h.model, sizeof h.model, "%s", MWMR_MODEL.model_identifier);
        snprintf(h.guid, sizeof h.guid, "%s", MWMR_MODEL.guid);
        h.state = (int32_t)st->state;
        h.setup_done = st->setup_done;
        h.stop_defined = st->stop_defined;
        h.start_time = st->start_time;
        h.stop_time = st->stop_time;
        h.t_next = st->t_next;
        h.last_time = st->last_time;
        st->bytes = malloc(sizeof h + (size_t)n);
        if (!st->bytes)
            s = fmi2Error;
        else {
            memcpy(st->bytes, &h, sizeof h);
            memcpy(st->bytes + sizeof h, data, (size_t)n);
            st->nbytes = sizeof h + (size_t)n;
        }
    }
    if (b) py->Py_DecRef(b);
    drain(c);
    py->PyGILState_Release(g);
    return s;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t *size) {
    ENTER("fmi2SerializedFMUstateSize", STATES_ALLOWED);
    fmu_state *st = state;
    if (!st || !state_known(st) || !size) {
        logf_(c, fmi2Error, "fmi2SerializedFMUstateSize: %s", !size ? "size is NULL" : "not a state of this FMU");
        return fmi2Error;
    }
    fmi2Status s = serialize(c, st, "fmi2SerializedFMUstateSize");
    if (s == fmi2OK) *size = st->nbytes;
    return s;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte out[], size_t size) {
    ENTER("fmi2SerializeFMUstate", STATES_ALLOWED);
    fmu_state *st = state;
    if (!st || !state_known(st) || !out) {
        logf_(c, fmi2Error, "fmi2SerializeFMUstate: %s", !out ? "the buffer is NULL" : "not a state of this FMU");
        return fmi2Error;
    }
    fmi2Status s = serialize(c, st, "fmi2SerializeFMUstate");
    if (s != fmi2OK) return s;
    if (size < st->nbytes) {
        logf_(c, fmi2Error, "fmi2SerializeFMUstate: the buffer has %zu bytes, the state needs %zu "
                            "(fmi2SerializedFMUstateSize)", size, st->nbytes);
        return fmi2Error;
    }
    memcpy(out, st->bytes, st->nbytes);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte in[], size_t size, fmi2FMUstate *out) {
    ENTER("fmi2DeSerializeFMUstate", STATES_ALLOWED);
    state_header h;
    const char *why = NULL;
    if (!in || !out)
        why = "the buffer or the FMUstate pointer is NULL";
    else if (size < sizeof h)
        why = "it is shorter than the header of a serialized state of this FMU";
    else {
        memcpy(&h, in, sizeof h);
        h.model[sizeof h.model - 1] = h.guid[sizeof h.guid - 1] = '\0';
        if (memcmp(h.magic, MWMR_STATE_MAGIC, 8) != 0)
            why = "it is not a serialized state of an mwmr FMU (no header)";
        else if (h.format != MWMR_STATE_FORMAT || h.header_size != sizeof h)
            why = "it has another format version";
        else if (h.total_size != size)
            why = "its size differs from the size its header records";
        else if (strcmp(h.model, MWMR_MODEL.model_identifier) != 0)
            why = "it is a state of another model";
        else if (strcmp(h.guid, MWMR_MODEL.guid) != 0)
            why = "it is a state of another build of this model (GUID)";
        else if (h.state < 0 || h.state >= S_N_STATES)
            why = "its state machine state is invalid";
    }
    if (why) {
        logf_(c, fmi2Error, "fmi2DeSerializeFMUstate: refused: %s", why);
        return fmi2Error;
    }
    fmu_state *old = *out;
    if (old && !state_known(old)) {
        logf_(c, fmi2Error, "fmi2DeSerializeFMUstate: *FMUstate is neither NULL nor a state of this FMU");
        return fmi2Error;
    }
    int g;
    if (!gil(c, &g, "fmi2DeSerializeFMUstate")) return fmi2Fatal;
    const mwmr_pyapi *py = c->py;
    PyObj *b = py->PyBytes_FromStringAndSize((const char *)in + sizeof h, (mwmr_ssize)(size - sizeof h));
    PyObj *decoded = b ? call_method(c, "_fmu_state_from_bytes", b, NULL, NULL) : NULL;
    if (b) py->Py_DecRef(b);
    fmi2Status s = decoded ? fmi2OK : py_failed(c, "fmi2DeSerializeFMUstate");
    drain(c);
    py->PyGILState_Release(g);
    if (s != fmi2OK) return s;
    fmu_state *st = old ? old : calloc(1, sizeof *st);
    if (!st) return fmi2Error;
    if (old) {
        g = py->PyGILState_Ensure();
        if (old->py) py->Py_DecRef(old->py);
        py->PyGILState_Release(g);
        free(old->bytes);
    }
    st->magic = MWMR_INSTANCE_MAGIC;
    st->state = (fsm_state)h.state;
    st->setup_done = h.setup_done;
    st->stop_defined = h.stop_defined;
    st->start_time = h.start_time;
    st->stop_time = h.stop_time;
    st->t_next = h.t_next;
    st->last_time = h.last_time;
    st->py = decoded;
    st->bytes = malloc(size);
    st->nbytes = st->bytes ? size : 0;
    if (st->bytes) memcpy(st->bytes, in, size);
    if (!old) state_register(st);
    *out = st;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real du[], fmi2Real dz[]) {
    ENTER("fmi2GetDirectionalDerivative", GET_STATES);
    (void)u, (void)nu, (void)z, (void)nz, (void)du, (void)dz;
    logf_(c, fmi2Error, "fmi2GetDirectionalDerivative: not provided (providesDirectionalDerivative is false)");
    return fmi2Error;
}

/* ---- co-simulation --------------------------------------------------------------------------------------- */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    ENTER("fmi2SetRealInputDerivatives", SET_STATES);
    (void)vr, (void)nvr, (void)order, (void)value;
    logf_(c, fmi2Error, "fmi2SetRealInputDerivatives: not provided (canInterpolateInputs is false)");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    ENTER("fmi2GetRealOutputDerivatives", B(S_STEP_COMPLETE) | B(S_STEP_FAILED) | B(S_TERMINATED) | B(S_ERROR));
    (void)vr, (void)nvr, (void)order, (void)value;
    logf_(c, fmi2Error, "fmi2GetRealOutputDerivatives: not provided (maxOutputDerivativeOrder is 0)");
    return fmi2Error;
}

/* fmi2DoStep through the slave's _fmi_step: the inputs (if set since), the step and the Real outputs in one Python
 * call; the Integer outputs after it. The states and checks are those of the general path below. GIL held. */
static fmi2Status fast_step(instance *c, double t, double h, PyObj *tt, PyObj *hh) {
    const mwmr_pyapi *py = c->py;
    PyObj *values = py->None;
    if (c->inputs_dirty && n_inputs_) {
        values = input_list(c);
        if (!values) {
            c->state = S_ERROR;
            return py_failed(c, "fmi2DoStep");
        }
    } else {
        py->Py_IncRef(values);
    }
    PyObj *r = py->PyObject_CallFunctionObjArgs(c->fmi_step, tt, hh, values, NULL);
    py->Py_DecRef(values);
    c->inputs_dirty = 0;
    if (!r) {
        c->state = S_ERROR;
        return py_failed(c, "fmi2DoStep");
    }
    drain(c);
    mwmr_ssize n = py->PyList_Size(r);
    if (n < 0) { /* not a list: False, the step refused (logged) */
        py->PyErr_Clear();
        int ok = py->PyObject_IsTrue(r);
        py->Py_DecRef(r);
        if (ok < 0) {
            c->state = S_ERROR;
            return py_failed(c, "fmi2DoStep");
        }
        c->state = S_STEP_FAILED;
        c->last_time = t;
        return fmi2Discard;
    }
    fmi2Status s = take_outputs(c, "fmi2DoStep", "_fmi_step", r, 0);
    if (s == fmi2OK) s = fetch_int_outputs(c, "fmi2DoStep");
    if (s == fmi2OK) {
        c->outputs_valid = 1;
        s = check_outputs(c, "fmi2DoStep");
    }
    if (s == fmi2OK)
        c->t_next = c->last_time = t + h;
    else
        c->state = S_ERROR;
    return s;
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    ENTER("fmi2DoStep", B(S_STEP_COMPLETE));
    (void)noSetPrior;
    if (!isfinite(t) || !isfinite(h) || !(h > 0)) {
        logf_(c, fmi2Error, "fmi2DoStep: currentCommunicationPoint %g, communicationStepSize %g: both must be finite "
                            "and the step positive", t, h);
        return fmi2Error;
    }
    double tol = MWMR_TIME_TOLERANCE * fmax(h, fabs(c->t_next) * DBL_EPSILON);
    if (fabs(t - c->t_next) > tol) {
        logf_(c, fmi2Error, "fmi2DoStep: currentCommunicationPoint %.17g does not continue the last communication "
                            "point %.17g (a step from the start time, the end of the previous step, or the time of "
                            "a state set with fmi2SetFMUstate)", t, c->t_next);
        return fmi2Error;
    }
    int g;
    if (!gil(c, &g, "fmi2DoStep")) return fmi2Fatal;
    const mwmr_pyapi *py = c->py;
    fmi2Status s;
    PyObj *tt = py->PyFloat_FromDouble(t), *hh = py->PyFloat_FromDouble(h), *r = NULL;
    if (c->fmi_step) {
        s = fast_step(c, t, h, tt, hh);
        py->Py_DecRef(tt);
        py->Py_DecRef(hh);
        py->PyGILState_Release(g);
        return done(c, s);
    }
    if (push_inputs(c) || !(r = py->PyObject_CallFunctionObjArgs(c->do_step, tt, hh, NULL))) {
        s = py_failed(c, "fmi2DoStep");
        c->state = S_ERROR;
    } else {
        int ok = py->PyObject_IsTrue(r);
        py->Py_DecRef(r);
        drain(c);
        if (ok < 0) {
            s = py_failed(c, "fmi2DoStep");
            c->state = S_ERROR;
        } else if (!ok) {
            s = fmi2Discard; /* the slave refused the step and logged why; nothing was integrated */
            c->state = S_STEP_FAILED;
            c->last_time = t;
        } else {
            s = fetch_outputs(c, "fmi2DoStep");
            if (s == fmi2OK) {
                c->t_next = c->last_time = t + h;
            } else {
                c->state = S_ERROR;
            }
        }
    }
    py->Py_DecRef(tt);
    py->Py_DecRef(hh);
    py->PyGILState_Release(g);
    return done(c, s);
}

fmi2Status fmi2CancelStep(fmi2Component comp) {
    ENTER("fmi2CancelStep", 0u); /* stepInProgress never occurs: every step is synchronous */
    return fmi2Error;
}

static fmi2Status status_kind(instance *c, const char *fn, fmi2StatusKind s, fmi2StatusKind expected, void *value) {
    if (!value) {
        logf_(c, fmi2Error, "%s: the value pointer is NULL", fn);
        return fmi2Error;
    }
    if ((int)s < (int)fmi2DoStepStatus || (int)s > (int)fmi2Terminated) {
        logf_(c, fmi2Error, "%s: unknown status kind %d", fn, (int)s);
        return fmi2Error;
    }
    if (s != expected) {
        logf_(c, fmi2Discard, "%s: status kind %d is not available (every step is synchronous)", fn, (int)s);
        return fmi2Discard;
    }
    return fmi2OK;
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value) {
    ENTER("fmi2GetStatus", STATUS_STATES);
    return status_kind(c, "fmi2GetStatus", s, (fmi2StatusKind)-1, value);
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value) {
    ENTER("fmi2GetRealStatus", STATUS_STATES);
    fmi2Status r = status_kind(c, "fmi2GetRealStatus", s, fmi2LastSuccessfulTime, value);
    if (r == fmi2OK) *value = c->last_time;
    return r;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *value) {
    ENTER("fmi2GetIntegerStatus", STATUS_STATES);
    return status_kind(c, "fmi2GetIntegerStatus", s, (fmi2StatusKind)-1, value);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *value) {
    ENTER("fmi2GetBooleanStatus", STATUS_STATES);
    fmi2Status r = status_kind(c, "fmi2GetBooleanStatus", s, fmi2Terminated, value);
    if (r == fmi2OK) *value = fmi2False; /* the slave never asks to end the simulation */
    return r;
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *value) {
    ENTER("fmi2GetStringStatus", STATUS_STATES);
    return status_kind(c, "fmi2GetStringStatus", s, (fmi2StatusKind)-1, value);
}
