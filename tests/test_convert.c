/* test_convert.c — `wormcrawl convert` and io_convert: every output format reads back to what was
 * read in (exactly for WCON and CSV, to float32 rounding for the Tierpsy HDF5 file), the worm
 * and frame selection, refusals that leave nothing behind, and the WCON output against the WCON
 * schema (python3-jsonschema, ../shared/data's wcon_schema.json). */
#define _POSIX_C_SOURCE 200809L
#include <hdf5.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "io/io.h"
#include "io/wcon_fast_priv.h"
#include "synth.h"
#include "testutil.h"

/* A two-worm WCON (ids given), 12 frames at 10 fps each, 5 points, one frame without a skeleton;
 * its path is copied into path[4096] (tu_tmppath's buffers are reused). */
static const char *two_worms(char *path, const char *name, const char *id_a, const char *id_b) {
    snprintf(path, 4096, "%s", tu_tmppath(name));
    char buf[16384];
    size_t n = 0;
    n += (size_t)snprintf(buf + n, sizeof buf - n,
                          "{\"units\":{\"t\":\"s\",\"x\":\"mm\",\"y\":\"mm\"},\"metadata\":{\"strain\":\"N2\"},\"data\":[");
    for (int w = 0; w < 2; w++) {
        n += (size_t)snprintf(buf + n, sizeof buf - n, "%s{\"id\":\"%s\",\"t\":[", w ? "," : "", w ? id_b : id_a);
        for (int f = 0; f < 12; f++) n += (size_t)snprintf(buf + n, sizeof buf - n, "%s%g", f ? "," : "", 0.1 * f + w);
        for (int c = 0; c < 2; c++) {
            n += (size_t)snprintf(buf + n, sizeof buf - n, "],\"%c\":[", c ? 'y' : 'x');
            for (int f = 0; f < 12; f++) {
                n += (size_t)snprintf(buf + n, sizeof buf - n, "%s[", f ? "," : "");
                for (int p = 0; p < 5; p++) {
                    if (f == 4) n += (size_t)snprintf(buf + n, sizeof buf - n, "%snull", p ? "," : "");
                    else n += (size_t)snprintf(buf + n, sizeof buf - n, "%s%.6f", p ? "," : "",
                                               c ? 0.01 * sin(p + 0.3 * f) + w : 0.2 * p + 0.01 * f);
                }
                n += (size_t)snprintf(buf + n, sizeof buf - n, "]");
            }
        }
        n += (size_t)snprintf(buf + n, sizeof buf - n, "]}");
    }
    n += (size_t)snprintf(buf + n, sizeof buf - n, "]}");
    assert_int_equal(tu_write_file(path, buf, n), 0);
    return path;
}

static void read_ok(const char *path, io_recording *rec) {
    char err[512] = "";
    int rc = io_read(path, NULL, rec, err, sizeof err);
    if (rc) print_message("%s\n", err);
    assert_int_equal(rc, WC_OK);
}

/* Same worms, frames and points; coordinates within tol (relative to max(1, |v|)). */
static void assert_same(const io_recording *a, const io_recording *b, double tol, int same_ids) {
    assert_int_equal(a->nworms, b->nworms);
    for (int i = 0; i < a->nworms; i++) {
        const io_worm *u = &a->worms[i], *v = &b->worms[i];
        if (same_ids) assert_string_equal(u->id, v->id);
        assert_int_equal(u->nframes, v->nframes);
        assert_int_equal(u->npts, v->npts);
        for (int f = 0; f < u->nframes; f++) {
            assert_true(fabs(u->t[f] - v->t[f]) <= 1e-12 * fmax(1, fabs(u->t[f])));
            for (int p = 0; p < u->npts; p++) {
                size_t k = (size_t)f * u->npts + p;
                assert_int_equal(isnan(u->x[k]), isnan(v->x[k]));
                if (isnan(u->x[k])) continue;
                assert_true(fabs(u->x[k] - v->x[k]) <= tol * fmax(1, fabs(u->x[k])));
                assert_true(fabs(u->y[k] - v->y[k]) <= tol * fmax(1, fabs(u->y[k])));
            }
        }
    }
}

static void convert_ok(const char *in, const char *out, const io_convert_def *d) {
    char err[512] = "";
    io_convert_stats st;
    int rc = io_convert(in, out, d, &st, err, sizeof err);
    if (rc) print_message("%s\n", err);
    assert_int_equal(rc, WC_OK);
    assert_true(st.frames > 0);
}

static void t_round_trips(void **state) {
    (void)state;
    char inbuf[4096];
    const char *in = two_worms(inbuf, "conv_in.wcon", "3", "7");
    io_recording ref, got;
    read_ok(in, &ref);
    assert_string_equal(ref.strain, "N2");
    const char *outs[] = {"conv_rt.wcon", "conv_rt.hdf5"};
    for (int k = 0; k < 2; k++) {
        const char *out = tu_tmppath(outs[k]);
        convert_ok(in, out, NULL);
        read_ok(out, &got);
        /* WCON: the shortest exact number form; Tierpsy: float32 coordinates */
        assert_same(&ref, &got, k == 0 ? 0 : 1e-6, 1);
        assert_string_equal(got.strain, "N2");
        for (int i = 0; i < got.nworms; i++) assert_true(fabs(got.worms[i].fps - 10) < 1e-9);
        io_recording_free(&got);
    }
    /* CSV: one worm */
    io_convert_def d = io_convert_default_def();
    d.read.worm = "7";
    const char *csv = tu_tmppath("conv_rt.csv");
    convert_ok(in, csv, &d);
    read_ok(csv, &got);
    io_recording one = ref;
    one.nworms = 1;
    one.worms = &ref.worms[1];
    assert_same(&one, &got, 0, 0);
    io_recording_free(&got);
    io_recording_free(&ref);
}

static void t_real_recording_round_trips(void **state) {
    (void)state;
    TU_SHARED_OR_SKIP(mat, "wt2/CB4853_short_features.mat");
    io_recording ref, got;
    read_ok(mat, &ref);
    const char *outs[] = {"conv_cb.wcon", "conv_cb.csv", "conv_cb.hdf5"};
    for (int k = 0; k < 3; k++) {
        const char *out = tu_tmppath(outs[k]);
        convert_ok(mat, out, NULL);
        read_ok(out, &got);
        assert_same(&ref, &got, k < 2 ? 0 : 1e-6, 1);
        if (k != 1) assert_string_equal(got.strain, "CB4853");
        io_recording_free(&got);
    }
    io_recording_free(&ref);
}

static void t_window_and_frames(void **state) {
    (void)state;
    char inbuf[4096];
    const char *in = two_worms(inbuf, "conv_win.wcon", "3", "7");
    io_convert_def d = io_convert_default_def();
    d.from_s = 0.25;
    d.to_s = 0.85;
    d.read.worm = "3";
    const char *out = tu_tmppath("conv_win_out.wcon");
    convert_ok(in, out, &d);
    io_recording got;
    read_ok(out, &got);
    assert_int_equal(got.nworms, 1);
    assert_string_equal(got.worms[0].id, "3");
    assert_int_equal(got.worms[0].nframes, 6); /* t = 0.3 .. 0.8 */
    assert_true(fabs(got.worms[0].t[0] - 0.3) < 1e-12 && fabs(got.worms[0].t[5] - 0.8) < 1e-12);
    io_recording_free(&got);
    /* worm 7 lives at t = 1 .. 2.1: with both worms the window leaves it nothing, an error */
    d.read.worm = NULL;
    char err[512] = "";
    const char *none = tu_tmppath("conv_none.wcon");
    assert_int_equal(io_convert(in, none, &d, NULL, err, sizeof err), WC_EVALUE);
    assert_non_null(strstr(err, "worm 7"));
    assert_false(tu_exists(none));
    /* the frame cap counts inside the window */
    d.read.worm = "3";
    d.read.max_frames = 4;
    convert_ok(in, out, &d);
    read_ok(out, &got);
    assert_int_equal(got.worms[0].nframes, 4);
    assert_true(fabs(got.worms[0].t[0] - 0.3) < 1e-12 && fabs(got.worms[0].t[3] - 0.6) < 1e-12);
    io_recording_free(&got);
}

static void t_refusals_leave_nothing(void **state) {
    (void)state;
    char inbuf[4096];
    const char *in = two_worms(inbuf, "conv_ref.wcon", "a", "b");
    char err[512] = "";
    const char *csv = tu_tmppath("conv_two.csv");
    assert_int_equal(io_convert(in, csv, NULL, NULL, err, sizeof err), WC_EARG);
    assert_non_null(strstr(err, "--worm"));
    assert_non_null(strstr(err, "a, b"));
    assert_false(tu_exists(csv));
    assert_int_equal(tu_leftovers(csv), 0);
    io_convert_def d = io_convert_default_def();
    d.read.worm = "zz";
    assert_int_equal(io_convert(in, tu_tmppath("conv_zz.wcon"), &d, NULL, err, sizeof err), WC_EARG);
    assert_non_null(strstr(err, "zz"));
    /* the output may not be the input */
    assert_int_equal(io_convert(in, in, NULL, NULL, err, sizeof err), WC_EARG);
    io_recording got;
    read_ok(in, &got); /* untouched */
    io_recording_free(&got);
    assert_int_equal(io_convert(in, tu_tmppath("conv.txt"), NULL, NULL, err, sizeof err), WC_EARG);
    /* text ids become Tierpsy worm indices 1, 2 in order */
    const char *h5 = tu_tmppath("conv_ids.hdf5");
    convert_ok(in, h5, NULL);
    read_ok(h5, &got);
    assert_int_equal(got.nworms, 2);
    assert_string_equal(got.worms[0].id, "1");
    assert_string_equal(got.worms[1].id, "2");
    io_recording_free(&got);
}

static void t_cli(void **state) {
    (void)state;
    char inbuf[4096];
    const char *in = two_worms(inbuf, "conv_cli.wcon", "3", "7");
    const char *out = tu_tmppath("conv_cli.csv"), *errf = tu_tmppath("conv_cli.err");
    assert_int_equal(tu_cli_run(errf, "convert '%s' -o '%s' --worm 3 --from 0.2 --to 0.5 -q", in, out), 0);
    io_recording got;
    read_ok(out, &got);
    assert_int_equal(got.worms[0].nframes, 4); /* 0.2, 0.3, 0.4 (no skeleton), 0.5 */
    io_recording_free(&got);
    assert_int_equal(tu_cli_run(errf, "convert '%s' -o '%s'", in, out), 1); /* two worms into CSV */
    char *e = tu_read_file(errf, NULL);
    assert_non_null(e);
    assert_non_null(strstr(e, "wormcrawl convert: "));
    assert_non_null(strstr(e, "--worm"));
    assert_ptr_equal(strchr(e, '\n'), e + strlen(e) - 1); /* one line */
    free(e);
    assert_int_equal(tu_cli_run(errf, "convert '%s' -o out.xyz", in), 2);
    assert_int_equal(tu_cli_run(errf, "convert '%s'", in), 2);
    assert_int_equal(tu_cli_run(errf, "convert '%s' -o x.wcon --from 2 --to 1", in), 2);
}

static void t_wcon_output_is_valid(void **state) {
    (void)state;
    TU_SHARED_OR_SKIP(schema, "wcon-conformance/wcon_schema.json");
    char inbuf[4096];
    const char *in = two_worms(inbuf, "conv_schema.wcon", "3", "7");
    const char *out = tu_tmppath("conv_schema_out.wcon");
    convert_ok(in, out, NULL);
    char cmd[8192];
    snprintf(cmd, sizeof cmd,
             "/usr/bin/python3 -c 'import sys, json\ntry:\n import jsonschema\nexcept ImportError:\n sys.exit(77)\n"
             "jsonschema.validate(json.load(open(sys.argv[2])), json.load(open(sys.argv[1])))' '%s' '%s'",
             schema, out);
    int rc = tu_run(cmd, NULL);
    if (rc == 77) {
        print_message("SKIP: python3 with jsonschema (Debian python3-jsonschema) not available\n");
        skip();
    }
    assert_int_equal(rc, 0);
}

/* The Tierpsy-style HDF5 carries the widths a worm has (/coordinates/widths, n_skeletons x
 * n_points, um): a worm with a width profile and a missing frame, the widths read back with
 * HDF5 itself row for row of /coordinates/skeletons; a worm without widths writes none. */
static void t_tierpsy_widths(void **state) {
    (void)state;
    enum { NF = 5, NP = 7 };
    double t[NF], x[NF * NP], y[NF * NP], wu[NF * NP];
    for (int f = 0; f < NF; f++) {
        t[f] = f / 10.0;
        for (int p = 0; p < NP; p++) {
            x[f * NP + p] = f == 2 ? NAN : 10.0 * p + f;
            y[f * NP + p] = f == 2 ? NAN : 0.5 * p;
            wu[f * NP + p] = 80.0 * sin(3.14159265358979 * (p + 0.5) / NP) + f; /* um, differs by frame */
        }
    }
    io_worm w;
    memset(&w, 0, sizeof w);
    snprintf(w.id, sizeof w.id, "1");
    w.nframes = NF, w.npts = NP, w.t = t, w.x = x, w.y = y, w.width_um = wu;
    w.fps = 10, w.length_um = 60, w.holds = IO_HOLDS_SKELETON;
    io_recording rec;
    memset(&rec, 0, sizeof rec);
    snprintf(rec.format, sizeof rec.format, "wcon");
    rec.nworms = 1, rec.worms = &w, rec.t_to_s = rec.xy_to_um = 1, rec.nchunks = 1;
    const char *path = tu_tmppath("conv_widths.hdf5");
    char err[512] = "";
    assert_int_equal(io_write_tierpsy(&rec, path, err, sizeof err), WC_OK);
    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    assert_true(f >= 0);
    hid_t d = H5Dopen2(f, "/coordinates/widths", H5P_DEFAULT);
    assert_true(d >= 0);
    hid_t sp = H5Dget_space(d);
    hsize_t dims[2] = {0, 0};
    assert_int_equal(H5Sget_simple_extent_ndims(sp), 2);
    H5Sget_simple_extent_dims(sp, dims, NULL);
    assert_int_equal(dims[0], NF - 1); /* frame 2 has no skeleton: no row */
    assert_int_equal(dims[1], NP);
    float got[(NF - 1) * NP];
    assert_true(H5Dread(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, got) >= 0);
    for (int r = 0, fr = 0; fr < NF; fr++) {
        if (fr == 2) continue;
        for (int p = 0; p < NP; p++) assert_true(fabs(got[r * NP + p] - wu[fr * NP + p]) < 1e-4);
        r++;
    }
    H5Sclose(sp);
    H5Dclose(d);
    H5Fclose(f);
    /* a worm without widths: no dataset */
    w.width_um = NULL;
    assert_int_equal(io_write_tierpsy(&rec, path, err, sizeof err), WC_OK);
    f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    assert_int_equal(H5Lexists(f, "/coordinates/widths", H5P_DEFAULT), 0);
    assert_true(H5Lexists(f, "/coordinates/skeletons", H5P_DEFAULT) > 0);
    H5Fclose(f);
    unlink(path);
}

/* Our WCON's widths ("@wormcrawl": {"width": ...}) are read back: written from memory and read
 * (the same widths; NaN where a frame has no skeleton), through `wormcrawl convert` WCON -> WCON
 * (kept, contours written again), in mm with a tail-first ("head": "R") frame turned round with
 * its points, by both parsers alike; a width count that does not match x is refused. */
static void t_wcon_widths_round_trip(void **state) {
    (void)state;
    enum { NF = 6, NP = 9 };
    double t[NF], x[NF * NP], y[NF * NP], wu[NF * NP];
    for (int f = 0; f < NF; f++) {
        t[f] = f / 10.0;
        for (int p = 0; p < NP; p++) {
            x[f * NP + p] = f == 3 ? NAN : 20.0 * p + f;
            y[f * NP + p] = f == 3 ? NAN : 3.0 * sin(p + f);
            wu[f * NP + p] = f == 3 ? NAN : 70.0 * sin(3.14159265358979 * (p + 0.5) / NP) + 0.5 * f;
        }
    }
    io_worm w;
    memset(&w, 0, sizeof w);
    snprintf(w.id, sizeof w.id, "1");
    w.nframes = NF, w.npts = NP, w.t = t, w.x = x, w.y = y, w.width_um = wu;
    w.fps = 10, w.length_um = 160, w.holds = IO_HOLDS_SKELETON;
    io_recording rec;
    memset(&rec, 0, sizeof rec);
    snprintf(rec.format, sizeof rec.format, "wcon");
    rec.nworms = 1, rec.worms = &w, rec.t_to_s = rec.xy_to_um = 1, rec.nchunks = 1;
    wc_buf b = {0};
    char err[512] = "";
    assert_int_equal(io_write_wcon(&rec, wc_buf_write, &b, err, sizeof err), WC_OK);
    const char *a = tu_tmppath("conv_w_a.wcon"), *c = tu_tmppath("conv_w_c.wcon");
    assert_int_equal(tu_write_file(a, b.s, b.n), 0);
    wc_buf_free(&b);
    io_recording back;
    for (int pass = 0; pass < 2; pass++) {
        read_ok(pass ? c : a, &back);
        const io_worm *v = &back.worms[0];
        assert_int_equal(v->nframes, NF);
        assert_int_equal(v->npts, NP);
        assert_non_null(v->width_um);
        for (int i = 0; i < NF * NP; i++) {
            if (isnan(wu[i])) assert_true(isnan(v->width_um[i]));
            else assert_true(fabs(v->width_um[i] - wu[i]) < 1e-9);
        }
        io_recording_free(&back);
        if (pass == 0) { /* convert: read and written again, widths and contours kept */
            assert_int_equal(tu_cli_run(NULL, "convert '%s' -o '%s'", a, c), 0);
            char *text = tu_read_file(c, NULL);
            assert_non_null(text);
            assert_non_null(strstr(text, "\"@wormcrawl\""));
            assert_non_null(strstr(text, "\"px\""));
            free(text);
        }
    }
    unlink(a);
    unlink(c);
    /* mm, a tail-first frame, both parsers */
    const char *m = tu_tmppath("conv_w_mm.wcon");
    const char *txt = "{\"units\":{\"t\":\"s\",\"x\":\"mm\",\"y\":\"mm\",\"width\":\"mm\"},\"data\":[{\"id\":\"w\","
                      "\"t\":[0,0.1],\"head\":[\"L\",\"R\"],\"x\":[[0,0.1,0.2],[0.3,0.2,0.1]],\"y\":[[0,0,0],[0,0,0]],"
                      "\"@wormcrawl\":{\"note\":[1,{\"a\":2}],\"width\":[[0.01,0.05,0.02],[0.03,0.06,0.04]]}}]}";
    assert_int_equal(tu_write_file(m, txt, strlen(txt)), 0);
    const double want[6] = {10, 50, 20, 40, 60, 30}; /* um; frame 1 turned head first */
    for (int fast = 0; fast < 2; fast++) {
        int rc = io_read_wcon_with(m, NULL, &back, err, sizeof err, fast ? WCON_PARSER_FAST : WCON_PARSER_YAJL);
        if (fast && rc == WCON_FAST_NOT_USED) {
            print_message("SKIP: the simdjson module is not built here\n");
            break;
        }
        if (rc) print_message("%s\n", err);
        assert_int_equal(rc, WC_OK);
        const io_worm *v = &back.worms[0];
        assert_non_null(v->width_um);
        for (int i = 0; i < 6; i++) assert_true(fabs(v->width_um[i] - want[i]) < 1e-9);
        assert_true(fabs(v->x[3] - 100) < 1e-9); /* the turned frame starts at 0.1 mm */
        io_recording_free(&back);
    }
    const char *bad = "{\"units\":{\"t\":\"s\",\"x\":\"um\",\"y\":\"um\"},\"data\":[{\"id\":\"w\",\"t\":[0],"
                      "\"x\":[[0,1,2]],\"y\":[[0,0,0]],\"@wormcrawl\":{\"width\":[[1,2]]}}]}";
    assert_int_equal(tu_write_file(m, bad, strlen(bad)), 0);
    io_read_def d = io_read_default_def();
    assert_int_equal(io_read(m, &d, &back, err, sizeof err), WC_EFORMAT);
    print_message("refused: %s\n", err);
    assert_non_null(strstr(err, "@wormcrawl.width has 2 values but x has 3 points"));
    unlink(m);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(t_round_trips), cmocka_unit_test(t_tierpsy_widths), cmocka_unit_test(t_wcon_widths_round_trip),
        cmocka_unit_test(t_real_recording_round_trips),
        cmocka_unit_test(t_window_and_frames),
        cmocka_unit_test(t_refusals_leave_nothing),
        cmocka_unit_test(t_cli),
        cmocka_unit_test(t_wcon_output_is_valid),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
