/* test_plot.c — every figure of plot/ reaches cairo through its one entry (plot_page_open) and
 * reports its own failures: each plot_*_png writes a PNG of the size it promises (signature and
 * IHDR read from the bytes, not through cairo), and a stream that cannot be written (/dev/full)
 * gives -1 with a "plot: ..." message instead of a crash or an exit. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "plot/plot.h"

enum { F_PATH, F_SWEEP, F_GAIT_SWEEP, F_STRAINS, F_WINDOW, F_DIST, F_GAIT, F_COUNT };

static int draw(int which, FILE *f, char *err, size_t errlen) {
    static const double x[4] = {0, 100, 200, 300}, y[4] = {0, 20, -10, 5};
    static const double K[3] = {5, 50, 500}, slip[3] = {0.3, 0.1, 0.05}, speed[3] = {50, 120, 160};
    static const double freq[3] = {0.5, 0.6, 0.7}, wl[3] = {0.7, 0.65, 0.6};
    switch (which) {
    case F_PATH: {
        plot_line l = {x, y, NULL, 4, "path", {0.8, 0.1, 0.1}, 2, PLOT_SOLID};
        plot_fig fig = {640, 480, "title", "subtitle", &l, 1, NULL, NULL, 0, 0, NULL};
        return plot_write_png(&fig, f, err, errlen);
    }
    case F_SWEEP:
    case F_GAIT_SWEEP: {
        plot_sweep_series s = {K, slip, speed, freq, wl, NULL, NULL, 3, "sweep"};
        plot_gait_ref ref = {{1, 1000}, {1.8, 0.3}, {1.5, 0.6}, "reference"};
        return plot_sweep_png(&s, 1, 0.9, 300, which == F_GAIT_SWEEP, &ref, "sweep", f, err, errlen);
    }
    case F_STRAINS: {
        plot_strain_bar b[2] = {{"N2", 10, 8, 13, 5, 6, 20, 0, 0}, {"CB4856", 60, 40, 80, 4, 30, INFINITY, 1, 0}};
        return plot_strains_png(b, 2, "strains", f, err, errlen);
    }
    case F_WINDOW: {
        plot_window_point p[3] = {{10, 20, 15, 30, 1}, {20, 40, 30, 60, 1}, {30, NAN, NAN, NAN, 0}};
        return plot_window_png(p, 3, "windows", f, err, errlen);
    }
    case F_DIST: {
        plot_dist_point p[2] = {{20, 0.8, 1.3, 0}, {0, NAN, 1.0, 1}};
        return plot_distances_png(p, 2, "distances", f, err, errlen);
    }
    default: {
        plot_gait_point g[2] = {{1, 0.5, 0.7, 7}, {1000, 1.6, 1.4, 5}};
        return plot_gait_png(g, 2, g, 2, "reference", 0.3, "gait", f, err, errlen);
    }
    }
}

static uint32_t be32(const unsigned char *p) {
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

static void t_every_figure_is_a_png(void **s) {
    (void)s;
    const int want_w[F_COUNT] = {640, 800, 1500, -1, 800, 800, 1200};
    for (int which = 0; which < F_COUNT; which++) {
        char *buf = NULL, err[256] = "";
        size_t n = 0;
        FILE *f = open_memstream(&buf, &n);
        assert_non_null(f);
        int rc = draw(which, f, err, sizeof err);
        fclose(f);
        if (rc != 0) fprintf(stderr, "figure %d: %s\n", which, err);
        assert_int_equal(rc, 0);
        assert_true(n > 33);
        assert_memory_equal(buf, "\x89PNG\r\n\x1a\n", 8);
        assert_memory_equal(buf + 12, "IHDR", 4);
        uint32_t w = be32((unsigned char *)buf + 16), h = be32((unsigned char *)buf + 20);
        if (want_w[which] > 0) assert_int_equal(w, want_w[which]);
        assert_true(w >= 16 && h >= 16);
        free(buf);
    }
}

static void t_write_failure_is_reported(void **s) {
    (void)s;
    FILE *f = fopen("/dev/full", "wb");
    if (!f) {
        printf("SKIP: /dev/full not available\n");
        return;
    }
    setvbuf(f, NULL, _IONBF, 0); /* every write reaches the device */
    for (int which = 0; which < F_COUNT; which++) {
        char err[256] = "";
        assert_int_equal(draw(which, f, err, sizeof err), -1);
        assert_true(strncmp(err, "plot: ", 6) == 0);
    }
    fclose(f);
}

static void t_bad_size_refused(void **s) {
    (void)s;
    plot_fig fig = {8, 480, NULL, NULL, NULL, 0, NULL, NULL, 0, 0, NULL};
    char err[256] = "";
    assert_int_equal(plot_write_png(&fig, stdout, err, sizeof err), -1);
    assert_non_null(strstr(err, "16..20000"));
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(t_every_figure_is_a_png),
        cmocka_unit_test(t_write_failure_is_reported),
        cmocka_unit_test(t_bad_size_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
