/* cmd_calibrate.c — `wormcrawl calibrate RECORDING [-o fitted.scene]`: fit a scene's muscle drive
 * to a recording's postures (the pipeline is calibrate_fit, calibrate/calibrate.c), write the scene
 * and print how the fitted simulation's gait compares with the recording's. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "calibrate/calibrate.h"
#include "app/cli_util_priv.h"
#include "app/commands_priv.h"

#define CMD "calibrate"

typedef struct calibrate_opts {
    cli_rft_opts r; /* worm, max_frames, basis, calibration */
    const char *out, *base, *medium;
    int iterations, json, quiet;
    double tolerance, seconds, duration;
} calibrate_opts;

#define O(m) offsetof(calibrate_opts, m)
static const cli_opt k_opts[] = {
    {"--output", "-o", "OUT.scene", CLI_STR, O(out), .flags = CLI_NONEMPTY | CLI_NOT_DASH, .expect = "file name",
     .help = "write the fitted scene there (default: to stdout, the report to stderr)"},
    {"--scene", NULL, "BASE", CLI_STR, O(base), .flags = CLI_NONEMPTY, .expect = "scene file",
     .help = "start from this scene's body, drag and muscles (default: the built-in\n"
             "defaults, those of scenes/forward.scene)"},
    {"--medium", NULL, "NAME", CLI_STR, O(medium), .flags = CLI_NONEMPTY, .expect = "medium name",
     .help = "drag.medium of the fitted scene (default: the base scene's, agar-2pct)"},
    {"--iterations", NULL, "N", CLI_INT, O(iterations), 1, 50, .help = "simulations at most (default 8)"},
    {"--tolerance", NULL, "X", CLI_DOUBLE, O(tolerance), 0, 1, .flags = CLI_LO_OPEN,
     .help = "stop when frequency, wavelength and the head and tail curvature\n"
             "amplitudes agree within this fraction (default 0.01)"},
    {"--seconds", NULL, "S", CLI_DOUBLE, O(seconds), 0, 1e5, .flags = CLI_LO_OPEN,
     .help = "simulated time per iteration, s (default 10 s or 6 periods)"},
    {"--duration", NULL, "S", CLI_DOUBLE, O(duration), 0, 1e5, .flags = CLI_LO_OPEN,
     .help = "run.duration_s of the fitted scene (default: the recording's, at most 120 s)"},
    CLI_ROW_WORM(O(r), "which worm of a multi-worm file (default: the first with skeletons)"),
    CLI_ROW_FRAMES(O(r), "use at most the first N frames"),
    CLI_ROW_BASIS(O(r), "eigenworm basis .mat: for eigenworm input, and for the eigenworm\n"
                        "distributions of the report (default: eigenWorms.mat beside the\n"
                        "recording, else ../shared/data/eigenworms/eigenWorms.mat)"),
    CLI_ROWS_CALIB(O(r)),
    {"--json", NULL, NULL, CLI_FLAG, O(json), .help = "the report as one JSON object"},
    {"--quiet", "-q", NULL, CLI_FLAG, O(quiet), .help = "no report"},
};
#undef O

static const cli_cmd k_cmd = {
    CMD, "usage: wormcrawl calibrate RECORDING [-o fitted.scene] [options]",
    "Fit a simulated worm to a recorded one: the muscle drive of a scene -- the travelling wave's\n"
    "frequency, wavelength, amplitude at the head and its ratio at the tail, in the recording's\n"
    "direction -- is fitted so that the simulation's gait, measured exactly as the recording's,\n"
    "has the recording's frequency, wavelength along the body and curvature amplitude profile.\n"
    "Each iteration simulates the scene and corrects the drive by the ratio of the recorded to the\n"
    "simulated measure (the body, the muscles' lag and the medium make them differ). Speed and\n"
    "path are not fitted: they follow from the mechanics. `wormcrawl run fitted.scene` reproduces\n"
    "the gait; `wormcrawl compare RECORDING RUN/worm.wcon` checks it.\n"
    "RECORDING: any file `predict` reads (WCON, Worm Tracker 2 .mat, Tierpsy HDF5, eigenworm .mat,\n"
    ".npy kymogram, CSV).\n",
    k_opts, CLI_NOPTS(k_opts),
    "The scene is written atomically and never over RECORDING.\n"
    "Exit status: 0 ok (also when the fit stopped short of the tolerance: the report says so),\n"
    "1 unreadable input, nothing to fit or the scene could not be written, 2 bad usage.\n",
    1, 1, "no RECORDING given", "more than one recording given ('%s')"};

static void row(FILE *f, const char *name, double rec, double sim, const char *fmt) {
    char a[32], b[32], q[32];
    snprintf(a, sizeof a, isfinite(rec) ? fmt : "-", rec);
    snprintf(b, sizeof b, isfinite(sim) ? fmt : "-", sim);
    snprintf(q, sizeof q, isfinite(rec) && isfinite(sim) && rec != 0 ? "%+.1f %%" : "-", 100 * (sim / rec - 1));
    fprintf(f, "  %-34s %12s %12s %10s\n", name, a, b, q);
}

static void report_text(FILE *f, const calibrate_gait *t, const calibrate_result *r, const calibrate_match *m) {
    const sim_kinematics *a = &t->kin, *b = &r->sim.kin;
    fprintf(f, "calibrate: %s (worm %s): %s after %d simulation%s (largest difference %.2f %%)\n", t->file, t->worm,
            r->converged ? "converged" : "stopped short of the tolerance", r->iterations,
            r->iterations == 1 ? "" : "s", 100 * r->max_rel_error);
    fprintf(f, "  drive: %s wave, %.4g Hz, wavelength %.4g L, %.4g /L at the head, tail ratio %.3g\n",
            r->direction < 0 ? "reversal (tail -> head)" : "forward (head -> tail)", r->frequency_hz, r->wavelength_L,
            r->amplitude_per_L, r->tail_ratio);
    fprintf(f, "  %-34s %12s %12s %10s\n", "measure", "recording", "simulated", "sim/rec");
    row(f, "frequency_hz (fitted)", a->frequency_hz, b->frequency_hz, "%.4g");
    row(f, "wavelength_body_lengths (fitted)", a->wavelength_body_lengths, b->wavelength_body_lengths, "%.4g");
    row(f, "head_amplitude_per_L (fitted)", t->amp_head_per_L, r->sim.amp_head_per_L, "%.4g");
    row(f, "tail_amplitude_per_L (fitted)", t->amp_tail_per_L, r->sim.amp_tail_per_L, "%.4g");
    row(f, "mean_amplitude_per_L", t->amp_mean_per_L, r->sim.amp_mean_per_L, "%.4g");
    row(f, "curvature_amplitude_per_L", a->curvature_amplitude_per_L, b->curvature_amplitude_per_L, "%.4g");
    row(f, "mean_speed_um_s", a->mean_speed_um_s, b->mean_speed_um_s, "%.4g");
    row(f, "slip", a->slip, b->slip, "%.4g");
    if (m->kymo_ok)
        fprintf(f, "  kymogram correlation %.3f (lag %.3g s, overlap %.3g s; RMS curvature difference %.3g /L)\n",
                m->kymo.correlation, m->kymo.lag_s, m->kymo.overlap_s, m->kymo.rms_diff_per_L);
    if (m->eigen_ok)
        for (int k = 0; k < CALIBRATE_NEIGEN; k++)
            fprintf(f, "  eigenworm a%d: recording median %+.3f (5-95 %% %+.3f..%+.3f), simulated %+.3f (%+.3f..%+.3f), KS %.3f\n",
                    k + 1, m->a[k].p50, m->a[k].p05, m->a[k].p95, m->b[k].p50, m->b[k].p05, m->b[k].p95, m->ks[k]);
    else
        fprintf(f, "  eigenworm distributions: SKIP: no eigenworm basis (--basis eigenWorms.mat)\n");
}

static void report_json(FILE *f, const calibrate_gait *t, const calibrate_result *r, const calibrate_match *m,
                        const char *scene_out) {
    wc_json j;
    wc_json_begin(&j, wc_write_stdio, f);
    wc_json_obj(&j);
    wc_json_kstr(&j, "recording", t->file);
    wc_json_kstr(&j, "worm", t->worm);
    wc_json_kstr(&j, "scene", scene_out);
    wc_json_kbool(&j, "converged", r->converged);
    wc_json_kint(&j, "iterations", r->iterations);
    wc_json_knum(&j, "max_rel_error", r->max_rel_error);
    wc_json_kstr(&j, "direction", r->direction < 0 ? "reversal" : "forward");
    wc_json_knum(&j, "frequency_hz", r->frequency_hz);
    wc_json_knum(&j, "wavelength_L", r->wavelength_L);
    wc_json_knum(&j, "amplitude_per_L", r->amplitude_per_L);
    wc_json_knum(&j, "tail_ratio", r->tail_ratio);
    const calibrate_gait *g[2] = {t, &r->sim};
    const char *names[2] = {"recorded", "simulated"};
    for (int i = 0; i < 2; i++) {
        wc_json_key(&j, names[i]);
        wc_json_obj(&j);
        wc_json_knum(&j, "frequency_hz", g[i]->kin.frequency_hz);
        wc_json_knum(&j, "wavelength_body_lengths", g[i]->kin.wavelength_body_lengths);
        wc_json_knum(&j, "head_amplitude_per_L", g[i]->amp_head_per_L);
        wc_json_knum(&j, "tail_amplitude_per_L", g[i]->amp_tail_per_L);
        wc_json_knum(&j, "mean_amplitude_per_L", g[i]->amp_mean_per_L);
        wc_json_knum(&j, "curvature_amplitude_per_L", g[i]->kin.curvature_amplitude_per_L);
        wc_json_knum(&j, "mean_speed_um_s", g[i]->kin.mean_speed_um_s);
        wc_json_knum(&j, "slip", g[i]->kin.slip);
        wc_json_obj_end(&j);
    }
    wc_json_knum(&j, "kymogram_correlation", m->kymo_ok ? m->kymo.correlation : NAN);
    wc_json_key(&j, "eigenworm_ks");
    if (m->eigen_ok) {
        wc_json_arr(&j);
        for (int k = 0; k < CALIBRATE_NEIGEN; k++) wc_json_num(&j, m->ks[k]);
        wc_json_arr_end(&j);
    } else {
        wc_json_null(&j);
    }
    wc_json_obj_end(&j);
    wc_json_end(&j);
    fputc('\n', f);
}

int cmd_calibrate(int argc, char **argv) {
    calibrate_opts o;
    memset(&o, 0, sizeof o);
    o.r = cli_rft_opts_default();
    cli_args a;
    int rc = cli_parse(&k_cmd, argc, argv, &o, &a);
    if (rc >= 0) return rc;
    const char *input = a.pos[0];
    char err[2048] = "";
    int status = CLI_EXIT_OK;
    scene *base = NULL;
    calibrate_basis basis = {0};
    calibrate_gait target;
    calibrate_result res;
    calibrate_match match;
    memset(&target, 0, sizeof target);
    memset(&res, 0, sizeof res);
    memset(&match, 0, sizeof match);
    io_read_def rd = cli_read_def(&o.r);
    char bpath[4096];
    const char *inputs[1] = {input};
    int have_basis = calibrate_basis_find(o.r.basis, inputs, 1, bpath, sizeof bpath) == WC_OK &&
                     calibrate_basis_load(bpath, &basis, err, sizeof err) == WC_OK;
    if (o.r.basis && !have_basis) {
        fprintf(stderr, "wormcrawl calibrate: %s\n", err[0] ? err : "--basis: cannot read the basis");
        status = CLI_EXIT_RUNTIME;
    }
    if (status == CLI_EXIT_OK && o.base) {
        base = malloc(sizeof *base);
        if (!base) snprintf(err, sizeof err, "out of memory");
        else scene_default(base);
        if (!base || scene_load(o.base, base, err, sizeof err) != WC_OK) status = CLI_EXIT_RUNTIME;
    }
    if (status == CLI_EXIT_OK &&
        calibrate_measure_file(input, &rd, have_basis ? &basis : NULL, &target, err, sizeof err) != WC_OK)
        status = CLI_EXIT_RUNTIME;
    if (status == CLI_EXIT_OK) {
        calibrate_def d = calibrate_default_def();
        d.base = base;
        d.medium = o.medium;
        if (o.iterations) d.max_iterations = o.iterations;
        if (o.tolerance > 0) d.tolerance = o.tolerance;
        d.seconds = o.seconds;
        d.duration_s = o.duration;
        if (calibrate_fit(&target, &d, &res, err, sizeof err) != WC_OK) status = CLI_EXIT_RUNTIME;
    }
    if (status == CLI_EXIT_OK && have_basis) {
        /* the fitted scene's gait again, with the eigenworm amplitudes, for the distributions */
        calibrate_gait sim;
        char why[1024] = "";
        if (calibrate_gait_of_scene(&res.sc, &basis, &sim, why, sizeof why) == WC_OK) {
            calibrate_gait_free(&res.sim);
            res.sim = sim;
        } else {
            fprintf(stderr, "wormcrawl calibrate: eigenworm distributions: %s\n", why);
        }
    }
    if (status == CLI_EXIT_OK) calibrate_compare(&target, &res.sim, &match, NULL, 0);
    if (status == CLI_EXIT_OK) {
        if (o.out) {
            wc_txn *t = wc_txn_begin();
            FILE *f = NULL;
            int w = !t ? wc_fail(WC_ENOMEM, err, sizeof err, "%s: out of memory", o.out) : wc_txn_input(t, input);
            if (w == WC_OK && o.base) w = wc_txn_input(t, o.base);
            if (w != WC_OK && !err[0]) snprintf(err, sizeof err, "%s: is an input of this command", o.out);
            if (w == WC_OK) w = wc_txn_file(t, o.out, &f, err, sizeof err);
            if (w == WC_OK && scene_write(&res.sc, f) != 0)
                w = wc_fail(WC_EWRITE, err, sizeof err, "%s: cannot write the scene", o.out);
            if (w == WC_OK) w = wc_txn_commit(t, err, sizeof err);
            else wc_txn_abort(t);
            if (w != WC_OK) status = CLI_EXIT_RUNTIME;
        } else if (scene_write(&res.sc, stdout) != 0) {
            snprintf(err, sizeof err, "stdout: cannot write the scene");
            status = CLI_EXIT_RUNTIME;
        }
    }
    if (status == CLI_EXIT_OK && !o.quiet) {
        FILE *rf = o.out ? stdout : stderr;
        if (o.json) report_json(rf, &target, &res, &match, o.out);
        else report_text(rf, &target, &res, &match);
    }
    if (status != CLI_EXIT_OK && err[0]) fprintf(stderr, "wormcrawl calibrate: %s\n", err);
    calibrate_result_free(&res);
    calibrate_gait_free(&target);
    calibrate_basis_free(&basis);
    free(base);
    cli_args_free(&a);
    return status;
}
