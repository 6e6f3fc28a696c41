/* predict.c — a recording's worm to an RFT prediction: read, pick, preprocess, predict, and the
 * Fig.-2-style figure (predict.h). */
#define _POSIX_C_SOURCE 200809L
#include "predict/predict.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "plot/plot.h"


int predict_read(const char *path, const io_read_def *def, io_recording *rec, char *err, size_t errlen) {
    io_read_def d = def ? *def : io_read_default_def();
    int rc = io_read(path, &d, rec, err, errlen);
    if (rc != WC_OK) return rc;
    /* readers are asked for one worm and a frame limit; make sure that is what we got */
    if (d.worm) {
        int k = io_recording_find(rec, d.worm);
        if (k < 0) {
            snprintf(err, errlen, "%s: --worm: no worm with id '%s'", path, d.worm);
            io_recording_free(rec);
            return WC_EARG;
        }
        io_recording_keep_worm(rec, k);
    }
    if (d.max_frames > 0)
        for (int i = 0; i < rec->nworms; i++)
            if (rec->worms[i].nframes > d.max_frames) rec->worms[i].nframes = d.max_frames;
    return WC_OK;
}

int predict_track(const char *path, const io_worm *w, const rft_preproc_def *pdef, rft_track *tr, char *err,
                  size_t errlen) {
    memset(tr, 0, sizeof *tr);
    if (w->holds != IO_HOLDS_SKELETON || w->npts < 2) {
        snprintf(err, errlen, "%s: worm %s: holds %s data only, no skeletons to predict from", path, w->id,
                 io_holds_name(w->holds));
        return WC_EVALUE;
    }
    rft_preproc_def pd = pdef ? *pdef : rft_preproc_default_def();
    /* normalise by the file's own mean body length when it has one (Worm Tracker 2's
     * worm.morphology.length, as the reference code does); else by the skeletons' mean length */
    if (isfinite(w->length_um) && w->length_um > 0) pd.length_um = w->length_um;
    char rerr[512] = "";
    int rc = rft_preprocess(w->t, w->fps, w->x, w->y, w->nframes, w->npts, &pd, tr, rerr, sizeof rerr);
    if (rc != WC_OK) {
        snprintf(err, errlen, "%s: worm %s: %s", path, w->id, rerr[0] ? rerr : "preprocessing failed");
        rft_track_free(tr);
        return rc;
    }
    if (tr->nseg < 1) {
        snprintf(err, errlen, "%s: worm %s: no stretch of at least %d frames with a skeleton", path, w->id,
                 pd.min_frames);
        rft_track_free(tr);
        return WC_EVALUE;
    }
    return WC_OK;
}

rft_preproc_def predict_preproc_def(const io_read_def *read, double max_gap_s) {
    rft_preproc_def pd = rft_preproc_default_def();
    pd.max_gap_s = max_gap_s;
    /* the reader's limits bound the frame grid too (0 bytes: automatic, from the skeletons read) */
    if (read) {
        pd.limit_frames = read->limit_frames > INT_MAX ? INT_MAX : (int)read->limit_frames;
        pd.limit_bytes = read->limit_bytes;
    }
    return pd;
}

predict_def predict_default_def(void) {
    predict_def d;
    memset(&d, 0, sizeof d);
    d.read = io_read_default_def();
    d.max_gap_s = 1.0;
    d.rft = rft_predict_default_def();
    d.posture_only_ratio = 100.0;
    return d;
}

void predict_result_free(predict_result *r) {
    rft_prediction_free(&r->pred);
    rft_track_free(&r->track);
    io_recording_free(&r->rec);
    memset(r, 0, sizeof *r);
}

int predict_file(const char *path, const predict_def *def, predict_result *r, char *err, size_t errlen) {
    predict_def d = def ? *def : predict_default_def();
    memset(r, 0, sizeof *r);
    int rc = predict_read(path, &d.read, &r->rec, err, errlen);
    if (rc != WC_OK) return rc;
    if (r->rec.nworms < 1) {
        snprintf(err, errlen, "%s: no worms in the file", path);
        return WC_EVALUE;
    }
    if (!d.read.worm)
        for (int i = 0; i < r->rec.nworms; i++)
            if (r->rec.worms[i].holds == IO_HOLDS_SKELETON && r->rec.worms[i].npts >= 2) {
                r->worm = i;
                break;
            }
    const io_worm *w = &r->rec.worms[r->worm];
    if (w->posture_only && d.rft.model == RFT_MODEL_LINEAR && d.rft.fit_ratio && d.posture_only_ratio > 0) {
        /* no observed path to fit K to */
        d.rft.fit_ratio = 0;
        d.rft.ratio = d.posture_only_ratio;
        r->posture_default = 1;
    }
    r->def = d.rft;
    r->fitted = d.rft.model == RFT_MODEL_LINEAR ? d.rft.fit_ratio : d.rft.fit_phi;
    r->body_frame = d.rft.body_frame >= 0 ? d.rft.body_frame : (w->posture_only ? 1 : 0);
    double t0 = wc_now();
    rft_preproc_def pd = predict_preproc_def(&d.read, d.max_gap_s);
    rc = predict_track(path, w, &pd, &r->track, err, errlen);
    char rerr[512] = "";
    if (rc == 0 && (rc = rft_predict(&r->track, &d.rft, w->posture_only, &r->pred, rerr, sizeof rerr)) != WC_OK)
        snprintf(err, errlen, "%s: worm %s: %s", path, w->id, rerr[0] ? rerr : "prediction failed");
    if (rc) return rc; /* r keeps the file and the worm chosen: the caller frees it */
    r->seconds = wc_now() - t0;
    return WC_OK;
}

int predict_write_csv(const rft_prediction *p, FILE *f) {
    fputs("frame,t_s,obs_x_um,obs_y_um,pred_x_um,pred_y_um\n", f);
    for (int r = 0; r < p->nrows; r++) {
        fprintf(f, "%d,", p->frame[r]);
        io_csv_num(f, p->t[r]);
        fputc(',', f);
        io_csv_num(f, p->obs_x[r]);
        fputc(',', f);
        io_csv_num(f, p->obs_y[r]);
        fputc(',', f);
        io_csv_num(f, p->pred_x[r]);
        fputc(',', f);
        io_csv_num(f, p->pred_y[r]);
        fputc('\n', f);
    }
    return ferror(f) ? -1 : 0;
}

/* ---- the figure ------------------------------------------------------------------------------ */

/* Arclength centre of mass (trapezoid rule) of one normalised skeleton. */
static void com(const double *X, const double *Y, int npts, double *cx, double *cy) {
    const double ds = 1.0 / (npts - 1);
    double x = 0, y = 0;
    for (int q = 0; q < npts; q++) {
        double wq = (q == 0 || q == npts - 1) ? 0.5 * ds : ds;
        x += wq * X[q];
        y += wq * Y[q];
    }
    *cx = x;
    *cy = y;
}

/* Nine skeleton snapshots along the prediction (um, the prediction's origin). */
static int make_snapshots(const rft_track *tr, const rft_prediction *p, int posture_only, double **sx,
                          double **sy, int *nsnap) {
    const int npts = tr->npts, want = 9;
    *sx = *sy = NULL;
    *nsnap = 0;
    if (p->nrows < 1 || npts < 2 || tr->nseg < 1 || tr->seg[0].nframes < 1) return 0;
    double *x = malloc(sizeof(double) * (size_t)want * npts), *y = malloc(sizeof(double) * (size_t)want * npts);
    if (!x || !y) {
        free(x);
        free(y);
        return -1;
    }
    const double L = tr->length_um;
    double ox, oy; /* origin: the first frame's centre of mass, as in the prediction */
    com(tr->seg[0].X, tr->seg[0].Y, npts, &ox, &oy);
    int n = 0;
    for (int k = 0; k < want; k++) {
        int r = (int)((double)k * (p->nrows - 1) / (want - 1) + 0.5);
        if (k > 0 && r == 0) continue;
        int s = p->seg[r];
        if (s < 0 || s >= tr->nseg) continue;
        const rft_segment *sg = &tr->seg[s];
        int f = p->frame[r] - sg->first;
        if (f < 0 || f >= sg->nframes) continue;
        const double *X = sg->X + (size_t)f * npts, *Y = sg->Y + (size_t)f * npts;
        double *xo = x + (size_t)n * npts, *yo = y + (size_t)n * npts;
        if (!posture_only) {
            for (int q = 0; q < npts; q++) {
                xo[q] = (X[q] - ox) * L;
                yo[q] = (Y[q] - oy) * L;
            }
        } else {
            /* no observed path: place the posture on the prediction, rotated by its heading */
            double cx, cy;
            com(X, Y, npts, &cx, &cy);
            double th = p->pred_theta && isfinite(p->pred_theta[r]) ? p->pred_theta[r] : 0.0;
            double c = cos(th), sn = sin(th);
            for (int q = 0; q < npts; q++) {
                double dx = (X[q] - cx) * L, dy = (Y[q] - cy) * L;
                xo[q] = p->pred_x[r] + c * dx - sn * dy;
                yo[q] = p->pred_y[r] + sn * dx + c * dy;
            }
        }
        n++;
    }
    *sx = x;
    *sy = y;
    *nsnap = n;
    return 0;
}

static void fmt_k(char *b, size_t n, double k) {
    if (!isfinite(k)) snprintf(b, n, "?");
    else if (k >= 1e4) snprintf(b, n, "%.3g", k);
    else snprintf(b, n, "%.4g", k);
}

/* Draw the figure from the three predictions. */
static int draw_figure(const predict_result *r, const rft_prediction *p7, const rft_prediction *pinf,
                       const double *sx, const double *sy, int nsnap, const char *name, int width, int height,
                       FILE *f, char *err, size_t errlen) {
    const rft_prediction *pred = &r->pred;
    const io_worm *w = &r->rec.worms[r->worm];
    const char *strain = r->rec.strain;
    char lab_main[128], kb[32], title[600], sub[600];
    if (pred->model == RFT_MODEL_LINEAR) {
        fmt_k(kb, sizeof kb, pred->ratio);
        if (r->fitted) snprintf(lab_main, sizeof lab_main, "best fit K = %s%s", kb, pred->diverged ? " (diverged)" : "");
        else snprintf(lab_main, sizeof lab_main, "K = %s", kb);
    } else {
        snprintf(lab_main, sizeof lab_main, "power law, %s\xcf\x86 = %.3g", r->fitted ? "best fit " : "", pred->phi);
    }
    plot_line lines[4];
    int nl = 0;
    memset(lines, 0, sizeof lines);
    if (!w->posture_only)
        lines[nl++] = (plot_line){pred->obs_x, pred->obs_y, pred->seg, pred->nrows, "observed", {0.05, 0.05, 0.05}, 4.5, PLOT_SOLID};
    lines[nl++] = (plot_line){pinf->pred_x, pinf->pred_y, pinf->seg, pinf->nrows, "no slip (K = 10\xe2\x81\xb6)",
                              {0.1, 0.6, 0.25}, 2.6, PLOT_DOTTED};
    lines[nl++] = (plot_line){p7->pred_x, p7->pred_y, p7->seg, p7->nrows, "K = 7", {0.15, 0.4, 0.85}, 2.4, PLOT_DASHED};
    lines[nl++] = (plot_line){pred->pred_x, pred->pred_y, pred->seg, pred->nrows, lab_main, {0.85, 0.15, 0.1}, 2.2, PLOT_SOLID};
    snprintf(title, sizeof title, "%s \xe2\x80\x94 worm %s", name, w->id);
    double dur = pred->nrows > 0 ? pred->t[pred->nrows - 1] - pred->t[0] : 0;
    snprintf(sub, sizeof sub, "%s%s%d frames, %.1f s, %d segment%s%s", strain[0] ? strain : "",
             strain[0] ? " \xc2\xb7 " : "", pred->nrows, dur, pred->nsegments, pred->nsegments == 1 ? "" : "s",
             w->posture_only ? " \xc2\xb7 posture only (body-frame prediction)" : "");
    plot_fig fig = {width, height, title, sub, lines, nl, sx, sy, r->track.npts, nsnap,
                    nsnap > 0 ? "worm at the start (\xe2\x97\x8f head)" : NULL};
    return plot_write_png(&fig, f, err, errlen) == 0 ? WC_OK : WC_EWRITE;
}

int predict_figure(const predict_result *r, const char *path, int width, int height, FILE *f, char *err,
                   size_t errlen) {
    const io_worm *w = &r->rec.worms[r->worm];
    const char *name = strrchr(path, '/') ? strrchr(path, '/') + 1 : path;
    /* the same integration at a fixed linear K: 7 and no slip */
    rft_predict_def d7 = r->def;
    d7.model = RFT_MODEL_LINEAR;
    d7.fit_ratio = 0;
    d7.fit_phi = 0;
    d7.ratio = 7.0;
    rft_predict_def dinf = d7;
    dinf.ratio = 1e6;
    rft_prediction p7, pinf;
    memset(&p7, 0, sizeof p7);
    memset(&pinf, 0, sizeof pinf);
    double *sx = NULL, *sy = NULL;
    int nsnap = 0, rc = WC_OK;
    char rerr[512] = "";
    if ((rc = rft_predict(&r->track, &d7, w->posture_only, &p7, rerr, sizeof rerr)) != WC_OK ||
        (rc = rft_predict(&r->track, &dinf, w->posture_only, &pinf, rerr, sizeof rerr)) != WC_OK) {
        snprintf(err, errlen, "%s: worm %s: %s", path, w->id, rerr[0] ? rerr : "prediction failed");
    } else if (make_snapshots(&r->track, &r->pred, w->posture_only, &sx, &sy, &nsnap) != 0) {
        snprintf(err, errlen, "%s: out of memory", path);
        rc = WC_ENOMEM;
    } else {
        rc = draw_figure(r, &p7, &pinf, sx, sy, nsnap, name, width, height, f, err, errlen);
    }
    free(sx);
    free(sy);
    rft_prediction_free(&p7);
    rft_prediction_free(&pinf);
    return rc;
}
