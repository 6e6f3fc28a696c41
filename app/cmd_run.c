/* cmd_run.c — `wormcrawl run`: simulate a scene and write worm.wcon, path.csv, summary.json. */
#define _DEFAULT_SOURCE /* open_memstream, mkdir, getcwd */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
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
    k_opts, CLI_NOPTS(k_opts), "Exit status: 0 ok, 1 bad scene or failed run, 2 bad usage.\n",
    1, 1, "no scene file given", "more than one scene given ('%s')"};

static int make_dir(const char *dir) {
    struct stat st;
    if (stat(dir, &st) == 0) {
        if (S_ISDIR(st.st_mode)) return 0;
        errno = ENOTDIR;
        return -1;
    }
    char tmp[4096];
    if (strlen(dir) >= sizeof tmp) return -1;
    snprintf(tmp, sizeof tmp, "%s", dir);
    for (char *p = tmp + 1; *p; p++) {
        if (*p != '/') continue;
        *p = 0;
        if (stat(tmp, &st) != 0 && mkdir(tmp, 0777) != 0 && errno != EEXIST) return -1;
        *p = '/';
    }
    if (mkdir(tmp, 0777) != 0 && errno != EEXIST) return -1;
    return 0;
}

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

static int write_wcon(FILE *f, const scene *sc, const sim_model *m, const sim_recording *r,
                      const char *settings, char *err, size_t errlen) {
    io_recording rec;
    memset(&rec, 0, sizeof rec);
    io_worm w;
    memset(&w, 0, sizeof w);
    snprintf(rec.format, sizeof rec.format, "wcon");
    rec.nworms = 1;
    rec.worms = &w;
    rec.t_to_s = 1.0;
    rec.xy_to_um = 1.0;
    rec.nchunks = 1;
    snprintf(w.id, sizeof w.id, "1");
    w.nframes = r->nframes;
    w.npts = r->npts;
    w.t = r->t;
    w.x = r->x;
    w.y = r->y;
    w.cx = r->cm_x;
    w.cy = r->cm_y;
    w.fps = sc->fps;
    w.length_um = sim_model_def(m)->body.length_um;
    w.holds = IO_HOLDS_SKELETON;
    snprintf(w.head, sizeof w.head, "L");
    snprintf(w.ventral, sizeof w.ventral, "CW");
    /* widths (twice the body's radius at each point) give the file its contours */
    size_t np = (size_t)r->npts, nw = (size_t)r->nframes * np;
    w.width_um = malloc((nw ? nw : 1) * sizeof *w.width_um);
    if (!w.width_um) return snprintf(err, errlen, "worm.wcon: out of memory"), -1;
    sim_body_radius_profile(&sim_model_def(m)->body, r->npts, w.width_um);
    for (size_t k = nw; k-- > 0;) w.width_um[k] = 2.0 * w.width_um[k % np];
    /* the metadata through a JSON writer: a scene name is any text (quotes included) */
    char protocol[512];
    snprintf(protocol, sizeof protocol,
             "simulated by wormcrawl run (ODE body, resistive-force drag): scene %s, %d segments, K = %g", sc->name,
             sim_model_segments(m), sim_model_def(m)->drag.ratio);
    cli_json cj;
    wc_json *g = cli_json_open(&cj);
    wc_json_obj(g);
    wc_json_key(g, "protocol"); wc_json_str(g, protocol);
    /* WCON's metadata "media" names what the worm moved in (rft/'s medium table) */
    const char *media = sim_model_def(m)->drag.medium;
    if (media[0]) {
        wc_json_key(g, "media"); wc_json_str(g, media);
    }
    wc_json_key(g, "software");
    wc_json_obj(g);
    wc_json_key(g, "name"); wc_json_str(g, "wormcrawl run");
    wc_json_key(g, "version"); wc_json_str(g, WORMCRAWL_VERSION);
    wc_json_key(g, "settings");
    wc_json_embed(g, settings); /* null when missing */
    wc_json_obj_end(g);
    wc_json_obj_end(g);
    char *meta = cli_json_take(&cj);
    if (!meta) {
        free(w.width_um);
        snprintf(err, errlen, "worm.wcon: out of memory");
        return -1;
    }
    rec.metadata_json = meta;
    int rc = io_write_wcon(&rec, wc_write_stdio, f, err, errlen);
    free(meta);
    free(w.width_um);
    return rc == WC_OK ? 0 : -1;
}

static void write_path(FILE *f, const sim_recording *r) {
    fprintf(f, "t_s,cm_x_um,cm_y_um,heading_rad\n");
    for (int i = 0; i < r->nframes; i++)
        fprintf(f, "%.10g,%.10g,%.10g,%.10g\n", r->t[i], r->cm_x[i], r->cm_y[i], r->heading[i]);
}

static void write_summary(FILE *f, const scene *sc, const sim_model *m, const sim_state *st,
                          const sim_recording *r, const sim_kinematics *k, double wall,
                          const char *settings) {
    const sim_def *d = sim_model_def(m);
    const neuro_def *nd = neuro_model_def(sim_model_neuro(m));
    cli_json cj;
    wc_json *g = cli_json_open(&cj);
    wc_json_obj(g);
    wc_json_key(g, "scene"); wc_json_str(g, sc->name);
    wc_json_key(g, "scene_file"); wc_json_str(g, sc->path[0] ? sc->path : NULL);
    wc_json_key(g, "segments"); wc_json_int(g, sim_model_segments(m));
    {
        /* the medium (rft/'s table): renderers draw a liquid or an agar plate from it */
        rft_medium md;
        int have = d->drag.medium[0] && rft_medium_lookup(d->drag.medium, &md, NULL, 0) == WC_OK;
        wc_json_key(g, "medium"); wc_json_str(g, have ? md.name : NULL);
        wc_json_key(g, "medium_kind"); wc_json_str(g, have ? rft_medium_kind_name(md.kind) : NULL);
        wc_json_key(g, "viscosity_mPa_s"); wc_json_num(g, have ? md.viscosity_mPa_s : NAN);
        wc_json_key(g, "agar_pct"); wc_json_num(g, have ? md.agar_pct : NAN);
        /* false when the scene set the drag by hand (alpha_t, ratio, a K path, the power law) */
        int from = have && d->drag.law == SIM_DRAG_LINEAR &&
                   fabs(sim_drag_alpha_t(&d->drag) / md.alpha_t_Ns_m2 - 1) < 1e-12 &&
                   fabs(d->drag.ratio * md.alpha_t_Ns_m2 / md.alpha_n_Ns_m2 - 1) < 1e-12;
        wc_json_key(g, "drag_from_medium"); wc_json_bool(g, from);
    }
    wc_json_key(g, "drag_law"); wc_json_str(g, d->drag.law == SIM_DRAG_POWER ? "power" : "linear");
    wc_json_key(g, "ratio"); wc_json_num(g, d->drag.law == SIM_DRAG_LINEAR ? d->drag.ratio : NAN);
    wc_json_key(g, "alpha_n_Ns_m2");
    wc_json_num(g, d->drag.law == SIM_DRAG_LINEAR ? d->drag.ratio * sim_drag_alpha_t(&d->drag) : NAN);
    wc_json_key(g, "alpha_t_Ns_m2"); wc_json_num(g, d->drag.law == SIM_DRAG_LINEAR ? sim_drag_alpha_t(&d->drag) : NAN);
    wc_json_key(g, "proprioception"); wc_json_int(g, nd->proprio.enabled);
    wc_json_key(g, "sim_seconds"); wc_json_num(g, r->sim_seconds);
    wc_json_key(g, "wall_seconds"); wc_json_num(g, wall);
    wc_json_key(g, "realtime_factor"); wc_json_num(g, wall > 0 ? r->sim_seconds / wall : NAN);
    wc_json_key(g, "steps"); wc_json_int(g, r->steps);
    wc_json_key(g, "dt_s"); wc_json_num(g, sim_model_dt(m));
    wc_json_key(g, "frames"); wc_json_int(g, r->nframes);
    wc_json_key(g, "fps"); wc_json_num(g, sc->fps);
    wc_json_key(g, "mean_speed_um_s"); wc_json_num(g, k->mean_speed_um_s);
    wc_json_key(g, "frequency_hz"); wc_json_num(g, k->frequency_hz);
    wc_json_key(g, "wavelength_body_lengths"); wc_json_num(g, k->wavelength_body_lengths);
    wc_json_key(g, "amplitude"); wc_json_num(g, k->amplitude);
    wc_json_key(g, "curvature_amplitude_per_L"); wc_json_num(g, k->curvature_amplitude_per_L);
    wc_json_key(g, "wave_direction"); wc_json_int(g, k->wave_direction);
    wc_json_key(g, "slip"); wc_json_num(g, k->slip);
    wc_json_key(g, "analytic_slip");
    wc_json_num(g, d->drag.law == SIM_DRAG_LINEAR && isfinite(k->amplitude) ? sim_analytic_slip(k->amplitude, d->drag.ratio) : NAN);
    wc_json_key(g, "heading_change_deg"); wc_json_num(g, k->heading_change_deg);
    wc_json_key(g, "min_head_tail_distance_body_lengths"); wc_json_num(g, k->min_head_tail_distance_body_lengths);
    wc_json_key(g, "head_tail_contact_s"); wc_json_num(g, k->head_tail_contact_s);
    {
        /* self-contact: how far the written body passes through itself (sim_skeleton_overlap
         * with the body's own radius), and what the contact stage did */
        const sim_def *sd = sim_model_def(m);
        int last;
        long csteps, rewinds;
        double cap;
        sim_state_contacts(st, &last, &csteps, &rewinds, &cap);
        wc_json_key(g, "max_overlap_um"); wc_json_num(g, k->max_overlap_um);
        wc_json_key(g, "max_overlap_fraction"); wc_json_num(g, k->max_overlap_um / (2.0 * sd->body.radius_um));
        wc_json_key(g, "max_overlap_t_s"); wc_json_num(g, k->max_overlap_t_s);
        wc_json_key(g, "contact_enabled"); wc_json_num(g, sd->contact.enabled);
        wc_json_key(g, "contact_steps"); wc_json_num(g, (double)csteps);
        wc_json_key(g, "contact_rewinds"); wc_json_num(g, (double)rewinds);
    }
    wc_json_key(g, "path_length_um"); wc_json_num(g, k->path_length_um);
    wc_json_key(g, "body_length_um"); wc_json_num(g, k->length_um);
    double se, pw, pmax;
    sim_state_health_max(st, &se, &pw);
    sim_model_limits(m, &pmax, NULL);
    wc_json_key(g, "max_shape_error_per_L"); wc_json_num(g, se);
    wc_json_key(g, "max_drag_power_W"); wc_json_num(g, pw);
    wc_json_key(g, "drag_power_limit_W"); wc_json_num(g, pmax);
    wc_json_key(g, "timeline");
    wc_json_arr(g);
    for (int i = 0; i < nd->nevents; i++) {
        wc_json_obj(g);
        wc_json_key(g, "start_s"); wc_json_num(g, nd->events[i].start_s);
        wc_json_key(g, "behaviour"); wc_json_str(g, neuro_behaviour_name(nd->events[i].behaviour));
        wc_json_obj_end(g);
    }
    wc_json_arr_end(g);
    wc_json_key(g, "settings");
    wc_json_embed(g, settings); /* null when missing or damaged */
    wc_json_obj_end(g);
    cli_json_close(&cj, f);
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
        if (apply_set(&sc, a)) return CLI_EXIT_RUNTIME;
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
    const sim_model *model = res.model;
    const sim_state *state = res.state;
    const sim_recording rec = res.rec;
    const sim_kinematics kin = res.kin;
    const double wall = res.wall_s;

    int status = CLI_EXIT_OK;
    if (make_dir(outdir)) {
        fprintf(stderr, "wormcrawl run: %s: cannot create the output directory: %s\n", outdir, strerror(errno));
        status = CLI_EXIT_RUNTIME;
    }
    char *settings = scene_json_text(&sc);
    io_atomic aw, ap, as;
    int nopen = 0;
    char p_wcon[4200], p_path[4200], p_sum[4200];
    snprintf(p_wcon, sizeof p_wcon, "%s/worm.wcon", outdir);
    snprintf(p_path, sizeof p_path, "%s/path.csv", outdir);
    snprintf(p_sum, sizeof p_sum, "%s/summary.json", outdir);
    if (status == CLI_EXIT_OK) {
        if (io_atomic_open(&aw, p_wcon, err, sizeof err) == WC_OK) nopen = 1;
        if (nopen == 1 && io_atomic_open(&ap, p_path, err, sizeof err) == WC_OK) nopen = 2;
        if (nopen == 2 && io_atomic_open(&as, p_sum, err, sizeof err) == WC_OK) nopen = 3;
        if (nopen < 3) {
            fprintf(stderr, "wormcrawl run: %s\n", err);
            status = CLI_EXIT_RUNTIME;
        }
    }
    if (status == CLI_EXIT_OK) {
        if (write_wcon(aw.f, &sc, model, &rec, settings, err, sizeof err)) {
            fprintf(stderr, "wormcrawl run: %s: %s\n", p_wcon, err);
            status = CLI_EXIT_RUNTIME;
        } else {
            write_path(ap.f, &rec);
            write_summary(as.f, &sc, model, state, &rec, &kin, wall, settings);
        }
    }
    if (status == CLI_EXIT_OK) {
        /* commit only when all three were written; a failed commit aborts the rest */
        io_atomic *all[3] = {&aw, &ap, &as};
        for (int i = 0; i < 3; i++) {
            if (status == CLI_EXIT_OK && io_atomic_commit(all[i], err, sizeof err)) {
                fprintf(stderr, "wormcrawl run: %s\n", err);
                status = CLI_EXIT_RUNTIME;
            }
            if (status != CLI_EXIT_OK) io_atomic_abort(all[i]); /* no-op once committed */
        }
    } else {
        if (nopen >= 1) io_atomic_abort(&aw);
        if (nopen >= 2) io_atomic_abort(&ap);
        if (nopen >= 3) io_atomic_abort(&as);
    }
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
