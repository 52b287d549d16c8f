/* mwmr-fmi native FMI layer: the one slave interface every FMI glue drives and every binding implements.
 *
 *     FMI 2.0 glue (mwmr_fmi2.c) --+                      +--> Python binding (mwmr_pyslave.c): the FMU's
 *     FMI 3.0 glue (a later one) ---+--> mwmr_slave_ops ---+    Python slave in this process
 *                                                          +--> worker binding (a later one): the same slave in
 *                                                               a child process
 *
 * The glue owns the lifecycle and every check of the standard (state machine, value references, types,
 * causalities, finite values, communication points, FMU-state headers): an operation is called only when the
 * standard allows the FMI call that makes it, with arguments already checked, and the glue says the phase of
 * each call.  A binding keeps no lifecycle of its own; it moves values and runs the slave.
 *
 * One error convention: every operation that can fail returns an mwmr_status; MWMR_ERROR (or MWMR_DISCARD, a
 * step refused before anything was integrated) has been explained through the log function given to create
 * before it returns, naming the cause.  MWMR_INTERRUPTED is MWMR_ERROR caused by an interrupt of the host (a
 * KeyboardInterrupt in the host's Python): the glue fails the call, the binding has handed the interrupt back.
 *
 * Values cross the interface in arrays indexed by the model table's variable index (mwmr_model.h): the glue's
 * caches of every Real and Integer variable.  step and initialise read the inputs from them and write the
 * outputs into them; nothing else is touched.
 */
#ifndef MWMR_SLAVE_H
#define MWMR_SLAVE_H

#include <stddef.h>

#include "mwmr_model.h"

typedef enum { MWMR_OK = 0, MWMR_WARNING = 1, MWMR_DISCARD = 2, MWMR_ERROR = 3, MWMR_INTERRUPTED = 4 } mwmr_status;

/* The phase of the instance when the glue makes the call (the FMI state it is in, or enters). */
typedef enum {
    MWMR_PHASE_INSTANTIATED = 0, /* before initialisation mode */
    MWMR_PHASE_INIT = 1,         /* initialisation mode: outputs are the preview from the parameters set so far */
    MWMR_PHASE_STEPPING = 2,     /* initialised: the slave has its computation state */
    MWMR_PHASE_TERMINATED = 3
} mwmr_phase;

/* Where a binding sends its messages (the glue implements it): the sink given to create, the status, the FMI log
 * category (NULL: the status's own), the text.  A function of the binary, not a pointer the slave keeps: a host
 * may unload the binary while an instance lives and load it again, so a slave keeps nothing that points into the
 * binary (its tables and functions are those of the copy each call comes through). */
void mwmr_slave_log(void *sink, mwmr_status status, const char *category, const char *message);

typedef struct mwmr_slave mwmr_slave;             /* one instance of a binding */
typedef struct mwmr_slave_state mwmr_slave_state; /* a saved state of a slave (the binding's) */

/* What the glue hands to create. */
typedef struct {
    const mwmr_model *model;
    const char *resources;     /* the FMU's resources folder (decoded from the resource URI), UTF-8 or bytes */
    const char *instance_name; /* checked UTF-8 by the glue */
    int visible;
    void *sink; /* for mwmr_slave_log */
} mwmr_slave_args;

typedef struct {
    const char *binding; /* for messages: "in-process Python", ... */
    /* A new slave with its parameters at their start values, or NULL (logged). */
    mwmr_slave *(*create)(const mwmr_slave_args *args);
    /* Set parameters (never inputs: they live in the glue's cache and go with initialise and step). */
    mwmr_status (*set_values)(mwmr_slave *s, mwmr_phase phase, enum mwmr_type type, const unsigned int vr[],
                              size_t n, const void *values);
    /* Get parameters, or (phase MWMR_PHASE_INIT) outputs previewed from the parameters set so far.  Strings are
     * the binding's copies, valid until its next get_values of strings or its free. */
    mwmr_status (*get_values)(mwmr_slave *s, mwmr_phase phase, enum mwmr_type type, const unsigned int vr[],
                              size_t n, void *values);
    /* End of initialisation: validate the parameters, make the computation state at start_time, write the
     * initial outputs. */
    mwmr_status (*initialise)(mwmr_slave *s, double start_time, double reals[], int integers[]);
    /* One communication step from t to t + h with the inputs of reals[] (inputs_changed 0: as in the previous
     * step), outputs written into reals[] and integers[]; MWMR_DISCARD: refused, nothing integrated. */
    mwmr_status (*step)(mwmr_slave *s, double t, double h, int inputs_changed, double reals[], int integers[]);
    /* A copy of the slave's whole state (parameters and computation state); restored by set_state into a slave
     * whose phase becomes `phase` (the glue restores its own caches and fields). */
    mwmr_status (*get_state)(mwmr_slave *s, mwmr_phase phase, mwmr_slave_state **out);
    mwmr_status (*set_state)(mwmr_slave *s, mwmr_phase phase, const mwmr_slave_state *state);
    /* A state as bytes (malloc'ed, the caller frees) and back; a foreign or damaged one is refused (logged). */
    mwmr_status (*serialize_state)(mwmr_slave *s, const mwmr_slave_state *state, char **bytes, size_t *n);
    mwmr_status (*deserialize_state)(mwmr_slave *s, const char *bytes, size_t n, mwmr_slave_state **out);
    void (*free_state)(mwmr_slave_state *state);
    /* Back to the state create made (parameters at their start values). */
    mwmr_status (*reset)(mwmr_slave *s);
    void (*free)(mwmr_slave *s);
} mwmr_slave_ops;

/* The bindings of this build. */
extern const mwmr_slave_ops MWMR_PYTHON_SLAVE; /* mwmr_pyslave.c */

#endif
