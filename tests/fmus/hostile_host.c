/* A hostile FMI 2.0 co-simulation host: every fmi2 function in every state, NULL and foreign pointers, wrong GUIDs,
 * bad and mixed value references, non-finite and huge arguments, random and foreign serialized states. Each
 * check prints "ok NAME" or "FAIL NAME: ..." and the host must survive them all; the exit code is the number of
 * failures (at most 100). The expected statuses are the FMI 2.0.4 standard's (section 4.2.4's table of the calls
 * allowed per state), written out here independently of the FMU's own table.
 *
 *   hostile_host BINARY MODEL GUID RESOURCE_URI STEP DISCARD_STEP BAD_VR BAD_VALUE IN_VR OUT_VR PARAM_VR STR_VR
 *
 * DISCARD_STEP: a step the FMU refuses with fmi2Discard (0: none, the stepFailed state is not reached); BAD_VR and
 * BAD_VALUE: a Real parameter and a value that fails initialisation; IN_VR (-1: none), OUT_VR: a Real input and
 * output; PARAM_VR: a fixed Real parameter; STR_VR: a String parameter (-1: none).
 */
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static int failures = 0, checks = 0;
static long messages = 0;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env, (void)name, (void)status, (void)category, (void)message;
    messages++;
}

static void check(int ok, const char *what, const char *detail) {
    checks++;
    if (ok) {
        printf("ok %s\n", what);
    } else {
        failures++;
        printf("FAIL %s: %s\n", what, detail);
    }
    fflush(stdout);
}

static void expect(fmi2Status got, fmi2Status want, const char *what) {
    char d[128];
    snprintf(d, sizeof d, "status %d, expected %d", (int)got, (int)want);
    check(got == want, what, d);
}

/* the functions, listed once (declared here, loaded in main) */
#define FMI2_FUNCTIONS(X)                                                                                      \
    X(fmi2Instantiate) X(fmi2FreeInstance) X(fmi2SetDebugLogging) X(fmi2SetupExperiment)                        \
    X(fmi2EnterInitializationMode) X(fmi2ExitInitializationMode) X(fmi2Terminate) X(fmi2Reset) X(fmi2GetReal)  \
    X(fmi2GetInteger) X(fmi2GetBoolean) X(fmi2GetString) X(fmi2SetReal) X(fmi2SetInteger) X(fmi2SetBoolean)     \
    X(fmi2SetString) X(fmi2GetFMUstate) X(fmi2SetFMUstate) X(fmi2FreeFMUstate) X(fmi2SerializedFMUstateSize)    \
    X(fmi2SerializeFMUstate) X(fmi2DeSerializeFMUstate) X(fmi2GetDirectionalDerivative)                         \
    X(fmi2SetRealInputDerivatives) X(fmi2GetRealOutputDerivatives) X(fmi2DoStep) X(fmi2CancelStep)              \
    X(fmi2GetStatus) X(fmi2GetRealStatus) X(fmi2GetIntegerStatus) X(fmi2GetBooleanStatus) X(fmi2GetStringStatus)
#define F(name) static name##TYPE *name##_;
FMI2_FUNCTIONS(F)
#undef F

static const char *model, *guid, *uri;
static double h, discard_step, bad_value;
static fmi2ValueReference bad_vr, out_vr, param_vr;
static long in_vr, str_vr;
static fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

enum { INSTANTIATED, INIT_MODE, STEP_COMPLETE, STEP_FAILED, TERMINATED, ERROR, N_STATES };
static const char *STATE[N_STATES] = {"instantiated", "initializationMode", "stepComplete", "stepFailed",
                                      "terminated", "error"};

static fmi2Component make(void) { return fmi2Instantiate_("hostile", fmi2CoSimulation, guid, uri, &callbacks, 0, 0); }

/* A new instance in state s (NULL if it cannot be brought there). */
static fmi2Component in_state(int s) {
    fmi2Component c = make();
    if (!c) return NULL;
    if (fmi2SetupExperiment_(c, 0, 0, 0.0, 0, 0) != fmi2OK) goto fail;
    if (s == INSTANTIATED) return c;
    if (fmi2EnterInitializationMode_(c) != fmi2OK) goto fail;
    if (s == INIT_MODE) return c;
    if (s == ERROR) {
        fmi2Real v = bad_value;
        if (fmi2SetReal_(c, &bad_vr, 1, &v) != fmi2OK) goto fail;
        if (fmi2ExitInitializationMode_(c) != fmi2Error) goto fail;
        return c;
    }
    if (fmi2ExitInitializationMode_(c) != fmi2OK) goto fail;
    if (s == STEP_COMPLETE) return c;
    if (s == STEP_FAILED) {
        if (discard_step <= 0 || fmi2DoStep_(c, 0.0, discard_step, 1) != fmi2Discard) goto fail;
        return c;
    }
    if (fmi2DoStep_(c, 0.0, h, 1) != fmi2OK || fmi2Terminate_(c) != fmi2OK) goto fail;
    return c;
fail:
    fmi2FreeInstance_(c);
    return NULL;
}

/* one call of each function in a state: the status if allowed, fmi2Error if not */
typedef struct {
    const char *name;
    unsigned allowed; /* bit per state */
    fmi2Status when_allowed;
} call_row;

#define A(s) (1u << (s))
#define EVERY (A(INSTANTIATED) | A(INIT_MODE) | A(STEP_COMPLETE) | A(STEP_FAILED) | A(TERMINATED) | A(ERROR))
#define GETS (A(INIT_MODE) | A(STEP_COMPLETE) | A(STEP_FAILED) | A(TERMINATED) | A(ERROR))
#define STATUS (A(STEP_COMPLETE) | A(STEP_FAILED) | A(TERMINATED))

static const call_row ROWS[] = {
    {"fmi2SetDebugLogging", EVERY, fmi2OK},
    {"fmi2SetupExperiment", A(INSTANTIATED), fmi2OK},
    {"fmi2EnterInitializationMode", A(INSTANTIATED), fmi2OK},
    {"fmi2ExitInitializationMode", A(INIT_MODE), fmi2OK},
    {"fmi2Terminate", A(STEP_COMPLETE) | A(STEP_FAILED), fmi2OK},
    {"fmi2Reset", EVERY, fmi2OK},
    {"fmi2GetReal(output)", GETS, fmi2OK},
    {"fmi2GetInteger(none)", GETS, fmi2OK},
    {"fmi2GetBoolean(none)", GETS, fmi2OK},
    {"fmi2GetString(parameter)", GETS, fmi2OK},
    {"fmi2SetReal(input)", A(INSTANTIATED) | A(INIT_MODE) | A(STEP_COMPLETE), fmi2OK}, /* (instantiated: the
                                                                                   layer's documented leniency) */
    {"fmi2SetReal(fixed parameter)", A(INSTANTIATED) | A(INIT_MODE), fmi2OK},
    {"fmi2SetInteger(none)", A(INSTANTIATED) | A(INIT_MODE) | A(STEP_COMPLETE), fmi2OK},
    {"fmi2SetBoolean(none)", A(INSTANTIATED) | A(INIT_MODE) | A(STEP_COMPLETE), fmi2OK},
    {"fmi2SetString(parameter)", A(INSTANTIATED) | A(INIT_MODE), fmi2OK},
    {"fmi2GetFMUstate+Set+Serialize+DeSerialize+Free", EVERY, fmi2OK},
    {"fmi2GetDirectionalDerivative", GETS, fmi2Error},
    {"fmi2SetRealInputDerivatives", A(INSTANTIATED) | A(INIT_MODE) | A(STEP_COMPLETE), fmi2Error},
    {"fmi2GetRealOutputDerivatives", A(STEP_COMPLETE) | A(STEP_FAILED) | A(TERMINATED) | A(ERROR), fmi2Error},
    {"fmi2DoStep", A(STEP_COMPLETE), fmi2OK},
    {"fmi2CancelStep", 0, fmi2Error},
    {"fmi2GetStatus(fmi2DoStepStatus)", STATUS, fmi2Discard},
    {"fmi2GetRealStatus(fmi2LastSuccessfulTime)", STATUS, fmi2OK},
    {"fmi2GetIntegerStatus", STATUS, fmi2Discard},
    {"fmi2GetBooleanStatus(fmi2Terminated)", STATUS, fmi2OK},
    {"fmi2GetStringStatus", STATUS, fmi2Discard},
};

static fmi2Status call(int row, fmi2Component c, int s) {
    fmi2ValueReference vr;
    fmi2Real r = 0.5;
    fmi2Integer i = 0;
    fmi2Boolean b = 0;
    fmi2String str = "";
    fmi2Status st;
    fmi2FMUstate state = NULL, copy = NULL;
    size_t size = 0;
    switch (row) {
        case 0: return fmi2SetDebugLogging_(c, 1, 0, NULL);
        case 1: return fmi2SetupExperiment_(c, 0, 0, 0.0, 0, 0);
        case 2: return fmi2EnterInitializationMode_(c);
        case 3: return fmi2ExitInitializationMode_(c);
        case 4: return fmi2Terminate_(c);
        case 5: return fmi2Reset_(c);
        case 6: vr = out_vr; return fmi2GetReal_(c, &vr, 1, &r);
        case 7: return fmi2GetInteger_(c, NULL, 0, &i);
        case 8: return fmi2GetBoolean_(c, NULL, 0, &b);
        case 9: if (str_vr < 0) return fmi2GetString_(c, NULL, 0, &str);
                vr = (fmi2ValueReference)str_vr; return fmi2GetString_(c, &vr, 1, &str);
        case 10: if (in_vr < 0) return s == INSTANTIATED || s == INIT_MODE || s == STEP_COMPLETE ? fmi2OK : fmi2Error;
                 vr = (fmi2ValueReference)in_vr; r = 0.0; return fmi2SetReal_(c, &vr, 1, &r);
        case 11: vr = param_vr; if (fmi2GetReal_(c, &vr, 1, &r) > fmi2Warning) r = 1.0;
                 return fmi2SetReal_(c, &vr, 1, &r);
        case 12: return fmi2SetInteger_(c, NULL, 0, &i);
        case 13: return fmi2SetBoolean_(c, NULL, 0, &b);
        case 14: if (str_vr < 0) return fmi2SetString_(c, NULL, 0, &str);
                 vr = (fmi2ValueReference)str_vr; fmi2GetString_(c, &vr, 1, &str);
                 return fmi2SetString_(c, &vr, 1, &str);
        case 15:
            if ((st = fmi2GetFMUstate_(c, &state)) != fmi2OK) return st;
            if ((st = fmi2SetFMUstate_(c, state)) != fmi2OK) return st;
            if ((st = fmi2SerializedFMUstateSize_(c, state, &size)) != fmi2OK) return st;
            {
                fmi2Byte *buf = malloc(size);
                st = fmi2SerializeFMUstate_(c, state, buf, size);
                if (st == fmi2OK) st = fmi2DeSerializeFMUstate_(c, buf, size, &copy);
                if (st == fmi2OK) st = fmi2SetFMUstate_(c, copy);
                free(buf);
            }
            if (st == fmi2OK) st = fmi2FreeFMUstate_(c, &copy);
            if (st == fmi2OK) st = fmi2FreeFMUstate_(c, &state);
            return st;
        case 16: vr = out_vr; return fmi2GetDirectionalDerivative_(c, &vr, 1, &vr, 1, &r, &r);
        case 17: vr = out_vr; return fmi2SetRealInputDerivatives_(c, &vr, 1, &i, &r);
        case 18: vr = out_vr; return fmi2GetRealOutputDerivatives_(c, &vr, 1, &i, &r);
        case 19: return fmi2DoStep_(c, 0.0, h, 1);
        case 20: return fmi2CancelStep_(c);
        case 21: { fmi2Status v; return fmi2GetStatus_(c, fmi2DoStepStatus, &v); }
        case 22: return fmi2GetRealStatus_(c, fmi2LastSuccessfulTime, &r);
        case 23: return fmi2GetIntegerStatus_(c, fmi2DoStepStatus, &i);
        case 24: return fmi2GetBooleanStatus_(c, fmi2Terminated, &b);
        case 25: return fmi2GetStringStatus_(c, fmi2PendingStatus, &str);
    }
    return fmi2Fatal;
}

static long rss_kb(void) {
    FILE *f = fopen("/proc/self/status", "r");
    char line[256];
    long kb = -1;
    while (f && fgets(line, sizeof line, f))
        if (strncmp(line, "VmRSS:", 6) == 0) kb = atol(line + 6);
    if (f) fclose(f);
    return kb;
}

static void *sym(void *lib, const char *name) {
    void *p = dlsym(lib, name);
    if (!p) {
        fprintf(stderr, "hostile_host: %s not exported\n", name);
        exit(100);
    }
    return p;
}

int main(int argc, char **argv) {
    if (argc != 13) {
        fprintf(stderr, "usage: hostile_host BINARY MODEL GUID URI STEP DISCARD_STEP BAD_VR BAD_VALUE IN_VR OUT_VR "
                        "PARAM_VR STR_VR\n");
        return 100;
    }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "hostile_host: %s\n", dlerror());
        return 100;
    }
#define L(name) *(void **)(&name##_) = sym(lib, #name);
    FMI2_FUNCTIONS(L)
#undef L
    model = argv[2], guid = argv[3], uri = argv[4];
    h = atof(argv[5]), discard_step = atof(argv[6]);
    bad_vr = (fmi2ValueReference)atol(argv[7]), bad_value = atof(argv[8]);
    in_vr = atol(argv[9]), out_vr = (fmi2ValueReference)atol(argv[10]), param_vr = (fmi2ValueReference)atol(argv[11]);
    str_vr = atol(argv[12]);
    char name[256];

    /* NULL, never-instantiated and freed components */
    char garbage[256];
    memset(garbage, 0x5a, sizeof garbage);
    fmi2Component freed = make();
    check(freed != NULL, "fmi2Instantiate with valid arguments", "NULL");
    fmi2FreeInstance_(freed);
    fmi2Component bad_components[3] = {NULL, garbage, freed};
    for (int k = 0; k < 3; k++) {
        fmi2Component c = bad_components[k];
        const char *what = k == 0 ? "NULL" : k == 1 ? "garbage" : "freed";
        fmi2Real r;
        fmi2ValueReference vr = out_vr;
        fmi2FMUstate s = NULL;
        size_t n;
        fmi2Status v;
        fmi2Boolean b;
        fmi2Status got[] = {
            fmi2SetDebugLogging_(c, 1, 0, NULL), fmi2SetupExperiment_(c, 0, 0, 0, 0, 0),
            fmi2EnterInitializationMode_(c), fmi2ExitInitializationMode_(c), fmi2Terminate_(c), fmi2Reset_(c),
            fmi2GetReal_(c, &vr, 1, &r), fmi2SetReal_(c, &vr, 1, &r), fmi2GetFMUstate_(c, &s),
            fmi2SetFMUstate_(c, garbage), fmi2FreeFMUstate_(c, &s), fmi2SerializedFMUstateSize_(c, garbage, &n),
            fmi2DoStep_(c, 0, h, 1), fmi2CancelStep_(c), fmi2GetStatus_(c, fmi2DoStepStatus, &v),
            fmi2GetBooleanStatus_(c, fmi2Terminated, &b)};
        int all = 1;
        for (size_t j = 0; j < sizeof got / sizeof got[0]; j++) all = all && got[j] == fmi2Error;
        fmi2FreeInstance_(c);
        snprintf(name, sizeof name, "every call on a %s component returns fmi2Error", what);
        check(all, name, "a status other than fmi2Error");
    }

    /* fmi2Instantiate's arguments */
    fmi2CallbackFunctions no_logger = {NULL, calloc, free, NULL, NULL};
    check(!fmi2Instantiate_("x", fmi2CoSimulation, "{not-the-guid}", uri, &callbacks, 0, 0), "wrong GUID: NULL", "non-NULL");
    check(!fmi2Instantiate_("x", fmi2CoSimulation, NULL, uri, &callbacks, 0, 0), "NULL GUID: NULL", "non-NULL");
    check(!fmi2Instantiate_("x", fmi2ModelExchange, guid, uri, &callbacks, 0, 0), "model exchange: NULL", "non-NULL");
    check(!fmi2Instantiate_(NULL, fmi2CoSimulation, guid, uri, &callbacks, 0, 0), "NULL name: NULL", "non-NULL");
    check(!fmi2Instantiate_("", fmi2CoSimulation, guid, uri, &callbacks, 0, 0), "empty name: NULL", "non-NULL");
    check(!fmi2Instantiate_("x", fmi2CoSimulation, guid, uri, NULL, 0, 0), "NULL callbacks: NULL", "non-NULL");
    check(!fmi2Instantiate_("x", fmi2CoSimulation, guid, uri, &no_logger, 0, 0), "NULL logger: NULL", "non-NULL");

    /* every function in every state */
    for (int s = 0; s < N_STATES; s++) {
        for (size_t row = 0; row < sizeof ROWS / sizeof ROWS[0]; row++) {
            fmi2Component c = in_state(s);
            if (!c) {
                snprintf(name, sizeof name, "%s: state %s reached", ROWS[row].name, STATE[s]);
                if (s == STEP_FAILED && discard_step <= 0) continue;
                check(0, name, "could not bring a new instance there");
                continue;
            }
            int allowed = (ROWS[row].allowed >> s) & 1u;
            fmi2Status want = allowed ? ROWS[row].when_allowed : fmi2Error;
            fmi2Status got = call((int)row, c, s);
            snprintf(name, sizeof name, "%s in state %s", ROWS[row].name, STATE[s]);
            expect(got, want, name);
            fmi2FreeInstance_(c);
        }
    }

    /* value references and values */
    fmi2Component c = in_state(STEP_COMPLETE);
    check(c != NULL, "an initialised instance", "none");
    if (!c) return failures;
    fmi2Real ref, vals[3], big = 1e308, nan = NAN, inf = INFINITY, r;
    fmi2ValueReference vr = out_vr, mixed[3] = {out_vr, 99999u, out_vr};
    expect(fmi2GetReal_(c, &vr, 1, &ref), fmi2OK, "fmi2GetReal of an output");
    expect(fmi2GetReal_(c, mixed, 3, vals), fmi2Error, "fmi2GetReal with one unknown value reference");
    check(vals[0] == ref && vals[2] == ref, "the valid values of a refused fmi2GetReal are read", "spoiled");
    if (str_vr >= 0) {
        vr = (fmi2ValueReference)str_vr;
        expect(fmi2GetReal_(c, &vr, 1, &r), fmi2Error, "fmi2GetReal of a String variable");
        fmi2String nul = NULL;
        expect(fmi2SetString_(c, &vr, 1, &nul), fmi2Error, "fmi2SetString of NULL");
    }
    vr = out_vr;
    expect(fmi2SetReal_(c, &vr, 1, &ref), fmi2Error, "fmi2SetReal on an output");
    vr = 99999u;
    expect(fmi2SetReal_(c, &vr, 1, &ref), fmi2Error, "fmi2SetReal on an unknown value reference");
    expect(fmi2GetReal_(c, NULL, 2, vals), fmi2Error, "fmi2GetReal with a NULL array");
    expect(fmi2SetReal_(c, &vr, 1, NULL), fmi2Error, "fmi2SetReal with a NULL array");
    const char *unknown_category = "noSuchCategory";
    expect(fmi2SetDebugLogging_(c, 1, 1, &unknown_category), fmi2Error, "fmi2SetDebugLogging of an unknown category");
    expect(fmi2SetDebugLogging_(c, 1, 2, NULL), fmi2Error, "fmi2SetDebugLogging with a NULL array");
    double t = 0.0;
    if (in_vr >= 0) {
        vr = (fmi2ValueReference)in_vr;
        fmi2Real before, after;
        fmi2GetReal_(c, &vr, 1, &before);
        expect(fmi2SetReal_(c, &vr, 1, &nan), fmi2Error, "fmi2SetReal of NaN on an input");
        expect(fmi2SetReal_(c, &vr, 1, &inf), fmi2Error, "fmi2SetReal of +inf on an input");
        fmi2GetReal_(c, &vr, 1, &after);
        check(before == after, "a refused input keeps its value", "changed");
    }
    /* steps: bad times and sizes are refused, the instance goes on */
    expect(fmi2DoStep_(c, NAN, h, 1), fmi2Error, "fmi2DoStep at t = NaN");
    expect(fmi2DoStep_(c, t, NAN, 1), fmi2Error, "fmi2DoStep of h = NaN");
    expect(fmi2DoStep_(c, t, INFINITY, 1), fmi2Error, "fmi2DoStep of h = inf");
    expect(fmi2DoStep_(c, t, 0.0, 1), fmi2Error, "fmi2DoStep of h = 0");
    expect(fmi2DoStep_(c, t, -h, 1), fmi2Error, "fmi2DoStep of h < 0");
    expect(fmi2DoStep_(c, t + 5 * h, h, 1), fmi2Error, "fmi2DoStep at a time that jumps ahead");
    expect(fmi2DoStep_(c, t - h, h, 1), fmi2Error, "fmi2DoStep at a time that goes back");
    expect(fmi2DoStep_(c, t, h, 1), fmi2OK, "fmi2DoStep after the refusals");
    t += h;
    /* states: save at t, run on, restore, and the run repeats exactly; the restored time is the one continued */
    fmi2FMUstate saved = NULL;
    expect(fmi2GetFMUstate_(c, &saved), fmi2OK, "fmi2GetFMUstate");
    double t_saved = t, first[5], again[5];
    for (int k = 0; k < 5; k++, t += h) {
        fmi2DoStep_(c, t, h, 1);
        vr = out_vr;
        fmi2GetReal_(c, &vr, 1, &first[k]);
    }
    expect(fmi2SetFMUstate_(c, saved), fmi2OK, "fmi2SetFMUstate");
    expect(fmi2DoStep_(c, t, h, 1), fmi2Error, "fmi2DoStep at the time before the restore");
    t = t_saved;
    int same = 1;
    for (int k = 0; k < 5; k++, t += h) {
        fmi2DoStep_(c, t, h, 1);
        vr = out_vr;
        fmi2GetReal_(c, &vr, 1, &again[k]);
        same = same && again[k] == first[k];
    }
    check(same, "a restored state repeats the run bit for bit", "differs");
    size_t size = 0;
    fmi2SerializedFMUstateSize_(c, saved, &size);
    fmi2Byte *bytes = malloc(size), *copy = malloc(size);
    fmi2SerializeFMUstate_(c, saved, bytes, size);
    fmi2FMUstate back = NULL;
    unsigned char random[512];
    srand(7);
    for (size_t k = 0; k < sizeof random; k++) random[k] = (unsigned char)(rand() & 0xff);
    expect(fmi2DeSerializeFMUstate_(c, (fmi2Byte *)random, sizeof random, &back), fmi2Error,
           "fmi2DeSerializeFMUstate of random bytes");
    expect(fmi2DeSerializeFMUstate_(c, bytes, size - 1, &back), fmi2Error, "fmi2DeSerializeFMUstate truncated");
    memcpy(copy, bytes, size);
    copy[8 + 4 + 4 + 8 + 64] ^= 1; /* a character of the GUID in the header */
    expect(fmi2DeSerializeFMUstate_(c, copy, size, &back), fmi2Error, "fmi2DeSerializeFMUstate of another GUID");
    memcpy(copy, bytes, size);
    copy[8 + 4 + 4 + 8] ^= 1; /* a character of the model name */
    expect(fmi2DeSerializeFMUstate_(c, copy, size, &back), fmi2Error, "fmi2DeSerializeFMUstate of another model");
    memcpy(copy, bytes, size);
    copy[size - 2] = '\x01'; /* the payload, not the header */
    fmi2Status st = fmi2DeSerializeFMUstate_(c, copy, size, &back);
    check(st == fmi2Error || st == fmi2OK, "fmi2DeSerializeFMUstate of a damaged payload: error or a decoded state",
          "other status");
    if (back) fmi2FreeFMUstate_(c, &back);
    expect(fmi2SetFMUstate_(c, (fmi2FMUstate)random), fmi2Error, "fmi2SetFMUstate of a random pointer");
    fmi2FMUstate r_state = (fmi2FMUstate)random;
    expect(fmi2FreeFMUstate_(c, &r_state), fmi2Error, "fmi2FreeFMUstate of a random pointer");
    expect(fmi2DeSerializeFMUstate_(c, bytes, size, &back), fmi2OK, "fmi2DeSerializeFMUstate of its own bytes");
    expect(fmi2SetFMUstate_(c, back), fmi2OK, "fmi2SetFMUstate of a deserialized state");
    fmi2FreeFMUstate_(c, &back);
    fmi2FreeFMUstate_(c, &saved);
    free(bytes);
    free(copy);
    t = t_saved;
    /* huge inputs: a non-finite output is never returned with a success status */
    if (in_vr >= 0) {
        vr = (fmi2ValueReference)in_vr;
        expect(fmi2SetReal_(c, &vr, 1, &big), fmi2OK, "fmi2SetReal of 1e308 on an input");
        st = fmi2DoStep_(c, t, h, 1);
        vr = out_vr;
        fmi2GetReal_(c, &vr, 1, &r);
        check(st == fmi2Error || st == fmi2Discard || (st <= fmi2Warning && isfinite(r)),
          "huge inputs: refused, or finite outputs",
              "a non-finite output with a success status");
    }
    fmi2FreeInstance_(c);
    /* a huge step returns in bounded time (this host is timed by the test) */
    c = in_state(STEP_COMPLETE);
    st = fmi2DoStep_(c, 0.0, 1e6, 1);
    vr = out_vr;
    fmi2GetReal_(c, &vr, 1, &r);
    check(st == fmi2Discard || st == fmi2Error || (st <= fmi2Warning && isfinite(r)),
          "a step of 1e6 s: refused, or finite outputs", "a non-finite output with a success status");
    fmi2FreeInstance_(c);
    /* 30,000 logged errors: the FMU keeps none of them */
    c = in_state(STEP_COMPLETE);
    vr = 99999u;
    for (int k = 0; k < 2000; k++) fmi2GetReal_(c, &vr, 1, &r);
    long before = rss_kb(), m0 = messages;
    for (int k = 0; k < 30000; k++) fmi2GetReal_(c, &vr, 1, &r);
    long grown = rss_kb() - before;
    char d[128];
    snprintf(d, sizeof d, "RSS grew %ld kB over %ld messages", grown, messages - m0);
    printf("log-rss-growth-kb %ld messages %ld\n", grown, messages - m0);
    check(messages - m0 >= 30000 && grown < 256, "30,000 logged errors: RSS flat (< 256 kB)", d);
    fmi2FreeInstance_(c);
    printf("%d checks, %d failed\n", checks, failures);
    dlclose(lib);
    return failures > 100 ? 100 : failures;
}
