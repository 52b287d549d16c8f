/* mwmr-fmi native FMI layer: the parts every FMI glue shares (mwmr_glue.h). */
#include "mwmr_glue.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mwmr_names.h"
#include "mwmr_platform.h"

/* ---- the process's state and its registries (callers hold its lock) --------------------------------- */
static mwmr_process_state own_ = {MWMR_PROCESS_VERSION, PTHREAD_MUTEX_INITIALIZER, {0, 0, 0}, {0, 0, 0}};
static mwmr_process_state *process_ = NULL; /* (this copy's pointer to it: found again after a reload) */

mwmr_process_state *mwmr_process(void) {
    mwmr_process_state *found = __atomic_load_n(&process_, __ATOMIC_ACQUIRE);
    if (found) return found;
    int token = mwmr_process_lock(); /* one loader at a time in the process, whichever binary */
    char why[1024];
    why[0] = '\0';
    void *lib = mwmr_lib_open_loaded(MWMR_PROCESS_SONAME);
    if (!lib) {
        char self[4096], path[4096 + 64];
        if (mwmr_self_path(self, sizeof self) == 0) {
            char *slash = strrchr(self, MWMR_PATH_SEP);
            if (slash) *slash = '\0';
            snprintf(path, sizeof path, "%s%c%s", self, MWMR_PATH_SEP, MWMR_PROCESS_SONAME);
            lib = mwmr_lib_open_pinned(path, why, sizeof why);
        }
    }
    mwmr_fn fn = lib ? mwmr_lib_symbol(lib, MWMR_PROCESS_SYMBOL) : NULL;
    mwmr_process_state_fn get = NULL;
    memcpy(&get, &fn, sizeof get);
    found = get ? get() : NULL;
    if (!found || found->version != MWMR_PROCESS_VERSION) {
        fprintf(stderr, "%s FMU: the process library %s cannot be used (%s): this binary keeps its own registry "
                        "(a host that unloads it while its instances live will lose them)\n",
                MWMR_MODEL.model_identifier, MWMR_PROCESS_SONAME, *why ? why : "another version, or no such symbol");
        found = &own_;
    }
    __atomic_store_n(&process_, found, __ATOMIC_RELEASE);
    mwmr_process_unlock(token);
    return found;
}

uint64_t mwmr_model_key(const mwmr_model *m) {
    uint64_t h = 1469598103934665603ull; /* FNV-1a, 64 bits */
    for (const unsigned char *p = (const unsigned char *)m->guid; *p; p++) h = (h ^ *p) * 1099511628211ull;
    return h;
}

int mwmr_registry_add(mwmr_registry *r, void *p, uint64_t model) {
    if (r->n == r->cap) {
        size_t cap = r->cap ? 2 * r->cap : 16;
        mwmr_entry *grown = realloc(r->items, cap * sizeof *grown);
        if (!grown) return -1;
        r->items = grown;
        r->cap = cap;
    }
    r->items[r->n].p = p;
    r->items[r->n++].model = model;
    return 0;
}

int mwmr_registry_remove(mwmr_registry *r, void *p, uint64_t model) {
    for (size_t i = 0; i < r->n; i++)
        if (r->items[i].p == p && r->items[i].model == model) {
            r->items[i] = r->items[--r->n];
            if (!r->n) { /* the last one: nothing of the registry stays allocated */
                free(r->items);
                r->items = NULL;
                r->cap = 0;
            }
            return 1;
        }
    return 0;
}

int mwmr_registry_has(const mwmr_registry *r, const void *p, uint64_t model) {
    for (size_t i = 0; p && i < r->n; i++)
        if (r->items[i].p == p && r->items[i].model == model) return 1;
    return 0;
}

/* ---- messages ---------------------------------------------------------------------------------------- */
char *mwmr_vformat(const char *fmt, va_list ap) {
    va_list copy;
    va_copy(copy, ap);
    int n = vsnprintf(NULL, 0, fmt, copy);
    va_end(copy);
    if (n < 0) return NULL;
    char *out = malloc((size_t)n + 1);
    if (out) vsnprintf(out, (size_t)n + 1, fmt, ap);
    return out;
}

char *mwmr_escape_percent(const char *text) {
    size_t n = 0;
    for (const char *p = text; *p; p++) n += (*p == '%') ? 2 : 1;
    char *out = malloc(n + 1), *q = out;
    if (!out) return NULL;
    for (const char *p = text; *p; p++) {
        *q++ = *p;
        if (*p == '%') *q++ = '%';
    }
    *q = '\0';
    return out;
}

/* ---- resource URIs and names ------------------------------------------------------------------------- */
static int hex_digit(char ch) {
    if (ch >= '0' && ch <= '9') return ch - '0';
    if (ch >= 'a' && ch <= 'f') return ch - 'a' + 10;
    if (ch >= 'A' && ch <= 'F') return ch - 'A' + 10;
    return -1;
}

char *mwmr_resources_from_uri(const char *uri, char *why, size_t whylen) {
    const char *p;
    if (!uri) {
        snprintf(why, whylen, "the resource location is NULL");
        return NULL;
    }
    if (strncmp(uri, "file://localhost/", 17) == 0)
        p = uri + 16;
    else if (strncmp(uri, "file:///", 8) == 0)
        p = uri + 7;
    else if (strncmp(uri, "file:/", 6) == 0 && uri[6] != '/')
        p = uri + 5;
    else {
        snprintf(why, whylen, "the resource location '%s' is no file URI of this machine (file:///path, "
                              "file:/path or file://localhost/path; RFC 8089)", uri);
        return NULL;
    }
    const char *bad = strpbrk(p, "?#");
    if (bad) {
        snprintf(why, whylen, "the resource location '%s' has a %s ('%c'): a folder's URI has neither", uri,
                 *bad == '?' ? "query" : "fragment", *bad);
        return NULL;
    }
    size_t n = strlen(p);
    char *out = malloc(n + 1), *q = out;
    if (!out) {
        snprintf(why, whylen, "out of memory");
        return NULL;
    }
    for (size_t i = 0; i < n; i++) {
        if (p[i] != '%') {
            *q++ = p[i];
            continue;
        }
        int hi = i + 1 < n ? hex_digit(p[i + 1]) : -1, lo = i + 2 < n ? hex_digit(p[i + 2]) : -1;
        if (hi < 0 || lo < 0 || (hi == 0 && lo == 0)) {
            snprintf(why, whylen, "the resource location '%s' has the escape '%.3s' at %zu: %s", uri, p + i,
                     (size_t)(p + i - uri), hi < 0 || lo < 0 ? "not two hex digits" : "a NUL byte");
            free(out);
            return NULL;
        }
        *q++ = (char)(hi * 16 + lo);
        i += 2;
    }
    *q = '\0';
    while (q > out + 1 && q[-1] == '/') *--q = '\0';
    if (!mwmr_is_dir(out)) {
        snprintf(why, whylen, "the resource location '%s' names the folder '%s', which does not exist (the FMU "
                              "extracted elsewhere, or removed?)", uri, out);
        free(out);
        return NULL;
    }
    return out;
}

char *mwmr_resources_from_self(void) {
    char path[4096];
    if (mwmr_self_path(path, sizeof path)) return NULL;
    for (int up = 0; up < 3; up++) { /* <fmu>/binaries/<platform>/X.so -> <fmu> */
        char *slash = strrchr(path, MWMR_PATH_SEP);
        if (!slash) return NULL;
        *slash = '\0';
    }
    size_t n = strlen(path) + strlen("/resources") + 1;
    char *out = malloc(n);
    if (out) snprintf(out, n, "%s%cresources", path, MWMR_PATH_SEP);
    if (out && !mwmr_is_dir(out)) {
        free(out);
        return NULL;
    }
    return out;
}

int mwmr_is_utf8(const char *text) {
    const unsigned char *s = (const unsigned char *)text;
    while (*s) {
        int len = *s < 0x80 ? 1 : (*s >> 5) == 0x6 ? 2 : (*s >> 4) == 0xe ? 3 : (*s >> 3) == 0x1e ? 4 : 0;
        if (!len || (len == 2 && *s < 0xc2) || (len == 4 && *s > 0xf4)) return 0;
        unsigned int cp = len == 1 ? *s : *s & (0x7fu >> len);
        for (int k = 1; k < len; k++) {
            if ((s[k] & 0xc0) != 0x80) return 0;
            cp = (cp << 6) | (s[k] & 0x3fu);
        }
        if ((len == 3 && (cp < 0x800 || (cp >= 0xd800 && cp <= 0xdfff))) || (len == 4 && (cp < 0x10000 || cp > 0x10ffff)))
            return 0;
        s += len;
    }
    return 1;
}

int mwmr_continues(double t, double t_next, double h) {
    return fabs(t - t_next) <= MWMR_TIME_TOLERANCE * fmax(h, fabs(t_next) * DBL_EPSILON);
}

/* ---- serialized states ------------------------------------------------------------------------------- */
static size_t caches_size(const mwmr_model *m) {
    return (size_t)m->n_vars * (sizeof(double) + sizeof(int32_t));
}

char *mwmr_state_pack(const mwmr_model *m, const mwmr_glue_fields *f, const double *reals, const int *integers,
                      const char *slave, size_t nslave, size_t *n) {
    mwmr_state_header h;
    memset(&h, 0, sizeof h);
    memcpy(h.magic, MWMR_STATE_MAGIC, sizeof h.magic);
    h.format = MWMR_STATE_FORMAT;
    h.header_size = (uint32_t)sizeof h;
    h.total_size = (uint64_t)(sizeof h + caches_size(m) + nslave);
    snprintf(h.model, sizeof h.model, "%s", m->model_identifier);
    snprintf(h.guid, sizeof h.guid, "%s", m->guid);
    h.n_vars = m->n_vars;
    h.fields = *f;
    char *out = malloc((size_t)h.total_size), *q = out;
    if (!out) return NULL;
    memcpy(q, &h, sizeof h);
    q += sizeof h;
    memcpy(q, reals, (size_t)m->n_vars * sizeof(double));
    q += (size_t)m->n_vars * sizeof(double);
    for (int i = 0; i < m->n_vars; i++, q += sizeof(int32_t)) {
        int32_t v = (int32_t)integers[i];
        memcpy(q, &v, sizeof v);
    }
    memcpy(q, slave, nslave);
    *n = (size_t)h.total_size;
    return out;
}

const char *mwmr_state_check(const mwmr_model *m, const char *in, size_t size, mwmr_state_header *h,
                             const char **slave, size_t *nslave) {
    if (!in) return "the buffer is NULL";
    if (size < sizeof *h) return "it is shorter than the header of a serialized state of this FMU";
    memcpy(h, in, sizeof *h);
    h->model[sizeof h->model - 1] = h->guid[sizeof h->guid - 1] = '\0';
    if (memcmp(h->magic, MWMR_STATE_MAGIC, sizeof h->magic) != 0)
        return "it is not a serialized state of an mwmr FMU (no header)";
    if (h->format != MWMR_STATE_FORMAT || h->header_size != sizeof *h) return "it has another format version";
    if (h->total_size != size) return "its size differs from the size its header records";
    if (strcmp(h->model, m->model_identifier) != 0) return "it is a state of another model";
    if (strcmp(h->guid, m->guid) != 0) return "it is a state of another build of this model (GUID)";
    if (h->n_vars != m->n_vars || size < sizeof *h + caches_size(m)) return "its variable count is not the model's";
    *slave = in + sizeof *h + caches_size(m);
    *nslave = size - sizeof *h - caches_size(m);
    return NULL;
}

void mwmr_state_unpack_caches(const mwmr_model *m, const char *in, double *reals, int *integers) {
    const char *q = in + sizeof(mwmr_state_header);
    memcpy(reals, q, (size_t)m->n_vars * sizeof(double));
    q += (size_t)m->n_vars * sizeof(double);
    for (int i = 0; i < m->n_vars; i++, q += sizeof(int32_t)) {
        int32_t v;
        memcpy(&v, q, sizeof v);
        integers[i] = v;
    }
}
