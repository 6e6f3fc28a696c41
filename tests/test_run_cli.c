/* test_run_cli.c — `wormcrawl run` end to end and the scene_run pipeline behind it.
 *  - issue 11: a scene name holding '"' and '\' was pasted unescaped into hand-written JSON, and
 *    the WCON writer then dropped the whole metadata (exit status 0). Now summary.json parses,
 *    worm.wcon keeps its protocol and the scene's settings, and both give the name back as
 *    written;
 *  - scene_run: the frames of the duration and frame rate asked for, the recording `run` writes
 *    (path.csv holds its centroids), a run too short to measure says so without failing, and a
 *    failure names the scene file. */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <yajl/yajl_tree.h>

#include "io/io.h"
#include "scenes/scene.h"

static void rm_rf(const char *p) {
    char cmd[8400];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", p);
    tu_run(cmd, NULL);
}

static const char *k_name = "a \"quoted\" worm \\ with a backslash";

static const char *string_at(yajl_val root, const char *const *path) {
    yajl_val v = yajl_tree_get(root, (const char **)path, yajl_t_string);
    return v ? YAJL_GET_STRING(v) : NULL;
}

static void t_quoted_scene_name(void **state) {
    (void)state;
    char scenef[4096], dir[4096], p[4300];
    snprintf(scenef, sizeof scenef, "%s", tu_tmppath("quoted.scene"));
    snprintf(dir, sizeof dir, "%s", tu_tmppath("quoted_run"));
    rm_rf(dir);
    char text[512];
    snprintf(text, sizeof text, "[scene]\nname = %s\n[run]\nduration_s = 0.5\n", k_name);
    assert_int_equal(tu_write_file(scenef, text, strlen(text)), 0);
    assert_int_equal(tu_cli_run(NULL, "run '%s' -o '%s' -q", scenef, dir), 0);

    /* summary.json is JSON and holds the name as written */
    snprintf(p, sizeof p, "%s/summary.json", dir);
    char *sum = tu_read_file(p, NULL);
    assert_non_null(sum);
    char why[256] = "";
    yajl_val root = yajl_tree_parse(sum, why, sizeof why);
    if (!root) fail_msg("summary.json does not parse: %s", why);
    const char *k_scene[] = {"scene", NULL}, *k_set[] = {"settings", "scene.name", NULL};
    assert_string_equal(string_at(root, k_scene), k_name);
    assert_string_equal(string_at(root, k_set), k_name);
    yajl_tree_free(root);
    free(sum);

    /* worm.wcon keeps its metadata: the protocol names the scene, the software entry keeps the
     * settings; read back through io */
    snprintf(p, sizeof p, "%s/worm.wcon", dir);
    io_recording rec;
    char err[1024];
    assert_int_equal(io_read(p, NULL, &rec, err, sizeof err), 0);
    assert_non_null(rec.metadata_json);
    root = yajl_tree_parse(rec.metadata_json, why, sizeof why);
    assert_non_null(root);
    const char *k_proto[] = {"protocol", NULL};
    const char *proto = string_at(root, k_proto);
    assert_non_null(proto);
    assert_non_null(strstr(proto, k_name));
    const char *k_soft[] = {"software", NULL};
    yajl_val soft = yajl_tree_get(root, k_soft, yajl_t_array);
    assert_non_null(soft);
    int found = 0;
    for (size_t i = 0; i < YAJL_GET_ARRAY(soft)->len; i++) {
        const char *k_n[] = {"settings", "scene.name", NULL};
        const char *n = string_at(YAJL_GET_ARRAY(soft)->values[i], k_n);
        if (n && strcmp(n, k_name) == 0) found = 1;
    }
    assert_true(found);
    yajl_tree_free(root);
    io_recording_free(&rec);
    rm_rf(dir);
    unlink(scenef);
}

static void t_scene_run(void **state) {
    (void)state;
    scene sc;
    char err[2048];
    scene_default(&sc);
    assert_int_equal(scene_load(tu_scene("forward.scene"), &sc, err, sizeof err), 0);
    /* the prescribed 0.45 Hz wave (forward.scene's own gait is proprioceptive) */
    assert_int_equal(scene_set(&sc, "proprio.enabled=0", err, sizeof err), 0);
    assert_int_equal(scene_set(&sc, "body.stiffness_Nm2=1e-13", err, sizeof err), 0);
    scene_run_def d = scene_run_default_def();
    d.seconds = 2.5; /* shorter than the scene's duration: only this far */
    scene_result r;
    assert_int_equal(scene_run(&sc, &d, &r, err, sizeof err), 0);
    assert_int_equal(r.rec.nframes, (int)lround(2.5 * sc.fps) + 1);
    assert_int_equal(r.rec.npts, sc.npts);
    assert_true(fabs(r.rec.t[r.rec.nframes - 1] - 2.5) < 1e-9);
    assert_non_null(r.model);
    assert_non_null(r.state);
    assert_int_equal(r.kin_status, 0); /* 2.5 s > one period at 0.45 Hz */
    assert_true(isfinite(r.kin.frequency_hz));
    assert_true(fabs(r.kin.frequency_hz - 0.45) < 0.05); /* the scene drives 0.45 Hz */

    /* `run` writes this recording: path.csv's centroids are the result's, to the digits written */
    char dir[4096], p[4300];
    snprintf(dir, sizeof dir, "%s", tu_tmppath("scene_run_dir"));
    rm_rf(dir);
    assert_int_equal(tu_cli_run(NULL, "run '%s' -o '%s' --seconds 2.5 -q --set proprio.enabled=0 --set body.stiffness_Nm2=1e-13",
                                tu_scene("forward.scene"), dir),
                     0);
    snprintf(p, sizeof p, "%s/path.csv", dir);
    tu_csv c;
    assert_int_equal(tu_csv_load(p, &c), 0);
    assert_int_equal(c.nrows, r.rec.nframes);
    for (int f = 0; f < c.nrows; f++) {
        assert_true(fabs(tu_csv_get(&c, f, "cm_x_um") - r.rec.cm_x[f]) <= 1e-8 * (1 + fabs(r.rec.cm_x[f])));
        assert_true(fabs(tu_csv_get(&c, f, "cm_y_um") - r.rec.cm_y[f]) <= 1e-8 * (1 + fabs(r.rec.cm_y[f])));
    }
    tu_csv_free(&c);
    rm_rf(dir);
    scene_result_free(&r);

    /* too short to measure: a result, with the reason */
    d.seconds = 2.0 / 30; /* 3 frames: fewer than the measures need */
    assert_int_equal(scene_run(&sc, &d, &r, err, sizeof err), 0);
    assert_int_not_equal(r.kin_status, 0);
    assert_true(r.kin_err[0] != 0);
    assert_true(isnan(r.kin.mean_speed_um_s));
    scene_result_free(&r);

    /* a failing run names the scene file and keeps nothing */
    sc.sim.health.max_shape_error_per_L = 1e-6; /* the health check stops the run */
    sc.seconds = 1;
    int rc = scene_run(&sc, NULL, &r, err, sizeof err);
    assert_int_not_equal(rc, 0);
    assert_non_null(strstr(err, "forward.scene"));
    assert_null(r.model);
    assert_int_equal(r.rec.nframes, 0);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(t_quoted_scene_name),
        cmocka_unit_test(t_scene_run),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
