/* test_fit_plots.c — `wormcrawl fit --plot-distances` (Fig. 2B of Keaveny & Brown 2017): the
 * distances travelled at K = 7 and at no slip, relative to the best fit, per recording. The
 * recordings are one travelling wave moved by linear RFT at known K (tests/synth.c), so the
 * expected relations follow from the physics: the fit at K = 7 gives ratio 1; the forward speed
 * grows with K, so K = 7 travels further than the best fit below 7 and less above, and no slip
 * furthest of all; the distance predicted from the same postures at a fixed K does not depend on
 * where the worm was moved (RFT is invariant under rigid motions); and the K = 7 / no-slip
 * distance ratio is the travelling-sinusoid one of physics.md, (K-1)<sin^2> / (1 + (K-1)<sin^2>). */
#define _DEFAULT_SOURCE
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "synth.h"
#include "testutil.h"

#define NP 49
#define NF 90
#define NREC 4
static const double k_known[NREC] = {3, 7, 30, 200};
static const double PSI0 = 0.8;

static int run(const char *args) { return tu_cli_run(NULL, "%s", args); }

static char g_dir[4096];

static int setup(void **s) {
    (void)s;
    snprintf(g_dir, sizeof g_dir, "%s", tu_tmppath("fitplot_recs"));
    mkdir(g_dir, 0777);
    double *bx = malloc(sizeof(double) * NF * NP), *by = malloc(sizeof(double) * NF * NP);
    double *X = malloc(sizeof(double) * NF * NP), *Y = malloc(sizeof(double) * NF * NP);
    if (!bx || !by || !X || !Y) return -1;
    synth_wave(PSI0, 0.65, 0.45 / 30.0, NP, NF, bx, by);
    for (int r = 0; r < NREC; r++) {
        if (synth_move_linear(bx, by, NP, NF, k_known[r], X, Y)) return -1;
        char p[4300];
        snprintf(p, sizeof p, "%s/rec_%03d.csv", g_dir, (int)k_known[r]);
        if (synth_write_csv(p, X, Y, NF, NP, 1000.0, 30.0)) return -1;
    }
    free(bx);
    free(by);
    free(X);
    free(Y);
    return 0;
}

static int is_png(const char *path) {
    size_t n = 0;
    unsigned char *b = (unsigned char *)tu_read_file(path, &n);
    static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    int ok = b && n > 1000 && memcmp(b, sig, 8) == 0 && memcmp(b + 12, "IHDR", 4) == 0;
    free(b);
    return ok;
}

static void t_distances(void **s) {
    (void)s;
    char tab[4096], png[4096], args[16384];
    snprintf(tab, sizeof tab, "%s", tu_tmppath("fitplot.csv"));
    snprintf(png, sizeof png, "%s", tu_tmppath("fitplot.png"));
    remove(png);
    snprintf(args, sizeof args, "fit '%s' -j 2 -o '%s' --plot-distances '%s'", g_dir, tab, png);
    assert_int_equal(run(args), 0);
    assert_true(is_png(png));
    tu_csv c;
    assert_int_equal(tu_csv_load(tab, &c), 0);
    assert_int_equal(c.nrows, NREC);
    assert_true(tu_csv_col(&c, "pred_distance_K7_um") > 0);
    assert_true(tu_csv_col(&c, "pred_distance_noslip_um") > 0);
    /* <sin^2 psi> over a period of psi = psi0 sin(theta): (1 - J0(2 psi0)) / 2 */
    const double s2 = 0.5 * (1.0 - j0(2.0 * PSI0));
    const double expect = 6.0 * s2 / (1.0 + 6.0 * s2);
    double d7_0 = NAN, dn_0 = NAN;
    for (int r = 0; r < NREC; r++) {
        double K = tu_csv_get(&c, r, "K"), best = tu_csv_get(&c, r, "pred_distance_um");
        double d7 = tu_csv_get(&c, r, "pred_distance_K7_um"), dn = tu_csv_get(&c, r, "pred_distance_noslip_um");
        print_message("moved at K = %g: fit %.4g, d(best) %.5g, d(7)/d(best) %.4f, d(no slip)/d(best) %.4f, "
                      "d(7)/d(no slip) %.4f (travelling sinusoid %.4f)\n",
                      k_known[r], K, best, d7 / best, dn / best, d7 / dn, expect);
        assert_true(tu_reldiff(K, k_known[r]) < 0.01);
        assert_true(isfinite(best) && best > 0 && isfinite(d7) && isfinite(dn));
        if (k_known[r] == 7) assert_true(fabs(d7 / best - 1) < 0.01);
        if (k_known[r] < 7) assert_true(d7 > 1.05 * best);
        if (k_known[r] > 7) assert_true(d7 < 0.95 * best);
        assert_true(dn > best && dn > d7);
        /* the same postures, moved differently: the same distances at a fixed K */
        if (r == 0) d7_0 = d7, dn_0 = dn;
        assert_true(tu_reldiff(d7, d7_0) < 1e-4);
        assert_true(tu_reldiff(dn, dn_0) < 1e-4);
        /* slip at K = 7 relative to no slip: the travelling-sinusoid formula (a 1.5-wavelength
         * body, so within 5 %) */
        assert_true(fabs(d7 / dn - expect) < 0.05 * expect);
    }
    tu_csv_free(&c);
}

/* The columns are there only with the option, and --resume does not reuse rows fitted without it. */
static void t_columns_and_resume(void **s) {
    (void)s;
    char tab[4096], png[4096], args[16384];
    snprintf(tab, sizeof tab, "%s", tu_tmppath("fitplot_resume.csv"));
    snprintf(png, sizeof png, "%s", tu_tmppath("fitplot_resume.png"));
    remove(png);
    snprintf(args, sizeof args, "fit '%s' -j 1 -o '%s'", g_dir, tab);
    assert_int_equal(run(args), 0);
    tu_csv c;
    assert_int_equal(tu_csv_load(tab, &c), 0);
    assert_int_equal(tu_csv_col(&c, "pred_distance_K7_um"), -1);
    tu_csv_free(&c);
    snprintf(args, sizeof args, "fit '%s' -j 1 -o '%s' --resume --plot-distances '%s'", g_dir, tab, png);
    assert_int_equal(run(args), 0);
    assert_true(is_png(png));
    assert_int_equal(tu_csv_load(tab, &c), 0);
    assert_int_equal(c.nrows, NREC);
    for (int r = 0; r < NREC; r++) {
        assert_true(isfinite(tu_csv_get(&c, r, "pred_distance_K7_um")));
        assert_true(isfinite(tu_csv_get(&c, r, "pred_distance_noslip_um")));
    }
    tu_csv_free(&c);
    /* an unwritable plot path: exit 1 */
    snprintf(args, sizeof args, "fit '%s' -j 1 -o '%s' --plot-distances '%s/no/such/dir/x.png'", g_dir, tab, g_dir);
    assert_int_equal(run(args), 1);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(t_distances),
        cmocka_unit_test(t_columns_and_resume),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
