/* A minimal FMI 2.0 co-simulation host in C, as a non-Python tool loads our FMUs.
 *
 *   c_host N_STEPS BINARY MODEL_IDENTIFIER GUID RESOURCE_URI STEP VR[,VR...] [BINARY ... VR,...]...
 *
 * For each FMU in turn: dlopen()s its binary, instantiates it (logging on), sets up and initialises it with
 * its default parameters and inputs, makes N_STEPS communication steps of STEP seconds (t = k * STEP,
 * computed), prints "MODEL_IDENTIFIER,time,value,..." of the Real variables VR after initialisation and after
 * every step (%.17g), terminates and frees the instance and dlclose()s the library.  Then it exits 0, with
 * every library still to be torn down by the exit path (pythonfmu's libraries are NODELETE).  Any non-OK
 * status: a message on stderr, exit 1.  The libraries are loaded as the README tells a C tool to: libpython
 * preloaded (LD_PRELOAD) and PYTHONPATH set to an environment with the FMUs' requirements.  Headers: FMPy's
 * copy of the FMI 2.0 ones.
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env;
    fprintf(stderr, "[%s] status %d %s: %s\n", name ? name : "?", (int)status, category ? category : "", message);
}

static void *load(void *lib, const char *name) {
    void *f = dlsym(lib, name);
    if (!f) {
        fprintf(stderr, "c_host: %s not found: %s\n", name, dlerror());
        exit(1);
    }
    return f;
}

#define CHECK(call)                                                        \
    do {                                                                   \
        fmi2Status s_ = (call);                                            \
        if (s_ != fmi2OK) {                                                \
            fprintf(stderr, "c_host: %s returned status %d\n", #call, s_); \
            return 1;                                                      \
        }                                                                  \
    } while (0)

static int run_one(long n_steps, char **spec) {
    const char *binary = spec[0], *model = spec[1], *guid = spec[2], *resources = spec[3];
    double h = atof(spec[4]);
    fmi2ValueReference vr[512];
    size_t nvr = 0;
    for (char *tok = strtok(spec[5], ","); tok && nvr < 512; tok = strtok(NULL, ",")) vr[nvr++] = (fmi2ValueReference)atol(tok);

    void *lib = dlopen(binary, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "c_host: dlopen %s: %s\n", binary, dlerror());
        return 1;
    }
    fmi2InstantiateTYPE *instantiate = (fmi2InstantiateTYPE *)load(lib, "fmi2Instantiate");
    fmi2SetupExperimentTYPE *setup = (fmi2SetupExperimentTYPE *)load(lib, "fmi2SetupExperiment");
    fmi2EnterInitializationModeTYPE *enter = (fmi2EnterInitializationModeTYPE *)load(lib, "fmi2EnterInitializationMode");
    fmi2ExitInitializationModeTYPE *exit_init = (fmi2ExitInitializationModeTYPE *)load(lib, "fmi2ExitInitializationMode");
    fmi2DoStepTYPE *do_step = (fmi2DoStepTYPE *)load(lib, "fmi2DoStep");
    fmi2GetRealTYPE *get_real = (fmi2GetRealTYPE *)load(lib, "fmi2GetReal");
    fmi2TerminateTYPE *terminate = (fmi2TerminateTYPE *)load(lib, "fmi2Terminate");
    fmi2FreeInstanceTYPE *free_instance = (fmi2FreeInstanceTYPE *)load(lib, "fmi2FreeInstance");

    static fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = instantiate(model, fmi2CoSimulation, guid, resources, &callbacks, fmi2False, fmi2True);
    if (!c) {
        fprintf(stderr, "c_host: %s: fmi2Instantiate returned NULL\n", model);
        return 1;
    }
    fmi2Real values[512];
    CHECK(setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    CHECK(enter(c));
    CHECK(exit_init(c));
    for (long k = 0; k <= n_steps; k++) {
        if (k > 0) CHECK(do_step(c, (k - 1) * h, h, fmi2True));
        CHECK(get_real(c, vr, nvr, values));
        printf("%s,%.17g", model, k * h);
        for (size_t i = 0; i < nvr; i++) printf(",%.17g", values[i]);
        printf("\n");
    }
    CHECK(terminate(c));
    free_instance(c);
    dlclose(lib);
    return 0;
}

int main(int argc, char **argv) {
    if (argc < 8 || (argc - 2) % 6 != 0) {
        fprintf(stderr, "usage: c_host N_STEPS BINARY MODEL_IDENTIFIER GUID RESOURCE_URI STEP VR[,VR...] [...]\n");
        return 2;
    }
    long n_steps = atol(argv[1]);
    for (int i = 2; i < argc; i += 6)
        if (run_one(n_steps, argv + i)) return 1;
    return 0;
}
