/* test_contour.c — simulated worms carry contours and widths: `wormcrawl run`'s worm.wcon has the
 * WCON point perimeter (px, py, ptail) and the widths ("@wormcrawl"), derived from the body's
 * radius. Checked against geometry, not against numbers copied from the output: every contour
 * point lies half a width from its midline point along the normal, the contour is
 * counterclockwise and its area is the integral of the width along the body, the widths are
 * twice the taper the body is built with (largest 2 x 40 um); the file reads back to the same
 * midline, validates against the WCON schema (python3-jsonschema) and loads in the WCON reference
 * package (openworm/tracker-commons, when WC_TRACKER_COMMONS points at its src/Python). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <yajl/yajl_tree.h>

#include "io/io.h"
#include "testutil.h"

static char g_dir[4096], g_wcon[4200];

static int setup(void **s) {
    (void)s;
    snprintf(g_dir, sizeof g_dir, "%s", tu_tmppath("contour_run"));
    snprintf(g_wcon, sizeof g_wcon, "%s/worm.wcon", g_dir);
    return tu_cli_run(NULL, "run '%s' -o '%s' --seconds 3", tu_scene("forward.scene"), g_dir) == 0 ? 0 : -1;
}

static int teardown(void **s) {
    (void)s;
    char cmd[4200];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", g_dir);
    return system(cmd) == 0 ? 0 : -1;
}

static yajl_val get(yajl_val v, const char *k) {
    const char *path[] = {k, NULL};
    return yajl_tree_get(v, path, yajl_t_any);
}

static double num(yajl_val v) { return YAJL_GET_DOUBLE(v); }

static void t_contours_are_the_body(void **s) {
    (void)s;
    char *text = tu_read_file(g_wcon, NULL);
    assert_non_null(text);
    char why[256];
    yajl_val root = yajl_tree_parse(text, why, sizeof why);
    free(text);
    assert_non_null(root);
    yajl_val units = get(root, "units");
    assert_string_equal(YAJL_GET_STRING(get(units, "px")), "um");
    assert_string_equal(YAJL_GET_STRING(get(units, "py")), "um");
    yajl_val rec = YAJL_GET_ARRAY(get(root, "data"))->values[0];
    yajl_val X = get(rec, "x"), Y = get(rec, "y"), PX = get(rec, "px"), PY = get(rec, "py");
    yajl_val W = get(get(rec, "@wormcrawl"), "width");
    assert_non_null(PX);
    assert_non_null(PY);
    assert_non_null(W);
    size_t nf = YAJL_GET_ARRAY(X)->len;
    assert_true(nf > 50);
    assert_int_equal(YAJL_GET_ARRAY(PX)->len, nf);
    assert_int_equal(YAJL_GET_ARRAY(W)->len, nf);
    size_t np = YAJL_GET_ARRAY(YAJL_GET_ARRAY(X)->values[0])->len;
    assert_int_equal((int)num(get(rec, "ptail")), (int)np - 1);
    double wmax = 0, worst_off = 0, worst_area = 0;
    for (size_t f = 0; f < nf; f++) {
        yajl_val *x = YAJL_GET_ARRAY(YAJL_GET_ARRAY(X)->values[f])->values;
        yajl_val *y = YAJL_GET_ARRAY(YAJL_GET_ARRAY(Y)->values[f])->values;
        yajl_val *px = YAJL_GET_ARRAY(YAJL_GET_ARRAY(PX)->values[f])->values;
        yajl_val *py = YAJL_GET_ARRAY(YAJL_GET_ARRAY(PY)->values[f])->values;
        yajl_val *w = YAJL_GET_ARRAY(YAJL_GET_ARRAY(W)->values[f])->values;
        size_t nc = YAJL_GET_ARRAY(YAJL_GET_ARRAY(PX)->values[f])->len;
        assert_int_equal(nc, 2 * np - 2);
        /* the tips are the midline's ends: head first, the tail at ptail */
        assert_true(num(px[0]) == num(x[0]) && num(py[0]) == num(y[0]));
        assert_true(num(px[np - 1]) == num(x[np - 1]) && num(py[np - 1]) == num(y[np - 1]));
        double integral = 0;
        for (size_t p = 1; p + 1 < np; p++) {
            /* both sides half a width from the midline point, across it */
            double wd = num(w[p]);
            for (int side = 0; side < 2; side++) {
                size_t c = side ? 2 * np - 2 - p : p;
                double d = hypot(num(px[c]) - num(x[p]), num(py[c]) - num(y[p]));
                worst_off = fmax(worst_off, fabs(d - 0.5 * wd));
            }
            double tx = num(x[p + 1]) - num(x[p - 1]), ty = num(y[p + 1]) - num(y[p - 1]);
            double along = (num(px[p]) - num(px[2 * np - 2 - p])) * tx + (num(py[p]) - num(py[2 * np - 2 - p])) * ty;
            assert_true(fabs(along) < 1e-6 * wd * hypot(tx, ty) + 1e-9);
            wmax = fmax(wmax, wd);
        }
        for (size_t p = 0; p + 1 < np; p++) /* trapezoid rule along the midline */
            integral += 0.5 * (num(w[p]) + num(w[p + 1])) * hypot(num(x[p + 1]) - num(x[p]), num(y[p + 1]) - num(y[p]));
        double area = 0; /* shoelace: positive when counterclockwise */
        for (size_t c = 0; c < nc; c++) {
            size_t d = (c + 1) % nc;
            area += 0.5 * (num(px[c]) * num(py[d]) - num(px[d]) * num(py[c]));
        }
        assert_true(area > 0);
        worst_area = fmax(worst_area, fabs(area / integral - 1));
    }
    print_message("%zu frames x %zu points: largest width %.3f um, contour off by %.2g um at most, area vs "
                  "integral of the width %.2f %% at most\n",
                  nf, np, wmax, worst_off, 100 * worst_area);
    assert_true(fabs(wmax - 80.0) < 0.5); /* sim_body_def: radius 40 um at mid-body */
    assert_true(worst_off < 1e-6);
    assert_true(worst_area < 0.03); /* a gently bent body: the straight-strip formula holds closely */
    yajl_tree_free(root);

    /* our reader: the same midline, a perimeter noted */
    io_recording r;
    char err[512];
    assert_int_equal(io_read(g_wcon, NULL, &r, err, sizeof err), WC_OK);
    assert_int_equal(r.worms[0].nframes, (int)nf);
    assert_int_equal(r.worms[0].npts, (int)np);
    assert_true(r.worms[0].has_perimeter);
    io_recording_free(&r);
}

static void t_valid_wcon(void **s) {
    (void)s;
    TU_SHARED_OR_SKIP(schema, "wcon-conformance/wcon_schema.json");
    char cmd[9000];
    snprintf(cmd, sizeof cmd,
             "/usr/bin/python3 -c 'import sys, json\ntry:\n import jsonschema\nexcept ImportError:\n sys.exit(77)\n"
             "jsonschema.validate(json.load(open(sys.argv[2])), json.load(open(sys.argv[1])))' '%s' '%s'",
             schema, g_wcon);
    int rc = tu_run(cmd, NULL);
    if (rc == 77) {
        print_message("SKIP: python3 with jsonschema (Debian python3-jsonschema) not available\n");
        skip();
    }
    assert_int_equal(rc, 0);
}

static void t_reference_package_loads_it(void **s) {
    (void)s;
    const char *tc = getenv("WC_TRACKER_COMMONS");
    if (!tc || !*tc) {
        print_message("SKIP: WC_TRACKER_COMMONS (openworm/tracker-commons' src/Python) is not set\n");
        skip();
    }
    char cmd[9000], *out = NULL;
    snprintf(cmd, sizeof cmd, "/usr/bin/python3 '%s' '%s' '%s' 2>&1", tu_fixture("../wcon_reference/load.py"), tc, g_wcon);
    int rc = tu_run(cmd, &out);
    print_message("%s", out ? out : "");
    assert_int_equal(rc, 0);
    assert_non_null(strstr(out, "worms 1"));
    assert_non_null(strstr(out, "points 49"));
    free(out);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(t_contours_are_the_body),
        cmocka_unit_test(t_valid_wcon),
        cmocka_unit_test(t_reference_package_loads_it),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
