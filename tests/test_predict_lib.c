/* test_predict_lib.c — the prediction pipelines of predict/ as library calls (what the CLI and
 * the Python package use): reading keeps exactly the worm asked for; the io_worm -> rft adapter
 * refuses a worm without skeletons and uses the file's body length; predict_file recovers the
 * drag ratio of postures moved by the model at a known K, and replaces the K fit of posture-only
 * input; predict_fit_file gives one row per worm, an error row naming the file for a file it
 * cannot read, and table lines matching the header. */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"
#include "synth.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "predict/predict.h"

/* Two worms ("a": 3 points, "b": centroid only), 4 frames. */
static const char *two_worms(void) {
    static char path[4096];
    snprintf(path, sizeof path, "%s", tu_tmppath("two_worms.wcon"));
    const char *text =
        "{\"units\":{\"t\":\"s\",\"x\":\"um\",\"y\":\"um\"},\"data\":["
        "{\"id\":\"a\",\"t\":[0,0.1,0.2,0.3],\"x\":[[0,10,20],[1,11,21],[2,12,22],[3,13,23]],"
        "\"y\":[[0,0,0],[0,0,0],[0,0,0],[0,0,0]]},"
        "{\"id\":\"b\",\"t\":[0,0.1,0.2,0.3],\"x\":[5,6,7,8],\"y\":[1,1,1,1]}]}";
    assert_int_equal(tu_write_file(path, text, strlen(text)), 0);
    return path;
}

static void t_read_and_track(void **state) {
    (void)state;
    const char *p = two_worms();
    io_recording rec;
    char err[1024];
    io_read_def d = io_read_default_def();
    d.worm = "b";
    assert_int_equal(predict_read(p, &d, &rec, err, sizeof err), 0);
    assert_int_equal(rec.nworms, 1);
    assert_string_equal(rec.worms[0].id, "b");
    /* a centroid-only worm has nothing to predict from: the message names the file and worm */
    rft_track tr;
    assert_int_not_equal(predict_track(p, &rec.worms[0], NULL, &tr, err, sizeof err), 0);
    assert_non_null(strstr(err, p));
    assert_non_null(strstr(err, "worm b: holds centroid data only"));
    io_recording_free(&rec);
    d.worm = "nosuch";
    assert_int_not_equal(predict_read(p, &d, &rec, err, sizeof err), 0);
    assert_non_null(strstr(err, "nosuch"));
    d.worm = NULL;
    d.max_frames = 2;
    assert_int_equal(predict_read(p, &d, &rec, err, sizeof err), 0);
    assert_int_equal(rec.nworms, 2);
    assert_int_equal(rec.worms[0].nframes, 2);
    assert_int_equal(rec.worms[1].nframes, 2);
    io_recording_free(&rec);
    unlink(p);
}

/* Postures moved by linear RFT at K = 20 (synth.h), written as CSV. */
static const char *moved_csv(double K, int *nframes) {
    static char path[4096];
    enum { NP = 49, NF = 300 }; /* 10 undulation periods: enough blocks for the intervals */
    double *bx = malloc(sizeof(double) * NP * NF), *by = malloc(sizeof(double) * NP * NF);
    double *x = malloc(sizeof(double) * NP * NF), *y = malloc(sizeof(double) * NP * NF);
    synth_wave(0.8, 0.7, 1.0 / 30, NP, NF, bx, by);
    assert_int_equal(synth_move_linear(bx, by, NP, NF, K, x, y), 0);
    snprintf(path, sizeof path, "%s", tu_tmppath("moved.csv"));
    assert_int_equal(synth_write_csv(path, x, y, NF, NP, 1000.0, 30.0), 0);
    free(bx);
    free(by);
    free(x);
    free(y);
    *nframes = NF;
    return path;
}

static void t_predict_file(void **state) {
    (void)state;
    int nf = 0;
    const char *p = moved_csv(20.0, &nf);
    predict_result r;
    char err[1024];
    assert_int_equal(predict_file(p, NULL, &r, err, sizeof err), 0);
    assert_true(r.fitted);
    assert_false(r.posture_default);
    assert_int_equal(r.pred.nrows, nf);
    assert_true(fabs(r.pred.ratio - 20.0) < 1e-3 * 20.0);
    /* the table and the figure */
    FILE *f = tmpfile();
    assert_non_null(f);
    assert_int_equal(predict_write_csv(&r.pred, f), 0);
    assert_int_equal(predict_figure(&r, p, 300, 200, f, err, sizeof err), 0);
    fclose(f);
    predict_result_free(&r);

    /* a given K is used as given */
    predict_def d = predict_default_def();
    d.rft.fit_ratio = 0;
    d.rft.ratio = 7;
    assert_int_equal(predict_file(p, &d, &r, err, sizeof err), 0);
    assert_false(r.fitted);
    assert_true(r.pred.ratio == 7);
    predict_result_free(&r);
    unlink(p);
}

static void t_fit_rows(void **state) {
    (void)state;
    int nf = 0;
    const char *moved = moved_csv(50.0, &nf);
    predict_fit_def d = predict_fit_default_def();
    d.robust = 1;
    predict_fit_row *rows = NULL;
    int n = 0;
    assert_int_equal(predict_fit_file(moved, &d, &rows, &n), 0);
    assert_int_equal(n, 1);
    assert_string_equal(rows[0].err, "");
    assert_int_equal(rows[0].frames, nf);
    assert_true(fabs(rows[0].K - 50.0) < 1e-3 * 50.0);
    /* finite, not to 10 %: these postures are moved by the reference's frame-by-frame scheme,
     * whose half-frame lag the robust estimator (a continuous-time force balance) does not share
     * (44.6 here at 30 frames per period; its accuracy is tested on continuous motion in
     * test_robust) */
    assert_true(isfinite(rows[0].K_robust));
    assert_true(rows[0].K_lo <= 50.0 && rows[0].K_hi >= 50.0 && rows[0].K_lo > 0);
    /* the table line has as many fields as the header */
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    assert_int_equal(predict_fit_csv(moved, rows, n, &d, f), 0);
    fclose(f);
    int commas = 0, hcommas = 0;
    for (const char *c = buf; *c; c++) commas += *c == ',';
    for (const char *c = predict_fit_header(&d); *c; c++) hcommas += *c == ',';
    assert_int_equal(commas, hcommas);
    free(buf);
    free(rows);
    unlink(moved);

    /* two worms: a row each (the centroid-only one says why it has no fit) */
    const char *two = two_worms();
    d = predict_fit_default_def();
    assert_int_equal(predict_fit_file(two, &d, &rows, &n), 0);
    assert_int_equal(n, 2);
    assert_string_equal(rows[0].worm, "a");
    assert_string_equal(rows[1].worm, "b");
    assert_non_null(strstr(rows[1].err, "holds centroid data only"));
    free(rows);
    unlink(two);

    /* a file that is not there: one error row naming it */
    const char *missing = tu_tmppath("no_such_file.wcon");
    assert_int_equal(predict_fit_file(missing, &d, &rows, &n), 0);
    assert_int_equal(n, 1);
    assert_non_null(strstr(rows[0].err, missing));
    assert_true(isnan(rows[0].K));
    free(rows);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(t_read_and_track),
        cmocka_unit_test(t_predict_file),
        cmocka_unit_test(t_fit_rows),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
