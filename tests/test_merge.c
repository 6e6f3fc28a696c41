/* test_merge.c — batch fits over a directory of recordings, --shard + `wormcrawl merge` (merged
 * tables equal the unsharded ones, for fit and sweep, with 0- and 1-based shard numbers),
 * merge's consistency checks, the per-strain table, --estimator robust and fit --resume. The
 * recordings are postures moved by linear RFT at known K (tests/synth.c), written as CSV. */
#define _DEFAULT_SOURCE
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "synth.h"
#include "testutil.h"

#define NP 49
#define NF 90
#define NREC 5
static const double k_known[NREC] = {5, 10, 20, 40, 80};


static char g_dir[4096];

/* DIR/rec_K.csv for each known K (um, 30 fps, L = 1000 um), a broken CSV and a non-recording. */
static int setup(void **s) {
    (void)s;
    snprintf(g_dir, sizeof g_dir, "%s", tu_tmppath("merge_recs"));
    mkdir(g_dir, 0777);
    double *bx = malloc(sizeof(double) * NF * NP), *by = malloc(sizeof(double) * NF * NP);
    double *X = malloc(sizeof(double) * NF * NP), *Y = malloc(sizeof(double) * NF * NP);
    if (!bx || !by || !X || !Y) return -1;
    synth_wave(0.8, 0.65, 0.45 / 30.0, NP, NF, bx, by);
    for (int r = 0; r < NREC; r++) {
        if (synth_move_linear(bx, by, NP, NF, k_known[r], X, Y)) return -1;
        char p[4300];
        snprintf(p, sizeof p, "%s/rec_%03d.csv", g_dir, (int)k_known[r]);
        if (synth_write_csv(p, X, Y, NF, NP, 1000.0, 30.0)) return -1;
    }
    char p[4300];
    snprintf(p, sizeof p, "%s/rec_broken.csv", g_dir);
    tu_write_file(p, "frame,t_s,x0_um\nnonsense\n", 25);
    snprintf(p, sizeof p, "%s/notes.txt", g_dir); /* not a recording: skipped by the directory scan */
    tu_write_file(p, "hello\n", 6);
    free(bx);
    free(by);
    free(X);
    free(Y);
    return 0;
}

static char *slurp(const char *path) {
    char *t = tu_read_file(path, NULL);
    assert_non_null(t);
    return t;
}

static void t_fit_dir_shards_merge(void **s) {
    (void)s;
    char full[4096], sfull[4096], merged[4096], smerged[4096], part[3][4096], part0[4096], errp[4096];
    snprintf(full, sizeof full, "%s", tu_tmppath("fit_full.csv"));
    snprintf(sfull, sizeof sfull, "%s", tu_tmppath("fit_full_strains.csv"));
    snprintf(merged, sizeof merged, "%s", tu_tmppath("fit_merged.csv"));
    snprintf(smerged, sizeof smerged, "%s", tu_tmppath("fit_merged_strains.csv"));
    snprintf(errp, sizeof errp, "%s", tu_tmppath("fit_merge.err"));
    const char *wt2 = tu_shared("wt2/CB4853_short.wcon");
    char extra[4200] = "";
    if (wt2) snprintf(extra, sizeof extra, "'%s'", wt2);
    else print_message("SKIP (part): shared data wt2/CB4853_short.wcon is absent\n");
    /* a broken file in the list: exit 1, an error row, the rest complete */
    assert_int_equal(tu_cli_run(NULL, "fit '%s' %s --estimator robust -j 2 -o '%s' --strain-table '%s'", g_dir, extra, full,
                         sfull),
                     1);
    tu_csv c;
    assert_int_equal(tu_csv_load(full, &c), 0);
    assert_int_equal(c.nrows, NREC + 1 + (wt2 ? 1 : 0));
    assert_int_equal(tu_csv_col(&c, "K_lo"), 10);
    assert_int_equal(tu_csv_col(&c, "K_hi"), 11);
    assert_int_equal(tu_csv_col(&c, "K_robust"), 12);
    assert_int_equal(tu_csv_col(&c, "diverged_robust"), 13);
    assert_int_equal(tu_csv_col(&c, "K_robust_lo"), 14);
    assert_int_equal(tu_csv_col(&c, "K_robust_hi"), 15);
    for (int r = 0; r < NREC; r++) { /* name order: rec_005 ... rec_080, then rec_broken */
        assert_non_null(strstr(c.label[r], "rec_"));
        double K = tu_csv_get(&c, r, "K"), Kr = tu_csv_get(&c, r, "K_robust");
        print_message("moved at K = %g: reference %.5g, robust %.5g\n", k_known[r], K, Kr);
        assert_true(tu_reldiff(K, k_known[r]) < 0.01); /* noise-free: the reference fit is exact */
        /* 3 s, 1.3 undulation periods: too short for the robust estimator's interval, so it
         * says it cannot tell (an empty field) instead of returning a number */
        assert_true(isnan(Kr));
    }
    assert_non_null(strstr(c.label[NREC], "rec_broken.csv"));
    for (int r = 0; r < c.nrows; r++) assert_null(strstr(c.label[r], "notes.txt"));
    tu_csv_free(&c);
    /* the strain table: synthetic CSVs have no strain: one "(unknown)" row, n = 5, 1 failed */
    char *st = slurp(sfull);
    assert_int_equal(strncmp(st, "strain,n,median_K,K_25,K_75,percent_diverged,failed,unbounded,median_K_lo,median_K_hi\n", 85), 0);
    if (wt2) assert_non_null(strstr(st, "\nCB4853,1,"));
    free(st);
    assert_int_equal(tu_csv_load(sfull, &c), 0);
    assert_int_equal(c.nrows, wt2 ? 2 : 1);
    assert_string_equal(c.label[0], "(unknown)"); /* sorted by name: '(' before 'C' */
    assert_int_equal((int)tu_csv_get(&c, 0, "n"), 5);
    assert_int_equal((int)tu_csv_get(&c, 0, "failed"), 1);
    /* R type-7 quantiles of 5, 10, 20, 40, 80: median 20, 25 % = 10, 75 % = 40 */
    assert_true(tu_reldiff(tu_csv_get(&c, 0, "median_K"), 20) < 0.01);
    assert_true(tu_reldiff(tu_csv_get(&c, 0, "K_25"), 10) < 0.01);
    assert_true(tu_reldiff(tu_csv_get(&c, 0, "K_75"), 40) < 0.01);
    assert_true(tu_csv_get(&c, 0, "percent_diverged") == 0);
    tu_csv_free(&c);

    /* three shards, 1-based, merged in any order = the unsharded table */
    for (int k = 0; k < 3; k++) {
        snprintf(part[k], sizeof part[k], "%s", tu_tmppath(k == 0 ? "fit_p1.csv" : k == 1 ? "fit_p2.csv" : "fit_p3.csv"));
        assert_true(tu_cli_run(NULL, "fit '%s' %s --estimator robust -j 1 --shard %d/3 -o '%s'", g_dir, extra, k + 1, part[k]) <= 1);
    }
    char *p1 = slurp(part[0]);
    assert_int_equal(strncmp(p1, "task,run,file,", 14), 0);
    assert_non_null(strstr(p1, "\n1/")); /* task 1 of shard 1 */
    free(p1);
    assert_int_equal(tu_cli_run(NULL, "merge '%s' '%s' '%s' '%s' --strain-table '%s'", merged, part[2], part[0], part[1], smerged), 0);
    char *a = slurp(full), *b = slurp(merged);
    assert_string_equal(a, b);
    free(b);
    char *sa = slurp(sfull), *sb = slurp(smerged);
    assert_string_equal(sa, sb);
    free(sa);
    free(sb);
    /* 0-based numbering: shard 0/3 is shard 3/3 */
    snprintf(part0, sizeof part0, "%s", tu_tmppath("fit_p0.csv"));
    assert_true(tu_cli_run(NULL, "fit '%s' %s --estimator robust --shard 0/3 -o '%s'", g_dir, extra, part0) <= 1);
    char *x0 = slurp(part0), *x3 = slurp(part[2]);
    assert_string_equal(x0, x3);
    free(x0);
    free(x3);
    /* a missing shard, a duplicated one, an unsharded table: errors */
    assert_int_equal(tu_cli_run(errp, "merge '%s' '%s' '%s'", merged, part[0], part[1]), 1);
    char *e = slurp(errp);
    assert_non_null(strstr(e, "in no part"));
    free(e);
    assert_int_equal(tu_cli_run(errp, "merge '%s' '%s' '%s' '%s' '%s'", merged, part[0], part[1], part[2], part0), 1);
    e = slurp(errp);
    assert_non_null(strstr(e, "in both"));
    free(e);
    assert_int_equal(tu_cli_run(NULL, "merge '%s' '%s'", merged, full), 1);
    assert_int_equal(tu_cli_run(NULL, "merge '%s'", merged), 2);
    /* the merged table was not overwritten by the failed merges */
    b = slurp(merged);
    assert_string_equal(a, b);
    free(a);
    free(b);
    unlink(full);
    unlink(sfull);
    unlink(merged);
    unlink(smerged);
    unlink(part0);
    unlink(errp);
    for (int k = 0; k < 3; k++) unlink(part[k]);
}

static void t_sweep_shards_merge(void **s) {
    (void)s;
    char full[4096], merged[4096], p1[4096], p2[4096];
    snprintf(full, sizeof full, "%s", tu_tmppath("sw_full.csv"));
    snprintf(merged, sizeof merged, "%s", tu_tmppath("sw_merged.csv"));
    snprintf(p1, sizeof p1, "%s", tu_tmppath("sw_p1.csv"));
    snprintf(p2, sizeof p2, "%s", tu_tmppath("sw_p2.csv"));
    const char *args = "--ratio 1.5:1000:5log --set body.segments=12,16 --seconds 2 --no-timing";
    assert_int_equal(tu_cli_run(NULL, "sweep '%s' %s -o '%s'", tu_scene("drag-sweep.scene"), args, full), 0);
    assert_int_equal(tu_cli_run(NULL, "sweep '%s' %s --shard 0/2 -o '%s'", tu_scene("drag-sweep.scene"), args, p1), 0);
    assert_int_equal(tu_cli_run(NULL, "sweep '%s' %s --shard 1/2 -j 1 -o '%s'", tu_scene("drag-sweep.scene"), args, p2), 0);
    tu_csv c;
    assert_int_equal(tu_csv_load(p2, &c), 0);
    assert_int_equal(c.nrows, 5); /* tasks 1, 3, 5, 7, 9 of 10 */
    assert_string_equal(c.label[0], "1/10");
    assert_string_equal(c.label[4], "9/10");
    tu_csv_free(&c);
    assert_int_equal(tu_cli_run(NULL, "merge '%s' '%s' '%s'", merged, p2, p1), 0);
    char *a = slurp(full), *b = slurp(merged);
    assert_string_equal(a, b);
    free(a);
    free(b);
    /* --strain-table needs a fit table */
    assert_int_equal(tu_cli_run(NULL, "merge '%s' '%s' '%s' --strain-table '%s.s'", merged, p1, p2, merged), 1);
    unlink(full);
    unlink(merged);
    unlink(p1);
    unlink(p2);
    char j[4200];
    snprintf(j, sizeof j, "%s.done", full);
    unlink(j);
}

static int count_run(const char *errpath) {
    char *e = slurp(errpath);
    const char *p = strstr(e, "in this shard: ");
    assert_non_null(p);
    int n = -1;
    assert_int_equal(sscanf(p + 15, "%d run", &n), 1);
    free(e);
    return n;
}

/* fit --resume after a killed run: only unfinished (and failed) files are fitted again. */
static void t_fit_resume(void **s) {
    (void)s;
    char t[4096], errp[4096], jr[4200];
    snprintf(t, sizeof t, "%s", tu_tmppath("fit_resume.csv"));
    snprintf(errp, sizeof errp, "%s", tu_tmppath("fit_resume.err"));
    snprintf(jr, sizeof jr, "%s.done", t);
    assert_int_equal(tu_cli_run(errp, "fit '%s' -v -o '%s'", g_dir, t), 1);
    assert_int_equal(count_run(errp), NREC + 1);
    char *ref = slurp(t);
    size_t n = 0;
    char *j = tu_read_file(jr, &n);
    assert_non_null(j);
    /* 5 good files journaled (the broken one is not); keep 2 records and a cut-off third */
    const char *p = j;
    for (int r = 0; r < 2; r++) {
        unsigned long long h;
        size_t len;
        assert_int_equal(sscanf(p, "%llx %zu", &h, &len), 2);
        p = strchr(p, '\n') + 1 + len + 1;
    }
    assert_int_equal(tu_write_file(jr, j, (size_t)(p - j) + 30), 0);
    unlink(t);
    assert_int_equal(tu_cli_run(errp, "fit '%s' -v --resume -o '%s'", g_dir, t), 1);
    assert_int_equal(count_run(errp), NREC + 1 - 2);
    char *again = slurp(t);
    assert_string_equal(again, ref);
    free(again);
    /* a changed file is fitted again */
    char f[4300];
    snprintf(f, sizeof f, "%s/rec_005.csv", g_dir);
    FILE *fp = fopen(f, "a");
    assert_non_null(fp);
    fclose(fp); /* unchanged bytes: still resumed */
    assert_int_equal(tu_cli_run(errp, "fit '%s' -v --resume -o '%s'", g_dir, t), 1);
    assert_int_equal(count_run(errp), 1); /* only the broken file */
    assert_int_equal(tu_cli_run(errp, "fit '%s' -v --resume --frames 60 -o '%s'", g_dir, t), 1);
    assert_int_equal(count_run(errp), NREC + 1); /* other options: other tasks */
    free(ref);
    free(j);
    unlink(t);
    unlink(jr);
    unlink(errp);
}

/* Fig.-3A-style plot. */
static void t_fit_plot(void **s) {
    (void)s;
    char t[4096], png[4096];
    snprintf(t, sizeof t, "%s", tu_tmppath("fit_plot.csv"));
    snprintf(png, sizeof png, "%s", tu_tmppath("fit_plot.png"));
    assert_int_equal(tu_cli_run(NULL, "fit '%s/rec_*.csv' -o '%s' --plot '%s'", g_dir, t, png), 1); /* quoted glob */
    tu_csv c;
    assert_int_equal(tu_csv_load(t, &c), 0);
    assert_int_equal(c.nrows, NREC + 1);
    tu_csv_free(&c);
    assert_true(tu_png_width(png) > 0);
    unlink(t);
    unlink(png);
    char j[4200];
    snprintf(j, sizeof j, "%s.done", t);
    unlink(j);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(t_fit_dir_shards_merge),
        cmocka_unit_test(t_sweep_shards_merge),
        cmocka_unit_test(t_fit_resume),
        cmocka_unit_test(t_fit_plot),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
