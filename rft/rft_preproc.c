/* rft_preproc.c — skeleton preprocessing exactly as Crawl_Model's preprocSkel.m: drop leading and
 * trailing frames without a skeleton, resample each skeleton uniformly in arclength (PCHIP),
 * normalise by the mean length, fill missing frames by linear interpolation in time.
 * Extension over the reference: runs of missing frames longer than max_gap_s split the recording
 * into segments instead of being bridged. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rft/rft.h"

rft_preproc_def rft_preproc_default_def(void) {
    rft_preproc_def d;
    d.npts = RFT_NPTS;
    d.max_gap_s = 1.0;
    d.length_um = NAN;
    d.min_frames = 2;
    d.limit_frames = RFT_DEFAULT_LIMIT_FRAMES;
    d.limit_bytes = 0;
    return d;
}

static double sgn(double v) { return (v > 0) - (v < 0); }

/* Shape-preserving PCHIP slopes (Fritsch-Carlson / SLATEC PCHIM, as MATLAB and Octave) of one
 * coordinate, given the knot spacings h and the chord slopes del. */
static void pchip_slopes(const double *h, const double *del, int n, double *d) {
    if (n == 2) {
        d[0] = d[1] = del[0];
        return;
    }
    for (int k = 1; k < n - 1; k++) {
        double d1 = del[k - 1], d2 = del[k];
        if (sgn(d1) * sgn(d2) > 0) {
            /* weighted harmonic mean 1/(w1/d1 + w2/d2), w1 = (h1 + 2 h2)/(3 hs), w2 = (2 h1 + h2)/(3 hs) */
            double h1 = h[k - 1], h2 = h[k];
            d[k] = 3.0 * (h1 + h2) * d1 * d2 / ((h1 + 2.0 * h2) * d2 + (2.0 * h1 + h2) * d1);
        } else {
            d[k] = 0.0;
        }
    }
    /* ends: three-point formula, shape preserving */
    {
        double h1 = h[0], h2 = h[1], e1 = del[0], e2 = del[1];
        double v = ((2.0 * h1 + h2) * e1 - h1 * e2) / (h1 + h2);
        if (sgn(v) != sgn(e1)) v = 0.0;
        else if (sgn(e1) != sgn(e2) && fabs(v) > fabs(3.0 * e1)) v = 3.0 * e1;
        d[0] = v;
    }
    {
        double h1 = h[n - 2], h2 = h[n - 3], e1 = del[n - 2], e2 = del[n - 3];
        double v = ((2.0 * h1 + h2) * e1 - h1 * e2) / (h1 + h2);
        if (sgn(v) != sgn(e1)) v = 0.0;
        else if (sgn(e1) != sgn(e2) && fabs(v) > fabs(3.0 * e1)) v = 3.0 * e1;
        d[n - 1] = v;
    }
}

/* Evaluate the PCHIP interpolants of (t, x) and (t, y) at the m sorted points ti.
 * w has room for 6*n doubles. */
static void pchip_eval2(const double *t, const double *x, const double *y, int n, const double *ti,
                        int m, double *xo, double *yo, double *w) {
    double *h = w, *rh = w + n, *delx = w + 2 * n, *dely = w + 3 * n, *dx = w + 4 * n, *dy = w + 5 * n;
    for (int k = 0; k < n - 1; k++) {
        h[k] = t[k + 1] - t[k];
        rh[k] = 1.0 / h[k];
        delx[k] = (x[k + 1] - x[k]) * rh[k];
        dely[k] = (y[k + 1] - y[k]) * rh[k];
    }
    pchip_slopes(h, delx, n, dx);
    pchip_slopes(h, dely, n, dy);
    int k = 0;
    for (int j = 0; j < m; j++) {
        double s = ti[j];
        while (k < n - 2 && s >= t[k + 1]) k++;
        double r = rh[k], u = s - t[k];
        double c2x = (3.0 * delx[k] - 2.0 * dx[k] - dx[k + 1]) * r;
        double c3x = (dx[k] - 2.0 * delx[k] + dx[k + 1]) * r * r;
        double c2y = (3.0 * dely[k] - 2.0 * dy[k] - dy[k + 1]) * r;
        double c3y = (dy[k] - 2.0 * dely[k] + dy[k + 1]) * r * r;
        xo[j] = x[k] + u * (dx[k] + u * (c2x + u * c3x));
        yo[j] = y[k] + u * (dy[k] + u * (c2y + u * c3y));
    }
}

double rft_resample_pchip(const double *x, const double *y, int n, int stride, double *xo,
                          double *yo, int m) {
    if (n < 2 || m < 2) return -1.0;
    /* work: cumulative arclength, de-duplicated points, interpolation scratch, targets */
    double stackbuf[10 * 128];
    size_t need = 9 * (size_t)n + (size_t)m;
    double *buf = need <= 10 * 128 ? stackbuf : malloc(sizeof(double) * need);
    if (!buf) return -1.0;
    double *t = buf, *px = buf + n, *py = buf + 2 * n, *w = buf + 3 * n, *ti = buf + 9 * n;
    int k = 0;
    double acc = 0.0;
    for (int i = 0; i < n; i++) {
        double xi = x[(size_t)i * stride], yi = y[(size_t)i * stride];
        if (i > 0) {
            double ddx = xi - px[k - 1], ddy = yi - py[k - 1];
            double step = sqrt(ddx * ddx + ddy * ddy);
            /* a repeated point would make the interpolation grid non-distinct (MATLAB's
             * interp1 refuses it): skip it */
            if (step == 0.0) continue;
            acc += step;
        }
        t[k] = acc;
        px[k] = xi;
        py[k] = yi;
        k++;
    }
    double len = acc;
    if (k < 2 || !(len > 0.0)) {
        if (buf != stackbuf) free(buf);
        return -1.0;
    }
    /* already m points uniform in arclength (e.g. skeletons built from tangent angles): the
     * interpolant through the knots returns the knots, so copy them (differences from
     * evaluating it would be rounding only) */
    if (k == n && n == m) {
        double h0 = t[1] - t[0];
        int uniform = 1;
        for (int i = 1; i < k - 1 && uniform; i++) uniform = fabs((t[i + 1] - t[i]) - h0) <= 1e-12 * h0;
        if (uniform) {
            memcpy(xo, px, sizeof(double) * (size_t)m);
            memcpy(yo, py, sizeof(double) * (size_t)m);
            if (buf != stackbuf) free(buf);
            return len;
        }
    }
    /* linspace(t(1), t(end), m) as Octave: base + (0:m-1)*delta with the last value exact */
    double delta = (t[k - 1] - t[0]) / (m - 1);
    for (int j = 0; j < m; j++) ti[j] = t[0] + j * delta;
    ti[m - 1] = t[k - 1];
    pchip_eval2(t, px, py, k, ti, m, xo, yo, w);
    if (buf != stackbuf) free(buf);
    return len;
}

static int frame_ok(const double *x, const double *y, int npts) {
    for (int p = 0; p < npts; p++)
        if (!isfinite(x[p]) || !isfinite(y[p])) return 0;
    return 1;
}

void rft_track_free(rft_track *tr) {
    if (!tr) return;
    free(tr->seg);
    free(tr->store_x);
    free(tr->store_y);
    free(tr->store_t);
    free(tr->store_filled);
    memset(tr, 0, sizeof *tr);
}

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

#define ERR(...)                                               \
    do {                                                       \
        if (err && errlen) snprintf(err, errlen, __VA_ARGS__); \
    } while (0)

/* Length of a polyline as rft_resample_pchip measures it (the same sum in the same order), or
 * -1 when it has no length: for frames that are counted but not resampled. */
static double polyline_length(const double *x, const double *y, int n) {
    double acc = 0.0, lx = x[0], ly = y[0];
    for (int i = 1; i < n; i++) {
        double ddx = x[i] - lx, ddy = y[i] - ly;
        double step = sqrt(ddx * ddx + ddy * ddy);
        if (step == 0.0) continue; /* skipped, as a repeated point is there */
        acc += step;
        lx = x[i];
        ly = y[i];
    }
    return acc > 0.0 ? acc : -1.0;
}

/* Bytes the preprocessing grid needs per frame: X, Y at m points, t, filled flag. */
static double grid_frame_bytes(int m) { return 2.0 * sizeof(double) * m + sizeof(double) + 1.0; }

int rft_preprocess(const double *t, double fps, const double *x, const double *y, int nframes,
                   int npts_in, const rft_preproc_def *def, rft_track *out, char *err,
                   size_t errlen) {
    rft_preproc_def dd = rft_preproc_default_def();
    if (!def) def = &dd;
    memset(out, 0, sizeof *out);
    if (!x || !y || nframes < 1) {
        return wc_fail(WC_EARG, err, errlen, "no frames");
    }
    if (npts_in < 3) {
        return wc_fail(WC_EARG, err, errlen, "%d point%s per frame: a skeleton needs at least 3", npts_in, npts_in == 1 ? "" : "s");
    }
    const int m = def->npts;
    if (m < 3) {
        return wc_fail(WC_EARG, err, errlen, "resampling to %d points: need at least 3", m);
    }
    /* first and last frames with a skeleton */
    int f0 = -1, f1 = -1, ngood = 0;
    unsigned char *ok = malloc((size_t)nframes);
    if (!ok) return WC_ENOMEM;
    for (int f = 0; f < nframes; f++) {
        ok[f] = (unsigned char)frame_ok(x + (size_t)f * npts_in, y + (size_t)f * npts_in, npts_in);
        if (ok[f]) {
            if (f0 < 0) f0 = f;
            f1 = f;
            ngood++;
        }
    }
    if (ngood == 0) {
        free(ok);
        return wc_fail(WC_EVALUE, err, errlen, "no frame has a complete skeleton");
    }
    /* frame interval */
    double dt;
    if (t) {
        for (int f = f0; f <= f1; f++)
            if (!isfinite(t[f])) {
                free(ok);
                return wc_fail(WC_EVALUE, err, errlen, "frame %d: time is not finite", f);
            }
        int nd = 0;
        double *diffs = malloc(sizeof(double) * (size_t)(ngood > 1 ? ngood : 1));
        if (!diffs) {
            free(ok);
            return WC_ENOMEM;
        }
        int prev = -1;
        for (int f = f0; f <= f1; f++) {
            if (!ok[f]) continue;
            if (prev >= 0) {
                double d = t[f] - t[prev];
                if (!(d > 0)) {
                    free(diffs);
                    free(ok);
                    return wc_fail(WC_EVALUE, err, errlen, "frame %d: time %.9g s is not after the previous frame's %.9g s", f, t[f], t[prev]);
                }
                diffs[nd++] = (t[f] - t[prev]) / (f - prev);
            }
            prev = f;
        }
        if (fps > 0 && isfinite(fps)) dt = 1.0 / fps;
        else if (nd > 0) {
            qsort(diffs, (size_t)nd, sizeof(double), cmp_double);
            dt = diffs[nd / 2];
        } else dt = 1.0;
        free(diffs);
    } else {
        dt = (fps > 0 && isfinite(fps)) ? 1.0 / fps : 1.0;
    }
    if (!(dt > 0) || !isfinite(dt)) {
        ERR("frame interval %g s is not a positive number", dt);
        free(ok);
        return WC_EVALUE;
    }
    /* The good frames' slots on a uniform grid of step dt. Only the slots inside segments get
     * storage: a long gap splits the recording before anything is allocated for it (a 6-frame
     * file with a 1e5 s gap once asked for a 2.3 GB grid). */
    double tbase = t ? t[f0] : f0 * dt;
    int *gfr = malloc(sizeof(int) * (size_t)ngood); /* frame index of the k-th good frame */
    int *gsl = malloc(sizeof(int) * (size_t)ngood); /* its slot on the grid */
    if (!gfr || !gsl) {
        free(ok); free(gfr); free(gsl);
        return WC_ENOMEM;
    }
    int ng = 0;
    long last = -1;
    for (int f = f0; f <= f1; f++) {
        if (!ok[f]) continue;
        double gd = t ? nearbyint((t[f] - tbase) / dt) : (double)(f - f0);
        if (!(gd <= (double)(INT32_MAX / 2))) {
            ERR("frame %d: time %.9g s is too far from the first frame (%.3g frames of %.6g s)", f,
                t ? t[f] : f * dt, gd, dt);
            free(ok); free(gfr); free(gsl);
            return WC_EVALUE;
        }
        long g = (long)gd;
        if (g <= last) {
            ERR("frame %d: time %.9g s falls on the same %.6g s frame slot as an earlier frame", f,
                t ? t[f] : f * dt, dt);
            free(ok); free(gfr); free(gsl);
            return WC_EVALUE;
        }
        gfr[ng] = f;
        gsl[ng] = (int)g;
        ng++;
        last = g;
    }
    free(ok);
    const int ngrid = (int)last + 1;
    /* Segments: runs of good frames whose missing runs are short. Segment j holds good frames
     * [sk0[j], sk1[j]] (indices into gfr/gsl) and the grid slots between them. */
    int *sk0 = malloc(sizeof(int) * (size_t)ngood), *sk1 = malloc(sizeof(int) * (size_t)ngood);
    if (!sk0 || !sk1) {
        free(gfr); free(gsl); free(sk0); free(sk1);
        return WC_ENOMEM;
    }
    int nseg = 0, ndropped = 0;
    double total = 0; /* grid frames the kept segments hold */
    for (int k = 0; k < ng;) {
        int k1 = k;
        while (k1 + 1 < ng && (double)(gsl[k1 + 1] - gsl[k1]) * dt <= def->max_gap_s + 1e-9 * dt) k1++;
        int n = gsl[k1] - gsl[k] + 1;
        if (n < def->min_frames || n < 2) {
            ndropped += n;
        } else {
            sk0[nseg] = k;
            sk1[nseg] = k1;
            nseg++;
            total += n;
            /* missing frames between this segment and the next good frame */
            if (k1 + 1 < ng) ndropped += gsl[k1 + 1] - gsl[k1] - 1;
        }
        k = k1 + 1;
    }
    if (nseg == 0) {
        free(gfr); free(gsl); free(sk0); free(sk1);
        ERR("no stretch of at least %d consecutive frames with skeletons", def->min_frames < 2 ? 2 : def->min_frames);
        return WC_EVALUE;
    }
    /* limits, before the grid is allocated */
    double in_bytes = 2.0 * sizeof(double) * (double)nframes * npts_in;
    double budget = def->limit_bytes > 0 ? (double)def->limit_bytes : RFT_AUTO_LIMIT_BYTES(in_bytes);
    double need = total * grid_frame_bytes(m);
    if (def->limit_frames > 0 && total > (double)def->limit_frames) {
        ERR("%.0f frames on the %.6g s frame grid (%d with a skeleton) exceed the frame limit of %d", total, dt,
            ngood, def->limit_frames);
        free(gfr); free(gsl); free(sk0); free(sk1);
        return WC_ELIMIT;
    }
    if (need > budget || total > (double)INT32_MAX / m) {
        ERR("%.0f frames on the %.6g s frame grid (%d with a skeleton) need %.3g MB, over the memory limit of "
            "%.3g MB", total, dt, ngood, need / 1e6, budget / 1e6);
        free(gfr); free(gsl); free(sk0); free(sk1);
        return WC_ELIMIT;
    }
    const size_t T = (size_t)total;
    double *GX = malloc(sizeof(double) * T * m);
    double *GY = malloc(sizeof(double) * T * m);
    unsigned char *have = calloc(T, 1);
    double *gt = malloc(sizeof(double) * T);
    unsigned char *filled = calloc(T, 1);
    out->seg = calloc((size_t)nseg, sizeof(rft_segment));
    if (!GX || !GY || !have || !gt || !filled || !out->seg) {
        free(gfr); free(gsl); free(sk0); free(sk1);
        free(GX); free(GY); free(have); free(gt); free(filled); free(out->seg);
        out->seg = NULL;
        return WC_ENOMEM;
    }
    /* segment layout in the storage */
    size_t base = 0;
    for (int j = 0; j < nseg; j++) {
        int s0 = gsl[sk0[j]], n = gsl[sk1[j]] - s0 + 1;
        rft_segment *s = &out->seg[j];
        s->nframes = n;
        s->first = s0;
        s->t = gt + base;
        s->X = GX + base * m;
        s->Y = GY + base * m;
        s->filled = filled + base;
        for (int i = 0; i < n; i++) s->t[i] = tbase + (s0 + i) * dt;
        base += (size_t)n;
    }
    /* resample every good frame of a kept segment into its slot; the mean length is over every
     * good frame, in frame order, dropped segments included (as the reference, which drops
     * nothing) */
    double lensum = 0.0;
    int nlen = 0, rc = WC_OK;
    for (int k = 0, j = 0; k < ng; k++) {
        while (j < nseg && sk1[j] < k) j++;
        int f = gfr[k];
        const double *fx = x + (size_t)f * npts_in, *fy = y + (size_t)f * npts_in;
        double L;
        if (j < nseg && sk0[j] <= k) {
            rft_segment *s = &out->seg[j];
            int i = gsl[k] - s->first;
            L = rft_resample_pchip(fx, fy, npts_in, 1, s->X + (size_t)i * m, s->Y + (size_t)i * m, m);
            if (L >= 0) {
                have[(size_t)(s->t - gt) + i] = 1;
                if (t) s->t[i] = t[f];
            }
        } else {
            L = polyline_length(fx, fy, npts_in);
        }
        if (L < 0) {
            ERR("frame %d: skeleton has zero length", f);
            rc = WC_EVALUE;
            break;
        }
        lensum += L;
        nlen++;
    }
    free(gfr); free(gsl); free(sk0); free(sk1);
    out->store_x = GX;
    out->store_y = GY;
    out->store_t = gt;
    out->store_filled = filled;
    out->nseg = nseg;
    if (rc != WC_OK) {
        free(have);
        rft_track_free(out);
        return rc;
    }
    double Lnorm = def->length_um;
    if (!(Lnorm > 0) || !isfinite(Lnorm)) Lnorm = lensum / nlen;
    if (!(Lnorm > 0) || !isfinite(Lnorm)) {
        free(have);
        rft_track_free(out);
        ERR("mean skeleton length is not positive");
        return WC_EVALUE;
    }
    const double rL = 1.0 / Lnorm; /* X./meanL to within one rounding */
    for (size_t j = 0; j < T; j++) {
        if (!have[j]) continue;
        for (int p = 0; p < m; p++) {
            GX[j * m + p] *= rL;
            GY[j * m + p] *= rL;
        }
    }
    out->npts = m;
    out->length_um = Lnorm;
    out->dt_s = dt;
    out->t0_s = tbase;
    out->nframes_grid = ngrid;
    out->ndropped = ndropped;
    /* fill short gaps: linear interpolation in time over each missing run, per coordinate (NoNaNs) */
    for (int j = 0; j < nseg; j++) {
        rft_segment *s = &out->seg[j];
        const unsigned char *hv = have + (s->t - gt);
        int n = s->nframes, prevgood = 0;
        for (int i = 1; i < n; i++) {
            if (!hv[i]) continue;
            if (i - prevgood > 1) {
                for (int jj = prevgood + 1; jj < i; jj++) {
                    double w = (double)(jj - prevgood) / (double)(i - prevgood);
                    for (int p = 0; p < m; p++) {
                        size_t a = (size_t)prevgood * m + p, b = (size_t)i * m + p, c = (size_t)jj * m + p;
                        s->X[c] = s->X[a] + w * (s->X[b] - s->X[a]);
                        s->Y[c] = s->Y[a] + w * (s->Y[b] - s->Y[a]);
                    }
                    s->filled[jj] = 1;
                    s->t[jj] = s->t[prevgood] + (s->t[i] - s->t[prevgood]) * w;
                    out->nfilled++;
                }
            }
            prevgood = i;
        }
    }
    free(have);
    /* leading/trailing frames without skeleton */
    out->ndropped += f0 + (nframes - 1 - f1);
    return WC_OK;
}
