/* scene_run.c — a scene from file to recording and measures: build the model, create a state,
 * run it, measure the gait (scene.h). The one pipeline behind `wormcrawl run`, every task of
 * `wormcrawl sweep` and `wormcrawl render SCENE`; plain structs in, a caller-owned result out. */
#define _POSIX_C_SOURCE 200809L
#include "scenes/scene.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/io.h"
#include "wormcrawl.h"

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

int scene_result_write_wcon(const scene *sc, const scene_result *res, const char *settings, wc_write_fn fn,
                            void *ctx, char *err, size_t errlen) {
    const sim_model *m = res->model;
    const sim_recording *r = &res->rec;
    /* a borrowed view: the recording's arrays stay the simulation's, only the widths are ours */
    io_recording rec;
    memset(&rec, 0, sizeof rec);
    io_worm w;
    memset(&w, 0, sizeof w);
    snprintf(rec.format, sizeof rec.format, "wcon");
    rec.nworms = 1;
    rec.worms = &w;
    rec.t_to_s = 1.0;
    rec.xy_to_um = 1.0;
    rec.nchunks = 1;
    snprintf(w.id, sizeof w.id, "1");
    w.nframes = r->nframes;
    w.npts = r->npts;
    w.t = r->t;
    w.x = r->x;
    w.y = r->y;
    w.cx = r->cm_x;
    w.cy = r->cm_y;
    w.fps = sc->fps;
    w.length_um = sim_model_def(m)->body.length_um;
    w.holds = IO_HOLDS_SKELETON;
    snprintf(w.head, sizeof w.head, "L");
    snprintf(w.ventral, sizeof w.ventral, "CW");
    /* widths (twice the body's radius at each point) give the file its contours */
    size_t np = (size_t)r->npts, nw = (size_t)r->nframes * np;
    w.width_um = malloc((nw ? nw : 1) * sizeof *w.width_um);
    if (!w.width_um) return wc_fail(WC_ENOMEM, err, errlen, "worm.wcon: out of memory");
    sim_body_radius_profile(&sim_model_def(m)->body, r->npts, w.width_um);
    for (size_t k = nw; k-- > 0;) w.width_um[k] = 2.0 * w.width_um[k % np];
    /* the metadata through a JSON writer: a scene name is any text (quotes included) */
    char protocol[512];
    snprintf(protocol, sizeof protocol,
             "simulated by wormcrawl run (ODE body, resistive-force drag): scene %s, %d segments, K = %g", sc->name,
             sim_model_segments(m), sim_model_def(m)->drag.ratio);
    wc_json_doc doc;
    wc_json *g = wc_json_doc_open(&doc);
    wc_json_obj(g);
    wc_json_key(g, "protocol"); wc_json_str(g, protocol);
    /* WCON's metadata "media" names what the worm moved in (rft/'s medium table) */
    const char *media = sim_model_def(m)->drag.medium;
    if (media[0]) {
        wc_json_key(g, "media"); wc_json_str(g, media);
    }
    wc_json_key(g, "software");
    wc_json_obj(g);
    wc_json_key(g, "name"); wc_json_str(g, "wormcrawl run");
    wc_json_key(g, "version"); wc_json_str(g, WORMCRAWL_VERSION);
    wc_json_key(g, "settings");
    wc_json_embed(g, settings); /* null when missing */
    wc_json_obj_end(g);
    wc_json_obj_end(g);
    char *meta = wc_json_doc_take(&doc);
    if (!meta) {
        free(w.width_um);
        return wc_fail(WC_ENOMEM, err, errlen, "worm.wcon: out of memory");
    }
    rec.metadata_json = meta;
    int rc = io_write_wcon(&rec, fn, ctx, err, errlen);
    free(meta);
    free(w.width_um);
    return rc;
}

int scene_result_write_summary(const scene *sc, const scene_result *res, const char *settings, wc_write_fn fn,
                               void *ctx) {
    const sim_model *m = res->model;
    const sim_state *st = res->state;
    const sim_recording *r = &res->rec;
    const sim_kinematics *k = &res->kin;
    const double wall = res->wall_s;
    const sim_def *d = sim_model_def(m);
    const neuro_def *nd = neuro_model_def(sim_model_neuro(m));
    wc_json j, *g = &j;
    wc_json_begin(g, fn, ctx);
    wc_json_obj(g);
    wc_json_key(g, "scene"); wc_json_str(g, sc->name);
    wc_json_key(g, "scene_file"); wc_json_str(g, sc->path[0] ? sc->path : NULL);
    wc_json_key(g, "segments"); wc_json_int(g, sim_model_segments(m));
    {
        /* the medium (rft/'s table): renderers draw a liquid or an agar plate from it */
        rft_medium md;
        int have = d->drag.medium[0] && rft_medium_lookup(d->drag.medium, &md, NULL, 0) == WC_OK;
        wc_json_key(g, "medium"); wc_json_str(g, have ? md.name : NULL);
        wc_json_key(g, "medium_kind"); wc_json_str(g, have ? rft_medium_kind_name(md.kind) : NULL);
        wc_json_key(g, "viscosity_mPa_s"); wc_json_num(g, have ? md.viscosity_mPa_s : NAN);
        wc_json_key(g, "agar_pct"); wc_json_num(g, have ? md.agar_pct : NAN);
        /* false when the scene set the drag by hand (alpha_t, ratio, a K path, the power law) */
        int from = have && d->drag.law == SIM_DRAG_LINEAR &&
                   fabs(sim_drag_alpha_t(&d->drag) / md.alpha_t_Ns_m2 - 1) < 1e-12 &&
                   fabs(d->drag.ratio * md.alpha_t_Ns_m2 / md.alpha_n_Ns_m2 - 1) < 1e-12;
        wc_json_key(g, "drag_from_medium"); wc_json_bool(g, from);
    }
    wc_json_key(g, "drag_law"); wc_json_str(g, d->drag.law == SIM_DRAG_POWER ? "power" : "linear");
    wc_json_key(g, "ratio"); wc_json_num(g, d->drag.law == SIM_DRAG_LINEAR ? d->drag.ratio : NAN);
    wc_json_key(g, "alpha_n_Ns_m2");
    wc_json_num(g, d->drag.law == SIM_DRAG_LINEAR ? d->drag.ratio * sim_drag_alpha_t(&d->drag) : NAN);
    wc_json_key(g, "alpha_t_Ns_m2"); wc_json_num(g, d->drag.law == SIM_DRAG_LINEAR ? sim_drag_alpha_t(&d->drag) : NAN);
    wc_json_key(g, "proprioception"); wc_json_int(g, nd->proprio.enabled);
    wc_json_key(g, "sim_seconds"); wc_json_num(g, r->sim_seconds);
    wc_json_key(g, "wall_seconds"); wc_json_num(g, wall);
    wc_json_key(g, "realtime_factor"); wc_json_num(g, wall > 0 ? r->sim_seconds / wall : NAN);
    wc_json_key(g, "steps"); wc_json_int(g, r->steps);
    wc_json_key(g, "dt_s"); wc_json_num(g, sim_model_dt(m));
    wc_json_key(g, "frames"); wc_json_int(g, r->nframes);
    wc_json_key(g, "fps"); wc_json_num(g, sc->fps);
    wc_json_key(g, "mean_speed_um_s"); wc_json_num(g, k->mean_speed_um_s);
    wc_json_key(g, "frequency_hz"); wc_json_num(g, k->frequency_hz);
    wc_json_key(g, "wavelength_body_lengths"); wc_json_num(g, k->wavelength_body_lengths);
    wc_json_key(g, "amplitude"); wc_json_num(g, k->amplitude);
    wc_json_key(g, "curvature_amplitude_per_L"); wc_json_num(g, k->curvature_amplitude_per_L);
    wc_json_key(g, "wave_direction"); wc_json_int(g, k->wave_direction);
    wc_json_key(g, "slip"); wc_json_num(g, k->slip);
    wc_json_key(g, "analytic_slip");
    wc_json_num(g, d->drag.law == SIM_DRAG_LINEAR && isfinite(k->amplitude) ? sim_analytic_slip(k->amplitude, d->drag.ratio) : NAN);
    wc_json_key(g, "heading_change_deg"); wc_json_num(g, k->heading_change_deg);
    wc_json_key(g, "min_head_tail_distance_body_lengths"); wc_json_num(g, k->min_head_tail_distance_body_lengths);
    wc_json_key(g, "head_tail_contact_s"); wc_json_num(g, k->head_tail_contact_s);
    {
        /* self-contact: how far the written body passes through itself (sim_skeleton_overlap
         * with the body's own radius), and what the contact stage did */
        const sim_def *sd = sim_model_def(m);
        int last;
        long csteps, rewinds;
        double cap;
        sim_state_contacts(st, &last, &csteps, &rewinds, &cap);
        wc_json_key(g, "max_overlap_um"); wc_json_num(g, k->max_overlap_um);
        wc_json_key(g, "max_overlap_fraction"); wc_json_num(g, k->max_overlap_um / (2.0 * sd->body.radius_um));
        wc_json_key(g, "max_overlap_t_s"); wc_json_num(g, k->max_overlap_t_s);
        wc_json_key(g, "contact_enabled"); wc_json_num(g, sd->contact.enabled);
        wc_json_key(g, "contact_steps"); wc_json_num(g, (double)csteps);
        wc_json_key(g, "contact_rewinds"); wc_json_num(g, (double)rewinds);
    }
    wc_json_key(g, "path_length_um"); wc_json_num(g, k->path_length_um);
    wc_json_key(g, "body_length_um"); wc_json_num(g, k->length_um);
    double se, pw, pmax;
    sim_state_health_max(st, &se, &pw);
    sim_model_limits(m, &pmax, NULL);
    wc_json_key(g, "max_shape_error_per_L"); wc_json_num(g, se);
    wc_json_key(g, "max_drag_power_W"); wc_json_num(g, pw);
    wc_json_key(g, "drag_power_limit_W"); wc_json_num(g, pmax);
    wc_json_key(g, "timeline");
    wc_json_arr(g);
    for (int i = 0; i < nd->nevents; i++) {
        wc_json_obj(g);
        wc_json_key(g, "start_s"); wc_json_num(g, nd->events[i].start_s);
        wc_json_key(g, "behaviour"); wc_json_str(g, neuro_behaviour_name(nd->events[i].behaviour));
        wc_json_obj_end(g);
    }
    wc_json_arr_end(g);
    wc_json_key(g, "settings");
    wc_json_embed(g, settings); /* null when missing or damaged */
    wc_json_obj_end(g);
    wc_json_raw(g, "\n", 1);
    return wc_json_end(g);
}
