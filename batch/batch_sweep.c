/* batch_sweep.c — the tasks of `wormcrawl sweep` (batch.h): one task is scene_run of one grid
 * point, written as the measure part of its table row; the table's header and rows; the hash
 * that keys a task in the resume journal; and the slip/speed (and gait) figure of the results. */
#define _POSIX_C_SOURCE 200809L
#include "batch/batch.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/io.h"
#include "plot/plot.h"
#include "rft/rft.h"
#include "sim/sim.h"
#include "wormcrawl.h"

static void one_line(char *s) {
    for (; *s; s++)
        if (*s == '\n' || *s == '\r') *s = ' ';
}

char *batch_sweep_run(const scene *sc, int timing, int *failed) {
    char err[1024] = "";
    scene_result res;
    int ok = 0;
    double wall = NAN;
    if (scene_run(sc, NULL, &res, err, sizeof err) == 0) {
        wall = res.wall_s;
        ok = res.kin_status == 0;
        if (!ok) snprintf(err, sizeof err, "%s", res.kin_err);
    }
    const sim_kinematics kin = res.kin;
    scene_result_free(&res);
    char *buf = NULL;
    size_t n = 0;
    FILE *m = open_memstream(&buf, &n);
    if (!m) {
        *failed = 1;
        return NULL;
    }
    double v[6] = {kin.mean_speed_um_s, kin.slip, kin.frequency_hz, kin.wavelength_body_lengths, kin.amplitude,
                   kin.heading_change_deg};
    for (int k = 0; k < 6; k++) {
        io_csv_num(m, v[k]);
        fputc(',', m);
    }
    if (timing) io_csv_num(m, wall);
    fputc(',', m);
    if (!ok) {
        if (!err[0]) snprintf(err, sizeof err, "%.900s: the run failed", sc->path[0] ? sc->path : sc->name);
        one_line(err);
        io_csv_field(m, err);
    }
    fputc('\n', m);
    fclose(m);
    *failed = !ok;
    return buf;
}

/* A whole field as a finite number; 0 or -1 (v unchanged). */
static int parse_double(const char *s, double *v) {
    char *end = NULL;
    double d = strtod(s, &end);
    if (!*s || end == s || *end || !isfinite(d)) return -1;
    *v = d;
    return 0;
}

void batch_sweep_measures(const char *text, double m[5], int *failed) {
    char **f = NULL;
    const char *p = text;
    int n = batch_csv_record(&p, &f);
    for (int k = 0; k < 5; k++) m[k] = NAN;
    *failed = 1;
    if (n >= 8) {
        for (int k = 0; k < 5; k++) parse_double(f[k], &m[k]);
        *failed = f[7][0] != 0;
    }
    batch_csv_free(f, n);
}

uint64_t batch_sweep_hash(const scene *sc, int timing) {
    char *buf = NULL;
    size_t n = 0;
    FILE *m = open_memstream(&buf, &n);
    uint64_t h = batch_hash_str(BATCH_HASH_INIT, "wormcrawl sweep " WORMCRAWL_VERSION "\n");
    if (!m) return h;
    scene_write(sc, m);
    fclose(m);
    h = batch_hash(h, buf, n);
    h = batch_hash_str(h, timing ? "timing" : "no-timing"); /* a row with wall_seconds or without */
    free(buf);
    return h;
}

void batch_sweep_header(FILE *f, const scene_grid *g, int sharded) {
    if (sharded) fputs("task,run,", f);
    for (int k = 0; k < g->ndims; k++) {
        io_csv_field(f, scene_grid_column(g->dims[k].key));
        fputc(',', f);
    }
    fputs("mean_speed_um_s,slip,frequency_hz,wavelength_body_lengths,amplitude,heading_change_deg,"
          "wall_seconds,error\n", f);
}

void batch_sweep_row(FILE *f, const scene_grid *g, long task, long ntasks, uint64_t run, const char *measures) {
    long idx[SCENE_GRID_MAX];
    scene_grid_index(g, task, idx);
    char *buf = NULL;
    size_t n = 0;
    FILE *m = run ? open_memstream(&buf, &n) : NULL;
    FILE *o = m ? m : f;
    for (int k = 0; k < g->ndims; k++) {
        io_csv_field(o, g->dims[k].v[idx[k]]);
        fputc(',', o);
    }
    fputs(measures ? measures : ",,,,,,,out of memory\n", o);
    if (m && fclose(m) == 0) {
        while (n > 0 && (buf[n - 1] == '\n' || buf[n - 1] == '\r')) n--;
        batch_shard_row(f, task, ntasks, run, buf, n);
    } else if (run) {
        fprintf(f, "%ld/%ld,,out of memory\n", task, ntasks); /* merge refuses it */
    }
    free(buf);
}

uint64_t batch_sweep_run_id(const scene *base, const scene_grid *g, int timing, const batch_shard *sh) {
    char *buf = NULL;
    size_t n = 0;
    uint64_t h = batch_hash_str(BATCH_HASH_INIT, "wormcrawl sweep run " WORMCRAWL_VERSION "\n");
    FILE *m = open_memstream(&buf, &n);
    if (m) {
        scene_write(base, m); /* the scene with every override: --seconds, --set KEY=VALUE */
        fclose(m);
        h = batch_hash(h, buf, n);
        free(buf);
    }
    for (int k = 0; k < g->ndims; k++) { /* the swept keys and their values, in order */
        h = batch_hash_str(h, g->dims[k].key);
        for (int v = 0; v < g->dims[k].nv; v++) h = batch_hash_str(h, g->dims[k].v[v]);
    }
    char tail[64];
    snprintf(tail, sizeof tail, "timing %d shards %d", timing, sh ? sh->n : 0);
    h = batch_hash_str(h, tail);
    return h ? h : 1;
}

/* ---- the figure ------------------------------------------------------------------------------- */

/* Fang-Yen et al. 2010 (PNAS 107, 20323): the gait of C. elegans in Newtonian media from
 * 1 mPa s (buffer) to 28 Pa s, as in ../shared/docs/physics.md. */
static const double k_fy_mu[2] = {1e-3, 28.0};     /* Pa s */
static const double k_fy_freq[2] = {1.76, 0.17};   /* Hz */
static const double k_fy_lambda[2] = {1.52, 0.80}; /* body lengths */

double batch_ratio_for_viscosity(const sim_drag_def *d, double mu) {
    if (d->law != SIM_DRAG_LINEAR) return NAN;
    double cn = 5.2 * mu, p = d->alpha_t_exponent;
    if (!(1.0 + p > 0)) return NAN;
    double K = pow(cn * pow(d->ratio_ref, p) / d->alpha_t_Ns_m2, 1.0 / (1.0 + p));
    return K >= 1 && K <= 1e4 ? K : NAN;
}

enum { NV = 7 }; /* K, slip, speed, frequency, wavelength, formula slip, wave speed */

/* The results of the tasks, one value array each, and the series (group) of every task. */
typedef struct results {
    int n;
    double *v[NV]; /* [n] each */
    int *grp;
    int ngroups, gait;
    double psi0, c; /* mean amplitude and wave speed of the runs that have them */
} results;

static void results_free(results *r) {
    free(r->v[0]);
    free(r->grp);
}

/* Gather K, measures and series of every task (tasks with the same values of the other swept
 * keys form a series along K). */
static int gather(const scene *base, const scene_grid *g, const long *tasks, int n, char **rows, results *r) {
    int kd = scene_grid_find(g, "drag.ratio");
    memset(r, 0, sizeof *r);
    r->n = n;
    r->v[0] = malloc(sizeof(double) * (size_t)(n + 1) * NV);
    r->grp = malloc(sizeof(int) * (size_t)(n + 1));
    if (!r->v[0] || !r->grp) return -1;
    for (int k = 1; k < NV; k++) r->v[k] = r->v[k - 1] + n + 1;
    double *K = r->v[0], *slip = r->v[1], *speed = r->v[2], *freq = r->v[3], *wave = r->v[4], *fslip = r->v[5],
           *wspeed = r->v[6];
    /* proprioception makes the gait a result: frequency and wavelength panels, and the formula
     * at each run's own amplitude */
    r->gait = base->neuro.proprio.enabled;
    r->ngroups = 1;
    double psi_sum = 0, c_sum = 0;
    int psi_n = 0, c_n = 0;
    long stride = 1;
    for (int k = kd + 1; k < g->ndims && kd >= 0; k++) stride *= g->dims[k].nv;
    scene *sc = malloc(sizeof *sc);
    if (!sc) return -1;
    for (int j = 0; j < n; j++) {
        long i = tasks[j];
        char err[512];
        K[j] = NAN;
        int linear = 0;
        if (scene_grid_task(base, g, i, sc, err, sizeof err) == 0) {
            K[j] = sc->sim.drag.ratio;
            linear = sc->sim.drag.law == SIM_DRAG_LINEAR;
            if (sc->neuro.proprio.enabled) r->gait = 1;
        }
        long gi = kd >= 0 ? (i / (stride * g->dims[kd].nv)) * stride + i % stride : 0;
        r->grp[j] = (int)gi;
        if (gi + 1 > r->ngroups) r->ngroups = (int)gi + 1;
        int failed;
        double mv[5];
        batch_sweep_measures(rows[j], mv, &failed);
        speed[j] = mv[0], slip[j] = mv[1], freq[j] = mv[2], wave[j] = mv[3];
        double amp = mv[4];
        fslip[j] = !failed && linear && isfinite(amp) ? sim_analytic_slip(amp, K[j]) : NAN;
        wspeed[j] = !failed && isfinite(speed[j]) && isfinite(slip[j]) && fabs(slip[j]) > 1e-6 ? speed[j] / slip[j] : NAN;
        if (!failed && isfinite(amp)) {
            psi_sum += amp;
            psi_n++;
        }
        if (isfinite(wspeed[j])) {
            c_sum += wspeed[j];
            c_n++;
        }
    }
    free(sc);
    r->psi0 = psi_n ? psi_sum / psi_n : NAN;
    r->c = c_n ? c_sum / c_n : NAN;
    if (r->ngroups > 12) r->ngroups = 12;
    return 0;
}

/* Label a series by the other swept keys' values at its first task. */
static void series_label(const scene *base, const scene_grid *g, long first, char *b, size_t n) {
    int kd = scene_grid_find(g, "drag.ratio");
    b[0] = 0;
    if (g->ndims <= (kd >= 0 ? 1 : 0)) {
        snprintf(b, n, "simulation (%s)", base->name);
        return;
    }
    long idx[SCENE_GRID_MAX];
    scene_grid_index(g, first, idx);
    size_t off = 0;
    for (int k = 0; k < g->ndims; k++) {
        if (k == kd) continue;
        off += (size_t)snprintf(b + off, off < n ? n - off : 0, "%s%s = %s", off ? ", " : "",
                                scene_grid_column(g->dims[k].key), g->dims[k].v[idx[k]]);
        if (off >= n) break;
    }
}

/* Gait against viscosity (one swept key, drag.medium over liquids, e.g. scenes/gait-sweep.scene):
 * frequency, wavelength and curvature amplitude with Fang-Yen et al. 2010's points (+-30 %).
 * Returns 1 when it drew (or failed: *status), 0 when the sweep is not of that kind. */
static int gait_plot(const char *path, const scene *base, const scene_grid *g, const long *tasks, int n, char **rows,
                     int *status, char *err, size_t errlen) {
    int km = scene_grid_find(g, "drag.medium");
    if (km < 0 || g->ndims != 1 || n < 1) return 0;
    plot_gait_point *pt = malloc(sizeof *pt * (size_t)n);
    if (!pt) {
        snprintf(err, errlen, "%s: out of memory", path);
        *status = -1;
        return 1;
    }
    for (int j = 0; j < n; j++) {
        rft_medium md;
        /* one swept key: task i takes its value i */
        if (tasks[j] < 0 || tasks[j] >= g->dims[km].nv ||
            rft_medium_lookup(g->dims[km].v[tasks[j]], &md, NULL, 0) || md.kind != RFT_MEDIUM_LIQUID) {
            free(pt);
            return 0;
        }
        int failed;
        double mv[5];
        batch_sweep_measures(rows[j], mv, &failed);
        pt[j].mu_mPa_s = md.viscosity_mPa_s;
        pt[j].freq_hz = failed ? NAN : mv[2];
        pt[j].wavelength_L = failed ? NAN : mv[3];
        pt[j].curvature_per_L = failed || !(mv[3] > 0) ? NAN : 6.283185307179586 * mv[4] / mv[3];
    }
    const sim_gait_point *fy;
    int nfy = sim_reference_fangyen2010(&fy);
    plot_gait_point ref[16];
    if (nfy > 16) nfy = 16;
    for (int i = 0; i < nfy; i++)
        ref[i] = (plot_gait_point){fy[i].viscosity_mPa_s, fy[i].frequency_hz, fy[i].wavelength_L, fy[i].curvature_per_L};
    char title[256], e[512] = "";
    snprintf(title, sizeof title, "wormcrawl sweep: %s - gait against viscosity", base->name);
    io_atomic a;
    *status = -1;
    if (io_atomic_open(&a, path, e, sizeof e) != WC_OK) {
        snprintf(err, errlen, "%s", e);
    } else if (plot_gait_png(pt, n, ref, nfy, "Fang-Yen et al. 2010", 0.3, title, a.f, e, sizeof e) != 0) {
        snprintf(err, errlen, "%s: %s", path, e);
        io_atomic_abort(&a);
    } else if (io_atomic_commit(&a, e, sizeof e) != WC_OK) {
        snprintf(err, errlen, "%s", e);
    } else {
        *status = 0;
    }
    free(pt);
    return 1;
}

int batch_sweep_plot(const char *path, const scene *base, const scene_grid *g, const long *tasks, int n,
                     char **rows, char *note, size_t notelen, char *err, size_t errlen) {
    if (note && notelen) note[0] = 0;
    int gstatus = 0;
    if (gait_plot(path, base, g, tasks, n, rows, &gstatus, err, errlen)) return gstatus;
    results r;
    double *sk = NULL;
    int status = -1;
    if (gather(base, g, tasks, n, rows, &r) != 0 ||
        !(sk = malloc(sizeof(double) * (size_t)(n + 1) * NV * (size_t)r.ngroups))) {
        snprintf(err, errlen, "%s: out of memory", path);
        goto out;
    }
    plot_sweep_series ser[12];
    char labels[12][256];
    int ns = 0;
    for (int gi = 0; gi < r.ngroups; gi++) {
        double *gv[NV];
        for (int k = 0; k < NV; k++) gv[k] = sk + ((size_t)gi * NV + (size_t)k) * (n + 1);
        int m = 0;
        long first = -1;
        for (int j = 0; j < n; j++)
            if (r.grp[j] == gi) {
                if (first < 0) first = tasks[j];
                for (int k = 0; k < NV; k++) gv[k][m] = r.v[k][j];
                m++;
            }
        if (m == 0) continue;
        series_label(base, g, first, labels[ns], sizeof labels[ns]);
        ser[ns] = (plot_sweep_series){gv[0], gv[1], gv[2], gv[3], gv[4], r.gait ? gv[5] : NULL, r.gait ? gv[6] : NULL,
                                      m, labels[ns]};
        ns++;
    }
    char title[256];
    snprintf(title, sizeof title, "wormcrawl sweep: %s", base->name);
    plot_gait_ref ref = {{NAN, NAN}, {k_fy_freq[0], k_fy_freq[1]}, {k_fy_lambda[0], k_fy_lambda[1]},
                         "Fang-Yen et al. 2010: 1 mPa s -> 28 Pa s"};
    if (r.gait) {
        for (int e = 0; e < 2; e++) ref.K[e] = batch_ratio_for_viscosity(&base->sim.drag, k_fy_mu[e]);
        if (!(isfinite(ref.K[0]) && isfinite(ref.K[1])) && note)
            snprintf(note, notelen,
                     "%s: Fang-Yen et al.'s media (1 mPa s, 28 Pa s) have no drag ratio in 1..1e4 with this scene's "
                     "drag (%s); the frequency and wavelength panels are drawn without them",
                     path, base->sim.drag.law == SIM_DRAG_POWER ? "the power law has no drag ratio"
                                                                : "drag.alpha_t_exponent: see scenes/gait-sweep.scene");
    }
    io_atomic a;
    char e[512] = "";
    if (io_atomic_open(&a, path, e, sizeof e) != WC_OK) {
        snprintf(err, errlen, "%s", e);
    } else if (plot_sweep_png(ser, ns, r.psi0, r.c, r.gait, &ref, title, a.f, e, sizeof e) != 0) {
        snprintf(err, errlen, "%s: %s", path, e);
        io_atomic_abort(&a);
    } else if (io_atomic_commit(&a, e, sizeof e) != WC_OK) {
        snprintf(err, errlen, "%s", e);
    } else {
        status = 0;
    }
out:
    free(sk);
    results_free(&r);
    return status;
}
