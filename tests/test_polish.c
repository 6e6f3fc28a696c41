/* test_polish.c — the figures and command lines users see (issue 12's polish items), each checked
 * on the pixels or the output it is about:
 *   - Fig. 3A: the title is not clipped with few strains, a strain whose fits all diverged has a
 *     marker (plot_strains_png);
 *   - predict --plot: a path drawn over another that it coincides with (best fit = no slip)
 *     leaves the one below visible (plot_write_png);
 *   - render --compare: a long panel title stays inside its panel (render_draw_overlays);
 *   - render -o x.avi is refused (not a folder of PNGs named x.avi);
 *   - sweep shows its progress on a terminal (script(1) gives it one), and not otherwise. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "plot/plot.h"
#include "render/render.h"
#include "render/render_priv.h"
#include "testutil.h"

/* Decode a PNG in memory to RGB. */
static unsigned char *decode(const char *png, size_t n, int *w, int *h) {
    png_image im;
    memset(&im, 0, sizeof im);
    im.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_memory(&im, png, n)) return NULL;
    im.format = PNG_FORMAT_RGB;
    unsigned char *b = malloc(PNG_IMAGE_SIZE(im));
    if (!b || !png_image_finish_read(&im, NULL, b, 0, NULL)) {
        free(b);
        png_image_free(&im);
        return NULL;
    }
    *w = (int)im.width;
    *h = (int)im.height;
    return b;
}

static void t_strain_plot(void **s) {
    (void)s;
    plot_strain_bar b[3] = {
        {"N2", 10, 8, 13, 5, NAN, NAN, 0, 0},
        {"CB4856", 60, 40, 80, 4, NAN, NAN, 0, 1},
        {"unc-1", NAN, NAN, NAN, 3, NAN, NAN, 0, 3}, /* every fit diverged */
    };
    char *buf = NULL;
    size_t n = 0;
    FILE *f = open_memstream(&buf, &n);
    char err[256];
    const char *title = "K per strain (bar 25-75 %, line 95 % interval)";
    assert_int_equal(plot_strains_png(b, 3, title, f, err, sizeof err), 0);
    fclose(f);
    int w, h;
    unsigned char *im = decode(buf, n, &w, &h);
    assert_non_null(im);
    /* the title band: dark pixels, none at the edges */
    int xmin = w, xmax = -1;
    for (int y = 0; y < 24; y++)
        for (int x = 0; x < w; x++) {
            const unsigned char *p = im + 3 * ((size_t)y * w + x);
            if (p[0] < 100 && p[1] < 100 && p[2] < 100) xmin = x < xmin ? x : xmin, xmax = x > xmax ? x : xmax;
        }
    print_message("%d x %d figure, title from x = %d to %d\n", w, h, xmin, xmax);
    assert_true(xmax > xmin);
    assert_true(xmin >= 4 && xmax <= w - 5);
    /* red (the median dots' colour) near the top of the last column: the diverged strain */
    double px0 = 80, px1 = w - 20.0, xc = px0 + 2.5 / 3 * (px1 - px0);
    int red = 0;
    for (int y = 40; y < 80; y++)
        for (int x = (int)xc - 10; x <= (int)xc + 10; x++) {
            const unsigned char *p = im + 3 * ((size_t)y * w + x);
            red += p[0] > 150 && p[1] < 90 && p[2] < 90;
        }
    print_message("diverged strain: %d red pixels at the top of its column\n", red);
    assert_true(red >= 8);
    free(im);
    free(buf);
}

static void t_coinciding_paths(void **s) {
    (void)s;
    enum { N = 200 };
    double x[N], y[N];
    for (int i = 0; i < N; i++) x[i] = 20.0 * i, y[i] = 300 * sin(i / 30.0);
    plot_line lines[2] = {
        {x, y, NULL, N, "no slip", {0.1, 0.6, 0.25}, 2.6, PLOT_DOTTED},
        {x, y, NULL, N, "best fit", {0.85, 0.15, 0.1}, 2.2, PLOT_SOLID},
    };
    plot_fig fig = {700, 500, "coinciding", NULL, lines, 2, NULL, NULL, 0, 0, NULL};
    char *buf = NULL;
    size_t n = 0;
    FILE *f = open_memstream(&buf, &n);
    char err[256];
    assert_int_equal(plot_write_png(&fig, f, err, sizeof err), 0);
    fclose(f);
    int w, h;
    unsigned char *im = decode(buf, n, &w, &h);
    assert_non_null(im);
    long green = 0, red = 0;
    for (long i = 0; i < (long)w * h; i++) {
        const unsigned char *p = im + 3 * i;
        green += p[1] > 110 && p[0] < 90 && p[2] < 110;
        red += p[0] > 170 && p[1] < 90 && p[2] < 90;
    }
    print_message("green (below) %ld px, red (above) %ld px\n", green, red);
    assert_true(red > 500);
    assert_true(green > red / 2); /* the band around the red line */
    free(im);
    free(buf);
}

static void t_compare_titles_inside_panels(void **s) {
    (void)s;
    render_image im = {0};
    im.w = 640, im.h = 480;
    im.x1 = im.w, im.y1 = im.h;
    im.rgb = calloc((size_t)im.w * im.h * 3, 1);
    render_def d = render_default_def();
    d.text_rgb[0] = d.text_rgb[1] = d.text_rgb[2] = 255;
    render_frame_desc fr = render_default_frame();
    fr.npanels = 2;
    fr.panels[1] = fr.panels[0];
    fr.panels[0].title = "a_long_recording_name_of_a_Tierpsy_featuresN_file_from_the_lab.hdf5: worm 12 (observed)";
    fr.panels[1].title = "simulated by wormcrawl run forward.scene";
    fr.panels[0].label = fr.panels[1].label = "forward";
    fr.panels[0].scale_bar_um = fr.panels[1].scale_bar_um = -1;
    fr.t_s = NAN;
    render_draw_overlays(&im, &d, &fr);
    int x0, pw;
    render_panel_span(im.w, 2, 0, &x0, &pw);
    long lit = 0, at_edge = 0;
    for (int y = 0; y < im.h / 3; y++)
        for (int x = x0; x < x0 + pw; x++) {
            const unsigned char *p = im.rgb + 3 * ((size_t)y * im.w + x);
            int on = p[0] > 128;
            lit += on;
            at_edge += on && x >= x0 + pw - 3;
        }
    print_message("panel 0 (%d px): %ld text pixels, %ld at its right edge\n", pw, lit, at_edge);
    assert_true(lit > 300);
    assert_int_equal(at_edge, 0);
    free(im.rgb);
}

static void t_render_refuses_other_formats(void **s) {
    (void)s;
    char dir[4096], avi[4200], errp[4096], cmd[9000];
    snprintf(dir, sizeof dir, "%s", tu_tmppath("polish_run"));
    snprintf(avi, sizeof avi, "%s/x.avi", dir);
    snprintf(errp, sizeof errp, "%s", tu_tmppath("polish.err"));
    assert_int_equal(tu_cli_run(NULL, "run '%s' -o '%s' --seconds 1", tu_scene("forward.scene"), dir), 0);
    assert_int_equal(tu_cli_run(errp, "render '%s' -o '%s'", dir, avi), 2);
    char *e = tu_read_file(errp, NULL);
    assert_non_null(strstr(e, ".avi"));
    free(e);
    assert_false(tu_exists(avi));
    snprintf(cmd, sizeof cmd, "rm -rf '%s' '%s'", dir, errp);
    assert_int_equal(system(cmd), 0);
}

static void t_sweep_progress_on_a_terminal(void **s) {
    (void)s;
    if (system("command -v script >/dev/null 2>&1") != 0) {
        print_message("SKIP: script(1) (util-linux) is not installed\n");
        skip();
    }
    char tab[4096], cmd[9000], *out = NULL;
    snprintf(tab, sizeof tab, "%s", tu_tmppath("polish_sweep.csv"));
    /* script(1) runs the command on a pseudo-terminal: stderr is a terminal there */
    snprintf(cmd, sizeof cmd, "script -qec \"'%s' sweep '%s' --ratio 10,40 --seconds 0.5 -j 1 -o '%s'\" /dev/null",
             tu_cli(), tu_scene("forward.scene"), tab);
    assert_int_equal(tu_run(cmd, &out), 0);
    print_message("on a terminal: %s\n", out);
    assert_non_null(strstr(out, "swept 2/2 tasks"));
    free(out);
    out = NULL;
    /* not a terminal: no progress */
    snprintf(cmd, sizeof cmd, "'%s' sweep '%s' --ratio 10,40 --seconds 0.5 -j 1 -o '%s' 2>&1", tu_cli(),
             tu_scene("forward.scene"), tab);
    assert_int_equal(tu_run(cmd, &out), 0);
    assert_null(strstr(out, "swept"));
    free(out);
    unlink(tab);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(t_strain_plot),
        cmocka_unit_test(t_coinciding_paths),
        cmocka_unit_test(t_compare_titles_inside_panels),
        cmocka_unit_test(t_render_refuses_other_formats),
        cmocka_unit_test(t_sweep_progress_on_a_terminal),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
