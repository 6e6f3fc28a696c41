/* test_render_draw.c — the OSMesa renderer drawing into memory: pixels where the orthographic
 * projection says the worm is, background untouched elsewhere, head marker colour, mirror
 * symmetry of a straight worm, change only when the worm moves, identical hashes for identical
 * input, overlays (scale bar length), argument errors; plus the camera and radius helpers.
 *
 * Expected pixel positions are computed here from the camera convention documented in render.h
 * (panel centre = camera centre, width_um across the panel, +y up), not taken from the renderer. */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "render/render.h"

#define W 320
#define H 240
#define NP 49
#define VIEW_UM 1200.0
#define HALF_LEN 400.0 /* straight worm from x = -400 (head) to +400 um */

static render_ctx *g_ctx; /* default look at W x H, shared by most tests (shader compile ~0.1 s) */

static int setup(void **state) {
    (void)state;
    render_def d = render_default_def();
    d.width = W;
    d.height = H;
    char err[256] = "";
    if (render_create(&d, &g_ctx, err, sizeof err) != WC_OK) {
        print_message("render_create: %s\n", err);
        return -1;
    }
    return 0;
}

static int teardown(void **state) {
    (void)state;
    render_destroy(g_ctx);
    return 0;
}

static uint64_t fnv1a(const uint8_t *p, size_t n) {
    uint64_t h = 1469598103934665603ull;
    for (size_t i = 0; i < n; i++) {
        h ^= p[i];
        h *= 1099511628211ull;
    }
    return h;
}

/* Straight worm along +x (head at x0), shifted by (dx, dy). */
static void straight(double *x, double *y, double x0, double x1, double dx, double dy) {
    for (int i = 0; i < NP; i++) {
        x[i] = x0 + (x1 - x0) * i / (NP - 1) + dx;
        y[i] = dy;
    }
}

/* A frame with one panel, no text (so only the scene is drawn), camera at the origin. */
static render_frame_desc bare_frame(void) {
    render_frame_desc f = render_default_frame();
    f.panels[0].camera.cx_um = 0;
    f.panels[0].camera.cy_um = 0;
    f.panels[0].camera.width_um = VIEW_UM;
    f.panels[0].scale_bar_um = -1;
    f.t_s = NAN;
    return f;
}

static uint8_t *render_or_fail(const render_ctx *ctx, const render_frame_desc *f) {
    const render_def *d = render_get_def(ctx);
    size_t n = (size_t)d->width * d->height * 3;
    uint8_t *rgb = malloc(n);
    assert_non_null(rgb);
    memset(rgb, 0x5A, n);
    char err[256] = "";
    int rc = render_frame(ctx, f, rgb, n, NULL, err, sizeof err);
    if (rc != WC_OK) print_message("render_frame: %s\n", err);
    assert_int_equal(rc, WC_OK);
    return rgb;
}

static const uint8_t *px_at(const uint8_t *rgb, int w, int x, int y) { return rgb + ((size_t)y * w + x) * 3; }

static int luma(const uint8_t *p) { return (p[0] * 3 + p[1] * 6 + p[2]) / 10; }

/* Our own projection (render.h convention), pixel index containing the point. */
static void project(double x_um, double y_um, int *ix, int *iy) {
    double s = VIEW_UM / W;
    *ix = (int)floor(W / 2.0 + x_um / s);
    *iy = (int)floor(H / 2.0 - y_um / s);
}

static void t_projection_matches_convention(void **state) {
    (void)state;
    render_def d = *render_get_def(g_ctx);
    render_frame_desc f = bare_frame();
    f.panels[0].camera.cx_um = 100;
    f.panels[0].camera.cy_um = -50;
    double px, py;
    assert_int_equal(render_project(&d, &f, 0, 100 + 300, -50 + 150, &px, &py), WC_OK);
    double s = VIEW_UM / W;
    assert_true(fabs(px - (W / 2.0 + 300 / s)) < 1e-9);
    assert_true(fabs(py - (H / 2.0 - 150 / s)) < 1e-9); /* +y is up: smaller row index */
    assert_int_equal(render_project(&d, &f, 1, 0, 0, &px, &py), WC_EARG);
}

/* The worm darkens the agar inside its outline; outside a generous envelope (body radius plus 1.5
 * radii for the drop shadow, plus 3 px of anti-aliasing) every pixel equals the empty scene. */
static void t_worm_pixels_where_projected(void **state) {
    (void)state;
    double x[NP], y[NP], r[NP];
    straight(x, y, -HALF_LEN, HALF_LEN, 0, 0);
    render_frame_desc empty = bare_frame();
    empty.panels[0].nworms = 0;
    uint8_t *bg = render_or_fail(g_ctx, &empty);
    render_frame_desc f = bare_frame();
    f.panels[0].nworms = 1;
    f.panels[0].worms[0].npts = NP;
    f.panels[0].worms[0].x = x;
    f.panels[0].worms[0].y = y;
    f.panels[0].worms[0].head_marker = 0;
    uint8_t *img = render_or_fail(g_ctx, &f);

    /* the default radius profile of an 800 um worm */
    render_radius_profile(NP, render_radius_for_length(2 * HALF_LEN), r);
    double rmax = 0;
    for (int i = 0; i < NP; i++) rmax = fmax(rmax, r[i]);
    assert_true(fabs(rmax - 2 * HALF_LEN / 22.4) < 0.5);
    double s = VIEW_UM / W;

    /* inside: along the midbody, on the axis and at 60 % of the radius to both sides */
    int inside = 0;
    for (double xu = -200; xu <= 200; xu += 50)
        for (int side = -1; side <= 1; side++) {
            int ix, iy;
            project(xu, side * 0.6 * rmax, &ix, &iy);
            const uint8_t *a = px_at(img, W, ix, iy), *b = px_at(bg, W, ix, iy);
            int diff = abs(a[0] - b[0]) + abs(a[1] - b[1]) + abs(a[2] - b[2]);
            assert_true(diff > 60);           /* clearly different from the agar */
            assert_true(luma(a) < luma(b) - 20); /* the body is darker than the agar */
            inside++;
        }
    assert_int_equal(inside, 27);

    /* outside the envelope: identical to the empty scene */
    double reach = 2.5 * rmax + 3 * s;
    long outside = 0, differ = 0;
    for (int iy = 0; iy < H; iy++)
        for (int ix = 0; ix < W; ix++) {
            double xu = (ix + 0.5 - W / 2.0) * s, yu = (H / 2.0 - (iy + 0.5)) * s;
            double cx = fmin(fmax(xu, -HALF_LEN), HALF_LEN);
            if (hypot(xu - cx, yu) <= reach) continue;
            outside++;
            if (memcmp(px_at(img, W, ix, iy), px_at(bg, W, ix, iy), 3) != 0) differ++;
        }
    assert_true(outside > W * H / 2);
    assert_int_equal(differ, 0);
    free(bg);
    free(img);
}

static void t_head_marker_colour(void **state) {
    (void)state;
    const render_def *d = render_get_def(g_ctx);
    double x[NP], y[NP];
    for (int dir = -1; dir <= 1; dir += 2) { /* head on the left, then on the right */
        straight(x, y, dir * -HALF_LEN, dir * HALF_LEN, 0, 30);
        render_frame_desc f = bare_frame();
        f.panels[0].nworms = 1;
        f.panels[0].worms[0].npts = NP;
        f.panels[0].worms[0].x = x;
        f.panels[0].worms[0].y = y;
        uint8_t *img = render_or_fail(g_ctx, &f);
        int hx, hy, tx, ty;
        project(x[0], y[0], &hx, &hy);
        project(x[NP - 1], y[NP - 1], &tx, &ty);
        const uint8_t *h = px_at(img, W, hx, hy), *t = px_at(img, W, tx, ty);
        assert_memory_equal(h, d->head_rgb, 3);
        assert_memory_not_equal(t, d->head_rgb, 3);
        free(img);
    }
}

/* Light straight overhead, no grain, no dorsal/ventral tint: a straight worm along the panel's
 * horizontal midline must look the same mirrored top to bottom (H even: rows i and H-1-i);
 * the negative control shows a ventral tint breaks the symmetry by far more. (The mesh halves
 * use mirrored diagonals, so the image is symmetric up to rounding.) */
static void t_straight_worm_is_symmetric(void **state) {
    (void)state;
    render_def d = render_default_def();
    d.width = W;
    d.height = H;
    d.light_dir[0] = 0;
    d.light_dir[1] = 0;
    d.light_dir[2] = 1;
    d.agar_grain = 0;
    render_ctx *ctx = NULL;
    char err[256];
    assert_int_equal(render_create(&d, &ctx, err, sizeof err), WC_OK);
    double x[NP], y[NP], tx[2] = {600, -HALF_LEN}, ty[2] = {0, 0};
    straight(x, y, -HALF_LEN, HALF_LEN, 0, 0);
    double maxdiff[2];
    long sumdiff[2];
    for (int pass = 0; pass < 2; pass++) {
        render_frame_desc f = bare_frame();
        f.panels[0].nworms = 1;
        render_worm *w = &f.panels[0].worms[0];
        w->npts = NP;
        w->x = x;
        w->y = y;
        w->ntrack = 2; /* a groove along the axis, ahead of the head... behind it */
        w->track_x = tx;
        w->track_y = ty;
        w->ventral = pass == 0 ? RENDER_VENTRAL_UNKNOWN : RENDER_VENTRAL_LEFT;
        uint8_t *img = render_or_fail(ctx, &f);
        maxdiff[pass] = 0;
        sumdiff[pass] = 0;
        for (int iy = 0; iy < H / 2; iy++)
            for (int ix = 0; ix < W; ix++) {
                const uint8_t *a = px_at(img, W, ix, iy), *b = px_at(img, W, ix, H - 1 - iy);
                for (int c = 0; c < 3; c++) {
                    int dd = abs(a[c] - b[c]);
                    if (dd > maxdiff[pass]) maxdiff[pass] = dd;
                    sumdiff[pass] += dd;
                }
            }
        free(img);
    }
    print_message("symmetry: max |diff| %g, sum %ld (tinted: max %g, sum %ld)\n", maxdiff[0], sumdiff[0],
                  maxdiff[1], sumdiff[1]);
    assert_true(maxdiff[0] <= 3);               /* float rounding of the mirrored geometry */
    assert_true(sumdiff[0] < 3 * W * H / 200);  /* mean below 0.01 level per channel */
    assert_true(maxdiff[1] >= 15);              /* the check does see asymmetry */
    assert_true(sumdiff[1] > 100 * sumdiff[0] + 1000);
    render_destroy(ctx);
}

/* Same input -> same bytes (no state carried between frames); a moved worm changes pixels only
 * near the old and the new position. */
static void t_changes_only_when_moving(void **state) {
    (void)state;
    double xa[NP], ya[NP], xb[NP], yb[NP], r[NP];
    straight(xa, ya, -HALF_LEN, HALF_LEN, 0, 0);
    straight(xb, yb, -HALF_LEN, HALF_LEN, 30, 10);
    render_frame_desc fa = bare_frame(), fb = bare_frame();
    fa.panels[0].nworms = fb.panels[0].nworms = 1;
    fa.panels[0].worms[0].npts = fb.panels[0].worms[0].npts = NP;
    fa.panels[0].worms[0].x = xa;
    fa.panels[0].worms[0].y = ya;
    fb.panels[0].worms[0].x = xb;
    fb.panels[0].worms[0].y = yb;
    uint8_t *a1 = render_or_fail(g_ctx, &fa);
    uint8_t *a2 = render_or_fail(g_ctx, &fa);
    uint8_t *b = render_or_fail(g_ctx, &fb);
    uint8_t *a3 = render_or_fail(g_ctx, &fa);
    size_t n = (size_t)W * H * 3;
    assert_memory_equal(a1, a2, n);
    assert_memory_equal(a1, a3, n); /* rendering b in between changed nothing */
    assert_memory_not_equal(a1, b, n);
    render_radius_profile(NP, render_radius_for_length(2 * HALF_LEN), r);
    double rmax = r[NP / 2], s = VIEW_UM / W, reach = 2.5 * rmax + 3 * s;
    long changed = 0, far_changed = 0;
    for (int iy = 0; iy < H; iy++)
        for (int ix = 0; ix < W; ix++) {
            if (memcmp(px_at(a1, W, ix, iy), px_at(b, W, ix, iy), 3) == 0) continue;
            changed++;
            double xu = (ix + 0.5 - W / 2.0) * s, yu = (H / 2.0 - (iy + 0.5)) * s;
            double ca = fmin(fmax(xu, -HALF_LEN), HALF_LEN), cb = fmin(fmax(xu, -HALF_LEN + 30), HALF_LEN + 30);
            if (hypot(xu - ca, yu) > reach && hypot(xu - cb, yu - 10) > reach) far_changed++;
        }
    assert_true(changed > 100);
    assert_int_equal(far_changed, 0);
    free(a1);
    free(a2);
    free(a3);
    free(b);
}

/* Roughness of a background: RMS of the luma about a least-squares quadratic in x, along every
 * 4th row of the top quarter (the vignette and the light's gradient are smooth and nearly
 * quadratic along a row; the agar's grain is not). */
static double roughness(const uint8_t *rgb) {
    double ss = 0;
    long n = 0;
    for (int iy = 0; iy < H / 4; iy += 4) {
        /* normal equations of y = a + b u + c u^2, u in [-1, 1] */
        double S[5] = {0}, T[3] = {0};
        for (int ix = 0; ix < W; ix++) {
            double u = 2.0 * ix / (W - 1) - 1, v = luma(px_at(rgb, W, ix, iy)), p = 1;
            for (int k = 0; k < 5; k++, p *= u) {
                S[k] += p;
                if (k < 3) T[k] += p * v;
            }
        }
        double A[3][4] = {{S[0], S[1], S[2], T[0]}, {S[1], S[2], S[3], T[1]}, {S[2], S[3], S[4], T[2]}};
        for (int c = 0; c < 3; c++)
            for (int r = c + 1; r < 3; r++) {
                double f = A[r][c] / A[c][c];
                for (int k = c; k < 4; k++) A[r][k] -= f * A[c][k];
            }
        double q[3];
        for (int r = 2; r >= 0; r--) {
            q[r] = A[r][3];
            for (int k = r + 1; k < 3; k++) q[r] -= A[r][k] * q[k];
            q[r] /= A[r][r];
        }
        for (int ix = 0; ix < W; ix++) {
            double u = 2.0 * ix / (W - 1) - 1, e = luma(px_at(rgb, W, ix, iy)) - (q[0] + q[1] * u + q[2] * u * u);
            ss += e * e;
            n++;
        }
    }
    return sqrt(ss / n);
}

/* A liquid panel (a swimmer): no groove where the track runs, no grain, the liquid's colour;
 * the same worm and track on agar shows both (so each check can fail). */
static void t_liquid_medium(void **state) {
    (void)state;
    double x[NP], y[NP], tx[120], ty[120];
    for (int i = 0; i < NP; i++) {
        double u = (double)i / (NP - 1);
        x[i] = -200 + 500 * u;
        y[i] = 60 * sin(2 * 3.14159265358979 * u / 0.65);
    }
    for (int i = 0; i < 120; i++) { /* the head's way so far: from the left, below the worm */
        tx[i] = -560 + 3.0 * i;
        ty[i] = -150 + 40 * sin(i * 0.12);
    }
    uint8_t *img[2][2]; /* [liquid][with track] */
    double rough[2];
    for (int liq = 0; liq < 2; liq++) {
        for (int tr = 0; tr < 2; tr++) {
            render_frame_desc f = bare_frame();
            render_panel *pan = &f.panels[0];
            pan->medium = liq ? RENDER_MEDIUM_LIQUID : RENDER_MEDIUM_AGAR;
            pan->nworms = 1;
            pan->worms[0].npts = NP;
            pan->worms[0].x = x;
            pan->worms[0].y = y;
            pan->worms[0].ntrack = tr ? 120 : 0;
            pan->worms[0].track_x = tx;
            pan->worms[0].track_y = ty;
            img[liq][tr] = render_or_fail(g_ctx, &f);
        }
        render_frame_desc e = bare_frame(); /* background alone */
        e.panels[0].medium = liq ? RENDER_MEDIUM_LIQUID : RENDER_MEDIUM_AGAR;
        uint8_t *bg = render_or_fail(g_ctx, &e);
        rough[liq] = roughness(bg);
        /* colour of the panel's centre: beige agar (red > blue), grey-blue liquid (blue > red) */
        const uint8_t *c = px_at(bg, W, W / 2, H / 2);
        print_message("%s: background rgb %d %d %d, roughness %.3f\n", liq ? "liquid" : "agar", c[0], c[1], c[2],
                      rough[liq]);
        if (liq) assert_true(c[2] > c[0] + 5);
        else assert_true(c[0] > c[2] + 5);
        free(bg);
    }
    size_t n = (size_t)W * H * 3;
    long groove_px = 0;
    for (size_t i = 0; i < n; i += 3) groove_px += memcmp(img[0][0] + i, img[0][1] + i, 3) != 0;
    print_message("agar: %ld px shaded by the track; liquid: %s\n", groove_px,
                  memcmp(img[1][0], img[1][1], n) ? "differs" : "identical without it");
    assert_true(groove_px > 200);                      /* on agar the groove shows */
    assert_memory_equal(img[1][0], img[1][1], n);       /* in a liquid the track draws nothing */
    assert_true(rough[0] > 1.0);                       /* agar has grain (luma levels) ... */
    assert_true(rough[1] < 0.25 * rough[0]);           /* ... the liquid none */
    for (int liq = 0; liq < 2; liq++)
        for (int tr = 0; tr < 2; tr++) free(img[liq][tr]);
    /* a medium the renderer does not know is an argument error */
    render_frame_desc f = bare_frame();
    f.panels[0].medium = 7;
    uint8_t buf[W * H * 3];
    char err[256] = "";
    assert_int_equal(render_frame(g_ctx, &f, buf, sizeof buf, NULL, err, sizeof err), WC_EARG);
    assert_non_null(strstr(err, "medium"));
}

/* Two separately created contexts give the same hash for the same input, and a different hash
 * for a (slightly) different input. A curved worm with a track, text and two panels exercises
 * every pass. */
static void t_identical_input_identical_hash(void **state) {
    (void)state;
    render_ctx *c2 = NULL;
    char err[256];
    render_def d = *render_get_def(g_ctx);
    assert_int_equal(render_create(&d, &c2, err, sizeof err), WC_OK);
    double x[NP], y[NP], tx[100], ty[100];
    for (int i = 0; i < NP; i++) {
        double u = (double)i / (NP - 1);
        x[i] = -400 + 800 * u;
        y[i] = 80 * sin(2 * 3.14159265358979 * u / 0.65);
    }
    for (int i = 0; i < 100; i++) {
        tx[i] = -400 - 10.0 * (99 - i);
        ty[i] = 60 * sin(i * 0.1);
    }
    render_frame_desc f = bare_frame();
    f.npanels = 2;
    f.t_s = 12.345;
    for (int p = 0; p < 2; p++) {
        render_panel *pan = &f.panels[p];
        pan->camera.width_um = VIEW_UM;
        pan->scale_bar_um = 0;
        pan->title = p ? "simulated" : "recorded";
        pan->label = "forward";
        pan->nworms = 1;
        pan->worms[0].npts = NP;
        pan->worms[0].x = x;
        pan->worms[0].y = y;
        pan->worms[0].ventral = RENDER_VENTRAL_LEFT;
        pan->worms[0].ntrack = 100;
        pan->worms[0].track_x = tx;
        pan->worms[0].track_y = ty;
        pan->plate_radius_um = 900;
    }
    uint8_t *i1 = render_or_fail(g_ctx, &f);
    uint8_t *i2 = render_or_fail(c2, &f);
    size_t n = (size_t)W * H * 3;
    assert_true(fnv1a(i1, n) == fnv1a(i2, n));
    y[NP / 2] += 2.0; /* move one point by 2 um (about half a pixel) */
    uint8_t *i3 = render_or_fail(c2, &f);
    assert_true(fnv1a(i1, n) != fnv1a(i3, n));
    free(i1);
    free(i2);
    free(i3);
    render_destroy(c2);
}

/* Panel 1 of a side-by-side frame is the right half: the head marker appears where the panel's
 * own projection (half the width) puts it. */
static void t_side_by_side_panels(void **state) {
    (void)state;
    const render_def *d = render_get_def(g_ctx);
    double x[NP], y[NP];
    straight(x, y, -300, 300, 0, 0);
    render_frame_desc f = bare_frame();
    f.npanels = 2;
    f.panels[1] = f.panels[0];
    f.panels[1].nworms = 1;
    f.panels[1].worms[0].npts = NP;
    f.panels[1].worms[0].x = x;
    f.panels[1].worms[0].y = y;
    uint8_t *img = render_or_fail(g_ctx, &f);
    double s = VIEW_UM / (W / 2.0);
    int hx = (int)floor(W / 2.0 + W / 4.0 + x[0] / s), hy = (int)floor(H / 2.0);
    assert_memory_equal(px_at(img, W, hx, hy), d->head_rgb, 3);
    /* the left panel has no worm: its mirror position is agar */
    assert_memory_not_equal(px_at(img, W, hx - W / 2, hy), d->head_rgb, 3);
    free(img);
}

/* The scale bar is scale_bar_um / (um per px) pixels long, drawn in the text colour. */
static void t_scale_bar_length(void **state) {
    (void)state;
    const render_def *d = render_get_def(g_ctx);
    render_frame_desc f = bare_frame();
    f.panels[0].scale_bar_um = 200;
    uint8_t *img = render_or_fail(g_ctx, &f);
    int expect = (int)floor(200.0 / (VIEW_UM / W) + 0.5); /* 53 px */
    int best = 0;
    for (int iy = H / 2; iy < H; iy++) { /* longest run of text-coloured pixels in a row */
        int run = 0;
        for (int ix = 0; ix < W; ix++) {
            if (memcmp(px_at(img, W, ix, iy), d->text_rgb, 3) == 0) run++;
            else run = 0;
            if (run > best) best = run;
        }
    }
    assert_int_equal(best, expect);
    free(img);
}

/* An annotation path is drawn in exactly its colour along its projection, and only there. */
static void t_annotation_path(void **state) {
    (void)state;
    double px[3] = {-500, 0, 500}, py[3] = {-200, -200, 250};
    render_frame_desc f = bare_frame();
    f.panels[0].npaths = 1;
    f.panels[0].paths[0] = (render_path){3, px, py, {20, 200, 90}, 3.0};
    uint8_t *img = render_or_fail(g_ctx, &f);
    const uint8_t want[3] = {20, 200, 90};
    for (double xu = -450; xu <= -50; xu += 100) { /* along the horizontal leg */
        int ix, iy;
        project(xu, -200, &ix, &iy);
        assert_memory_equal(px_at(img, W, ix, iy), want, 3);
        project(xu, -200 + 6 * VIEW_UM / W, &ix, &iy); /* 6 px beside it: agar */
        assert_memory_not_equal(px_at(img, W, ix, iy), want, 3);
    }
    int ix, iy;
    project(250, 25, &ix, &iy); /* midpoint of the diagonal leg */
    assert_memory_equal(px_at(img, W, ix, iy), want, 3);
    free(img);
    f.panels[0].npaths = RENDER_MAX_PATHS + 1;
    uint8_t *rgb = malloc((size_t)W * H * 3);
    char err[256];
    assert_int_equal(render_frame(g_ctx, &f, rgb, (size_t)W * H * 3, NULL, err, sizeof err), WC_EARG);
    free(rgb);
}

static void t_bad_arguments(void **state) {
    (void)state;
    char err[256] = "";
    render_ctx *c = NULL;
    render_def d = render_default_def();
    d.width = 0;
    assert_int_equal(render_create(&d, &c, err, sizeof err), WC_EARG);
    assert_null(c);
    assert_non_null(strstr(err, "size"));
    d = render_default_def();
    d.light_dir[2] = -1;
    assert_int_equal(render_create(&d, &c, err, sizeof err), WC_EARG);
    assert_non_null(strstr(err, "light_dir"));

    uint8_t *rgb = malloc((size_t)W * H * 3);
    render_frame_desc f = bare_frame();
    f.npanels = 3;
    assert_int_equal(render_frame(g_ctx, &f, rgb, (size_t)W * H * 3, NULL, err, sizeof err), WC_EARG);
    f = bare_frame();
    assert_int_equal(render_frame(g_ctx, &f, rgb, (size_t)W * H * 3 - 1, NULL, err, sizeof err), WC_EARG);
    assert_non_null(strstr(err, "buffer"));
    double x[NP], y[NP];
    straight(x, y, -100, 100, 0, 0);
    x[7] = NAN;
    f.panels[0].nworms = 1;
    f.panels[0].worms[0].npts = NP;
    f.panels[0].worms[0].x = x;
    f.panels[0].worms[0].y = y;
    assert_int_equal(render_frame(g_ctx, &f, rgb, (size_t)W * H * 3, NULL, err, sizeof err), WC_EARG);
    assert_non_null(strstr(err, "point 7"));
    f.panels[0].camera.width_um = 0;
    assert_int_equal(render_frame(g_ctx, &f, rgb, (size_t)W * H * 3, NULL, err, sizeof err), WC_EARG);
    assert_non_null(strstr(err, "camera"));
    free(rgb);
}

/* Radius profile: symmetric, r_max at the middle, about 12.6 % of it at the tips
 * (sqrt(1 - 1/1.008^2)). */
static void t_radius_profile(void **state) {
    (void)state;
    double r[NP];
    render_radius_profile(NP, 40.0, r);
    assert_true(fabs(r[NP / 2] - 40.0) < 1e-12);
    assert_true(fabs(r[0] - 40.0 * sqrt(1 - 1 / (1.008 * 1.008))) < 1e-9);
    for (int i = 0; i < NP; i++) {
        assert_true(fabs(r[i] - r[NP - 1 - i]) < 1e-12);
        if (i > 0 && i <= NP / 2) assert_true(r[i] > r[i - 1]);
    }
    assert_true(fabs(render_radius_for_length(894.9) - 40.0) < 0.1);
}

/* Follow camera: a critically damped spring reaches the target without overshoot; the step is
 * exact, so ten steps of 0.1 s equal one of 1 s. Fit camera: contains every point. */
static void t_cameras(void **state) {
    (void)state;
    render_camera c = {0, 0, 1000}, c2 = {0, 0, 1000};
    double v[2] = {0, 0}, v2[2] = {0, 0};
    double prev = 0;
    for (int i = 0; i < 10; i++) {
        render_camera_follow(&c, v, 100, -50, 0.1, 0.5);
        assert_true(c.cx_um >= prev - 1e-12 && c.cx_um <= 100 + 1e-12); /* monotone, no overshoot */
        prev = c.cx_um;
    }
    render_camera_follow(&c2, v2, 100, -50, 1.0, 0.5);
    assert_true(fabs(c.cx_um - c2.cx_um) < 1e-9 && fabs(c.cy_um - c2.cy_um) < 1e-9);
    /* e(t) = e0 (1 + t/tau) exp(-t/tau) for a start at rest: 100 * (1 - 3 e^-2) after 2 tau */
    assert_true(fabs(c.cx_um - 100 * (1 - 3 * exp(-2.0))) < 1e-9);
    for (int i = 0; i < 100; i++) render_camera_follow(&c, v, 100, -50, 0.1, 0.5);
    assert_true(fabs(c.cx_um - 100) < 1e-3 && fabs(c.cy_um + 50) < 1e-3);
    assert_true(c.width_um == 1000);
    render_camera_follow(&c, v, 7, 8, 0.1, 0); /* tau 0: jump */
    assert_true(c.cx_um == 7 && c.cy_um == 8);

    double xs[4] = {0, 1000, NAN, 500}, ys[4] = {0, 200, 5, -300};
    render_camera f = render_camera_fit(xs, ys, 4, 4.0 / 3.0, 0.1, 10);
    double hw = f.width_um / 2, hh = f.width_um * 3.0 / 4.0 / 2;
    for (int i = 0; i < 4; i++) {
        if (isnan(xs[i])) continue;
        assert_true(fabs(xs[i] - f.cx_um) <= hw && fabs(ys[i] - f.cy_um) <= hh);
    }
    assert_true(fabs(f.cx_um - 500) < 1e-9 && fabs(f.cy_um + 50) < 1e-9);
    assert_true(fabs(f.width_um - 1200) < 1e-9); /* x extent 1000 + 2 x 10 % margin */
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(t_projection_matches_convention),
        cmocka_unit_test(t_worm_pixels_where_projected),
        cmocka_unit_test(t_head_marker_colour),
        cmocka_unit_test(t_straight_worm_is_symmetric),
        cmocka_unit_test(t_changes_only_when_moving),
        cmocka_unit_test(t_identical_input_identical_hash),
        cmocka_unit_test(t_liquid_medium),
        cmocka_unit_test(t_side_by_side_panels),
        cmocka_unit_test(t_scale_bar_length),
        cmocka_unit_test(t_annotation_path),
        cmocka_unit_test(t_bad_arguments),
        cmocka_unit_test(t_radius_profile),
        cmocka_unit_test(t_cameras),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
