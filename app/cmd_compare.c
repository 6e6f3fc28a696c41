/* cmd_compare.c — `wormcrawl compare A B`: the kinematic measures of two recordings side by
 * side (e.g. simulated vs real), from the same function `run` uses (sim_kinematics_measure). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/cli_util_priv.h"
#include "app/commands_priv.h"
#include "calibrate/calibrate.h"
#include "io/io.h"
#include "sim/sim.h"

#define CMD "compare"

typedef struct compare_opts {
    const char *worm[2], *basis;
    int json, max_frames, min_frames;
    double fps[2], um_per_px[2]; /* A's and B's calibration overrides (0 = the file's) */
    cli_rft_opts lim; /* --max-frames, --max-memory */
} compare_opts;

#define C(m) offsetof(compare_opts, m)
static const cli_opt k_opts[] = {
    {"--worm-a", NULL, "ID", CLI_STR, C(worm[0]), .flags = CLI_NONEMPTY, .expect = "worm id",
     .show = "--worm-a ID, --worm-b ID", .help = "worm to use in A / B (default: the first)"},
    {"--worm-b", NULL, "ID", CLI_STR, C(worm[1]), .flags = CLI_NONEMPTY | CLI_HIDDEN, .expect = "worm id"},
    {"--frames", NULL, "N", CLI_INT, C(max_frames), 1, 1000000000, .expect = "a positive integer",
     .help = "read at most N frames of each"},
    {"--basis", NULL, "FILE", CLI_STR, C(basis), .flags = CLI_NONEMPTY, .expect = "file name",
     .help = "eigenworm basis .mat, for eigenworm input and the eigenworm distributions\n"
             "(default: eigenWorms.mat beside A or B, else\n"
             "../shared/data/eigenworms/eigenWorms.mat; none: the distributions are skipped)"},
    {"--json", NULL, NULL, CLI_FLAG, C(json), .help = "one JSON object {\"a\": {...}, \"b\": {...}} instead of the table"},
    {"--fps-a", NULL, "F", CLI_DOUBLE, C(fps[0]), 0, 1e6, CLI_LO_OPEN, .expect = "a frame rate > 0 (1/s)",
     .show = "--fps-a F, --fps-b F",
     .help = "A's / B's frame rate, 1/s: required for a file in frame numbers\n"
             "(uncalibrated Tierpsy: fps 1); else its times are rescaled to it"},
    {"--fps-b", NULL, "F", CLI_DOUBLE, C(fps[1]), 0, 1e6, CLI_LO_OPEN | CLI_HIDDEN, .expect = "a frame rate > 0 (1/s)"},
    {"--um-per-px-a", NULL, "P", CLI_DOUBLE, C(um_per_px[0]), 0, 1e6, CLI_LO_OPEN, .expect = "a pixel size > 0 (um)",
     .show = "--um-per-px-a P, --um-per-px-b P",
     .help = "A's / B's pixel size, um: required for a file in pixels (uncalibrated\n"
             "Tierpsy); replaces a Tierpsy file's microns_per_pixel"},
    {"--um-per-px-b", NULL, "P", CLI_DOUBLE, C(um_per_px[1]), 0, 1e6, CLI_LO_OPEN | CLI_HIDDEN,
     .expect = "a pixel size > 0 (um)"},
    {"--min-frames", NULL, "N", CLI_INT, C(min_frames), 1, INT_MAX,
     .help = "leave out worms tracked for fewer than N frames (multi-worm files)"},
    CLI_ROW_MAX_FRAMES(C(lim)),
    CLI_ROW_MAX_MEMORY(C(lim)),
};
#undef C

static const cli_cmd k_cmd = {
    CMD, "usage: wormcrawl compare A B [options]",
    "Print the kinematic measures of two recordings side by side: frames used, duration, body\n"
    "length, mean speed (signed, negative = tail first), undulation frequency, wavelength along\n"
    "the body, wave direction, curvature and tangent-angle amplitude, slip (speed / wave\n"
    "speed), heading change, the closest approach of the head to the tail region and how long\n"
    "it stays within 0.05 L of it. They are the numbers `wormcrawl run` writes to\n"
    "summary.json, computed by the same function. Then how well the two curvature kymograms\n"
    "match: B slid in time over A, the Pearson correlation of curvature along the body at the\n"
    "best lag, and there the RMS curvature difference and the RMS difference of the head-tail\n"
    "distance over time (sim_kymogram_correlate; e.g. a simulated omega turn against the\n"
    "recorded one of replay-omega). Then, given an eigenworm basis (Stephens et al. 2008), the\n"
    "distributions over the frames of the first four eigenworm amplitudes a1..a4 of A and B\n"
    "(median, 5 and 95 %% quantiles, SD) and their two-sample Kolmogorov-Smirnov distance.\n"
    "A and B may be any readable recording (WCON, Worm Tracker 2 .mat, Tierpsy HDF5, CSV,\n"
    "eigenworm .mat, .npy kymogram); posture-only inputs have no speed or slip.\n",
    k_opts, CLI_NOPTS(k_opts), "Exit status: 0 ok, 1 unreadable input or nothing to measure, 2 bad usage.\n",
    2, 2, "need two recordings A and B", "more than two recordings given"};

typedef struct row {
    const char *name;
    size_t off; /* offset of a double in sim_kinematics, or (size_t)-1 for specials */
    const char *fmt;
} row;

static const row k_rows[] = {
    {"duration_s", offsetof(sim_kinematics, duration_s), "%.4g"},
    {"body_length_um", offsetof(sim_kinematics, length_um), "%.5g"},
    {"mean_speed_um_s", offsetof(sim_kinematics, mean_speed_um_s), "%.5g"},
    {"frequency_hz", offsetof(sim_kinematics, frequency_hz), "%.4g"},
    {"wavelength_body_lengths", offsetof(sim_kinematics, wavelength_body_lengths), "%.4g"},
    {"curvature_amplitude_per_L", offsetof(sim_kinematics, curvature_amplitude_per_L), "%.4g"},
    {"amplitude", offsetof(sim_kinematics, amplitude), "%.4g"},
    {"slip", offsetof(sim_kinematics, slip), "%.4g"},
    {"heading_change_deg", offsetof(sim_kinematics, heading_change_deg), "%.4g"},
    {"min_head_tail_distance_body_lengths", offsetof(sim_kinematics, min_head_tail_distance_body_lengths), "%.4g"},
    {"head_tail_contact_s", offsetof(sim_kinematics, head_tail_contact_s), "%.4g"},
    {"path_length_um", offsetof(sim_kinematics, path_length_um), "%.5g"},
    {"max_overlap_um", offsetof(sim_kinematics, max_overlap_um), "%.4g"},
};
#define NROWS ((int)(sizeof k_rows / sizeof k_rows[0]))

static double get(const sim_kinematics *k, const row *r) {
    return *(const double *)((const char *)k + r->off);
}

static void cell(char *buf, size_t n, const char *fmt, double v) {
    if (!isfinite(v)) snprintf(buf, n, "-");
    else snprintf(buf, n, fmt, v);
}

static void emit_match(wc_json *g, const sim_kymo_match *km) {
    wc_json_obj(g);
    wc_json_key(g, "correlation"); wc_json_num(g, km->correlation);
    wc_json_key(g, "lag_s"); wc_json_num(g, km->lag_s);
    wc_json_key(g, "overlap_s"); wc_json_num(g, km->overlap_s);
    wc_json_key(g, "rms_curvature_difference_per_L"); wc_json_num(g, km->rms_diff_per_L);
    wc_json_key(g, "rms_head_tail_difference_L"); wc_json_num(g, km->head_tail_rms_L);
    wc_json_obj_end(g);
}

static void emit_dist(wc_json *g, const sim_dist *d) {
    wc_json_obj(g);
    wc_json_knum(g, "median", d->p50);
    wc_json_knum(g, "p05", d->p05);
    wc_json_knum(g, "p95", d->p95);
    wc_json_knum(g, "mean", d->mean);
    wc_json_knum(g, "sd", d->sd);
    wc_json_obj_end(g);
}

static void emit_eigen(wc_json *g, const calibrate_match *cm) {
    if (!cm->eigen_ok) {
        wc_json_null(g);
        return;
    }
    wc_json_arr(g);
    for (int k = 0; k < CALIBRATE_NEIGEN; k++) {
        wc_json_obj(g);
        wc_json_kint(g, "mode", k + 1);
        wc_json_key(g, "a");
        emit_dist(g, &cm->a[k]);
        wc_json_key(g, "b");
        emit_dist(g, &cm->b[k]);
        wc_json_knum(g, "ks_distance", cm->ks[k]);
        wc_json_obj_end(g);
    }
    wc_json_arr_end(g);
}

static void emit_json(wc_json *g, const calibrate_gait *m) {
    wc_json_obj(g);
    wc_json_key(g, "file"); wc_json_str(g, m->file);
    wc_json_key(g, "worm"); wc_json_str(g, m->worm);
    wc_json_key(g, "frames_used"); wc_json_int(g, m->kin.frames_used);
    wc_json_key(g, "wave_direction"); wc_json_int(g, m->kin.wave_direction);
    for (int i = 0; i < NROWS; i++) {
        wc_json_key(g, k_rows[i].name);
        wc_json_num(g, get(&m->kin, &k_rows[i]));
    }
    wc_json_obj_end(g);
}

int cmd_compare(int argc, char **argv) {
    compare_opts o;
    memset(&o, 0, sizeof o);
    o.lim = cli_rft_opts_default();
    cli_args args;
    int prc = cli_parse(&k_cmd, argc, argv, &o, &args);
    if (prc >= 0) return prc;
    const char *files[2] = {args.pos[0], args.pos[1]};
    cli_args_free(&args);
    const char *const *worms = o.worm;
    /* the eigenworm basis: --basis, else beside an input, else ../shared's (none: skipped) */
    char bpath[4096];
    calibrate_basis basis = {0};
    char err[2048] = "";
    int have_basis = calibrate_basis_find(o.basis, files, 2, bpath, sizeof bpath) == WC_OK &&
                     calibrate_basis_load(bpath, &basis, err, sizeof err) == WC_OK;
    if (o.basis && !have_basis) {
        fprintf(stderr, "wormcrawl compare: %s\n", err[0] ? err : "--basis: cannot read the basis");
        return CLI_EXIT_RUNTIME;
    }
    calibrate_gait m[2];
    memset(m, 0, sizeof m);
    for (int k = 0; k < 2; k++) {
        io_read_def rd = io_read_default_def();
        rd.worm = worms[k];
        rd.max_frames = o.max_frames;
        rd.eigen_basis = o.basis;
        rd.limit_frames = o.lim.limit_frames;
        rd.limit_bytes = o.lim.limit_bytes;
        rd.fps = o.fps[k];
        rd.um_per_px = o.um_per_px[k];
        rd.min_frames = o.min_frames;
        if (calibrate_measure_file(files[k], &rd, have_basis ? &basis : NULL, &m[k], err, sizeof err) != WC_OK) {
            fprintf(stderr, "wormcrawl compare: %s\n", err);
            calibrate_gait_free(&m[0]);
            calibrate_basis_free(&basis);
            return CLI_EXIT_RUNTIME;
        }
    }
    const int json = o.json;
    /* B slid over A in time (at least half of the shorter recording overlapping); eigenworms */
    calibrate_match cm;
    char kerr[512] = "";
    calibrate_compare(&m[0], &m[1], &cm, kerr, sizeof kerr);
    if (!cm.kymo_ok) fprintf(stderr, "wormcrawl compare: %s\n", kerr);
    const sim_kymo_match km = cm.kymo;
    int status = CLI_EXIT_OK;
    if (json) {
        cli_json cj;
        wc_json *g = cli_json_open(&cj);
        wc_json_obj(g);
        wc_json_key(g, "a");
        emit_json(g, &m[0]);
        wc_json_key(g, "b");
        emit_json(g, &m[1]);
        wc_json_key(g, "kymogram");
        emit_match(g, &km);
        wc_json_key(g, "eigenworms");
        emit_eigen(g, &cm);
        wc_json_obj_end(g);
        status = cli_json_close(&cj, stdout) ? CLI_EXIT_RUNTIME : CLI_EXIT_OK;
        calibrate_gait_free(&m[0]);
        calibrate_gait_free(&m[1]);
        calibrate_basis_free(&basis);
        return status;
    }
    printf("%-36s %16s %16s %10s\n", "measure", "A", "B", "B/A");
    printf("%-36s %16.16s %16.16s\n", "file", wc_path_base(files[0]), wc_path_base(files[1]));
    printf("%-36s %16s %16s\n", "worm", m[0].worm, m[1].worm);
    printf("%-36s %16d %16d\n", "frames_used", m[0].kin.frames_used, m[1].kin.frames_used);
    printf("%-36s %16s %16s\n", "wave_direction",
           m[0].kin.wave_direction > 0 ? "head->tail" : m[0].kin.wave_direction < 0 ? "tail->head" : "-",
           m[1].kin.wave_direction > 0 ? "head->tail" : m[1].kin.wave_direction < 0 ? "tail->head" : "-");
    for (int i = 0; i < NROWS; i++) {
        char a[32], b[32], q[32];
        double va = get(&m[0].kin, &k_rows[i]), vb = get(&m[1].kin, &k_rows[i]);
        cell(a, sizeof a, k_rows[i].fmt, va);
        cell(b, sizeof b, k_rows[i].fmt, vb);
        cell(q, sizeof q, "%.3g", va != 0 ? vb / va : NAN);
        printf("%-36s %16s %16s %10s\n", k_rows[i].name, a, b, q);
    }
    char c[32], l[32], ov[32], d[32], h[32];
    cell(c, sizeof c, "%.3f", km.correlation);
    cell(l, sizeof l, "%.3f", km.lag_s);
    cell(ov, sizeof ov, "%.3g", km.overlap_s);
    cell(d, sizeof d, "%.3g", km.rms_diff_per_L);
    cell(h, sizeof h, "%.3g", km.head_tail_rms_L);
    printf("kymogram correlation %s (B %s s later than A, %s s overlap); RMS difference: curvature %s /L, "
           "head-tail distance %s L\n", c, l, ov, d, h);
    if (cm.eigen_ok) {
        printf("eigenworm amplitudes (rad): median [5 %%, 95 %%] of A and B, Kolmogorov-Smirnov distance\n");
        for (int k = 0; k < CALIBRATE_NEIGEN; k++)
            printf("  a%d  A %+7.3f [%+7.3f, %+7.3f]  B %+7.3f [%+7.3f, %+7.3f]  KS %.3f\n", k + 1, cm.a[k].p50,
                   cm.a[k].p05, cm.a[k].p95, cm.b[k].p50, cm.b[k].p05, cm.b[k].p95, cm.ks[k]);
    } else {
        printf("eigenworm amplitudes: SKIP: no eigenworm basis (give --basis eigenWorms.mat)\n");
    }
    calibrate_gait_free(&m[0]);
    calibrate_gait_free(&m[1]);
    calibrate_basis_free(&basis);
    return status;
}
