/* test_preproc_limits.c — rft_preprocess allocates for the frames a recording really has: a long
 * time gap splits the recording before any grid is built (a 6-frame file with a 1e5 s gap once
 * asked for 2.3 GB), and the frame and memory limits refuse, before allocating, input whose short
 * gaps would be filled with millions of interpolated frames. */
#include "testutil.h"
#include "rft/rft.h"
#include "synth.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { NP = 49 };

/* nf frames of a crawling worm (um) at 30 fps, with times t. */
static void worm(int nf, double **X, double **Y) {
    double *BX = malloc(sizeof(double) * NP * nf), *BY = malloc(sizeof(double) * NP * nf);
    *X = malloc(sizeof(double) * NP * nf);
    *Y = malloc(sizeof(double) * NP * nf);
    synth_wave(0.9, 0.65, 1.0 / 60.0, NP, nf, BX, BY);
    assert_int_equal(synth_move_linear(BX, BY, NP, nf, 30.0, *X, *Y), 0);
    for (int i = 0; i < NP * nf; i++) {
        (*X)[i] *= 1000.0;
        (*Y)[i] *= 1000.0;
    }
    free(BX);
    free(BY);
}

/* A huge gap costs nothing: the two halves are segments holding only their own frames, with
 * exactly the skeletons of each half preprocessed alone (length normalised the same way). */
static void t_long_gap_splits_first(void **s) {
    (void)s;
    const int nf = 40;
    double *X, *Y;
    worm(nf, &X, &Y);
    double t[40];
    for (int f = 0; f < nf; f++) t[f] = f / 30.0 + (f >= 20 ? 1e5 : 0.0);
    rft_preproc_def d = rft_preproc_default_def();
    d.length_um = 1000.0;
    d.limit_bytes = 1 << 20; /* 1 MB: the full grid (3 million frames) would need 2.4 GB */
    rft_track tr;
    char err[256] = "";
    int rc = rft_preprocess(t, 30.0, X, Y, nf, NP, &d, &tr, err, sizeof err);
    if (rc) print_message("%s\n", err);
    assert_int_equal(rc, WC_OK);
    assert_int_equal(tr.nseg, 2);
    assert_int_equal(tr.seg[0].nframes, 20);
    assert_int_equal(tr.seg[1].nframes, 20);
    assert_int_equal(tr.seg[0].first, 0);
    assert_int_equal(tr.seg[1].first, (int)lround(1e5 * 30.0) + 20);
    assert_int_equal(tr.ndropped, tr.seg[1].first - 20);
    assert_int_equal(tr.nfilled, 0);
    /* each half alone */
    for (int h = 0; h < 2; h++) {
        rft_track one;
        rc = rft_preprocess(t + 20 * h, 30.0, X + (size_t)20 * h * NP, Y + (size_t)20 * h * NP, 20, NP, &d, &one,
                            err, sizeof err);
        assert_int_equal(rc, WC_OK);
        assert_int_equal(one.nseg, 1);
        assert_memory_equal(one.seg[0].X, tr.seg[h].X, sizeof(double) * 20 * NP);
        assert_memory_equal(one.seg[0].Y, tr.seg[h].Y, sizeof(double) * 20 * NP);
        assert_memory_equal(one.seg[0].t, tr.seg[h].t, sizeof(double) * 20);
        rft_track_free(&one);
    }
    /* and it predicts */
    rft_predict_def pd = rft_predict_default_def();
    rft_prediction p;
    assert_int_equal(rft_predict(&tr, &pd, 0, &p, err, sizeof err), WC_OK);
    assert_int_equal(p.nrows, 40);
    assert_int_equal(p.nsegments, 2);
    rft_prediction_free(&p);
    rft_track_free(&tr);
    free(X);
    free(Y);
}

/* Short gaps are still filled, and the filled frames count towards the limits. */
static void t_fill_counts_against_limits(void **s) {
    (void)s;
    const int nf = 30;
    double *X, *Y;
    worm(nf, &X, &Y);
    double t[30];
    for (int f = 0; f < nf; f++) t[f] = f / 30.0 + (f >= 15 ? 0.5 : 0.0); /* a 0.5 s gap: 15 slots */
    rft_preproc_def d = rft_preproc_default_def();
    rft_track tr;
    char err[256] = "";
    assert_int_equal(rft_preprocess(t, 30.0, X, Y, nf, NP, &d, &tr, err, sizeof err), WC_OK);
    assert_int_equal(tr.nseg, 1);
    assert_int_equal(tr.seg[0].nframes, 45);
    assert_int_equal(tr.nfilled, 15);
    rft_track_free(&tr);
    d.limit_frames = 44;
    assert_int_equal(rft_preprocess(t, 30.0, X, Y, nf, NP, &d, &tr, err, sizeof err), WC_ELIMIT);
    assert_non_null(strstr(err, "45 frames"));
    assert_non_null(strstr(err, "frame limit of 44"));
    d.limit_frames = 45;
    assert_int_equal(rft_preprocess(t, 30.0, X, Y, nf, NP, &d, &tr, err, sizeof err), WC_OK);
    rft_track_free(&tr);
    /* bytes: 45 frames x (2 x 49 doubles + t + flag) = 35,685 */
    d.limit_bytes = 35684;
    assert_int_equal(rft_preprocess(t, 30.0, X, Y, nf, NP, &d, &tr, err, sizeof err), WC_ELIMIT);
    assert_non_null(strstr(err, "memory limit"));
    d.limit_bytes = 35685;
    assert_int_equal(rft_preprocess(t, 30.0, X, Y, nf, NP, &d, &tr, err, sizeof err), WC_OK);
    rft_track_free(&tr);
    free(X);
    free(Y);
}

/* A frame rate far off the times: 3 frames 1 us apart every 0.2 s would fill each 0.2 s gap with
 * 2e5 frames (1.4 GB in all). The default (automatic) memory limit refuses it before allocating
 * anything. */
static void t_tiny_frame_interval_refused(void **s) {
    (void)s;
    const int nf = 30;
    double *X, *Y;
    worm(nf, &X, &Y);
    double t[30];
    for (int f = 0; f < nf; f++) t[f] = (f / 3) * 0.2 + (f % 3) * 1e-6;
    rft_preproc_def d = rft_preproc_default_def();
    rft_track tr;
    char err[256] = "";
    int rc = rft_preprocess(t, NAN, X, Y, nf, NP, &d, &tr, err, sizeof err);
    print_message("refused: %s\n", err);
    assert_int_equal(rc, WC_ELIMIT);
    assert_non_null(strstr(err, "memory limit"));
    /* the same times with the gaps over --max-gap are separate 3-frame segments */
    d.max_gap_s = 0.1;
    rc = rft_preprocess(t, NAN, X, Y, nf, NP, &d, &tr, err, sizeof err);
    assert_int_equal(rc, WC_OK);
    assert_int_equal(tr.nseg, 10);
    rft_track_free(&tr);
    free(X);
    free(Y);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(t_long_gap_splits_first),
        cmocka_unit_test(t_fill_counts_against_limits),
        cmocka_unit_test(t_tiny_frame_interval_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
