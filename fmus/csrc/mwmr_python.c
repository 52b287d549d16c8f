/* mwmr-fmi native FMI layer: finding or starting a Python interpreter and binding its C-API (mwmr_python.h).
 *
 * Order of the search (the first that works wins, once per process and library):
 * 1. the host's own interpreter: Py_IsInitialized is in the process's global scope and returns true (a Python
 *    host: the FMU then runs in the host's environment, as any Python FMU does);
 * 2. a libpython already in the process but not started (a C host that preloaded one): started here;
 * 3. the libpython named by MWMR_FMU_LIBPYTHON, else the one in resources/mwmr_python.txt ("libpython=" line),
 *    loaded with its symbols global and never unloaded, then started here; with the recorded library,
 *    PYTHONHOME is set to the "home=" line (only when unset) and the "site=" folders are added as site
 *    directories (so the environment the FMU was built in provides numpy, scipy and osqp); with the variable's,
 *    that Python finds its packages in its own site-packages and PYTHONPATH.
 * A started interpreter has no signal handlers of its own (Py_InitializeEx(0)), releases the GIL at once and
 * is never finalised (the host may unload this library; the interpreter stays).
 */
#include "mwmr_python.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mwmr_platform.h"

static mwmr_pyapi api_;
static int bound_ = 0, embedded_ = 0;

/* Bind every function of api_ from lib (NULL: the global scope); the name of the first missing one, or NULL. */
static const char *bind_all(void *lib) {
#define BIND(name)                                                                  \
    do {                                                                            \
        mwmr_fn f_ = mwmr_lib_symbol(lib, #name);                                   \
        if (!f_) return #name;                                                      \
        memcpy(&api_.name, &f_, sizeof api_.name);                                  \
    } while (0)
    BIND(Py_IsInitialized);
    BIND(Py_InitializeEx);
    BIND(PyEval_SaveThread);
    BIND(PyGILState_Ensure);
    BIND(PyGILState_Release);
    BIND(Py_IncRef);
    BIND(Py_DecRef);
    BIND(PyImport_ImportModule);
    BIND(PyObject_GetAttrString);
    BIND(PyObject_CallObject);
    BIND(PyObject_CallFunctionObjArgs);
    BIND(PyObject_Str);
    BIND(PyObject_IsTrue);
    BIND(PyUnicode_FromString);
    BIND(PyUnicode_AsUTF8AndSize);
    BIND(PyFloat_FromDouble);
    BIND(PyFloat_AsDouble);
    BIND(PyLong_FromLong);
    BIND(PyLong_AsLong);
    BIND(PyBool_FromLong);
    BIND(PyList_New);
    BIND(PyList_SetItem);
    BIND(PyList_GetItem);
    BIND(PyList_Size);
    BIND(PyTuple_New);
    BIND(PyTuple_SetItem);
    BIND(PyTuple_GetItem);
    BIND(PyTuple_Size);
    BIND(PyBytes_FromStringAndSize);
    BIND(PyBytes_AsStringAndSize);
    BIND(PyDict_New);
    BIND(PyDict_GetItemString);
    BIND(PyErr_Occurred);
    BIND(PyErr_Fetch);
    BIND(PyErr_NormalizeException);
    BIND(PyErr_Clear);
#undef BIND
    api_.None = (PyObj *)mwmr_lib_data_symbol(lib, "_Py_NoneStruct");
    return api_.None ? NULL : "_Py_NoneStruct";
}

/* The value of "key=" lines of the record (each match appended to out, separated by '\n'), in place. */
static int record_value(const char *record, const char *key, char *out, size_t outlen, int all) {
    size_t klen = strlen(key), used = 0;
    int found = 0;
    out[0] = '\0';
    for (const char *line = record; line && *line;) {
        const char *end = strchr(line, '\n');
        size_t len = end ? (size_t)(end - line) : strlen(line);
        if (len > klen && strncmp(line, key, klen) == 0 && line[klen] == '=') {
            size_t vlen = len - klen - 1;
            if (vlen && line[klen + vlen] == '\r') vlen--;
            if (used + vlen + 2 > outlen) return -1;
            if (used) out[used++] = '\n';
            memcpy(out + used, line + klen + 1, vlen);
            used += vlen;
            out[used] = '\0';
            found = 1;
            if (!all) break;
        }
        line = end ? end + 1 : NULL;
    }
    return found;
}

/* Run Python statements with the GIL held (the interpreter just started); 0 on success. */
static int add_site_dirs(const char *dirs, char *why, size_t whylen) {
    PyObj *site = api_.PyImport_ImportModule("site");
    if (!site) {
        api_.PyErr_Clear();
        snprintf(why, whylen, "the embedded Python cannot import its standard library module 'site' (is its home "
                              "right? set PYTHONHOME to the folder that holds lib/pythonX.Y)");
        return -1;
    }
    PyObj *add = api_.PyObject_GetAttrString(site, "addsitedir");
    int rc = 0;
    for (const char *d = dirs; add && d && *d;) {
        const char *end = strchr(d, '\n');
        size_t len = end ? (size_t)(end - d) : strlen(d);
        char path[4096];
        if (len < sizeof path) {
            memcpy(path, d, len);
            path[len] = '\0';
            PyObj *arg = api_.PyUnicode_FromString(path);
            PyObj *r = arg ? api_.PyObject_CallFunctionObjArgs(add, arg, NULL) : NULL;
            if (!r) {
                api_.PyErr_Clear();
                rc = -1;
            }
            if (r) api_.Py_DecRef(r);
            if (arg) api_.Py_DecRef(arg);
        }
        d = end ? end + 1 : NULL;
    }
    if (add) api_.Py_DecRef(add);
    api_.Py_DecRef(site);
    if (rc) snprintf(why, whylen, "the embedded Python could not add the site folders of %s", MWMR_PYTHON_RECORD);
    return rc;
}

static const mwmr_pyapi *start(const char *resources, char *why, size_t whylen) {
    /* 1 and 2: a Python already in the process */
    mwmr_fn probe = mwmr_lib_symbol(NULL, "Py_IsInitialized");
    char record_path[4096], lib[4096], home[4096], sites[16384];
    char *record = NULL;
    snprintf(record_path, sizeof record_path, "%s%c%s", resources ? resources : ".", MWMR_PATH_SEP,
             MWMR_PYTHON_RECORD);
    if (probe) {
        const char *missing = bind_all(NULL);
        if (missing) {
            snprintf(why, whylen, "the process has a Python without the C-API function %s", missing);
            return NULL;
        }
        if (api_.Py_IsInitialized()) {
            bound_ = 1;
            return &api_;
        }
    }
    /* 3: a libpython of our own */
    record = mwmr_read_file(record_path, NULL);
    const char *env = mwmr_getenv(MWMR_LIBPYTHON_ENV);
    lib[0] = home[0] = sites[0] = '\0';
    if (record) {
        record_value(record, "libpython", lib, sizeof lib, 0);
        record_value(record, "home", home, sizeof home, 0);
        record_value(record, "site", sites, sizeof sites, 1);
    }
    int use_env = env && *env;
    const char *libpath = use_env ? env : lib;
    if (!probe) {
        if (!*libpath) {
            snprintf(why, whylen, "this host has no Python and %s names no libpython: set %s to the shared "
                                  "libpython (3.10 to 3.13) of an environment with the packages of "
                                  "resources/requirements.txt", record_path, MWMR_LIBPYTHON_ENV);
            free(record);
            return NULL;
        }
        char err[1024];
        void *handle = mwmr_lib_open_global(libpath, err, sizeof err);
        if (!handle) {
            snprintf(why, whylen, "this host has no Python and the libpython %s (%s) cannot be loaded: %s; set %s to "
                                  "the shared libpython (3.10 to 3.13) of an environment with the packages of "
                                  "resources/requirements.txt, or install the Python the FMU was built with",
                     libpath, use_env ? MWMR_LIBPYTHON_ENV : record_path, err, MWMR_LIBPYTHON_ENV);
            free(record);
            return NULL;
        }
        const char *missing = bind_all(handle);
        if (missing) {
            snprintf(why, whylen, "%s is not a libpython of Python 3.10 to 3.13 (no %s)", libpath, missing);
            free(record);
            return NULL;
        }
    }
    if (!api_.Py_IsInitialized()) {
        if (!use_env && *home) mwmr_setenv_default("PYTHONHOME", home);
        api_.Py_InitializeEx(0);
        if (!api_.Py_IsInitialized()) {
            snprintf(why, whylen, "the Python of %s did not start", libpath);
            free(record);
            return NULL;
        }
        embedded_ = 1;
        /* the record's site folders belong to the recorded Python: another one (the variable) finds its packages
         * in its own site-packages and PYTHONPATH */
        int rc = use_env ? 0 : add_site_dirs(sites, why, whylen);
        api_.PyEval_SaveThread(); /* release the GIL: every call takes it with PyGILState_Ensure */
        if (rc) {
            free(record);
            return NULL;
        }
    }
    free(record);
    bound_ = 1;
    return &api_;
}

const mwmr_pyapi *mwmr_python(const char *resources, char *why, size_t whylen) {
    mwmr_lock();
    const mwmr_pyapi *out = bound_ ? &api_ : start(resources, why, whylen);
    mwmr_unlock();
    return out;
}

int mwmr_python_alive(const mwmr_pyapi *api) { return api && api->Py_IsInitialized(); }

int mwmr_python_embedded(void) { return embedded_; }
