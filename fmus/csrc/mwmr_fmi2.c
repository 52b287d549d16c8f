/* mwmr-fmi native FMI layer: the FMI 2.0 co-simulation glue, written from the FMI 2.0.4 standard (sections 2.1
 * and 4.2) over the slave interface of mwmr_slave.h.  It knows nothing of Python: the slave is whatever binding
 * mwmr_fmi2_binding() chooses.
 *
 * What it checks before the slave sees a call, and answers with fmi2Error and a message naming the function:
 * - the component: NULL, never instantiated, or already freed (a registry of live instances);
 * - the state machine of section 4.2.4 (the table of allowed calls per state), named in the message;
 * - value references (mwmr_fmi2_values.c): unknown, of another type, not settable in this state, each named with
 *   its variable; the valid values of the call are still read or written (two leniencies, each commented there:
 *   inputs and parameters readable in initialisation mode, inputs settable in the instantiated state);
 * - arguments: NULL arrays, non-finite inputs, strings that are not UTF-8, a non-finite or non-positive step, a
 *   communication point that does not continue the last one (MWMR_TIME_TOLERANCE), unknown log categories;
 * - outputs: a non-finite output after a step or initialisation is an fmi2Error naming it;
 * - FMU states: only states made by this library are accepted; a serialized state carries a header (magic,
 *   format version, model, GUID, size) that is checked before its content is decoded;
 * - fmi2Instantiate: type, GUID, instance name (UTF-8), callbacks, resource URI (a file URI of an existing
 *   folder, no query or fragment); NULL with a message otherwise.
 * The glue owns the lifecycle: the slave is told the phase of every call and keeps no state machine of its own.
 * An error of the computation (initialisation, a step) puts the instance into the error state (4.2.4: only
 * fmi2Get*, fmi2SetFMUstate, fmi2Reset and fmi2FreeInstance then); refused arguments and calls, and a refused
 * FMU state, leave the instance as it was.  Log messages go to the host's logger at once and are not kept;
 * warnings and errors always reach it (2.1.5), other messages only while logging is on for their category.
 */
#include "mwmr_fmi2.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mwmr_platform.h"

const char *const MWMR_FMI2_STATE_NAMES[S_N_STATES] = {
    "instantiated", "initializationMode", "stepComplete", "stepFailed", "terminated", "error"};

/* The allowed states of each function (section 4.2.4's table; stepInProgress and stepCanceled never occur:
 * every fmi2DoStep here is synchronous), as bit masks. */
#define ALL_BUT_START (B(S_INSTANTIATED) | B(S_INIT_MODE) | B(S_STEP_COMPLETE) | B(S_STEP_FAILED) | B(S_TERMINATED) | B(S_ERROR))
#define STATUS_STATES (B(S_STEP_COMPLETE) | B(S_STEP_FAILED) | B(S_TERMINATED))

/* An FMU state of this library: the glue's fields and caches, the slave's state, its serialized bytes once
 * asked for. */
typedef struct {
    mwmr_glue_fields f;
    int outputs_valid;
    double *reals;
    int *integers;
    mwmr_slave_state *slave;
    char *bytes;
    size_t nbytes;
} fmu_state;

/* The pointers handed to hosts live in the process's registries (mwmr_process.h), keyed by this model: they survive
 * a host that unloads this binary while its instances live and loads it again.  Nothing an instance or a state
 * holds points into this binary (the binding is this copy's, at every call: OPS). */
#define OPS (&MWMR_PYTHON_SLAVE)

static uint64_t key(void) {
    static uint64_t key_ = 0;
    if (!key_) key_ = mwmr_model_key(&MWMR_MODEL);
    return key_;
}

enum { REG_HAS, REG_ADD, REG_REMOVE };

/* One operation on the instance (which 0) or state (1) registry, under the process's lock. */
static int registry(int which, int op, void *p) {
    mwmr_process_state *proc = mwmr_process();
    mwmr_registry *r = which ? &proc->states : &proc->instances;
    pthread_mutex_lock(&proc->lock);
    int rc = op == REG_HAS ? mwmr_registry_has(r, p, key()) : op == REG_ADD ? mwmr_registry_add(r, p, key())
                                                                           : mwmr_registry_remove(r, p, key());
    pthread_mutex_unlock(&proc->lock);
    return rc;
}

static instance *lookup(fmi2Component c) { return c && registry(0, REG_HAS, c) ? (instance *)c : NULL; }

static int state_known(void *s) { return s && registry(1, REG_HAS, s); }

/* ---- logging ------------------------------------------------------------------------------------------ */
static int category_index(const char *category) {
    for (int i = 0; category && i < MWMR_MODEL.n_categories; i++)
        if (strcmp(MWMR_MODEL.categories[i], category) == 0) return i;
    return -1;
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

/* One message to the host ('%' doubled: the logger reads it as a printf format). */
static void emit(instance *c, fmi2Status status, const char *category, const char *text) {
    if (status == fmi2Warning) c->warned = 1;
    if (status == fmi2OK) {
        int i = category_index(category);
        if (!c->logging_on || (i >= 0 && !(c->categories_on & (1u << i)))) return;
    }
    char *escaped = mwmr_escape_percent(text);
    if (!escaped) return;
    if (c->logger)
        c->logger(c->env, c->name, status, category ? category : status_category(status), escaped);
    else
        fprintf(stderr, "%s: %s\n", c->name, text);
    free(escaped);
}

void mwmr_fmi2_log(instance *c, fmi2Status status, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    char *text = mwmr_vformat(fmt, ap);
    va_end(ap);
    if (text) emit(c, status, status_category(status), text);
    free(text);
}

/* The slave's messages (mwmr_slave.h): its statuses are fmi2's numbers; MWMR_INTERRUPTED is logged as an error. */
void mwmr_slave_log(void *sink, mwmr_status status, const char *category, const char *message) {
    fmi2Status s = status == MWMR_INTERRUPTED ? fmi2Error : (fmi2Status)status;
    emit((instance *)sink, s, category && *category ? category : status_category(s), message);
}

/* ---- entering a call --------------------------------------------------------------------------------- */
static fmi2Status unknown_component(fmi2Component comp, const char *fn) {
    fprintf(stderr, "%s FMU: %s refused: %s\n", MWMR_MODEL.model_identifier, fn,
            comp ? "the component is not a live instance of this FMU (never instantiated, or already freed)"
                 : "the component is NULL");
    return fmi2Error;
}

static fmi2Status wrong_state(instance *c, const char *fn) {
    mwmr_fmi2_log(c, fmi2Error, "%s is not allowed in state %s (FMI 2.0.4, section 4.2.4)", fn,
                  MWMR_FMI2_STATE_NAMES[c->state]);
    return fmi2Error;
}

#define ENTER(fn, allowed)                                      \
    instance *c = lookup(comp);                                 \
    if (!c) return unknown_component(comp, fn);                 \
    c->warned = 0;                                              \
    if (!((allowed) & B(c->state))) return wrong_state(c, fn);

fmi2Status mwmr_fmi2_done(instance *c, fmi2Status s) { return (s == fmi2OK && c->warned) ? fmi2Warning : s; }

/* The status of a slave operation as the FMI call's. */
fmi2Status mwmr_fmi2_status(mwmr_status s) {
    switch (s) {
        case MWMR_OK: return fmi2OK;
        case MWMR_WARNING: return fmi2Warning;
        case MWMR_DISCARD: return fmi2Discard;
        default: return fmi2Error;
    }
}

mwmr_phase mwmr_fmi2_phase(fsm_state s, int outputs_valid) {
    switch (s) {
        case S_INSTANTIATED: return MWMR_PHASE_INSTANTIATED;
        case S_INIT_MODE: return MWMR_PHASE_INIT;
        case S_TERMINATED: return MWMR_PHASE_TERMINATED;
        case S_ERROR: return outputs_valid ? MWMR_PHASE_STEPPING : MWMR_PHASE_INIT;
        default: return MWMR_PHASE_STEPPING;
    }
}

/* ---- fmi2 common functions ------------------------------------------------------------------------------ */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t n, const fmi2String cats[]) {
    ENTER("fmi2SetDebugLogging", ALL_BUT_START);
    if (n && !cats) {
        mwmr_fmi2_log(c, fmi2Error, "fmi2SetDebugLogging: %zu categories but no array", n);
        return fmi2Error;
    }
    unsigned int mask = 0;
    for (size_t i = 0; i < n; i++) {
        int k = category_index(cats[i]);
        if (k < 0) {
            int printable = cats[i] && mwmr_is_utf8(cats[i]);
            mwmr_fmi2_log(c, fmi2Error, "fmi2SetDebugLogging: unknown log category %s%s%s", printable ? "'" : "",
                          printable ? cats[i] : cats[i] ? "(not UTF-8)" : "NULL", printable ? "'" : "");
            return fmi2Error;
        }
        mask |= 1u << k;
    }
    if (loggingOn) {
        c->logging_on = 1;
        c->categories_on = n ? (c->categories_on | mask) : ~0u;
    } else {
        c->categories_on = n ? (c->categories_on & ~mask) : 0u;
        c->logging_on = c->categories_on != 0;
    }
    return fmi2OK;
}

/* The caches and the glue's fields as after fmi2Instantiate. */
static void reset_fields(instance *c) {
    const mwmr_model *m = &MWMR_MODEL;
    for (int i = 0; i < m->n_vars; i++) {
        c->reals[i] = m->vars[i].start_real;
        c->integers[i] = m->vars[i].start_integer;
    }
    c->state = S_INSTANTIATED;
    memset(&c->f, 0, sizeof c->f);
    c->inputs_dirty = 1;
    c->outputs_valid = 0;
}

static void free_instance_memory(instance *c) {
    free(c->reals);
    free(c->integers);
    free(c->resources);
    free(c->name);
    free(c);
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String location,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible, fmi2Boolean loggingOn) {
    const mwmr_model *m = &MWMR_MODEL;
    instance probe;
    memset(&probe, 0, sizeof probe);
    int name_ok = name && *name && mwmr_is_utf8(name);
    probe.name = (char *)(name_ok ? name : m->model_identifier);
    probe.logger = functions ? functions->logger : NULL;
    probe.env = functions ? functions->componentEnvironment : NULL;
    char why[2048];
    why[0] = '\0';
    if (!name || !*name)
        snprintf(why, sizeof why, "the instance name is NULL or empty");
    else if (!name_ok)
        snprintf(why, sizeof why, "the instance name is not UTF-8 text (FMI 2.0.4, 2.2.3: fmi2String is UTF-8)");
    else if (type != fmi2CoSimulation)
        snprintf(why, sizeof why, "fmuType %d is not fmi2CoSimulation (%d): this FMU implements co-simulation only",
                 (int)type, (int)fmi2CoSimulation);
    else if (!guid || strcmp(guid, m->guid) != 0)
        snprintf(why, sizeof why, "GUID %s does not match the FMU's %s (modelDescription.xml of another build?)",
                 guid && mwmr_is_utf8(guid) ? guid : guid ? "(not UTF-8)" : "NULL", m->guid);
    else if (!functions || !functions->logger)
        snprintf(why, sizeof why, "the callback functions or their logger are NULL");
    if (*why) {
        mwmr_fmi2_log(&probe, fmi2Error, "fmi2Instantiate: %s", why);
        return NULL;
    }
    char *resources = mwmr_resources_from_uri(location, why, sizeof why);
    if (!resources) {
        char *own = mwmr_resources_from_self();
        if (!own || location) { /* a URI given but unusable is refused; none at all: the FMU's own folder */
            mwmr_fmi2_log(&probe, fmi2Error, "fmi2Instantiate: %s", why);
            free(own);
            return NULL;
        }
        mwmr_fmi2_log(&probe, fmi2Warning, "fmi2Instantiate: no resource location; using %s", own);
        resources = own;
    }
    instance *c = calloc(1, sizeof *c);
    if (c) {
        c->name = malloc(strlen(name) + 1);
        c->reals = calloc((size_t)m->n_vars + 1, sizeof(double));
        c->integers = calloc((size_t)m->n_vars + 1, sizeof(int));
    }
    if (!c || !c->name || !c->reals || !c->integers) {
        mwmr_fmi2_log(&probe, fmi2Error, "fmi2Instantiate: out of memory");
        free(resources);
        if (c) free_instance_memory(c);
        return NULL;
    }
    strcpy(c->name, name);
    c->resources = resources;
    c->logger = functions->logger;
    c->env = functions->componentEnvironment;
    c->logging_on = loggingOn ? 1 : 0;
    c->categories_on = loggingOn ? ~0u : 0u;
    reset_fields(c);
    mwmr_slave_args args = {m, c->resources, c->name, visible ? 1 : 0, c};
    c->slave = OPS->create(&args);
    if (!c->slave) { /* the binding has said why */
        free_instance_memory(c);
        return NULL;
    }
    if (registry(0, REG_ADD, c)) {
        OPS->free(c->slave);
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
    registry(0, REG_REMOVE, c);
    OPS->free(c->slave);
    free_instance_memory(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean tolDefined, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDefined, fmi2Real stop) {
    ENTER("fmi2SetupExperiment", B(S_INSTANTIATED));
    if (!isfinite(start) || (stopDefined && (!isfinite(stop) || stop < start)) || (tolDefined && !(tol > 0))) {
        mwmr_fmi2_log(c, fmi2Error, "fmi2SetupExperiment: startTime %g, stopTime %g (defined: %d), tolerance %g "
                                    "(defined: %d): the start time must be finite, a defined stop time finite and "
                                    "not before it, a defined tolerance positive",
                      start, stop, (int)stopDefined, tol, (int)tolDefined);
        return fmi2Error;
    }
    c->f.setup_done = 1;
    c->f.start_time = start;
    c->f.stop_defined = stopDefined ? 1 : 0;
    c->f.stop_time = stop;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    ENTER("fmi2EnterInitializationMode", B(S_INSTANTIATED));
    if (!c->f.setup_done) {
        mwmr_fmi2_log(c, fmi2Error, "fmi2EnterInitializationMode: call fmi2SetupExperiment first (FMI 2.0.4, "
                                    "2.1.6: it defines the start time)");
        return fmi2Error;
    }
    c->state = S_INIT_MODE;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    ENTER("fmi2ExitInitializationMode", B(S_INIT_MODE));
    fmi2Status s = mwmr_fmi2_status(OPS->initialise(c->slave, c->f.start_time, c->reals, c->integers));
    if (s <= fmi2Warning) s = mwmr_fmi2_check_outputs(c, "fmi2ExitInitializationMode");
    if (s <= fmi2Warning) {
        c->state = S_STEP_COMPLETE;
        c->outputs_valid = 1;
        c->inputs_dirty = 1; /* the first step hands every input over */
        c->f.t_next = c->f.last_time = c->f.start_time;
    } else {
        c->state = S_ERROR;
    }
    return mwmr_fmi2_done(c, s);
}

fmi2Status fmi2Terminate(fmi2Component comp) {
    ENTER("fmi2Terminate", B(S_STEP_COMPLETE) | B(S_STEP_FAILED));
    c->state = S_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp) {
    ENTER("fmi2Reset", ALL_BUT_START);
    fmi2Status s = mwmr_fmi2_status(OPS->reset(c->slave));
    reset_fields(c);
    if (s > fmi2Warning) c->state = S_ERROR;
    return mwmr_fmi2_done(c, s);
}

/* ---- FMU states ------------------------------------------------------------------------------------------ */
static void state_free(fmu_state *st) {
    if (st->slave) OPS->free_state(st->slave);
    free(st->bytes);
    free(st->reals);
    free(st->integers);
    free(st);
}

/* A new FMU state (caches allocated), registered; NULL out of memory. */
static fmu_state *state_new(instance *c) {
    fmu_state *st = calloc(1, sizeof *st);
    if (st) {
        st->reals = calloc((size_t)MWMR_MODEL.n_vars + 1, sizeof(double));
        st->integers = calloc((size_t)MWMR_MODEL.n_vars + 1, sizeof(int));
    }
    if (!st || !st->reals || !st->integers) {
        mwmr_fmi2_log(c, fmi2Error, "out of memory for an FMU state");
        if (st) state_free(st);
        return NULL;
    }
    return st;
}

/* Check the *out of fmi2GetFMUstate / fmi2DeSerializeFMUstate: NULL or a known state. */
static int reusable(instance *c, const char *fn, fmi2FMUstate *out) {
    if (!out) {
        mwmr_fmi2_log(c, fmi2Error, "%s: the FMUstate pointer is NULL", fn);
        return 0;
    }
    if (*out && !state_known(*out)) {
        mwmr_fmi2_log(c, fmi2Error, "%s: *FMUstate is neither NULL nor a state of this FMU", fn);
        return 0;
    }
    return 1;
}

/* Put st into *out: replacing the state *out held (its memory reused), or registered as a new one. */
static fmi2Status hand_out(fmu_state *st, fmi2FMUstate *out) {
    fmu_state *old = *out;
    if (old) {
        if (old->slave) OPS->free_state(old->slave);
        free(old->bytes);
        free(old->reals);
        free(old->integers);
        *old = *st;
        free(st);
        return fmi2OK;
    }
    if (registry(1, REG_ADD, st)) {
        state_free(st);
        return fmi2Error;
    }
    *out = st;
    return fmi2OK;
}

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *out) {
    ENTER("fmi2GetFMUstate", ALL_BUT_START);
    if (!reusable(c, "fmi2GetFMUstate", out)) return fmi2Error;
    fmu_state *st = state_new(c);
    if (!st) return fmi2Error;
    fmi2Status s = mwmr_fmi2_status(OPS->get_state(c->slave, mwmr_fmi2_phase(c->state, c->outputs_valid),
                                                      &st->slave));
    if (s > fmi2Warning) {
        state_free(st);
        return s;
    }
    st->f = c->f;
    st->f.fsm = (int32_t)c->state;
    st->outputs_valid = c->outputs_valid;
    memcpy(st->reals, c->reals, (size_t)MWMR_MODEL.n_vars * sizeof(double));
    memcpy(st->integers, c->integers, (size_t)MWMR_MODEL.n_vars * sizeof(int));
    return mwmr_fmi2_done(c, hand_out(st, out));
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state) {
    ENTER("fmi2SetFMUstate", ALL_BUT_START);
    fmu_state *st = state;
    if (!st || !state_known(st)) {
        mwmr_fmi2_log(c, fmi2Error, "fmi2SetFMUstate: %s",
                      st ? "not a state of this FMU (another FMU's, freed, or never made)" : "the state is NULL");
        return fmi2Error;
    }
    /* the slave first: a state it refuses leaves the instance, caches included, as it was */
    fmi2Status s = mwmr_fmi2_status(
        OPS->set_state(c->slave, mwmr_fmi2_phase((fsm_state)st->f.fsm, st->outputs_valid), st->slave));
    if (s > fmi2Warning) return s;
    c->f = st->f;
    c->state = (fsm_state)st->f.fsm;
    c->outputs_valid = st->outputs_valid;
    memcpy(c->reals, st->reals, (size_t)MWMR_MODEL.n_vars * sizeof(double));
    memcpy(c->integers, st->integers, (size_t)MWMR_MODEL.n_vars * sizeof(int));
    c->inputs_dirty = 1; /* the slave gets the state's inputs with the next step */
    return mwmr_fmi2_done(c, s);
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    ENTER("fmi2FreeFMUstate", ALL_BUT_START);
    if (!state || !*state) return fmi2OK;
    if (!registry(1, REG_REMOVE, *state)) {
        mwmr_fmi2_log(c, fmi2Error, "fmi2FreeFMUstate: not a state of this FMU (another FMU's, freed, or never made)");
        return fmi2Error;
    }
    state_free(*state);
    *state = NULL;
    return fmi2OK;
}

static fmi2Status serialize(instance *c, fmu_state *st) {
    if (st->bytes) return fmi2OK;
    char *slave = NULL;
    size_t nslave = 0;
    fmi2Status s = mwmr_fmi2_status(OPS->serialize_state(c->slave, st->slave, &slave, &nslave));
    if (s > fmi2Warning) return s;
    st->bytes = mwmr_state_pack(&MWMR_MODEL, &st->f, st->reals, st->integers, slave, nslave, &st->nbytes);
    free(slave);
    if (!st->bytes) {
        mwmr_fmi2_log(c, fmi2Error, "out of memory for a serialized FMU state");
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t *size) {
    ENTER("fmi2SerializedFMUstateSize", ALL_BUT_START);
    fmu_state *st = state;
    if (!st || !state_known(st) || !size) {
        mwmr_fmi2_log(c, fmi2Error, "fmi2SerializedFMUstateSize: %s", !size ? "size is NULL" : "not a state of this FMU");
        return fmi2Error;
    }
    fmi2Status s = serialize(c, st);
    if (s <= fmi2Warning) *size = st->nbytes;
    return mwmr_fmi2_done(c, s);
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte out[], size_t size) {
    ENTER("fmi2SerializeFMUstate", ALL_BUT_START);
    fmu_state *st = state;
    if (!st || !state_known(st) || !out) {
        mwmr_fmi2_log(c, fmi2Error, "fmi2SerializeFMUstate: %s", !out ? "the buffer is NULL" : "not a state of this FMU");
        return fmi2Error;
    }
    fmi2Status s = serialize(c, st);
    if (s > fmi2Warning) return s;
    if (size < st->nbytes) {
        mwmr_fmi2_log(c, fmi2Error, "fmi2SerializeFMUstate: the buffer has %zu bytes, the state needs %zu "
                                    "(fmi2SerializedFMUstateSize)", size, st->nbytes);
        return fmi2Error;
    }
    memcpy(out, st->bytes, st->nbytes);
    return mwmr_fmi2_done(c, s);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte in[], size_t size, fmi2FMUstate *out) {
    ENTER("fmi2DeSerializeFMUstate", ALL_BUT_START);
    mwmr_state_header h;
    const char *slave = NULL;
    size_t nslave = 0;
    const char *why = mwmr_state_check(&MWMR_MODEL, (const char *)in, size, &h, &slave, &nslave);
    if (!why && (h.fields.fsm < 0 || h.fields.fsm >= S_N_STATES)) why = "its state machine state is invalid";
    if (why) {
        mwmr_fmi2_log(c, fmi2Error, "fmi2DeSerializeFMUstate: refused: %s", why);
        return fmi2Error;
    }
    if (!reusable(c, "fmi2DeSerializeFMUstate", out)) return fmi2Error;
    fmu_state *st = state_new(c);
    if (!st) return fmi2Error;
    fmi2Status s = mwmr_fmi2_status(OPS->deserialize_state(c->slave, slave, nslave, &st->slave));
    if (s > fmi2Warning) {
        state_free(st);
        return s;
    }
    st->f = h.fields;
    st->outputs_valid = st->f.fsm >= S_STEP_COMPLETE && st->f.fsm != S_ERROR;
    mwmr_state_unpack_caches(&MWMR_MODEL, (const char *)in, st->reals, st->integers);
    st->bytes = malloc(size);
    st->nbytes = st->bytes ? size : 0;
    if (st->bytes) memcpy(st->bytes, in, size);
    return mwmr_fmi2_done(c, hand_out(st, out));
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real du[], fmi2Real dz[]) {
    ENTER("fmi2GetDirectionalDerivative", GET_STATES);
    (void)u, (void)nu, (void)z, (void)nz, (void)du, (void)dz;
    mwmr_fmi2_log(c, fmi2Error, "fmi2GetDirectionalDerivative: not provided (providesDirectionalDerivative is false)");
    return fmi2Error;
}

/* ---- co-simulation --------------------------------------------------------------------------------------- */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    ENTER("fmi2SetRealInputDerivatives", SET_STATES);
    (void)vr, (void)nvr, (void)order, (void)value;
    mwmr_fmi2_log(c, fmi2Error, "fmi2SetRealInputDerivatives: not provided (canInterpolateInputs is false)");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    ENTER("fmi2GetRealOutputDerivatives", B(S_STEP_COMPLETE) | B(S_STEP_FAILED) | B(S_TERMINATED) | B(S_ERROR));
    (void)vr, (void)nvr, (void)order, (void)value;
    mwmr_fmi2_log(c, fmi2Error, "fmi2GetRealOutputDerivatives: not provided (maxOutputDerivativeOrder is 0)");
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    ENTER("fmi2DoStep", B(S_STEP_COMPLETE));
    (void)noSetPrior;
    if (!isfinite(t) || !isfinite(h) || !(h > 0)) {
        mwmr_fmi2_log(c, fmi2Error, "fmi2DoStep: currentCommunicationPoint %g, communicationStepSize %g: both must "
                                    "be finite and the step positive", t, h);
        return fmi2Error;
    }
    if (!mwmr_continues(t, c->f.t_next, h)) {
        mwmr_fmi2_log(c, fmi2Error, "fmi2DoStep: currentCommunicationPoint %.17g does not continue the last "
                                    "communication point %.17g (a step from the start time, the end of the previous "
                                    "step, or the time of a state set with fmi2SetFMUstate)", t, c->f.t_next);
        return fmi2Error;
    }
    mwmr_status r = OPS->step(c->slave, t, h, c->inputs_dirty, c->reals, c->integers);
    fmi2Status s = mwmr_fmi2_status(r);
    c->inputs_dirty = 0;
    if (s == fmi2Discard) { /* refused before anything was integrated (logged) */
        c->state = S_STEP_FAILED;
        c->f.last_time = t;
    } else if (s <= fmi2Warning && (s = mwmr_fmi2_check_outputs(c, "fmi2DoStep")) <= fmi2Warning) {
        c->f.t_next = c->f.last_time = t + h;
    } else {
        c->state = S_ERROR;
    }
    return mwmr_fmi2_done(c, s);
}

fmi2Status fmi2CancelStep(fmi2Component comp) {
    ENTER("fmi2CancelStep", 0u); /* stepInProgress never occurs: every step is synchronous */
    return fmi2Error;
}

static fmi2Status status_kind(instance *c, const char *fn, fmi2StatusKind s, fmi2StatusKind expected, void *value) {
    if (!value) {
        mwmr_fmi2_log(c, fmi2Error, "%s: the value pointer is NULL", fn);
        return fmi2Error;
    }
    if ((int)s < (int)fmi2DoStepStatus || (int)s > (int)fmi2Terminated) {
        mwmr_fmi2_log(c, fmi2Error, "%s: unknown status kind %d", fn, (int)s);
        return fmi2Error;
    }
    if (s != expected) {
        mwmr_fmi2_log(c, fmi2Discard, "%s: status kind %d is not available (every step is synchronous)", fn, (int)s);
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
    if (r == fmi2OK) *value = c->f.last_time;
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

/* ---- for mwmr_fmi2_values.c ------------------------------------------------------------------------------ */
instance *mwmr_fmi2_enter(fmi2Component comp, const char *fn, unsigned int allowed, fmi2Status *refused) {
    instance *c = lookup(comp);
    if (!c) {
        *refused = unknown_component(comp, fn);
        return NULL;
    }
    c->warned = 0;
    if (!(allowed & B(c->state))) {
        *refused = wrong_state(c, fn);
        return NULL;
    }
    return c;
}
