/* mwmr-fmi native FMI layer: the few operating-system calls it makes, behind one small interface.
 *
 * mwmr_platform_posix.c implements them for Linux (and other POSIX systems with dlopen); a Windows port
 * implements the same functions with LoadLibrary/GetProcAddress/GetModuleFileName and a critical section.
 */
#ifndef MWMR_PLATFORM_H
#define MWMR_PLATFORM_H

#include <stddef.h>

/* A loaded shared library, opened so that its symbols become visible to later loads (RTLD_GLOBAL) and it
 * stays loaded for the rest of the process (an embedded interpreter must never be unloaded). NULL on failure,
 * with the reason in err (at most errlen bytes). */
void *mwmr_lib_open_global(const char *path, char *err, size_t errlen);
/* The address of symbol name in lib, or NULL. lib NULL: the process's global scope (the host's own symbols
 * and every library loaded globally). Returned as a function pointer type-punned through void (*)(void). */
typedef void (*mwmr_fn)(void);
mwmr_fn mwmr_lib_symbol(void *lib, const char *name);
void *mwmr_lib_data_symbol(void *lib, const char *name);
/* The absolute path of the shared library holding this code (for the fallback to its FMU's resources
 * folder), written to out; 0 on success. */
int mwmr_self_path(char *out, size_t outlen);
/* One process-wide lock guarding the layer's registries and its one-time set-up. */
void mwmr_lock(void);
void mwmr_unlock(void);
/* getenv. */
const char *mwmr_getenv(const char *name);
/* Set an environment variable unless it is set already; 0 on success. */
int mwmr_setenv_default(const char *name, const char *value);
/* The whole content of a file, NUL-terminated, malloc'ed (the caller frees); NULL if it cannot be read. */
char *mwmr_read_file(const char *path, size_t *size);
/* The platform's directory separator and the name of the binaries folder of this build. */
#define MWMR_PATH_SEP '/'
#define MWMR_PLATFORM_FOLDER "linux64"

#endif
