/* scene_run.c — a scene from file to recording and measures: build the model, create a state,
 * run it, measure the gait (scene.h). The one pipeline behind `wormcrawl run`, every task of
 * `wormcrawl sweep` and `wormcrawl render SCENE`; plain structs in, a caller-owned result out. */
#define _POSIX_C_SOURCE 200809L
#include "scenes/scene.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

scene_run_def scene_run_default_def(void) {
    scene_run_def d;
    memset(&d, 0, sizeof d);
    d.measure = 1;
    return d;
}

static void kin_unknown(sim_kinematics *k) {
    memset(k, 0, sizeof *k);
    k->duration_s = k->length_um = k->frequency_hz = k->wavelength_body_lengths = NAN;
    k->curvature_amplitude_per_L = k->amplitude = k->mean_speed_um_s = k->slip = NAN;
    k->heading_change_deg = k->min_head_tail_distance_body_lengths = k->path_length_um = NAN;
}

int scene_run(const scene *sc, const scene_run_def *def, scene_result *out, char *err, size_t errlen) {
    memset(out, 0, sizeof *out);
    kin_unknown(&out->kin);
    scene_run_def d = def ? *def : scene_run_default_def();
    const char *where = sc->path[0] ? sc->path : sc->name;
    int rc = scene_build(sc, &out->model, err, errlen);
    if (rc) return rc;
    rc = sim_state_create(out->model, &out->state, err, errlen);
    if (rc == 0) {
        double seconds = d.seconds > 0 && d.seconds < sc->seconds ? d.seconds : sc->seconds;
        sim_run_def rd = {seconds, sc->fps, sc->npts};
        double t0 = wc_now();
        rc = sim_run(out->model, out->state, &rd, &out->rec, err, errlen);
        out->wall_s = wc_now() - t0;
    }
    if (rc) {
        wc_wrap(rc, err, errlen, where, NULL, err); /* sim's own code and message */
        scene_result_free(out);
        return rc;
    }
    if (d.measure) {
        const sim_recording *r = &out->rec;
        sim_kin_def kd = sim_kinematics_default_def();
        kd.radius_um = sim_model_def(out->model)->body.radius_um; /* the self-overlap's tube */
        out->kin_status = sim_kinematics_measure(r->t, r->x, r->y, r->nframes, r->npts, 0, &kd, &out->kin,
                                                 out->kin_err, sizeof out->kin_err);
    }
    return WC_OK;
}

void scene_result_free(scene_result *r) {
    sim_recording_free(&r->rec);
    sim_state_free(r->state);
    sim_model_free(r->model);
    memset(r, 0, sizeof *r);
    kin_unknown(&r->kin);
}
