/* batch_fit.c — the tasks of `wormcrawl fit` (batch.h): the recordings named by files,
 * directories and globs; one task is predict_fit_file of one recording, kept as its table lines;
 * the journal key of a task; the table; the Fig.-2B figure from the table's text. */
#define _POSIX_C_SOURCE 200809L
#include "batch/batch.h"

#include <dirent.h>
#include <glob.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "io/io.h"
#include "plot/plot.h"
#include "wormcrawl.h"

/* ---- inputs ------------------------------------------------------------------------------------ */

static int pl_add(batch_paths *l, const char *s) {
    if (l->n == l->cap) {
        int cap = l->cap ? 2 * l->cap : 64;
        char **nv = realloc(l->v, sizeof(char *) * (size_t)cap);
        if (!nv) return -1;
        l->v = nv;
        l->cap = cap;
    }
    if (!(l->v[l->n] = strdup(s))) return -1;
    l->n++;
    return 0;
}

void batch_paths_free(batch_paths *l) {
    for (int i = 0; i < l->n; i++) free(l->v[i]);
    free(l->v);
    memset(l, 0, sizeof *l);
}

static int cmp_str(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

/* Add a directory's recordings (a reader's extension), recursively, in byte order of names. */
static int add_dir(batch_paths *l, const char *dir, int depth) {
    if (depth > 64) return 0;
    DIR *d = opendir(dir);
    if (!d) return 0;
    batch_paths names = {0};
    struct dirent *e;
    int rc = 0;
    while ((e = readdir(d)))
        if (e->d_name[0] != '.' && pl_add(&names, e->d_name)) rc = -1;
    closedir(d);
    qsort(names.v, (size_t)names.n, sizeof(char *), cmp_str);
    for (int i = 0; i < names.n && rc == 0; i++) {
        size_t len = strlen(dir) + strlen(names.v[i]) + 2;
        char *p = malloc(len);
        if (!p) {
            rc = -1;
            break;
        }
        snprintf(p, len, "%s%s%s", dir, dir[strlen(dir) - 1] == '/' ? "" : "/", names.v[i]);
        struct stat st;
        if (stat(p, &st) == 0) {
            if (S_ISDIR(st.st_mode)) rc = add_dir(l, p, depth + 1);
            else if (S_ISREG(st.st_mode) && io_reader_for_extension(names.v[i])) rc = pl_add(l, p);
        }
        free(p);
    }
    batch_paths_free(&names);
    return rc;
}

static int expand_input(batch_paths *l, const char *in) {
    struct stat st;
    if (stat(in, &st) == 0) {
        if (S_ISDIR(st.st_mode)) return add_dir(l, in, 0);
        return pl_add(l, in);
    }
    if (strpbrk(in, "*?[")) {
        glob_t g;
        memset(&g, 0, sizeof g);
        int rc = glob(in, 0, NULL, &g);
        if (rc == 0) {
            int r = 0;
            for (size_t i = 0; i < g.gl_pathc && r == 0; i++) {
                if (stat(g.gl_pathv[i], &st) == 0 && S_ISDIR(st.st_mode)) r = add_dir(l, g.gl_pathv[i], 0);
                else r = pl_add(l, g.gl_pathv[i]);
            }
            globfree(&g);
            return r;
        }
        globfree(&g);
    }
    return pl_add(l, in); /* missing: becomes an error row */
}

int batch_fit_inputs(const char *const *inputs, int n, batch_paths *out) {
    memset(out, 0, sizeof *out);
    for (int i = 0; i < n; i++)
        if (expand_input(out, inputs[i]) != 0) {
            batch_paths_free(out);
            return WC_ENOMEM;
        }
    return WC_OK;
}

/* ---- tasks ------------------------------------------------------------------------------------- */

uint64_t batch_fit_hash(const char *path, const predict_fit_def *d) {
    char opts[1024];
    snprintf(opts, sizeof opts, "fit %s|%s|%d|%s|%.17g|%d|%d|%d", WORMCRAWL_VERSION, d->read.worm ? d->read.worm : "",
             d->read.max_frames, d->read.eigen_basis ? d->read.eigen_basis : "", d->max_gap_s, (int)d->method,
             d->body_frame, d->robust);
    uint64_t h = batch_hash_str(BATCH_HASH_INIT, opts);
    if (d->distances) h = batch_hash_str(h, "|distances K=7,no slip");
    h = batch_hash_str(h, path);
    if (batch_hash_file(path, &h) != 0) h = batch_hash_str(h, "(unreadable)");
    if (d->read.eigen_basis && batch_hash_file(d->read.eigen_basis, &h) != 0) h = batch_hash_str(h, "(no basis)");
    return h;
}

char *batch_fit_task(const char *path, const predict_fit_def *d, int *failed) {
    predict_fit_row *rows = NULL;
    int nrows = 0;
    char *buf = NULL;
    size_t n = 0;
    *failed = 1;
    FILE *f = open_memstream(&buf, &n);
    if (!f) return NULL;
    if (predict_fit_file(path, d, &rows, &nrows) == WC_OK) {
        predict_fit_csv(path, rows, nrows, d, f);
        *failed = nrows == 0;
        for (int k = 0; k < nrows; k++)
            if (rows[k].err[0]) *failed = 1;
    } else { /* allocation failure */
        io_csv_field(f, path);
        fputs(",,,,,,,,,out of memory", f);
        if (d->robust) fputs(",,", f);
        if (d->distances) fputs(",,", f);
        fputc('\n', f);
    }
    free(rows);
    fclose(f);
    return buf;
}

int batch_fit_table(const predict_fit_def *d, char **texts, const int *ids, int n, int nfiles, int sharded,
                    char **out, size_t *len) {
    FILE *m = open_memstream(out, len);
    if (!m) return WC_ENOMEM;
    if (sharded) fputs("task,", m);
    fputs(predict_fit_header(d), m);
    for (int j = 0; j < n; j++) {
        const char *t = texts[j] ? texts[j] : "out of memory\n";
        while (*t) {
            const char *nl = strchr(t, '\n');
            size_t l = nl ? (size_t)(nl - t) + 1 : strlen(t);
            if (sharded) fprintf(m, "%d/%d,", ids[j], nfiles);
            fwrite(t, 1, l, m);
            t += l;
        }
    }
    return fclose(m) == 0 ? WC_OK : WC_ENOMEM;
}

/* ---- the Fig.-2B figure -------------------------------------------------------------------------- */

/* The column named name in header fields f[nh], or -1. */
static int column(char **f, int nh, const char *name) {
    for (int k = 0; k < nh; k++)
        if (!strcmp(f[k], name)) return k;
    return -1;
}

int batch_fit_distance_plot(const char *table, const char *png, char *err, size_t errlen) {
    const char *p = table;
    char **f = NULL;
    int nh = batch_csv_record(&p, &f);
    int cK = column(f, nh, "K"), cdv = column(f, nh, "diverged"), cb = column(f, nh, "pred_distance_um"),
        c7 = column(f, nh, "pred_distance_K7_um"), cns = column(f, nh, "pred_distance_noslip_um");
    batch_csv_free(f, nh);
    if (cK < 0 || cdv < 0 || cb < 0 || c7 < 0 || cns < 0) {
        snprintf(err, errlen, "%s: the table has no distance columns", png);
        return WC_EARG;
    }
    int need = cK;
    int cols[4] = {cdv, cb, c7, cns};
    for (int k = 0; k < 4; k++)
        if (cols[k] > need) need = cols[k];
    plot_dist_point *pt = NULL;
    int n = 0, nf, rc = WC_OK;
    while ((nf = batch_csv_record(&p, &f)) > 0) {
        if (nf > need && f[cK][0] && f[cb][0]) {
            double best = strtod(f[cb], NULL);
            plot_dist_point q = {strtod(f[cK], NULL), f[c7][0] ? strtod(f[c7], NULL) / best : NAN,
                                 f[cns][0] ? strtod(f[cns], NULL) / best : NAN, atoi(f[cdv])};
            plot_dist_point *g = realloc(pt, sizeof *pt * (size_t)(n + 1));
            if (!g) rc = WC_ENOMEM;
            else (pt = g)[n++] = q;
        }
        batch_csv_free(f, nf);
    }
    io_atomic a;
    char e[1024] = "";
    if (rc != WC_OK) {
        snprintf(err, errlen, "%s: out of memory", png);
    } else if ((rc = io_atomic_open(&a, png, e, sizeof e)) != WC_OK) {
        snprintf(err, errlen, "%s", e);
    } else if (plot_distances_png(pt, n, "distance travelled relative to the best fit", a.f, e, sizeof e) != 0) {
        io_atomic_abort(&a);
        snprintf(err, errlen, "%s", e);
        rc = WC_EWRITE;
    } else if ((rc = io_atomic_commit(&a, e, sizeof e)) != WC_OK) {
        snprintf(err, errlen, "%s", e);
    }
    free(pt);
    return rc;
}
