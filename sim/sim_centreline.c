/* sim_centreline.c — the smooth centreline of the segmented body, one curve for everything that
 * looks at the body as a worm rather than as a chain: the written skeletons, the local tangent
 * of the drag, and the contact geometry's reference posture.
 *
 * Why a curve of tangent angles. The body is N rigid segments, but it stands for a continuous
 * worm of length L whose posture is its tangent angle psi(s) (0 <= s <= 1, head to tail): the
 * muscles command a curvature d(psi)/ds, and the segment directions phi_i sample psi at the
 * segment midpoints u_i = (i + 1/2)/N. The centreline is
 *     psi(s)  the not-a-knot cubic spline through (u_i, phi_i), i = 0 .. N-1, continued to
 *             s = 0 and s = 1 with the end knots' curvature;
 *     X(s)    = X0 + integral_0^s (cos psi, sin psi) ds', X0 such that the curve's arclength
 *             centroid is the chain's (the mean of the segment centres).
 * So its length is exactly L at every N, its curvature is continuous (psi is C1, C2 inside), it has no
 * corners, and the centroid (hence the speed) is the simulated body's own. The alternatives were
 * measured and rejected: linear resampling along the chain puts a corner at every joint (point
 * curvature 1.9x too high at 25 segments; at 12 segments the corners' own spatial pattern
 * dominates the curvature spectrum: omega wavelength 0.12 L); a spline or a Hermite curve through
 * the joint positions inherits the chain's stretch (a chord of a bent body is shorter than its
 * arc, so N straight segments of length L/N span more than a bent worm of length L: 1.9 % in
 * head-tail distance at 12 segments and 8 /L); PCHIP on the coordinates flattens the curve
 * wherever x or y has an extremum along it, which a wave has at every crest. A cubic spline of
 * the angle converges as (kl)^4 for a smooth wave (k = 2 pi / lambda, l = L/N).
 *
 * Integrals of (cos psi, sin psi) are 4-point Gauss-Legendre over pieces no longer than half a
 * segment (split at the knots), exact to ~1e-9 L at 12 segments and the tightest omega bend.
 * Everything is in internal units (L). */
#define _DEFAULT_SOURCE /* M_PI */
#include <math.h>
#include <string.h>

#include "sim/sim_priv.h"

#ifndef EXTRAP_ORDER
#define EXTRAP_ORDER 2
#endif

static const double GX[4] = {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563,
                             0.8611363115940526};
static const double GW[4] = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461,
                             0.3478548451374538};
static const double GX2[2] = {-0.5773502691896258, 0.5773502691896258};
static const double GW2[2] = {1.0, 1.0};

void simc_spline(int n, const double *phi, double *M, double *work) {
    /* uniform knots, spacing l: M_{i-1} + 4 M_i + M_{i+1} = 6 (phi_{i+1} - 2 phi_i + phi_{i-1}) / l^2
     * for i = 1..n-2, not-a-knot at knots 1 and n-2 (M_0 - 2 M_1 + M_2 = 0, likewise at the
     * other end), which turns rows 1 and n-2 into M_1 = r_1 / 6, M_{n-2} = r_{n-2} / 6. Then a
     * 1-4-1 tridiagonal system for M_2 .. M_{n-3} (Thomas algorithm). n >= 12 here. */
    double l = 1.0 / n, c = 6.0 / (l * l);
    double *r = work;
    for (int i = 1; i < n - 1; i++) r[i] = c * (phi[i + 1] - 2.0 * phi[i] + phi[i - 1]);
    M[1] = r[1] / 6.0;
    M[n - 2] = r[n - 2] / 6.0;
    /* rows i = 2..n-3: M_{i-1} + 4 M_i + M_{i+1} = r_i with M_1, M_{n-2} known */
    int a = 2, b = n - 3;
    if (b >= a) {
        double *cp = work + n; /* modified super-diagonal, needs n more doubles */
        double *dp = M;        /* solve in place into M[a..b] */
        r[a] -= M[1];
        r[b] -= M[n - 2];
        cp[a] = 1.0 / 4.0;
        dp[a] = r[a] / 4.0;
        for (int i = a + 1; i <= b; i++) {
            double den = 4.0 - cp[i - 1];
            cp[i] = 1.0 / den;
            dp[i] = (r[i] - dp[i - 1]) / den;
        }
        for (int i = b - 1; i >= a; i--) dp[i] -= cp[i] * dp[i + 1];
    }
    M[0] = 2.0 * M[1] - M[2];
    M[n - 1] = 2.0 * M[n - 2] - M[n - 3];
}

double simc_psi(int n, const double *phi, const double *M, double s) {
    double l = 1.0 / n;
    double x = s / l - 0.5; /* knot coordinate: knot i at x = i */
    if (x < 0 || x > n - 1) {
        /* beyond the end knots (the outer half of the head and tail segments, which the chain
         * cannot bend): the curvature of the end knot held constant. Continuing the end cubic
         * instead overshoots: peak curvature at the tip 9.7 /L at 12 segments against 8.0 /L
         * at 49 (RMS kymogram difference 6.1 % instead of 4.0 %). */
        int e = x < 0 ? 0 : n - 1;
        double d = (x - e) * l;
        double slope = x < 0 ? (phi[1] - phi[0]) / l - (2.0 * M[0] + M[1]) * l / 6.0
                             : (phi[n - 1] - phi[n - 2]) / l + (M[n - 2] + 2.0 * M[n - 1]) * l / 6.0;
        return phi[e] + slope * d;
    }
    int i = (int)floor(x);
    if (i > n - 2) i = n - 2;
    double t = x - i;
    double A = 1.0 - t, B = t;
    double l2 = l * l / 6.0;
    return A * phi[i] + B * phi[i + 1] +
           ((A * A * A - A) * M[i] + (B * B * B - B) * M[i + 1]) * l2;
}

/* integral over [a, b] of (cos psi, sin psi) (a, b in [0, 1], a <= b), split at the knots and
 * half-knots so that each Gauss piece spans at most half a segment */
static void integral_order(int n, const double *phi, const double *M, double a, double b, int order,
                           double *ix, double *iy) {
    const double *gx = order == 2 ? GX2 : GX, *gw = order == 2 ? GW2 : GW;
    double sx = 0, sy = 0, h = 0.5 / n;
    double lo = a;
    while (lo < b) {
        /* next break: multiples of h offset by the knots u_i = (i + 1/2) l, i.e. multiples of h */
        double hi = (floor(lo / h + 1e-12) + 1.0) * h;
        if (hi > b) hi = b;
        double mid = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
        for (int g = 0; g < order; g++) {
            double p = simc_psi(n, phi, M, mid + half * gx[g]);
            sx += half * gw[g] * cos(p);
            sy += half * gw[g] * sin(p);
        }
        lo = hi;
    }
    *ix = sx;
    *iy = sy;
}

void simc_integral(int n, const double *phi, const double *M, double a, double b, double *ix,
                   double *iy) {
    integral_order(n, phi, M, a, b, 4, ix, iy);
}

/* integral over [0, 1] of (1 - s)(cos psi, sin psi): the centroid of X minus X(0) */
static void first_moment(int n, const double *phi, const double *M, int order, double *mx, double *my) {
    const double *gx = order == 2 ? GX2 : GX, *gw = order == 2 ? GW2 : GW;
    double sx = 0, sy = 0, h = 0.5 / n;
    int np = 2 * n;
    for (int k = 0; k < np; k++) {
        double mid = (k + 0.5) * h, half = 0.5 * h;
        for (int g = 0; g < order; g++) {
            double s = mid + half * gx[g], p = simc_psi(n, phi, M, s);
            sx += half * gw[g] * (1.0 - s) * cos(p);
            sy += half * gw[g] * (1.0 - s) * sin(p);
        }
    }
    *mx = sx;
    *my = sy;
}

void simc_from_bodies(const sim_model *m, const sim_state *s, double *phi, double *M,
                      double *cx, double *cy) {
    int n = m->n;
    double sx = 0, sy = 0;
    for (int i = 0; i < n; i++) {
        const dReal *p = dBodyGetPosition(s->body[i]);
        const dReal *q = dBodyGetQuaternion(s->body[i]);
        double a = 2.0 * atan2(q[3], q[0]);
        phi[i] = i ? phi[i - 1] + remainder(a - phi[i - 1], 2.0 * M_PI) : a;
        sx += p[0];
        sy += p[1];
    }
    simc_spline(n, phi, M, s->cwork);
    if (cx) *cx = sx / n;
    if (cy) *cy = sy / n;
}

void simc_points(int n, const double *phi, const double *M, double cx, double cy, int npts,
                 double *x, double *y) {
    simc_points_order(n, phi, M, cx, cy, npts, 4, x, y);
}

void simc_points_order(int n, const double *phi, const double *M, double cx, double cy, int npts,
                       int order, double *x, double *y) {
    /* psi points along the body towards the head and s runs head -> tail, so
     * X(s) = X(0) - int_0^s (cos psi, sin psi) and the centroid is X(0) - int_0^1 (1 - s)(...) */
    double mx, my;
    first_moment(n, phi, M, order, &mx, &my);
    double x0 = cx + mx, y0 = cy + my; /* centroid = X0 - int (1-s) g */
    x[0] = x0;
    y[0] = y0;
    for (int k = 1; k < npts; k++) {
        double a = (double)(k - 1) / (npts - 1), b = (double)k / (npts - 1);
        double ix, iy;
        integral_order(n, phi, M, a, b, order, &ix, &iy);
        x[k] = x[k - 1] - ix;
        y[k] = y[k - 1] - iy;
    }
}

double simc_chord_angle(int n, const double *phi, const double *M, double s, double h) {
    double a = s - h, b = s + h;
    if (a < 0) a = 0;
    if (b > 1) b = 1;
    double mid = 0.5 * (a + b), half = 0.5 * (b - a), sx = 0, sy = 0;
    for (int g = 0; g < 4; g++) {
        double p = simc_psi(n, phi, M, mid + half * GX[g]);
        sx += GW[g] * cos(p);
        sy += GW[g] * sin(p);
    }
    return atan2(sy, sx);
}

void sim_state_skeleton(const sim_model *m, const sim_state *s, int npts, double *x_um,
                        double *y_um) {
    int n = m->n;
    double cx, cy;
    simc_from_bodies(m, s, s->cphi, s->cM, &cx, &cy);
    simc_points(n, s->cphi, s->cM, cx, cy, npts, x_um, y_um);
    double Lum = m->def.body.length_um;
    for (int k = 0; k < npts; k++) {
        x_um[k] *= Lum;
        y_um[k] *= Lum;
    }
}

void sim_state_chain(const sim_model *m, const sim_state *s, double *x_um, double *y_um) {
    int n = m->n;
    double h = 0.5 * m->l, Lum = m->def.body.length_um;
    for (int i = 0; i < n; i++) {
        const dReal *p = dBodyGetPosition(s->body[i]);
        const dReal *q = dBodyGetQuaternion(s->body[i]);
        double phi = 2.0 * atan2(q[3], q[0]);
        double ex = cos(phi), ey = sin(phi);
        double hx = p[0] + h * ex, hy = p[1] + h * ey;
        if (i == 0) {
            x_um[0] = hx;
            y_um[0] = hy;
        } else {
            x_um[i] = 0.5 * (x_um[i] + hx);
            y_um[i] = 0.5 * (y_um[i] + hy);
        }
        x_um[i + 1] = p[0] - h * ex; /* averaged with the next segment's head end */
        y_um[i + 1] = p[1] - h * ey;
    }
    for (int i = 0; i <= n; i++) {
        x_um[i] *= Lum;
        y_um[i] *= Lum;
    }
}
