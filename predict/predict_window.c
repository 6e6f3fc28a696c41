/* predict_window.c — K in sliding windows of a predicted recording (predict.h): rft_fit_windows
 * over the track predict_file made, the windows as CSV and as a plot against time
 * (`wormcrawl predict --window S`). */
#define _POSIX_C_SOURCE 200809L
#include "predict/predict.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "plot/plot.h"

int predict_windows(const predict_result *r, const char *path, const rft_window_def *def, rft_window_row **rows,
                    int *nrows, char *err, size_t errlen) {
    *rows = NULL;
    *nrows = 0;
    rft_window_def wd = def ? *def : rft_window_default_def();
    char e[512] = "";
    int rc = rft_fit_windows(&r->track, &wd, rows, nrows, e, sizeof e);
    if (rc != WC_OK) {
        const io_worm *w = r->worm >= 0 && r->worm < r->rec.nworms ? &r->rec.worms[r->worm] : NULL;
        snprintf(err, errlen, "%s: worm %s: --window: %s", path ? path : "input",
                 w ? w->id : "?", e[0] ? e : "the windowed fit failed");
    }
    return rc;
}

int predict_windows_csv(const rft_window_row *r, int n, FILE *f) {
    fputs("t0_s,t1_s,t_mid_s,frames,K,K_estimate,K_lo,K_hi,diverged,resolved\n", f);
    for (int i = 0; i < n; i++) {
        fprintf(f, "%.10g,%.10g,%.10g,%d,", r[i].t0_s, r[i].t1_s, 0.5 * (r[i].t0_s + r[i].t1_s), r[i].frames);
        io_csv_num(f, r[i].K);
        fputc(',', f);
        io_csv_num(f, r[i].estimate);
        fputc(',', f);
        io_csv_num(f, r[i].lo);
        fputc(',', f);
        if (isinf(r[i].hi)) fputs("inf", f);
        else io_csv_num(f, r[i].hi);
        fprintf(f, ",%d,%d\n", r[i].diverged, r[i].resolved);
    }
    return ferror(f) ? -1 : 0;
}

int predict_windows_plot(const rft_window_row *r, int n, const char *title, FILE *f, char *err, size_t errlen) {
    plot_window_point *pp = malloc(sizeof *pp * (size_t)(n > 0 ? n : 1));
    if (!pp) {
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    for (int i = 0; i < n; i++)
        pp[i] = (plot_window_point){0.5 * (r[i].t0_s + r[i].t1_s), r[i].estimate, r[i].lo, r[i].hi, r[i].resolved};
    int rc = plot_window_png(pp, n, title, f, err, errlen);
    free(pp);
    return rc;
}

int predict_windows_write(const predict_result *r, const char *path, const rft_window_def *def, const char *csv,
                          const char *plot, wc_txn *txn, char *err, size_t errlen) {
    rft_window_def wd = def ? *def : rft_window_default_def();
    rft_window_row *wr = NULL;
    int nw = 0;
    int rc = predict_windows(r, path, &wd, &wr, &nw, err, errlen);
    if (rc != WC_OK) return rc;
    FILE *f = NULL;
    if (csv && strcmp(csv, "-") == 0) {
        if (predict_windows_csv(wr, nw, stdout) != 0) rc = wc_fail(WC_EWRITE, err, errlen, "stdout: write failed");
    } else if (csv) {
        if ((rc = wc_txn_file(txn, csv, &f, err, errlen)) == WC_OK && predict_windows_csv(wr, nw, f) != 0)
            rc = wc_fail(WC_EWRITE, err, errlen, "%s: write failed", csv);
    }
    if (rc == WC_OK && plot) {
        char title[600], perr[256];
        snprintf(title, sizeof title, "%s: K in %g s windows%s", wc_path_base(path), wd.window_s,
                 wd.robust ? " (robust estimator)" : "");
        if ((rc = wc_txn_file(txn, plot, &f, err, errlen)) == WC_OK &&
            predict_windows_plot(wr, nw, title, f, perr, sizeof perr) != 0)
            rc = wc_fail(WC_EWRITE, err, errlen, "%s: %s", plot, perr);
    }
    free(wr);
    return rc;
}
