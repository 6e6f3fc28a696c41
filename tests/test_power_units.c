/* test_power_units.c — the power law in Rabets et al.'s own units (velocities in um/s):
 *   - Rabets et al. 2014's table (Biophys. J. 107:1980, Fig. 5, as tabulated in Crawl_Model's
 *     Fig4_SCRIPT.m) and its interpolation in agar concentration (Octave's interp1), the 2 %
 *     values of Keaveny & Brown; media without power-law data are refused;
 *   - the simulator under drag.law = power: the motion does not depend on the frame rate the
 *     worm is recorded at (15 or 60 fps: the same path), and the same simulated worm written in
 *     micrometres or in millimetres is predicted the same by `wormcrawl predict --model power`;
 *   - the unconverted family (body lengths per frame) is what changes with the frame rate.
 * The comparison with Crawl_Model's converted path is in test_rft_reference.c. */
#define _DEFAULT_SOURCE
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <yajl/yajl_tree.h>

#include "io/io.h"
#include "rft/rft.h"
#include "scenes/scene.h"
#include "sim/sim.h"
#include "testutil.h"

static void t_rabets_table(void **state) {
    (void)state;
    const rft_power_row *rows;
    int n = rft_power_table(&rows);
    assert_int_equal(n, 5);
    char err[256];
    rft_power_def p;
    for (int i = 0; i < n; i++) { /* at the measured concentrations: the measured values */
        assert_int_equal(rft_power_agar(rows[i].agar_pct, &p, err, sizeof err), WC_OK);
        assert_true(fabs(p.beta_t - rows[i].beta_t) < 1e-15 && fabs(p.beta_n - rows[i].beta_n) < 1e-14);
        assert_true(fabs(p.gamma_t - rows[i].gamma_t) < 1e-15 && fabs(p.gamma_n - rows[i].gamma_n) < 1e-15);
    }
    /* 2 % by interp1 between 1.7 and 3 %, as Fig4_SCRIPT.m (the values its fixture header prints) */
    assert_int_equal(rft_power_agar(2.0, &p, err, sizeof err), WC_OK);
    assert_true(fabs(p.beta_t - 0.30615384615384617) < 1e-15);
    assert_true(fabs(p.beta_n - 7.0538461538461537) < 1e-14);
    assert_true(fabs(p.gamma_t - 0.60307692307692307) < 1e-15);
    assert_true(fabs(p.gamma_n - 0.30769230769230771) < 1e-15);
    rft_power_def d = rft_power_default_def();
    assert_true(d.beta_t == p.beta_t && d.beta_n == p.beta_n && d.gamma_t == p.gamma_t && d.gamma_n == p.gamma_n);
    /* linear between nodes: halfway between 3 and 4 % */
    assert_int_equal(rft_power_agar(3.5, &p, err, sizeof err), WC_OK);
    assert_true(fabs(p.beta_n - 0.5 * (7.9 + 7.3)) < 1e-14 && fabs(p.gamma_t - 0.5 * (0.68 + 0.77)) < 1e-15);
    /* no data outside 1..6 % */
    assert_int_equal(rft_power_agar(0.5, &p, err, sizeof err), WC_EARG);
    assert_non_null(strstr(err, "1-6 %"));
    assert_int_equal(rft_power_agar(6.5, &p, err, sizeof err), WC_EARG);
    assert_int_equal(rft_power_agar(NAN, &p, err, sizeof err), WC_EARG);
    /* media by name */
    rft_power_def q;
    assert_int_equal(rft_power_medium("agar-2pct", &q, err, sizeof err), WC_OK);
    assert_true(q.beta_n == d.beta_n && q.gamma_n == d.gamma_n);
    assert_int_equal(rft_power_medium("agar:3.5", &q, err, sizeof err), WC_OK);
    assert_true(fabs(q.beta_n - 7.6) < 1e-14);
    const char *none[] = {"buffer", "water", "viscous:28000", "agar-2", "agar-pct", "", NULL};
    for (int i = 0; none[i]; i++) {
        err[0] = 0;
        assert_int_equal(rft_power_medium(none[i], &q, err, sizeof err), WC_EARG);
        assert_non_null(strstr(err, "no power-law data"));
    }
    assert_int_equal(rft_power_medium(NULL, &q, err, sizeof err), WC_EARG);
    assert_int_equal(rft_power_medium("agar-9pct", &q, err, sizeof err), WC_EARG); /* out of range */
}

/* Scenes name the medium (drag.medium, sim-gait's table): under drag.law = power it takes
 * Rabets' row for that agar, a medium without power-law data is refused with a clear error, and
 * coefficients the scene sets itself win. */
static void t_scene_medium(void **state) {
    (void)state;
    char err[1024];
    scene sc;
    scene_default(&sc);
    assert_int_equal(scene_load(tu_scene("forward.scene"), &sc, err, sizeof err), WC_OK);
    assert_int_equal(scene_set(&sc, "drag.law=power", err, sizeof err), WC_OK);
    assert_int_equal(scene_set(&sc, "drag.medium=agar-4pct", err, sizeof err), WC_OK);
    sim_def sd = sc.sim;
    assert_int_equal(scene_apply_medium(&sc, &sd, err, sizeof err), WC_OK);
    assert_true(sd.drag.power.beta_t == 0.24 && sd.drag.power.beta_n == 7.3);
    assert_true(sd.drag.power.gamma_t == 0.77 && sd.drag.power.gamma_n == 0.34);
    assert_int_equal(scene_set(&sc, "drag.gamma_n=0.5", err, sizeof err), WC_OK);
    sd = sc.sim;
    assert_int_equal(scene_apply_medium(&sc, &sd, err, sizeof err), WC_OK);
    assert_true(sd.drag.power.gamma_n == 0.5 && sd.drag.power.beta_n == 7.3);
    assert_int_equal(scene_set(&sc, "drag.medium=buffer", err, sizeof err), WC_OK);
    sim_model *m = NULL;
    err[0] = 0;
    assert_int_not_equal(scene_build(&sc, &m, err, sizeof err), WC_OK);
    assert_null(m);
    print_message("%s\n", err);
    assert_non_null(strstr(err, "drag.medium"));
    assert_non_null(strstr(err, "no power-law data"));
}

/* forward.scene under the power law, recorded at fps for `seconds` with time steps <= dt */
static void sim_power(double fps, double dt, double seconds, sim_recording *r) {
    char err[1024], set[64];
    scene sc;
    scene_default(&sc);
    assert_int_equal(scene_load(tu_scene("forward.scene"), &sc, err, sizeof err), WC_OK);
    assert_int_equal(scene_set(&sc, "drag.law=power", err, sizeof err), WC_OK);
    /* the prescribed wave on the stiff body of the first simulator (the proprioceptive gait of
     * forward.scene decides its switches from the body's state, which a first-order drag moves
     * with dt) */
    const char *pin[] = {"proprio.enabled=0", "body.stiffness_Nm2=1e-13", "muscle.max_curvature_per_L=20"};
    for (int i = 0; i < 3; i++) assert_int_equal(scene_set(&sc, pin[i], err, sizeof err), WC_OK);
    snprintf(set, sizeof set, "run.fps=%g", fps);
    assert_int_equal(scene_set(&sc, set, err, sizeof err), WC_OK);
    snprintf(set, sizeof set, "run.dt_s=%.17g", dt);
    assert_int_equal(scene_set(&sc, set, err, sizeof err), WC_OK);
    sim_model *m = NULL;
    int rc = scene_build(&sc, &m, err, sizeof err);
    if (rc) print_message("%s\n", err);
    assert_int_equal(rc, WC_OK);
    sim_state *s = NULL;
    assert_int_equal(sim_state_create(m, &s, err, sizeof err), WC_OK);
    sim_run_def rd = {seconds, sc.fps, sc.npts};
    rc = sim_run(m, s, &rd, r, err, sizeof err);
    if (rc) print_message("%s\n", err);
    assert_int_equal(rc, WC_OK);
    sim_state_free(s);
    sim_model_free(m);
}

/* largest distance between the centre-of-mass paths of a (every frame) and b (every k-th
 * frame) at their common times, and a's path length */
static double path_gap(const sim_recording *a, const sim_recording *b, int k, double *dist) {
    double worst = 0;
    *dist = 0;
    for (int f = 0; f < a->nframes; f++) {
        int g = k * f;
        assert_true(g < b->nframes);
        assert_true(fabs(a->t[f] - b->t[g]) < 1e-9);
        worst = fmax(worst, hypot(a->cm_x[f] - b->cm_x[g], a->cm_y[f] - b->cm_y[g]));
        if (f > 0) *dist += hypot(a->cm_x[f] - a->cm_x[f - 1], a->cm_y[f] - a->cm_y[f - 1]);
    }
    return worst;
}

/* The simulated power-law worm moves the same whatever frame rate it is recorded at: the frame
 * rate used to be the velocity unit of the coefficients (drag.power_fps), now the coefficients
 * take um/s. 15 and 60 fps with the same time step: the same path to rounding. Halving the time
 * step moves it by under 2 % (the power law's secant drag is first order in dt). */
static void t_sim_frame_rate(void **state) {
    (void)state;
    sim_recording a, b, c;
    sim_power(15, 1.0 / 120, 6, &a);
    sim_power(60, 1.0 / 120, 6, &b);
    sim_power(60, 1.0 / 240, 6, &c);
    double dist, dist2;
    double gap = path_gap(&a, &b, 4, &dist), gap_dt = path_gap(&a, &c, 4, &dist2);
    print_message("power law in the simulator, 15 vs 60 fps: %.3g um apart over %.1f um; time step 1/120 vs "
                  "1/240 s: %.3g um apart\n", gap, dist, gap_dt);
    assert_true(dist > 500);
    assert_true(gap < 1e-9 * dist);
    assert_true(gap_dt < 0.02 * dist);
    sim_recording_free(&a);
    sim_recording_free(&b);
    sim_recording_free(&c);
}

/* a simulated recording as WCON text with lengths in `unit` (um or mm) */
static void write_wcon(const char *path, const sim_recording *r, const char *unit) {
    double k = strcmp(unit, "mm") == 0 ? 1e-3 : 1.0;
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "{\"units\":{\"t\":\"s\",\"x\":\"%s\",\"y\":\"%s\"},\"data\":[{\"id\":\"1\",\"t\":[", unit, unit);
    for (int i = 0; i < r->nframes; i++) fprintf(f, "%s%.17g", i ? "," : "", r->t[i]);
    for (int c = 0; c < 2; c++) {
        fprintf(f, "],\"%s\":[", c ? "y" : "x");
        const double *v = c ? r->y : r->x;
        for (int i = 0; i < r->nframes; i++) {
            fprintf(f, "%s[", i ? "," : "");
            for (int p = 0; p < r->npts; p++) fprintf(f, "%s%.17g", p ? "," : "", k * v[(size_t)i * r->npts + p]);
            fputc(']', f);
        }
    }
    fprintf(f, "]}]}\n");
    assert_int_equal(fclose(f), 0);
}

static double predict_distance(const char *wcon, const char *extra) {
    char cmd[2048], *out = NULL;
    snprintf(cmd, sizeof cmd, "'%s' predict '%s' --model power %s --json", tu_cli(), wcon, extra);
    assert_int_equal(tu_run(cmd, &out), 0);
    yajl_val v = yajl_tree_parse(out, NULL, 0);
    assert_non_null(v);
    const char *key[] = {"pred_distance_um", NULL};
    yajl_val d = yajl_tree_get(v, key, yajl_t_number);
    assert_non_null(d);
    double x = YAJL_GET_DOUBLE(d);
    yajl_tree_free(v);
    free(out);
    return x;
}

/* The same simulated worm in micrometres or millimetres: the same predicted path. */
static void t_um_or_mm(void **state) {
    (void)state;
    sim_recording r;
    sim_power(30, 1.0 / 60, 6, &r);
    char um[512], mm[512];
    snprintf(um, sizeof um, "%s", tu_tmppath("power_um.wcon"));
    snprintf(mm, sizeof mm, "%s", tu_tmppath("power_mm.wcon"));
    write_wcon(um, &r, "um");
    write_wcon(mm, &r, "mm");
    double obs = 0;
    for (int f = 1; f < r.nframes; f++) obs += hypot(r.cm_x[f] - r.cm_x[f - 1], r.cm_y[f] - r.cm_y[f - 1]);
    double du = predict_distance(um, ""), dm = predict_distance(mm, "");
    double bu = predict_distance(um, "--body-frame"), bm = predict_distance(mm, "--body-frame");
    print_message("simulated %.1f um; predicted (physical units) %.2f um from um, %.2f um from mm; body frame "
                  "%.2f / %.2f um\n", obs, du, dm, bu, bm);
    assert_true(du > 0.5 * obs && du < 1.5 * obs);
    assert_true(tu_reldiff(du, dm) < 1e-9);
    assert_true(tu_reldiff(bu, bm) < 1e-9);
    sim_recording_free(&r);
}

/* predict's options for the power law: the JSON says which units and agar were used; the phi
 * fit says when it is not determined; the options are refused for the linear model and outside
 * Rabets' table. */
static void t_cli_options(void **state) {
    (void)state;
    TU_SHARED_OR_SKIP(path, "wt2/CB4853_short.wcon");
    char cmd[4096], *out = NULL;
    snprintf(cmd, sizeof cmd, "'%s' predict '%s' --model power --agar 3 --power-units body-per-frame --json", tu_cli(), path);
    assert_int_equal(tu_run(cmd, &out), 0);
    yajl_val v = yajl_tree_parse(out, NULL, 0);
    assert_non_null(v);
    const char *ku[] = {"power_units", NULL}, *ka[] = {"agar_pct", NULL};
    assert_string_equal(YAJL_GET_STRING(yajl_tree_get(v, ku, yajl_t_string)), "body-per-frame");
    assert_true(YAJL_GET_DOUBLE(yajl_tree_get(v, ka, yajl_t_number)) == 3);
    yajl_tree_free(v);
    free(out);
    /* the phi fit in the physical family runs to the end of its range on CB4853: it says so, and
     * its interval has no upper bound */
    snprintf(cmd, sizeof cmd, "'%s' predict '%s' --model power --phi fit", tu_cli(), path);
    assert_int_equal(tu_run(cmd, &out), 0);
    print_message("%s", out);
    assert_non_null(strstr(out, "at the end of the searched range, not determined"));
    assert_non_null(strstr(out, "95 % interval: phi > "));
    free(out);
    char errp[1024];
    snprintf(errp, sizeof errp, "%s", tu_tmppath("power_opts.err"));
    const char *bad[][2] = {{"--agar 7 --model power", "1..6"},
                            {"--agar 2", "apply to --model power only"},
                            {"--power-units metric --model power", "physical"}};
    for (int i = 0; i < 3; i++) {
        assert_int_equal(tu_cli_run(errp, "predict '%s' %s", path, bad[i][0]), 2);
        char *e = tu_read_file(errp, NULL);
        assert_non_null(e);
        assert_non_null(strstr(e, bad[i][1]));
        free(e);
    }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(t_rabets_table),
        cmocka_unit_test(t_scene_medium),
        cmocka_unit_test(t_sim_frame_rate),
        cmocka_unit_test(t_um_or_mm),
        cmocka_unit_test(t_cli_options),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
