/* robust_matrix.c — the test set of the noise-robust K estimator (robust_matrix.h). */
#define _DEFAULT_SOURCE
#include "robust_matrix.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/io.h"
#include "rft/rft.h"
#include "synth.h"
#include "testutil.h"

#define WIN 3000
#define MAXWIN 16

static const char *k_recs[4] = {"N2_2010-10-01___11_43_48", "goa-1_2010-02-26___11_43_28",
                                "unc-1_2011-10-04___13_18_41", "N2_2011-03-09___15_15_59"};
#define HELD_REC 3   /* a whole held-out recording */
#define HELD_WIN 4   /* the held-out window (frame 12000) of the others */

/* distance moved by the posture window at K (posture-only prediction, converged in time), um */
static double dist_at(const double *x, const double *y, int nf, int np, double K) {
    rft_track tr;
    char err[256];
    if (rft_preprocess(NULL, 30, x, y, nf, np, NULL, &tr, err, sizeof err) != WC_OK) return NAN;
    rft_predict_def d = rft_predict_default_def();
    d.fit_ratio = 0;
    d.ratio = K;
    rft_prediction p;
    double v = rft_predict(&tr, &d, 1, &p, err, sizeof err) == WC_OK ? p.pred_distance_um : NAN;
    rft_prediction_free(&p);
    rft_track_free(&tr);
    return v;
}

int rm_run(int heldout, int quick, rm_case **out) {
    *out = NULL;
    const double Ks[6] = {5, 10, 20, 50, 100, 200}, noise[4] = {0, 1, 2, 5};
    int cap = 512, n = 0;
    rm_case *cs = malloc(sizeof *cs * (size_t)cap);
    if (!cs) return -1;
    for (int r = 0; r < 4; r++) {
        if (!heldout && r == HELD_REC) continue;
        char rel[128];
        snprintf(rel, sizeof rel, "eigenworms/%s.mat", k_recs[r]);
        const char *path = tu_shared(rel);
        if (!path) {
            free(cs);
            return -1;
        }
        io_recording rec;
        char err[512];
        if (io_read(path, NULL, &rec, err, sizeof err) != WC_OK) {
            fprintf(stderr, "%s\n", err);
            free(cs);
            return -1;
        }
        const io_worm *w = &rec.worms[0];
        const int np = w->npts, nwin = w->nframes / WIN < MAXWIN ? w->nframes / WIN : MAXWIN;
        double dist[MAXWIN];
        int order[MAXWIN], nc = 0;
        /* the held-out run takes the one held window of the development recordings: only its
         * distance is needed there (the ranking below picks the development set's windows) */
        const int rank = !heldout || r == HELD_REC;
        for (int k = 0; k < nwin; k++) {
            dist[k] = rank || k == HELD_WIN ? dist_at(w->x + (size_t)k * WIN * np, w->y + (size_t)k * WIN * np, WIN, np, 50)
                                            : NAN;
            if (r == HELD_REC || k != HELD_WIN) order[nc++] = k;
        }
        for (int i = 0; i < nc; i++) /* candidates by distance at K = 50 */
            for (int j = i + 1; j < nc; j++)
                if (dist[order[j]] < dist[order[i]]) {
                    int t = order[i];
                    order[i] = order[j];
                    order[j] = t;
                }
        int sel[3], ns = 0;
        if (!heldout || r == HELD_REC) {
            sel[ns++] = order[0];
            sel[ns++] = order[nc / 2];
            sel[ns++] = order[nc - 1];
        } else {
            sel[ns++] = HELD_WIN;
        }
        const int nf = quick ? WIN / 2 : WIN;
        double *mx = malloc(sizeof(double) * (size_t)nf * np), *my = malloc(sizeof(double) * (size_t)nf * np);
        double *nx = malloc(sizeof(double) * (size_t)nf * np), *ny = malloc(sizeof(double) * (size_t)nf * np);
        for (int si = 0; si < ns && mx && my && nx && ny; si++) {
            const int k = sel[si];
            const double *x = w->x + (size_t)k * WIN * np, *y = w->y + (size_t)k * WIN * np;
            for (int a = 0; a < 6; a++) {
                if (quick && Ks[a] != 10 && Ks[a] != 100) continue;
                if (synth_move_body(x, y, np, nf, 30, Ks[a], 1.5, mx, my) != 0) continue;
                for (int b = 0; b < 4; b++) {
                    if (quick && noise[b] != 0 && noise[b] != 2) continue;
                    memcpy(nx, mx, sizeof(double) * (size_t)nf * np);
                    memcpy(ny, my, sizeof(double) * (size_t)nf * np);
                    unsigned long long seed = 1000003ULL * (r + 1) + 7919ULL * k + 104729ULL * a + 31ULL * b;
                    synth_noise(nx, nf * np, noise[b], &seed);
                    synth_noise(ny, nf * np, noise[b], &seed);
                    rft_track tr;
                    if (rft_preprocess(NULL, 30, nx, ny, nf, np, NULL, &tr, err, sizeof err) != WC_OK) continue;
                    rft_predict_def d = rft_predict_default_def();
                    d.interval = 0; /* the reference objective's K only: its interval is not used */
                    rft_prediction p;
                    rm_case c;
                    memset(&c, 0, sizeof c);
                    c.rec = k_recs[r];
                    c.window = k;
                    c.dist_um = dist[k];
                    c.K = Ks[a];
                    c.noise_um = noise[b];
                    c.k_ref = NAN;
                    if (rft_predict(&tr, &d, 0, &p, err, sizeof err) == WC_OK) {
                        c.k_ref = p.diverged ? INFINITY : p.ratio;
                        rft_prediction_free(&p);
                    }
                    rft_fit_result res;
                    rft_robust_info inf;
                    c.estimate = c.value = c.lo = c.hi = NAN;
                    if (rft_fit_linear_robust_ex(&tr, NULL, NULL, &res, &inf) == WC_OK) {
                        c.estimate = inf.estimate;
                        c.value = res.value;
                        c.lo = res.lo;
                        c.hi = res.hi;
                        c.resolved = res.resolved;
                        c.noise_est_um = inf.noise_um;
                    }
                    rft_track_free(&tr);
                    if (n == cap) {
                        rm_case *g = realloc(cs, sizeof *cs * (size_t)(cap *= 2));
                        if (!g) break;
                        cs = g;
                    }
                    cs[n++] = c;
                }
            }
        }
        free(mx);
        free(my);
        free(nx);
        free(ny);
        io_recording_free(&rec);
    }
    *out = cs;
    return n;
}

int rm_check(const rm_case *c, int n, const char *title, double min_low_resolved, int *nresolved, int *ncovered,
             int *ncov_cases) {
    int bad = 0, nres = 0, ncov = 0, ncc = 0, nlow = 0, nlow_res = 0, nf_bad = 0, nan_bad = 0;
    double worst = 0, worst_nf = 0;
    print_message("%s: %d cases (truth K, noise um: reference K | robust value [95 %% interval])\n", title, n);
    for (int i = 0; i < n; i++) {
        const rm_case *x = &c[i];
        double er = x->estimate / x->K - 1, eref = x->k_ref / x->K - 1;
        int cov = isfinite(x->lo) && x->lo <= x->K && x->K <= x->hi;
        print_message("  %-28s w%d (%5.0f um) K %3g n %g: ref %8.4g (%+7.1f%%) | %s %7.4g (%+6.1f%%) [%.4g, %.4g]%s\n",
                      x->rec, x->window, x->dist_um, x->K, x->noise_um, x->k_ref, 100 * eref,
                      x->resolved ? "K =" : "no K, est.", x->estimate, 100 * er, x->lo, x->hi,
                      isfinite(x->lo) ? (cov ? "" : " (misses K)") : " (no interval)");
        if (x->resolved) {
            nres++;
            worst = fmax(worst, fabs(er));
            if (!(fabs(er) <= 0.10)) bad++;
            if (!isfinite(x->value)) nan_bad++;
        } else if (!isnan(x->value)) {
            nan_bad++; /* it must say it cannot tell, not return a number */
        }
        if (x->noise_um == 0) {
            worst_nf = fmax(worst_nf, fabs(er));
            if (!(fabs(er) <= fabs(eref) + 0.02)) nf_bad++;
        } else if (isfinite(x->lo)) {
            ncc++;
            ncov += cov;
        }
        if (x->noise_um <= 2) {
            nlow++;
            nlow_res += x->resolved;
        }
    }
    print_message("%s: resolved %d of %d (largest error %.1f %%, over 10 %%: %d); noise-free: largest error %.2f %%, "
                  "worse than the reference + 2 %%: %d; interval covers K in %d of %d noisy cases (%.1f %%); "
                  "<= 2 um resolved %d of %d\n",
                  title, nres, n, 100 * worst, bad, 100 * worst_nf, nf_bad, ncov, ncc, ncc ? 100.0 * ncov / ncc : 0.0,
                  nlow_res, nlow);
    if (nresolved) *nresolved = nres;
    if (ncovered) *ncovered = ncov;
    if (ncov_cases) *ncov_cases = ncc;
    int ok = n > 0 && bad == 0 && nf_bad == 0 && nan_bad == 0 && ncc > 0 && ncov >= 0.9 * ncc && nlow_res >= min_low_resolved * nlow;
    return ok ? 0 : -1;
}
