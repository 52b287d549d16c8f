/* mwmr-fmi native FMI layer: the POSIX implementation of mwmr_platform.h (Linux: dlopen, dladdr, pthreads). */
#define _GNU_SOURCE
#include "mwmr_platform.h"

#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static pthread_mutex_t lock_ = PTHREAD_MUTEX_INITIALIZER;

void *mwmr_lib_open_global(const char *path, char *err, size_t errlen) {
    void *lib = dlopen(path, RTLD_NOW | RTLD_GLOBAL | RTLD_NODELETE);
    if (!lib && err && errlen) {
        const char *why = dlerror();
        snprintf(err, errlen, "%s", why ? why : "dlopen failed");
    }
    return lib;
}

mwmr_fn mwmr_lib_symbol(void *lib, const char *name) {
    void *p = dlsym(lib ? lib : RTLD_DEFAULT, name);
    mwmr_fn f;
    /* POSIX guarantees that a data pointer returned by dlsym can be converted to a function pointer */
    memcpy(&f, &p, sizeof f);
    return f;
}

void *mwmr_lib_data_symbol(void *lib, const char *name) { return dlsym(lib ? lib : RTLD_DEFAULT, name); }

int mwmr_self_path(char *out, size_t outlen) {
    Dl_info info;
    if (!dladdr((void *)&lock_, &info) || !info.dli_fname) return -1;
    char *resolved = realpath(info.dli_fname, NULL);
    const char *p = resolved ? resolved : info.dli_fname;
    int n = snprintf(out, outlen, "%s", p);
    free(resolved);
    return (n < 0 || (size_t)n >= outlen) ? -1 : 0;
}

void mwmr_lock(void) { pthread_mutex_lock(&lock_); }
void mwmr_unlock(void) { pthread_mutex_unlock(&lock_); }

const char *mwmr_getenv(const char *name) { return getenv(name); }

int mwmr_setenv_default(const char *name, const char *value) { return setenv(name, value, 0); }

char *mwmr_read_file(const char *path, size_t *size) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    char *buf = NULL;
    size_t n = 0, cap = 0;
    for (;;) {
        if (n + 4096 + 1 > cap) {
            size_t ncap = cap ? cap * 2 : 8192;
            char *nb = realloc(buf, ncap);
            if (!nb) {
                free(buf);
                fclose(f);
                return NULL;
            }
            buf = nb;
            cap = ncap;
        }
        size_t got = fread(buf + n, 1, 4096, f);
        n += got;
        if (got < 4096) break;
    }
    int failed = ferror(f);
    fclose(f);
    if (failed) {
        free(buf);
        return NULL;
    }
    buf[n] = '\0';
    if (size) *size = n;
    return buf;
}
