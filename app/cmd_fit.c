/* cmd_fit.c — `wormcrawl fit`: the best-fit drag ratio K (linear RFT) of many recordings,
 * files in parallel (OpenMP), one table row per recording and worm, a per-strain summary. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

#include <dirent.h>
#include <glob.h>
#include <sys/stat.h>

#include <omp.h>

#include "batch/batch.h"
#include "cli_util.h"
#include "commands.h"
#include "plot/plot.h"

#define CMD "fit"

typedef struct fit_opts {
    cli_rft_opts r;
    const char *out, *stable, *plot, *dplot;
    int jobs, robust, resume, verbose;
    batch_shard shard;
} fit_opts;

#define F(m) offsetof(fit_opts, m)
static const cli_opt k_opts[] = {
    {"--output", "-o", "FILE", CLI_STR, F(out), .flags = CLI_NONEMPTY, .expect = "file name",
     .help = "the table (required); '-' = stdout (the summary then goes to\nstderr)"},
    {"--jobs", "-j", "N", CLI_INT, F(jobs), 1, 4096, .expect = "a number of threads >= 1",
     .help = "files fitted at once (default: number of cores)"},
    CLI_ROW_FIT_METHOD(F(r)),
    {"--estimator", NULL, "E", CLI_CHOICE, F(robust), .choices = "reference|robust",
     .help = "reference (default: K of the reference objective) or robust:\n"
             "also fit K on skeletons smoothed along the body and in time\n"
             "(Savitzky-Golay, 9 points x 9 frames, quadratic), which tracking\n"
             "noise biases far less; written as K_robust, diverged_robust"},
    CLI_ROW_MAX_GAP(F(r), "a gap without skeletons longer than S seconds splits a\n"
                          "recording into separately fitted segments (default 1)"),
    CLI_ROW_MAX_FRAMES(F(r)),
    CLI_ROW_MAX_MEMORY(F(r)),
    CLI_ROW_FRAMES(F(r), "use only the first N frames (time points) of each file"),
    CLI_ROW_WORM(F(r), "fit only this worm of each file"),
    CLI_ROW_BODY_FRAME(F(r), "integrate the predicted path in the body frame"),
    CLI_ROW_LAB_FRAME(F(r), "integrate it frame by frame in the lab frame\n"
                            "(default: body frame for posture-only input, else lab frame)"),
    CLI_ROW_BASIS(F(r), "eigenworm basis .mat for eigenworm input"),
    {"--shard", NULL, "K/N", CLI_CALL, F(shard), .fn = batch_shard_opt,
     .help = "fit only files i (0-based, in input order) with i mod N ==\n"
             "K mod N (K in 0..N: 0- and 1-based numbering both work); the\n"
             "table then starts with a column task = \"i/T\" for 'wormcrawl\n"
             "merge'. --shard slurm = $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT"},
    {"--resume", NULL, NULL, CLI_FLAG, F(resume),
     .help = "skip files already fitted in TABLE.csv.done (the journal every\n"
             "run appends to; keyed by a hash of the file's bytes, its name\n"
             "and the options), e.g. after a killed run"},
    {"--strain-table", NULL, "FILE", CLI_STR, F(stable), .flags = CLI_NONEMPTY, .expect = "file name",
     .help = "write the per-strain summary as CSV (strain, n, median_K, K_25,\n"
             "K_75, percent_diverged, failed), as the paper's Table S1"},
    {"--plot", NULL, "FILE.png", CLI_STR, F(plot), .flags = CLI_NONEMPTY, .expect = "file name",
     .help = "Fig.-3A-style plot: strains ordered by median K, 25-75 % bars"},
    {"--plot-distances", NULL, "F.png", CLI_STR, F(dplot), .flags = CLI_NONEMPTY, .expect = "file name",
     .help = "Fig.-2B-style plot: per recording, the distance travelled\n"
             "predicted at K = 7 and at no slip (K = 1e6) over that at the\n"
             "best-fit K; adds columns pred_distance_K7_um,\n"
             "pred_distance_noslip_um to the table"},
    {"--verbose", "-v", NULL, CLI_FLAG, F(verbose), .help = "report on stderr how many files were fitted and resumed"},
};
#undef F

static const cli_cmd k_cmd = {
    CMD, "usage: wormcrawl fit INPUT... -o TABLE.csv [options]",
    "Fit the drag ratio K of linear resistive force theory to each recording (each worm of\n"
    "each file), files in parallel. An INPUT is a file (always used: a file that is not a\n"
    "recording gets an error row), a directory (searched recursively, in name order, for\n"
    ".wcon .zip .mat .hdf5 .h5 .csv .npy .json files; hidden entries and other files are\n"
    "skipped) or a quoted glob pattern such as 'data/*.wcon' (expanded in name order).\n"
    "TABLE.csv gets one row per recording and worm, in input order, with columns\n"
    "  file,worm,strain,frames,K,diverged,fit_error,obs_distance_um,pred_distance_um,error\n"
    "(diverged: 1 when no slip fits best; error: empty, or why that file failed), plus\n"
    "K_robust,diverged_robust with --estimator robust. A summary per strain (n, median K and\n"
    "its 25-75 % range over the non-diverged fits, % diverged) is printed on stdout.\n",
    k_opts, CLI_NOPTS(k_opts),
    "Progress is shown on stderr when it is a terminal. The table is written atomically.\n"
    "Exit status: 0 all fitted, 1 some file failed (its row says why; the table is still\n"
    "written) or the table could not be written, 2 bad usage.\n",
    1, -1, "missing FILE arguments", NULL};

typedef struct fit_row {
    char worm[64];
    char strain[128];
    int frames;
    double K, fit_error, obs, pred;
    int diverged;
    double K_robust;
    int diverged_robust;
    double d_k7, d_noslip; /* predicted distance (um) at K = 7 and at no slip (--plot-distances) */
    char err[512]; /* "" = ok */
} fit_row;

typedef struct file_result {
    fit_row *rows;
    int nrows;
} file_result;

static fit_row *add_row(file_result *fr) {
    fit_row *n = realloc(fr->rows, sizeof(fit_row) * (size_t)(fr->nrows + 1));
    if (!n) return NULL;
    fr->rows = n;
    fit_row *r = &fr->rows[fr->nrows++];
    memset(r, 0, sizeof *r);
    r->K = r->fit_error = r->obs = r->pred = r->K_robust = r->d_k7 = r->d_noslip = NAN;
    return r;
}

static void one_line(char *s) {
    for (; *s; s++)
        if (*s == '\n' || *s == '\r') *s = ' ';
}

/* Fit every worm of one file. Never fails as a whole: problems become error rows. */
/* Distance (um) of the path predicted for tr at a fixed drag ratio K; NaN on failure. */
static double distance_at(const rft_track *tr, const rft_predict_def *fitdef, int posture_only, double K) {
    rft_predict_def d = *fitdef;
    d.fit_ratio = 0;
    d.ratio = K;
    rft_prediction p;
    memset(&p, 0, sizeof p);
    char e[64];
    double v = rft_predict(tr, &d, posture_only, &p, e, sizeof e) == WC_OK ? p.pred_distance_um : NAN;
    rft_prediction_free(&p);
    return v;
}

/* Fit every worm of one file. Never fails as a whole: problems become error rows. dist = 1:
 * also the distances at K = 7 and at no slip (Fig. 2B). */
static void fit_file(const char *path, const cli_rft_opts *o, int robust, int dist, file_result *fr) {
    io_recording rec;
    char err[512] = "";
    int rc;
    memset(&rec, 0, sizeof rec);
    rc = cli_read(path, o, &rec, err, sizeof err); /* io serialises HDF5 / matio itself */
    if (rc != WC_OK || rec.nworms < 1) {
        fit_row *r = add_row(fr);
        if (r) {
            snprintf(r->worm, sizeof r->worm, "%s", o->worm ? o->worm : "");
            if (rc == WC_OK) snprintf(err, sizeof err, "%s: no worms in the file", path);
            snprintf(r->err, sizeof r->err, "%s", err[0] ? err : "cannot read the file");
            one_line(r->err);
        }
        io_recording_free(&rec);
        return;
    }
    for (int i = 0; i < rec.nworms; i++) {
        const io_worm *w = &rec.worms[i];
        fit_row *r = add_row(fr);
        if (!r) break;
        snprintf(r->worm, sizeof r->worm, "%s", w->id);
        snprintf(r->strain, sizeof r->strain, "%s", rec.strain);
        rft_track tr;
        if (cli_worm_track(path, w, o, &tr, r->err, sizeof r->err) != 0) {
            one_line(r->err);
            continue;
        }
        rft_predict_def d = rft_predict_default_def();
        d.model = RFT_MODEL_LINEAR;
        d.fit_ratio = 1;
        d.fit_phi = 0;
        d.fit.method = (rft_fit_method)o->method;
        d.body_frame = o->body_frame;
        rft_prediction p;
        memset(&p, 0, sizeof p);
        char rerr[400] = "";
        if (rft_predict(&tr, &d, w->posture_only, &p, rerr, sizeof rerr) != WC_OK) {
            snprintf(r->err, sizeof r->err, "%s: worm %s: %s", path, w->id,
                     rerr[0] ? rerr : "prediction failed");
            one_line(r->err);
        } else {
            r->frames = p.nrows;
            r->K = p.ratio;
            r->diverged = p.diverged;
            r->fit_error = p.fit_error;
            r->obs = w->posture_only ? NAN : p.obs_distance_um;
            r->pred = p.pred_distance_um;
            if (dist) {
                r->d_k7 = distance_at(&tr, &d, w->posture_only, 7.0);
                r->d_noslip = distance_at(&tr, &d, w->posture_only, d.fit.kmax); /* K = 1e6 */
            }
            if (robust) {
                rft_fit_result rr;
                if (rft_fit_linear_robust(&tr, NULL, &d.fit, &rr) == WC_OK) {
                    r->K_robust = rr.value;
                    r->diverged_robust = rr.diverged;
                } else {
                    snprintf(r->err, sizeof r->err, "%s: worm %s: the robust fit failed", path, w->id);
                }
            }
        }
        rft_prediction_free(&p);
        rft_track_free(&tr);
    }
    io_recording_free(&rec);
}


/* The rows of one file as CSV text (malloc'd, every row ends in "\n"). */
static char *render_rows(const char *path, const file_result *fr, int robust, int dist) {
    char *buf = NULL;
    size_t n = 0;
    FILE *f = open_memstream(&buf, &n);
    if (!f) return NULL;
    for (int k = 0; k < fr->nrows; k++) {
        const fit_row *r = &fr->rows[k];
        int ok = r->err[0] == 0;
        cli_csv_field(f, path);
        fputc(',', f);
        cli_csv_field(f, r->worm);
        fputc(',', f);
        cli_csv_field(f, r->strain);
        fputc(',', f);
        if (ok) fprintf(f, "%d", r->frames);
        fputc(',', f);
        cli_csv_num(f, r->K);
        fputc(',', f);
        if (ok) fprintf(f, "%d", r->diverged);
        fputc(',', f);
        cli_csv_num(f, r->fit_error);
        fputc(',', f);
        cli_csv_num(f, r->obs);
        fputc(',', f);
        cli_csv_num(f, r->pred);
        fputc(',', f);
        cli_csv_field(f, r->err);
        if (robust) {
            fputc(',', f);
            cli_csv_num(f, r->K_robust);
            fputc(',', f);
            if (ok) fprintf(f, "%d", r->diverged_robust);
        }
        if (dist) {
            fputc(',', f);
            cli_csv_num(f, r->d_k7);
            fputc(',', f);
            cli_csv_num(f, r->d_noslip);
        }
        fputc('\n', f);
    }
    if (fr->nrows == 0) { /* allocation failure */
        cli_csv_field(f, path);
        fputs(",,,,,,,,,out of memory", f);
        if (robust) fputs(",,", f);
        if (dist) fputs(",,", f);
        fputc('\n', f);
    }
    fclose(f);
    return buf;
}

/* ---- inputs ------------------------------------------------------------------------------- */

typedef struct path_list {
    char **v;
    int n, cap;
} path_list;

static int pl_add(path_list *l, const char *s) {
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

static void pl_free(path_list *l) {
    for (int i = 0; i < l->n; i++) free(l->v[i]);
    free(l->v);
    memset(l, 0, sizeof *l);
}

static int recording_name(const char *name) {
    static const char *ext[] = {".wcon", ".zip", ".mat", ".hdf5", ".h5", ".csv", ".npy", ".json", NULL};
    size_t n = strlen(name);
    for (const char **e = ext; *e; e++) {
        size_t m = strlen(*e);
        if (n > m && strcasecmp(name + n - m, *e) == 0) return 1;
    }
    return 0;
}

static int cmp_str(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

/* Add a directory's recordings, recursively, in byte order of names. */
static int add_dir(path_list *l, const char *dir, int depth) {
    if (depth > 64) return 0;
    DIR *d = opendir(dir);
    if (!d) return 0;
    path_list names = {0};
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
            else if (S_ISREG(st.st_mode) && recording_name(names.v[i])) rc = pl_add(l, p);
        }
        free(p);
    }
    pl_free(&names);
    return rc;
}

static int expand_input(path_list *l, const char *in) {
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

static uint64_t task_hash(const char *path, const cli_rft_opts *o, int robust, int dist) {
    char opts[1024];
    snprintf(opts, sizeof opts, "fit %s|%s|%d|%s|%.17g|%d|%d|%d", WORMCRAWL_VERSION, o->worm ? o->worm : "",
             o->max_frames, o->basis ? o->basis : "", o->max_gap_s, (int)o->method, o->body_frame, robust);
    uint64_t h = batch_hash_str(BATCH_HASH_INIT, opts);
    if (dist) h = batch_hash_str(h, "|distances K=7,no slip");
    h = batch_hash_str(h, path);
    if (batch_hash_file(path, &h) != 0) h = batch_hash_str(h, "(unreadable)");
    if (o->basis && batch_hash_file(o->basis, &h) != 0) h = batch_hash_str(h, "(no basis)");
    return h;
}

/* The Fig.-2B plot from the table's text: one point per fitted row (columns K, diverged,
 * pred_distance_um, pred_distance_K7_um, pred_distance_noslip_um). 0 or -1 (reported). */
static int distance_plot(const char *tab, const char *png) {
    const char *p = tab;
    char **f = NULL;
    int nh = batch_csv_record(&p, &f);
    int cK = -1, cdv = -1, cb = -1, c7 = -1, cns = -1;
    for (int k = 0; k < nh; k++) {
        if (!strcmp(f[k], "K")) cK = k;
        else if (!strcmp(f[k], "diverged")) cdv = k;
        else if (!strcmp(f[k], "pred_distance_um")) cb = k;
        else if (!strcmp(f[k], "pred_distance_K7_um")) c7 = k;
        else if (!strcmp(f[k], "pred_distance_noslip_um")) cns = k;
    }
    batch_csv_free(f, nh);
    if (cK < 0 || cdv < 0 || cb < 0 || c7 < 0 || cns < 0) return -1;
    int need = cK > cdv ? cK : cdv;
    need = need > cb ? need : cb;
    need = need > c7 ? need : c7;
    need = need > cns ? need : cns;
    plot_dist_point *pt = NULL;
    int n = 0, nf, rc = 0;
    while ((nf = batch_csv_record(&p, &f)) > 0) {
        if (nf > need && f[cK][0] && f[cb][0]) {
            double best = strtod(f[cb], NULL);
            plot_dist_point q = {strtod(f[cK], NULL), f[c7][0] ? strtod(f[c7], NULL) / best : NAN,
                                 f[cns][0] ? strtod(f[cns], NULL) / best : NAN, atoi(f[cdv])};
            plot_dist_point *g = realloc(pt, sizeof *pt * (size_t)(n + 1));
            if (!g) rc = -1;
            else (pt = g)[n++] = q;
        }
        batch_csv_free(f, nf);
    }
    char err[1024] = "";
    io_atomic a;
    if (rc == 0 && io_atomic_open(&a, png, err, sizeof err) == WC_OK) {
        if (plot_distances_png(pt, n, "distance travelled relative to the best fit", a.f, err, sizeof err) != 0) {
            io_atomic_abort(&a);
            rc = -1;
        } else if (io_atomic_commit(&a, err, sizeof err) != WC_OK) {
            rc = -1;
        }
    } else {
        rc = -1;
    }
    if (rc) fprintf(stderr, "%s\n", err[0] ? err : "wormcrawl fit: --plot-distances: out of memory");
    free(pt);
    return rc;
}

int cmd_fit(int argc, char **argv) {
    fit_opts fo;
    memset(&fo, 0, sizeof fo);
    fo.r = cli_rft_opts_default();
    cli_args args;
    int prc = cli_parse(&k_cmd, argc, argv, &fo, &args);
    if (prc >= 0) return prc;
    const cli_rft_opts o = fo.r;
    const char *out = fo.out, *stable = fo.stable, *plot = fo.plot, *dplot = fo.dplot;
    const int jobs_opt = fo.jobs, robust = fo.robust, resume = fo.resume, verbose = fo.verbose;
    const batch_shard shard = fo.shard;
    path_list files = {0};
    char **inputs = args.pos;
    int ninputs = args.npos;
    if (!out) {
        cli_args_free(&args);
        return cli_usage_error(CMD, "-o: the output table is required");
    }
    if (resume && strcmp(out, "-") == 0) {
        cli_args_free(&args);
        return cli_usage_error(CMD, "--resume needs a table file, not '-'");
    }
    for (int i = 0; i < ninputs; i++)
        if (expand_input(&files, inputs[i]) != 0) {
            fprintf(stderr, "wormcrawl fit: out of memory\n");
            pl_free(&files);
            cli_args_free(&args);
            return CLI_EXIT_RUNTIME;
        }
    cli_args_free(&args);
    inputs = NULL;
    if (files.n == 0) {
        fprintf(stderr, "wormcrawl fit: no recordings found in the inputs\n");
        pl_free(&files);
        return CLI_EXIT_RUNTIME;
    }

    const int nfiles = files.n;
    int *mine = malloc(sizeof(int) * (size_t)nfiles);
    char **text = calloc((size_t)nfiles, sizeof(char *));
    uint64_t *hash = calloc((size_t)nfiles, sizeof(uint64_t));
    int nmine = 0;
    if (!mine || !text || !hash) {
        fprintf(stderr, "wormcrawl fit: out of memory\n");
        free(mine);
        free(text);
        free(hash);
        pl_free(&files);
        return CLI_EXIT_RUNTIME;
    }
    for (int i = 0; i < nfiles; i++)
        if (batch_shard_has(&shard, i)) mine[nmine++] = i;

    /* the journal: OUT.done */
    batch_journal jr;
    memset(&jr, 0, sizeof jr);
    FILE *jf = NULL;
    char jpath[4200];
    snprintf(jpath, sizeof jpath, "%s.done", out);
    if (strcmp(out, "-") != 0) {
        if (resume) batch_journal_load(jpath, &jr);
        jf = fopen(jpath, "wb");
        for (int r = 0; jf && r < jr.n; r++) batch_journal_append(jf, jr.hash[r], jr.text[r]);
        if (!jf) fprintf(stderr, "wormcrawl fit: %s: cannot write the journal (no --resume later)\n", jpath);
    }
    int jobs = jobs_opt;
    if (jobs <= 0) jobs = omp_get_num_procs();
    if (jobs > nmine) jobs = nmine > 0 ? nmine : 1;
    const int tty = isatty(2);
    int done = 0, nrun = 0, nresumed = 0;
#pragma omp parallel for schedule(dynamic) num_threads(jobs) reduction(+ : nrun, nresumed)
    for (int j = 0; j < nmine; j++) {
        const char *path = files.v[mine[j]];
        if (jf || resume) hash[j] = task_hash(path, &o, robust, dplot != NULL);
        const char *t = resume ? batch_journal_find(&jr, hash[j]) : NULL;
        if (t) {
            text[j] = strdup(t);
            nresumed++;
        } else {
            file_result fr = {NULL, 0};
            fit_file(path, &o, robust, dplot != NULL, &fr); /* one recording in memory per thread */
            text[j] = render_rows(path, &fr, robust, dplot != NULL);
            int failed = fr.nrows == 0;
            for (int k = 0; k < fr.nrows; k++)
                if (fr.rows[k].err[0]) failed = 1;
            free(fr.rows);
            nrun++;
            if (jf && text[j] && !failed) {
#pragma omp critical(fit_journal)
                batch_journal_append(jf, hash[j], text[j]);
            }
        }
        if (tty) {
#pragma omp critical(fit_progress)
            {
                done++;
                fprintf(stderr, "\rfitted %d/%d files", done, nmine);
                fflush(stderr);
            }
        }
    }
    if (tty) fputc('\n', stderr);
    if (jf) fclose(jf);
    batch_journal_free(&jr);
    if (verbose)
        fprintf(stderr, "wormcrawl fit: %d files, %d in this shard: %d run, %d resumed from %s\n", nfiles, nmine,
                nrun, nresumed, jpath);

    /* the table, in memory first (a few hundred bytes per recording) */
    char *tab = NULL;
    size_t tablen = 0;
    FILE *m = open_memstream(&tab, &tablen);
    int status = CLI_EXIT_OK;
    if (!m) {
        fprintf(stderr, "wormcrawl fit: out of memory\n");
        status = CLI_EXIT_RUNTIME;
        goto free_all;
    }
    fputs(shard.n > 0 ? "task," : "", m);
    fputs("file,worm,strain,frames,K,diverged,fit_error,obs_distance_um,pred_distance_um,error", m);
    fputs(robust ? ",K_robust,diverged_robust" : "", m);
    fputs(dplot ? ",pred_distance_K7_um,pred_distance_noslip_um\n" : "\n", m);
    for (int j = 0; j < nmine; j++) {
        const char *t = text[j] ? text[j] : "out of memory\n";
        while (*t) {
            const char *nl = strchr(t, '\n');
            size_t len = nl ? (size_t)(nl - t) + 1 : strlen(t);
            if (shard.n > 0) fprintf(m, "%d/%d,", mine[j], nfiles);
            fwrite(t, 1, len, m);
            t += len;
        }
    }
    fclose(m);
    /* errors on stderr, in input order */
    {
        batch_strain *st = NULL;
        const char *p = tab;
        char **f = NULL;
        int nh = batch_csv_record(&p, &f), ce = -1;
        for (int k = 0; k < nh; k++)
            if (!strcmp(f[k], "error")) ce = k;
        batch_csv_free(f, nh);
        int nf;
        while ((nf = batch_csv_record(&p, &f)) > 0) {
            if (ce >= 0 && nf > ce && f[ce][0]) {
                fprintf(stderr, "%s\n", f[ce]);
                status = CLI_EXIT_RUNTIME;
            }
            batch_csv_free(f, nf);
        }
        char err[1024] = "";
        io_atomic a;
        if (io_atomic_open(&a, out, err, sizeof err) != WC_OK) {
            fprintf(stderr, "%s\n", err);
            status = CLI_EXIT_RUNTIME;
        } else if (fwrite(tab, 1, tablen, a.f) != tablen || ferror(a.f)) {
            fprintf(stderr, "%s: write failed\n", out);
            io_atomic_abort(&a);
            status = CLI_EXIT_RUNTIME;
        } else if (io_atomic_commit(&a, err, sizeof err) != WC_OK) {
            fprintf(stderr, "%s\n", err);
            status = CLI_EXIT_RUNTIME;
        } else {
            /* the summary from the table's own text (the same for a merged table) */
            const char *body = tab;
            int ns = batch_table_strains(body, &st);
            if (ns >= 0) {
                batch_strain_print(strcmp(out, "-") == 0 ? stderr : stdout, st, ns);
                char serr[1024] = "";
                if (batch_strain_files(st, ns, stable, plot, serr, sizeof serr) != 0) {
                    fprintf(stderr, "%s\n", serr);
                    status = CLI_EXIT_RUNTIME;
                }
            }
            free(st);
            if (dplot && distance_plot(tab, dplot) != 0) status = CLI_EXIT_RUNTIME;
        }
    }
free_all:
    free(tab);
    for (int j = 0; j < nfiles; j++) free(text[j]);
    free(text);
    free(mine);
    free(hash);
    pl_free(&files);
    return status;
}
