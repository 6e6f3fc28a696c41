/* cmd_predict.c — `wormcrawl predict`: the path of a worm predicted from its postures by
 * resistive force theory, with the drag ratio (or power-law phi) given or fitted; writes the
 * path as CSV, a JSON summary, and a Fig.-2-style plot. */
#define _POSIX_C_SOURCE 200809L
#define _DEFAULT_SOURCE /* M_PI */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/cli_util_priv.h"
#include "app/commands_priv.h"
#include "predict/predict.h"

#define CMD "predict"
#define POSTURE_ONLY_K 100.0 /* K for posture-only input when none is given (modes2movement) */

typedef struct predict_opts {
    const char *file;
    cli_rft_opts r;
    int model; /* rft_model */
    int ratio_fit;
    double ratio;
    int phi_fit;
    double phi;
    int ratio_given, phi_given;
    double agar_pct;
    int power_units; /* rft_power_units */
    int substeps;    /* 0 = auto */
    int scheme;      /* rft_time_scheme */
    double window_s, window_step_s;
    int window_robust;
    int robust; /* --estimator robust */
    const char *window_csv, *window_plot;
    const char *out;
    int json;
    const char *plot;
    int plot_size[2];
} predict_opts;

/* "--ratio K|fit" and "--phi P|fit": a positive number or the word fit. */
static int parse_fit_or_value(const char *v, int *fit, double *x, const char *what, char *msg, size_t n) {
    if (strcmp(v, "fit") == 0) {
        *fit = 1;
        return 0;
    }
    if (cli_parse_double(v, x) == 0 && *x > 0) {
        *fit = 0;
        return 0;
    }
    snprintf(msg, n, "expected a positive number or 'fit', got '%s'", v);
    (void)what;
    return -1;
}
static int opt_ratio(void *o, const char *v, char *msg, size_t n) {
    predict_opts *p = o;
    p->ratio_given = 1;
    return parse_fit_or_value(v, &p->ratio_fit, &p->ratio, "K", msg, n);
}
static int opt_phi(void *o, const char *v, char *msg, size_t n) {
    predict_opts *p = o;
    p->phi_given = 1;
    return parse_fit_or_value(v, &p->phi_fit, &p->phi, "phi", msg, n);
}

static const int k_models[] = {RFT_MODEL_LINEAR, RFT_MODEL_POWER};
static const int k_units[] = {RFT_POWER_PHYSICAL, RFT_POWER_BODY_PER_FRAME};
static const int k_schemes[] = {RFT_TIME_MIDPOINT, RFT_TIME_REFERENCE};

/* "--agar PCT": within Rabets et al.'s table */
static int opt_agar(void *f, const char *v, char *msg, size_t n) {
    double *x = f;
    if (cli_parse_double(v, x) != 0 || rft_power_agar(*x, NULL, NULL, 0) != WC_OK) {
        snprintf(msg, n, "expected an agar concentration in %% within 1..6 (Rabets et al. 2014), got '%s'", v);
        return -1;
    }
    return 0;
}
/* "--substeps N|auto" */
static int opt_substeps(void *f, const char *v, char *msg, size_t n) {
    int *x = f;
    if (strcmp(v, "auto") == 0) {
        *x = 0;
        return 0;
    }
    if (cli_parse_int(v, 1, 100000, x) == 0) return 0;
    snprintf(msg, n, "expected 'auto' or a number of steps 1..100000, got '%s'", v);
    return -1;
}

#define P(m) offsetof(predict_opts, m)
static const cli_opt k_opts[] = {
    CLI_ROW_WORM(P(r), "worm to use (default: the first worm with skeletons)"),
    {"--model", NULL, "linear|power", CLI_CHOICE, P(model), .choices = "linear|power", .values = k_models,
     .show = "--model linear|power", .help = "force law (default linear)"},
    {"--ratio", NULL, "K|fit", CLI_CALL, 0, .fn = opt_ratio,
     .help = "linear model: drag ratio K = alpha_n/alpha_t > 0, or fit it\n"
             "(default fit; 100 for posture-only input, which has no\n"
             "observed path to fit to)"},
    {"--phi", NULL, "P|fit", CLI_CALL, 0, .fn = opt_phi,
     .help = "power law: scale phi > 0 of Rabets et al.'s parameters\n"
             "(beta_t phi, beta_n/phi, gamma_t/phi, gamma_n phi), or fit it\n"
             "(default 1)"},
    {"--agar", NULL, "PCT", CLI_CALL, P(agar_pct), .fn = opt_agar,
     .help = "power law: agar concentration, % (default 2, as Keaveny &\n"
             "Brown): Rabets et al. 2014's table (1-6 %) interpolated"},
    {"--power-units", NULL, "U", CLI_CHOICE, P(power_units), .choices = "physical|body-per-frame",
     .values = k_units,
     .help = "power law: physical (default; the coefficients with velocities\n"
             "in um/s, as Rabets measured them: Fig4_SCRIPT.m's converted\n"
             "prediction) or body-per-frame (velocities in body lengths per\n"
             "frame: the reference's unconverted family, used by its phi fit;\n"
             "the result then depends on the frame rate)"},
    CLI_ROW_FIT_METHOD(P(r)),
    CLI_ROW_MAX_GAP(P(r), "a gap without skeletons longer than S seconds splits the\n"
                          "recording into separately predicted segments (default 1)"),
    CLI_ROW_MAX_FRAMES(P(r)),
    CLI_ROW_MAX_MEMORY(P(r)),
    CLI_ROW_FRAMES(P(r), "use only the first N frames (time points) of the file"),
    CLI_ROW_BODY_FRAME(P(r), "integrate the path in the body frame (modes2movement)"),
    CLI_ROW_LAB_FRAME(P(r), "integrate frame by frame in the lab frame (Crawl_Model)\n"
                            "(default: body frame for posture-only input, else lab frame)"),
    {"--substeps", NULL, "N|auto", CLI_CALL, P(substeps), .fn = opt_substeps,
     .help = "body-frame integration: interpolate the postures to N steps\n"
             "per frame interval (segment directions, lengths and the centre\n"
             "of mass); auto (default) doubles N from 1 until the heading\n"
             "change and the end point are converged to 1 %; lab-frame\n"
             "integration is frame by frame (the reference's scheme)"},
    {"--time-scheme", NULL, "S", CLI_CHOICE, P(scheme), .choices = "midpoint|reference", .values = k_schemes,
     .help = "body-frame integration: midpoint (default; every step on the\n"
             "posture interpolated halfway through it, second order in time)\n"
             "or reference (modes2movement's frame-by-frame scheme, first\n"
             "order; with --substeps 1 the reference's numbers)"},
    {"--estimator", NULL, "E", CLI_CHOICE, P(robust), .choices = "reference|robust",
     .help = "linear model: reference (default) or robust: also the noise-robust\n"
             "K (the force balance of every frame with an instrument from other\n"
             "frames, the tracking noise estimated from the data; README) with\n"
             "its 95 % interval, or 'cannot tell' where the data do not\n"
             "determine K to 10 %; the path is still predicted at the\n"
             "reference's K (or the given one)"},
    {"--window", NULL, "S", CLI_DOUBLE, P(window_s), 0, 1e6, .flags = CLI_LO_OPEN, .expect = "a window length > 0 s",
     .help = "also fit K in sliding windows of S seconds (for recordings whose\n"
             "behaviour changes): each window's K and its 95 % interval, into\n"
             "--window-csv and/or --window-plot"},
    {"--window-step", NULL, "S", CLI_DOUBLE, P(window_step_s), 0, 1e6, .flags = CLI_LO_OPEN,
     .expect = "a step > 0 s", .help = "step between the windows' starts (default: half a window)"},
    {"--window-robust", NULL, NULL, CLI_FLAG, P(window_robust),
     .help = "fit the windows with the noise-robust estimator (its K is empty\n"
             "where the data do not determine it to 10 %)"},
    {"--window-csv", NULL, "FILE", CLI_STR, P(window_csv), .flags = CLI_NONEMPTY, .expect = "file name",
     .help = "the windows as CSV: t0_s,t1_s,t_mid_s,frames,K,K_estimate,K_lo,K_hi,\n"
             "diverged,resolved ('-' = stdout)"},
    {"--window-plot", NULL, "FILE.png", CLI_STR, P(window_plot), .flags = CLI_NONEMPTY | CLI_NOT_DASH,
     .expect = "file name", .help = "the windows' K and intervals against time"},
    CLI_ROW_BASIS(P(r), "eigenworm basis .mat for eigenworm input\n"
                        "(default: eigenWorms.mat beside FILE)"),
    CLI_ROWS_CALIB(P(r)),
    {"--output", "-o", "FILE", CLI_STR, P(out), .flags = CLI_NONEMPTY, .expect = "file name",
     .help = "write the path as CSV with columns\n"
             "frame,t_s,obs_x_um,obs_y_um,pred_x_um,pred_y_um\n"
             "(centre of mass relative to the first observed one, um;\n"
             "observed columns empty for posture-only input); '-' = stdout"},
    {"--json", NULL, NULL, CLI_FLAG, P(json),
     .help = "print one JSON object on stdout: model, ratio, phi, diverged,\n"
             "frames, segments, fit_error, obs_distance_um, pred_distance_um,\n"
             "seconds, then file, worm, strain, format, fit_method, fit_evals,\n"
             "nonconverged, body_frame, posture_only, length_um, fps,\n"
             "frames_filled, frames_dropped, ratio_lo, ratio_hi, phi_lo, phi_hi\n"
             "(the fitted parameter's 95 % interval; *_hi null and\n"
             "*_hi_bounded false when it has no upper bound), interval,\n"
             "undulation_period_s, interval_blocks, heading_change_deg (the\n"
             "integrated predicted rotation), substeps, time_scheme,\n"
             "substeps_converged, power_units, agar_pct"},
    {"--plot", NULL, "FILE.png", CLI_STR, P(plot), .flags = CLI_NONEMPTY | CLI_NOT_DASH, .expect = "file name",
     .help = "draw the observed path and the predictions at the best-fit (or\n"
             "given) parameters, at K = 7 and at no slip (K = 1e6)"},
    {"--plot-size", NULL, "WxH", CLI_SIZE, P(plot_size), 64, 8000, .help = "size of the plot in pixels (default 900x700)"},
};
#undef P

static const cli_cmd k_cmd = {
    CMD, "usage: wormcrawl predict FILE [options]",
    "Predict a worm's centre-of-mass path from its postures with resistive force theory\n"
    "(Keaveny & Brown 2017) and compare it with the observed path. FILE: WCON (.wcon, .zip),\n"
    "Worm Tracker 2 features .mat, Tierpsy .hdf5, eigenworm .mat, .npy kymogram or CSV.\n",
    k_opts, CLI_NOPTS(k_opts),
    "Without -o and --json a short summary is printed. Output files are written atomically and\n"
    "together (all or none); an output that is FILE itself (even through a link) is refused.\n"
    "Exit status: 0 ok, 1 unreadable input or failed prediction, 2 bad usage.\n",
    1, 1, "missing FILE argument", "unexpected argument '%s'"};

/* Returns -1 when parsing succeeded, else the exit code to return. */
static int parse_args(int argc, char **argv, predict_opts *o) {
    memset(o, 0, sizeof *o);
    o->r = cli_rft_opts_default();
    o->model = RFT_MODEL_LINEAR;
    o->ratio_fit = 1;
    o->ratio = NAN;
    o->phi = 1.0;
    o->agar_pct = 2.0;
    o->power_units = RFT_POWER_PHYSICAL;
    o->substeps = 0;
    o->scheme = RFT_TIME_MIDPOINT;
    o->plot_size[0] = 900;
    o->plot_size[1] = 700;
    cli_args a;
    int rc = cli_parse(&k_cmd, argc, argv, o, &a);
    if (rc >= 0) return rc;
    o->file = a.pos[0];
    int power_opt = cli_given(&k_cmd, &a, "--agar") || cli_given(&k_cmd, &a, "--power-units");
    cli_args_free(&a);
    if (o->model == RFT_MODEL_LINEAR && power_opt)
        return cli_usage_error(CMD, "--agar, --power-units: apply to --model power only");
    if ((o->window_csv || o->window_plot || o->window_robust || o->window_step_s > 0) && !(o->window_s > 0))
        return cli_usage_error(CMD, "--window-csv, --window-plot, --window-step, --window-robust: need --window S");
    if (o->window_s > 0 && !o->window_csv && !o->window_plot)
        return cli_usage_error(CMD, "--window: give --window-csv FILE and/or --window-plot FILE.png");
    if (o->robust && o->model != RFT_MODEL_LINEAR)
        return cli_usage_error(CMD, "--estimator robust: fits K of the linear model only");
    if (o->window_s > 0 && o->model != RFT_MODEL_LINEAR)
        return cli_usage_error(CMD, "--window: fits K of the linear model only");
    if (o->window_csv && strcmp(o->window_csv, "-") == 0 && (o->json || (o->out && strcmp(o->out, "-") == 0)))
        return cli_usage_error(CMD, "--window-csv: '-' (stdout) cannot be combined with --json or -o -");
    if (o->substeps > 1 && o->r.body_frame == 0)
        return cli_usage_error(CMD, "--substeps: lab-frame integration is frame by frame (use --body-frame)");
    if (o->json && o->out && strcmp(o->out, "-") == 0)
        return cli_usage_error(CMD, "-o: '-' (stdout) cannot be combined with --json");
    if (o->model == RFT_MODEL_POWER && o->ratio_given)
        return cli_usage_error(CMD, "--ratio: applies to --model linear only");
    if (o->model == RFT_MODEL_LINEAR && o->phi_given)
        return cli_usage_error(CMD, "--phi: applies to --model power only");
    return -1;
}

static rft_predict_def make_def(const predict_opts *o, int use_main) {
    rft_predict_def d = rft_predict_default_def();
    d.fit.method = (rft_fit_method)o->r.method;
    d.body_frame = o->r.body_frame;
    d.substeps = o->substeps;
    d.time_scheme = (rft_time_scheme)o->scheme;
    if (!use_main) return d; /* caller fills a fixed linear K */
    d.model = (rft_model)o->model;
    if (o->model == RFT_MODEL_LINEAR) {
        d.fit_ratio = o->ratio_fit;
        if (!o->ratio_fit) d.ratio = o->ratio;
        d.fit_phi = 0;
    } else {
        d.fit_ratio = 0;
        d.fit_phi = o->phi_fit;
        if (!o->phi_fit) d.phi = o->phi;
        rft_power_agar(o->agar_pct, &d.power, NULL, 0); /* range checked when parsed */
        d.power_units = (rft_power_units)o->power_units;
    }
    return d;
}

static const char *method_name(rft_fit_method m) {
    return m == RFT_FIT_NELDER_MEAD ? "nelder-mead" : "brent";
}

static void fmt_k(char *b, size_t n, double k) {
    if (!isfinite(k))
        snprintf(b, n, "?");
    else if (k >= 1e4)
        snprintf(b, n, "%.3g", k);
    else
        snprintf(b, n, "%.4g", k);
}

/* "K > 244", "K 45.1-52.3", ... for a 95 % interval (NaN: none) */
static void interval_text(char *b, size_t n, const char *name, double lo, double hi) {
    if (isnan(lo) || isnan(hi))
        snprintf(b, n, "no interval (the recording holds too few undulation periods)");
    else if (isinf(hi) && !(lo > 0))
        snprintf(b, n, "%s not determined (every value in the fitted range fits)", name);
    else if (isinf(hi))
        snprintf(b, n, "%s > %.4g (no upper bound)", name, lo);
    else if (!(lo > 0))
        snprintf(b, n, "%s < %.4g (no lower bound)", name, hi);
    else
        snprintf(b, n, "%s %.4g-%.4g", name, lo, hi);
}

/* --estimator robust: its answer and diagnostics */
typedef struct robust_out {
    rft_fit_result res;
    rft_robust_info info;
} robust_out;

/* The --json object. 0, or -1 when stdout cannot be written. */
static int print_json(const predict_opts *op, const predict_result *r, const robust_out *rb) {
    const predict_opts o = *op;
    const rft_prediction pred = r->pred;
    const rft_track tr = r->track;
    const io_recording rec = r->rec;
    const io_worm *w = &rec.worms[r->worm];
    const double seconds = r->seconds;
    const int body_frame = r->body_frame, fitted = r->fitted;
    cli_json cj;
    wc_json *g = cli_json_open(&cj);
    wc_json_obj(g);
    wc_json_key(g, "model");
    wc_json_str(g, pred.model == RFT_MODEL_POWER ? "power" : "linear");
    wc_json_key(g, "ratio");
    wc_json_num(g, pred.model == RFT_MODEL_LINEAR ? pred.ratio : NAN);
    wc_json_key(g, "phi");
    wc_json_num(g, pred.model == RFT_MODEL_POWER ? pred.phi : NAN);
    wc_json_key(g, "diverged");
    wc_json_bool(g, pred.diverged);
    wc_json_key(g, "frames");
    wc_json_int(g, pred.nrows);
    wc_json_key(g, "segments");
    wc_json_int(g, pred.nsegments);
    wc_json_key(g, "fit_error");
    wc_json_num(g, pred.fit_error);
    wc_json_key(g, "obs_distance_um");
    wc_json_num(g, w->posture_only ? NAN : pred.obs_distance_um);
    wc_json_key(g, "pred_distance_um");
    wc_json_num(g, pred.pred_distance_um);
    wc_json_key(g, "seconds");
    wc_json_num(g, seconds);
    wc_json_key(g, "file");
    wc_json_str(g, o.file);
    wc_json_key(g, "worm");
    wc_json_str(g, w->id);
    wc_json_key(g, "strain");
    wc_json_str(g, rec.strain[0] ? rec.strain : NULL);
    wc_json_key(g, "format");
    wc_json_str(g, rec.format);
    wc_json_key(g, "fit_method");
    wc_json_str(g, fitted ? method_name((rft_fit_method)o.r.method) : NULL);
    wc_json_key(g, "fit_evals");
    wc_json_int(g, pred.fit_evals);
    wc_json_key(g, "nonconverged");
    wc_json_int(g, pred.nonconverged);
    wc_json_key(g, "body_frame");
    wc_json_bool(g, body_frame);
    wc_json_key(g, "posture_only");
    wc_json_bool(g, w->posture_only);
    wc_json_key(g, "length_um");
    wc_json_num(g, tr.length_um);
    wc_json_key(g, "fps");
    wc_json_num(g, tr.dt_s > 0 ? 1.0 / tr.dt_s : NAN);
    wc_json_key(g, "frames_filled");
    wc_json_int(g, tr.nfilled);
    wc_json_key(g, "frames_dropped");
    wc_json_int(g, tr.ndropped);
    {
        const int lin = pred.model == RFT_MODEL_LINEAR;
        const double lo[2] = {lin ? pred.ratio_lo : NAN, lin ? NAN : pred.phi_lo};
        const double hi[2] = {lin ? pred.ratio_hi : NAN, lin ? NAN : pred.phi_hi};
        const char *kl[2] = {"ratio_lo", "phi_lo"}, *kh[2] = {"ratio_hi", "phi_hi"};
        const char *kb[2] = {"ratio_hi_bounded", "phi_hi_bounded"};
        for (int j = 0; j < 2; j++) {
            wc_json_key(g, kl[j]);
            wc_json_num(g, lo[j]);
            wc_json_key(g, kh[j]);
            wc_json_num(g, hi[j]); /* infinite: null, with *_hi_bounded false */
            wc_json_key(g, kb[j]);
            if (isnan(hi[j])) wc_json_str(g, NULL);
            else wc_json_bool(g, isfinite(hi[j]));
        }
        char it[160];
        interval_text(it, sizeof it, lin ? "K" : "phi", lo[lin ? 0 : 1], hi[lin ? 0 : 1]);
        wc_json_key(g, "interval");
        wc_json_str(g, fitted ? it : NULL);
        wc_json_key(g, "undulation_period_s");
        wc_json_num(g, pred.period_s);
        if (rb) {
            wc_json_key(g, "ratio_robust");
            wc_json_num(g, rb->res.value); /* null: cannot tell */
            wc_json_key(g, "ratio_robust_estimate");
            wc_json_num(g, rb->info.estimate);
            wc_json_key(g, "ratio_robust_lo");
            wc_json_num(g, rb->res.lo);
            wc_json_key(g, "ratio_robust_hi");
            wc_json_num(g, rb->res.hi);
            wc_json_key(g, "ratio_robust_hi_bounded");
            if (isnan(rb->res.hi)) wc_json_str(g, NULL);
            else wc_json_bool(g, isfinite(rb->res.hi));
            wc_json_key(g, "noise_um");
            wc_json_num(g, rb->info.noise_um);
        }
        wc_json_key(g, "interval_blocks");
        wc_json_int(g, pred.nblocks);
    }
    wc_json_key(g, "heading_change_deg");
    wc_json_num(g, pred.nrows > 0 ? pred.pred_theta[pred.nrows - 1] * 180.0 / M_PI : NAN);
    wc_json_key(g, "substeps");
    wc_json_int(g, pred.substeps);
    wc_json_key(g, "time_scheme");
    wc_json_str(g, !body_frame ? "reference" : o.scheme == RFT_TIME_MIDPOINT ? "midpoint" : "reference");
    wc_json_key(g, "substeps_converged");
    if (pred.substeps_converged < 0)
        wc_json_str(g, NULL);
    else
        wc_json_bool(g, pred.substeps_converged);
    wc_json_key(g, "power_units");
    wc_json_str(g, pred.model != RFT_MODEL_POWER ? NULL
                    : o.power_units == RFT_POWER_PHYSICAL ? "physical" : "body-per-frame");
    wc_json_key(g, "agar_pct");
    wc_json_num(g, pred.model == RFT_MODEL_POWER ? o.agar_pct : NAN);
    wc_json_obj_end(g);
    return cli_json_close(&cj, stdout);
}

/* The short summary on stdout. */
static void print_summary(const predict_opts *op, const predict_result *r, const robust_out *rb) {
    const predict_opts o = *op;
    const rft_prediction pred = r->pred;
    const rft_track tr = r->track;
    const io_recording rec = r->rec;
    const io_worm *w = &rec.worms[r->worm];
    const double seconds = r->seconds;
    const int body_frame = r->body_frame, fitted = r->fitted;
    const int k_posture_default = r->posture_default;
    char kb[32];
    printf("%s, worm %s%s%s%s: %d frames in %d segment%s (%d filled, %d dropped)%s\n",
           o.file, w->id, rec.strain[0] ? " (" : "", rec.strain, rec.strain[0] ? ")" : "",
           pred.nrows, pred.nsegments, pred.nsegments == 1 ? "" : "s", tr.nfilled, tr.ndropped,
           w->posture_only ? ", posture only" : "");
    if (pred.model == RFT_MODEL_LINEAR) {
        fmt_k(kb, sizeof kb, pred.ratio);
        printf("linear RFT, K = %s%s", kb,
               r->def.fit_ratio ? (pred.diverged ? " (fit diverged: no slip is best)" : " (fitted)")
                           : (k_posture_default ? " (default for posture-only input)" : " (given)"));
    } else {
        const int at_end = r->def.fit_phi && o.r.method != RFT_FIT_NELDER_MEAD &&
                           (pred.phi >= RFT_PHI_FIT_MAX * (1 - 1e-6) || pred.phi <= RFT_PHI_FIT_MIN * (1 + 1e-6));
        printf("power-law RFT, phi = %.4g%s", pred.phi,
               at_end ? " (fitted: at the end of the searched range, not determined)"
                      : r->def.fit_phi ? " (fitted)" : " (given)");
    }
    if (fitted) printf(" by %s in %d evaluations", method_name((rft_fit_method)o.r.method), pred.fit_evals);
    printf(", fit error %.4g (L/frame)^2", pred.fit_error);
    if (pred.model == RFT_MODEL_POWER && pred.nonconverged)
        printf("; Newton did not converge in %d frame%s", pred.nonconverged, pred.nonconverged == 1 ? "" : "s");
    printf("\n");
    if (fitted) {
        const int lin = pred.model == RFT_MODEL_LINEAR;
        char it[160];
        interval_text(it, sizeof it, lin ? "K" : "phi", lin ? pred.ratio_lo : pred.phi_lo,
                      lin ? pred.ratio_hi : pred.phi_hi);
        printf("95 %% interval: %s; %d blocks of %.2f s (undulation period %.2f s)\n", it, pred.nblocks,
               pred.block_s, pred.period_s);
    }
    if (rb) {
        char it[160];
        interval_text(it, sizeof it, "K", rb->res.lo, rb->res.hi);
        if (rb->res.resolved)
            printf("robust estimator: K = %.4g, 95 %% interval %s; tracking noise %.2f um\n", rb->res.value,
                   it + 2, rb->info.noise_um);
        else
            printf("robust estimator: cannot tell K to 10 %% (estimate %.4g; 95 %% interval: %s); tracking noise "
                   "%.2f um\n", rb->info.estimate, it, rb->info.noise_um);
    }
    if (!w->posture_only)
        printf("path length: observed %.1f um, predicted %.1f um (%.1f %%); %s integration\n",
               pred.obs_distance_um, pred.pred_distance_um,
               pred.obs_distance_um > 0 ? 100.0 * pred.pred_distance_um / pred.obs_distance_um : NAN,
               body_frame ? "body-frame" : "lab-frame");
    else
        printf("path length: predicted %.1f um; %s integration\n", pred.pred_distance_um,
               body_frame ? "body-frame" : "lab-frame");
    printf("computed in %.3f s%s%s\n", seconds, o.plot ? "; plot: " : "", o.plot ? o.plot : "");
}

/* --window: the windows' fits into --window-csv and --window-plot (atomic). 0, or -1 with err. */
/* The windows' table and plot, added to the command's transaction (committed with the others). */
static int write_windows(const predict_opts *o, const predict_result *r, wc_txn *txn, char *err, size_t errlen) {
    rft_window_def wd = rft_window_default_def();
    wd.window_s = o->window_s;
    wd.step_s = o->window_step_s;
    wd.robust = o->window_robust;
    wd.fit.method = RFT_FIT_BRENT;
    rft_window_row *wr = NULL;
    int nw = 0, rc = 0;
    if (predict_windows(r, o->file, &wd, &wr, &nw, err, errlen) != WC_OK) return -1;
    FILE *f = NULL;
    if (o->window_csv && strcmp(o->window_csv, "-") == 0) {
        if (predict_windows_csv(wr, nw, stdout) != 0) {
            snprintf(err, errlen, "stdout: write failed");
            rc = -1;
        }
    } else if (o->window_csv) {
        if (wc_txn_file(txn, o->window_csv, &f, err, errlen) != WC_OK) rc = -1;
        else if (predict_windows_csv(wr, nw, f) != 0) {
            snprintf(err, errlen, "%s: write failed", o->window_csv);
            rc = -1;
        }
    }
    if (rc == 0 && o->window_plot) {
        char title[600], perr[256];
        snprintf(title, sizeof title, "%s: K in %g s windows%s", wc_path_base(o->file), o->window_s,
                 o->window_robust ? " (robust estimator)" : "");
        if (wc_txn_file(txn, o->window_plot, &f, err, errlen) != WC_OK) rc = -1;
        else if (predict_windows_plot(wr, nw, title, f, perr, sizeof perr) != 0) {
            snprintf(err, errlen, "%s: %s", o->window_plot, perr);
            rc = -1;
        }
    }
    free(wr);
    return rc;
}

int cmd_predict(int argc, char **argv) {
    predict_opts o;
    int rc = parse_args(argc, argv, &o);
    if (rc >= 0) return rc;

    char err[1024] = "";
    predict_def d = predict_default_def();
    d.read = cli_read_def(&o.r);
    d.max_gap_s = o.r.max_gap_s;
    d.rft = make_def(&o, 1);
    if (o.ratio_given) d.posture_only_ratio = 0; /* an explicit --ratio fit is not replaced */
    predict_result r;
    int prc = predict_file(o.file, &d, &r, err, sizeof err);
    if (prc == WC_ELIMIT) cli_limit_hint(err, sizeof err);
    if (!o.r.worm && r.rec.nworms > 1 && !o.json)
        fprintf(stderr, "wormcrawl predict: note: %s has %d worms; using worm %s (choose with --worm)\n", o.file,
                r.rec.nworms, r.rec.worms[r.worm].id);
    if (r.posture_default && !o.json)
        fprintf(stderr, "wormcrawl predict: note: %s has postures only, so K cannot be fitted; "
                        "using K = %g (choose with --ratio)\n", o.file, d.posture_only_ratio);
    /* one transaction: the plot and the table are renamed into place together, once both are
     * written; neither may be the input (or the basis) itself, even through a link */
    wc_txn *txn = NULL;
    FILE *fcsv = NULL, *fpng = NULL;
    int status = CLI_EXIT_RUNTIME;
    if (prc != 0) goto fail;
    if (o.plot || o.out || (o.window_csv && strcmp(o.window_csv, "-") != 0) || o.window_plot) {
        if (!(txn = wc_txn_begin()) || wc_txn_input(txn, o.file) != WC_OK ||
            (o.r.basis && wc_txn_input(txn, o.r.basis) != WC_OK)) {
            snprintf(err, sizeof err, "wormcrawl predict: out of memory");
            goto fail;
        }
    }
    if (o.window_s > 0 && write_windows(&o, &r, txn, err, sizeof err) != 0) goto fail;
    robust_out rbo, *rb = NULL;
    if (o.robust) {
        rft_fit_def fd = rft_fit_default_def();
        if (rft_fit_linear_robust_ex(&r.track, NULL, &fd, &rbo.res, &rbo.info) != WC_OK) {
            snprintf(err, sizeof err, "%s: worm %s: the robust fit failed", o.file, r.rec.worms[r.worm].id);
            goto fail;
        }
        rb = &rbo;
    }
    if (o.plot) {
        if (wc_txn_file(txn, o.plot, &fpng, err, sizeof err) != WC_OK) goto fail;
        char perr[768];
        if (predict_figure(&r, o.file, o.plot_size[0], o.plot_size[1], fpng, perr, sizeof perr) != 0) {
            snprintf(err, sizeof err, "%s: %s", o.plot, perr);
            goto fail;
        }
    }
    if (o.out) {
        if (wc_txn_file(txn, o.out, &fcsv, err, sizeof err) != WC_OK) goto fail;
        if (predict_write_csv(&r.pred, fcsv) != 0) {
            snprintf(err, sizeof err, "%s: write failed", o.out);
            goto fail;
        }
    }
    if (txn) {
        wc_txn *t = txn;
        txn = NULL;
        if (wc_txn_commit(t, err, sizeof err) != WC_OK) goto fail;
    }
    if (o.json) {
        if (print_json(&o, &r, rb) != 0) {
            snprintf(err, sizeof err, "stdout: write failed");
            goto fail;
        }
    } else if (!o.out || strcmp(o.out, "-") != 0) {
        print_summary(&o, &r, rb);
    }
    status = CLI_EXIT_OK;
    goto done;

fail:
    fprintf(stderr, "%s\n", err[0] ? err : "wormcrawl predict: failed");
    wc_txn_abort(txn);
done:
    predict_result_free(&r);
    return status;
}
