/* test_robust.c — the noise-robust K estimator (rft_robust.c) on its development set (real
 * eigenworm postures moved at a known K with 0-5 um of tracking noise; tests/robust_matrix.h says
 * how the set is built and split; the held-out set is test_robust_heldout.c), plus:
 *   - the tracking noise it estimates from the data itself, against the noise added;
 *   - CB4853 (16.6 s, a fifth of its frames filled over gaps): it says it cannot tell rather than
 *     return a number, where the reference objective runs to no slip. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/io.h"
#include "rft/rft.h"
#include "robust_matrix.h"
#include "synth.h"
#include "testutil.h"

#if defined(__SANITIZE_ADDRESS__)
#define QUICK 1 /* the sanitizer build runs K = 10, 100 at 0 and 2 um on 1500 frames */
#else
#define QUICK 0
#endif

static void t_development_set(void **state) {
    (void)state;
    rm_case *c = NULL;
    int n = rm_run(0, QUICK, &c);
    if (n < 0) {
        print_message("SKIP: shared data 'eigenworms/' is absent (../shared/data)\n");
        skip();
    }
    if (QUICK) print_message("SKIP (sanitizer build): the reduced matrix only; the release build runs all of it\n");
    assert_int_equal(rm_check(c, n, "development set", QUICK ? 0.5 : 0.7, NULL, NULL, NULL), 0);
    assert_true(n == (QUICK ? 36 : 216));
    free(c);
}

/* The noise level the estimator finds in the data: a crawler (travelling wave, 0.45 Hz, 60 s)
 * moved at K = 40 with 0, 1, 2 um of Gaussian noise per coordinate. */
static void t_noise_from_the_data(void **state) {
    (void)state;
    enum { NF = 1800, NP = 49 };
    double *X = malloc(sizeof(double) * NF * NP), *Y = malloc(sizeof(double) * NF * NP);
    double *mx = malloc(sizeof(double) * NF * NP), *my = malloc(sizeof(double) * NF * NP);
    synth_wave(0.8, 0.65, 0.45 / 30, NP, NF, X, Y);
    for (int i = 0; i < NF * NP; i++) {
        X[i] *= 1000;
        Y[i] *= 1000;
    }
    assert_int_equal(synth_move_body(X, Y, NP, NF, 30, 40, 0, mx, my), 0);
    const double sd[3] = {0, 1, 2};
    for (int k = 0; k < 3; k++) {
        double *nx = malloc(sizeof(double) * NF * NP), *ny = malloc(sizeof(double) * NF * NP);
        memcpy(nx, mx, sizeof(double) * NF * NP);
        memcpy(ny, my, sizeof(double) * NF * NP);
        unsigned long long seed = 77 + k;
        synth_noise(nx, NF * NP, sd[k], &seed);
        synth_noise(ny, NF * NP, sd[k], &seed);
        rft_track tr;
        char err[256];
        assert_int_equal(rft_preprocess(NULL, 30, nx, ny, NF, NP, NULL, &tr, err, sizeof err), WC_OK);
        rft_fit_result r;
        rft_robust_info inf;
        assert_int_equal(rft_fit_linear_robust_ex(&tr, NULL, NULL, &r, &inf), WC_OK);
        print_message("noise %g um: estimated %.3f um (tangent angle %.4f rad), period %.2f s; K %.4g [%.4g, %.4g]%s\n",
                      sd[k], inf.noise_um, inf.tangent_noise_rad, inf.period_s, inf.estimate, r.lo, r.hi,
                      r.resolved ? "" : " (not resolved)");
        if (sd[k] > 0) assert_true(fabs(inf.noise_um / sd[k] - 1) < 0.10);
        else assert_true(inf.noise_um < 0.05);
        assert_true(fabs(inf.period_s - 1 / 0.45) < 0.1);
        assert_true(r.resolved && fabs(r.value / 40 - 1) < 0.02);
        assert_true(r.lo <= r.value && r.value <= r.hi);
        rft_track_free(&tr);
        free(nx);
        free(ny);
    }
    free(X);
    free(Y);
    free(mx);
    free(my);
}

/* CB4853: the reference objective falls all the way to no slip; the robust estimator does not
 * return a number (too little of the recording is measured for its interval) and says why. */
static void t_cb4853_cannot_tell(void **state) {
    (void)state;
    TU_SHARED_OR_SKIP(path, "wt2/CB4853_short_features.mat");
    io_recording rec;
    char err[512];
    assert_int_equal(io_read(path, NULL, &rec, err, sizeof err), WC_OK);
    const io_worm *w = &rec.worms[0];
    rft_preproc_def pd = rft_preproc_default_def();
    pd.length_um = w->length_um;
    rft_track tr;
    assert_int_equal(rft_preprocess(w->t, w->fps, w->x, w->y, w->nframes, w->npts, &pd, &tr, err, sizeof err), WC_OK);
    rft_fit_result r;
    rft_robust_info inf;
    assert_int_equal(rft_fit_linear_robust_ex(&tr, NULL, NULL, &r, &inf), WC_OK);
    print_message("CB4853: estimate %.4g from %d measured frames in %d blocks of %d; value %g [%g, %g]\n", inf.estimate,
                  inf.frames, inf.interval.nblocks, inf.interval.block, r.value, r.lo, r.hi);
    assert_false(r.resolved);
    assert_true(isnan(r.value));
    assert_true(inf.frames < tr.nframes_grid); /* the filled frames are left out */
    rft_track_free(&tr);
    io_recording_free(&rec);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(t_noise_from_the_data),
        cmocka_unit_test(t_cb4853_cannot_tell),
        cmocka_unit_test(t_development_set),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
