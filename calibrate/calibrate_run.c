/* calibrate_run.c — the pipeline of `wormcrawl calibrate` (calibrate.h): measure, fit, the fitted
 * gait's eigenworms, compare; and its report, the fit's drive and the recorded and simulated
 * gaits side by side, as a text table or one JSON object (base/'s wc_json). */
#define _POSIX_C_SOURCE 200809L
#include "calibrate/calibrate.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

int calibrate_file(const char *path, const io_read_def *rd, const calibrate_basis *basis, const calibrate_def *def,
                   calibrate_gait *target, calibrate_result *res, calibrate_match *m, char *note, size_t notelen,
                   char *err, size_t errlen) {
    memset(target, 0, sizeof *target);
    memset(res, 0, sizeof *res);
    memset(m, 0, sizeof *m);
    if (note && notelen) note[0] = 0;
    int rc = calibrate_measure_file_window(path, rd, basis, def ? &def->window : NULL, target, err, errlen);
    if (rc == WC_OK) rc = calibrate_fit(target, def, res, err, errlen);
    if (rc != WC_OK) return rc;
    if (basis) {
        /* the fitted scene's gait again, with the eigenworm amplitudes, for the distributions */
        calibrate_gait sim;
        char why[1024] = "";
        if (calibrate_gait_of_scene(&res->sc, basis, &sim, why, sizeof why) == WC_OK) {
            calibrate_gait_free(&res->sim);
            res->sim = sim;
        } else if (note && notelen) {
            snprintf(note, notelen, "eigenworm distributions: %s", why);
        }
    }
    calibrate_compare(target, &res->sim, m, NULL, 0);
    return WC_OK;
}

static void row(FILE *f, const char *name, double rec, double sim, const char *fmt) {
    char a[32], b[32], q[32];
    snprintf(a, sizeof a, isfinite(rec) ? fmt : "-", rec);
    snprintf(b, sizeof b, isfinite(sim) ? fmt : "-", sim);
    snprintf(q, sizeof q, isfinite(rec) && isfinite(sim) && rec != 0 ? "%+.1f %%" : "-", 100 * (sim / rec - 1));
    fprintf(f, "  %-34s %12s %12s %10s\n", name, a, b, q);
}

void calibrate_report_text(FILE *f, const calibrate_gait *t, const calibrate_result *r, const calibrate_match *m) {
    const sim_kinematics *a = &t->kin, *b = &r->sim.kin;
    fprintf(f, "calibrate: %s (worm %s): %s after %d simulation%s (largest difference %.2f %%)\n", t->file, t->worm,
            r->converged ? "converged" : "stopped short of the tolerance", r->iterations,
            r->iterations == 1 ? "" : "s", 100 * r->max_rel_error);
    if (t->windowed) {
        const calibrate_window_used *u = &t->window;
        const char *how = u->mode == CALIBRATE_WINDOW_GIVEN ? "given"
                          : u->state == CALIBRATE_FORWARD
                              ? (u->short_stretch ? "auto: no crawling stretch of 8 s, the longest forward one"
                                                  : "auto: the longest forward-crawling stretch")
                              : (u->short_stretch ? "auto: no crawling stretch of 8 s, the longest reversal"
                                                  : "auto: no forward stretch of 8 s, the longest reversal");
        fprintf(f, "  fitted on %.2f..%.2f s (%s) of %.2f..%.2f s; the recording:", u->t0_s, u->t1_s, how, u->rec_t0_s,
                u->rec_t1_s);
        double tot = 0;
        for (int q = 0; q < CALIBRATE_NSTATES; q++) tot += u->seconds[q];
        const int order[CALIBRATE_NSTATES] = {CALIBRATE_FORWARD, CALIBRATE_REVERSAL, CALIBRATE_TURN, CALIBRATE_PAUSE,
                                              CALIBRATE_UNCLEAR};
        for (int q = 0; q < CALIBRATE_NSTATES; q++)
            fprintf(f, "%s %s %.0f %% (%d)", q ? "," : "", calibrate_state_name((calibrate_state)order[q]),
                    tot > 0 ? 100 * u->seconds[order[q]] / tot : 0.0, u->runs[order[q]]);
        fputc('\n', f);
    }
    fprintf(f, "  drive: %s wave, %.4g Hz, wavelength %.4g L, %.4g /L x profile %.3g, %.3g, %.3g at s = 0.1, 0.5, 0.9\n",
            r->direction < 0 ? "reversal (tail -> head)" : "forward (head -> tail)", r->frequency_hz, r->wavelength_L,
            r->amplitude_per_L, r->knots[0], r->knots[1], r->knots[2]);
    fprintf(f, "  %-34s %12s %12s %10s\n", "measure", "recording", "simulated", "sim/rec");
    row(f, "frequency_hz (fitted)", a->frequency_hz, b->frequency_hz, "%.4g");
    row(f, "wavelength_body_lengths (fitted)", a->wavelength_body_lengths, b->wavelength_body_lengths, "%.4g");
    row(f, "head_amplitude_per_L (fitted)", t->amp_head_per_L, r->sim.amp_head_per_L, "%.4g");
    row(f, "tail_amplitude_per_L (fitted)", t->amp_tail_per_L, r->sim.amp_tail_per_L, "%.4g");
    for (int k = 0; k < CALIBRATE_NKNOTS; k++) {
        char nm[64];
        snprintf(nm, sizeof nm, "amplitude at s = %.1f (fitted)", CALIBRATE_KNOT_S(k));
        row(f, nm, t->knot_per_L[k], r->sim.knot_per_L[k], "%.4g");
    }
    row(f, "mean_amplitude_per_L", t->amp_mean_per_L, r->sim.amp_mean_per_L, "%.4g");
    row(f, "curvature_amplitude_per_L", a->curvature_amplitude_per_L, b->curvature_amplitude_per_L, "%.4g");
    row(f, "mean_speed_um_s", a->mean_speed_um_s, b->mean_speed_um_s, "%.4g");
    row(f, "slip", a->slip, b->slip, "%.4g");
    if (m->kymo_ok)
        fprintf(f, "  kymogram correlation %.3f (lag %.3g s, overlap %.3g s; RMS curvature difference %.3g /L)\n",
                m->kymo.correlation, m->kymo.lag_s, m->kymo.overlap_s, m->kymo.rms_diff_per_L);
    if (m->eigen_ok)
        for (int k = 0; k < CALIBRATE_NEIGEN; k++)
            fprintf(f, "  eigenworm a%d: recording median %+.3f (5-95 %% %+.3f..%+.3f), simulated %+.3f (%+.3f..%+.3f), KS %.3f\n",
                    k + 1, m->a[k].p50, m->a[k].p05, m->a[k].p95, m->b[k].p50, m->b[k].p05, m->b[k].p95, m->ks[k]);
    else
        fprintf(f, "  eigenworm distributions: SKIP: no eigenworm basis (--basis eigenWorms.mat)\n");
}

void calibrate_report_json(FILE *f, const calibrate_gait *t, const calibrate_result *r, const calibrate_match *m,
                           const char *scene_out) {
    wc_json j;
    wc_json_begin(&j, wc_write_stdio, f);
    wc_json_obj(&j);
    wc_json_kstr(&j, "recording", t->file);
    wc_json_kstr(&j, "worm", t->worm);
    wc_json_kstr(&j, "scene", scene_out);
    wc_json_kbool(&j, "converged", r->converged);
    wc_json_kint(&j, "iterations", r->iterations);
    wc_json_knum(&j, "max_rel_error", r->max_rel_error);
    wc_json_key(&j, "window");
    if (t->windowed) {
        const calibrate_window_used *u = &t->window;
        wc_json_obj(&j);
        wc_json_kstr(&j, "mode", u->mode == CALIBRATE_WINDOW_GIVEN ? "given" : "auto");
        wc_json_knum(&j, "t0_s", u->t0_s);
        wc_json_knum(&j, "t1_s", u->t1_s);
        wc_json_kstr(&j, "stretch", u->mode == CALIBRATE_WINDOW_GIVEN ? "given" : calibrate_state_name(u->state));
        wc_json_kbool(&j, "short_stretch", u->short_stretch);
        wc_json_knum(&j, "recording_t0_s", u->rec_t0_s);
        wc_json_knum(&j, "recording_t1_s", u->rec_t1_s);
        wc_json_key(&j, "timeline_s");
        wc_json_obj(&j);
        for (int q = 0; q < CALIBRATE_NSTATES; q++) wc_json_knum(&j, calibrate_state_name((calibrate_state)q), u->seconds[q]);
        wc_json_obj_end(&j);
        wc_json_key(&j, "timeline_runs");
        wc_json_obj(&j);
        for (int q = 0; q < CALIBRATE_NSTATES; q++) wc_json_kint(&j, calibrate_state_name((calibrate_state)q), u->runs[q]);
        wc_json_obj_end(&j);
        wc_json_obj_end(&j);
    } else {
        wc_json_null(&j);
    }
    wc_json_kstr(&j, "direction", r->direction < 0 ? "reversal" : "forward");
    wc_json_knum(&j, "frequency_hz", r->frequency_hz);
    wc_json_knum(&j, "wavelength_L", r->wavelength_L);
    wc_json_knum(&j, "amplitude_per_L", r->amplitude_per_L);
    wc_json_knum(&j, "tail_ratio", r->tail_ratio);
    wc_json_key(&j, "profile_knots_s");
    wc_json_arr(&j);
    for (int k = 0; k < CALIBRATE_NKNOTS; k++) wc_json_num(&j, CALIBRATE_KNOT_S(k));
    wc_json_arr_end(&j);
    wc_json_key(&j, "profile");
    wc_json_arr(&j);
    for (int k = 0; k < CALIBRATE_NKNOTS; k++) wc_json_num(&j, r->knots[k]);
    wc_json_arr_end(&j);
    const calibrate_gait *g[2] = {t, &r->sim};
    const char *names[2] = {"recorded", "simulated"};
    for (int i = 0; i < 2; i++) {
        wc_json_key(&j, names[i]);
        wc_json_obj(&j);
        wc_json_knum(&j, "frequency_hz", g[i]->kin.frequency_hz);
        wc_json_knum(&j, "wavelength_body_lengths", g[i]->kin.wavelength_body_lengths);
        wc_json_knum(&j, "head_amplitude_per_L", g[i]->amp_head_per_L);
        wc_json_knum(&j, "tail_amplitude_per_L", g[i]->amp_tail_per_L);
        wc_json_knum(&j, "mean_amplitude_per_L", g[i]->amp_mean_per_L);
        wc_json_key(&j, "profile_knots_per_L");
        wc_json_arr(&j);
        for (int k = 0; k < CALIBRATE_NKNOTS; k++) wc_json_num(&j, g[i]->knot_per_L[k]);
        wc_json_arr_end(&j);
        wc_json_knum(&j, "curvature_amplitude_per_L", g[i]->kin.curvature_amplitude_per_L);
        wc_json_knum(&j, "mean_speed_um_s", g[i]->kin.mean_speed_um_s);
        wc_json_knum(&j, "slip", g[i]->kin.slip);
        wc_json_obj_end(&j);
    }
    wc_json_knum(&j, "kymogram_correlation", m->kymo_ok ? m->kymo.correlation : NAN);
    wc_json_key(&j, "eigenworm_ks");
    if (m->eigen_ok) {
        wc_json_arr(&j);
        for (int k = 0; k < CALIBRATE_NEIGEN; k++) wc_json_num(&j, m->ks[k]);
        wc_json_arr_end(&j);
    } else {
        wc_json_null(&j);
    }
    wc_json_obj_end(&j);
    wc_json_end(&j);
    fputc('\n', f);
}
