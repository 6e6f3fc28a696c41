/* cmd_run.c — `wormcrawl run`: simulate a scene and write worm.wcon, path.csv, summary.json. */
#define _DEFAULT_SOURCE /* open_memstream, getcwd */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "app/cli_util_priv.h"
#include "app/commands_priv.h"
#include "io/io.h"
#include "movie/movie.h"
#include "scenes/scene.h"
#include "sim/sim.h"

#define CMD "run"

typedef struct run_opts {
    const char *outdir, *movie;
    cli_list sets; /* --set, --ratio, --seconds in command-line order */
    int movie_size[2];
    int keys, dump, quiet;
} run_opts;

static int opt_movie(void *field, const char *v, char *msg, size_t n) {
    size_t len = strlen(v);
    if (len < 5 || strcmp(v + len - 4, ".mp4") != 0) {
        snprintf(msg, n, "expected an .mp4 file name, got '%s'", v);
        return -1;
    }
    *(const char **)field = v;
    return 0;
}

#define R(m) offsetof(run_opts, m)
static const cli_opt k_opts[] = {
    {"--output", "-o", "DIR", CLI_STR, R(outdir), .flags = CLI_NONEMPTY, .expect = "directory name",
     .help = "output directory, created if missing (default: .)"},
    {"--set", NULL, "SEC.KEY=VALUE", CLI_LIST, R(sets), .help = "override a scene key (repeatable, applied in order)"},
    {"--ratio", NULL, "K", CLI_LIST, R(sets), .help = "drag ratio K (same as --set drag.ratio=K)"},
    {"--seconds", NULL, "S", CLI_LIST, R(sets), .help = "simulated time (same as --set run.duration_s=S)"},
    {"--movie", NULL, "OUT.mp4", CLI_CALL, R(movie), .fn = opt_movie,
     .help = "also render the run to a movie (as 'wormcrawl render DIR -o OUT.mp4',\n"
             "once the simulation has finished)"},
    {"--movie-size", NULL, "WxH", CLI_SIZE, R(movie_size), 2, 8192, .help = "movie size (default 640x480)"},
    {"--keys", NULL, NULL, CLI_FLAG, R(keys), .flags = CLI_ALONE,
     .help = "list every scene key with units and range, then exit"},
    {"--dump", NULL, NULL, CLI_FLAG, R(dump), .help = "print the effective scene (INI) and exit without running"},
    {"--quiet", "-q", NULL, CLI_FLAG, R(quiet), .help = "no progress line on stdout"},
};
#undef R

static const cli_cmd k_cmd = {
    CMD,
    "usage: wormcrawl run SCENE [-o DIR] [--set section.key=value]... [--ratio K] [--seconds S] [--movie OUT.mp4]",
    "Simulate the worm of a scene file (scenes/*.scene: body, drag, muscles, behaviour\n"
    "timeline) in ODE with resistive-force drag, and write into DIR:\n"
    "  worm.wcon     49-point skeletons at the scene's frame rate (um, s; point 0 = head)\n"
    "  path.csv      t_s,cm_x_um,cm_y_um,heading_rad (arclength centroid, body-axis direction)\n"
    "  summary.json  scene, segments, ratio, sim_seconds, wall_seconds, steps, mean_speed_um_s\n"
    "                (negative = tail first), frequency_hz, wavelength_body_lengths,\n"
    "                amplitude (tangent-angle psi0, rad), slip (speed / wave speed),\n"
    "                heading_change_deg, min_head_tail_distance_body_lengths,\n"
    "                max_overlap_um / max_overlap_fraction (how far the written body passes\n"
    "                through itself, um / of its diameter; 0 = never), contact_steps, and more\n"
    "A run stopped by the health check (NaN, runaway energy, shape error) writes nothing.\n",
    k_opts, CLI_NOPTS(k_opts),
    "The three files are written together or not at all; none may be the scene or its replay.\n"
    "Exit status: 0 ok, 1 bad scene or failed run, 2 bad usage (a bad --set, --ratio or\n"
    "--seconds value included).\n",
    1, 1, "no scene file given", "more than one scene given ('%s')"};

/* Apply one --set; a relative replay.file given on the command line is relative to the
 * current directory, not to the scene file. */
static int apply_set(scene *sc, const char *a) {
    char err[1024];
    char buf[2 * SCENE_PATH_MAX + 128];
    const char *use = a;
    if (strncmp(a, "replay.file=", 12) == 0 && a[12] && a[12] != '/') {
        char cwd[SCENE_PATH_MAX];
        if (getcwd(cwd, sizeof cwd)) {
            snprintf(buf, sizeof buf, "replay.file=%.*s/%s", (int)(sizeof cwd - 1), cwd, a + 12);
            use = buf;
        }
    }
    if (scene_set(sc, use, err, sizeof err)) {
        fprintf(stderr, "wormcrawl run: %s\n", err);
        return -1;
    }
    return 0;
}

static void write_path(FILE *f, const sim_recording *r) {
    fprintf(f, "t_s,cm_x_um,cm_y_um,heading_rad\n");
    for (int i = 0; i < r->nframes; i++)
        fprintf(f, "%.10g,%.10g,%.10g,%.10g\n", r->t[i], r->cm_x[i], r->cm_y[i], r->heading[i]);
}

/* The movie of the run just simulated, from memory (as `wormcrawl render` draws a scene). */
static int write_movie(const scene *sc, const scene_result *res, const char *path, const int size[2]) {
    char err[1024] = "", title[160];
    snprintf(title, sizeof title, "simulated: %s", sc->name[0] ? sc->name : wc_path_base(sc->path));
    movie_def d = movie_default_def();
    if (size[0] > 0) {
        d.width = size[0];
        d.height = size[1];
    }
    movie_source src;
    int rc = movie_source_from_sim(res->model, &res->rec, title, &src, err, sizeof err);
    if (rc == 0) rc = movie_render(&d, &src, NULL, NULL, path, NULL, NULL, NULL, err, sizeof err);
    if (rc) fprintf(stderr, "wormcrawl run: %s\n", err);
    movie_source_free(&src);
    return rc;
}

int cmd_run(int argc, char **argv) {
    run_opts ro;
    memset(&ro, 0, sizeof ro);
    ro.outdir = ".";
    cli_args args;
    int prc = cli_parse(&k_cmd, argc, argv, &ro, &args);
    if (prc >= 0) return prc;
    if (ro.keys) {
        cli_args_free(&args);
        scene_describe_keys(stdout);
        return CLI_EXIT_OK;
    }
    const char *scene_path = args.pos[0], *outdir = ro.outdir, *movie = ro.movie;
    cli_args_free(&args);
    const int quiet = ro.quiet, dump = ro.dump;
    if (movie && ((ro.movie_size[0] | ro.movie_size[1]) & 1))
        return cli_usage_error(CMD, "--movie-size: %dx%d: MP4 (H.264, yuv420p) needs an even width and height",
                               ro.movie_size[0], ro.movie_size[1]);
    scene sc;
    scene_default(&sc);
    char err[2048];
    if (scene_load(scene_path, &sc, err, sizeof err)) {
        fprintf(stderr, "wormcrawl run: %s\n", err);
        return CLI_EXIT_RUNTIME;
    }
    for (int i = 0; i < ro.sets.n; i++) {
        const char *name = ro.sets.item[i].opt->name, *v = ro.sets.item[i].value;
        char a[SCENE_PATH_MAX + 64];
        if (!strcmp(name, "--ratio")) snprintf(a, sizeof a, "drag.ratio=%s", v);
        else if (!strcmp(name, "--seconds")) snprintf(a, sizeof a, "run.duration_s=%s", v);
        else snprintf(a, sizeof a, "%s", v);
        if (apply_set(&sc, a)) return CLI_EXIT_USAGE; /* a bad option value is bad usage (as in sweep) */
    }
    if (dump) {
        printf("; effective scene %s (dt = %.17g s)\n", sc.name, scene_dt(&sc));
        scene_write(&sc, stdout);
        return CLI_EXIT_OK;
    }

    scene_result res;
    if (scene_run(&sc, NULL, &res, err, sizeof err)) {
        fprintf(stderr, "wormcrawl run: %s\n", err);
        return CLI_EXIT_RUNTIME;
    }
    /* too short a run to measure: the measures stay NaN */
    if (res.kin_status && !quiet) fprintf(stderr, "wormcrawl run: %s: %s (measures left empty)\n", scene_path, res.kin_err);
    const sim_recording rec = res.rec;
    const sim_kinematics kin = res.kin;
    const double wall = res.wall_s;

    int status = CLI_EXIT_OK;
    if (wc_mkdirs(outdir) != WC_OK) {
        fprintf(stderr, "wormcrawl run: %s: cannot create the output directory: %s\n", outdir, strerror(errno));
        status = CLI_EXIT_RUNTIME;
    }
    char *settings = scene_json_text(&sc);
    char p_wcon[4200], p_path[4200], p_sum[4200];
    snprintf(p_wcon, sizeof p_wcon, "%s/worm.wcon", outdir);
    snprintf(p_path, sizeof p_path, "%s/path.csv", outdir);
    snprintf(p_sum, sizeof p_sum, "%s/summary.json", outdir);
    /* one transaction: the three files are renamed into place together, only once all three
     * are written, and none of them may be the scene or the recording it replays */
    wc_txn *txn = status == CLI_EXIT_OK ? wc_txn_begin() : NULL;
    FILE *fw = NULL, *fp = NULL, *fs = NULL;
    if (status == CLI_EXIT_OK) {
        int rc = txn ? WC_OK : wc_fail(WC_ENOMEM, err, sizeof err, "%s: out of memory", outdir);
        if (rc == WC_OK) rc = wc_txn_input(txn, scene_path);
        char rp[2 * SCENE_PATH_MAX + 2];
        if (rc == WC_OK && scene_replay_path(&sc, rp, sizeof rp)) rc = wc_txn_input(txn, rp);
        if (rc == WC_OK) rc = wc_txn_file(txn, p_wcon, &fw, err, sizeof err);
        if (rc == WC_OK) rc = wc_txn_file(txn, p_path, &fp, err, sizeof err);
        if (rc == WC_OK) rc = wc_txn_file(txn, p_sum, &fs, err, sizeof err);
        if (rc == WC_OK) rc = scene_result_write_wcon(&sc, &res, settings, wc_write_stdio, fw, err, sizeof err);
        if (rc == WC_OK) {
            write_path(fp, &rec);
            scene_result_write_summary(&sc, &res, settings, wc_write_stdio, fs);
            rc = wc_txn_commit(txn, err, sizeof err); /* checks every write, then renames all */
            txn = NULL;
        }
        if (rc != WC_OK) {
            fprintf(stderr, "wormcrawl run: %s\n", err);
            status = CLI_EXIT_RUNTIME;
        }
    }
    wc_txn_abort(txn);
    if (status == CLI_EXIT_OK && movie && write_movie(&sc, &res, movie, ro.movie_size) != 0) status = CLI_EXIT_RUNTIME;
    if (status == CLI_EXIT_OK && !quiet) {
        printf("%s: %.3g s simulated in %.3g s (%.0fx real time, %ld steps); speed %.4g um/s, "
               "f %.3g Hz, wavelength %.3g L, slip %.3g, heading change %.3g deg -> %s\n",
               sc.name, rec.sim_seconds, wall, wall > 0 ? rec.sim_seconds / wall : 0.0, rec.steps,
               kin.mean_speed_um_s, kin.frequency_hz, kin.wavelength_body_lengths, kin.slip,
               kin.heading_change_deg, outdir);
        if (isnan(kin.mean_speed_um_s) && isfinite(kin.frequency_hz))
            printf("%s: speed and slip need more than one undulation period (%.3g s) of simulated time\n",
                   sc.name, 1.0 / kin.frequency_hz);
    }
    free(settings);
    scene_result_free(&res);
    return status;
}
