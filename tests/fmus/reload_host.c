/* An FMI 2.0 co-simulation host in C that unloads an FMU's binary while an instance of it lives, as ecos does
 * (it loads a model's binary again for a second instance):
 *
 *   reload_host N_STEPS BINARY MODEL_IDENTIFIER GUID RESOURCE_URI STEP VR[,VR...]
 *
 * dlopen()s the binary, instantiates A, initialises it and makes N_STEPS / 2 steps; takes A's FMU state;
 * dlclose()s the binary and prints "unloaded,1" if it is then gone from the process (dlopen RTLD_NOLOAD), else
 * "unloaded,0"; dlopen()s it again, instantiates B and initialises it; steps A to N_STEPS and B through N_STEPS,
 * both through the second copy's functions; restores A's state into B and steps B to N_STEPS again; prints
 * "A,t,values", "B,t,values" and "B_restored,t,values" (%.17g) at the end; frees the state and both instances and
 * exits 0. Any non-OK status: a message on stderr, exit 1. Headers: FMPy's copy of the FMI 2.0 ones.
 */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define MAX_VR 512

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env;
    fprintf(stderr, "[%s] status %d %s: %s\n", name ? name : "?", (int)status, category ? category : "", message);
}

typedef struct {
    void *lib;
    fmi2InstantiateTYPE *instantiate;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2DoStepTYPE *do_step;
    fmi2GetRealTYPE *get_real;
    fmi2GetFMUstateTYPE *get_state;
    fmi2SetFMUstateTYPE *set_state;
    fmi2FreeFMUstateTYPE *free_state;
    fmi2FreeInstanceTYPE *free_instance;
} api;

static void *sym(void *lib, const char *name) {
    void *f = dlsym(lib, name);
    if (!f) {
        fprintf(stderr, "reload_host: %s not found: %s\n", name, dlerror());
        exit(1);
    }
    return f;
}

static api open_api(const char *binary) {
    api a;
    a.lib = dlopen(binary, RTLD_NOW | RTLD_LOCAL);
    if (!a.lib) {
        fprintf(stderr, "reload_host: dlopen %s: %s\n", binary, dlerror());
        exit(1);
    }
    a.instantiate = (fmi2InstantiateTYPE *)sym(a.lib, "fmi2Instantiate");
    a.setup = (fmi2SetupExperimentTYPE *)sym(a.lib, "fmi2SetupExperiment");
    a.enter = (fmi2EnterInitializationModeTYPE *)sym(a.lib, "fmi2EnterInitializationMode");
    a.exit_init = (fmi2ExitInitializationModeTYPE *)sym(a.lib, "fmi2ExitInitializationMode");
    a.do_step = (fmi2DoStepTYPE *)sym(a.lib, "fmi2DoStep");
    a.get_real = (fmi2GetRealTYPE *)sym(a.lib, "fmi2GetReal");
    a.get_state = (fmi2GetFMUstateTYPE *)sym(a.lib, "fmi2GetFMUstate");
    a.set_state = (fmi2SetFMUstateTYPE *)sym(a.lib, "fmi2SetFMUstate");
    a.free_state = (fmi2FreeFMUstateTYPE *)sym(a.lib, "fmi2FreeFMUstate");
    a.free_instance = (fmi2FreeInstanceTYPE *)sym(a.lib, "fmi2FreeInstance");
    return a;
}

#define CHECK(call)                                                             \
    do {                                                                        \
        fmi2Status s_ = (call);                                                 \
        if (s_ != fmi2OK) {                                                     \
            fprintf(stderr, "reload_host: %s returned status %d\n", #call, s_); \
            exit(1);                                                            \
        }                                                                       \
    } while (0)

static fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

static fmi2Component start(const api *a, const char *name, const char *guid, const char *resources) {
    fmi2Component c = a->instantiate(name, fmi2CoSimulation, guid, resources, &callbacks, fmi2False, fmi2True);
    if (!c) {
        fprintf(stderr, "reload_host: fmi2Instantiate %s returned NULL\n", name);
        exit(1);
    }
    CHECK(a->setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    CHECK(a->enter(c));
    CHECK(a->exit_init(c));
    return c;
}

static void print(const api *a, fmi2Component c, const char *label, double t, const fmi2ValueReference *vr,
                  size_t nvr) {
    fmi2Real values[MAX_VR];
    CHECK(a->get_real(c, vr, nvr, values));
    printf("%s,%.17g", label, t);
    for (size_t i = 0; i < nvr; i++) printf(",%.17g", values[i]);
    printf("\n");
}

int main(int argc, char **argv) {
    if (argc != 8) {
        fprintf(stderr, "usage: reload_host N_STEPS BINARY MODEL_IDENTIFIER GUID RESOURCE_URI STEP VR[,VR...]\n");
        return 2;
    }
    long n = atol(argv[1]), half = n / 2;
    const char *binary = argv[2], *guid = argv[4], *resources = argv[5];
    double h = atof(argv[6]);
    fmi2ValueReference vr[MAX_VR];
    size_t nvr = 0;
    for (char *tok = strtok(argv[7], ","); tok && nvr < MAX_VR; tok = strtok(NULL, ","))
        vr[nvr++] = (fmi2ValueReference)atol(tok);

    api first = open_api(binary);
    fmi2Component a = start(&first, "A", guid, resources);
    for (long k = 0; k < half; k++) CHECK(first.do_step(a, k * h, h, fmi2True));
    fmi2FMUstate state = NULL;
    CHECK(first.get_state(a, &state));
    dlclose(first.lib);
    void *still = dlopen(binary, RTLD_NOW | RTLD_NOLOAD);
    printf("unloaded,%d\n", still == NULL);
    if (still) dlclose(still);

    api second = open_api(binary);
    fmi2Component b = start(&second, "B", guid, resources);
    for (long k = half; k < n; k++) CHECK(second.do_step(a, k * h, h, fmi2True));
    for (long k = 0; k < n; k++) CHECK(second.do_step(b, k * h, h, fmi2True));
    print(&second, a, "A", n * h, vr, nvr);
    print(&second, b, "B", n * h, vr, nvr);
    CHECK(second.set_state(b, state));
    for (long k = half; k < n; k++) CHECK(second.do_step(b, k * h, h, fmi2True));
    print(&second, b, "B_restored", n * h, vr, nvr);
    CHECK(second.free_state(a, &state));
    second.free_instance(a);
    second.free_instance(b);
    dlclose(second.lib);
    return 0;
}
