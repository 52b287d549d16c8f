/* mwmr-fmi native FMI layer: the state one process shares between every mwmr binary in it, kept in a small
 * library of its own (binaries/<platform>/libmwmr_process.so.1 beside each FMU's binary) that is loaded once per
 * process, found by its soname whichever FMU's copy was loaded first, and never unloaded.
 *
 * A host may unload an FMU's binary while its instances live and load it again (ecos does, for its second
 * instance of a model): the registries of the instances and FMU states that a host hands back must survive that,
 * and they must be one per process, not one per extraction folder (a process that runs FMUs from fresh
 * extractions many times keeps no binary of a finished run).  Nothing in this state points into an FMU binary.
 */
#ifndef MWMR_PROCESS_H
#define MWMR_PROCESS_H

#include <pthread.h>
#include <stddef.h>
#include <stdint.h>

/* A set of live pointers (instances, FMU states) that hosts hand back, each with the model it belongs to (a hash
 * of its GUID): every pointer is looked up, and only the binary of that model accepts it. */
typedef struct {
    void *p;
    uint64_t model;
} mwmr_entry;

typedef struct {
    mwmr_entry *items;
    size_t n, cap;
} mwmr_registry;

/* The layout version of mwmr_process_state (the symbol's and the soname's number). */
#define MWMR_PROCESS_VERSION 1

typedef struct {
    uint32_t version;
    pthread_mutex_t lock; /* guards both registries */
    mwmr_registry instances, states;
} mwmr_process_state;

/* Exported by the process library; the only symbol it exports. */
typedef mwmr_process_state *(*mwmr_process_state_fn)(void);
#define MWMR_PROCESS_SYMBOL "mwmr_process_state_v1"

#endif
