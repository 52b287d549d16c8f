/* mwmr-fmi native FMI layer: the model table one FMU's binary is compiled with.
 *
 * fmus/native.py generates mwmr_model_table.c for each FMU from its final modelDescription.xml (one source: the
 * file hosts read), so the layer checks value references, types, causalities and the GUID before Python sees
 * a call.  Everything
 * here is constant: the layer keeps no table it computes at run time.
 */
#ifndef MWMR_MODEL_H
#define MWMR_MODEL_H

enum mwmr_type { MWMR_REAL, MWMR_INTEGER, MWMR_BOOLEAN, MWMR_STRING };
enum mwmr_causality { MWMR_PARAMETER, MWMR_CALCULATED_PARAMETER, MWMR_INPUT, MWMR_OUTPUT, MWMR_LOCAL,
                      MWMR_INDEPENDENT };
enum mwmr_variability { MWMR_CONSTANT, MWMR_FIXED, MWMR_TUNABLE, MWMR_DISCRETE, MWMR_CONTINUOUS };
enum mwmr_initial { MWMR_INITIAL_NONE, MWMR_EXACT, MWMR_APPROX, MWMR_CALCULATED };

typedef struct {
    unsigned int vr;
    const char *name;
    enum mwmr_type type;
    enum mwmr_causality causality;
    enum mwmr_variability variability;
    enum mwmr_initial initial;
    double start_real;  /* Real start value (inputs: the value before any fmi2SetReal) */
    int start_integer;  /* Integer start value */
} mwmr_var;

typedef struct {
    const char *model_identifier;
    const char *guid;
    const char *package;     /* the FMU's private Python package in resources/ */
    const char *requirements; /* import names the Python code needs, separated by spaces */
    const char *pip_requirements; /* the requirement lines of resources/requirements.txt, separated by spaces */
    int n_vars;
    const mwmr_var *vars;     /* in modelDescription.xml order */
    unsigned int n_vr_index;
    const int *vr_index;      /* value reference -> index in vars, or -1 */
    int n_categories;
    const char *const *categories; /* LogCategories */
    /* the variable indices of the inputs, the Real outputs and the Integer outputs, in vars order */
    int n_inputs, n_real_outputs, n_int_outputs;
    const int *inputs, *real_outputs, *int_outputs;
} mwmr_model;

extern const mwmr_model MWMR_MODEL;

#endif
