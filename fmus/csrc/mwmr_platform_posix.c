/* mwmr-fmi native FMI layer: the POSIX implementation of mwmr_platform.h (Linux: dlopen, dladdr, pthreads). */
#define _GNU_SOURCE
#include <stddef.h>
#include "mwmr_platform.h"

#include <dlfcn.h>
#include <errno.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

static pthread_mutex_t lock_ = PTHREAD_MUTEX_INITIALIZER;

/* dlopen with flags; on failure dlerror's text into err. */
static void *open_with(const char *path, int flags, char *err, size_t errlen) {
    void *lib = dlopen(path, flags);
    if (!lib && err && errlen) {
        const char *why = dlerror();
        snprintf(err, errlen, "%s", why ? why : "dlopen failed");
    }
    return lib;
}

void *mwmr_lib_open_global(const char *path, char *err, size_t errlen) {
    return open_with(path, RTLD_NOW | RTLD_GLOBAL | RTLD_NODELETE, err, errlen);
}

void *mwmr_lib_open_loaded(const char *soname) { return dlopen(soname, RTLD_NOW | RTLD_NOLOAD); }

void *mwmr_lib_open_pinned(const char *path, char *err, size_t errlen) {
    return open_with(path, RTLD_NOW | RTLD_LOCAL | RTLD_NODELETE, err, errlen);
}

mwmr_fn mwmr_lib_symbol(void *lib, const char *name) {
    void *p = dlsym(lib ? lib : RTLD_DEFAULT, name);
    mwmr_fn f;
    /* POSIX guarantees that a data pointer returned by dlsym can be converted to a function pointer */
    memcpy(&f, &p, sizeof f);
    return f;
}

void *mwmr_lib_data_symbol(void *lib, const char *name) { return dlsym(lib ? lib : RTLD_DEFAULT, name); }

int mwmr_symbol_file(void *address, char *out, size_t outlen) {
    Dl_info info;
    if (!dladdr(address, &info) || !info.dli_fname || !*info.dli_fname) return -1;
    int n = snprintf(out, outlen, "%s", info.dli_fname);
    return (n < 0 || (size_t)n >= outlen) ? -1 : 0;
}

int mwmr_self_path(char *out, size_t outlen) {
    char loaded[4096];
    if (mwmr_symbol_file((void *)&lock_, loaded, sizeof loaded)) return -1;
    return mwmr_real_path(loaded, out, outlen);
}

void mwmr_lock(void) { pthread_mutex_lock(&lock_); }
void mwmr_unlock(void) { pthread_mutex_unlock(&lock_); }

/* The process-wide lock: an abstract Unix socket named after the process (Linux).  Binding a name is atomic,
 * exactly one binder holds it, and it vanishes with its descriptor (at the unlock, or when the process dies):
 * no file is left behind.  Waiters retry every MWMR_LOCK_POLL_NS.  Where no socket can be made, the lock falls
 * back to this binary's own (-1). */
#define MWMR_LOCK_POLL_NS 1000000L
int mwmr_process_lock(void) {
    struct sockaddr_un addr;
    memset(&addr, 0, sizeof addr);
    addr.sun_family = AF_UNIX;
    int len = snprintf(addr.sun_path + 1, sizeof addr.sun_path - 1, "mwmr-fmi-python-start-%ld", (long)getpid());
    socklen_t size = (socklen_t)(offsetof(struct sockaddr_un, sun_path) + 1 + (size_t)len);
    for (;;) {
        int fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
        if (fd < 0) return -1;
        if (bind(fd, (struct sockaddr *)&addr, size) == 0) return fd;
        int err = errno;
        close(fd);
        if (err != EADDRINUSE) return -1;
        struct timespec pause = {0, MWMR_LOCK_POLL_NS};
        nanosleep(&pause, NULL);
    }
}

void mwmr_process_unlock(int token) {
    if (token >= 0) close(token);
}

int mwmr_is_dir(const char *path) {
    struct stat st;
    return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

int mwmr_is_file(const char *path) {
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

int mwmr_same_file(const char *a, const char *b) {
    struct stat sa, sb;
    return stat(a, &sa) == 0 && stat(b, &sb) == 0 && sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

int mwmr_real_path(const char *path, char *out, size_t outlen) {
    char *resolved = realpath(path, NULL);
    if (!resolved) return -1;
    int n = snprintf(out, outlen, "%s", resolved);
    free(resolved);
    return (n < 0 || (size_t)n >= outlen) ? -1 : 0;
}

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
