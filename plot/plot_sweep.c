/* plot_sweep.c — sweep, per-strain and distance figures with cairo (plot.h). */
#define _DEFAULT_SOURCE /* M_PI */
#include "plot/plot.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "plot/cairo_api_priv.h" /* cairo through dlopen: opened by plot_page_open */

#include "sim/sim.h"

static const double k_colours[6][3] = {{0.80, 0.15, 0.10}, {0.10, 0.35, 0.80}, {0.10, 0.60, 0.20},
                                       {0.60, 0.20, 0.70}, {0.90, 0.55, 0.05}, {0.30, 0.30, 0.30}};

typedef struct axes {
    double px0, px1, py0, py1; /* pixel box (py0 top) */
    double x0, x1, y0, y1;     /* data range; x (and y when ylog) in log10 */
    int ylog;
} axes;

static double ax_x(const axes *a, double lx) { return a->px0 + (lx - a->x0) / (a->x1 - a->x0) * (a->px1 - a->px0); }
static double ax_y(const axes *a, double y) {
    double v = a->ylog ? log10(y) : y;
    return a->py1 - (v - a->y0) / (a->y1 - a->y0) * (a->py1 - a->py0);
}

static void text_at(cairo_t *cr, double x, double y, const char *s, double ax, double ay) {
    cairo_text_extents_t e;
    cairo_text_extents(cr, s, &e);
    cairo_move_to(cr, x - ax * e.width - e.x_bearing, y - ay * e.height - e.y_bearing);
    cairo_show_text(cr, s);
}

static double nice_step(double span) {
    double p = pow(10.0, floor(log10(span / 5.0)));
    double m = span / 5.0 / p;
    return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
}

/* Frame, log-x decade ticks (x in log10 units: labels 10^k), linear or log y ticks, labels. */
static void draw_axes(cairo_t *cr, const axes *a, const char *xlabel, const char *ylabel, int xlog) {
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1.2);
    cairo_rectangle(cr, a->px0, a->py0, a->px1 - a->px0, a->py1 - a->py0);
    cairo_stroke(cr);
    cairo_set_font_size(cr, 12);
    char buf[64];
    if (xlog) {
        for (int k = (int)ceil(a->x0 - 1e-9); k <= (int)floor(a->x1 + 1e-9); k++) {
            double x = ax_x(a, k);
            cairo_move_to(cr, x, a->py1);
            cairo_line_to(cr, x, a->py1 - 6);
            cairo_stroke(cr);
            snprintf(buf, sizeof buf, "%g", pow(10.0, k));
            text_at(cr, x, a->py1 + 4, buf, 0.5, 0);
            for (int m = 2; m < 10; m++) {
                double lx = k + log10(m);
                if (lx > a->x1) break;
                double xm = ax_x(a, lx);
                cairo_move_to(cr, xm, a->py1);
                cairo_line_to(cr, xm, a->py1 - 3);
                cairo_stroke(cr);
            }
        }
    }
    if (a->ylog) {
        for (int k = (int)ceil(a->y0 - 1e-9); k <= (int)floor(a->y1 + 1e-9); k++) {
            double y = ax_y(a, pow(10.0, k));
            cairo_move_to(cr, a->px0, y);
            cairo_line_to(cr, a->px0 + 6, y);
            cairo_stroke(cr);
            snprintf(buf, sizeof buf, "%g", pow(10.0, k));
            text_at(cr, a->px0 - 4, y, buf, 1, 0.5);
        }
    } else {
        double st = nice_step(a->y1 - a->y0);
        for (double v = ceil(a->y0 / st) * st; v <= a->y1 + 1e-9 * st; v += st) {
            double y = ax_y(a, v);
            cairo_move_to(cr, a->px0, y);
            cairo_line_to(cr, a->px0 + 6, y);
            cairo_stroke(cr);
            snprintf(buf, sizeof buf, "%g", fabs(v) < 1e-12 * st ? 0.0 : v);
            text_at(cr, a->px0 - 4, y, buf, 1, 0.5);
        }
    }
    cairo_set_font_size(cr, 13);
    if (xlabel) text_at(cr, 0.5 * (a->px0 + a->px1), a->py1 + 22, xlabel, 0.5, 0);
    if (ylabel) {
        cairo_save(cr);
        cairo_translate(cr, a->px0 - 48, 0.5 * (a->py0 + a->py1));
        cairo_rotate(cr, -M_PI / 2);
        text_at(cr, 0, 0, ylabel, 0.5, 0.5);
        cairo_restore(cr);
    }
}

/* A white W x H page with a bold title (font size, baseline offset), ready for normal text;
 * NULL with the message in err when cairo or the image cannot be had. */
static cairo_t *page(int W, int H, const char *title, double size, double ty, cairo_surface_t **sf, char *err,
                     size_t errlen) {
    cairo_t *cr;
    if (plot_page_open(W, H, sf, &cr, err, errlen)) return NULL;
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
    cairo_set_font_size(cr, size);
    cairo_set_source_rgb(cr, 0, 0, 0);
    if (title) text_at(cr, W / 2.0, ty, title, 0.5, 0);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    return cr;
}

enum { P_SLIP, P_SPEED, P_FREQ, P_WAVE };

static const double *panel_values(const plot_sweep_series *s, int which) {
    switch (which) {
    case P_SLIP: return s->slip;
    case P_SPEED: return s->speed;
    case P_FREQ: return s->freq;
    default: return s->wavelength;
    }
}

/* Formula value for point j of a series in panel `which` (slip or speed), NaN when unknown. */
static double series_formula(const plot_sweep_series *s, int j, int which) {
    if (!s->analytic_slip) return NAN;
    double a = s->analytic_slip[j];
    if (which == P_SLIP) return a;
    return s->wave_speed ? a * s->wave_speed[j] : NAN;
}

static int ref_ok(const plot_gait_ref *r) {
    return r && r->K[0] > 0 && r->K[1] > 0 && isfinite(r->K[0]) && isfinite(r->K[1]);
}

static void dashed(cairo_t *cr, int on) {
    static const double dd[2] = {8, 5};
    if (on) cairo_set_dash(cr, dd, 2, 0);
    else cairo_set_dash(cr, NULL, 0, 0);
}

/* One panel of the sweep figure in the pixel box (x0, y0, x1, y1). */
static void sweep_panel(cairo_t *cr, double bx0, double by0, double bx1, double by1, int which,
                        const plot_sweep_series *s, int ns, double kmin, double kmax, double psi0,
                        double wave_speed_um_s, const plot_gait_ref *ref) {
    int smooth = isfinite(psi0) && (which == P_SLIP || (which == P_SPEED && isfinite(wave_speed_um_s)));
    int perrun = 0, haveref = (which == P_FREQ || which == P_WAVE) && ref_ok(ref);
    double lo = 0, hi = 0;
    for (int i = 0; i < ns; i++) {
        const double *v = panel_values(&s[i], which);
        for (int j = 0; v && j < s[i].n; j++) {
            if (!(s[i].K[j] > 0) || !isfinite(s[i].K[j])) continue;
            if (isfinite(v[j])) lo = fmin(lo, v[j]), hi = fmax(hi, v[j]);
            double fv = which <= P_SPEED ? series_formula(&s[i], j, which) : NAN;
            if (isfinite(fv)) perrun = 1, lo = fmin(lo, fv), hi = fmax(hi, fv);
        }
    }
    if (perrun) smooth = 0; /* each run's own amplitude: the formula per point */
    if (smooth) {
        double a = sim_analytic_slip(psi0, kmax);
        hi = fmax(hi, which == P_SLIP ? a : a * wave_speed_um_s);
    }
    if (haveref)
        for (int e = 0; e < 2; e++) hi = fmax(hi, which == P_FREQ ? ref->freq_hz[e] : ref->wavelength_L[e]);
    if (hi <= lo) hi = lo + 1;
    axes a = {bx0, bx1, by0, by1, log10(kmin) - 0.05, log10(kmax) + 0.05, lo - 0.05 * (hi - lo),
              hi + 0.08 * (hi - lo), 0};
    static const char *const ylab[4] = {"slip U/c (1 = no slip)", "mean speed (um/s)", "undulation frequency (Hz)",
                                        "wavelength along the body (L)"};
    draw_axes(cr, &a, "drag ratio K", ylab[which], 1);
    cairo_save(cr);
    cairo_rectangle(cr, a.px0, a.py0, a.px1 - a.px0, a.py1 - a.py0);
    cairo_clip(cr);
    cairo_set_line_width(cr, 2);
    if (smooth) {
        cairo_set_source_rgb(cr, 0, 0, 0);
        dashed(cr, 1);
        for (int q = 0; q <= 200; q++) {
            double lk = a.x0 + (a.x1 - a.x0) * q / 200.0;
            double v = sim_analytic_slip(psi0, pow(10.0, lk)) * (which == P_SLIP ? 1.0 : wave_speed_um_s);
            if (q == 0) cairo_move_to(cr, ax_x(&a, lk), ax_y(&a, v));
            else cairo_line_to(cr, ax_x(&a, lk), ax_y(&a, v));
        }
        cairo_stroke(cr);
        dashed(cr, 0);
    }
    if (haveref) { /* the reference's two ends, joined */
        cairo_set_source_rgb(cr, 0.35, 0.35, 0.35);
        double x[2], y[2];
        for (int e = 0; e < 2; e++) {
            x[e] = ax_x(&a, log10(ref->K[e]));
            y[e] = ax_y(&a, which == P_FREQ ? ref->freq_hz[e] : ref->wavelength_L[e]);
        }
        dashed(cr, 1);
        cairo_move_to(cr, x[0], y[0]);
        cairo_line_to(cr, x[1], y[1]);
        cairo_stroke(cr);
        dashed(cr, 0);
        for (int e = 0; e < 2; e++) {
            cairo_rectangle(cr, x[e] - 5, y[e] - 5, 10, 10);
            cairo_fill(cr);
        }
    }
    for (int i = 0; i < ns; i++) {
        const double *c = k_colours[i % 6];
        const double *v = panel_values(&s[i], which);
        if (!v) continue;
        for (int pass = 0; pass < (perrun ? 2 : 1); pass++) { /* pass 1: the formula per run */
            cairo_set_source_rgb(cr, c[0], c[1], c[2]);
            cairo_set_line_width(cr, pass ? 1.2 : 1.5);
            dashed(cr, pass);
            int pen = 0;
            for (int j = 0; j < s[i].n; j++) {
                double val = pass ? series_formula(&s[i], j, which) : v[j];
                if (!(s[i].K[j] > 0) || !isfinite(val)) {
                    pen = 0;
                    continue;
                }
                double x = ax_x(&a, log10(s[i].K[j])), y = ax_y(&a, val);
                if (pen) cairo_line_to(cr, x, y);
                else cairo_move_to(cr, x, y);
                pen = 1;
            }
            cairo_stroke(cr);
            dashed(cr, 0);
            for (int j = 0; j < s[i].n; j++) {
                double val = pass ? series_formula(&s[i], j, which) : v[j];
                if (!(s[i].K[j] > 0) || !isfinite(val)) continue;
                cairo_new_sub_path(cr);
                cairo_arc(cr, ax_x(&a, log10(s[i].K[j])), ax_y(&a, val), pass ? 3 : 4, 0, 2 * M_PI);
                if (pass) cairo_stroke(cr);
                else cairo_fill(cr);
            }
        }
    }
    cairo_restore(cr);
    /* legend: bottom right where the curves rise (slip, speed), top right where they fall */
    cairo_set_font_size(cr, 12);
    int extra = (smooth || perrun) ? 1 : haveref ? 2 : 0;
    double ly = which <= P_SPEED ? a.py1 - 18.0 * (ns + extra) - 6 : a.py0 + 16;
    double lx = a.px1 - 390;
    for (int i = 0; i < ns + extra; i++) {
        char buf[200];
        const char *lab = buf;
        int dash = 0, grey = 0;
        if (i < ns) {
            lab = s[i].label ? s[i].label : "simulation";
            const double *c = k_colours[i % 6];
            cairo_set_source_rgb(cr, c[0], c[1], c[2]);
        } else if (smooth || perrun) {
            if (smooth) snprintf(buf, sizeof buf, "travelling sinusoid, psi0 = %.2f rad", psi0);
            else snprintf(buf, sizeof buf, "travelling sinusoid at each run's psi0 (open)");
            cairo_set_source_rgb(cr, 0, 0, 0);
            dash = 1;
        } else if (i == ns) {
            lab = ref->label ? ref->label : "reference";
            grey = dash = 1;
        } else {
            snprintf(buf, sizeof buf, "  (ends placed at K = %.3g and %.3g)", ref->K[0], ref->K[1]);
            grey = 1;
        }
        if (grey) cairo_set_source_rgb(cr, 0.35, 0.35, 0.35);
        if (i < ns || dash) {
            cairo_set_line_width(cr, 2);
            dashed(cr, dash);
            cairo_move_to(cr, lx, ly);
            cairo_line_to(cr, lx + 30, ly);
            cairo_stroke(cr);
            dashed(cr, 0);
        }
        cairo_set_source_rgb(cr, 0, 0, 0);
        text_at(cr, lx + 38, ly, lab, 0, 0.5);
        ly += 18;
    }
}

int plot_sweep_png(const plot_sweep_series *s, int ns, double psi0, double wave_speed_um_s, int gait,
                   const plot_gait_ref *ref, const char *title, FILE *f, char *err, size_t errlen) {
    const int W = gait ? 1500 : 800, H = 900;
    double kmin = INFINITY, kmax = -INFINITY;
    for (int i = 0; i < ns; i++)
        for (int j = 0; j < s[i].n; j++) {
            double K = s[i].K[j];
            if (!(K > 0) || !isfinite(K)) continue;
            kmin = fmin(kmin, K);
            kmax = fmax(kmax, K);
        }
    if (!isfinite(kmin)) kmin = 1, kmax = 1000;
    if (gait && ref_ok(ref)) /* show the reference whole */
        for (int e = 0; e < 2; e++) kmin = fmin(kmin, ref->K[e]), kmax = fmax(kmax, ref->K[e]);
    if (kmax <= kmin * 1.01) kmin /= 2, kmax *= 2;
    cairo_surface_t *sf;
    cairo_t *cr = page(W, H, title, 16, 14, &sf, err, errlen);
    if (!cr) return -1;
    for (int p = 0; p < (gait ? 4 : 2); p++) {
        int col = p / 2, row = p % 2;
        double x0 = 90 + col * 750.0, x1 = gait ? x0 + 640 : W - 30.0;
        double y0 = row ? 500 : 60, y1 = row ? 860 : 420;
        sweep_panel(cr, x0, y0, x1, y1, p, s, ns, kmin, kmax, psi0, wave_speed_um_s, ref);
    }
    return plot_page_close(sf, cr, f, err, errlen);
}

/* a strain's label: "strain (n, u unbounded, d diverged)" */
static void strain_label(const plot_strain_bar *b, char *lab, size_t n) {
    int o = snprintf(lab, n, "%s (%d", b->strain ? b->strain : "?", b->n);
    if (b->nunbounded > 0 && o < (int)n) o += snprintf(lab + o, n - (size_t)o, ", %d unbounded", b->nunbounded);
    if (b->ndiverged > 0 && o < (int)n) o += snprintf(lab + o, n - (size_t)o, ", %d diverged", b->ndiverged);
    if (o < (int)n) snprintf(lab + o, n - (size_t)o, ")");
}

int plot_strains_png(const plot_strain_bar *b, int nb, const char *title, FILE *f, char *err,
                     size_t errlen) {
    int W = 120 + 28 * (nb > 8 ? nb : 8);
    double bottom = 60; /* below the axes: the rotated labels' height */
    {
        cairo_surface_t *m;
        cairo_t *mc;
        if (plot_page_open(1, 1, &m, &mc, err, errlen)) return -1;
        cairo_text_extents_t e;
        if (title) { /* never narrower than the title */
            cairo_select_font_face(mc, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
            cairo_set_font_size(mc, 15);
            cairo_text_extents(mc, title, &e);
            if (e.x_advance + 40 > W) W = (int)ceil(e.x_advance + 40);
        }
        cairo_select_font_face(mc, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
        cairo_set_font_size(mc, 11);
        for (int i = 0; i < nb; i++) {
            char lab[200];
            strain_label(&b[i], lab, sizeof lab);
            cairo_text_extents(mc, lab, &e);
            bottom = fmax(bottom, e.x_advance * sin(M_PI / 2.5) + 30);
        }
        plot_page_free(m, mc);
    }
    if (bottom > 400) bottom = 400;
    const int H = 390 + (int)ceil(bottom);
    if (W > 6000) W = 6000;
    double lo = INFINITY, hi = -INFINITY;
    for (int i = 0; i < nb; i++) {
        double v[5] = {b[i].q25, b[i].median, b[i].q75, b[i].ci_lo, b[i].ci_hi};
        for (int k = 0; k < 5; k++)
            if (v[k] > 0 && isfinite(v[k])) lo = fmin(lo, v[k]), hi = fmax(hi, v[k]);
    }
    if (!isfinite(lo)) lo = 1, hi = 100;
    double l0 = floor(log10(lo) - 0.05), l1 = ceil(log10(hi) + 0.05);
    if (l1 <= l0) l1 = l0 + 1;
    cairo_surface_t *sf;
    cairo_t *cr = page(W, H, title, 15, 12, &sf, err, errlen);
    if (!cr) return -1;
    axes a = {80, W - 20.0, 50, H - bottom, -0.5, nb - 0.5, l0, l1, 1};
    if (nb == 0) a.x1 = 0.5;
    draw_axes(cr, &a, NULL, "fitted drag ratio K", 0);
    for (int i = 0; i < nb; i++) {
        double x = a.px0 + (i + 0.5) / (a.x1 - a.x0) * (a.px1 - a.px0);
        if (b[i].q25 > 0 && b[i].q75 > 0 && isfinite(b[i].q25) && isfinite(b[i].q75)) {
            cairo_set_source_rgb(cr, 0.55, 0.70, 0.90);
            double y0 = ax_y(&a, b[i].q75), y1 = ax_y(&a, b[i].q25);
            cairo_rectangle(cr, x - 8, y0, 16, fmax(y1 - y0, 1.5));
            cairo_fill(cr);
        }
        if (b[i].median > 0 && isfinite(b[i].median)) {
            cairo_set_source_rgb(cr, 0.8, 0.1, 0.1);
            cairo_arc(cr, x, ax_y(&a, b[i].median), 4, 0, 2 * M_PI);
            cairo_fill(cr);
        } else if (b[i].n > 0 && b[i].ndiverged == b[i].n) { /* all diverged: K beyond the axis */
            cairo_set_source_rgb(cr, 0.8, 0.1, 0.1);
            cairo_set_line_width(cr, 2);
            cairo_move_to(cr, x - 6, a.py0 + 12);
            cairo_line_to(cr, x, a.py0 + 2);
            cairo_line_to(cr, x + 6, a.py0 + 12);
            cairo_close_path(cr);
            cairo_stroke(cr);
        }
        if (!isnan(b[i].ci_hi) && !isnan(b[i].ci_lo)) { /* the median 95 % interval, beside the bar */
            double ylo = b[i].ci_lo > 0 ? ax_y(&a, fmax(b[i].ci_lo, pow(10, l0))) : a.py1;
            double yhi = isfinite(b[i].ci_hi) ? ax_y(&a, fmin(b[i].ci_hi, pow(10, l1))) : a.py0;
            cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
            cairo_set_line_width(cr, 1.5);
            cairo_move_to(cr, x + 11, ylo);
            cairo_line_to(cr, x + 11, yhi);
            cairo_stroke(cr);
            if (!isfinite(b[i].ci_hi)) { /* no upper bound: an arrow */
                cairo_move_to(cr, x + 8, yhi + 6);
                cairo_line_to(cr, x + 11, yhi);
                cairo_line_to(cr, x + 14, yhi + 6);
                cairo_stroke(cr);
            }
        }
        cairo_set_source_rgb(cr, 0, 0, 0);
        cairo_set_font_size(cr, 11);
        cairo_save(cr);
        cairo_translate(cr, x, a.py1 + 6);
        cairo_rotate(cr, M_PI / 2.5);
        char lab[200];
        strain_label(&b[i], lab, sizeof lab);
        cairo_move_to(cr, 0, 4);
        cairo_show_text(cr, lab);
        cairo_restore(cr);
    }
    return plot_page_close(sf, cr, f, err, errlen);
}

int plot_window_png(const plot_window_point *p, int n, const char *title, FILE *f, char *err, size_t errlen) {
    const int W = 800, H = 480;
    double lo = INFINITY, hi = -INFINITY, t0 = INFINITY, t1 = -INFINITY;
    for (int i = 0; i < n; i++) {
        double v[3] = {p[i].K, p[i].lo, p[i].hi};
        for (int k = 0; k < 3; k++)
            if (v[k] > 0 && isfinite(v[k])) lo = fmin(lo, v[k]), hi = fmax(hi, v[k]);
        if (isfinite(p[i].t_s)) t0 = fmin(t0, p[i].t_s), t1 = fmax(t1, p[i].t_s);
    }
    if (!isfinite(lo)) lo = 1, hi = 100;
    if (!isfinite(t0)) t0 = 0, t1 = 1;
    if (t1 <= t0) t1 = t0 + 1;
    double l0 = floor(log10(lo) - 0.05), l1 = ceil(log10(hi) + 0.05);
    if (l1 <= l0) l1 = l0 + 1;
    const double pad = 0.04 * (t1 - t0);
    cairo_surface_t *sf;
    cairo_t *cr = page(W, H, title, 15, 12, &sf, err, errlen);
    if (!cr) return -1;
    axes a = {80, W - 20.0, 50, H - 60.0, t0 - pad, t1 + pad, l0, l1, 1};
    draw_axes(cr, &a, "time (window middle), s", "drag ratio K", 0);
    for (int i = 0; i < n; i++) {
        double x = ax_x(&a, p[i].t_s);
        if (!isnan(p[i].lo) && !isnan(p[i].hi)) {
            double ylo = p[i].lo > 0 ? ax_y(&a, fmax(p[i].lo, pow(10, l0))) : a.py1;
            double yhi = isfinite(p[i].hi) ? ax_y(&a, fmin(p[i].hi, pow(10, l1))) : a.py0;
            cairo_set_source_rgb(cr, 0.25, 0.25, 0.25);
            cairo_set_line_width(cr, 1.5);
            cairo_move_to(cr, x, ylo);
            cairo_line_to(cr, x, yhi);
            cairo_stroke(cr);
            if (!isfinite(p[i].hi)) {
                cairo_move_to(cr, x - 3, yhi + 6);
                cairo_line_to(cr, x, yhi);
                cairo_line_to(cr, x + 3, yhi + 6);
                cairo_stroke(cr);
            }
        }
        if (p[i].K > 0 && isfinite(p[i].K)) {
            cairo_set_source_rgb(cr, 0.8, 0.1, 0.1);
            cairo_arc(cr, x, ax_y(&a, fmin(fmax(p[i].K, pow(10, l0)), pow(10, l1))), 4, 0, 2 * M_PI);
            if (p[i].resolved) cairo_fill(cr);
            else {
                cairo_set_line_width(cr, 1.5);
                cairo_stroke(cr);
            }
        }
    }
    return plot_page_close(sf, cr, f, err, errlen);
}

int plot_distances_png(const plot_dist_point *p, int n, const char *title, FILE *f, char *err,
                       size_t errlen) {
    const int W = 800, H = 560;
    const double kcap = 1e4; /* diverged fits (K >= 1e4) are drawn at the right edge */
    double kmin = INFINITY, kmax = -INFINITY, lo = INFINITY, hi = -INFINITY;
    for (int i = 0; i < n; i++) {
        double K = p[i].diverged ? kcap : fmin(p[i].K, kcap);
        if (!(K > 0) || !isfinite(K)) continue;
        kmin = fmin(kmin, K), kmax = fmax(kmax, K);
        double r[2] = {p[i].r_k7, p[i].r_noslip};
        for (int k = 0; k < 2; k++)
            if (isfinite(r[k])) lo = fmin(lo, r[k]), hi = fmax(hi, r[k]);
    }
    if (!isfinite(kmin)) kmin = 1, kmax = 100;
    if (!isfinite(lo)) lo = 0.5, hi = 1.5;
    lo = fmin(lo, 1.0), hi = fmax(hi, 1.0);
    if (hi - lo < 0.1) lo -= 0.05, hi += 0.05;
    cairo_surface_t *sf;
    cairo_t *cr = page(W, H, title, 16, 14, &sf, err, errlen);
    if (!cr) return -1;
    axes a = {90, W - 30.0, 50, H - 60.0, floor(log10(kmin)) - 0.05, ceil(log10(kmax) + 1e-9) + 0.05,
              lo - 0.06 * (hi - lo), hi + 0.12 * (hi - lo), 0};
    draw_axes(cr, &a, "best-fit drag ratio K (diverged: right edge)", "distance / distance at best fit", 1);
    cairo_save(cr);
    cairo_rectangle(cr, a.px0, a.py0, a.px1 - a.px0, a.py1 - a.py0);
    cairo_clip(cr);
    double dd[2] = {8, 5};
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1.5);
    cairo_set_dash(cr, dd, 2, 0);
    cairo_move_to(cr, a.px0, ax_y(&a, 1.0));
    cairo_line_to(cr, a.px1, ax_y(&a, 1.0));
    cairo_stroke(cr);
    cairo_set_dash(cr, NULL, 0, 0);
    for (int s = 0; s < 2; s++) {
        const double *c = k_colours[s];
        cairo_set_source_rgb(cr, c[0], c[1], c[2]);
        for (int i = 0; i < n; i++) {
            double K = p[i].diverged ? kcap : fmin(p[i].K, kcap), r = s == 0 ? p[i].r_k7 : p[i].r_noslip;
            if (!(K > 0) || !isfinite(K) || !isfinite(r)) continue;
            cairo_new_sub_path(cr);
            cairo_arc(cr, ax_x(&a, log10(K)), ax_y(&a, r), 4, 0, 2 * M_PI);
            if (p[i].diverged) {
                cairo_set_line_width(cr, 1.5);
                cairo_stroke(cr);
            } else {
                cairo_fill(cr);
            }
        }
    }
    cairo_restore(cr);
    cairo_set_font_size(cr, 12);
    const char *lab[2] = {"K = 7", "no slip"};
    for (int s = 0; s < 2; s++) {
        double ly = a.py0 + 16 + 18 * s;
        const double *c = k_colours[s];
        cairo_set_source_rgb(cr, c[0], c[1], c[2]);
        cairo_arc(cr, a.px1 - 120, ly, 4, 0, 2 * M_PI);
        cairo_fill(cr);
        cairo_set_source_rgb(cr, 0, 0, 0);
        text_at(cr, a.px1 - 110, ly, lab[s], 0, 0.5);
    }
    return plot_page_close(sf, cr, f, err, errlen);
}

/* ---- gait against viscosity (gait-sweep.scene) ------------------------------------------- */

int plot_gait_png(const plot_gait_point *sim, int n, const plot_gait_point *ref, int nref,
                  const char *ref_label, double band, const char *title, FILE *f, char *err,
                  size_t errlen) {
    const int W = 1200, H = 460;
    cairo_surface_t *sf;
    cairo_t *cr = page(W, H, title, 15, 12, &sf, err, errlen);
    if (!cr) return -1;
    double lo = INFINITY, hi = -INFINITY;
    for (int i = 0; i < n; i++)
        if (sim[i].mu_mPa_s > 0) { lo = fmin(lo, log10(sim[i].mu_mPa_s)); hi = fmax(hi, log10(sim[i].mu_mPa_s)); }
    for (int i = 0; i < nref; i++)
        if (ref[i].mu_mPa_s > 0) { lo = fmin(lo, log10(ref[i].mu_mPa_s)); hi = fmax(hi, log10(ref[i].mu_mPa_s)); }
    if (!(hi >= lo)) { lo = 0; hi = 1; }
    lo = floor(lo - 0.2);
    hi = ceil(hi + 0.2);
    const char *ylab[3] = {"frequency (Hz)", "wavelength (body lengths)", "curvature amplitude (1/L)"};
    for (int p = 0; p < 3; p++) {
        double ymax = 0;
        for (int i = 0; i < n; i++) {
            double v = p == 0 ? sim[i].freq_hz : p == 1 ? sim[i].wavelength_L : sim[i].curvature_per_L;
            if (isfinite(v)) ymax = fmax(ymax, v);
        }
        for (int i = 0; i < nref; i++) {
            double v = p == 0 ? ref[i].freq_hz : p == 1 ? ref[i].wavelength_L : ref[i].curvature_per_L;
            if (isfinite(v)) ymax = fmax(ymax, v * (1 + band));
        }
        if (!(ymax > 0)) ymax = 1;
        axes a = {70 + p * 390.0, 70 + p * 390.0 + 300, 50, H - 90.0, lo, hi, 0, ymax * 1.1, 0};
        draw_axes(cr, &a, "viscosity (mPa s)", ylab[p], 1);
        /* the reference points with their +-band */
        cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
        for (int i = 0; i < nref; i++) {
            double v = p == 0 ? ref[i].freq_hz : p == 1 ? ref[i].wavelength_L : ref[i].curvature_per_L;
            if (!isfinite(v) || !(ref[i].mu_mPa_s > 0)) continue;
            double x = ax_x(&a, log10(ref[i].mu_mPa_s));
            cairo_set_line_width(cr, 1);
            cairo_move_to(cr, x, ax_y(&a, v * (1 - band)));
            cairo_line_to(cr, x, ax_y(&a, v * (1 + band)));
            cairo_stroke(cr);
            cairo_rectangle(cr, x - 4, ax_y(&a, v) - 4, 8, 8);
            cairo_stroke(cr);
        }
        /* the simulation */
        cairo_set_source_rgb(cr, k_colours[0][0], k_colours[0][1], k_colours[0][2]);
        cairo_set_line_width(cr, 2);
        int pen = 0;
        for (int i = 0; i < n; i++) {
            double v = p == 0 ? sim[i].freq_hz : p == 1 ? sim[i].wavelength_L : sim[i].curvature_per_L;
            if (!isfinite(v) || !(sim[i].mu_mPa_s > 0)) { pen = 0; continue; }
            double x = ax_x(&a, log10(sim[i].mu_mPa_s)), y = ax_y(&a, v);
            if (pen) cairo_line_to(cr, x, y);
            else cairo_move_to(cr, x, y);
            pen = 1;
        }
        cairo_stroke(cr);
        for (int i = 0; i < n; i++) {
            double v = p == 0 ? sim[i].freq_hz : p == 1 ? sim[i].wavelength_L : sim[i].curvature_per_L;
            if (!isfinite(v) || !(sim[i].mu_mPa_s > 0)) continue;
            cairo_arc(cr, ax_x(&a, log10(sim[i].mu_mPa_s)), ax_y(&a, v), 3.5, 0, 2 * M_PI);
            cairo_fill(cr);
        }
    }
    /* legend */
    cairo_set_font_size(cr, 13);
    cairo_set_source_rgb(cr, k_colours[0][0], k_colours[0][1], k_colours[0][2]);
    cairo_arc(cr, 80, H - 30, 3.5, 0, 2 * M_PI);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text_at(cr, 92, H - 30, "simulation", 0, 0.5);
    cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
    cairo_rectangle(cr, 246, H - 34, 8, 8);
    cairo_stroke(cr);
    char buf[300];
    snprintf(buf, sizeof buf, "%s (bars: +-%.0f %%)", ref_label ? ref_label : "reference", 100 * band);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text_at(cr, 262, H - 30, buf, 0, 0.5);
    return plot_page_close(sf, cr, f, err, errlen);
}
