/* plot.h — the cairo figures of wormcrawl (the one module that uses cairo):
 *   - Fig.-2-style path figures (Keaveny & Brown 2017): observed and predicted centre-of-mass
 *     paths at equal axis scaling, worm snapshots with the head marked, a scale bar in
 *     micrometres, a legend and a title (`wormcrawl predict --plot`);
 *   - slip and speed against the drag ratio K (log axis) with the travelling-sinusoid curve of
 *     physics.md, and with proprioception frequency and wavelength panels (`sweep --plot`);
 *   - a Fig.-3A-style per-strain plot of fitted K and a Fig.-2B-style plot of distance ratios
 *     (`fit --plot`, `fit --plot-distances`, `merge --plot`).
 * Each writes PNG to a FILE* and returns 0, or -1 with a one-line message in err. Data in,
 * pixels out: nothing here reads files or knows the commands.
 */
#ifndef WORMCRAWL_PLOT_H
#define WORMCRAWL_PLOT_H

#include <stddef.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- path figures ----------------------------------------------------------------------------- */

typedef enum { PLOT_SOLID = 0, PLOT_DASHED = 1, PLOT_DOTTED = 2 } plot_dash;

/* One path. A NaN point or a change of seg[] breaks the line. */
typedef struct plot_line {
    const double *x, *y; /* [n] um */
    const int *seg;      /* [n] segment index, or NULL */
    int n;
    const char *label;   /* legend text (UTF-8) */
    double rgb[3];       /* colour, 0..1 */
    double width;        /* line width, px for a 700-px figure (scaled with the figure) */
    plot_dash dash;
} plot_line;

/* A figure. Skeleton snapshot 0 is drawn bold with a dot at its head (point 0); the others faint. */
typedef struct plot_fig {
    int width, height;          /* pixels */
    const char *title;          /* first line, bold (UTF-8), may be NULL */
    const char *subtitle;       /* second line, may be NULL */
    const plot_line *lines;     /* drawn in order; legend in the same order. A line that a later
                                   one covers (the same points within 1.5 px: the best fit when it
                                   is no slip) is drawn solid and wider, a band around the other */
    int nlines;
    const double *skel_x, *skel_y; /* [nskel*skel_npts] um, or NULL */
    int skel_npts, nskel;
    const char *skel_label;     /* legend text for the bold snapshot, or NULL */
} plot_fig;

/* Render the figure and write it as PNG to f. Returns 0, or -1 with a message in err. */
int plot_write_png(const plot_fig *fig, FILE *f, char *err, size_t errlen);
/* Length of the scale bar (um) chosen for a plot spanning span_um horizontally: the largest of
 * 1-2-5 x 10^k (with 250) not above a quarter of the span. */
double plot_scale_bar_um(double span_um);

/* ---- sweep and batch figures ------------------------------------------------------------------ */

/* One series of sweep results (NaN entries are skipped). */
typedef struct plot_sweep_series {
    const double *K, *slip, *speed; /* [n] drag ratio, U/c, um/s */
    const double *freq, *wavelength; /* [n] Hz, body lengths; may be NULL (gait panels) */
    const double *analytic_slip;     /* [n] the formula's slip at each run's own amplitude, or
                                        NULL: then one curve at psi0 is drawn */
    const double *wave_speed;        /* [n] each run's wave speed f lambda L, um/s (or NULL) */
    int n;
    const char *label;               /* legend text, may be NULL */
} plot_sweep_series;

/* A reference gait trend for the frequency and wavelength panels: two end states (e.g. Fang-Yen
 * et al. 2010's gait at the lowest and highest viscosity) placed on the K axis, drawn joined by
 * a dashed line. */
typedef struct plot_gait_ref {
    double K[2];            /* where the two ends sit on the K axis (not finite: not drawn) */
    double freq_hz[2];      /* undulation frequency at the ends, Hz */
    double wavelength_L[2]; /* wavelength along the body at the ends, body lengths */
    const char *label;      /* legend text */
} plot_gait_ref;

/* Slip and speed vs K on a log axis, with the analytic travelling-sinusoid slip (one curve for
 * tangent-angle amplitude psi0 (rad), and wave_speed_um_s times it, skipped when not finite; or
 * per run from analytic_slip); with gait = 1 also frequency and wavelength vs K, with the
 * reference trend ref (may be NULL). Writes PNG to f; 0, or -1 with a message in err. */
int plot_sweep_png(const plot_sweep_series *s, int ns, double psi0, double wave_speed_um_s, int gait,
                   const plot_gait_ref *ref, const char *title, FILE *f, char *err, size_t errlen);

/* One gait against the viscosity of the medium. */
typedef struct plot_gait_point {
    double mu_mPa_s;        /* viscosity, mPa s */
    double freq_hz;         /* undulation frequency, Hz */
    double wavelength_L;    /* wavelength along the body, body lengths */
    double curvature_per_L; /* curvature amplitude, 1/L */
} plot_gait_point;

/* Frequency, wavelength and curvature amplitude against viscosity (log axis, three panels):
 * the simulated gaits (a line with dots) and reference points (squares with bars of +-band,
 * e.g. Fang-Yen et al. 2010's with 0.3). Writes PNG to f; 0, or -1 with err. */
int plot_gait_png(const plot_gait_point *sim, int n, const plot_gait_point *ref, int nref,
                  const char *ref_label, double band, const char *title, FILE *f, char *err,
                  size_t errlen);

/* One strain of a Fig.-3A plot. */
typedef struct plot_strain_bar {
    const char *strain;
    double median, q25, q75; /* K */
    int n;
    double ci_lo, ci_hi;     /* the median 95 % interval of the strain's fits (NaN: none; ci_hi
                                INFINITY: no upper bound) */
    int nunbounded;          /* fits whose interval has no upper bound */
    int ndiverged;           /* fits that diverged (no slip fits best); when every fit did (no
                                median), an open triangle at the top marks the strain */
} plot_strain_bar;

/* Strains (in the given order, e.g. by median K) along x, K on a log y axis: a bar for the
 * 25-75 % range and a dot at the median of each, beside it a line for the median 95 % interval
 * (an arrow at the top when it has no upper bound), labelled "strain (n, u unbounded, d
 * diverged)"; a strain whose fits all diverged gets an open red triangle at the top edge. The
 * figure is at least as wide as its title. Writes PNG to f; 0 or -1 with err. */
int plot_strains_png(const plot_strain_bar *b, int nb, const char *title, FILE *f, char *err,
                     size_t errlen);

/* K in sliding windows (`wormcrawl predict --window`): per window its middle time (s), the
 * estimate and its 95 % interval (NaN: none; hi INFINITY: no upper bound, an arrow), and
 * whether it is a resolved value (a filled dot; an open one where only the estimate exists). K
 * on a log axis against time. Writes PNG to f; 0 or -1 with err. */
typedef struct plot_window_point {
    double t_s, K, lo, hi;
    int resolved;
} plot_window_point;
int plot_window_png(const plot_window_point *p, int n, const char *title, FILE *f, char *err, size_t errlen);

/* One recording of a Fig.-2B plot. */
typedef struct plot_dist_point {
    double K;              /* best-fit drag ratio */
    double r_k7, r_noslip; /* predicted distance at K = 7 and at no slip over that at K (NaN: skip) */
    int diverged;          /* 1: no slip fitted best (drawn at the right edge, hollow) */
} plot_dist_point;

/* Fig. 2B (Keaveny & Brown 2017): per recording, the distance ratios at K = 7 and at no slip
 * against its best-fit K (log x axis), a dashed line at 1. Writes PNG to f; 0 or -1 with err. */
int plot_distances_png(const plot_dist_point *p, int n, const char *title, FILE *f, char *err,
                       size_t errlen);

#ifdef __cplusplus
}
#endif
#endif
