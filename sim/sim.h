/* sim.h — whole-animal simulation: a segmented worm body in ODE, moved by its muscles against
 * resistive-force drag, plus the kinematic measures shared by `wormcrawl run` and `compare`.
 *
 * Model / state split (MuJoCo-like):
 *   sim_model  immutable: body geometry and masses, drag law, joint stiffness, step size, health
 *              limits, and the neuro model (pattern generator + muscles) that drives the joints;
 *   sim_state  mutable: its own ODE world (bodies, joints), time, neuro state, scratch.
 *   sim_step(const sim_model *, sim_state *) runs the named stages
 *              muscles -> drag -> integrate -> contact -> check.
 * Many states may share one model; each state may be stepped in its own thread.
 *
 * Body: N rigid segments (capsules of the worm's tapered radius) along a body of length L,
 * joined at their ends by planar pin joints (two ODE distance rows each) and kept in the plate's
 * plane (z drift and tilt are zeroed after every step). Each joint has a bending stiffness k = EI/l and internal damping c = eta/l
 * (l = L/N) about its preferred angle, which the muscles set: torque = k (theta* - theta) - c
 * d(theta)/dt, applied implicitly through an ODE angular motor (CFM = 1/(k dt + c)).
 *
 * Drag (one implementation of the physics: the force laws of rft/rft.h): every segment feels the
 * RFT force of its points' tangential and normal velocities, integrated along the segment by
 * 3-point Gauss quadrature, which includes the rotational drag of its spin: a symmetric 3 x 3
 * matrix M on (v_t, v_n, omega) per segment and step. For a straight segment and the linear law
 * M = diag(c_t l, c_n l, c_n l^3/12); the "smooth" tangent turns along the segment like the
 * smooth body through the chain (bisectors of the end joints), which makes the chain converge
 * to continuum RFT much faster in N (0.3 % at N = 25 against 1.8 % for straight segments); the
 * default "reference" tangent adds to it the difference between the chord over +-L/48 of the
 * smooth centreline and its tangent: the tangent that Keaveny & Brown's discretisation (and so
 * `predict`) measures by central differences of 49-point skeletons. That chord sees a wave's
 * tangent-angle amplitude (kh)^2/6 smaller (0.7 % at lambda = 0.65 L), which makes predict 0.8 %
 * too fast for a continuum worm at its true K and, because the slip saturates in K, fit K 8 % low
 * at 40 and 19 % low at 100; with the reference tangent a simulated K is the K predict fits
 * (within 1 %; README, "The simulated worm"). The default implicit scheme is backward Euler for the
 * overdamped body: the segment mass is augmented by min(M_tt, M_nn) dt and its moment of inertia
 * by M_ww dt while -min(M_tt, M_nn) v and -M_ww omega are applied as forces, which makes that
 * part of the drag exactly implicit; one ODE linear motor per segment along the axis with the
 * larger coefficient (CFM = 1/|M_nn - M_tt|) makes the rest implicit; the small off-diagonal
 * couplings are applied from the start of the step. Unconditionally stable; mass barely
 * matters. The explicit scheme (plain forces on the physical mass) is offered for comparison
 * and is stable only for dt below about 2 m/(c_n l). The power law uses the same rows with the
 * secant coefficients f(u)/u of the velocities at the start of the step (first order).
 *
 * Self-contact (sim_contact.c): parts of the body far apart along it do not pass through each
 * other: ODE collision between capsules that follow the written centreline and the taper, one
 * frictionless contact row per touching (or, speculatively, approaching) pair in the step, a step
 * taken again if a pair was missed. sim_state_contacts reports what it did; the written body's
 * overlap is measured by sim_skeleton_overlap.
 *
 * Health check after every step: NaN/Inf anywhere, runaway drag power (energy), and the RMS
 * difference between the body's curvature and the commanded (preferred) curvature (not in a step
 * with self-contact, which holds the body off its muscles' posture). A failed check stops the run
 * with WC_EUNSTABLE and a message naming the simulated time.
 *
 * Conventions: lab frame x, y in micrometres (the plate, z up), time in seconds, arclength s
 * from the head (s = 0) to the tail (s = 1) in body lengths L, curvature d(phi)/ds in 1/L with
 * phi the direction of the body axis pointing to the head, positive = ventral (the worm's right
 * side seen from above, WCON "CW" from the head). Internally ODE works in units of L, s and the
 * drag force c_t L (L/s).
 * Errors: negative WC_E* status codes (base/base.h) plus a one-line message "sim: place: what is wrong".
 * ODE is initialised once per process (thread-safe); its message handlers are silenced.
 */
#ifndef WORMCRAWL_SIM_H
#define WORMCRAWL_SIM_H

#include <stddef.h>

#include "base/base.h"
#include "neuro/neuro.h"
#include "rft/rft.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { SIM_DRAG_LINEAR = 0, SIM_DRAG_POWER = 1 } sim_drag_law;
typedef enum { SIM_SCHEME_IMPLICIT = 0, SIM_SCHEME_EXPLICIT = 1 } sim_drag_scheme;
/* The local tangent that RFT is evaluated with along a segment (sim.h head):
 * REFERENCE (default) the tangent Keaveny & Brown's skeletons measure: the chord of the smooth
 *           centreline over +-1/(reference_points - 1) L (central differences of points that
 *           far apart, one-sided at the ends), so that a simulated K is the K `predict` fits;
 * SMOOTH    the smooth centreline's own tangent (the continuum limit of RFT);
 * SEGMENT   the straight segment's direction (the exact drag of the rigid chain). */
typedef enum {
    SIM_QUAD_SMOOTH = 0,
    SIM_QUAD_SEGMENT = 1,
    SIM_QUAD_REFERENCE = 2
} sim_drag_quadrature;

typedef struct sim_body_def {
    int segments;          /* rigid segments N, 12..100 (default 25) */
    double length_um;      /* body length L, um (1000) */
    double radius_um;      /* maximum body radius, um (40); profile r(u) = r_max sqrt(1 - |2u-1|^4)
                              (u = s/L), at least r_max/10 per segment */
    double density_kg_m3;  /* density for the segment masses, kg/m^3 (1070) */
    double stiffness_Nm2;  /* bending stiffness EI of the (active) body, N m^2 (1.5e-14) */
    double damping_Nm2s;   /* internal bending viscosity eta, N m^2 s (1e-16) */
} sim_body_def;

typedef struct sim_drag_def {
    char medium[48];           /* the medium's name in rft/'s table ("buffer", "agar-2pct", ...;
                                  "" = none): a record for outputs and renderers, the scene turns
                                  it into alpha_t and ratio (scene_apply_medium) */
    sim_drag_law law;          /* linear (default) or power law */
    double alpha_t_Ns_m2;      /* linear: tangential drag per length per speed, N s/m^2 (3.2: 2 % agar) */
    double ratio;              /* linear: K = alpha_n/alpha_t, in [1, 1e4] (default 40) */
    double alpha_t_exponent;   /* linear: the tangential drag used is alpha_t_Ns_m2 (ratio /
                                  ratio_ref)^alpha_t_exponent, so that a sweep over K can follow
                                  a path of media (e.g. buffer -> agar); 0 = alpha_t fixed (0) */
    double ratio_ref;          /* linear: K at which alpha_t_Ns_m2 applies, [1, 1e4] (40) */
    rft_power_def power;       /* power law: beta_t/n (per (um/s)^gamma), gamma_t/n: Rabets et al.
                                  2014 at 2 % agar (rft_power_default_def; rft_power_agar and
                                  rft_power_medium give the other media); vel_scale is unused */
    double power_phi;          /* power law: Keaveny & Brown's scale phi on top of power (1) */
    double power_force_N_m;    /* power law: force per length for beta * |u / (um/s)|^gamma = 1,
                                  N/m (1e-6) */
    double power_min_speed_um_s; /* power law: speeds below this use the secant coefficient
                                    at this speed (regularises gamma < 1), um/s (1) */
    sim_drag_scheme scheme;    /* implicit (default) or explicit */
    sim_drag_quadrature quadrature; /* reference (default), smooth or segment */
    int reference_points;      /* reference: points per skeleton whose central differences give
                                  the tangent, 3..1001 (49, as rft_preprocess) */
} sim_drag_def;

/* The tangential drag coefficient a linear-law def stands for, N s/m^2:
 * alpha_t_Ns_m2 (ratio / ratio_ref)^alpha_t_exponent. */
double sim_drag_alpha_t(const sim_drag_def *d);

typedef struct sim_contact_def {
    int enabled;       /* 1 = parts of the body far apart along it push each other apart instead
                          of passing through (sim_contact.c; default 1) */
    double margin_um;  /* speculative contact from this gap between the surfaces on, um, in
                          (0, 1000] (10) */
    double erp;        /* fraction of an overlap removed per step, (0, 1] (0.5) */
} sim_contact_def;

typedef struct sim_step_def {
    double dt_s;   /* time step, s (1/60) */
    double erp;    /* joint error reduction per step, in (0, 1] (0.9) */
    int profile;   /* 1 = time the stages (sim_state_profile) */
} sim_step_def;

typedef struct sim_health_def {
    int enabled;                  /* 1 = check every step (default) */
    double max_shape_error_per_L; /* RMS over joints of curvature - preferred curvature, 1/L (50:
                                     the soft body lags its muscles by design; a blow-up goes far
                                     beyond); not checked in a step with self-contact */
    double max_speed_L_s;         /* runaway energy: the drag power may not exceed that of the
                                     whole body moving normally at this speed, L/s (50) */
} sim_health_def;

typedef struct sim_def {
    sim_body_def body;
    sim_drag_def drag;
    sim_contact_def contact;
    sim_step_def step;
    sim_health_def health;
    double x0_um, y0_um;  /* initial centre of the body (mean of segment centres), um (0, 0) */
    double heading0_rad;  /* initial direction of the body axis (tail -> head), rad (0) */
} sim_def;

/* Defaults: 25 segments, 1 mm x 40 um, K = 40 linear implicit drag on agar, dt = 1/60 s. */
sim_def sim_default_def(void);
/* The body's radius, um, at npts (>= 2) points equally spaced from the head (0) to the tail
 * (npts - 1): the taper the segments are built with, r_max sqrt(1 - |2u - 1|^4), at least
 * r_max / 10 (for drawing the simulated body). */
void sim_body_radius_profile(const sim_body_def *b, int npts, double *r_um);

typedef struct sim_model sim_model;
typedef struct sim_state sim_state;

/* Check a def and build the model; the neuro model is built inside from neuro (NULL =
 * neuro_default_def()) for the body's N - 1 joints. */
int sim_model_create(const sim_def *def, const neuro_def *neuro, sim_model **out, char *err,
                     size_t errlen);
/* Free a model (NULL is fine). Free its states first. */
void sim_model_free(sim_model *m);
/* The def the model was built from. */
const sim_def *sim_model_def(const sim_model *m);
/* The model's neuro model. */
const neuro_model *sim_model_neuro(const sim_model *m);
/* Number of segments N. */
int sim_model_segments(const sim_model *m);
/* Time step, s. */
double sim_model_dt(const sim_model *m);
/* Drag power limit of the health check, W, and the segment mass of the scheme, kg (for tests:
 * explicit drag is stable only for dt < 2 m/(c_n l)); either pointer may be NULL. */
void sim_model_limits(const sim_model *m, double *max_power_W, double *segment_mass_kg);
/* Largest explicit-scheme time step for the model's drag and physical masses, s. */
double sim_model_explicit_dt_limit(const sim_model *m);

/* A fresh state at t = 0: its own ODE world with the body posed in the commanded posture at
 * t = 0 (muscles in their steady state), centred on (x0, y0) and pointing along heading0. */
int sim_state_create(const sim_model *m, sim_state **out, char *err, size_t errlen);
/* Free a state and its ODE world (NULL is fine). */
void sim_state_free(sim_state *s);

/* Advance one time step: muscles -> drag -> integrate -> contact -> check. Returns WC_OK, or
 * WC_EUNSTABLE with "sim: t = T s: ..." in err (the state must then be discarded). */
int sim_step(const sim_model *m, sim_state *s, char *err, size_t errlen);

/* Simulated time, s, and steps taken. */
double sim_state_time(const sim_state *s);
long sim_state_steps(const sim_state *s);
/* Skeleton of the body: npts (>= 2) points uniform in arclength along its smooth centreline
 * (sim_centreline.c: the tangent angle a cubic spline through the segment directions, length
 * exactly L, centroid the chain's), head first, lab frame um. */
void sim_state_skeleton(const sim_model *m, const sim_state *s, int npts, double *x_um,
                        double *y_um);
/* The chain itself: its N + 1 vertices (head tip, the N - 1 joints, tail tip), lab frame um. */
void sim_state_chain(const sim_model *m, const sim_state *s, double *x_um, double *y_um);
/* Joint angles theta_j = phi_{j+1} - phi_j (rad, N - 1 of them) and the commanded ones. */
void sim_state_joint_angles(const sim_model *m, const sim_state *s, double *theta,
                            double *theta_cmd);
/* Last health numbers: RMS shape error (1/L), drag power (W). */
void sim_state_health(const sim_state *s, double *shape_error_per_L, double *power_W);
/* The largest of each since the state was created. */
void sim_state_health_max(const sim_state *s, double *shape_error_per_L, double *power_W);
/* The named stages of sim_step, in order. */
#define SIM_NSTAGES 5
/* Accumulated wall time per stage (s): muscles, drag, integrate, contact, check (needs
 * step.profile). */
void sim_state_profile(const sim_state *s, double out[SIM_NSTAGES]);
/* Self-contact so far: contact rows of the last step, steps that had any, steps taken again
 * because a pair was missed, and the largest overlap of two contact capsules found at the end
 * of a step, um (any pointer may be NULL). */
void sim_state_contacts(const sim_state *s, int *last_contacts, long *contact_steps, long *rewinds,
                        double *max_overlap_um);

/* ---- running ------------------------------------------------------------------------------ */

typedef struct sim_run_def {
    double seconds;  /* simulated duration, s (> 0) */
    double fps;      /* output frame rate, 1/s; 1/fps must be a whole number of steps */
    int npts;        /* points per output skeleton (49) */
} sim_run_def;

/* A simulated recording: frames at t = 0, 1/fps, ... (frame 0 is the initial posture). */
typedef struct sim_recording {
    int nframes, npts;
    double *t;             /* [nframes] s */
    double *x, *y;         /* [nframes*npts] skeleton points, um, head first */
    double *cm_x, *cm_y;   /* [nframes] arclength centroid (trapezoid rule), um */
    double *heading;       /* [nframes] body-axis direction (sim_skeleton_heading), unwrapped, rad */
    long steps;            /* time steps taken */
    double sim_seconds;    /* simulated time reached, s */
} sim_recording;

/* Step the state for def->seconds, sampling a frame every 1/fps. On WC_EUNSTABLE the frames up
 * to the failure are kept in out (nframes) but should not be written as a result. */
int sim_run(const sim_model *m, sim_state *s, const sim_run_def *def, sim_recording *out,
            char *err, size_t errlen);
/* Free a recording's arrays and zero it. */
void sim_recording_free(sim_recording *r);

/* ---- kinematic measures (shared by `run` and `compare`) ------------------------------------ */

typedef struct sim_kin_def {
    double fmin_hz, fmax_hz;  /* search range of the undulation frequency, 1/s (0.05, 5; capped
                                 at the Nyquist rate) */
    double tail_region_L;     /* the tail region is the last this much of the body, L (0.2) */
    double max_gap_s;         /* frame pairs further apart than this do not count for speed, s (1) */
    double contact_L;         /* the head "touches" the tail region within this distance, L (0.05) */
    double radius_um;         /* largest body radius for the self-overlap, um (40; the taper of
                                 sim_body_def; 0 = do not measure it) */
} sim_kin_def;

/* Defaults as documented in sim_kin_def. */
sim_kin_def sim_kinematics_default_def(void);

typedef struct sim_kinematics {
    int frames_used;          /* frames with a usable skeleton */
    double duration_s;        /* last - first used frame time, s */
    double length_um;         /* mean body length, um */
    double frequency_hz;      /* dominant undulation frequency (peak of the curvature power
                                 summed over the body, refined), 1/s; NaN if none */
    double wavelength_body_lengths; /* wavelength along the body from the phase gradient of that
                                       frequency over s in [0.1, 0.9], L */
    int wave_direction;       /* +1 head -> tail (forward gait), -1 tail -> head, 0 unknown */
    double curvature_amplitude_per_L; /* amplitude of the curvature at that frequency, body
                                         average, 1/L */
    double amplitude;         /* tangent-angle amplitude psi0 = curvature amplitude *
                                 wavelength / (2 pi), rad */
    double mean_speed_um_s;   /* centroid speed after a moving average over one period, signed:
                                 + along the body axis towards the head, - tail first; NaN for
                                 posture-only recordings */
    double slip;              /* mean_speed * wave_direction / (frequency * wavelength * L):
                                 the analytic-formula U/c (1 = no slip); NaN if undefined */
    double heading_change_deg;/* signed change of the period-averaged body-axis direction from the
                                 first period to the last, deg in (-180, 180] */
    double min_head_tail_distance_body_lengths; /* min over frames of the distance from the head
                                 point to the tail region, L */
    double head_tail_contact_s; /* longest stretch of time the head stays within contact_L of the
                                 tail region (first to last such frame of a run), s; 0 if never */
    double path_length_um;    /* length of the smoothed centroid path, um */
    double max_overlap_um;    /* how far the body passes through itself, the largest over frames
                                 of sim_skeleton_overlap (0 if it never touches itself), um */
    double max_overlap_t_s;   /* the time of that frame, s */
} sim_kinematics;

/* Measure a recording: t [nframes] s, x, y [nframes*npts] um, head first, frames with any NaN
 * are skipped. Skeletons are resampled to 49 points uniform in arclength (PCHIP). posture_only =
 * 1 leaves speed and slip NaN. def may be NULL (defaults). */
int sim_kinematics_measure(const double *t, const double *x, const double *y, int nframes,
                           int npts, int posture_only, const sim_kin_def *def,
                           sim_kinematics *out, char *err, size_t errlen);

/* ---- published gaits (sim_reference.c) ------------------------------------------------------ */

/* A gait in a Newtonian medium. */
typedef struct sim_gait_point {
    double viscosity_mPa_s;
    double frequency_hz;
    double wavelength_L;      /* along the body, body lengths */
    double curvature_per_L;   /* curvature amplitude, 1/L */
} sim_gait_point;

/* Fang-Yen et al. 2010's gait adaptation curve: 8 points from 1 mPa s to 28 Pa s (static
 * storage); returns their number. */
int sim_reference_fangyen2010(const sim_gait_point **rows);

/* ---- curvature kymograms and head-tail distance over time (sim_kymogram.c) ---------------- */

/* A recording's curvature along the body over time: the skeletons resampled as for the measures
 * (49 points uniform in arclength, PCHIP), curvature at the 47 interior points s = i/48
 * (i = 1..47) in 1/L, positive = ventral; with the head-tail distance of every frame. */
typedef struct sim_kymogram {
    int nframes;        /* frames with a usable skeleton */
    int nbody;          /* curvature samples along the body (47) */
    double *t;          /* [nframes] s */
    double *kappa;      /* [nframes * nbody] 1/L, frame-major */
    double *head_tail;  /* [nframes] head to the tail region (last tail_region_L), L */
} sim_kymogram;

/* Kymogram of a recording (arguments as sim_kinematics_measure; def may be NULL: its
 * tail_region_L sets the tail region). Frames with NaN or non-increasing times are skipped. */
int sim_kymogram_compute(const double *t, const double *x, const double *y, int nframes, int npts,
                         const sim_kin_def *def, sim_kymogram *out, char *err, size_t errlen);
/* Free a kymogram's arrays and zero it. */
void sim_kymogram_free(sim_kymogram *k);

/* How two kymograms match: B is shifted in time by lag_s (B's time t_B - lag_s is compared with A's
 * time t_A; B's curvature interpolated linearly in time) and the Pearson correlation of all
 * curvature samples in the overlap taken; the lag is the one that maximises it, searched in steps
 * of A's median frame interval over every lag that leaves an overlap of at least
 * min_overlap_frac of the shorter recording. */
typedef struct sim_kymo_match {
    double correlation;     /* Pearson r at the best lag, in [-1, 1]; NaN if no overlap */
    double lag_s;           /* best lag, s (B's time minus A's) */
    double overlap_s;       /* overlap at that lag, s */
    double rms_diff_per_L;  /* RMS curvature difference there, 1/L */
    double head_tail_rms_L; /* RMS difference of the head-tail distances there, L */
} sim_kymo_match;

/* Correlate kymograms a and b (min_overlap_frac in (0, 1], e.g. 0.5). WC_OK or WC_EVALUE. */
int sim_kymogram_correlate(const sim_kymogram *a, const sim_kymogram *b, double min_overlap_frac,
                           sim_kymo_match *out, char *err, size_t errlen);

/* ---- eigenworm amplitudes and distributions (sim_eigen.c) ----------------------------------- */

/* Eigenworm amplitudes of every usable frame (Stephens et al. 2008): the skeleton's tangent
 * angles, unwrapped along the body, their mean removed, projected on the first nmodes rows of
 * basis (nbasis x nangles, row-major, orthonormal rows). A skeleton of nangles + 1 points uses its
 * own segments; one of another size is resampled to 49 points uniform in arclength (then nangles
 * must be 48). Frames with NaN are skipped. *amps [*nused * nmodes] (malloc'd), frame-major. */
int sim_eigen_amplitudes(const double *x, const double *y, int nframes, int npts, const double *basis,
                         int nbasis, int nangles, int nmodes, double **amps, int *nused, char *err,
                         size_t errlen);

/* A sample's distribution: count, mean, standard deviation and quantiles (type 7). */
typedef struct sim_dist {
    int n;
    double mean, sd, p05, p25, p50, p75, p95;
} sim_dist;

/* The distribution of the finite values v[i * stride], i < n. */
void sim_dist_of(const double *v, int n, int stride, sim_dist *out);
/* Two-sample Kolmogorov-Smirnov distance (largest difference of the empirical distribution
 * functions, 0..1) of a[i * sa], i < na and b[j * sb], j < nb; NaN when either is empty. */
double sim_ks_distance(const double *a, int na, int sa, const double *b, int nb, int sb);

/* Direction of the body axis of one skeleton (head first): the angle of the sum of the unit
 * tangents over the middle 80 % of the body, pointing to the head, rad in (-pi, pi]. */
double sim_skeleton_heading(const double *x, const double *y, int npts);
/* Arclength centroid of one polyline (trapezoid rule on the segments), same units as x, y. */
void sim_skeleton_centroid(const double *x, const double *y, int npts, double *cx, double *cy);
/* How far a skeleton (npts points, head first, um) passes through itself as a tube of the worm's
 * taper (largest radius radius_um, sim_body_def's profile): the largest r(s1) + r(s2) -
 * |X(s1) - X(s2)| over pairs of points further apart along the body than the tightest hairpin,
 * pi (r1 + r2)/2 and at least pi r_max/2 (closer ones can meet only by over-bending);
 * segment-to-segment on the polyline,
 * the radii at the closest points. > 0: overlap, um; <= 0: the narrowest gap, negated. NaN for
 * fewer than 4 points. */
double sim_skeleton_overlap(const double *x, const double *y, int npts, double radius_um);
/* The travelling-sinusoid forward speed over wave speed U/c for tangent-angle amplitude psi0
 * (rad) at drag ratio K (physics.md): J0(psi0) (K-1)<sin^2> / (1 + (K-1)<sin^2>). */
double sim_analytic_slip(double psi0, double K);

#ifdef __cplusplus
}
#endif
#endif
