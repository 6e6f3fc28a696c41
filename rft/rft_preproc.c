/* rft_preproc.c — skeleton preprocessing exactly as Crawl_Model's preprocSkel.m: drop leading and
 * trailing frames without a skeleton, resample each skeleton uniformly in arclength (PCHIP),
 * normalise by the mean length, fill missing frames by linear interpolation in time.
 * Extension over the reference: runs of missing frames longer than max_gap_s split the recording
 * into segments instead of being bridged. */
#include <math.h>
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
    /* place good frames on a uniform grid */
    double tbase = t ? t[f0] : f0 * dt;
    int ngrid;
    int *gidx = malloc(sizeof(int) * (size_t)nframes);
    if (!gidx) {
        free(ok);
        return WC_ENOMEM;
    }
    for (int f = 0; f < nframes; f++) gidx[f] = -1;
    int last = -1;
    for (int f = f0; f <= f1; f++) {
        if (!ok[f]) continue;
        long g = t ? lround((t[f] - tbase) / dt) : (long)(f - f0);
        if (g <= last) {
            free(gidx);
            free(ok);
            return wc_fail(WC_EVALUE, err, errlen, "frame %d: time %.9g s falls on the same %.6g s frame slot as an earlier frame", f,
                t ? t[f] : f * dt, dt);
        }
        if (g > 100000000L) {
            free(gidx);
            free(ok);
            return wc_fail(WC_EVALUE, err, errlen, "frame %d: time %.9g s is too far from the first frame", f, t ? t[f] : f * dt);
        }
        gidx[f] = (int)g;
        last = (int)g;
    }
    free(ok);
    ngrid = last + 1;
    /* resample every good frame */
    double *GX = malloc(sizeof(double) * (size_t)ngrid * m);
    double *GY = malloc(sizeof(double) * (size_t)ngrid * m);
    unsigned char *have = calloc((size_t)ngrid, 1);
    double *gt = malloc(sizeof(double) * (size_t)ngrid);
    if (!GX || !GY || !have || !gt) {
        free(gidx); free(GX); free(GY); free(have); free(gt);
        return WC_ENOMEM;
    }
    double lensum = 0.0;
    int nlen = 0;
    for (int f = f0; f <= f1; f++) {
        int g = gidx[f];
        if (g < 0) continue;
        double L = rft_resample_pchip(x + (size_t)f * npts_in, y + (size_t)f * npts_in, npts_in, 1,
                                      GX + (size_t)g * m, GY + (size_t)g * m, m);
        if (L < 0) {
            free(gidx); free(GX); free(GY); free(have); free(gt);
            return wc_fail(WC_EVALUE, err, errlen, "frame %d: skeleton has zero length", f);
        }
        have[g] = 1;
        lensum += L;
        nlen++;
    }
    for (int g = 0; g < ngrid; g++) gt[g] = tbase + g * dt;
    for (int f = f0; f <= f1; f++)
        if (gidx[f] >= 0 && t) gt[gidx[f]] = t[f];
    free(gidx);
    double Lnorm = def->length_um;
    if (!(Lnorm > 0) || !isfinite(Lnorm)) Lnorm = lensum / nlen;
    if (!(Lnorm > 0) || !isfinite(Lnorm)) {
        free(GX); free(GY); free(have); free(gt);
        return wc_fail(WC_EVALUE, err, errlen, "mean skeleton length is not positive");
    }
    const double rL = 1.0 / Lnorm; /* X./meanL to within one rounding */
    for (size_t i = 0; i < (size_t)ngrid * m; i++) {
        GX[i] *= rL;
        GY[i] *= rL;
    }
    /* split at long gaps; fill short ones */
    out->npts = m;
    out->length_um = Lnorm;
    out->dt_s = dt;
    out->t0_s = tbase;
    out->nframes_grid = ngrid;
    int cap = 4;
    out->seg = calloc((size_t)cap, sizeof(rft_segment));
    unsigned char *filled = calloc((size_t)ngrid, 1);
    if (!out->seg || !filled) {
        free(out->seg);
        out->seg = NULL;
        free(filled);
        free(GX); free(GY); free(have); free(gt);
        return WC_ENOMEM;
    }
    int rc = WC_OK;
    int g = 0;
    while (g < ngrid) {
        /* g is a good frame: extend the segment while gaps are short */
        int start = g, end = g;
        int h = g + 1;
        while (h < ngrid) {
            if (have[h]) {
                end = h;
                h++;
                continue;
            }
            int run = 0;
            while (h + run < ngrid && !have[h + run]) run++;
            if ((run + 1) * dt > def->max_gap_s + 1e-9 * dt || h + run >= ngrid) break;
            h += run;
        }
        int n = end - start + 1;
        int next = end + 1;
        while (next < ngrid && !have[next]) next++;
        if (n < def->min_frames || n < 2) {
            out->ndropped += n;
            g = next;
            continue;
        }
        if (out->nseg == cap) {
            cap *= 2;
            rft_segment *ns = realloc(out->seg, sizeof(rft_segment) * (size_t)cap);
            if (!ns) { rc = WC_ENOMEM; break; }
            out->seg = ns;
        }
        rft_segment *s = &out->seg[out->nseg];
        memset(s, 0, sizeof *s);
        s->nframes = n;
        s->first = start;
        s->t = gt + start;
        s->X = GX + (size_t)start * m;
        s->Y = GY + (size_t)start * m;
        s->filled = filled + start;
        out->nseg++;
        /* NoNaNs: linear interpolation in time over each missing run, per coordinate */
        int prevgood = 0;
        for (int i = 1; i < n; i++) {
            if (!have[start + i]) continue;
            if (i - prevgood > 1) {
                for (int j = prevgood + 1; j < i; j++) {
                    double w = (double)(j - prevgood) / (double)(i - prevgood);
                    for (int p = 0; p < m; p++) {
                        size_t a = (size_t)prevgood * m + p, b = (size_t)i * m + p, c = (size_t)j * m + p;
                        s->X[c] = s->X[a] + w * (s->X[b] - s->X[a]);
                        s->Y[c] = s->Y[a] + w * (s->Y[b] - s->Y[a]);
                    }
                    s->filled[j] = 1;
                    s->t[j] = s->t[prevgood] + (s->t[i] - s->t[prevgood]) * w;
                    out->nfilled++;
                }
            }
            prevgood = i;
        }
        /* frames skipped between this segment and the next good frame */
        out->ndropped += next - end - 1;
        g = next;
    }
    free(have);
    out->store_x = GX;
    out->store_y = GY;
    out->store_t = gt;
    out->store_filled = filled;
    if (rc == WC_OK && out->nseg == 0) {
        rc = wc_fail(WC_EVALUE, err, errlen, "no stretch of at least %d consecutive frames with skeletons",
                     def->min_frames < 2 ? 2 : def->min_frames);
    }
    if (rc != WC_OK) rft_track_free(out);
    /* leading/trailing frames without skeleton */
    if (rc == WC_OK) out->ndropped += f0 + (nframes - 1 - f1);
    return rc;
}
