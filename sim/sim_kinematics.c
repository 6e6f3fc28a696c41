/* sim_kinematics.c — the kinematic measures of a recording (simulated or real), one function
 * shared by `wormcrawl run` (summary.json) and `wormcrawl compare`.
 *
 * Per frame the skeleton is resampled to 49 points uniform in arclength (rft's PCHIP), its
 * tangent angles psi_i and curvature kappa_i = (psi_{i+1} - psi_i)/ds (ds = 1/48, unit length)
 * are taken. Curvature does not see the rigid rotation of the body, so:
 *   frequency  maximises the generalised Lomb-Scargle power (least-squares fit of
 *              a cos wt + b sin wt + c per body point, explained variance summed over 9 points
 *              s = 0.1 .. 0.9) on a grid, then golden-section refinement; exact for a pure
 *              sinusoid whatever the number of cycles, and robust to missing frames. Recordings
 *              longer than 30 s are cut into 20 s pieces whose powers are summed.
 *   wavelength from the phase theta_i of the fit at that frequency (kappa_i ~ A_i cos(wt -
 *              theta_i)): a weighted straight line through the unwrapped phase over
 *              s in [0.1, 0.9]; lambda = 2 pi / |slope|; a rising phase is a head -> tail wave.
 *   amplitude  the coherent mean of the fitted curvature amplitude along s (phase ramp
 *              removed), and psi0 = amplitude lambda / (2 pi), the tangent-angle amplitude of the
 *              travelling sinusoid in physics.md.
 *   speed      the centroid path is averaged over one undulation period (a moving boxcar on the
 *              piecewise-linear path), which cancels the wobble; the speed is the mean of
 *              |d(smoothed centroid)/dt| with the sign of its projection on the period-averaged
 *              body axis (towards the head = +).
 */
#define _DEFAULT_SOURCE /* j0() */
#include "sim/sim.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sim/sim_kin_priv.h"
#include "sim/sim_priv.h" /* simx_seg_seg */

#define NFREQ_PTS 9    /* body points used for the frequency search */
#define SEG_MAX_S 30.0 /* recordings longer than this are cut for the spectrum */
#define SEG_LEN_S 20.0

sim_kin_def sim_kinematics_default_def(void) {
    sim_kin_def d;
    d.fmin_hz = 0.05;
    d.fmax_hz = 5.0;
    d.tail_region_L = 0.2;
    d.max_gap_s = 1.0;
    d.contact_L = 0.05;
    d.radius_um = 40.0;
    return d;
}

double sim_skeleton_heading(const double *x, const double *y, int npts) {
    if (npts < 2) return NAN;
    int i0 = (int)floor(0.1 * (npts - 1)), i1 = (int)ceil(0.9 * (npts - 1));
    if (i1 <= i0) { i0 = 0; i1 = npts - 1; }
    double sx = 0, sy = 0;
    for (int i = i0; i < i1; i++) {
        double dx = x[i] - x[i + 1], dy = y[i] - y[i + 1]; /* towards the head */
        double d = hypot(dx, dy);
        if (d > 0) { sx += dx / d; sy += dy / d; }
    }
    if (sx == 0 && sy == 0) { sx = x[0] - x[npts - 1]; sy = y[0] - y[npts - 1]; }
    return atan2(sy, sx);
}

void sim_skeleton_centroid(const double *x, const double *y, int npts, double *cx, double *cy) {
    double sx = 0, sy = 0, sl = 0;
    for (int i = 0; i + 1 < npts; i++) {
        double d = hypot(x[i + 1] - x[i], y[i + 1] - y[i]);
        sx += d * 0.5 * (x[i] + x[i + 1]);
        sy += d * 0.5 * (y[i] + y[i + 1]);
        sl += d;
    }
    if (sl > 0) { *cx = sx / sl; *cy = sy / sl; }
    else { *cx = x[0]; *cy = y[0]; }
}

double sim_analytic_slip(double psi0, double K) {
    double c = j0(psi0), s2 = 0.5 * (1.0 - j0(2.0 * psi0));
    return c * (K - 1.0) * s2 / (1.0 + (K - 1.0) * s2);
}

int sim_frame_shape(const double *xf, const double *yf, int npts, double tail_region_L, double *rx,
                    double *ry, double *kappa, double *length, double *head_tail) {
    double len = rft_resample_pchip(xf, yf, npts, 1, rx, ry, KM);
    if (!(len > 0)) return -1;
    /* length of the resampled curve (the unit of curvature) */
    double L = 0;
    for (int i = 0; i + 1 < KM; i++) L += hypot(rx[i + 1] - rx[i], ry[i + 1] - ry[i]);
    if (!(L > 0)) return -1;
    double psi[KM - 1];
    for (int i = 0; i + 1 < KM; i++) {
        double a = atan2(ry[i] - ry[i + 1], rx[i] - rx[i + 1]); /* towards the head */
        psi[i] = i ? psi[i - 1] + remainder(a - psi[i - 1], 2.0 * M_PI) : a;
    }
    double ds = 1.0 / (KM - 1);
    for (int i = 0; i < KC; i++) kappa[i] = (psi[i + 1] - psi[i]) / ds;
    int tail0 = (int)ceil((1.0 - tail_region_L) * (KM - 1) - 1e-9);
    if (tail0 < 1) tail0 = 1;
    double best = INFINITY;
    for (int i = tail0; i < KM; i++) best = fmin(best, hypot(rx[0] - rx[i], ry[0] - ry[i]) / L);
    *length = L;
    *head_tail = best;
    return 0;
}

/* ---- least-squares sinusoid fits ----------------------------------------------------------- */

typedef struct {
    int nf;            /* frames */
    const double *t;   /* [nf] */
    const double *k;   /* [nf*KC] curvature, frame-major */
} kin_block;

/* Fit y ~ a cos wt + b sin wt + c for the points pts[0..np) of block b; explained variance
 * summed into *power; amplitudes/phases to A, TH (may be NULL). Returns 0, or -1 if singular. */
static int ls_fit(const kin_block *b, double w, const int *pts, int np, double *power, double *A,
                  double *TH) {
    double Scc = 0, Sss = 0, Ssc = 0, Sc = 0, Ss = 0, S1 = b->nf;
    double Yc[KC], Ys[KC], Y1[KC], Y2[KC];
    for (int p = 0; p < np; p++) Yc[p] = Ys[p] = Y1[p] = Y2[p] = 0;
    double t0 = b->t[0];
    for (int f = 0; f < b->nf; f++) {
        double ph = w * (b->t[f] - t0), c = cos(ph), s = sin(ph);
        Scc += c * c; Sss += s * s; Ssc += s * c; Sc += c; Ss += s;
        const double *kf = b->k + (size_t)f * KC;
        for (int p = 0; p < np; p++) {
            double y = kf[pts[p]];
            Yc[p] += y * c; Ys[p] += y * s; Y1[p] += y; Y2[p] += y * y;
        }
    }
    /* normal equations [Scc Ssc Sc; Ssc Sss Ss; Sc Ss S1] (a b c)' = (Yc Ys Y1)' */
    double M[3][3] = {{Scc, Ssc, Sc}, {Ssc, Sss, Ss}, {Sc, Ss, S1}};
    double det = M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) -
                 M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
                 M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]);
    if (!(fabs(det) > 1e-12 * S1 * S1 * S1)) return -1;
    double inv[3][3];
    inv[0][0] = (M[1][1] * M[2][2] - M[1][2] * M[2][1]) / det;
    inv[0][1] = (M[0][2] * M[2][1] - M[0][1] * M[2][2]) / det;
    inv[0][2] = (M[0][1] * M[1][2] - M[0][2] * M[1][1]) / det;
    inv[1][0] = (M[1][2] * M[2][0] - M[1][0] * M[2][2]) / det;
    inv[1][1] = (M[0][0] * M[2][2] - M[0][2] * M[2][0]) / det;
    inv[1][2] = (M[0][2] * M[1][0] - M[0][0] * M[1][2]) / det;
    inv[2][0] = (M[1][0] * M[2][1] - M[1][1] * M[2][0]) / det;
    inv[2][1] = (M[0][1] * M[2][0] - M[0][0] * M[2][1]) / det;
    inv[2][2] = (M[0][0] * M[1][1] - M[0][1] * M[1][0]) / det;
    double P = 0;
    for (int p = 0; p < np; p++) {
        double a = inv[0][0] * Yc[p] + inv[0][1] * Ys[p] + inv[0][2] * Y1[p];
        double bb = inv[1][0] * Yc[p] + inv[1][1] * Ys[p] + inv[1][2] * Y1[p];
        double c = inv[2][0] * Yc[p] + inv[2][1] * Ys[p] + inv[2][2] * Y1[p];
        /* explained sum of squares beyond the mean: fit . rhs - mean part */
        double ess = a * Yc[p] + bb * Ys[p] + c * Y1[p] - Y1[p] * Y1[p] / S1;
        P += ess;
        if (A) A[p] = hypot(a, bb);
        /* phase at absolute time 0: cos(w(t - t0)) terms -> theta = atan2(b, a) + w t0 */
        if (TH) TH[p] = atan2(bb, a) + w * t0;
    }
    *power = P;
    return 0;
}

static double total_power(const kin_block *blk, int nblk, double w, const int *pts, int np) {
    double P = 0;
    for (int i = 0; i < nblk; i++) {
        double p;
        if (blk[i].nf >= 4 && ls_fit(&blk[i], w, pts, np, &p, NULL, NULL) == 0) P += p;
    }
    return P;
}

/* ---- main measure ---------------------------------------------------------------------------- */

/* Value of the piecewise-linear series (tt, v) integrated over [a, b] (inside its span). */
static double integrate_pl(const double *tt, const double *v, int n, double a, double b,
                           int *hint) {
    int i = *hint;
    while (i > 0 && tt[i] > a) i--;
    while (i + 1 < n && tt[i + 1] <= a) i++;
    *hint = i;
    double sum = 0;
    for (; i + 1 < n && tt[i] < b; i++) {
        double lo = fmax(a, tt[i]), hi = fmin(b, tt[i + 1]);
        if (hi <= lo) continue;
        double dtt = tt[i + 1] - tt[i];
        double vlo = v[i] + (v[i + 1] - v[i]) * (lo - tt[i]) / dtt;
        double vhi = v[i] + (v[i + 1] - v[i]) * (hi - tt[i]) / dtt;
        sum += 0.5 * (vlo + vhi) * (hi - lo);
    }
    return sum;
}

/* ---- self-overlap ------------------------------------------------------------------------- */

/* the body's radius at u in [0, 1] for a largest radius rmax (sim_model.c's taper) */
static double body_radius(double u, double rmax) {
    double x = fabs(2.0 * u - 1.0);
    return fmax(rmax * sqrt(fmax(0.0, 1.0 - x * x * x * x)), 0.1 * rmax);
}

double sim_skeleton_overlap(const double *x, const double *y, int npts, double radius_um) {
    if (npts < 4 || !(radius_um > 0)) return NAN;
    double *s = malloc(sizeof(double) * (size_t)npts);
    if (!s) return NAN;
    s[0] = 0;
    for (int i = 1; i < npts; i++) s[i] = s[i - 1] + hypot(x[i] - x[i - 1], y[i] - y[i - 1]);
    double L = s[npts - 1], worst = -INFINITY;
    if (!(L > 0)) {
        free(s);
        return NAN;
    }
    for (int i = 0; i + 1 < npts; i++) {
        double p0[2] = {x[i], y[i]}, p1[2] = {x[i + 1], y[i + 1]};
        double ra0 = body_radius(s[i] / L, radius_um), ra1 = body_radius(s[i + 1] / L, radius_um);
        for (int j = i + 2; j + 1 < npts; j++) {
            double rb0 = body_radius(s[j] / L, radius_um), rb1 = body_radius(s[j + 1] / L, radius_um);
            /* parts nearer along the body than the tightest hairpin, pi (r1 + r2)/2 and at least
             * pi r_max/2, can only meet by over-bending, not by contact (sim_contact.c) */
            if (s[j] - s[i + 1] <= 0.5 * M_PI * fmax(0.5 * (ra0 + ra1 + rb0 + rb1), radius_um)) continue;
            double q0[2] = {x[j], y[j]}, q1[2] = {x[j + 1], y[j + 1]}, a, b;
            double d = simx_seg_seg(p0, p1, q0, q1, &a, &b);
            double o = ra0 + a * (ra1 - ra0) + rb0 + b * (rb1 - rb0) - d;
            if (o > worst) worst = o;
        }
    }
    free(s);
    return worst;
}

/* ---- sim_kinematics_measure, stage by stage: the usable frames' shapes, the blocks, the
 * frequency, the wave (wavelength, amplitude), the heading change, the speed. ---- */

/* The usable frames (nv of them): times, curvatures, centroids, heading vectors; the blocks. */
typedef struct kin_work {
    double *T, *K, *CX, *CY, *HX, *HY;
    int nv, nblk;
    kin_block *blk;
    double dur, seglen, Lmean, minht, contact;
} kin_work;

static void kin_work_free(kin_work *w) {
    free(w->blk);
    free(w->T);
    free(w->K);
    free(w->CX);
    free(w->CY);
    free(w->HX);
    free(w->HY);
}

/* Every frame with finite points, increasing time and a usable shape: its curvature, centroid
 * and heading; the head-tail distance, the contact time and the overlap along the way. */
static void kin_frames(const double *t, const double *x, const double *y, int nframes, int npts,
                       const sim_kin_def *def, kin_work *w, sim_kinematics *out) {
    int nv = 0, prev_close = 0;
    double lensum = 0, minht = INFINITY, contact = 0, run_t0 = 0;
    for (int f = 0; f < nframes; f++) {
        const double *xf = x + (size_t)f * npts, *yf = y + (size_t)f * npts;
        int ok = isfinite(t[f]);
        for (int p = 0; p < npts && ok; p++) ok = isfinite(xf[p]) && isfinite(yf[p]);
        if (!ok) continue;
        if (nv > 0 && !(t[f] > w->T[nv - 1])) continue; /* times must increase */
        double rx[KM], ry[KM], L, dht;
        double *kf = w->K + (size_t)nv * KC;
        if (sim_frame_shape(xf, yf, npts, def->tail_region_L, rx, ry, kf, &L, &dht)) continue;
        w->T[nv] = t[f];
        sim_skeleton_centroid(rx, ry, KM, &w->CX[nv], &w->CY[nv]);
        double h = sim_skeleton_heading(rx, ry, KM);
        w->HX[nv] = cos(h);
        w->HY[nv] = sin(h);
        if (dht < minht) minht = dht;
        if (def->radius_um > 0) {
            double ov = fmax(0.0, sim_skeleton_overlap(rx, ry, KM, def->radius_um));
            if (!(ov <= out->max_overlap_um)) { /* also the first (NaN) */
                out->max_overlap_um = ov;
                out->max_overlap_t_s = t[f];
            }
        }
        /* longest time the head stays within contact_L of the tail region */
        if (dht <= def->contact_L) {
            if (!prev_close) run_t0 = t[f];
            prev_close = 1;
            if (t[f] - run_t0 > contact) contact = t[f] - run_t0;
        } else {
            prev_close = 0;
        }
        lensum += L;
        nv++;
    }
    w->nv = nv;
    w->Lmean = nv > 0 ? lensum / nv : NAN;
    w->minht = minht;
    w->contact = contact;
}

/* Overlapping blocks of SEG_LEN_S (one block when the recording is short). */
static int kin_blocks(kin_work *w) {
    const int nv = w->nv;
    const double *T = w->T, dur = w->dur;
    w->nblk = 1;
    if (dur > SEG_MAX_S) w->nblk = (int)ceil((dur - SEG_LEN_S) / (0.5 * SEG_LEN_S)) + 1;
    w->blk = calloc((size_t)w->nblk, sizeof *w->blk);
    if (!w->blk) return WC_ENOMEM;
    w->seglen = w->nblk == 1 ? dur : SEG_LEN_S;
    int f0 = 0;
    for (int b = 0; b < w->nblk; b++) {
        double a = T[0] + b * 0.5 * SEG_LEN_S, e = w->nblk == 1 ? T[nv - 1] : a + SEG_LEN_S;
        while (f0 < nv && T[f0] < a) f0++;
        int f1 = f0;
        while (f1 < nv && T[f1] <= e + 1e-9) f1++;
        w->blk[b].nf = f1 - f0;
        w->blk[b].t = T + f0;
        w->blk[b].k = w->K + (size_t)f0 * KC;
    }
    return WC_OK;
}

/* The undulation frequency: the largest total power on a grid, refined by golden section. */
static double kin_frequency(const kin_work *w, const sim_kin_def *def) {
    const kin_block *blk = w->blk;
    const int nblk = w->nblk;
    int fpts[NFREQ_PTS];
    for (int p = 0; p < NFREQ_PTS; p++) fpts[p] = (int)lround((0.1 + 0.8 * p / (NFREQ_PTS - 1)) * (KM - 1)) - 1;
    double median_dt = w->dur / (w->nv - 1);
    double fhi = fmin(def->fmax_hz, 0.5 / median_dt);
    double flo = fmax(def->fmin_hz, 0.5 / w->seglen);
    double fbest = NAN;
    if (!(fhi > flo)) return fbest;
    double step = 1.0 / (4.0 * w->seglen);
    int ng = (int)ceil((fhi - flo) / step) + 1;
    if (ng > 20000) { ng = 20000; step = (fhi - flo) / (ng - 1); }
    double Pb = -1;
    int gb = -1;
    for (int g = 0; g < ng; g++) {
        double fr = flo + g * step;
        if (fr > fhi) fr = fhi;
        double P = total_power(blk, nblk, 2.0 * M_PI * fr, fpts, NFREQ_PTS);
        if (P > Pb) { Pb = P; gb = g; }
    }
    if (gb >= 0 && Pb > 0) {
        /* golden section on [f - step, f + step] */
        double a = fmax(flo, flo + (gb - 1) * step), b = fmin(fhi, flo + (gb + 1) * step);
        const double gr = 0.5 * (sqrt(5.0) - 1.0);
        double c = b - gr * (b - a), d = a + gr * (b - a);
        double Pc = total_power(blk, nblk, 2 * M_PI * c, fpts, NFREQ_PTS);
        double Pd = total_power(blk, nblk, 2 * M_PI * d, fpts, NFREQ_PTS);
        for (int it = 0; it < 60 && (b - a) > 1e-10 * (a + b); it++) {
            if (Pc > Pd) { b = d; d = c; Pd = Pc; c = b - gr * (b - a); Pc = total_power(blk, nblk, 2 * M_PI * c, fpts, NFREQ_PTS); }
            else { a = c; c = d; Pc = Pd; d = a + gr * (b - a); Pd = total_power(blk, nblk, 2 * M_PI * d, fpts, NFREQ_PTS); }
        }
        fbest = 0.5 * (a + b);
    }
    return fbest;
}

/* Wavelength, direction and amplitude of the curvature wave at frequency fbest: per block the
 * phase slope along s (weighted by amplitude^2) and the coherent amplitude, then their means. */
static void kin_wave(const kin_work *w, double fbest, sim_kinematics *out) {
    int wpts[KC], nw = 0;
    for (int i = 0; i < KC; i++) {
        double s = (i + 1.0) / (KM - 1);
        if (s >= 0.1 - 1e-9 && s <= 0.9 + 1e-9) wpts[nw++] = i;
    }
    double slope_num = 0, slope_den = 0, amp_w = 0;
    double ampsum = 0;
    int ampn = 0;
    double om = 2 * M_PI * fbest;
    double A[KC], TH[KC], S[KC];
    for (int b = 0; b < w->nblk; b++) {
        double P;
        if (w->blk[b].nf < 4 || ls_fit(&w->blk[b], om, wpts, nw, &P, A, TH)) continue;
        /* unwrap the phase along s */
        for (int q = 1; q < nw; q++) TH[q] = TH[q - 1] + remainder(TH[q] - TH[q - 1], 2 * M_PI);
        double sw = 0, ss = 0, st = 0;
        for (int q = 0; q < nw; q++) {
            S[q] = (wpts[q] + 1.0) / (KM - 1);
            double wt = A[q] * A[q];
            sw += wt; ss += wt * S[q]; st += wt * TH[q];
        }
        if (!(sw > 0)) continue;
        double sm = ss / sw, tm = st / sw, num = 0, den = 0;
        for (int q = 0; q < nw; q++) {
            double wt = A[q] * A[q];
            num += wt * (S[q] - sm) * (TH[q] - tm);
            den += wt * (S[q] - sm) * (S[q] - sm);
        }
        if (!(den > 0)) continue;
        double slope = num / den;
        /* coherent amplitude: remove the phase ramp and average the complex amplitudes */
        double re = 0, im = 0;
        for (int q = 0; q < nw; q++) {
            double ph = TH[q] - slope * S[q];
            re += A[q] * cos(ph);
            im += A[q] * sin(ph);
        }
        double amp = hypot(re, im) / nw;
        slope_num += sw * slope;
        slope_den += sw;
        amp_w += sw;
        ampsum += sw * amp;
        ampn++;
    }
    if (ampn > 0 && slope_den > 0) {
        double slope = slope_num / slope_den;
        out->curvature_amplitude_per_L = ampsum / amp_w;
        if (fabs(slope) > 1e-9) {
            out->wavelength_body_lengths = 2 * M_PI / fabs(slope);
            out->wave_direction = slope > 0 ? 1 : -1;
            out->amplitude = out->curvature_amplitude_per_L * out->wavelength_body_lengths / (2 * M_PI);
        }
    }
}

/* Heading change: period-averaged body axis, first vs last period. */
static void kin_heading(const kin_work *w, double fbest, sim_kinematics *out) {
    const double *T = w->T;
    const int nv = w->nv;
    double W = isfinite(fbest) ? 1.0 / fbest : 1.0;
    if (W > w->dur / 4) W = w->dur / 4;
    double ax = 0, ay = 0, bx = 0, by = 0;
    for (int f = 0; f < nv; f++) {
        if (T[f] <= T[0] + W) { ax += w->HX[f]; ay += w->HY[f]; }
        if (T[f] >= T[nv - 1] - W) { bx += w->HX[f]; by += w->HY[f]; }
    }
    if ((ax != 0 || ay != 0) && (bx != 0 || by != 0))
        out->heading_change_deg = atan2(ax * by - ay * bx, ax * bx + ay * by) * 180.0 / M_PI;
}

/* Speed: the centroid path smoothed over one period, signed by the heading, over contiguous runs
 * without gaps longer than max_gap; the slip from it. */
static void kin_speed(const kin_work *w, double fbest, const sim_kin_def *def, sim_kinematics *out) {
    const double *T = w->T, *CX = w->CX, *CY = w->CY, *HX = w->HX, *HY = w->HY;
    const int nv = w->nv;
    double W = isfinite(fbest) ? 1.0 / fbest : 1.0;
    int r0 = 0;
    double sum_signed = 0, sum_dt = 0, path = 0;
    while (r0 < nv) {
        int r1 = r0;
        while (r1 + 1 < nv && T[r1 + 1] - T[r1] <= def->max_gap_s) r1++;
        int n = r1 - r0 + 1;
        if (T[r1] - T[r0] > W) {
            const double *tt = T + r0;
            int hx = 0, hy = 0, hh1 = 0, hh2 = 0, ns = 0;
            double pt = NAN, pxs = 0, pys = 0;
            for (int f = 0; f < n; f++) {
                double a = tt[f] - 0.5 * W, b = tt[f] + 0.5 * W;
                if (a < tt[0] - 1e-12 || b > tt[n - 1] + 1e-12) continue;
                if (a < tt[0]) a = tt[0];
                if (b > tt[n - 1]) b = tt[n - 1];
                double sx = integrate_pl(tt, CX + r0, n, a, b, &hx) / (b - a);
                double sy = integrate_pl(tt, CY + r0, n, a, b, &hy) / (b - a);
                double ex = integrate_pl(tt, HX + r0, n, a, b, &hh1);
                double ey = integrate_pl(tt, HY + r0, n, a, b, &hh2);
                if (ns > 0) {
                    double dx = sx - pxs, dy = sy - pys, dist = hypot(dx, dy);
                    double sg = (dx * ex + dy * ey) >= 0 ? 1.0 : -1.0;
                    sum_signed += sg * dist;
                    sum_dt += tt[f] - pt;
                    path += dist;
                }
                pxs = sx; pys = sy; pt = tt[f];
                ns++;
            }
        }
        r0 = r1 + 1;
    }
    if (sum_dt > 0) {
        out->mean_speed_um_s = sum_signed / sum_dt;
        out->path_length_um = path;
    }
    if (isfinite(out->mean_speed_um_s) && isfinite(fbest) && isfinite(out->wavelength_body_lengths) &&
        out->wave_direction != 0)
        out->slip = out->mean_speed_um_s * out->wave_direction / (fbest * out->wavelength_body_lengths * w->Lmean);
}

int sim_kinematics_measure(const double *t, const double *x, const double *y, int nframes,
                           int npts, int posture_only, const sim_kin_def *def,
                           sim_kinematics *out, char *err, size_t errlen) {
    if (!t || !x || !y || !out) return wc_error(WC_EARG, err, errlen, "sim", "kinematics", "missing argument");
    sim_kin_def dd = sim_kinematics_default_def();
    if (!def) def = &dd;
    memset(out, 0, sizeof *out);
    out->frequency_hz = out->wavelength_body_lengths = out->curvature_amplitude_per_L = NAN;
    out->amplitude = out->mean_speed_um_s = out->slip = out->heading_change_deg = NAN;
    out->min_head_tail_distance_body_lengths = out->path_length_um = NAN;
    out->head_tail_contact_s = NAN;
    out->length_um = out->duration_s = NAN;
    out->max_overlap_um = out->max_overlap_t_s = NAN;
    if (npts < 3) return wc_error(WC_EVALUE, err, errlen, "sim", "kinematics", "need skeletons of at least 3 points");
    if (nframes < 4) return wc_error(WC_EVALUE, err, errlen, "sim", "kinematics", "need at least 4 frames");
    kin_work w;
    memset(&w, 0, sizeof w);
    w.T = malloc(sizeof(double) * (size_t)nframes);
    w.K = malloc(sizeof(double) * (size_t)nframes * KC);
    w.CX = malloc(sizeof(double) * (size_t)nframes);
    w.CY = malloc(sizeof(double) * (size_t)nframes);
    w.HX = malloc(sizeof(double) * (size_t)nframes);
    w.HY = malloc(sizeof(double) * (size_t)nframes);
    if (!w.T || !w.K || !w.CX || !w.CY || !w.HX || !w.HY) {
        kin_work_free(&w);
        return wc_error(WC_ENOMEM, err, errlen, "sim", "kinematics", "out of memory");
    }
    kin_frames(t, x, y, nframes, npts, def, &w, out);
    out->frames_used = w.nv;
    if (w.nv < 4) {
        kin_work_free(&w);
        return wc_error(WC_EVALUE, err, errlen, "sim", "kinematics", "fewer than 4 frames with a usable skeleton");
    }
    out->length_um = w.Lmean;
    out->min_head_tail_distance_body_lengths = w.minht;
    out->head_tail_contact_s = w.contact;
    out->duration_s = w.dur = w.T[w.nv - 1] - w.T[0];
    if (kin_blocks(&w) != WC_OK) {
        kin_work_free(&w);
        return wc_error(WC_ENOMEM, err, errlen, "sim", "kinematics", "out of memory");
    }
    double fbest = kin_frequency(&w, def);
    out->frequency_hz = fbest;
    if (isfinite(fbest)) kin_wave(&w, fbest, out);
    kin_heading(&w, fbest, out);
    if (!posture_only) kin_speed(&w, fbest, def, out);
    kin_work_free(&w);
    return WC_OK;
}
