/* mwmr-fmi native FMI layer: the operating-system calls it makes, behind one small interface.
 *
 * mwmr_platform_posix.c implements them for Linux (and other POSIX systems with dlopen); a Windows port
 * implements the same functions with LoadLibrary/GetProcAddress/GetModuleFileName and a critical section.
 * The names shared with the Python side (the platform folder, the record's file name, the variables) are
 * generated from it into mwmr_names.h (fmus/native.py).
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
/* The library already loaded in the process under this soname (whichever path it came from), or NULL. */
void *mwmr_lib_open_loaded(const char *soname);
/* A library loaded from path and kept for the rest of the process (never unloaded); NULL with the reason. */
void *mwmr_lib_open_pinned(const char *path, char *err, size_t errlen);
mwmr_fn mwmr_lib_symbol(void *lib, const char *name);
void *mwmr_lib_data_symbol(void *lib, const char *name);
/* The file of the shared library that holds address (as it was loaded), written to out; 0 on success. */
int mwmr_symbol_file(void *address, char *out, size_t outlen);
/* The absolute path of the shared library holding this code (for the fallback to its FMU's resources
 * folder), written to out; 0 on success. */
int mwmr_self_path(char *out, size_t outlen);
/* A lock guarding this binary's registries. */
void mwmr_lock(void);
void mwmr_unlock(void);
/* A lock shared by every mwmr binary of the process (each FMU's binary is another copy of this code, with
 * its own statics): held while an interpreter is found or started.  Returns a token for the unlock. */
int mwmr_process_lock(void);
void mwmr_process_unlock(int token);
/* getenv. */
const char *mwmr_getenv(const char *name);
/* Set an environment variable unless it is set already; 0 on success. */
int mwmr_setenv_default(const char *name, const char *value);
/* The whole content of a file, NUL-terminated, malloc'ed (the caller frees); NULL if it cannot be read. */
char *mwmr_read_file(const char *path, size_t *size);
/* Whether path is a folder / a regular file; whether a and b are the same file; the canonical path. */
int mwmr_is_dir(const char *path);
int mwmr_is_file(const char *path);
int mwmr_same_file(const char *a, const char *b);
int mwmr_real_path(const char *path, char *out, size_t outlen);
#define MWMR_PATH_SEP '/'

#endif
