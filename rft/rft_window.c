/* rft_window.c — the drag ratio K in sliding windows of a recording (rft.h, "K in sliding
 * windows"), for recordings whose behaviour changes: each window is a track of its own (the
 * segments clipped to it, no copies), fitted by the reference objective (Brent, with its
 * interval) or by the robust estimator, whose interval and "cannot tell" apply per window. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "rft/rft.h"

rft_window_def rft_window_default_def(void) {
    rft_window_def d;
    d.window_s = 20.0;
    d.step_s = 0.0;
    d.robust = 0;
    d.fit = rft_fit_default_def();
    d.robust_def = rft_robust_default_def();
    d.interval = rft_interval_default_def();
    return d;
}

/* the part of track tr on grid frames [g0, g1): segments clipped, pointing into tr's storage */
static int clip(const rft_track *tr, int g0, int g1, rft_track *w, rft_segment *segs) {
    *w = *tr;
    w->seg = segs;
    w->nseg = 0;
    w->nfilled = 0;
    const size_t P = (size_t)tr->npts;
    for (int s = 0; s < tr->nseg; s++) {
        const rft_segment *sg = &tr->seg[s];
        int a = sg->first > g0 ? sg->first : g0, b = sg->first + sg->nframes < g1 ? sg->first + sg->nframes : g1;
        if (b - a < 2) continue;
        rft_segment *o = &segs[w->nseg++];
        const int off = a - sg->first;
        o->nframes = b - a;
        o->first = a;
        o->t = sg->t + off;
        o->X = sg->X + (size_t)off * P;
        o->Y = sg->Y + (size_t)off * P;
        o->filled = sg->filled ? sg->filled + off : NULL;
        for (int f = 0; o->filled && f < o->nframes; f++) w->nfilled += o->filled[f];
    }
    return w->nseg;
}

int rft_fit_windows(const rft_track *tr, const rft_window_def *def, rft_window_row **rows, int *nrows, char *err,
                    size_t errlen) {
    rft_window_def dd = rft_window_default_def();
    if (!def) def = &dd;
    *rows = NULL;
    *nrows = 0;
    if (!tr || tr->nseg < 1 || !(tr->dt_s > 0))
        return wc_fail(WC_EARG, err, errlen, "nothing to fit: no segment of at least 2 frames");
    if (!(def->window_s > 0) || !(def->step_s >= 0) || !isfinite(def->window_s))
        return wc_fail(WC_EARG, err, errlen, "window %g s, step %g s: expected a window > 0 and a step >= 0",
                       def->window_s, def->step_s);
    const int W = (int)floor(def->window_s / tr->dt_s + 0.5);
    const int S = def->step_s > 0 ? (int)floor(def->step_s / tr->dt_s + 0.5) : (W / 2 > 0 ? W / 2 : 1);
    const int G = tr->nframes_grid;
    if (W < 2) return wc_fail(WC_EARG, err, errlen, "window %g s is shorter than two frames", def->window_s);
    if (W > G)
        return wc_fail(WC_EARG, err, errlen, "window %g s is longer than the recording (%.4g s)", def->window_s,
                       G * tr->dt_s);
    const int n = (G - W) / (S > 0 ? S : 1) + 1;
    rft_window_row *r = calloc((size_t)n, sizeof *r);
    rft_segment *segs = malloc(sizeof(rft_segment) * (size_t)tr->nseg);
    rft_lin *lin = calloc((size_t)tr->nseg, sizeof(rft_lin));
    if (!r || !segs || !lin) {
        free(r);
        free(segs);
        free(lin);
        return WC_ENOMEM;
    }
    int rc = WC_OK;
    for (int i = 0; i < n && rc == WC_OK; i++) {
        const int g0 = i * S, g1 = g0 + W;
        rft_window_row *o = &r[i];
        o->t0_s = g0 * tr->dt_s;
        o->t1_s = g1 * tr->dt_s;
        o->K = o->estimate = o->lo = o->hi = NAN;
        rft_track w;
        if (clip(tr, g0, g1, &w, segs) < 1) continue; /* a gap: nothing measured in this window */
        for (int s = 0; s < w.nseg; s++) o->frames += w.seg[s].nframes;
        if (def->robust) {
            rft_fit_result fr;
            rft_robust_info inf;
            rft_robust_def rd = def->robust_def;
            rd.interval = def->interval;
            int e = rft_fit_linear_robust_ex(&w, &rd, &def->fit, &fr, &inf);
            if (e == WC_ENOMEM) rc = e;
            if (e != WC_OK) continue; /* too short a window: no estimate */
            o->K = fr.value;
            o->estimate = inf.estimate;
            o->lo = fr.lo;
            o->hi = fr.hi;
            o->diverged = fr.diverged;
            o->resolved = fr.resolved;
        } else {
            int nl = 0;
            for (int s = 0; s < w.nseg && rc == WC_OK; s++) {
                int e = rft_linear_prepare_skel(w.seg[s].X, w.seg[s].Y, w.seg[s].nframes, w.npts, 0, &lin[nl]);
                if (e == WC_OK) nl++;
                else rc = wc_fail(e, err, errlen, "window %.4g-%.4g s: degenerate skeleton", o->t0_s, o->t1_s);
            }
            if (rc == WC_OK && nl > 0) {
                rft_fit_result fr;
                rc = rft_fit_linear(lin, nl, &def->fit, &fr);
                if (rc == WC_OK) {
                    rft_interval iv = {0};
                    int block = rft_interval_block(&w, &def->interval, NULL);
                    rc = rft_fit_linear_interval(lin, nl, &def->fit, &fr, block, &def->interval, &iv);
                    o->estimate = fr.value;
                    o->diverged = fr.diverged;
                    if (iv.computed) {
                        o->lo = iv.lo;
                        o->hi = iv.hi;
                    }
                    o->K = fr.diverged ? NAN : fr.value;
                    o->resolved = !fr.diverged && iv.computed && iv.lo_bounded && iv.hi_bounded;
                }
            }
            for (int s = 0; s < nl; s++) rft_linear_free(&lin[s]);
        }
    }
    free(segs);
    free(lin);
    if (rc != WC_OK) {
        free(r);
        return rc;
    }
    *rows = r;
    *nrows = n;
    return WC_OK;
}
