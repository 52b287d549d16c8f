/* mwmr-fmi native FMI layer: what every FMI glue (mwmr_fmi2.c; an FMI 3.0 one later) shares and that knows
 * nothing of the standard's version or of Python: registries of the pointers handed to a host, messages,
 * resource URIs, instance names, communication points and the serialized-state header.
 */
#ifndef MWMR_GLUE_H
#define MWMR_GLUE_H

#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include "mwmr_model.h"
#include "mwmr_process.h"
#include "mwmr_slave.h"

/* A communication point continues the previous one (t_next) when |t - t_next| <= MWMR_TIME_TOLERANCE *
 * max(h, |t_next| * DBL_EPSILON): hosts accumulate time in floating point (ecos: 0.09999999999999999 after
 * ten steps of 0.01) or round it to integer nanoseconds (libcosim), both far inside a millionth of a step. */
#define MWMR_TIME_TOLERANCE 1e-6
/* Messages of one call about individual value references beyond this count are summarised. */
#define MWMR_MAX_VR_MESSAGES 8

/* The state shared by every mwmr binary of the process (mwmr_process.h), loaded once; never NULL (without the
 * process library, a state of this binary's own, said once on stderr).  Its registries, under its lock: */
mwmr_process_state *mwmr_process(void);
int mwmr_registry_add(mwmr_registry *r, void *p, uint64_t model);    /* 0, or -1 out of memory */
int mwmr_registry_remove(mwmr_registry *r, void *p, uint64_t model); /* 1 if it was there */
int mwmr_registry_has(const mwmr_registry *r, const void *p, uint64_t model);
/* The key of a model in the registries (a hash of its GUID: only the binary of that model accepts a pointer). */
uint64_t mwmr_model_key(const mwmr_model *m);

/* printf into a malloc'ed string (NULL out of memory); the caller frees. */
char *mwmr_vformat(const char *fmt, va_list ap);
/* text with every '%' doubled (a host's logger reads the message as a printf format); malloc'ed. */
char *mwmr_escape_percent(const char *text);

/* The resources folder of a resource URI (file:///p, file:/p, file://localhost/p; %XX decoded), malloc'ed; NULL
 * with the reason in why when the URI is no such URI (another scheme or host, a query or fragment, a bad or NUL
 * escape) or the folder does not exist. */
char *mwmr_resources_from_uri(const char *uri, char *why, size_t whylen);
/* The resources folder beside this binary (binaries/<platform>/X.so -> resources), or NULL. */
char *mwmr_resources_from_self(void);
/* Whether text is valid UTF-8. */
int mwmr_is_utf8(const char *text);
/* Whether t continues t_next for a step h (MWMR_TIME_TOLERANCE). */
int mwmr_continues(double t, double t_next, double h);

/* The glue's own fields of an FMU state, saved with the slave's state and written in the serialized header. */
typedef struct {
    int32_t fsm;     /* the glue's state machine state */
    int32_t setup_done, stop_defined, reserved; /* (reserved: 0, the doubles aligned) */
    double start_time, stop_time, t_next, last_time;
} mwmr_glue_fields;

/* A serialized state: this header, the glue's Real and Integer caches, the slave's bytes. */
#define MWMR_STATE_MAGIC "MWMRFMU2"
#define MWMR_STATE_FORMAT 2
typedef struct {
    char magic[8];
    uint32_t format, header_size;
    uint64_t total_size;
    char model[64];
    char guid[64];
    int32_t n_vars, reserved;
    mwmr_glue_fields fields;
} mwmr_state_header;

/* The bytes of a serialized state (malloc'ed, *n its size), or NULL out of memory. */
char *mwmr_state_pack(const mwmr_model *m, const mwmr_glue_fields *f, const double *reals, const int *integers,
                      const char *slave, size_t nslave, size_t *n);
/* Check a serialized state's header against the model; NULL if it is one of this model, else the reason.  On
 * success *h is its header and *slave, *nslave the slave's bytes; the caches are copied into reals/integers
 * (each n_vars long) only by mwmr_state_unpack_caches. */
const char *mwmr_state_check(const mwmr_model *m, const char *in, size_t size, mwmr_state_header *h,
                             const char **slave, size_t *nslave);
void mwmr_state_unpack_caches(const mwmr_model *m, const char *in, double *reals, int *integers);

#endif
