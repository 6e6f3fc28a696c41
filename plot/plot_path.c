/* plot_path.c — Fig.-2-style path figures with cairo (plot.h). */
#include "plot/plot.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "plot/cairo_api_priv.h" /* cairo through dlopen: opened by plot_page_open */

#define PLOT_PI 3.14159265358979323846

#if defined(__SANITIZE_ADDRESS__)
/* fontconfig (loaded by cairo's text rendering) leaks a few bytes while parsing its
 * configuration; keep the sanitizer build's leak check about our own code. LSan calls this hook. */
const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void) { return "leak:libfontconfig.so\n"; }
const char *__lsan_default_options(void);
const char *__lsan_default_options(void) { return "print_suppressions=0"; }
#endif

typedef struct bbox {
    double x0, x1, y0, y1;
    int any;
} bbox;

static void bbox_add(bbox *b, double x, double y) {
    if (!isfinite(x) || !isfinite(y)) return;
    if (!b->any) {
        b->x0 = b->x1 = x;
        b->y0 = b->y1 = y;
        b->any = 1;
        return;
    }
    if (x < b->x0) b->x0 = x;
    if (x > b->x1) b->x1 = x;
    if (y < b->y0) b->y0 = y;
    if (y > b->y1) b->y1 = y;
}

double plot_scale_bar_um(double span_um) {
    static const double steps[] = {1, 2, 2.5, 5};
    double best = 1;
    if (!(span_um > 0) || !isfinite(span_um)) return 100;
    for (int e = -1; e <= 7; e++) {
        double p = pow(10.0, e);
        for (size_t k = 0; k < sizeof steps / sizeof steps[0]; k++) {
            double v = steps[k] * p;
            if (v <= 0.25 * span_um + 1e-9 && v > best) best = v;
        }
    }
    return best;
}

/* Data-to-pixel mapping with equal scaling on both axes, y pointing up. */
typedef struct xform {
    double s;        /* px per um */
    double xc, yc;   /* data centre, um */
    double pcx, pcy; /* pixel centre */
} xform;

static void to_px(const xform *t, double x, double y, double *px, double *py) {
    *px = t->pcx + (x - t->xc) * t->s;
    *py = t->pcy - (y - t->yc) * t->s;
}

static void set_dash(cairo_t *cr, plot_dash d, double lw) {
    if (d == PLOT_DASHED) {
        double dd[2] = {4.0 * lw, 2.5 * lw};
        cairo_set_dash(cr, dd, 2, 0);
    } else if (d == PLOT_DOTTED) {
        double dd[2] = {0.01, 2.0 * lw};
        cairo_set_dash(cr, dd, 2, 0);
    } else {
        cairo_set_dash(cr, NULL, 0, 0);
    }
}

/* The width (px) a later line covering line k needs it to be drawn at to show beside it, or 0 when
 * none covers it: a later line with the same points, each within 1.5 px (e.g. the best fit when it
 * is no slip). */
static double covered_width(const plot_fig *fig, int k, const xform *t, double scale) {
    const plot_line *a = &fig->lines[k];
    double w = 0;
    for (int m = k + 1; m < fig->nlines; m++) {
        const plot_line *b = &fig->lines[m];
        if (b->n != a->n || a->n == 0) continue;
        int same = 1;
        for (int i = 0; i < a->n && same; i++) {
            int fa = isfinite(a->x[i]) && isfinite(a->y[i]), fb = isfinite(b->x[i]) && isfinite(b->y[i]);
            if (fa != fb) same = 0;
            else if (fa) same = hypot(a->x[i] - b->x[i], a->y[i] - b->y[i]) * t->s <= 1.5;
        }
        if (same) w = fmax(w, b->width * scale);
    }
    return w;
}

/* cover: 0, or the width of a later line drawn over this one (then it is drawn solid and wider,
 * a band on both sides of the other). */
static void stroke_line(cairo_t *cr, const xform *t, const plot_line *l, double scale, double cover) {
    double lw = cover > 0 ? fmax(l->width * scale, cover + 4.0 * scale) : l->width * scale;
    plot_dash dash = cover > 0 ? PLOT_SOLID : l->dash;
    cairo_set_line_width(cr, lw);
    cairo_set_line_cap(cr, dash == PLOT_DOTTED ? CAIRO_LINE_CAP_ROUND : CAIRO_LINE_CAP_BUTT);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    set_dash(cr, dash, lw);
    cairo_set_source_rgb(cr, l->rgb[0], l->rgb[1], l->rgb[2]);
    int pen = 0;
    for (int i = 0; i < l->n; i++) {
        double px, py;
        if (!isfinite(l->x[i]) || !isfinite(l->y[i])) {
            pen = 0;
            continue;
        }
        if (pen && l->seg && l->seg[i] != l->seg[i - 1]) pen = 0;
        to_px(t, l->x[i], l->y[i], &px, &py);
        if (pen)
            cairo_line_to(cr, px, py);
        else
            cairo_move_to(cr, px, py);
        pen = 1;
    }
    cairo_stroke(cr);
    cairo_set_dash(cr, NULL, 0, 0);
}

static void stroke_skeleton(cairo_t *cr, const xform *t, const double *x, const double *y,
                            int npts, double lw) {
    int pen = 0;
    cairo_set_line_width(cr, lw);
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    for (int p = 0; p < npts; p++) {
        double px, py;
        if (!isfinite(x[p]) || !isfinite(y[p])) {
            pen = 0;
            continue;
        }
        to_px(t, x[p], y[p], &px, &py);
        if (pen)
            cairo_line_to(cr, px, py);
        else
            cairo_move_to(cr, px, py);
        pen = 1;
    }
    cairo_stroke(cr);
}

/* How many data points fall in a pixel rectangle (to place legend and scale bar). */
static int occupancy(const plot_fig *fig, const xform *t, double rx, double ry, double rw,
                     double rh) {
    int n = 0;
    for (int k = 0; k < fig->nlines; k++) {
        const plot_line *l = &fig->lines[k];
        int step = l->n > 4000 ? l->n / 4000 : 1;
        for (int i = 0; i < l->n; i += step) {
            double px, py;
            if (!isfinite(l->x[i]) || !isfinite(l->y[i])) continue;
            to_px(t, l->x[i], l->y[i], &px, &py);
            if (px >= rx && px <= rx + rw && py >= ry && py <= ry + rh) n++;
        }
    }
    for (int i = 0; fig->skel_x && i < fig->nskel * fig->skel_npts; i++) {
        double px, py;
        if (!isfinite(fig->skel_x[i]) || !isfinite(fig->skel_y[i])) continue;
        to_px(t, fig->skel_x[i], fig->skel_y[i], &px, &py);
        if (px >= rx && px <= rx + rw && py >= ry && py <= ry + rh) n += 4;
    }
    return n;
}

static void draw_text(cairo_t *cr, const char *s, double x, double y, double size, int bold,
                      double grey) {
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL,
                           bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, size);
    cairo_set_source_rgb(cr, grey, grey, grey);
    cairo_move_to(cr, x, y);
    cairo_show_text(cr, s);
}

static double text_width(cairo_t *cr, const char *s, double size, int bold) {
    cairo_text_extents_t e;
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL,
                           bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, size);
    cairo_text_extents(cr, s, &e);
    return e.x_advance;
}

/* Shorten s to fit max_w pixels (ellipsis in the middle is overkill: cut the end). */
static void fit_text(cairo_t *cr, char *s, double size, int bold, double max_w) {
    size_t n = strlen(s);
    if (text_width(cr, s, size, bold) <= max_w) return;
    while (n > 4) {
        n--;
        while (n > 0 && ((unsigned char)s[n] & 0xC0) == 0x80) n--; /* UTF-8 boundary */
        memcpy(s + n, "...", 4);
        if (text_width(cr, s, size, bold) <= max_w) return;
    }
}

/* ---- the figure, part by part: titles, plot area and scale, data, legend, scale bar ---- */

/* Where things go: the plot area, the text sizes, the legend's and scale bar's boxes and corners
 * (0..3 = TL, TR, BL, BR). */
typedef struct layout {
    double sc, m, ax, ay, aw, ah;
    double fs, row, sample, lpad;
    double legw, legh, barw, barh, bar_um, bar_px;
    char barlab[64];
    double cx[4], cy[4];
    int legc, barc;
} layout;

/* White page, title and subtitle; returns the top of the plot area. */
static double draw_titles(cairo_t *cr, const plot_fig *fig, double sc) {
    const double W = fig->width;
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    double top = 14 * sc;
    char buf[512];
    if (fig->title) {
        snprintf(buf, sizeof buf, "%s", fig->title);
        fit_text(cr, buf, 17 * sc, 1, W - 28 * sc);
        draw_text(cr, buf, 14 * sc, top + 17 * sc, 17 * sc, 1, 0.1);
        top += 24 * sc;
    }
    if (fig->subtitle) {
        snprintf(buf, sizeof buf, "%s", fig->subtitle);
        fit_text(cr, buf, 12.5 * sc, 0, W - 28 * sc);
        draw_text(cr, buf, 14 * sc, top + 14 * sc, 12.5 * sc, 0, 0.35);
        top += 20 * sc;
    }
    return top + 8 * sc;
}

/* The plot area's frame, and the transform that fits every line and skeleton into it. */
static void plot_area(cairo_t *cr, const plot_fig *fig, layout *L, xform *t) {
    const double sc = L->sc;
    cairo_set_source_rgb(cr, 0.985, 0.985, 0.975);
    cairo_rectangle(cr, L->ax, L->ay, L->aw, L->ah);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0.8, 0.8, 0.8);
    cairo_set_line_width(cr, 1.0 * sc);
    cairo_stroke(cr);
    bbox b = {0, 0, 0, 0, 0};
    for (int k = 0; k < fig->nlines; k++)
        for (int i = 0; i < fig->lines[k].n; i++) bbox_add(&b, fig->lines[k].x[i], fig->lines[k].y[i]);
    for (int i = 0; fig->skel_x && i < fig->nskel * fig->skel_npts; i++)
        bbox_add(&b, fig->skel_x[i], fig->skel_y[i]);
    if (!b.any) b.x0 = b.x1 = b.y0 = b.y1 = 0;
    double xr = b.x1 - b.x0, yr = b.y1 - b.y0;
    double span = fmax(fmax(xr, yr), 100.0);
    if (xr < 0.05 * span) xr = 0.05 * span;
    if (yr < 0.05 * span) yr = 0.05 * span;
    const double pad = 0.07;
    t->s = fmin(L->aw * (1 - 2 * pad) / xr, L->ah * (1 - 2 * pad) / yr);
    t->xc = 0.5 * (b.x0 + b.x1);
    t->yc = 0.5 * (b.y0 + b.y1);
    t->pcx = L->ax + 0.5 * L->aw;
    t->pcy = L->ay + 0.5 * L->ah;
}

/* A head: orange disc, dark rim. */
static void head_disc(cairo_t *cr, double x, double y, double sc) {
    cairo_arc(cr, x, y, 5.0 * sc, 0, 2 * PLOT_PI);
    cairo_set_source_rgb(cr, 0.9, 0.55, 0.0);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
    cairo_set_line_width(cr, 1.2 * sc);
    cairo_stroke(cr);
}

/* Faint snapshots, then the paths, then the bold first snapshot with its head, then each path's
 * start marker; clipped to the plot area. */
static void draw_data(cairo_t *cr, const plot_fig *fig, const layout *L, const xform *t) {
    const double sc = L->sc;
    cairo_save(cr);
    cairo_rectangle(cr, L->ax, L->ay, L->aw, L->ah);
    cairo_clip(cr);
    if (fig->skel_x && fig->skel_npts > 1) {
        cairo_set_source_rgba(cr, 0.45, 0.45, 0.45, 0.45);
        for (int k = 1; k < fig->nskel; k++)
            stroke_skeleton(cr, t, fig->skel_x + (size_t)k * fig->skel_npts, fig->skel_y + (size_t)k * fig->skel_npts,
                            fig->skel_npts, 3.0 * sc);
    }
    for (int k = 0; k < fig->nlines; k++) stroke_line(cr, t, &fig->lines[k], sc, covered_width(fig, k, t, sc));
    if (fig->skel_x && fig->skel_npts > 1 && fig->nskel > 0) {
        cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
        stroke_skeleton(cr, t, fig->skel_x, fig->skel_y, fig->skel_npts, 4.0 * sc);
        double hx, hy;
        if (isfinite(fig->skel_x[0]) && isfinite(fig->skel_y[0])) {
            to_px(t, fig->skel_x[0], fig->skel_y[0], &hx, &hy);
            head_disc(cr, hx, hy, sc);
        }
    }
    for (int k = 0; k < fig->nlines; k++) {
        const plot_line *l = &fig->lines[k];
        for (int i = 0; i < l->n; i++) {
            if (!isfinite(l->x[i]) || !isfinite(l->y[i])) continue;
            double px, py;
            to_px(t, l->x[i], l->y[i], &px, &py);
            cairo_arc(cr, px, py, 3.2 * sc, 0, 2 * PLOT_PI);
            cairo_set_source_rgb(cr, 1, 1, 1);
            cairo_fill_preserve(cr);
            cairo_set_source_rgb(cr, l->rgb[0], l->rgb[1], l->rgb[2]);
            cairo_set_line_width(cr, 1.5 * sc);
            cairo_stroke(cr);
            break;
        }
    }
    cairo_restore(cr);
}

/* The legend's and the scale bar's sizes, then their corners: the legend in the emptiest one,
 * the bar in the emptiest of the others (bottom-right on ties). */
static void place_boxes(cairo_t *cr, const plot_fig *fig, layout *L, const xform *t) {
    const double sc = L->sc, m = L->m, ax = L->ax, ay = L->ay, aw = L->aw, ah = L->ah;
    L->fs = 13 * sc;
    L->row = 20 * sc;
    L->sample = 34 * sc;
    L->lpad = 9 * sc;
    int nrows = fig->nlines + (fig->skel_label ? 1 : 0);
    double lw = 0;
    for (int k = 0; k < fig->nlines; k++)
        lw = fmax(lw, text_width(cr, fig->lines[k].label ? fig->lines[k].label : "", L->fs, 0));
    if (fig->skel_label) lw = fmax(lw, text_width(cr, fig->skel_label, L->fs, 0));
    L->legw = L->lpad * 3 + L->sample + lw;
    L->legh = L->lpad * 2 + L->row * nrows - 4 * sc;
    if (L->legw > aw - 2 * m) L->legw = aw - 2 * m;
    L->bar_um = plot_scale_bar_um(aw / t->s);
    L->bar_px = L->bar_um * t->s;
    if (L->bar_um >= 1000)
        snprintf(L->barlab, sizeof L->barlab, "%g mm", L->bar_um / 1000);
    else
        snprintf(L->barlab, sizeof L->barlab, "%g \xc2\xb5m", L->bar_um);
    L->barw = fmax(L->bar_px, text_width(cr, L->barlab, L->fs, 0)) + 2 * L->lpad;
    L->barh = 30 * sc + L->lpad;
    const double cx[4] = {ax + m, ax + aw - m, ax + m, ax + aw - m}; /* TL, TR, BL, BR anchors */
    const double cy[4] = {ay + m, ay + m, ay + ah - m, ay + ah - m};
    memcpy(L->cx, cx, sizeof cx);
    memcpy(L->cy, cy, sizeof cy);
    int best = -1;
    L->legc = 0;
    for (int c = 0; c < 4; c++) {
        double rx = (c & 1) ? cx[c] - L->legw : cx[c], ry = (c & 2) ? cy[c] - L->legh : cy[c];
        int occ = occupancy(fig, t, rx, ry, L->legw, L->legh);
        if (best < 0 || occ < best) {
            best = occ;
            L->legc = c;
        }
    }
    L->barc = -1;
    best = -1;
    for (int c = 0; c < 4; c++) {
        if (c == L->legc) continue;
        double rx = (c & 1) ? cx[c] - L->barw : cx[c], ry = (c & 2) ? cy[c] - L->barh : cy[c];
        int occ = occupancy(fig, t, rx, ry, L->barw, L->barh);
        /* prefer the bottom-right corner on ties: the usual place for a scale bar */
        if (best < 0 || occ < best || (occ == best && c == 3)) {
            best = occ;
            L->barc = c;
        }
    }
}

/* The legend box: a sample and a label per line, and the skeleton's. */
static void draw_legend(cairo_t *cr, const plot_fig *fig, const layout *L) {
    const double sc = L->sc, fs = L->fs, row = L->row, sample = L->sample, lpad = L->lpad, legw = L->legw;
    char buf[512];
    double lx = (L->legc & 1) ? L->cx[L->legc] - legw : L->cx[L->legc];
    double ly = (L->legc & 2) ? L->cy[L->legc] - L->legh : L->cy[L->legc];
    cairo_rectangle(cr, lx, ly, legw, L->legh);
    cairo_set_source_rgba(cr, 1, 1, 1, 0.88);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0.75, 0.75, 0.75);
    cairo_set_line_width(cr, 1.0 * sc);
    cairo_stroke(cr);
    double yy = ly + lpad + row * 0.5;
    for (int k = 0; k < fig->nlines; k++, yy += row) {
        const plot_line *l = &fig->lines[k];
        double lwid = l->width * sc;
        cairo_set_line_width(cr, lwid);
        cairo_set_line_cap(cr, l->dash == PLOT_DOTTED ? CAIRO_LINE_CAP_ROUND : CAIRO_LINE_CAP_BUTT);
        set_dash(cr, l->dash, lwid);
        cairo_set_source_rgb(cr, l->rgb[0], l->rgb[1], l->rgb[2]);
        cairo_move_to(cr, lx + lpad, yy);
        cairo_line_to(cr, lx + lpad + sample, yy);
        cairo_stroke(cr);
        cairo_set_dash(cr, NULL, 0, 0);
        snprintf(buf, sizeof buf, "%s", l->label ? l->label : "");
        fit_text(cr, buf, fs, 0, legw - 3 * lpad - sample);
        draw_text(cr, buf, lx + 2 * lpad + sample, yy + 0.36 * fs, fs, 0, 0.1);
    }
    if (fig->skel_label) {
        cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
        cairo_set_line_width(cr, 4.0 * sc);
        cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
        cairo_move_to(cr, lx + lpad + 2 * sc, yy);
        cairo_curve_to(cr, lx + lpad + 0.35 * sample, yy - 6 * sc, lx + lpad + 0.65 * sample, yy + 6 * sc,
                       lx + lpad + sample - 6 * sc, yy);
        cairo_stroke(cr);
        head_disc(cr, lx + lpad + sample - 6 * sc, yy, sc);
        snprintf(buf, sizeof buf, "%s", fig->skel_label);
        fit_text(cr, buf, fs, 0, legw - 3 * lpad - sample);
        draw_text(cr, buf, lx + 2 * lpad + sample, yy + 0.36 * fs, fs, 0, 0.1);
    }
}

/* The scale bar and its label. */
static void draw_scale_bar(cairo_t *cr, const layout *L) {
    const double sc = L->sc, barw = L->barw, barh = L->barh, lpad = L->lpad;
    double bx = (L->barc & 1) ? L->cx[L->barc] - barw : L->cx[L->barc];
    double by = (L->barc & 2) ? L->cy[L->barc] - barh : L->cy[L->barc];
    double bar_y = by + barh - lpad;
    double bar_x0 = bx + 0.5 * (barw - L->bar_px);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    cairo_set_line_width(cr, 4.0 * sc);
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
    cairo_move_to(cr, bar_x0, bar_y);
    cairo_line_to(cr, bar_x0 + L->bar_px, bar_y);
    cairo_stroke(cr);
    double tw = text_width(cr, L->barlab, L->fs, 0);
    draw_text(cr, L->barlab, bx + 0.5 * (barw - tw), bar_y - 8 * sc, L->fs, 0, 0.1);
}

static void draw(cairo_t *cr, const plot_fig *fig) {
    const double W = fig->width, H = fig->height;
    layout L;
    memset(&L, 0, sizeof L);
    L.sc = fmin(W, H) / 700.0; /* sizes are specified for a 700-px figure */
    double top = draw_titles(cr, fig, L.sc);
    L.m = 14 * L.sc;
    L.ax = L.m;
    L.ay = top;
    L.aw = W - 2 * L.m;
    L.ah = H - top - L.m;
    if (L.aw < 10) L.aw = 10;
    if (L.ah < 10) L.ah = 10;
    xform t;
    plot_area(cr, fig, &L, &t);
    draw_data(cr, fig, &L, &t);
    place_boxes(cr, fig, &L, &t);
    draw_legend(cr, fig, &L);
    draw_scale_bar(cr, &L);
}

int plot_write_png(const plot_fig *fig, FILE *f, char *err, size_t errlen) {
    if (!fig || fig->width < 16 || fig->height < 16 || fig->width > 20000 || fig->height > 20000) {
        snprintf(err, errlen, "plot: figure size must be 16..20000 pixels");
        return -1;
    }
    cairo_surface_t *s;
    cairo_t *cr;
    if (plot_page_open(fig->width, fig->height, &s, &cr, err, errlen)) return -1;
    draw(cr, fig);
    int rc = plot_page_close(s, cr, f, err, errlen);
    /* release cairo's font caches (and the fontconfig patterns they hold) so leak checkers stay
     * quiet; nothing of cairo is alive at this point */
    cairo_debug_reset_static_data();
    return rc;
}
