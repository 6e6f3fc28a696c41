/* calibrate.h — a simulated worm fitted to a recorded one, and how two gaits compare: the
 * pipelines behind `wormcrawl calibrate` and `wormcrawl compare`.
 *
 * A gait (calibrate_gait) is what is measured from a recording's postures, the same way for a
 * recorded and a simulated worm: the kinematic measures of `run` (sim_kinematics_measure, the
 * frequency searched from CALIBRATE_FMIN_HZ up: the turns and pauses of a long recording put
 * more curvature power below 0.1 Hz than its undulation has), the
 * curvature kymogram (sim_kymogram_compute), the curvature amplitude profile along the body
 * (the amplitude of the curvature at the gait's frequency at each of the kymogram's 47 body
 * positions, demodulated in windows of 4 periods, with a straight line fitted over s = 0.1..0.9)
 * and, given an eigenworm basis, the amplitudes of the
 * first four eigenworms in every frame (sim_eigen_amplitudes).
 *
 * calibrate_fit fits the muscle drive of a scene to a target gait: the prescribed travelling wave
 * of neuro (frequency, wavelength, amplitude at the head and tail ratio: a linear profile along
 * the body) in the recording's direction (head -> tail: a forward event; tail -> head: a reversal),
 * with proprioception off. The drive is not the gait: muscles lag, the body's stiffness and the
 * medium's drag resist, so the fit simulates the scene, measures the simulated gait exactly as the
 * recording's, and corrects each drive parameter by the ratio of the target to the simulated
 * value, until every one agrees within def.tolerance (typically 3-5 iterations). The speed and
 * path then follow from the mechanics and the medium; they are not fitted.
 *
 * Errors: WC_OK or a negative WC_E* status (base/base.h) with a one-line message in err;
 * a reader's or the simulator's own code passes through. Nothing here prints or exits.
 */
#ifndef WORMCRAWL_CALIBRATE_H
#define WORMCRAWL_CALIBRATE_H

#include <stddef.h>
#include <stdio.h>

#include "base/base.h"
#include "io/io.h"
#include "scenes/scene.h"
#include "sim/sim.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CALIBRATE_NEIGEN 4  /* eigenworm amplitudes measured per frame */
#define CALIBRATE_NPROFILE 47 /* curvature amplitude samples along the body (the kymogram's) */
#define CALIBRATE_NKNOTS 3   /* knots of the fitted amplitude profile, s = 0.1, 0.5, 0.9 */
#define CALIBRATE_KNOT_S(k) (0.1 + 0.4 * (k))
#define CALIBRATE_FMIN_HZ 0.15 /* lowest undulation frequency looked for (sim_kin_def.fmin_hz) */

/* An eigenworm basis: nbasis rows of nangles tangent-angle weights, row-major, orthonormal
 * (eigenWorms.mat of Stephens et al. 2008 / Brown et al. 2013: 7 x 48). */
typedef struct calibrate_basis {
    int nbasis, nangles;
    double *e; /* [nbasis * nangles] */
} calibrate_basis;

/* Read a basis (io_read_eigen_basis). */
int calibrate_basis_load(const char *path, calibrate_basis *b, char *err, size_t errlen);
void calibrate_basis_free(calibrate_basis *b);

/* ---- a recording's behaviour over time (calibrate_timeline.c) --------------------------------
 * A real recording is not one gait: worms crawl forward, reverse, turn and pause. Every frame of
 * the curvature kymogram gets a state from the frames within half_window_s around it: the
 * curvature's complex amplitude along the body at a crawler's wavenumber turns one way for a wave
 * travelling head -> tail (forward) and the other way for a reversal; its mean rate is the wave's
 * signed frequency (Hz, > 0 forward), how steadily it turns its coherence (0..1). A frame is a
 * turn when the head comes within turn_head_tail_L of the tail region (omega, delta), a pause when
 * the wave's frequency is below min_frequency_hz or its amplitude below min_amplitude_per_L,
 * forward / reversal when the coherence is at least min_coherence, else unclear. Runs of one
 * state interrupted by less than bridge_s of others are joined. */
typedef enum {
    CALIBRATE_UNCLEAR = 0,
    CALIBRATE_FORWARD = 1,
    CALIBRATE_REVERSAL = 2,
    CALIBRATE_PAUSE = 3,
    CALIBRATE_TURN = 4
} calibrate_state;
#define CALIBRATE_NSTATES 5
const char *calibrate_state_name(calibrate_state s);

typedef struct calibrate_timeline_def {
    double half_window_s;     /* s (1.5) */
    double min_frequency_hz;  /* Hz (0.1) */
    double min_amplitude_per_L; /* 1/L (1) */
    double min_coherence;     /* (0.5) */
    double turn_head_tail_L;  /* L (0.3) */
    double bridge_s;          /* s (0.5) */
} calibrate_timeline_def;
calibrate_timeline_def calibrate_timeline_default_def(void);

typedef struct calibrate_timeline {
    int n;                    /* frames (the kymogram's) */
    double *t;                /* [n] s */
    unsigned char *state;     /* [n] calibrate_state */
    double *wave_frequency_hz; /* [n] signed: > 0 head -> tail */
    double *coherence;        /* [n] 0..1 */
    double *amplitude_per_L;  /* [n] RMS complex amplitude of the curvature wave, 1/L */
    double seconds[CALIBRATE_NSTATES]; /* time spent in each state, s */
    int runs[CALIBRATE_NSTATES];       /* stretches of each state */
} calibrate_timeline;

int calibrate_timeline_compute(const sim_kymogram *k, const calibrate_timeline_def *def, calibrate_timeline *out,
                               char *err, size_t errlen);
void calibrate_timeline_free(calibrate_timeline *tl);
/* The longest stretch of state st: WC_OK with its first and last frame times in t0, t1, or
 * WC_EVALUE when there is none. */
int calibrate_timeline_longest(const calibrate_timeline *tl, calibrate_state st, double *t0, double *t1);

/* Which frames of a recording calibrate fits on. */
typedef enum {
    CALIBRATE_WINDOW_AUTO = 0, /* the longest forward-crawling stretch of at least min_s (at most
                                  max_s of it, from its start); none: the longest reversal; none
                                  either: the same of at least 3 s; none: WC_EVALUE ("no crawling
                                  stretch") */
    CALIBRATE_WINDOW_GIVEN = 1, /* t0_s .. t1_s of the recording's clock */
    CALIBRATE_WINDOW_ALL = 2   /* every frame */
} calibrate_window_mode;

typedef struct calibrate_window {
    calibrate_window_mode mode;
    double t0_s, t1_s;        /* GIVEN */
    double min_s, max_s;      /* AUTO: 0 = 8 s and 60 s */
} calibrate_window;

/* What a gait was measured on (calibrate_measure_file_window). */
typedef struct calibrate_window_used {
    calibrate_window_mode mode;
    double t0_s, t1_s;        /* the window's first and last frame, s */
    calibrate_state state;    /* AUTO: the stretch's state (forward / reversal) */
    int short_stretch;        /* AUTO: 1 = none of min_s, the longest of at least 3 s */
    double rec_t0_s, rec_t1_s; /* the whole recording's first and last frame, s */
    double seconds[CALIBRATE_NSTATES]; /* the whole recording's timeline */
    int runs[CALIBRATE_NSTATES];
} calibrate_window_used;

typedef struct calibrate_gait {
    char file[4096];          /* where it was read from ("" = in memory) */
    char worm[64];            /* worm id */
    sim_kinematics kin;       /* run's and compare's measures */
    int length_known;         /* 1 = length_um is the file's, 0 = a posture-only default */
    double profile_s[CALIBRATE_NPROFILE];      /* body positions, L from the head */
    double profile_per_L[CALIBRATE_NPROFILE];  /* curvature amplitude there, 1/L */
    double amp_head_per_L, amp_tail_per_L;     /* the profile's line at s = 0 and s = 1, 1/L */
    double amp_mean_per_L;    /* the profile's mean over s = 0.1..0.9, 1/L */
    double knot_per_L[CALIBRATE_NKNOTS]; /* the profile's least-squares parabola over s = 0.1..0.9
                                 at s = 0.1, 0.5, 0.9, 1/L */
    sim_kymogram kymo;        /* curvature over time (for the correlation) */
    int neigen;               /* frames with eigenworm amplitudes (0 = no basis given) */
    double *eigen;            /* [neigen * CALIBRATE_NEIGEN] a1..a4 per frame */
    int windowed;             /* 1 = measured on part of a recording: window */
    calibrate_window_used window;
} calibrate_gait;

/* Measure postures: t [nframes] s, x, y [nframes * npts] um, head first (as
 * sim_kinematics_measure); basis may be NULL (no eigenworm amplitudes). */
int calibrate_measure(const double *t, const double *x, const double *y, int nframes, int npts,
                      int posture_only, const calibrate_basis *basis, calibrate_gait *out, char *err,
                      size_t errlen);
/* Read a recording (any format io_read reads; rd may be NULL) and measure its worm rd->worm (the
 * first with skeletons when NULL). */
int calibrate_measure_file(const char *path, const io_read_def *rd, const calibrate_basis *basis,
                           calibrate_gait *out, char *err, size_t errlen);
/* The same on the frames of win (NULL = CALIBRATE_WINDOW_ALL): the recording's behaviour timeline
 * (calibrate_timeline_compute) picks them for AUTO; out->window says which were used. */
int calibrate_measure_file_window(const char *path, const io_read_def *rd, const calibrate_basis *basis,
                                  const calibrate_window *win, calibrate_gait *out, char *err, size_t errlen);
void calibrate_gait_free(calibrate_gait *g);

/* The eigenworm basis to use: `given` when not NULL (it must exist), else eigenWorms.mat beside
 * one of the n inputs, else ../shared/data/eigenworms/eigenWorms.mat (the project's shared data
 * beside the working directory). WC_OK with the path in out, or WC_EOPEN when there is none. */
int calibrate_basis_find(const char *given, const char *const *inputs, int n, char *out, size_t outlen);

/* Run scene sc as `wormcrawl run` would (its duration, frame rate and points) and measure the
 * gait of the recording (basis may be NULL). */
int calibrate_gait_of_scene(const scene *sc, const calibrate_basis *basis, calibrate_gait *out, char *err,
                            size_t errlen);

/* How gait b compares with gait a beyond the scalar measures. */
typedef struct calibrate_match {
    sim_kymo_match kymo;          /* curvature kymograms: b slid over a (half the shorter overlaps) */
    int kymo_ok;                  /* 0 when they could not be correlated (kymo NaN) */
    int eigen_ok;                 /* 1 when both have eigenworm amplitudes */
    sim_dist a[CALIBRATE_NEIGEN]; /* distributions of a1..a4 over the frames of a, rad */
    sim_dist b[CALIBRATE_NEIGEN]; /* ... and of b */
    double ks[CALIBRATE_NEIGEN];  /* two-sample Kolmogorov-Smirnov distance of each, 0..1 */
} calibrate_match;

int calibrate_compare(const calibrate_gait *a, const calibrate_gait *b, calibrate_match *out, char *err,
                      size_t errlen);

typedef struct calibrate_def {
    const scene *base;        /* scene to start from (NULL = scene_default: the body, drag and
                                 muscles of forward.scene) */
    const char *medium;       /* drag.medium of the fitted scene (NULL = the base's; a recording
                                 on a plate: agar-2pct) */
    double seconds;           /* simulated time per iteration, s (0 = 10 s or 6 periods, the longer) */
    double duration_s;        /* run.duration_s of the fitted scene (0 = the recording's, at most
                                 120 s) */
    int max_iterations;       /* simulations at most (16) */
    double tolerance;         /* relative agreement of frequency, wavelength and the profile's
                                 head and tail amplitudes that ends the fit (0.01) */
    calibrate_window window;  /* calibrate_file: which frames of the recording (AUTO) */
} calibrate_def;

calibrate_def calibrate_default_def(void);

typedef struct calibrate_result {
    scene sc;                 /* the fitted scene (write it with scene_write) */
    int direction;            /* +1 forward (head -> tail wave), -1 reversal */
    double frequency_hz, wavelength_L, amplitude_per_L, tail_ratio; /* the fitted drive */
    double knots[CALIBRATE_NKNOTS]; /* its amplitude profile: / amplitude_per_L at s = 0.1, 0.5, 0.9,
                                       the parabola through them (the scene's forward.profile at
                                       s = 0, 0.1, ..., 1); tail_ratio = the last */
    calibrate_gait sim;       /* the last simulation's gait, measured as the target's */
    int iterations;           /* simulations run */
    double max_rel_error;     /* largest relative difference of the four fitted measures, last run */
    int converged;            /* max_rel_error <= tolerance */
} calibrate_result;

/* Fit the scene's drive to target. out->sim is owned by out: calibrate_result_free. */
int calibrate_fit(const calibrate_gait *target, const calibrate_def *def, calibrate_result *out, char *err,
                  size_t errlen);
void calibrate_result_free(calibrate_result *r);

/* The pipeline of `wormcrawl calibrate` (calibrate_run.c): the gait of path (rd: which worm,
 * frames, calibration; basis NULL: no eigenworm amplitudes) into target, def's scene fitted to it
 * into res (calibrate_fit), the fitted scene's gait measured again with basis's eigenworms, and
 * the two gaits compared into m. target and res are to be freed whatever the outcome. note
 * (may be NULL) gets "eigenworm distributions: why" when that second measurement failed (the
 * fit stands; the match then has no eigenworm distributions), else "". */
int calibrate_file(const char *path, const io_read_def *rd, const calibrate_basis *basis, const calibrate_def *def,
                   calibrate_gait *target, calibrate_result *res, calibrate_match *m, char *note, size_t notelen,
                   char *err, size_t errlen);

/* The report of a fit of target (res) and of the match of its simulated gait (m) into f: a
 * table of the measures, recording against simulation, with the kymogram correlation and the
 * eigenworm distributions. _json: the same as one JSON object and a newline;
 * scene_out names the scene written (NULL: null, it went to stdout). */
void calibrate_report_text(FILE *f, const calibrate_gait *target, const calibrate_result *res,
                           const calibrate_match *m);
void calibrate_report_json(FILE *f, const calibrate_gait *target, const calibrate_result *res,
                           const calibrate_match *m, const char *scene_out);

#ifdef __cplusplus
}
#endif
#endif
