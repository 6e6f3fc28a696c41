/* predict.h — the path-prediction pipelines over recordings, between the readers (io/) and
 * resistive force theory (rft/): what `wormcrawl predict` and `wormcrawl fit` do with a file,
 * as library calls (the Python package wraps them).
 *
 *   predict_read    io_read, keeping exactly the worm asked for and at most the frames asked for
 *   predict_track   one worm of a file -> rft_track (the io_worm -> rft adapter): checks it holds
 *                   skeletons, uses the file's own mean body length when it has one (as the
 *                   reference code does with Worm Tracker 2's worm.morphology.length)
 *   predict_file    read, pick the worm, preprocess, predict (linear K or power law, given or
 *                   fitted): the pipeline of `wormcrawl predict`
 *   predict_figure  the Fig.-2-style figure of a prediction (plot/): the observed path and the
 *                   predictions at the result's parameters, at K = 7 and at no slip
 *   predict_result_write_json / _summary  a prediction's report: the object of `predict --json`
 *                   (into a wc_json writer) and the short text summary (predict_out.c)
 *   predict_windows K (and its 95 % interval) in sliding windows of a predicted track, for
 *                   recordings whose behaviour changes; predict_windows_csv / _plot write them,
 *                   predict_windows_write both as files of a transaction
 *   predict_fit_file  the drag-ratio fits of every worm of one file, a row each (never fails as
 *                   a whole: a problem becomes that row's error): one task of `wormcrawl fit`
 *   predict_fit_csv   those rows as the CSV lines of the fit table
 *
 * Plain structs in, caller-owned results out; errors are WC_OK or a negative WC_E* status
 * (base/base.h: the reader's or the solver's own, passed on) with one line "FILE: worm ID: what
 * is wrong" in err. Nothing here exits; only the report and output writers write, to the
 * writer or FILE given.
 */
#ifndef WORMCRAWL_PREDICT_H
#define WORMCRAWL_PREDICT_H

#include <stddef.h>
#include <stdio.h>

#include "base/base.h"
#include "io/io.h"
#include "rft/rft.h"

#ifdef __cplusplus
extern "C" {
#endif

/* io_read (def NULL: defaults); with def->worm only that worm is kept (an unknown id is an
 * error), with def->max_frames at most that many frames per worm. */
int predict_read(const char *path, const io_read_def *def, io_recording *rec, char *err, size_t errlen);

/* Preprocess worm w of file path (named in messages) for RFT; pd NULL = rft_preproc_default_def().
 * The file's mean body length is used when it has one. Fails when w holds no skeletons or no
 * stretch is long enough. */
int predict_track(const char *path, const io_worm *w, const rft_preproc_def *pd, rft_track *tr, char *err,
                  size_t errlen);

/* The preprocessing def of a pipeline: gaps over max_gap_s split, and read's frame and memory
 * limits (io_read_def.limit_frames / limit_bytes) bound the frame grid as well. */
rft_preproc_def predict_preproc_def(const io_read_def *read, double max_gap_s);

typedef struct predict_def {
    io_read_def read;          /* which worm (NULL: the first with skeletons), frames, basis */
    double max_gap_s;          /* gaps without skeletons longer than this split the recording into
                                  separately predicted segments, s (1) */
    rft_predict_def rft;       /* model, drag ratio or fit, phi or fit, integration (rft defaults) */
    double posture_only_ratio; /* posture-only input has no observed path to fit K to: a linear
                                  K fit is replaced by this K (100, modes2movement's); 0 = no
                                  replacement (the fit then fails) */
} predict_def;

predict_def predict_default_def(void);

typedef struct predict_result {
    io_recording rec;          /* the file as read */
    int worm;                  /* index in rec.worms of the worm predicted */
    rft_track track;           /* its preprocessed skeletons */
    rft_prediction pred;       /* the prediction */
    rft_predict_def def;       /* the parameters used (after the posture-only replacement) */
    int posture_default;       /* 1: posture-only input, posture_only_ratio used instead of a fit */
    int fitted;                /* 1: the model's parameter (K or phi) was fitted */
    int body_frame;            /* the integration used: 1 body frame, 0 lab frame */
    double seconds;            /* wall time of preprocessing and prediction, s */
} predict_result;

/* The pipeline of `wormcrawl predict` (def NULL: defaults). r is to be freed with
 * predict_result_free whatever the outcome: after a failure past reading it still holds the
 * recording and the worm chosen (rec, worm, posture_default), the prediction is empty. */
int predict_file(const char *path, const predict_def *def, predict_result *r, char *err, size_t errlen);
void predict_result_free(predict_result *r);

/* The Fig.-2-style figure of r (width x height px) as PNG into f, titled by the base name of
 * path (the file r was read from). Computes the K = 7 and no-slip predictions. */
int predict_figure(const predict_result *r, const char *path, int width, int height, FILE *f, char *err,
                   size_t errlen);
/* The path as CSV: frame,t_s,obs_x_um,obs_y_um,pred_x_um,pred_y_um (empty = NaN). 0 or -1. */
int predict_write_csv(const rft_prediction *p, FILE *f);

/* ---- a prediction's report (predict_out.c) ---------------------------------------------------- */

/* The noise-robust estimator's answer and diagnostics (rft_fit_linear_robust_ex over r->track). */
typedef struct predict_robust {
    rft_fit_result res;
    rft_robust_info info;
} predict_robust;

/* What a report names besides the result itself. */
typedef struct predict_report {
    const char *path;             /* the file r was read from */
    double agar_pct;              /* power law: the agar % its coefficients are for */
    const predict_robust *robust; /* NULL: not computed (no ratio_robust* keys) */
    const char *plot;             /* summary: the figure written, or NULL */
} predict_report;

/* r as one JSON object into g (the keys listed by `wormcrawl predict --help` under --json, in
 * that order). 0, or -1 when g has failed. */
int predict_result_write_json(const predict_result *r, const predict_report *rep, wc_json *g);
/* r's short text summary (file, worm, frames; the model's parameter and how it was found; its
 * interval; the robust K; path lengths; time taken) into f. 0, or -1 on a write error. */
int predict_result_write_summary(const predict_result *r, const predict_report *rep, FILE *f);

/* ---- K in sliding windows ---------------------------------------------------------------------- */

/* rft_fit_windows over r's track (def NULL: rft_window_default_def()); *rows malloc'd. path names
 * the file in messages. WC_OK, or the rft status with "FILE: worm ID: --window: what" in err. */
int predict_windows(const predict_result *r, const char *path, const rft_window_def *def, rft_window_row **rows,
                    int *nrows, char *err, size_t errlen);
/* The windows as CSV: t0_s,t1_s,t_mid_s,frames,K,K_estimate,K_lo,K_hi,diverged,resolved (K empty
 * where diverged or not resolved; K_hi "inf" when unbounded). 0 or -1 (write error). */
int predict_windows_csv(const rft_window_row *rows, int n, FILE *f);
/* The windows' K and intervals against time (plot_window_png) as PNG into f. 0 or -1 with err. */
int predict_windows_plot(const rft_window_row *rows, int n, const char *title, FILE *f, char *err, size_t errlen);
/* predict_windows over r (def NULL: defaults), then the table as CSV into csv ("-": stdout,
 * written directly; NULL: none) and the plot (titled by path's base name) into plot (NULL: none),
 * each added to txn (the caller commits it with its other outputs). WC_OK, or a status with err. */
int predict_windows_write(const predict_result *r, const char *path, const rft_window_def *def, const char *csv,
                          const char *plot, wc_txn *txn, char *err, size_t errlen);

/* ---- fitting many files ----------------------------------------------------------------------- */

typedef struct predict_fit_def {
    io_read_def read;          /* worm (NULL: every worm), frames, basis */
    double max_gap_s;          /* as predict_def (1) */
    rft_fit_method method;     /* Brent (default) or Nelder-Mead */
    int body_frame;            /* 1, 0, or -1 = body frame for posture-only input (default) */
    int robust;                /* 1: also the robust estimator (K_robust, diverged_robust) */
    int distances;             /* 1: also the distances predicted at K = 7 and at no slip */
} predict_fit_def;

predict_fit_def predict_fit_default_def(void);

/* One worm's fit (a row of the fit table). */
typedef struct predict_fit_row {
    char worm[64];
    char strain[128];
    int frames;
    double K, fit_error, obs_distance_um, pred_distance_um;
    int diverged;
    double K_lo, K_hi;         /* K's 95 % interval (rft_prediction's ratio_lo/hi; NaN: too short
                                  for one; K_hi INFINITY: no upper bound, "K > K_lo") */
    double K_robust;           /* NaN where the robust estimator cannot tell K to 10 % */
    double K_robust_lo, K_robust_hi; /* its 95 % interval */
    int diverged_robust;
    double distance_k7_um, distance_noslip_um; /* with def->distances */
    char err[512];             /* "" = fitted; else why not (one line, naming the file) */
} predict_fit_row;

/* Fit every worm of file path into *rows (malloc'd, *nrows of them; at least one row: a file
 * that cannot be read gives one error row). Returns 0, or WC_ENOMEM with no rows. */
int predict_fit_file(const char *path, const predict_fit_def *def, predict_fit_row **rows, int *nrows);
/* The rows as table lines (file,worm,strain,frames,K,diverged,fit_error,obs_distance_um,
 * pred_distance_um,error,K_lo,K_hi[,K_robust,diverged_robust,K_robust_lo,K_robust_hi]
 * [,pred_distance_K7_um,pred_distance_noslip_um]), each ending in "\n"; an interval bound with
 * no limit is written "inf", none at all empty. 0 or -1 (write error). */
int predict_fit_csv(const char *path, const predict_fit_row *rows, int nrows, const predict_fit_def *def, FILE *f);
/* The header line of that table (without the task column), ending in "\n". */
const char *predict_fit_header(const predict_fit_def *def);

#ifdef __cplusplus
}
#endif
#endif
