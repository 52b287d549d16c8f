/* mwmr-fmi native FMI layer: the Python C-API, bound at run time.
 *
 * The layer is not linked against libpython: it binds the functions it uses (all of them exported functions of
 * CPython's C-API in 3.10 to 3.13, no macro and no structure layout) with dlsym, either from the host process
 * (a Python host: FMPy, libcosimpy, ecospy) or from the libpython it loads itself (a host without Python: the
 * one recorded in resources/mwmr_python.txt at build time, or the one MWMR_FMU_LIBPYTHON names).
 */
#ifndef MWMR_PYTHON_H
#define MWMR_PYTHON_H

#include <stddef.h>
#include <stdint.h>

typedef struct _object PyObj; /* opaque: the layer never looks inside a Python object */
typedef intptr_t mwmr_ssize; /* Py_ssize_t: a signed integer of the size of a pointer */

typedef struct {
    int (*Py_IsInitialized)(void);
    void (*Py_InitializeEx)(int);
    void *(*PyEval_SaveThread)(void);
    int (*PyGILState_Ensure)(void);
    void (*PyGILState_Release)(int);
    void (*Py_IncRef)(PyObj *);
    void (*Py_DecRef)(PyObj *);
    PyObj *(*PyImport_ImportModule)(const char *);
    PyObj *(*PyObject_GetAttrString)(PyObj *, const char *);
    PyObj *(*PyObject_CallObject)(PyObj *, PyObj *);
    PyObj *(*PyObject_CallFunctionObjArgs)(PyObj *, ...);
    PyObj *(*PyObject_Str)(PyObj *);
    int (*PyObject_IsTrue)(PyObj *);
    PyObj *(*PyUnicode_FromString)(const char *);
    const char *(*PyUnicode_AsUTF8AndSize)(PyObj *, mwmr_ssize *);
    PyObj *(*PyFloat_FromDouble)(double);
    double (*PyFloat_AsDouble)(PyObj *);
    PyObj *(*PyLong_FromLong)(long);
    long (*PyLong_AsLong)(PyObj *);
    PyObj *(*PyBool_FromLong)(long);
    PyObj *(*PyList_New)(mwmr_ssize);
    int (*PyList_SetItem)(PyObj *, mwmr_ssize, PyObj *);
    PyObj *(*PyList_GetItem)(PyObj *, mwmr_ssize);
    mwmr_ssize (*PyList_Size)(PyObj *);
    PyObj *(*PyTuple_New)(mwmr_ssize);
    int (*PyTuple_SetItem)(PyObj *, mwmr_ssize, PyObj *);
    PyObj *(*PyTuple_GetItem)(PyObj *, mwmr_ssize);
    mwmr_ssize (*PyTuple_Size)(PyObj *);
    PyObj *(*PyBytes_FromStringAndSize)(const char *, mwmr_ssize);
    int (*PyBytes_AsStringAndSize)(PyObj *, char **, mwmr_ssize *);
    PyObj *(*PyDict_New)(void);
    PyObj *(*PyDict_GetItemString)(PyObj *, const char *);
    PyObj *(*PyErr_Occurred)(void);
    void (*PyErr_Fetch)(PyObj **, PyObj **, PyObj **);
    void (*PyErr_NormalizeException)(PyObj **, PyObj **, PyObj **);
    void (*PyErr_Clear)(void);
    PyObj *None; /* _Py_NoneStruct */
} mwmr_pyapi;

/* The bound API, or NULL when Python could not be had; then why says what to install or set. Thread-safe;
 * the first successful call binds (and, in a host without Python, starts the interpreter: it is never
 * finalised). resources: the FMU's resources folder (for mwmr_python.txt). */
const mwmr_pyapi *mwmr_python(const char *resources, char *why, size_t whylen);
/* True while the interpreter can be used (false once the host's Python has been finalised at exit). */
int mwmr_python_alive(const mwmr_pyapi *api);
/* Whether this layer started the interpreter (a host without Python) or found the host's. */
int mwmr_python_embedded(void);
/* The environment variable that names the libpython to load in a host without Python. */
#define MWMR_LIBPYTHON_ENV "MWMR_FMU_LIBPYTHON"
/* The file in resources/ that records the Python the FMU was built with. */
#define MWMR_PYTHON_RECORD "mwmr_python.txt"

#endif
