/* robust_matrix.h — the test set of the noise-robust K estimator (issue 10), shared by
 * test_robust.c (development set) and test_robust_heldout.c (held-out set).
 *
 * Real postures from ../shared/data/eigenworms (four 15-minute recordings at 30 fps), cut into
 * 3000-frame windows (100 s) starting at frames 0, 3000, 6000, ...; each window is moved by linear
 * RFT in the body frame at K = 5, 10, 20, 50, 100, 200 (synth_move_body: the postures smoothed by
 * a Gaussian of 1.5 frames, continued by cubics between frames, converged in time, 1 mm long),
 * then 0, 1, 2 or 5 um of Gaussian noise is added to every coordinate of every point, and the
 * noisy skeletons go through the ordinary preprocessing (PCHIP resampling, normalisation).
 *
 * The split, fixed before the estimator was developed:
 *   development: N2_2010-10-01___11_43_48, goa-1_2010-02-26___11_43_28, unc-1_2011-10-04___13_18_41:
 *                among their windows except the one starting at frame 12000, the slowest, the
 *                median and the fastest by the distance the worm moves at K = 50 (9 windows);
 *   held out:    all of N2_2011-03-09___15_15_59 (its slowest, median and fastest windows) and the
 *                window at frame 12000 of each development recording (6 windows), looked at only
 *                after the estimator was fixed.
 * Noise seeds depend on the recording, window, K and noise level only: the same cases on every
 * run. */
#ifndef WC_ROBUST_MATRIX_H
#define WC_ROBUST_MATRIX_H

typedef struct rm_case {
    const char *rec;     /* recording name (static) */
    int window;          /* window index (start frame / 3000) */
    double dist_um;      /* distance moved in the window at K = 50, um (what selects the windows) */
    double K, noise_um;  /* truth */
    double k_ref;        /* the reference objective's best K (Brent); INFINITY when diverged */
    double estimate;     /* the robust estimator's minimiser (also when not resolved) */
    double value;        /* its answer: NaN when it says it cannot tell */
    double lo, hi;       /* its 95 % interval (NaN when not computed) */
    int resolved;
    double noise_est_um; /* the noise it estimated */
} rm_case;

/* Run one set (heldout = 0: development, 1: held out). quick = 1 (sanitizer builds) runs only
 * K = 10, 100 and noise 0, 2 um on the first 1500 frames of each window. Returns the number of
 * cases (*out malloc'd), or -1 when ../shared/data/eigenworms is absent. */
int rm_run(int heldout, int quick, rm_case **out);

/* Summary of a set, printed as a table with one line per case and totals; returns 0 when every
 * requirement holds: every resolved value within 10 % of K; every noise-free estimate no further
 * from K than the reference's by more than 2 percentage points; the 95 % interval covers K in at
 * least 90 % of the noisy cases where it was computed; at least min_low_resolved (0.7; 0.5 for
 * the quick set's 1500-frame windows, which hold half the information) of the cases with <= 2 um
 * noise resolved; unresolved cases return NaN. Counts go to the out-parameters (may be NULL). */
int rm_check(const rm_case *c, int n, const char *title, double min_low_resolved, int *nresolved, int *ncovered,
             int *ncov_cases);

#endif
