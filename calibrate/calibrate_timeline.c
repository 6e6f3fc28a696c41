/* calibrate_timeline.c — what a worm is doing over a recording (calibrate.h): forward crawling,
 * reversing, turning or pausing, frame by frame from the curvature kymogram, and the stretch of it
 * that calibrate fits on.
 *
 * Each frame's curvature over s = 0.1..0.9 (the head and tail ends, where tracking is worst, left
 * out) is projected on e^(-2 pi i s / 0.65 L): a travelling wave sin(k s - w t) gives a complex
 * amplitude z(t) ~ e^(-i w t) that turns clockwise (forward: the wave runs head -> tail), a
 * reversal's turns the other way, a pause's does not turn. Over the frames within half_window_s
 * the mean turn per frame, arg sum z_i conj(z_(i-1)), gives the wave's signed frequency, and
 * |sum| / sum |.| how steadily it turns (the coherence: 1 for a steady wave, ~0 for tracking noise).
 * Summing over the body before differencing in time averages the tracked curvature's noise, which
 * differentiating along the body would amplify. Running totals make it O(frames x body points) for
 * any window. Steps across gaps longer than three median frame intervals are left out. */
#define _POSIX_C_SOURCE 200809L
#include "calibrate/calibrate.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define WC_PI 3.14159265358979323846

const char *calibrate_state_name(calibrate_state s) {
    static const char *names[CALIBRATE_NSTATES] = {"unclear", "forward", "reversal", "pause", "turn"};
    return (unsigned)s < CALIBRATE_NSTATES ? names[s] : "?";
}

calibrate_timeline_def calibrate_timeline_default_def(void) {
    calibrate_timeline_def d;
    d.half_window_s = 1.5;
    d.min_frequency_hz = 0.2;
    d.min_amplitude_per_L = 2.5;
    d.min_coherence = 0.5;
    d.turn_head_tail_L = 0.3;
    d.bridge_s = 0.5;
    return d;
}

void calibrate_timeline_free(calibrate_timeline *tl) {
    if (!tl) return;
    free(tl->t);
    free(tl->state);
    free(tl->wave_frequency_hz);
    free(tl->coherence);
    free(tl->amplitude_per_L);
    memset(tl, 0, sizeof *tl);
}

static int cmp_dbl(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Join runs of one state broken by less than bridge_s of other states between them. */
static void bridge(calibrate_timeline *tl, double bridge_s) {
    int n = tl->n;
    for (int i = 0; i < n;) {
        int j = i;
        while (j < n && tl->state[j] == tl->state[i]) j++; /* run [i, j) */
        if (j >= n) break;
        /* the gap [j, g) up to the next frame of the same state within bridge_s */
        int g = j;
        while (g < n && tl->state[g] != tl->state[i] && tl->t[g] - tl->t[j - 1] <= bridge_s) g++;
        if (g < n && tl->state[g] == tl->state[i] && tl->state[i] != CALIBRATE_UNCLEAR) {
            for (int q = j; q < g; q++) tl->state[q] = tl->state[i];
            continue; /* the run goes on from i */
        }
        i = j;
    }
}

#define K0_L 0.65 /* wavelength of the projection, L (a crawler's; any wave of 0.4-2 L projects) */

int calibrate_timeline_compute(const sim_kymogram *k, const calibrate_timeline_def *def, calibrate_timeline *out,
                               char *err, size_t errlen) {
    memset(out, 0, sizeof *out);
    calibrate_timeline_def d = def ? *def : calibrate_timeline_default_def();
    int n = k->nframes, nb = k->nbody;
    if (n < 3 || nb < 5) return wc_fail(WC_EVALUE, err, errlen, "timeline: %d frames of %d body points: too few", n, nb);
    out->n = n;
    out->t = malloc(sizeof(double) * (size_t)n);
    out->state = malloc((size_t)n);
    out->wave_frequency_hz = malloc(sizeof(double) * (size_t)n);
    out->coherence = malloc(sizeof(double) * (size_t)n);
    out->amplitude_per_L = malloc(sizeof(double) * (size_t)n);
    double *cum = malloc(sizeof(double) * 5 * ((size_t)n + 1)), *dts = malloc(sizeof(double) * (size_t)n);
    double *zr = malloc(sizeof(double) * 2 * (size_t)n);
    if (!out->t || !out->state || !out->wave_frequency_hz || !out->coherence || !out->amplitude_per_L || !cum || !dts ||
        !zr) {
        free(cum);
        free(dts);
        free(zr);
        calibrate_timeline_free(out);
        return wc_fail(WC_ENOMEM, err, errlen, "timeline: out of memory");
    }
    memcpy(out->t, k->t, sizeof(double) * (size_t)n);
    for (int i = 0; i + 1 < n; i++) dts[i] = k->t[i + 1] - k->t[i];
    qsort(dts, (size_t)n - 1, sizeof *dts, cmp_dbl);
    double gap = 3 * dts[(n - 1) / 2];
    /* z = the curvature's complex amplitude at wavenumber 2 pi / K0_L along s = 0.1..0.9 */
    for (int i = 0; i < n; i++) {
        const double *ki = k->kappa + (size_t)i * nb;
        double re = 0, im = 0;
        int m = 0;
        for (int j = 0; j < nb; j++) {
            double sj = (j + 1.0) / (nb + 1.0);
            if (sj < 0.1 - 1e-9 || sj > 0.9 + 1e-9 || !isfinite(ki[j])) continue;
            re += ki[j] * cos(2 * WC_PI * sj / K0_L);
            im -= ki[j] * sin(2 * WC_PI * sj / K0_L);
            m++;
        }
        zr[2 * i] = m ? 2.0 * re / m : 0;
        zr[2 * i + 1] = m ? 2.0 * im / m : 0;
    }
    /* running sums of w = z_i conj(z_(i-1)) (re, im), |w|, the step's dt, |z|^2 */
    for (int q = 0; q < 5; q++) cum[q] = 0;
    for (int i = 0; i < n; i++) {
        double wr = 0, wi = 0, wa = 0, dt = 0;
        if (i > 0 && k->t[i] - k->t[i - 1] <= gap) {
            double ar = zr[2 * i], ai = zr[2 * i + 1], br = zr[2 * i - 2], bi = zr[2 * i - 1];
            wr = ar * br + ai * bi;
            wi = ai * br - ar * bi;
            wa = hypot(wr, wi);
            dt = k->t[i] - k->t[i - 1];
        }
        double *c0 = cum + 5 * (size_t)i, *c1 = c0 + 5;
        c1[0] = c0[0] + wr;
        c1[1] = c0[1] + wi;
        c1[2] = c0[2] + wa;
        c1[3] = c0[3] + dt;
        c1[4] = c0[4] + zr[2 * i] * zr[2 * i] + zr[2 * i + 1] * zr[2 * i + 1];
    }
    free(zr);
    for (int i = 0, lo = 0, hi = 0; i < n; i++) {
        while (k->t[lo] < k->t[i] - d.half_window_s) lo++;
        while (hi < n && k->t[hi] <= k->t[i] + d.half_window_s) hi++;
        /* steps (lo, hi): pairs whose later frame is lo + 1 .. hi - 1 */
        const double *c0 = cum + 5 * (size_t)(lo + 1), *c1 = cum + 5 * (size_t)hi;
        double WR = c1[0] - c0[0], WI = c1[1] - c0[1], WA = c1[2] - c0[2], T = c1[3] - c0[3];
        double steps = hi - lo - 1, Z2 = cum[5 * (size_t)hi + 4] - cum[5 * (size_t)lo + 4];
        /* a forward wave sin(k s - w t) has z ~ e^(-i w t): the phase falls */
        double f = T > 0 && WA > 0 ? -atan2(WI, WR) * steps / (2 * WC_PI * T) : NAN;
        double coh = WA > 0 ? hypot(WR, WI) / WA : NAN;
        double amp = hi > lo ? sqrt(Z2 / (hi - lo)) : NAN;
        out->wave_frequency_hz[i] = f;
        out->coherence[i] = coh;
        out->amplitude_per_L[i] = amp;
        calibrate_state st = CALIBRATE_UNCLEAR;
        if (k->head_tail && k->head_tail[i] < d.turn_head_tail_L) st = CALIBRATE_TURN;
        else if (!(fabs(f) >= d.min_frequency_hz) || !(amp >= d.min_amplitude_per_L)) st = CALIBRATE_PAUSE;
        else if (coh >= d.min_coherence) st = f > 0 ? CALIBRATE_FORWARD : CALIBRATE_REVERSAL;
        out->state[i] = (unsigned char)st;
    }
    free(cum);
    free(dts);
    bridge(out, d.bridge_s);
    for (int i = 0; i < n; i++) {
        double w = 0.5 * ((i + 1 < n ? fmin(k->t[i + 1] - k->t[i], gap) : 0) + (i > 0 ? fmin(k->t[i] - k->t[i - 1], gap) : 0));
        out->seconds[out->state[i]] += w;
        if (i == 0 || out->state[i] != out->state[i - 1]) out->runs[out->state[i]]++;
    }
    return WC_OK;
}

int calibrate_timeline_longest(const calibrate_timeline *tl, calibrate_state st, double *t0, double *t1) {
    double best = -1;
    for (int i = 0; i < tl->n;) {
        int j = i;
        while (j < tl->n && tl->state[j] == tl->state[i]) j++;
        if (tl->state[i] == st && tl->t[j - 1] - tl->t[i] > best) {
            best = tl->t[j - 1] - tl->t[i];
            *t0 = tl->t[i];
            *t1 = tl->t[j - 1];
        }
        i = j;
    }
    return best >= 0 ? WC_OK : WC_EVALUE;
}
