/* test_sim_scene.c — scene files: every shipped scene loads and builds; values land where the
 * documentation says (units converted: degrees to radians, frame interval split into steps);
 * unknown sections and keys, duplicate keys, bad values and syntax errors are reported with the
 * file name and the right line; --set assignments apply and fail the same way; the INI writer
 * produces a file that reads back to the same scene. */
#define _DEFAULT_SOURCE
#include <glob.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rft/rft.h"
#include "scenes/scene.h"
#include "sim/sim.h"
#include "testutil.h"

/* write text to a scratch scene file and load it; returns the code, err filled */
static int load_text(const char *name, const char *text, scene *sc, char *err, size_t n) {
    const char *p = tu_tmppath(name);
    static char path[4096];
    snprintf(path, sizeof path, "%s", p);
    assert_int_equal(tu_write_file(path, text, strlen(text)), 0);
    scene_default(sc);
    err[0] = 0;
    return scene_load(path, sc, err, n);
}

/* Every scene file in scenes/ loads and builds (a new scene is covered without editing this list). */
static void t_shipped_scenes_load_and_build(void **state) {
    (void)state;
    char pat[4200];
    snprintf(pat, sizeof pat, "%s*.scene", tu_scene(""));
    glob_t g;
    assert_int_equal(glob(pat, 0, NULL, &g), 0);
    print_message("%zu scene files in scenes/\n", g.gl_pathc);
    assert_true(g.gl_pathc >= 8);
    for (size_t i = 0; i < g.gl_pathc; i++) {
        const char *base = strrchr(g.gl_pathv[i], '/');
        char name[256];
        snprintf(name, sizeof name, "%s", base ? base + 1 : g.gl_pathv[i]);
        const char *names[1] = {name};
        scene sc;
        char err[2048];
        scene_default(&sc);
        int rc = scene_load(g.gl_pathv[i], &sc, err, sizeof err);
        if (rc) print_message("%s\n", err);
        assert_int_equal(rc, WC_OK);
        if (strstr(names[0], "replay")) {
            const char *k = tu_shared("kymograms/omega_turn.npy");
            if (!k) {
                print_message("SKIP (build only): shared data 'kymograms/omega_turn.npy' is absent\n");
                continue;
            }
            char set[4200];
            snprintf(set, sizeof set, "replay.file=%s", k);
            assert_int_equal(scene_set(&sc, set, err, sizeof err), WC_OK);
        }
        sim_model *m = NULL;
        rc = scene_build(&sc, &m, err, sizeof err);
        if (rc) print_message("%s: %s\n", names[0], err);
        assert_int_equal(rc, WC_OK);
        sim_model_free(m);
    }
    globfree(&g);
}

static void t_values_and_units(void **state) {
    (void)state;
    scene sc;
    char err[1024];
    const char *text =
        "; comment\n"
        "[scene]\nname = test one\n"
        "[run]\nduration_s = 2.5 ; inline comment\nfps = 25\ndt_s = 0.01\n"
        "[body]\nsegments = 31\n"
        "[drag]\nratio = 7.5\nlaw = power\nscheme = explicit\n"
        "[initial]\nheading_deg = 90\n"
        "[omega]\nangle_deg = 180\n"
        "[muscle]\ncompensate = yes\n"
        "[timeline]\nevents = 0 forward, 1.5 reversal, 3 omega\ntransition_s = 0.25\n";
    int rc = load_text("values.scene", text, &sc, err, sizeof err);
    if (rc) print_message("%s\n", err);
    assert_int_equal(rc, WC_OK);
    assert_string_equal(sc.name, "test one");
    assert_true(sc.seconds == 2.5);
    assert_true(sc.fps == 25);
    /* 1/25 s frames, steps of at most 0.01 s: 4 steps of 0.01 s exactly */
    assert_true(fabs(scene_dt(&sc) - 0.01) < 1e-15);
    assert_int_equal(sc.sim.body.segments, 31);
    assert_true(sc.sim.drag.ratio == 7.5);
    assert_int_equal(sc.sim.drag.law, SIM_DRAG_POWER);
    assert_int_equal(sc.sim.drag.scheme, SIM_SCHEME_EXPLICIT);
    assert_true(fabs(sc.sim.heading0_rad - M_PI / 2) < 1e-15);
    assert_true(fabs(sc.neuro.omega.angle_rad - M_PI) < 1e-15);
    assert_int_equal(sc.neuro.muscle.compensate, 1);
    assert_int_equal(sc.neuro.nevents, 3);
    assert_int_equal(sc.neuro.events[1].behaviour, NEURO_REVERSAL);
    assert_true(sc.neuro.events[1].start_s == 1.5);
    assert_int_equal(sc.neuro.events[2].behaviour, NEURO_OMEGA);
    assert_true(sc.neuro.transition_s == 0.25);
    /* untouched keys keep their defaults */
    sim_def d = sim_default_def();
    assert_true(sc.sim.body.length_um == d.body.length_um);
    /* the default name is the file name without .scene */
    rc = load_text("named.scene", "[run]\nfps = 30\n", &sc, err, sizeof err);
    assert_int_equal(rc, WC_OK);
    assert_non_null(strstr(sc.name, "named"));
    assert_null(strstr(sc.name, ".scene"));
}

/* an error must name the scratch file and the line, and mention what */
static void expect_error(const char *text, int line, const char *what, int code) {
    scene sc;
    char err[1024], want[64];
    int rc = load_text("bad.scene", text, &sc, err, sizeof err);
    print_message("%s\n", err);
    assert_int_equal(rc, code);
    snprintf(want, sizeof want, "bad.scene:%d: ", line);
    assert_non_null(strstr(err, want));
    assert_non_null(strstr(err, what));
}

static void t_errors_name_file_and_line(void **state) {
    (void)state;
    expect_error("[run]\nfps = 30\n\n[body]\nsegmnts = 25\n", 5, "body.segmnts: unknown key", WC_EFORMAT);
    expect_error("[run]\nfps = 30\n[bodyy]\nsegments = 25\n", 4, "[bodyy]: unknown section", WC_EFORMAT);
    expect_error("[body]\nsegments = 25\nsegments = 30\n", 3, "given twice (first on line 2)", WC_EFORMAT);
    expect_error("[body]\n; fine\nsegments = 5\n", 3, "body.segments: 5 is out of range", WC_EVALUE);
    expect_error("[body]\nsegments = 2.5\n", 2, "not an integer", WC_EVALUE);
    expect_error("[drag]\nratio = fast\n", 2, "drag.ratio: 'fast' is not a number", WC_EVALUE);
    expect_error("[drag]\nratio = nan\n", 2, "not a number", WC_EVALUE);
    expect_error("[drag]\nlaw = quadratic\n", 2, "not linear or power", WC_EVALUE);
    expect_error("[timeline]\nevents = 0 forward, 2 sideways\n", 2, "unknown behaviour 'sideways'", WC_EVALUE);
    expect_error("[timeline]\nevents = 3 forward, 2 reversal\n", 2, "not after event 1", WC_EVALUE);
    expect_error("[run]\nthis line has no equals sign\n", 2, "syntax error", WC_EFORMAT);
    expect_error("fps = 30\n", 1, "outside any [section]", WC_EFORMAT);
    /* inih reads lines of at most 199 characters: longer ones are refused, not split */
    {
        char longtext[400];
        snprintf(longtext, sizeof longtext, "[scene]\ndescription = %0250d\n", 0);
        expect_error(longtext, 2, "line too long", WC_EFORMAT);
    }
    /* Windows line ends are fine, and still counted right */
    expect_error("[run]\r\nfps = 25\r\n[body]\r\nsegmnts = 3\r\n", 4, "unknown key", WC_EFORMAT);
    /* the first error is the one reported */
    expect_error("[run]\nfps = 30\n[body]\nsegments = 5\nfoo = 1\n", 4, "segments", WC_EVALUE);
    /* a missing file */
    scene sc;
    char err[512];
    scene_default(&sc);
    assert_int_equal(scene_load("/nonexistent/x.scene", &sc, err, sizeof err), WC_EOPEN);
    assert_non_null(strstr(err, "/nonexistent/x.scene"));
}

static void t_set_assignments(void **state) {
    (void)state;
    scene sc;
    char err[512];
    scene_default(&sc);
    assert_int_equal(scene_set(&sc, "drag.ratio=12.5", err, sizeof err), WC_OK);
    assert_true(sc.sim.drag.ratio == 12.5);
    assert_int_equal(scene_set(&sc, "timeline.events=0 pause, 1 forward", err, sizeof err), WC_OK);
    assert_int_equal(sc.neuro.nevents, 2);
    assert_int_equal(sc.neuro.events[0].behaviour, NEURO_PAUSE);
    assert_int_equal(scene_set(&sc, "drag.ratio=0.5", err, sizeof err), WC_EVALUE);
    assert_non_null(strstr(err, "drag.ratio"));
    assert_true(sc.sim.drag.ratio == 12.5); /* unchanged by the failed set */
    assert_int_equal(scene_set(&sc, "drag.colour=red", err, sizeof err), WC_EFORMAT);
    assert_non_null(strstr(err, "unknown key"));
    assert_int_equal(scene_set(&sc, "ratio=3", err, sizeof err), WC_EFORMAT);
    /* a model-level check the parser cannot do: events closer than the transition */
    assert_int_equal(scene_set(&sc, "timeline.events=0 forward, 0.2 reversal", err, sizeof err), WC_OK);
    sim_model *m = NULL;
    /* the cause's own code comes through: neuro rejects the def as a bad argument */
    assert_int_equal(scene_build(&sc, &m, err, sizeof err), WC_EARG);
    print_message("%s\n", err);
    assert_non_null(strstr(err, "transition_s"));
    assert_null(m);
}

static char *write_text(const scene *sc, const char *name) {
    char path[4096];
    snprintf(path, sizeof path, "%s", tu_tmppath(name));
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    assert_int_equal(scene_write(sc, f), 0);
    fclose(f);
    size_t n = 0;
    char *t = tu_read_file(path, &n);
    assert_non_null(t);
    return t;
}

static void t_writer_round_trip(void **state) {
    (void)state;
    scene a, b;
    char err[1024];
    scene_default(&a);
    assert_int_equal(scene_load(tu_scene("escape.scene"), &a, err, sizeof err), WC_OK);
    assert_int_equal(scene_set(&a, "omega.angle_deg=123.25", err, sizeof err), WC_OK);
    assert_int_equal(scene_set(&a, "drag.phi=1.15", err, sizeof err), WC_OK);
    char *ta = write_text(&a, "written_a.scene");
    char path[4096];
    snprintf(path, sizeof path, "%s", tu_tmppath("written_a.scene"));
    scene_default(&b);
    int rc = scene_load(path, &b, err, sizeof err);
    if (rc) print_message("%s\n", err);
    assert_int_equal(rc, WC_OK);
    char *tb = write_text(&b, "written_b.scene");
    /* line by line: identical, or numbers equal to round-off (degrees <-> radians) */
    char *sa = NULL, *sb = NULL;
    char *la = strtok_r(ta, "\n", &sa), *lb = strtok_r(tb, "\n", &sb);
    int lines = 0;
    while (la && lb) {
        if (strcmp(la, lb) != 0) {
            const char *ea = strchr(la, '='), *eb = strchr(lb, '=');
            assert_non_null(ea);
            assert_non_null(eb);
            assert_int_equal(ea - la, eb - lb);
            assert_memory_equal(la, lb, (size_t)(ea - la));
            double va = atof(ea + 1), vb = atof(eb + 1);
            assert_true(fabs(va - vb) <= 1e-13 * fabs(va));
        }
        lines++;
        la = strtok_r(NULL, "\n", &sa);
        lb = strtok_r(NULL, "\n", &sb);
    }
    assert_null(la);
    assert_null(lb);
    assert_true(lines > 60);
    assert_true(fabs(b.neuro.omega.angle_rad - 123.25 * M_PI / 180) < 1e-14);
    assert_true(b.sim.drag.power_phi == 1.15);
    assert_int_equal(b.neuro.nevents, 5);
    free(ta);
    free(tb);
}

/* drag of a built scene: alpha_t (N s/m^2) and K */
static void built_drag(scene *sc, double *at, double *K) {
    char err[1024];
    sim_model *m = NULL;
    int rc = scene_build(sc, &m, err, sizeof err);
    if (rc) print_message("%s\n", err);
    assert_int_equal(rc, WC_OK);
    *at = sim_drag_alpha_t(&sim_model_def(m)->drag);
    *K = sim_model_def(m)->drag.ratio;
    sim_model_free(m);
}

/* A scene names its medium; the table (rft/rft_medium.c) gives alpha_t and K; a hand-set value
 * wins; bad names are errors naming the file and line; writers record the effective drag. */
static void t_medium(void **state) {
    (void)state;
    char err[1024];
    scene sc;
    double at, K;
    /* the table's rows, checked against the published numbers written out here */
    rft_medium md;
    assert_int_equal(rft_medium_lookup("buffer", &md, err, sizeof err), WC_OK);
    assert_true(md.kind == RFT_MEDIUM_LIQUID && md.viscosity_mPa_s == 1.0);
    assert_true(md.alpha_t_Ns_m2 == 3.3e-3 && md.alpha_n_Ns_m2 == 5.2e-3); /* BBC 2012 eq. 1 */
    assert_int_equal(rft_medium_lookup("agar-2pct", &md, err, sizeof err), WC_OK);
    assert_true(md.kind == RFT_MEDIUM_GEL && md.agar_pct == 2.0);
    assert_true(md.alpha_t_Ns_m2 == 3.2 && md.alpha_n_Ns_m2 == 128.0); /* Wallace 1969, K = 40 */
    assert_int_equal(rft_medium_lookup("agar", &md, err, sizeof err), WC_OK);
    assert_string_equal(md.name, "agar-2pct");
    /* a Newtonian liquid: coefficients proportional to the viscosity, K that of buffer */
    assert_int_equal(rft_medium_lookup("viscous:28000", &md, err, sizeof err), WC_OK);
    assert_true(tu_reldiff(md.alpha_t_Ns_m2, 28000 * 3.3e-3) < 1e-14);
    assert_true(tu_reldiff(md.alpha_n_Ns_m2 / md.alpha_t_Ns_m2, 5.2 / 3.3) < 1e-14);
    assert_string_equal(md.name, "viscous:28000");
    /* other agar concentrations: no linear coefficients */
    assert_int_equal(rft_medium_lookup("agar-3pct", &md, err, sizeof err), WC_OK);
    assert_true(isnan(md.alpha_t_Ns_m2) && md.agar_pct == 3.0);
    assert_int_equal(rft_medium_lookup("honey", &md, err, sizeof err), WC_EARG);
    assert_non_null(strstr(err, "honey"));
    assert_int_equal(rft_medium_lookup("viscous:abc", &md, err, sizeof err), WC_EARG);

    /* buffer from a file */
    assert_int_equal(load_text("med1.scene", "[drag]\nmedium = buffer\n", &sc, err, sizeof err), WC_OK);
    built_drag(&sc, &at, &K);
    assert_true(at == 3.3e-3 && tu_reldiff(K, 5.2 / 3.3) < 1e-14);
    /* a hand-set ratio wins over the medium's, alpha_t stays the medium's */
    assert_int_equal(load_text("med2.scene", "[drag]\nratio = 7\nmedium = viscous:100\n", &sc, err, sizeof err), WC_OK);
    built_drag(&sc, &at, &K);
    assert_true(tu_reldiff(at, 0.33) < 1e-14 && K == 7);
    /* --set after the file: a new medium replaces the old one's coefficients */
    assert_int_equal(scene_set(&sc, "drag.medium=agar-2pct", err, sizeof err), WC_OK);
    built_drag(&sc, &at, &K);
    assert_true(at == 3.2 && K == 7);
    /* errors name the file and the line */
    assert_int_equal(load_text("med3.scene", "[drag]\n\nmedium = jelly\n", &sc, err, sizeof err), WC_EVALUE);
    assert_non_null(strstr(err, "med3.scene:3:"));
    assert_non_null(strstr(err, "drag.medium"));
    /* a medium without linear coefficients fails at build unless both are set by hand */
    assert_int_equal(load_text("med4.scene", "[drag]\nmedium = agar-3pct\n", &sc, err, sizeof err), WC_OK);
    sim_model *m = NULL;
    assert_int_equal(scene_build(&sc, &m, err, sizeof err), WC_EVALUE);
    assert_non_null(strstr(err, "agar-3pct"));
    assert_null(m);
    assert_int_equal(scene_set(&sc, "drag.alpha_t_Ns_m2=2", err, sizeof err), WC_OK);
    assert_int_equal(scene_set(&sc, "drag.ratio=30", err, sizeof err), WC_OK);
    built_drag(&sc, &at, &K);
    assert_true(at == 2 && K == 30);
    /* the writer records the effective drag, so the written scene reads back to the same run */
    assert_int_equal(load_text("med5.scene", "[drag]\nmedium = buffer\n", &sc, err, sizeof err), WC_OK);
    char *t = write_text(&sc, "med5_written.scene");
    assert_non_null(strstr(t, "medium = buffer"));
    assert_non_null(strstr(t, "alpha_t_Ns_m2 = 0.0033"));
    free(t);
    scene back;
    scene_default(&back);
    char path[4096];
    snprintf(path, sizeof path, "%s", tu_tmppath("med5_written.scene"));
    assert_int_equal(scene_load(path, &back, err, sizeof err), WC_OK);
    built_drag(&back, &at, &K);
    assert_true(at == 3.3e-3 && tu_reldiff(K, 5.2 / 3.3) < 1e-14);
}

/* `run` records the medium: summary.json's medium and medium_kind, WCON metadata "media". */
static void t_run_records_medium(void **state) {
    (void)state;
    char dir[4096];
    snprintf(dir, sizeof dir, "%s", tu_tmppath("medium_run"));
    assert_int_equal(tu_cli_run(NULL, "run '%s' -o '%s' -q --seconds 1 --set drag.medium=viscous:50",
                                tu_scene("swim.scene"), dir), 0);
    char p[4200];
    snprintf(p, sizeof p, "%s/summary.json", dir);
    char *js = tu_read_file(p, NULL);
    assert_non_null(js);
    assert_non_null(strstr(js, "\"medium\":\"viscous:50\""));
    assert_non_null(strstr(js, "\"medium_kind\":\"liquid\""));
    assert_non_null(strstr(js, "\"viscosity_mPa_s\":50"));
    assert_non_null(strstr(js, "\"drag_from_medium\":true"));
    free(js);
    snprintf(p, sizeof p, "%s/worm.wcon", dir);
    char *wc = tu_read_file(p, NULL);
    assert_non_null(wc);
    assert_non_null(strstr(wc, "\"media\":\"viscous:50\""));
    free(wc);
    /* a hand-set alpha_t: the medium is still recorded, but not as the drag's source */
    assert_int_equal(tu_cli_run(NULL, "run '%s' -o '%s' -q --seconds 1 --set drag.alpha_t_Ns_m2=0.01",
                                tu_scene("forward.scene"), dir), 0);
    snprintf(p, sizeof p, "%s/summary.json", dir);
    js = tu_read_file(p, NULL);
    assert_non_null(strstr(js, "\"medium\":\"agar-2pct\""));
    assert_non_null(strstr(js, "\"medium_kind\":\"gel\""));
    assert_non_null(strstr(js, "\"drag_from_medium\":false"));
    free(js);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(t_shipped_scenes_load_and_build),
        cmocka_unit_test(t_values_and_units),
        cmocka_unit_test(t_errors_name_file_and_line),
        cmocka_unit_test(t_set_assignments),
        cmocka_unit_test(t_writer_round_trip),
        cmocka_unit_test(t_medium),
        cmocka_unit_test(t_run_records_medium),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
