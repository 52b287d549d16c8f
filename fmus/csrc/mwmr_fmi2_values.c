/* mwmr-fmi native FMI layer: fmi2Get* and fmi2Set* of the FMI 2.0 glue (FMI 2.0.4, 2.1.7 and 4.2.4's conditions
 * on which variables may be read and set in which state).  Inputs and computed outputs are served from the glue's
 * caches; parameters, and the outputs previewed in initialisation mode, from the slave (mwmr_slave.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mwmr_fmi2.h"

static const char *TYPE_NAMES[] = {"Real", "Integer", "Boolean", "String"};
static const char *CAUSALITY_NAMES[] = {"parameter", "calculatedParameter", "input", "output", "local",
                                        "independent"};

#define ENTER(fn, allowed)                                      \
    fmi2Status refused_;                                        \
    instance *c = mwmr_fmi2_enter(comp, fn, allowed, &refused_); \
    if (!c) return refused_;

#define CHECK_ARRAYS(fn, vr, nvr, value)                                                                    \
    if (nvr && (!(vr) || !(value))) {                                                                       \
        mwmr_fmi2_log(c, fmi2Error, "%s: %zu value references but a NULL array of %s", fn, nvr,             \
                      !(vr) ? "value references" : "values");                                               \
        return fmi2Error;                                                                                   \
    }

fmi2Status mwmr_fmi2_check_outputs(instance *c, const char *fn) {
    const mwmr_model *m = &MWMR_MODEL;
    for (int i = 0; i < m->n_real_outputs; i++) {
        double v = c->reals[m->real_outputs[i]];
        if (!isfinite(v)) {
            const mwmr_var *var = &m->vars[m->real_outputs[i]];
            mwmr_fmi2_log(c, fmi2Error, "%s: output %s (value reference %u) is %g: the computation left the range "
                                        "of finite numbers (inputs or parameters out of their physical range?)",
                          fn, var->name, var->vr, v);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

/* The variable of vr if it has type t, else NULL with a message (counted in *nbad). */
static const mwmr_var *var_of(instance *c, const char *fn, fmi2ValueReference vr, enum mwmr_type t, int *nbad) {
    const mwmr_model *m = &MWMR_MODEL;
    const mwmr_var *v = (vr < m->n_vr_index && m->vr_index[vr] >= 0) ? &m->vars[m->vr_index[vr]] : NULL;
    if (v && v->type == t) return v;
    if ((*nbad)++ < MWMR_MAX_VR_MESSAGES) {
        if (!v)
            mwmr_fmi2_log(c, fmi2Error, "%s: unknown value reference %u (this FMU has %d variables)", fn, vr,
                          m->n_vars);
        else
            mwmr_fmi2_log(c, fmi2Error, "%s: value reference %u is %s, a %s, not a %s", fn, vr, v->name,
                          TYPE_NAMES[v->type], TYPE_NAMES[t]);
    }
    return NULL;
}

/* Whether v may be read in the current state. 4.2.4's condition 2 allows only outputs (and initial unknowns) in
 * initialisation mode; this layer also answers for inputs and parameters there, whose values are known (the
 * values set, or the start values): OSP libcosim reads every variable in initialisation mode and stops on a
 * refusal. Deliberately lenient, and the only such deviation. */
static int gettable(instance *c, const mwmr_var *v) {
    return c->state != S_INIT_MODE || v->causality == MWMR_OUTPUT || v->causality == MWMR_INPUT ||
           v->causality == MWMR_PARAMETER;
}

/* Whether v may be set in the current state (4.2.4, conditions 1, 3 and 6). One deliberate leniency: inputs are
 * settable in the instantiated state too, as their start values (4.2.4 read literally allows only initial = exact
 * or approx there, and inputs carry no initial attribute; the FMU Compliance Checker and fmusim set inputs there,
 * FMI 3.0 allows it, fmi-standard issue 1629 calls the exclusion accidental). Each such call says so on logAll. */
static int settable(instance *c, const mwmr_var *v, const char **why) {
    if (v->variability == MWMR_CONSTANT || v->causality == MWMR_OUTPUT || v->causality == MWMR_CALCULATED_PARAMETER ||
        v->causality == MWMR_INDEPENDENT) {
        *why = "it is never settable";
        return 0;
    }
    switch (c->state) {
        case S_INSTANTIATED:
            *why = "only inputs and variables with initial = exact or approx are settable before initialisation mode";
            return v->initial == MWMR_EXACT || v->initial == MWMR_APPROX || v->causality == MWMR_INPUT;
        case S_INIT_MODE:
            *why = "only inputs and variables with initial = exact are settable in initialisation mode";
            return v->initial == MWMR_EXACT || v->causality == MWMR_INPUT;
        default:
            *why = "after initialisation only inputs and tunable parameters are settable";
            return v->causality == MWMR_INPUT || (v->causality == MWMR_PARAMETER && v->variability == MWMR_TUNABLE);
    }
}

static void summarise(instance *c, const char *fn, int nbad) {
    if (nbad > MWMR_MAX_VR_MESSAGES)
        mwmr_fmi2_log(c, fmi2Error, "%s: %d more refused value references", fn, nbad - MWMR_MAX_VR_MESSAGES);
}

static size_t type_size(enum mwmr_type t) {
    return t == MWMR_REAL ? sizeof(fmi2Real) : t == MWMR_STRING ? sizeof(fmi2String) : sizeof(fmi2Integer);
}

/* The common part of the four getters: check every reference (invalid ones are named and their values set to
 * a neutral value), serve inputs and computed outputs from the caches, the rest from the slave in one call. */
static fmi2Status get_values(instance *c, const char *fn, enum mwmr_type t, const fmi2ValueReference vr[], size_t nvr,
                             void *value) {
    int nbad = 0;
    size_t npy = 0;
    size_t *pos = nvr ? malloc(nvr * sizeof *pos) : NULL;
    fmi2ValueReference *sub = nvr ? malloc(nvr * sizeof *sub) : NULL;
    char *got = nvr ? malloc(nvr * type_size(t)) : NULL;
    if (nvr && (!pos || !sub || !got)) {
        free(pos), free(sub), free(got);
        return fmi2Error;
    }
    for (size_t i = 0; i < nvr; i++) {
        const mwmr_var *v = var_of(c, fn, vr[i], t, &nbad);
        if (v && !gettable(c, v)) {
            if (nbad++ < MWMR_MAX_VR_MESSAGES)
                mwmr_fmi2_log(c, fmi2Error, "%s: %s (value reference %u, a %s) cannot be read in state %s (4.2.4: "
                                            "only outputs and initial unknowns)", fn, v->name, vr[i],
                              CAUSALITY_NAMES[v->causality], MWMR_FMI2_STATE_NAMES[c->state]);
            v = NULL;
        }
        int idx = v ? MWMR_MODEL.vr_index[vr[i]] : -1;
        int cached = v && (v->causality == MWMR_INPUT || (v->causality == MWMR_OUTPUT && c->outputs_valid &&
                                                           c->state != S_INIT_MODE));
        if (t == MWMR_REAL) {
            if (!v) ((fmi2Real *)value)[i] = NAN;
            else if (cached) ((fmi2Real *)value)[i] = c->reals[idx];
        } else if (t == MWMR_INTEGER) {
            if (!v) ((fmi2Integer *)value)[i] = 0;
            else if (cached) ((fmi2Integer *)value)[i] = c->integers[idx];
        } else if (t == MWMR_BOOLEAN) {
            if (!v) ((fmi2Boolean *)value)[i] = fmi2False;
            cached = 0;
        } else {
            if (!v) ((fmi2String *)value)[i] = "";
            cached = 0;
        }
        if (v && !cached) {
            sub[npy] = vr[i];
            pos[npy++] = i;
        }
    }
    summarise(c, fn, nbad);
    fmi2Status s = fmi2OK;
    if (npy) {
        s = mwmr_fmi2_status((&MWMR_PYTHON_SLAVE)->get_values(c->slave, mwmr_fmi2_phase(c->state, c->outputs_valid), t, sub, npy,
                                                got));
        for (size_t k = 0; s <= fmi2Warning && k < npy; k++) {
            memcpy((char *)value + pos[k] * type_size(t), got + k * type_size(t), type_size(t));
            const mwmr_var *v = &MWMR_MODEL.vars[MWMR_MODEL.vr_index[sub[k]]];
            if (t == MWMR_REAL && v->causality == MWMR_OUTPUT && !isfinite(((fmi2Real *)got)[k])) {
                mwmr_fmi2_log(c, fmi2Error, "%s: output %s (value reference %u) is %g", fn, v->name, v->vr,
                              ((fmi2Real *)got)[k]);
                s = fmi2Error;
            }
        }
    }
    free(pos), free(sub), free(got);
    if (s == fmi2OK && nbad) s = fmi2Error;
    return mwmr_fmi2_done(c, s);
}

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    ENTER("fmi2GetReal", GET_STATES);
    CHECK_ARRAYS("fmi2GetReal", vr, nvr, value);
    /* the hot path: every value cached, each reference valid */
    if (c->outputs_valid && c->state != S_INIT_MODE) {
        const mwmr_model *m = &MWMR_MODEL;
        size_t i = 0;
        for (; i < nvr; i++) {
            int idx = vr[i] < m->n_vr_index ? m->vr_index[vr[i]] : -1;
            if (idx < 0 || m->vars[idx].type != MWMR_REAL ||
                (m->vars[idx].causality != MWMR_OUTPUT && m->vars[idx].causality != MWMR_INPUT))
                break;
            value[i] = c->reals[idx];
        }
        if (i == nvr) return fmi2OK;
    }
    return get_values(c, "fmi2GetReal", MWMR_REAL, vr, nvr, value);
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    ENTER("fmi2GetInteger", GET_STATES);
    CHECK_ARRAYS("fmi2GetInteger", vr, nvr, value);
    return get_values(c, "fmi2GetInteger", MWMR_INTEGER, vr, nvr, value);
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    ENTER("fmi2GetBoolean", GET_STATES);
    CHECK_ARRAYS("fmi2GetBoolean", vr, nvr, value);
    return get_values(c, "fmi2GetBoolean", MWMR_BOOLEAN, vr, nvr, value);
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    ENTER("fmi2GetString", GET_STATES);
    CHECK_ARRAYS("fmi2GetString", vr, nvr, value);
    return get_values(c, "fmi2GetString", MWMR_STRING, vr, nvr, (void *)value);
}

/* Why value i of a set is refused, or NULL. */
static const char *bad_value(const mwmr_var *v, enum mwmr_type t, const void *value, size_t i) {
    /* (a non-finite parameter is the slave's to refuse, naming its range, when initialisation ends) */
    if (t == MWMR_REAL && v->causality == MWMR_INPUT && !isfinite(((const fmi2Real *)value)[i]))
        return "is not a finite number";
    if (t == MWMR_STRING) {
        fmi2String s = ((const fmi2String *)value)[i];
        if (!s) return "is NULL";
        if (!mwmr_is_utf8(s)) return "is not UTF-8 text (FMI 2.0.4, 2.2.3: fmi2String is UTF-8)";
    }
    return NULL;
}

/* The common part of the four setters: check every reference and value; inputs go to the cache (handed to the
 * slave with the next step), parameters to the slave in one call. Valid values are set even when others of the
 * call are refused. */
static fmi2Status set_values(instance *c, const char *fn, enum mwmr_type t, const fmi2ValueReference vr[], size_t nvr,
                             const void *value) {
    int nbad = 0;
    size_t npy = 0;
    const mwmr_var *early = NULL; /* the first input set in the instantiated state (the leniency of settable) */
    int n_early = 0;
    fmi2ValueReference *sub = nvr ? malloc(nvr * sizeof *sub) : NULL;
    char *vals = nvr ? malloc(nvr * type_size(t)) : NULL;
    if (nvr && (!sub || !vals)) {
        free(sub), free(vals);
        return fmi2Error;
    }
    for (size_t i = 0; i < nvr; i++) {
        const mwmr_var *v = var_of(c, fn, vr[i], t, &nbad);
        const char *why = "";
        if (!v) continue;
        if (!settable(c, v, &why)) {
            if (nbad++ < MWMR_MAX_VR_MESSAGES)
                mwmr_fmi2_log(c, fmi2Error, "%s: %s (value reference %u, %s, variability %s) cannot be set in state "
                                            "%s: %s", fn, v->name, vr[i], CAUSALITY_NAMES[v->causality],
                              v->variability == MWMR_FIXED ? "fixed" : v->variability == MWMR_TUNABLE ? "tunable" : "other",
                              MWMR_FMI2_STATE_NAMES[c->state], why);
            continue;
        }
        if ((why = bad_value(v, t, value, i)) != NULL) {
            if (nbad++ < MWMR_MAX_VR_MESSAGES) {
                if (t == MWMR_REAL)
                    mwmr_fmi2_log(c, fmi2Error, "%s: %s %s (value reference %u) refused: %g %s", fn,
                                  CAUSALITY_NAMES[v->causality], v->name, vr[i], ((const fmi2Real *)value)[i], why);
                else
                    mwmr_fmi2_log(c, fmi2Error, "%s: %s %s (value reference %u) refused: the value %s", fn,
                                  CAUSALITY_NAMES[v->causality], v->name, vr[i], why);
            }
            continue;
        }
        if (v->causality == MWMR_INPUT && c->state == S_INSTANTIATED && !n_early++) early = v;
        if (t == MWMR_REAL && v->causality == MWMR_INPUT) {
            c->reals[MWMR_MODEL.vr_index[vr[i]]] = ((const fmi2Real *)value)[i];
            c->inputs_dirty = 1;
            continue;
        }
        sub[npy] = vr[i];
        memcpy(vals + npy++ * type_size(t), (const char *)value + i * type_size(t), type_size(t));
    }
    summarise(c, fn, nbad);
    if (early)
        mwmr_fmi2_log(c, fmi2OK, "%s: input %s%s set in the instantiated state: taken as start value (a leniency: "
                                 "FMI 2.0.4 section 4.2.4 allows setting inputs from initialisation mode on)", fn,
                      early->name, n_early > 1 ? " and the other inputs of the call" : "");
    fmi2Status s = fmi2OK;
    if (npy)
        s = mwmr_fmi2_status((&MWMR_PYTHON_SLAVE)->set_values(c->slave, mwmr_fmi2_phase(c->state, c->outputs_valid), t, sub, npy,
                                                vals));
    free(sub), free(vals);
    if (s == fmi2OK && nbad) s = fmi2Error;
    return mwmr_fmi2_done(c, s);
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    ENTER("fmi2SetReal", SET_STATES);
    CHECK_ARRAYS("fmi2SetReal", vr, nvr, value);
    /* the hot path: inputs only, each finite */
    if (c->state == S_STEP_COMPLETE) {
        const mwmr_model *m = &MWMR_MODEL;
        size_t i = 0;
        for (; i < nvr; i++) {
            int idx = vr[i] < m->n_vr_index ? m->vr_index[vr[i]] : -1;
            if (idx < 0 || m->vars[idx].causality != MWMR_INPUT || m->vars[idx].type != MWMR_REAL ||
                !isfinite(value[i]))
                break;
        }
        if (i == nvr) {
            for (i = 0; i < nvr; i++) c->reals[m->vr_index[vr[i]]] = value[i];
            c->inputs_dirty = c->inputs_dirty || nvr > 0;
            return fmi2OK;
        }
    }
    return set_values(c, "fmi2SetReal", MWMR_REAL, vr, nvr, value);
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    ENTER("fmi2SetInteger", SET_STATES);
    CHECK_ARRAYS("fmi2SetInteger", vr, nvr, value);
    return set_values(c, "fmi2SetInteger", MWMR_INTEGER, vr, nvr, value);
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    ENTER("fmi2SetBoolean", SET_STATES);
    CHECK_ARRAYS("fmi2SetBoolean", vr, nvr, value);
    return set_values(c, "fmi2SetBoolean", MWMR_BOOLEAN, vr, nvr, value);
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    ENTER("fmi2SetString", SET_STATES);
    CHECK_ARRAYS("fmi2SetString", vr, nvr, value);
    return set_values(c, "fmi2SetString", MWMR_STRING, vr, nvr, (const void *)value);
}
