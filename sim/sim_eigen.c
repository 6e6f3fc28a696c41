/* sim_eigen.c — eigenworm amplitudes of skeletons and the distributions `compare` and
 * `calibrate` report (sim.h).
 *
 * Stephens et al. 2008 (PLoS Comput Biol 4 e1000028) describe a worm's posture by the tangent
 * angles of its centreline (48 angles of a 49-point skeleton, head first), their mean over the
 * body removed, projected on a few orthonormal "eigenworms"; the first four carry ~95 % of the
 * variance of a crawling worm (the travelling wave is the pair a1, a2; a3 the deep bends of
 * turns). The basis is given as an array (io_read_eigen_basis reads eigenWorms.mat): this file
 * knows no files.
 *
 * Angles: a skeleton with exactly nangles + 1 points uses its own segments (as the Worm Tracker's
 * 49-point skeletons and the eigenworm recordings' reconstruction do, so projecting the postures
 * io_read_eigenworm rebuilt returns the file's amplitudes); any other is first resampled to
 * nangles + 1 points uniform in arclength (rft's PCHIP, sim_frame_shape's resampling) when
 * nangles + 1 is sim_frame_shape's KM. Angles are unwrapped along the body.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "sim/sim.h"
#include "sim/sim_kin_priv.h"

#define WC_PI 3.14159265358979323846

/* Tangent angles of the npts-point polyline (x, y) into ang [npts - 1], unwrapped along the body
 * and with their mean removed. 0, or -1 for a degenerate segment. */
static int tangent_angles(const double *x, const double *y, int npts, double *ang) {
    double prev = 0, mean = 0;
    for (int i = 0; i + 1 < npts; i++) {
        double dx = x[i + 1] - x[i], dy = y[i + 1] - y[i];
        if (!(dx * dx + dy * dy > 0)) return -1;
        double a = atan2(dy, dx);
        if (i > 0) {
            while (a - prev > WC_PI) a -= 2 * WC_PI;
            while (a - prev < -WC_PI) a += 2 * WC_PI;
        }
        ang[i] = prev = a;
        mean += a;
    }
    mean /= npts - 1;
    for (int i = 0; i + 1 < npts; i++) ang[i] -= mean;
    return 0;
}

int sim_eigen_amplitudes(const double *x, const double *y, int nframes, int npts, const double *basis,
                         int nbasis, int nangles, int nmodes, double **amps, int *nused, char *err,
                         size_t errlen) {
    *amps = NULL;
    *nused = 0;
    if (!basis || nbasis < 1 || nangles < 2 || nmodes < 1 || nmodes > nbasis)
        return wc_fail(WC_EARG, err, errlen, "eigenworms: %d modes of a %d x %d basis", nmodes, nbasis, nangles);
    if (npts < 3 || nframes < 1) return wc_fail(WC_EVALUE, err, errlen, "eigenworms: no skeletons");
    int own = npts == nangles + 1;
    if (!own && nangles + 1 != KM)
        return wc_fail(WC_EARG, err, errlen,
                       "eigenworms: a basis of %d angles needs skeletons of %d points (these have %d)", nangles,
                       nangles + 1, npts);
    double *out = malloc((size_t)nframes * nmodes * sizeof *out);
    double *ang = malloc((size_t)nangles * sizeof *ang);
    double rx[KM], ry[KM], kap[KC];
    if (!out || !ang) {
        free(out);
        free(ang);
        return wc_fail(WC_ENOMEM, err, errlen, "eigenworms: out of memory");
    }
    int k = 0;
    for (int f = 0; f < nframes; f++) {
        const double *fx = x + (size_t)f * npts, *fy = y + (size_t)f * npts;
        int ok = 1;
        for (int p = 0; p < npts && ok; p++) ok = isfinite(fx[p]) && isfinite(fy[p]);
        if (!ok) continue;
        if (own) {
            if (tangent_angles(fx, fy, npts, ang)) continue;
        } else {
            double len, ht;
            if (sim_frame_shape(fx, fy, npts, 0.2, rx, ry, kap, &len, &ht) || tangent_angles(rx, ry, KM, ang)) continue;
        }
        for (int m = 0; m < nmodes; m++) {
            const double *e = basis + (size_t)m * nangles;
            double s = 0;
            for (int i = 0; i < nangles; i++) s += e[i] * ang[i];
            out[(size_t)k * nmodes + m] = s;
        }
        k++;
    }
    free(ang);
    if (k == 0) {
        free(out);
        return wc_fail(WC_EVALUE, err, errlen, "eigenworms: no frame has a usable skeleton");
    }
    *amps = out;
    *nused = k;
    return WC_OK;
}

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The finite values v[i * stride], sorted, into a new array; *n their count. */
static double *sorted_copy(const double *v, int n, int stride, int *nout) {
    double *s = malloc((size_t)(n > 0 ? n : 1) * sizeof *s);
    int k = 0;
    if (s)
        for (int i = 0; i < n; i++)
            if (isfinite(v[(size_t)i * stride])) s[k++] = v[(size_t)i * stride];
    if (s) qsort(s, (size_t)k, sizeof *s, cmp_double);
    *nout = k;
    return s;
}

/* Quantile q of sorted s[n], linear between order statistics (type 7). */
static double quantile(const double *s, int n, double q) {
    if (n < 1) return NAN;
    double h = (n - 1) * q;
    int lo = (int)floor(h);
    if (lo >= n - 1) return s[n - 1];
    return s[lo] + (h - lo) * (s[lo + 1] - s[lo]);
}

void sim_dist_of(const double *v, int n, int stride, sim_dist *out) {
    memset(out, 0, sizeof *out);
    int k = 0;
    double *s = sorted_copy(v, n, stride, &k);
    out->n = k;
    double m = 0, ss = 0;
    for (int i = 0; i < k; i++) m += s[i];
    m = k ? m / k : NAN;
    for (int i = 0; i < k; i++) ss += (s[i] - m) * (s[i] - m);
    out->mean = m;
    out->sd = k > 1 ? sqrt(ss / (k - 1)) : NAN;
    out->p05 = quantile(s, k, 0.05);
    out->p25 = quantile(s, k, 0.25);
    out->p50 = quantile(s, k, 0.50);
    out->p75 = quantile(s, k, 0.75);
    out->p95 = quantile(s, k, 0.95);
    free(s);
}

double sim_ks_distance(const double *a, int na, int sa, const double *b, int nb, int sb) {
    int ka = 0, kb = 0;
    double *x = sorted_copy(a, na, sa, &ka), *y = sorted_copy(b, nb, sb, &kb);
    double d = NAN;
    if (x && y && ka > 0 && kb > 0) {
        int i = 0, j = 0;
        d = 0;
        while (i < ka && j < kb) {
            double v = x[i] <= y[j] ? x[i] : y[j];
            while (i < ka && x[i] <= v) i++;
            while (j < kb && y[j] <= v) j++;
            double g = fabs((double)i / ka - (double)j / kb);
            if (g > d) d = g;
        }
    }
    free(x);
    free(y);
    return d;
}
