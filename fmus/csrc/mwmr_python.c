/* mwmr-fmi native FMI layer: finding or starting a Python interpreter and binding its C-API (mwmr_python.h).
 *
 * Order of the search (the first that works wins), under a guard shared by every mwmr binary of the process:
 * 1. an interpreter already running in the process (a Python host, or one another mwmr FMU started): the FMU
 *    runs in it, as any Python FMU does;
 * 2. a libpython already in the process but not started (a C host that preloaded one): started here;
 * 3. the libpython named by MWMR_FMU_LIBPYTHON, else the one in resources/mwmr_python.txt ("libpython="), loaded
 *    with its symbols global and never unloaded, then started here.
 * Before any Python runs, its version is checked (3.10 to 3.13).  A started interpreter:
 * - has its home set only where that is right: the record's "home=" when the loaded library is the recorded one
 *   and that home exists; else the prefix the library's own location implies (<prefix>/lib/libpython3.X.so with
 *   <prefix>/lib/python3.X/os.py); else Python's own search.  A PYTHONHOME the user set is left as it is;
 * - runs in UTF-8 mode (paths with any characters under any locale) without the user's site folder: it sees its
 *   own site-packages, PYTHONPATH and, when it is the recorded Python, the record's "site=" folders;
 * - has no signal handlers of its own (Py_InitializeEx(0)), releases the GIL at once and is never finalised.
 */
#include "mwmr_python.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mwmr_names.h"
#include "mwmr_platform.h"

static mwmr_pyapi api_;
static int bound_ = 0;

/* Bind every function of api_ from lib (NULL: the global scope); the name of the first missing one, or NULL. */
static const char *bind_all(void *lib) {
#define BIND(name)                                          \
    do {                                                    \
        mwmr_fn f_ = mwmr_lib_symbol(lib, #name);           \
        if (!f_) return #name;                              \
        memcpy(&api_.name, &f_, sizeof api_.name);          \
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
    BIND(PyObject_CallFunctionObjArgs);
    BIND(PyObject_Str);
    BIND(PyObject_IsTrue);
    BIND(PyUnicode_FromString);
    BIND(PyUnicode_DecodeFSDefault);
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
    BIND(PyTuple_GetItem);
    BIND(PyBytes_FromStringAndSize);
    BIND(PyBytes_AsStringAndSize);
    BIND(PyDict_New);
    BIND(PyDict_GetItemString);
    BIND(PyErr_Occurred);
    BIND(PyErr_ExceptionMatches);
    BIND(PyErr_Fetch);
    BIND(PyErr_NormalizeException);
    BIND(PyErr_Clear);
    BIND(PyErr_SetInterrupt);
#undef BIND
    api_.None = (PyObj *)mwmr_lib_data_symbol(lib, "_Py_NoneStruct");
    PyObj **kbi = (PyObj **)mwmr_lib_data_symbol(lib, "PyExc_KeyboardInterrupt");
    if (!api_.None) return "_Py_NoneStruct";
    if (!kbi) return "PyExc_KeyboardInterrupt";
    api_.KeyboardInterrupt = *kbi;
    return NULL;
}

/* The minor version of the library's Python 3 (Py_GetVersion, callable before initialisation), or -1. */
static int minor_version(void *lib, char *version, size_t n) {
    const char *(*get)(void) = NULL;
    mwmr_fn f = mwmr_lib_symbol(lib, "Py_GetVersion");
    memcpy(&get, &f, sizeof get);
    if (!get) return -1;
    const char *v = get();
    int major = 0, minor = -1;
    snprintf(version, n, "%.*s", (int)strcspn(v, " "), v);
    if (sscanf(v, "%d.%d", &major, &minor) != 2 || major != 3) return -1;
    return minor;
}

/* The value of "key=" lines of the record (each match appended to out, separated by '\n'). */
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

/* Whether home holds the standard library of Python 3.minor. */
static int is_home(const char *home, int minor) {
    char os_py[4096 + 32];
    int n = snprintf(os_py, sizeof os_py, "%s/lib/python3.%d/os.py", home, minor);
    return *home && n > 0 && (size_t)n < sizeof os_py && mwmr_is_file(os_py);
}

/* The home of a started interpreter (see the header comment), in home; "" for Python's own search. */
static void choose_home(const char *lib, const char *recorded_lib, const char *recorded_home, int minor, char *home,
                        size_t n) {
    home[0] = '\0';
    if (mwmr_getenv("PYTHONHOME")) return;
    if (*recorded_lib && mwmr_same_file(lib, recorded_lib) && is_home(recorded_home, minor)) {
        snprintf(home, n, "%s", recorded_home);
        return;
    }
    char prefix[4096];
    if (mwmr_real_path(lib, prefix, sizeof prefix)) return;
    /* <prefix>/lib/libpython3.X.so, or <prefix>/lib/<multiarch>/libpython3.X.so (Debian): two or three up */
    for (int up = 1; up <= 3; up++) {
        char *slash = strrchr(prefix, MWMR_PATH_SEP);
        if (!slash) return;
        *slash = '\0';
        if (up >= 2 && is_home(prefix, minor)) {
            snprintf(home, n, "%s", prefix);
            return;
        }
    }
}

/* Add the record's site folders (the packages of the environment the FMU was built in). GIL held. */
static int add_site_dirs(const char *dirs) {
    PyObj *site = api_.PyImport_ImportModule("site");
    PyObj *add = site ? api_.PyObject_GetAttrString(site, "addsitedir") : NULL;
    int rc = add ? 0 : -1;
    for (const char *d = dirs; add && d && *d;) {
        const char *end = strchr(d, '\n');
        char path[4096];
        snprintf(path, sizeof path, "%.*s", (int)(end ? (size_t)(end - d) : strlen(d)), d);
        PyObj *arg = api_.PyUnicode_DecodeFSDefault(path);
        PyObj *r = arg ? api_.PyObject_CallFunctionObjArgs(add, arg, NULL) : NULL;
        if (!r) rc = -1;
        if (r) api_.Py_DecRef(r);
        if (arg) api_.Py_DecRef(arg);
        d = end ? end + 1 : NULL;
    }
    api_.PyErr_Clear();
    if (add) api_.Py_DecRef(add);
    if (site) api_.Py_DecRef(site);
    return rc;
}

/* Set a C int of the interpreter's legacy configuration (read by Py_InitializeEx in 3.10 to 3.13), if present. */
static void set_flag(void *lib, const char *name, int value) {
    int *flag = (int *)mwmr_lib_data_symbol(lib, name);
    if (flag) *flag = value;
}

#define FMU_FAILED(...) (snprintf(why, whylen, __VA_ARGS__), (const mwmr_pyapi *)NULL)

static const mwmr_pyapi *start(const char *resources, const mwmr_model *m, char *why, size_t whylen) {
    char record_path[4096], lib[4096], rec_lib[4096], rec_home[4096], rec_version[64], sites[16384], version[64];
    const char *fmu = m->model_identifier;
    snprintf(record_path, sizeof record_path, "%s%c%s", resources, MWMR_PATH_SEP, MWMR_PYTHON_RECORD);
    char *record = mwmr_read_file(record_path, NULL);
    rec_lib[0] = rec_home[0] = rec_version[0] = sites[0] = '\0';
    if (record) {
        record_value(record, "libpython", rec_lib, sizeof rec_lib, 0);
        record_value(record, "home", rec_home, sizeof rec_home, 0);
        record_value(record, "version", rec_version, sizeof rec_version, 0);
        record_value(record, "site", sites, sizeof sites, 1);
        free(record);
    }
    const char *env = mwmr_getenv(MWMR_LIBPYTHON_ENV);
    int use_env = env && *env;
    void *handle = NULL; /* NULL: the process's global scope */
    mwmr_fn probe = mwmr_lib_symbol(NULL, "Py_IsInitialized");
    if (probe) { /* 1 and 2: a Python in the process already; which library it is */
        if (mwmr_symbol_file((void *)probe, lib, sizeof lib)) snprintf(lib, sizeof lib, "the host's libpython");
    } else {
        if (!use_env && !*rec_lib)
            return FMU_FAILED("%s.fmu: this host has no Python and the FMU names none (%s %s): set %s to the shared "
                              "libpython (3.%d to 3.%d) of a Python that has the packages %s (PYTHONPATH may add "
                              "them)", fmu, record ? "its record resources/" MWMR_PYTHON_RECORD " has no libpython"
                                                   : "resources/" MWMR_PYTHON_RECORD " is missing: extract the whole .fmu",
                              record ? "" : "file", MWMR_LIBPYTHON_ENV, MWMR_PYTHON_MINOR_MIN, MWMR_PYTHON_MINOR_MAX,
                              m->pip_requirements);
        snprintf(lib, sizeof lib, "%s", use_env ? env : rec_lib);
        char err[1024];
        if (!(handle = mwmr_lib_open_global(lib, err, sizeof err)))
            return FMU_FAILED("%s.fmu: this host has no Python and the libpython %s (%s) cannot be loaded: %s; set %s "
                              "to the shared libpython (3.%d to 3.%d) of a Python that has the packages %s (on Debian "
                              "the package libpython3.X; PYTHONPATH may add the packages)", fmu, lib,
                              use_env ? "named by " MWMR_LIBPYTHON_ENV : "the Python the FMU was built with", err,
                              MWMR_LIBPYTHON_ENV, MWMR_PYTHON_MINOR_MIN, MWMR_PYTHON_MINOR_MAX, m->pip_requirements);
    }
    int minor = minor_version(handle, version, sizeof version);
    if (minor < MWMR_PYTHON_MINOR_MIN || minor > MWMR_PYTHON_MINOR_MAX)
        return FMU_FAILED("%s.fmu needs Python 3.%d to 3.%d; %s is Python %s%s", fmu, MWMR_PYTHON_MINOR_MIN,
                          MWMR_PYTHON_MINOR_MAX, lib, minor < 0 ? "of an unknown version" : version,
                          probe ? " (the host's own: run the FMU in a host with a supported Python)"
                                : ": set " MWMR_LIBPYTHON_ENV " to the shared libpython of a supported one");
    const char *missing = bind_all(handle);
    if (missing) return FMU_FAILED("%s.fmu: %s (Python %s) lacks the C-API function %s", fmu, lib, version, missing);
    if (api_.Py_IsInitialized()) return &api_;
    /* 2 and 3: start it */
    char home[4096];
    choose_home(lib, rec_lib, rec_home, minor, home, sizeof home);
    if (*home) mwmr_setenv_default("PYTHONHOME", home);
    set_flag(handle, "Py_UTF8Mode", 1);
    set_flag(handle, "Py_NoUserSiteDirectory", 1);
    if (!*home && !mwmr_getenv("PYTHONHOME"))
        return FMU_FAILED("%s.fmu: the standard library of %s (Python %s) is not where the library's location implies "
                          "(<prefix>/lib/python3.%d beside <prefix>/lib): set PYTHONHOME to that Python's prefix",
                          fmu, lib, version, minor);
    api_.Py_InitializeEx(0);
    if (!api_.Py_IsInitialized()) return FMU_FAILED("%s.fmu: the Python of %s did not start", fmu, lib);
    /* the record's site folders belong to the recorded Python only */
    char rec_minor[16];
    snprintf(rec_minor, sizeof rec_minor, "3.%d.", minor);
    if (*rec_lib && mwmr_same_file(lib, rec_lib) && strncmp(rec_version, rec_minor, strlen(rec_minor)) == 0)
        add_site_dirs(sites);
    api_.PyEval_SaveThread(); /* release the GIL: every call takes it with PyGILState_Ensure */
    return &api_;
}

const mwmr_pyapi *mwmr_python(const char *resources, const mwmr_model *model, char *why, size_t whylen) {
    mwmr_lock();
    const mwmr_pyapi *out = bound_ ? &api_ : NULL;
    if (!out) {
        int guard = mwmr_process_lock();
        out = start(resources, model, why, whylen);
        mwmr_process_unlock(guard);
        if (out) __atomic_store_n(&bound_, 1, __ATOMIC_RELEASE);
    }
    mwmr_unlock();
    return out;
}

const mwmr_pyapi *mwmr_python_bound(void) {
    if (__atomic_load_n(&bound_, __ATOMIC_ACQUIRE)) return &api_;
    mwmr_lock(); /* a copy of this binary loaded again while its instances live: bind the running interpreter */
    if (!bound_ && mwmr_lib_symbol(NULL, "Py_IsInitialized") && !bind_all(NULL) && api_.Py_IsInitialized())
        __atomic_store_n(&bound_, 1, __ATOMIC_RELEASE);
    mwmr_unlock();
    return bound_ ? &api_ : NULL;
}

int mwmr_python_alive(const mwmr_pyapi *api) { return api && api->Py_IsInitialized(); }

char *mwmr_python_error(const mwmr_pyapi *py, int *interrupted) {
    if (interrupted) *interrupted = 0;
    if (!py->PyErr_Occurred()) return NULL;
    if (interrupted) *interrupted = py->PyErr_ExceptionMatches(py->KeyboardInterrupt);
    PyObj *type = NULL, *value = NULL, *tb = NULL;
    py->PyErr_Fetch(&type, &value, &tb);
    py->PyErr_NormalizeException(&type, &value, &tb);
    const char *tname = NULL, *msg = NULL;
    PyObj *name = type ? py->PyObject_GetAttrString(type, "__name__") : NULL;
    PyObj *str = value ? py->PyObject_Str(value) : NULL;
    if (name) tname = py->PyUnicode_AsUTF8AndSize(name, NULL);
    if (str) msg = py->PyUnicode_AsUTF8AndSize(str, NULL);
    py->PyErr_Clear(); /* (a message that is no valid text fails PyUnicode_AsUTF8AndSize) */
    tname = tname ? tname : "Exception";
    msg = msg ? msg : "(a message that cannot be shown)";
    size_t n = strlen(tname) + strlen(msg) + 3;
    char *out = malloc(n);
    if (out) snprintf(out, n, "%s: %s", tname, msg);
    PyObj *objs[] = {name, str, type, value, tb};
    for (int i = 0; i < 5; i++)
        if (objs[i]) py->Py_DecRef(objs[i]);
    return out;
}

void mwmr_python_hand_back_interrupt(const mwmr_pyapi *py) { py->PyErr_SetInterrupt(); }

PyObj *mwmr_python_boot(const mwmr_pyapi *py, const char *resources, const char *file, char *why, size_t whylen) {
    char path[4096];
    snprintf(path, sizeof path, "%s%c%s", resources, MWMR_PATH_SEP, file);
    char *text = mwmr_read_file(path, NULL);
    if (!text) {
        snprintf(why, whylen, "the FMU's start-up code resources/%s cannot be read (an incomplete extraction of the "
                              ".fmu?)", file);
        return NULL;
    }
    PyObj *builtins = py->PyImport_ImportModule("builtins");
    PyObj *exec = builtins ? py->PyObject_GetAttrString(builtins, "exec") : NULL;
    PyObj *globals = py->PyDict_New();
    PyObj *src = py->PyUnicode_FromString(text);
    PyObj *r = exec && globals && src ? py->PyObject_CallFunctionObjArgs(exec, src, globals, NULL) : NULL;
    free(text);
    PyObj *objs[] = {src, exec, builtins, r};
    for (int i = 0; i < 4; i++)
        if (objs[i]) py->Py_DecRef(objs[i]);
    if (!r && globals) {
        py->Py_DecRef(globals);
        globals = NULL;
    }
    if (!globals) snprintf(why, whylen, "the FMU's start-up code resources/%s failed", file);
    return globals;
}
