/* mwmr-fmi native FMI layer: the FMI 2.0 glue's instance and what its two files (mwmr_fmi2.c: lifecycle, states,
 * steps; mwmr_fmi2_values.c: fmi2Get and fmi2Set) share. */
#ifndef MWMR_FMI2_H
#define MWMR_FMI2_H

#include "fmi2Functions.h"
#include "mwmr_glue.h"
#include "mwmr_model.h"
#include "mwmr_slave.h"

typedef enum {
    S_INSTANTIATED,
    S_INIT_MODE,
    S_STEP_COMPLETE,
    S_STEP_FAILED,
    S_TERMINATED,
    S_ERROR,
    S_N_STATES
} fsm_state;

extern const char *const MWMR_FMI2_STATE_NAMES[S_N_STATES];

#define B(s) (1u << (s))
#define GET_STATES (B(S_INIT_MODE) | B(S_STEP_COMPLETE) | B(S_STEP_FAILED) | B(S_TERMINATED) | B(S_ERROR))
#define SET_STATES (B(S_INSTANTIATED) | B(S_INIT_MODE) | B(S_STEP_COMPLETE))

typedef struct {
    char *name;
    char *resources;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
    int logging_on;
    unsigned int categories_on; /* bit i: MWMR_MODEL.categories[i] enabled */
    fsm_state state;
    mwmr_glue_fields f;
    double *reals;     /* per variable index: inputs (the values set) and outputs (the values computed) */
    int *integers;     /* per variable index: Integer outputs */
    int inputs_dirty;  /* inputs set since they were last handed to the slave */
    int outputs_valid; /* reals/integers hold the outputs of the last computation */
    int warned;        /* a warning was logged during the current call */
    mwmr_slave *slave; /* (nothing here points into the binary: a host may unload and reload it meanwhile) */
} instance;

/* A message to the instance's logger (printf format). */
void mwmr_fmi2_log(instance *c, fmi2Status status, const char *fmt, ...);
/* fmi2Warning for an OK call that logged a warning. */
fmi2Status mwmr_fmi2_done(instance *c, fmi2Status s);
fmi2Status mwmr_fmi2_status(mwmr_status s);
mwmr_phase mwmr_fmi2_phase(fsm_state s, int outputs_valid);
/* The live instance comp in one of the allowed states, or NULL with *refused the status (logged). */
instance *mwmr_fmi2_enter(fmi2Component comp, const char *fn, unsigned int allowed, fmi2Status *refused);
/* fmi2Error naming the first Real output in the cache that is not finite (mwmr_fmi2_values.c). */
fmi2Status mwmr_fmi2_check_outputs(instance *c, const char *fn);

#endif
