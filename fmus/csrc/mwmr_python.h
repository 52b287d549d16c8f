/* mwmr-fmi native FMI layer: the Python C-API, bound at run time (for the in-process binding, mwmr_pyslave.c).
 *
 * The layer is not linked against libpython: it binds the functions it uses (exported functions of CPython's
 * C-API in 3.10 to 3.13, no macro and no structure layout) with dlsym, either from the host process (a Python
 * host: FMPy, libcosimpy, ecospy) or from the libpython it loads itself (a host without Python: the one
 * MWMR_FMU_LIBPYTHON names, else the one recorded in resources/mwmr_python.txt at build time).
 */
#ifndef MWMR_PYTHON_H
#define MWMR_PYTHON_H

#include <stddef.h>
#include <stdint.h>

#include "mwmr_model.h"

typedef struct _object PyObj; /* opaque: the layer never looks inside a Python object */
typedef intptr_t mwmr_ssize; /* Py_ssize_t: a signed integer of the size of a pointer */

/* The oldest and newest Python minor versions (3.x) the layer binds. */
#define MWMR_PYTHON_MINOR_MIN 10
#define MWMR_PYTHON_MINOR_MAX 13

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
    PyObj *(*PyObject_CallFunctionObjArgs)(PyObj *, ...);
    PyObj *(*PyObject_Str)(PyObj *);
    int (*PyObject_IsTrue)(PyObj *);
    PyObj *(*PyUnicode_FromString)(const char *);
    PyObj *(*PyUnicode_DecodeFSDefault)(const char *);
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
    PyObj *(*PyTuple_GetItem)(PyObj *, mwmr_ssize);
    PyObj *(*PyBytes_FromStringAndSize)(const char *, mwmr_ssize);
    int (*PyBytes_AsStringAndSize)(PyObj *, char **, mwmr_ssize *);
    PyObj *(*PyDict_New)(void);
    PyObj *(*PyDict_GetItemString)(PyObj *, const char *);
    PyObj *(*PyErr_Occurred)(void);
    int (*PyErr_ExceptionMatches)(PyObj *);
    void (*PyErr_Fetch)(PyObj **, PyObj **, PyObj **);
    void (*PyErr_NormalizeException)(PyObj **, PyObj **, PyObj **);
    void (*PyErr_Clear)(void);
    void (*PyErr_SetInterrupt)(void);
    PyObj *None;              /* _Py_NoneStruct */
    PyObj *KeyboardInterrupt; /* *PyExc_KeyboardInterrupt */
} mwmr_pyapi;

/* The bound API, or NULL when Python could not be had; then why names the .fmu, the cause and what to install
 * or set.  Thread-safe: starting an interpreter is guarded per process (every mwmr binary in the process shares
 * the guard); a started one is never finalised. */
const mwmr_pyapi *mwmr_python(const char *resources, const mwmr_model *model, char *why, size_t whylen);
/* This binary's binding of the running interpreter (bound now if this copy of the binary was loaded after the
 * interpreter started: a host that unloaded and reloaded it), or NULL when there is none. */
const mwmr_pyapi *mwmr_python_bound(void);
/* True while the interpreter can be used (false once the host's Python has been finalised at exit). */
int mwmr_python_alive(const mwmr_pyapi *api);
/* The pending exception as "Type: message" (malloc'ed; NULL if none), cleared; *interrupted (if given) tells
 * whether it was a KeyboardInterrupt.  GIL held. */
char *mwmr_python_error(const mwmr_pyapi *api, int *interrupted);
/* Hand an interrupt back to the host's interpreter (its SIGINT handler runs at its next Python code; nothing in
 * an interpreter without Python's signal handlers). */
void mwmr_python_hand_back_interrupt(const mwmr_pyapi *api);
/* The globals of resources/<file> executed in a fresh dict (new reference), or NULL with why filled (and the
 * exception pending when the code itself failed). GIL held. */
PyObj *mwmr_python_boot(const mwmr_pyapi *api, const char *resources, const char *file, char *why, size_t whylen);

#endif
