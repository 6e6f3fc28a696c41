/* scene_grid.c — parameter grids over scene keys: the task list of `wormcrawl sweep` (scene.h).
 * Values are kept as text, exactly as they are applied (scene_set) and written to the table. */
#define _POSIX_C_SOURCE 200809L
#include "scenes/scene.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int parse_num(const char *s, double *v) {
    char *end = NULL;
    errno = 0;
    double d = strtod(s, &end);
    if (!*s || end == s || *end || errno == ERANGE || !isfinite(d)) return -1;
    *v = d;
    return 0;
}

static int parse_count(const char *s, int *n) {
    char *end = NULL;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (!*s || end == s || *end || errno == ERANGE || v < 1 || v > 100000) return -1;
    *n = (int)v;
    return 0;
}

static void dim_free(scene_grid_dim *d) {
    free(d->v);
    d->v = NULL;
    d->nv = 0;
}

static int dim_push(scene_grid_dim *d, const char *s, size_t len) {
    if (len == 0 || len >= SCENE_GRID_VALLEN) return -1;
    char(*nv)[SCENE_GRID_VALLEN] = realloc(d->v, sizeof *d->v * (size_t)(d->nv + 1));
    if (!nv) return -1;
    d->v = nv;
    memcpy(d->v[d->nv], s, len);
    d->v[d->nv][len] = 0;
    d->nv++;
    return 0;
}

/* FROM:TO:N or FROM:TO:Nlog into d. */
static int parse_range(const char *spec, const char *c1, scene_grid_dim *d, char *err, size_t errlen) {
    const char *c2 = strchr(c1 + 1, ':');
    char a[64], b[64], nn[64];
    if (!c2 || strchr(c2 + 1, ':') || (size_t)(c1 - spec) >= sizeof a || (size_t)(c2 - c1 - 1) >= sizeof b ||
        strlen(c2 + 1) >= sizeof nn) {
        snprintf(err, errlen, "%s: '%s': expected FROM:TO:N or FROM:TO:Nlog", d->key, spec);
        return WC_EVALUE;
    }
    snprintf(a, sizeof a, "%.*s", (int)(c1 - spec), spec);
    snprintf(b, sizeof b, "%.*s", (int)(c2 - c1 - 1), c1 + 1);
    snprintf(nn, sizeof nn, "%s", c2 + 1);
    size_t ln = strlen(nn);
    int lg = ln > 3 && strcmp(nn + ln - 3, "log") == 0;
    if (lg) nn[ln - 3] = 0;
    double from, to;
    int n;
    if (parse_num(a, &from) || parse_num(b, &to) || parse_count(nn, &n)) {
        snprintf(err, errlen, "%s: '%s': expected FROM:TO:N or FROM:TO:Nlog with numbers and N >= 1", d->key, spec);
        return WC_EVALUE;
    }
    if (lg && !(from > 0 && to > 0)) {
        snprintf(err, errlen, "%s: '%s': a log range needs FROM, TO > 0", d->key, spec);
        return WC_EVALUE;
    }
    for (int i = 0; i < n; i++) {
        double x;
        if (i == 0 || n == 1) x = from;
        else if (i == n - 1) x = to;
        else if (lg) x = exp(log(from) + (log(to) - log(from)) * i / (n - 1));
        else x = from + (to - from) * i / (n - 1);
        char s[SCENE_GRID_VALLEN];
        snprintf(s, sizeof s, "%.6g", x);
        if (dim_push(d, s, strlen(s))) {
            snprintf(err, errlen, "out of memory");
            return WC_ENOMEM;
        }
    }
    return WC_OK;
}

/* LIST into d (d->key set by the caller). */
static int parse_list(const char *spec, scene_grid_dim *d, char *err, size_t errlen) {
    d->nv = 0;
    const char *c1 = strchr(spec, ':');
    if (c1 && !strchr(spec, ',')) return parse_range(spec, c1, d, err, errlen);
    for (const char *p = spec;;) {
        while (*p == ' ' || *p == '\t') p++;
        const char *e = strchr(p, ',');
        size_t len = e ? (size_t)(e - p) : strlen(p);
        while (len > 0 && (p[len - 1] == ' ' || p[len - 1] == '\t')) len--;
        if (len == 0 || len >= SCENE_GRID_VALLEN) {
            snprintf(err, errlen, "%s: '%s': empty or too long value in the list", d->key, spec);
            return WC_EVALUE;
        }
        if (dim_push(d, p, len)) {
            snprintf(err, errlen, "out of memory");
            return WC_ENOMEM;
        }
        if (!e) break;
        p = e + 1;
    }
    return WC_OK;
}

int scene_grid_find(const scene_grid *g, const char *key) {
    for (int k = 0; k < g->ndims; k++)
        if (strcmp(g->dims[k].key, key) == 0) return k;
    return -1;
}

int scene_grid_set(scene_grid *g, const char *key, const char *list, char *err, size_t errlen) {
    int k = scene_grid_find(g, key);
    if (k < 0) {
        if (g->ndims >= SCENE_GRID_MAX) {
            snprintf(err, errlen, "more than %d swept keys", SCENE_GRID_MAX);
            return WC_EVALUE;
        }
        k = g->ndims++;
        memset(&g->dims[k], 0, sizeof g->dims[k]);
        snprintf(g->dims[k].key, sizeof g->dims[k].key, "%s", key);
    } else {
        dim_free(&g->dims[k]);
    }
    return parse_list(list, &g->dims[k], err, errlen);
}

void scene_grid_drop(scene_grid *g, const char *key) {
    int k = scene_grid_find(g, key);
    if (k < 0) return;
    dim_free(&g->dims[k]);
    memmove(&g->dims[k], &g->dims[k + 1], sizeof g->dims[0] * (size_t)(g->ndims - k - 1));
    g->ndims--;
}

int scene_grid_from_scene(const scene *sc, scene_grid *g, char *err, size_t errlen) {
    for (int k = 0; k < sc->nsweep; k++) {
        char e[512] = "";
        int rc = scene_grid_set(g, sc->sweep[k].key, sc->sweep[k].values, e, sizeof e);
        if (rc) {
            snprintf(err, errlen, "%s: sweep.%s", sc->path[0] ? sc->path : sc->name, e);
            return rc;
        }
    }
    return WC_OK;
}

long scene_grid_tasks(const scene_grid *g, long max) {
    long n = 1;
    for (int k = 0; k < g->ndims; k++) {
        n *= g->dims[k].nv;
        if (n > max) return -1;
    }
    return n;
}

void scene_grid_index(const scene_grid *g, long i, long *idx) {
    long r = i;
    for (int k = g->ndims - 1; k >= 0; k--) {
        idx[k] = r % g->dims[k].nv;
        r /= g->dims[k].nv;
    }
}

static int apply(scene *sc, const char *key, const char *value, char *err, size_t errlen) {
    char a[256];
    snprintf(a, sizeof a, "%.63s=%.39s", key, value);
    return scene_set(sc, a, err, errlen);
}

int scene_grid_task(const scene *base, const scene_grid *g, long i, scene *out, char *err, size_t errlen) {
    *out = *base;
    out->nsweep = 0;
    long idx[SCENE_GRID_MAX];
    scene_grid_index(g, i, idx);
    for (int k = 0; k < g->ndims; k++) {
        int rc = apply(out, g->dims[k].key, g->dims[k].v[idx[k]], err, errlen);
        if (rc) return rc;
    }
    return WC_OK;
}

int scene_grid_check(const scene *base, const scene_grid *g, char *err, size_t errlen) {
    scene *t = malloc(sizeof *t);
    if (!t) {
        snprintf(err, errlen, "out of memory");
        return WC_ENOMEM;
    }
    int rc = WC_OK;
    for (int k = 0; k < g->ndims && rc == WC_OK; k++)
        for (int j = 0; j < g->dims[k].nv && rc == WC_OK; j++) {
            *t = *base;
            rc = apply(t, g->dims[k].key, g->dims[k].v[j], err, errlen);
        }
    free(t);
    return rc;
}

const char *scene_grid_column(const char *key) { return strcmp(key, "drag.ratio") == 0 ? "ratio" : key; }

void scene_grid_free(scene_grid *g) {
    for (int k = 0; k < g->ndims; k++) dim_free(&g->dims[k]);
    g->ndims = 0;
}
