/* test_calib.c — calibration overrides and what io_read does after any reader (io/io_calib.c):
 * an uncalibrated Tierpsy file (fps 1, pixels) refused with a message naming --fps / --um-per-px,
 * and read with them to the same recording as the calibrated file it was made from; overrides
 * that do not apply refused; linear RFT's drag ratio unchanged under a rescaled clock and pixel
 * size (it depends on neither); the frame rate of rounded timestamps (Tierpsy's WCON export, t to
 * 0.01 s: 30 Hz, not 33.3) on synthetic and real times; --min-frames; --worm listing the ids a
 * WCON file has; and directory listings leaving out wormcrawl's own outputs. */
#define _POSIX_C_SOURCE 200809L
#include <hdf5.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "io/io.h"
#include "synth.h"
#include "testutil.h"

#define FPS 25.0
#define PX 3.5 /* um per pixel of the uncalibrated copy */

static char g_csv[4096], g_cal[4096], g_uncal[4096];

/* A synthetic worm moved by linear RFT at K = 40 (CSV, um and s), the same as a calibrated
 * Tierpsy featuresN file (io_convert), and an uncalibrated copy of that: timestamps are frame
 * numbers with fps 1, coordinates pixels of PX um with microns_per_pixel 1 (Tierpsy's defaults). */
static int setup(void **s) {
    (void)s;
    const int np = 49, nf = 150;
    double *BX = malloc(sizeof(double) * np * nf), *BY = malloc(sizeof(double) * np * nf);
    double *X = malloc(sizeof(double) * np * nf), *Y = malloc(sizeof(double) * np * nf);
    synth_wave(0.9, 0.65, 0.4 / FPS, np, nf, BX, BY);
    if (synth_move_linear(BX, BY, np, nf, 40.0, X, Y) != 0) return -1;
    snprintf(g_csv, sizeof g_csv, "%s", tu_tmppath("calib.csv"));
    if (synth_write_csv(g_csv, X, Y, nf, np, 1000.0, FPS) != 0) return -1;
    free(BX), free(BY), free(X), free(Y);
    snprintf(g_cal, sizeof g_cal, "%s", tu_tmppath("calib_featuresN.hdf5"));
    snprintf(g_uncal, sizeof g_uncal, "%s", tu_tmppath("uncal_featuresN.hdf5"));
    char err[512];
    io_convert_def cd = io_convert_default_def();
    if (io_convert(g_csv, g_cal, &cd, NULL, err, sizeof err) != WC_OK) return -1;
    if (io_convert(g_csv, g_uncal, &cd, NULL, err, sizeof err) != WC_OK) return -1;
    /* make the copy uncalibrated */
    hid_t f = H5Fopen(g_uncal, H5F_ACC_RDWR, H5P_DEFAULT);
    hid_t td = H5Dopen2(f, "/trajectories_data", H5P_DEFAULT);
    const char *del[] = {"fps", "expected_fps", "time_units", "xy_units", "microns_per_pixel"};
    for (int i = 0; i < 5; i++) H5Adelete(td, del[i]);
    double one = 1.0;
    hid_t sp = H5Screate(H5S_SCALAR);
    const char *num[] = {"fps", "expected_fps", "microns_per_pixel"};
    for (int i = 0; i < 3; i++) {
        hid_t a = H5Acreate2(td, num[i], H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT);
        H5Awrite(a, H5T_NATIVE_DOUBLE, &one);
        H5Aclose(a);
    }
    H5Sclose(sp);
    H5Dclose(td);
    hid_t sk = H5Dopen2(f, "/coordinates/skeletons", H5P_DEFAULT);
    hid_t ss = H5Dget_space(sk);
    hssize_t n = H5Sget_simple_extent_npoints(ss);
    float *v = malloc(sizeof(float) * (size_t)n);
    H5Dread(sk, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
    for (hssize_t i = 0; i < n; i++) v[i] = (float)(v[i] / PX);
    H5Dwrite(sk, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
    free(v);
    H5Sclose(ss);
    H5Dclose(sk);
    H5Fclose(f);
    return 0;
}

static int teardown(void **s) {
    (void)s;
    unlink(g_csv);
    unlink(g_cal);
    unlink(g_uncal);
    return 0;
}

static void t_uncalibrated_refused_then_overridden(void **s) {
    (void)s;
    char err[1024] = "";
    io_recording r, c;
    /* refused, naming the override, never read as seconds and micrometres */
    assert_int_equal(io_read(g_uncal, NULL, &r, err, sizeof err), WC_EVALUE);
    print_message("%s\n", err);
    assert_non_null(strstr(err, g_uncal));
    assert_non_null(strstr(err, "--fps"));
    io_read_def d = io_read_default_def();
    d.fps = FPS;
    assert_int_equal(io_read(g_uncal, &d, &r, err, sizeof err), WC_EVALUE);
    print_message("%s\n", err);
    assert_non_null(strstr(err, "--um-per-px"));
    /* with both: the calibrated file's recording (to float32 rounding of the pixels) */
    d.um_per_px = PX;
    assert_int_equal(io_read(g_uncal, &d, &r, err, sizeof err), WC_OK);
    assert_int_equal(io_read(g_cal, NULL, &c, err, sizeof err), WC_OK);
    assert_int_equal(r.nworms, 1);
    const io_worm *u = &r.worms[0], *w = &c.worms[0];
    assert_int_equal(u->nframes, w->nframes);
    assert_true(fabs(u->fps - FPS) < 1e-12 && fabs(w->fps - FPS) < 1e-9);
    for (int f = 0; f < u->nframes; f++) {
        assert_true(fabs(u->t[f] - w->t[f]) < 1e-9);
        for (int p = 0; p < u->npts; p++) {
            size_t i = (size_t)f * u->npts + p;
            assert_true(fabs(u->x[i] - w->x[i]) < 1e-6 * fmax(1, fabs(w->x[i])));
            assert_true(fabs(u->y[i] - w->y[i]) < 1e-6 * fmax(1, fabs(w->y[i])));
        }
    }
    assert_false(r.t_uncalibrated || r.xy_uncalibrated);
    assert_true(r.fps_set == FPS && r.um_per_px_set == PX);
    io_recording_free(&r);
    io_recording_free(&c);
    /* seen as it is when asked (info): frames and pixels, flagged */
    d = io_read_default_def();
    d.uncalibrated_ok = 1;
    assert_int_equal(io_read(g_uncal, &d, &r, err, sizeof err), WC_OK);
    assert_true(r.t_uncalibrated && r.xy_uncalibrated);
    assert_true(fabs(r.worms[0].t[1] - r.worms[0].t[0] - 1.0) < 1e-9);
    io_recording_free(&r);
    /* a calibrated Tierpsy file's pixel size can be replaced: coordinates scale by the ratio */
    d = io_read_default_def();
    d.um_per_px = 2.0; /* the file says microns_per_pixel 1 (io_write_tierpsy) */
    assert_int_equal(io_read(g_cal, &d, &r, err, sizeof err), WC_OK);
    assert_int_equal(io_read(g_cal, NULL, &c, err, sizeof err), WC_OK);
    assert_true(fabs(r.worms[0].x[3] - 2.0 * c.worms[0].x[3]) < 1e-9 * fabs(c.worms[0].x[3]));
    io_recording_free(&r);
    io_recording_free(&c);
}

static void t_overrides_that_do_not_apply(void **s) {
    (void)s;
    char err[1024] = "";
    io_recording r;
    io_read_def d = io_read_default_def();
    d.um_per_px = 2.0;
    /* a CSV in micrometres has no pixels */
    assert_int_equal(io_read(g_csv, &d, &r, err, sizeof err), WC_EARG);
    print_message("%s\n", err);
    assert_non_null(strstr(err, "--um-per-px"));
    assert_non_null(strstr(err, g_csv));
    d.um_per_px = 0;
    d.fps = -3;
    assert_int_equal(io_read(g_csv, &d, &r, err, sizeof err), WC_EARG);
    /* --fps on a file in seconds: times rescaled to the new rate, nothing else */
    d.fps = 2 * FPS;
    io_recording c;
    assert_int_equal(io_read(g_csv, &d, &r, err, sizeof err), WC_OK);
    assert_int_equal(io_read(g_csv, NULL, &c, err, sizeof err), WC_OK);
    assert_true(fabs(r.worms[0].t[10] - 0.5 * c.worms[0].t[10]) < 1e-12);
    assert_true(r.worms[0].x[7] == c.worms[0].x[7]);
    assert_true(r.worms[0].fps == 2 * FPS);
    io_recording_free(&r);
    io_recording_free(&c);
}

/* The ratio `wormcrawl predict FILE ARGS --json` fits. */
static double fitted_k(const char *file, const char *args) {
    char cmd[9000], *out = NULL;
    snprintf(cmd, sizeof cmd, "'%s' predict '%s' --json %s", tu_cli(), file, args);
    assert_int_equal(tu_run(cmd, &out), 0);
    const char *p = strstr(out, "\"ratio\":");
    assert_non_null(p);
    double k = strtod(p + 8, NULL);
    free(out);
    return k;
}

static void t_k_invariant_under_calibration(void **s) {
    (void)s;
    double k0 = fitted_k(g_csv, "");
    double k1 = fitted_k(g_uncal, "--fps 25 --um-per-px 3.5");
    double k2 = fitted_k(g_csv, "--fps 60");
    double k3 = fitted_k(g_uncal, "--fps 7 --um-per-px 0.5");
    print_message("K: csv %.6g, uncalibrated + overrides %.6g, csv at 60 fps %.6g, other calibration %.6g\n", k0, k1,
                  k2, k3);
    assert_true(fabs(k0 - 40) < 0.04);
    assert_true(tu_reldiff(k1, k0) < 1e-4);
    assert_true(tu_reldiff(k2, k0) < 1e-4);
    assert_true(tu_reldiff(k3, k0) < 1e-4);
    /* and the CLI refuses the uncalibrated file without them, naming the override */
    char errp[4096];
    snprintf(errp, sizeof errp, "%s", tu_tmppath("calib.err"));
    assert_int_equal(tu_cli_run(errp, "predict '%s'", g_uncal), 1);
    char *e = tu_read_file(errp, NULL);
    assert_non_null(e);
    assert_non_null(strstr(e, "--fps"));
    free(e);
    unlink(errp);
}

static void t_fps_of_rounded_times(void **s) {
    (void)s;
    enum { N = 900 };
    double t[N];
    /* 30 Hz rounded to 0.01 s: steps of 0.03 and 0.04 s, median 0.03 (33.3 Hz) */
    for (int i = 0; i < N; i++) t[i] = round(100.0 * i / 30.0) / 100.0;
    double f = io_estimate_fps(t, N);
    print_message("30 Hz at 0.01 s: %.4f Hz\n", f);
    assert_true(fabs(f - 30) < 0.01);
    /* with dropped frames (every 37th step three frames long) */
    int n = 0;
    for (int i = 0; n < N; i++)
        if (i % 37 != 5 && i % 37 != 6) t[n++] = round(100.0 * i / 30.0) / 100.0;
    f = io_estimate_fps(t, N);
    assert_true(fabs(f - 30) < 0.01);
    /* 30.03 Hz (the real Worm Tracker 2 rate) at ms resolution */
    for (int i = 0; i < N; i++) t[i] = round(1000.0 * i / 30.03) / 1000.0;
    assert_true(fabs(io_estimate_fps(t, N) - 30.03) < 0.01);
    /* exact times: 1 / the step */
    for (int i = 0; i < N; i++) t[i] = i / 30.0;
    assert_true(fabs(io_estimate_fps(t, N) - 30) < 1e-9);
    /* frame numbers: 1 per frame, dropped frames not averaged in */
    for (int i = 0; i < N; i++) t[i] = i + (i > 100) + (i > 200);
    assert_true(io_estimate_fps(t, N) == 1.0);
    /* irregular integer times keep the median step: 0 1 5 11 15 16 19 26 33 34 -> 4 */
    const double ir[] = {0, 1, 5, 11, 15, 16, 19, 26, 33, 34};
    assert_true(io_estimate_fps(ir, 10) == 0.25);
    assert_true(isnan(io_estimate_fps(ir, 1)));
}

/* The real recording with its times rounded to 0.01 s, as Tierpsy's WCON export writes them. */
static void t_fps_of_real_rounded_wcon(void **s) {
    (void)s;
    TU_SHARED_OR_SKIP(wcon, "wt2/CB4853_short.wcon");
    io_recording r;
    char err[1024];
    assert_int_equal(io_read(wcon, NULL, &r, err, sizeof err), WC_OK);
    double fps0 = r.worms[0].fps;
    for (int f = 0; f < r.worms[0].nframes; f++) r.worms[0].t[f] = round(100 * r.worms[0].t[f]) / 100;
    char path[4096];
    snprintf(path, sizeof path, "%s", tu_tmppath("rounded.wcon"));
    FILE *fp = fopen(path, "wb");
    assert_non_null(fp);
    assert_int_equal(io_write_wcon(&r, wc_write_stdio, fp, err, sizeof err), WC_OK);
    fclose(fp);
    io_recording_free(&r);
    assert_int_equal(io_read(path, NULL, &r, err, sizeof err), WC_OK);
    print_message("CB4853_short.wcon: %.4f Hz; t rounded to 0.01 s: %.4f Hz\n", fps0, r.worms[0].fps);
    assert_true(fabs(fps0 - 30.03) < 0.05);
    assert_true(fabs(r.worms[0].fps - fps0) < 0.05);
    io_recording_free(&r);
    unlink(path);
}

/* A WCON of worms "a" (20 frames), "b" (5) and "c" (12). */
static const char *three_worms(char *path) {
    snprintf(path, 4096, "%s", tu_tmppath("three.wcon"));
    char buf[8192];
    size_t n = (size_t)snprintf(buf, sizeof buf, "{\"units\":{\"t\":\"s\",\"x\":\"um\",\"y\":\"um\"},\"data\":[");
    const char *id[] = {"a", "b", "c"};
    const int nf[] = {20, 5, 12};
    for (int w = 0; w < 3; w++) {
        n += (size_t)snprintf(buf + n, sizeof buf - n, "%s{\"id\":\"%s\",\"t\":[", w ? "," : "", id[w]);
        for (int f = 0; f < nf[w]; f++) n += (size_t)snprintf(buf + n, sizeof buf - n, "%s%g", f ? "," : "", 0.1 * f);
        for (int c = 0; c < 2; c++) {
            n += (size_t)snprintf(buf + n, sizeof buf - n, "],\"%c\":[", c ? 'y' : 'x');
            for (int f = 0; f < nf[w]; f++)
                n += (size_t)snprintf(buf + n, sizeof buf - n, "%s[%d,%d,%d]", f ? "," : "", f, f + 10 * c, f + 20);
        }
        n += (size_t)snprintf(buf + n, sizeof buf - n, "]}");
    }
    n += (size_t)snprintf(buf + n, sizeof buf - n, "]}");
    assert_int_equal(tu_write_file(path, buf, n), 0);
    return path;
}

static void t_min_frames_and_worm_ids(void **s) {
    (void)s;
    char path[4096], err[1024];
    three_worms(path);
    io_recording r;
    io_read_def d = io_read_default_def();
    d.min_frames = 12;
    assert_int_equal(io_read(path, &d, &r, err, sizeof err), WC_OK);
    assert_int_equal(r.nworms, 2);
    assert_string_equal(r.worms[0].id, "a");
    assert_string_equal(r.worms[1].id, "c");
    assert_int_equal(r.worms_dropped, 1);
    io_recording_free(&r);
    d.min_frames = 21;
    assert_int_equal(io_read(path, &d, &r, err, sizeof err), WC_EVALUE);
    print_message("%s\n", err);
    assert_non_null(strstr(err, "--min-frames"));
    assert_non_null(strstr(err, "has 20"));
    /* an id the file lacks: the message lists the ones it has */
    d = io_read_default_def();
    d.worm = "2";
    assert_int_equal(io_read(path, &d, &r, err, sizeof err), WC_EARG);
    print_message("%s\n", err);
    assert_non_null(strstr(err, "\"a\", \"b\", \"c\""));
    /* and through the CLI */
    char errp[4096];
    snprintf(errp, sizeof errp, "%s", tu_tmppath("ids.err"));
    assert_int_equal(tu_cli_run(errp, "info '%s' --worm 2", path), 1);
    char *e = tu_read_file(errp, NULL);
    assert_non_null(strstr(e, "\"a\", \"b\", \"c\""));
    free(e);
    assert_int_equal(tu_cli_run(NULL, "info '%s' --min-frames 10", path), 0);
    unlink(errp);
    unlink(path);
}

static void put(const char *dir, const char *name, const char *text) {
    char p[8400];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    assert_int_equal(tu_write_file(p, text, strlen(text)), 0);
}

/* `fit DIR` on run folders: a skeleton CSV is a recording; path.csv, summary.json and a fit
 * table are wormcrawl's own outputs, left out and counted. */
static void t_listing_skips_own_outputs(void **s) {
    (void)s;
    char dir[4096], sub[4200];
    snprintf(dir, sizeof dir, "%s", tu_tmppath("runs"));
    snprintf(sub, sizeof sub, "%s/fwd", dir);
    mkdir(dir, 0777);
    mkdir(sub, 0777);
    char cmd[9000];
    put(sub, "path.csv", "t_s,cm_x_um,cm_y_um,heading_rad\n0,1,2,3\n");
    put(sub, "summary.json", "{\"scene\":\"forward\",\"segments\":25}\n");
    put(dir, "fit.csv", "file,worm,strain,frames,K\nx,1,,3,4\n");
    char *csv = tu_read_file(g_csv, NULL);
    put(sub, "worm.csv", csv);
    free(csv);
    io_path_list l = {0};
    char err[256];
    assert_int_equal(io_list_recordings(dir, &l, err, sizeof err), WC_OK);
    assert_int_equal(l.n, 1);
    assert_non_null(strstr(l.v[0], "fwd/worm.csv"));
    assert_int_equal(l.skipped, 3);
    /* a file named explicitly is always taken */
    char pc[4300];
    snprintf(pc, sizeof pc, "%s/path.csv", sub);
    assert_int_equal(io_list_recordings(pc, &l, err, sizeof err), WC_OK);
    assert_int_equal(l.n, 2);
    io_path_list_free(&l);
    /* fit DIR: every row fitted (before, path.csv and summary.json were error rows: exit 1) */
    char table[4096];
    snprintf(table, sizeof table, "%s", tu_tmppath("dirfit.csv"));
    assert_int_equal(tu_cli_run(NULL, "fit '%s' -o '%s'", dir, table), 0);
    char *t = tu_read_file(table, NULL);
    assert_non_null(t);
    assert_null(strstr(t, "path.csv"));
    assert_null(strstr(t, "summary.json"));
    assert_non_null(strstr(t, "worm.csv"));
    free(t);
    unlink(table);
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    assert_int_equal(system(cmd), 0);
}

/* The "key":number after the n-th (0-based) occurrence of "key": in text (NaN if missing). */
static double json_num_at(const char *text, const char *key, int nth) {
    char pat[128];
    snprintf(pat, sizeof pat, "\"%s\":", key);
    const char *p = text;
    for (int i = 0; p && i <= nth; i++) {
        p = strstr(p, pat);
        if (p && i < nth) p += strlen(pat);
    }
    return p ? strtod(p + strlen(pat), NULL) : NAN;
}

/* compare and render read through io_read's def too: the uncalibrated file is refused naming
 * the override, and with --fps-a/--um-per-px-a (compare) or --input-fps/--um-per-px (render's
 * --fps is the movie's) it measures as the calibrated CSV of the same worm. */
static void t_compare_render_overrides(void **s) {
    (void)s;
    char errp[4096];
    snprintf(errp, sizeof errp, "%s", tu_tmppath("calib_cr.err"));
    assert_int_equal(tu_cli_run(errp, "compare '%s' '%s'", g_uncal, g_csv), 1);
    char *e = tu_read_file(errp, NULL);
    assert_non_null(e);
    assert_non_null(strstr(e, "--fps"));
    free(e);
    char cmd[9000], *out = NULL;
    snprintf(cmd, sizeof cmd, "'%s' compare '%s' '%s' --fps-a 25 --um-per-px-a 3.5 --json", tu_cli(), g_uncal, g_csv);
    assert_int_equal(tu_run(cmd, &out), 0);
    const char *keys[] = {"duration_s", "body_length_um", "mean_speed_um_s", "frequency_hz", "path_length_um"};
    for (int k = 0; k < 5; k++) {
        double a = json_num_at(out, keys[k], 0), b = json_num_at(out, keys[k], 1);
        print_message("compare %s: A (uncalibrated + overrides) %.6g, B (csv) %.6g\n", keys[k], a, b);
        assert_true(isfinite(a) && isfinite(b));
        assert_true(tu_reldiff(a, b) < 1e-3);
    }
    free(out);
    /* B's overrides apply to B only: A given as it is while B is rescaled */
    snprintf(cmd, sizeof cmd, "'%s' compare '%s' '%s' --fps-b 50 --json", tu_cli(), g_csv, g_csv);
    assert_int_equal(tu_run(cmd, &out), 0);
    double da = json_num_at(out, "duration_s", 0), db = json_num_at(out, "duration_s", 1);
    assert_true(tu_reldiff(da, 2 * db) < 1e-3);
    free(out);
    char png[4096];
    snprintf(png, sizeof png, "%s", tu_tmppath("calib_render.png"));
    assert_int_equal(tu_cli_run(errp, "render '%s' -o '%s' --size 64x48 --quiet", g_uncal, png), 1);
    e = tu_read_file(errp, NULL);
    assert_non_null(e);
    assert_non_null(strstr(e, "--fps"));
    free(e);
    assert_int_equal(tu_cli_run(NULL, "render '%s' -o '%s' --size 64x48 --quiet --input-fps 25 --um-per-px 3.5", g_uncal,
                                png), 0);
    assert_int_equal(access(png, F_OK), 0);
    unlink(png);
    assert_int_equal(tu_cli_run(errp, "render '%s' -o '%s' --size 64x48 --quiet --compare '%s'", g_csv, png, g_uncal), 1);
    assert_int_equal(tu_cli_run(NULL, "render '%s' -o '%s' --size 64x48 --quiet --compare '%s' --compare-fps 25 "
                                "--compare-um-per-px 3.5", g_csv, png, g_uncal), 0);
    unlink(png);
    assert_int_equal(tu_cli_run(errp, "render '%s' -o '%s' --quiet --compare-fps 25", g_csv, png), 2);
    unlink(errp);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(t_uncalibrated_refused_then_overridden),
        cmocka_unit_test(t_overrides_that_do_not_apply),
        cmocka_unit_test(t_k_invariant_under_calibration),
        cmocka_unit_test(t_fps_of_rounded_times),
        cmocka_unit_test(t_fps_of_real_rounded_wcon),
        cmocka_unit_test(t_min_frames_and_worm_ids),
        cmocka_unit_test(t_listing_skips_own_outputs),
        cmocka_unit_test(t_compare_render_overrides),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
