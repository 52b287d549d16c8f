/* A test shim (LD_PRELOAD): raises SIGINT at the moment OSQP installs its own SIGINT listener for the
 * MWMR_SIGINT_AT_SOLVE-th time, so that the signal arrives inside that solve, deterministically (OSQP's listener
 * takes it and the solve returns OSQP_SIGINT).  Every other sigaction call is passed through unchanged. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>

typedef int (*sigaction_fn)(int, const struct sigaction *, struct sigaction *);

int sigaction(int sig, const struct sigaction *act, struct sigaction *old) {
    static sigaction_fn real = NULL;
    static long installs = 0;
    if (!real) {
        void *p = dlsym(RTLD_NEXT, "sigaction");
        memcpy(&real, &p, sizeof real);
    }
    int rc = real(sig, act, old);
    if (sig == SIGINT && act && !(act->sa_flags & SA_SIGINFO) && act->sa_handler != SIG_DFL &&
        act->sa_handler != SIG_IGN) {
        Dl_info info;
        void *handler;
        memcpy(&handler, &act->sa_handler, sizeof handler);
        const char *at = getenv("MWMR_SIGINT_AT_SOLVE");
        if (at && dladdr(handler, &info) && info.dli_fname && strstr(info.dli_fname, "osqp") &&
            ++installs == atol(at))
            raise(SIGINT);
    }
    return rc;
}
