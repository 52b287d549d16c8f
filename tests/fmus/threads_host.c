/* A C host without Python that instantiates several *different* FMUs at the same moment, one thread each (FMI
 * allows separate instances in separate threads), as a multi-threaded co-simulation tool does.
 *
 *   threads_host N_STEPS BINARY MODEL_IDENTIFIER GUID RESOURCE_URI STEP [BINARY ...]...
 *
 * The libraries are dlopen()ed first; then every thread waits at a barrier and calls fmi2Instantiate at once (the
 * first instantiation in the process starts the interpreter: every mwmr binary must share one guard), sets up,
 * initialises and makes N_STEPS steps.  Exit 0 when every call of every thread returned fmi2OK; a message and 1
 * otherwise.  Headers: FMPy's copy of the FMI 2.0 ones.
 */
#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi2Functions.h"

#define MAX_FMUS 8

typedef struct {
    const char *model, *guid, *uri;
    double h;
    long steps;
    void *lib;
    int failed;
} job;

static pthread_barrier_t barrier;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env;
    if (status != fmi2OK) fprintf(stderr, "[%s] status %d %s: %s\n", name ? name : "?", (int)status, category, message);
}

#define SYM(type, name) ((type *)dlsym(j->lib, name))
#define CHECK(call)                                                                        \
    if ((call) != fmi2OK) {                                                                \
        fprintf(stderr, "threads_host: %s: %s failed\n", j->model, #call);                 \
        j->failed = 1;                                                                     \
        return NULL;                                                                       \
    }

static void *run(void *arg) {
    job *j = arg;
    static fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2InstantiateTYPE *instantiate = SYM(fmi2InstantiateTYPE, "fmi2Instantiate");
    fmi2SetupExperimentTYPE *setup = SYM(fmi2SetupExperimentTYPE, "fmi2SetupExperiment");
    fmi2EnterInitializationModeTYPE *enter = SYM(fmi2EnterInitializationModeTYPE, "fmi2EnterInitializationMode");
    fmi2ExitInitializationModeTYPE *leave = SYM(fmi2ExitInitializationModeTYPE, "fmi2ExitInitializationMode");
    fmi2DoStepTYPE *step = SYM(fmi2DoStepTYPE, "fmi2DoStep");
    fmi2FreeInstanceTYPE *release = SYM(fmi2FreeInstanceTYPE, "fmi2FreeInstance");
    pthread_barrier_wait(&barrier);
    fmi2Component c = instantiate(j->model, fmi2CoSimulation, j->guid, j->uri, &callbacks, fmi2False, fmi2False);
    if (!c) {
        fprintf(stderr, "threads_host: %s: fmi2Instantiate returned NULL\n", j->model);
        j->failed = 1;
        return NULL;
    }
    CHECK(setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    CHECK(enter(c));
    CHECK(leave(c));
    for (long k = 0; k < j->steps; k++) CHECK(step(c, (double)k * j->h, j->h, fmi2True));
    release(c);
    return NULL;
}

int main(int argc, char **argv) {
    if (argc < 7 || (argc - 2) % 5 != 0 || (argc - 2) / 5 > MAX_FMUS) {
        fprintf(stderr, "usage: threads_host N_STEPS BINARY MODEL_IDENTIFIER GUID RESOURCE_URI STEP [...]\n");
        return 2;
    }
    int n = (argc - 2) / 5;
    job jobs[MAX_FMUS];
    pthread_t threads[MAX_FMUS];
    for (int i = 0; i < n; i++) {
        char **a = argv + 2 + 5 * i;
        jobs[i] = (job){a[1], a[2], a[3], atof(a[4]), atol(argv[1]), dlopen(a[0], RTLD_NOW | RTLD_LOCAL), 0};
        if (!jobs[i].lib || !dlsym(jobs[i].lib, "fmi2Instantiate")) {
            fprintf(stderr, "threads_host: dlopen %s: %s\n", a[0], dlerror());
            return 1;
        }
    }
    pthread_barrier_init(&barrier, NULL, (unsigned)n);
    for (int i = 0; i < n; i++) pthread_create(&threads[i], NULL, run, &jobs[i]);
    int failed = 0;
    for (int i = 0; i < n; i++) {
        pthread_join(threads[i], NULL);
        failed |= jobs[i].failed;
    }
    printf("%d FMUs instantiated at once: %s\n", n, failed ? "FAILED" : "ok");
    return failed;
}
