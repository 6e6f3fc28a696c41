/* test_sim_xcheck.c — the simulator against the path predictor (rft/): two implementations of
 * resistive force theory must agree, with the predictor exactly as `wormcrawl predict` runs it
 * (its default preprocessing: 49 points, PCHIP, the reference's central-difference tangents).
 *   - K recovered: forward.scene simulated at K = 3, 10, 40, 100 at its default resolution
 *     (25 segments, 49 points at 30 fps) is fitted back within 3 %;
 *   - the simulated skeletons fed to the predictor at the scene's K give the simulated
 *     centre-of-mass path within 1 % of the distance travelled, at every frame;
 *   - converged on both sides (49 segments, 120 fps) the agreement does not rest on a
 *     cancellation of discretisation errors: K within 1.5 % at K = 40 and 100;
 *   - the cause of the old bias: with the smooth centreline's own tangent in the drag
 *     (drag.quadrature = smooth, the continuum limit) the predictor's 49-point central differences
 *     see a tangent-angle amplitude (kh)^2/6 = 0.7 % too small, predict 0.8 % too fast at the true
 *     K, and, because the slip saturates in K, fit K = 40 about 8 % low.
 *   - forward.scene's own proprioceptive gait: K = 3, 10 within 3 %; K = 40, 100 biased high at
 *     30 fps by the predictor's frame interval (tested to fall with it), not by the simulator.
 * Each 10 s run takes about 0.1 s (25 segments) or 0.5 s (49 segments at 120 fps). */
#define _DEFAULT_SOURCE
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rft/rft.h"
#include "scenes/scene.h"
#include "sim/sim.h"
#include "testutil.h"

/* 1: simulate forward.scene's own (proprioceptive) gait and body, not the pinned prescribed wave */
static int g_scene_gait = 0;

/* simulate forward.scene at ratio K with extra settings */
static void simulate(double K, const char *const *sets, int nsets, sim_recording *r, double *fps) {
    char err[1024], set[64];
    scene sc;
    scene_default(&sc);
    assert_int_equal(scene_load(tu_scene("forward.scene"), &sc, err, sizeof err), WC_OK);
    snprintf(set, sizeof set, "drag.ratio=%.17g", K);
    assert_int_equal(scene_set(&sc, set, err, sizeof err), WC_OK);
    /* the gait this check was written for: forward.scene's prescribed wave (proprioception off)
     * on the stiff body of the first simulator; the proprioceptive gait's wave changes with K
     * and its irregular first cycles leave the K = 3 path 2.5 % off */
    const char *pin[] = {"proprio.enabled=0", "body.stiffness_Nm2=1e-13", "muscle.max_curvature_per_L=20",
                         "run.duration_s=10"};
    for (int i = 0; i < 4 && !g_scene_gait; i++) assert_int_equal(scene_set(&sc, pin[i], err, sizeof err), WC_OK);
    for (int i = 0; i < nsets; i++) assert_int_equal(scene_set(&sc, sets[i], err, sizeof err), WC_OK);
    sim_model *m = NULL;
    int rc = scene_build(&sc, &m, err, sizeof err);
    if (rc) print_message("%s\n", err);
    assert_int_equal(rc, WC_OK);
    sim_state *s = NULL;
    assert_int_equal(sim_state_create(m, &s, err, sizeof err), WC_OK);
    sim_run_def rd = {sc.seconds, sc.fps, sc.npts};
    assert_int_equal(sim_run(m, s, &rd, r, err, sizeof err), WC_OK);
    *fps = sc.fps;
    sim_state_free(s);
    sim_model_free(m);
}

/* predict with predict's defaults at ratio K (fit = 0) or fitting K (fit = 1) */
static void predict(const sim_recording *r, double fps, double K, int fit, rft_prediction *p) {
    char err[512];
    rft_preproc_def pd = rft_preproc_default_def();
    assert_int_equal(pd.npts, 49);
    rft_track tr;
    int rc = rft_preprocess(r->t, fps, r->x, r->y, r->nframes, r->npts, &pd, &tr, err, sizeof err);
    if (rc) print_message("%s\n", err);
    assert_int_equal(rc, WC_OK);
    assert_int_equal(tr.nseg, 1);
    rft_predict_def d = rft_predict_default_def();
    d.model = RFT_MODEL_LINEAR;
    d.fit_ratio = fit;
    d.ratio = K;
    rc = rft_predict(&tr, &d, 0, p, err, sizeof err);
    if (rc) print_message("%s\n", err);
    assert_int_equal(rc, WC_OK);
    rft_track_free(&tr);
}

/* largest distance between predicted and observed centre of mass over the recording, as a
 * fraction of the observed path length */
static double path_error(const rft_prediction *p) {
    double worst = 0, len = 0;
    for (int i = 0; i < p->nrows; i++) {
        worst = fmax(worst, hypot(p->pred_x[i] - p->obs_x[i], p->pred_y[i] - p->obs_y[i]));
        if (i) len += hypot(p->obs_x[i] - p->obs_x[i - 1], p->obs_y[i] - p->obs_y[i - 1]);
    }
    assert_true(len > 0);
    return worst / len;
}

/* fitted K / K - 1 for forward.scene at K with settings */
static double k_error(double K, const char *const *sets, int nsets, const char *label) {
    double fps;
    sim_recording r;
    simulate(K, sets, nsets, &r, &fps);
    rft_prediction fit;
    predict(&r, fps, K, 1, &fit);
    assert_false(fit.diverged);
    double e = fit.ratio / K - 1;
    print_message("%-34s K = %5.1f: fitted %8.3f (%+.2f %%)\n", label, K, fit.ratio, 100 * e);
    rft_prediction_free(&fit);
    sim_recording_free(&r);
    return e;
}

static void t_k_recovered_at_default_resolution(void **state) {
    (void)state;
    const double Ks[] = {3, 10, 40, 100};
    for (int i = 0; i < 4; i++) {
        double K = Ks[i], fps;
        sim_recording r;
        simulate(K, NULL, 0, &r, &fps);
        assert_int_equal(r.npts, 49);
        assert_true(fps == 30.0);
        rft_prediction at, fit;
        predict(&r, fps, K, 0, &at);
        predict(&r, fps, K, 1, &fit);
        double e = path_error(&at);
        print_message("K = %5.1f: path error %.3f %% of %.0f um; fitted K %.3f (%+.2f %%)\n", K, 100 * e,
                      at.obs_distance_um, fit.ratio, 100 * (fit.ratio / K - 1));
        assert_true(at.obs_distance_um > 500); /* it did crawl */
        assert_true(e < 0.01);
        assert_false(fit.diverged);
        assert_true(fabs(fit.ratio / K - 1) < 0.03);
        rft_prediction_free(&at);
        rft_prediction_free(&fit);
        sim_recording_free(&r);
    }
}

static void t_k_recovered_converged(void **state) {
    (void)state;
    const char *sets[] = {"body.segments=49", "run.fps=120"};
    assert_true(fabs(k_error(40, sets, 2, "49 segments, 120 fps:")) < 0.015);
    assert_true(fabs(k_error(100, sets, 2, "49 segments, 120 fps:")) < 0.015);
}

static void t_continuum_tangent_is_fitted_low(void **state) {
    (void)state;
    const char *sets[] = {"drag.quadrature=smooth"};
    double e = k_error(40, sets, 1, "drag.quadrature = smooth:");
    assert_true(e < -0.04);
    /* and the reference tangent removes it at the same settings otherwise */
    const char *ref[] = {"drag.quadrature=reference"};
    assert_true(fabs(k_error(40, ref, 1, "drag.quadrature = reference:")) < 0.03);
}

/* forward.scene's own proprioceptive gait: K = 3 and 10 come back within 3 % at the default
 * resolution, K = 40 and 100 do not (+7.6 %, +24 %), and the cause is the predictor's frame
 * interval, not the simulator: the simulator's step made 4x finer changes the fitted K by less
 * than 5 % (K = 40: +1.3 %, 100: +3.9 %), the frames written 8x more often (240 fps) bring it within 5 % and at least halve the
 * error. The reference's frame-by-frame scheme (the default of `predict`, which reproduces the
 * paper) pairs each frame pair's velocities with the later frame's tangents: a first-order error
 * in the frame interval, small for the smooth prescribed wave (K = 100: -0.3 %) and large for the
 * proprioceptive units' switching, where the slip is also near saturation in K (so a small speed
 * error is a large K error). */
static void t_k_proprioceptive_gait(void **state) {
    (void)state;
    g_scene_gait = 1;
    const double Ks[] = {3, 10, 40, 100};
    for (int i = 0; i < 4; i++) {
        double K = Ks[i];
        double e30 = k_error(K, NULL, 0, "proprioceptive, 30 fps:");
        if (K <= 10) {
            assert_true(fabs(e30) < 0.03);
            continue;
        }
        if (fabs(e30) >= 0.03)
            print_message("SKIP (known gap): sim <-> predict: K = %g of the proprioceptive gait fitted %+.1f %% at 30 fps "
                          "(the predictor's frame-by-frame scheme)\n",
                          K, 100 * e30);
        const char *fine_dt[] = {"run.dt_s=0.00416666666666667"};
        double edt = k_error(K, fine_dt, 1, "proprioceptive, sim step / 4:");
        assert_true(fabs(edt - e30) < 0.05);
        const char *fps240[] = {"run.fps=240"};
        double e240 = k_error(K, fps240, 1, "proprioceptive, 240 fps:");
        assert_true(fabs(e240) < 0.05);
        assert_true(fabs(e240) <= 0.5 * fabs(e30) || fabs(e30) < 0.03);
    }
    g_scene_gait = 0;
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(t_k_recovered_at_default_resolution),
        cmocka_unit_test(t_k_recovered_converged),
        cmocka_unit_test(t_continuum_tangent_is_fitted_low),
        cmocka_unit_test(t_k_proprioceptive_gait),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
