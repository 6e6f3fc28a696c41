/* test_sim_turns.c — turning behaviours and posture replay:
 *   - omega.scene (and the delta turn): the head sweeps back and touches the tail region (last
 *     20 % of the body: within 0.05 L for at least 0.3 s), which it was nowhere near before,
 *     the heading changes by 90-180 deg, and the head keeps swinging through the turn;
 *   - escape.scene: forward (head first), then reversal (tail first), then an omega turn (head
 *     to tail, new heading), then forward again, in that order;
 *   - replay-omega.scene: the joints follow the recorded kymogram (angles compared with the
 *     file, read independently) and the drag moves the body through the recorded omega turn.
 * Displacements are measured here from the centroid and the body axis directly, over whole
 * undulation periods, not through sim_kinematics_measure. Runs are 14-19 s of simulated time,
 * about a quarter of a second of wall time each. */
#define _DEFAULT_SOURCE
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/io.h"
#include "scenes/scene.h"
#include "sim/sim.h"
#include "testutil.h"

static sim_model *build(const char *name, const char *const *sets, int nsets, scene *sc) {
    char err[1024];
    scene_default(sc);
    int rc = scene_load(tu_scene(name), sc, err, sizeof err);
    if (rc) print_message("%s\n", err);
    assert_int_equal(rc, WC_OK);
    for (int i = 0; i < nsets; i++) {
        rc = scene_set(sc, sets[i], err, sizeof err);
        if (rc) print_message("%s\n", err);
        assert_int_equal(rc, WC_OK);
    }
    sim_model *m = NULL;
    rc = scene_build(sc, &m, err, sizeof err);
    if (rc) print_message("%s\n", err);
    assert_int_equal(rc, WC_OK);
    return m;
}

static void run(const char *name, const char *const *sets, int nsets, sim_recording *r) {
    scene sc;
    sim_model *m = build(name, sets, nsets, &sc);
    sim_state *s = NULL;
    char err[512];
    assert_int_equal(sim_state_create(m, &s, err, sizeof err), WC_OK);
    sim_run_def rd = {sc.seconds, sc.fps, sc.npts};
    int rc = sim_run(m, s, &rd, r, err, sizeof err);
    if (rc) print_message("%s\n", err);
    assert_int_equal(rc, WC_OK);
    sim_state_free(s);
    sim_model_free(m);
}

static int frame_at(const sim_recording *r, double t) {
    int i = (int)lround(t * 30.0);
    assert_true(i >= 0 && i < r->nframes);
    assert_true(fabs(r->t[i] - t) < 1e-9 + 0.5 / 30.0);
    return i;
}

/* mean direction (unit vector) of the body axis over [a, b] */
static double mean_heading(const sim_recording *r, double a, double b) {
    double sx = 0, sy = 0;
    for (int i = frame_at(r, a); i <= frame_at(r, b); i++) {
        double h = sim_skeleton_heading(r->x + (size_t)i * r->npts, r->y + (size_t)i * r->npts, r->npts);
        sx += cos(h);
        sy += sin(h);
    }
    return atan2(sy, sx);
}

/* signed speed over [a, b]: centroid displacement along the mean body axis, um/s */
static double axial_speed(const sim_recording *r, double a, double b) {
    int i = frame_at(r, a), j = frame_at(r, b);
    double h = mean_heading(r, a, b);
    return ((r->cm_x[j] - r->cm_x[i]) * cos(h) + (r->cm_y[j] - r->cm_y[i]) * sin(h)) / (r->t[j] - r->t[i]);
}

/* closest approach of the head (point 0) to the last 20 % of the body over [a, b], L */
static double head_tail(const sim_recording *r, double a, double b) {
    double best = INFINITY;
    int np = r->npts, p0 = (int)ceil(0.8 * (np - 1));
    for (int i = frame_at(r, a); i <= frame_at(r, b); i++) {
        const double *x = r->x + (size_t)i * np, *y = r->y + (size_t)i * np;
        for (int p = p0; p < np; p++) best = fmin(best, hypot(x[p] - x[0], y[p] - y[0]));
    }
    return best / 1000.0; /* the scenes' body is 1000 um long */
}

static double wrapdeg(double a) { return remainder(a, 2 * M_PI) * 180.0 / M_PI; }

/* longest time (s) within [a, b] that the head stays within 0.05 L of the tail region */
static double contact_time(const sim_recording *r, double a, double b) {
    int np = r->npts, p0 = (int)ceil(0.8 * (np - 1));
    double best = 0, t0 = NAN;
    for (int i = frame_at(r, a); i <= frame_at(r, b); i++) {
        const double *x = r->x + (size_t)i * np, *y = r->y + (size_t)i * np;
        double d = INFINITY;
        for (int p = p0; p < np; p++) d = fmin(d, hypot(x[p] - x[0], y[p] - y[0]));
        if (d / 1000.0 <= 0.05) {
            if (isnan(t0)) t0 = r->t[i];
            best = fmax(best, r->t[i] - t0);
        } else
            t0 = NAN;
    }
    return best;
}

/* sign changes of the head's curvature (joint angle of the first points) within [a, b] */
static int head_swings(const sim_recording *r, double a, double b) {
    int np = r->npts, n = 0, prev = 0;
    for (int i = frame_at(r, a); i <= frame_at(r, b); i++) {
        const double *x = r->x + (size_t)i * np, *y = r->y + (size_t)i * np;
        double h0 = atan2(y[0] - y[3], x[0] - x[3]), h1 = atan2(y[3] - y[6], x[3] - x[6]);
        double k = remainder(h0 - h1, 2 * M_PI);
        int sg = k > 0.05 ? 1 : k < -0.05 ? -1 : 0;
        if (sg && prev && sg != prev) n++;
        if (sg) prev = sg;
    }
    return n;
}

/* An omega turn as worms do it (omega.scene: 0 forward, 4 omega, 10 forward): the head sweeps
 * back and touches the tail region (<= 0.05 L for >= 0.3 s), the worm leaves 90-180 deg off its
 * old heading, and the head keeps swinging through the turn (the wave goes on). Likewise the
 * delta turn. */
static void check_turn(const char *behaviour) {
    char ev[128];
    snprintf(ev, sizeof ev, "timeline.events=0 forward, 4 %s, 10 forward", behaviour);
    const char *sets[] = {ev};
    sim_recording r;
    run("omega.scene", sets, 1, &r);
    double T = 2.5; /* about one crawling period */
    double before = mean_heading(&r, 0.5, 0.5 + T), after = mean_heading(&r, 16.0 - T, 16.0);
    double turn = wrapdeg(after - before);
    double close = head_tail(&r, 4.0, 12.0), far = head_tail(&r, 0.0, 4.0), held = contact_time(&r, 4.0, 12.0);
    int swings = head_swings(&r, 4.0, 10.0);
    print_message("%s: heading change %.1f deg, head-tail %.4f L (before %.3f L), within 0.05 L for %.2f s, "
                  "%d head swings during the turn\n", behaviour, turn, close, far, held, swings);
    assert_true(fabs(turn) >= 90 && fabs(turn) <= 180);
    assert_true(close <= 0.05);
    assert_true(held >= 0.3);
    assert_true(far > 0.5);
    assert_true(swings >= 2);
    /* the shared measure agrees */
    sim_kinematics k;
    char err[256];
    assert_int_equal(sim_kinematics_measure(r.t, r.x, r.y, r.nframes, r.npts, 0, NULL, &k, err, sizeof err), WC_OK);
    assert_true(fabs(fabs(k.heading_change_deg) - fabs(turn)) < 10);
    assert_true(fabs(k.min_head_tail_distance_body_lengths - close) < 0.02);
    assert_true(fabs(k.head_tail_contact_s - held) < 0.05);
    /* forward before and after */
    assert_true(axial_speed(&r, 0.5, 0.5 + T) > 100);
    assert_true(axial_speed(&r, 16.0 - T, 16.0) > 100);
    sim_recording_free(&r);
}

static void t_omega_turn(void **state) {
    (void)state;
    check_turn("omega");
    check_turn("delta");
}

static void t_escape_in_order(void **state) {
    (void)state;
    sim_recording r;
    run("escape.scene", NULL, 0, &r); /* 0 forward, 4 reversal, 7 forward, 9 omega, 15 forward; 22 s */
    const double T = 2.5;
    double v_fwd = axial_speed(&r, 1.0, 4.0);
    double v_rev = axial_speed(&r, 4.7, 7.0);
    double v_end = axial_speed(&r, 22.0 - T, 22.0);
    double ht_before = head_tail(&r, 0.0, 9.0), ht_turn = head_tail(&r, 9.0, 17.0), held = contact_time(&r, 9.0, 17.0);
    double turn = wrapdeg(mean_heading(&r, 22.0 - T, 22.0) - mean_heading(&r, 7.0, 9.0));
    print_message("escape: forward %.1f um/s, reversal %.1f um/s, head-tail %.4f L for %.2f s (before: %.3f), "
                  "turn %.1f deg, forward %.1f um/s\n", v_fwd, v_rev, ht_turn, held, ht_before, turn, v_end);
    assert_true(v_fwd > 100);
    assert_true(v_rev < -100);
    assert_true(ht_before > 0.5);
    assert_true(ht_turn <= 0.05 && held >= 0.3);
    assert_true(fabs(turn) >= 90 && fabs(turn) <= 180);
    assert_true(v_end > 100);
    /* no discontinuity in posture: a jump would move points by the posture amplitude (~200 um)
     * within one frame; the largest displacement of any point from one frame to the next over
     * the whole escape stays below 3.5x that of steady crawling */
    double steady = 0, overall = 0;
    for (int i = 1; i < r.nframes; i++) {
        double mj = 0;
        for (int p = 0; p < r.npts; p++) {
            size_t a = (size_t)i * r.npts + p, b = a - r.npts;
            mj = fmax(mj, hypot(r.x[a] - r.x[b], r.y[a] - r.y[b]));
        }
        overall = fmax(overall, mj);
        if (r.t[i] >= 1.0 && r.t[i] <= 1.0 + T) steady = fmax(steady, mj);
    }
    print_message("escape: largest point displacement per frame %.1f um (steady crawling %.1f um)\n", overall, steady);
    assert_true(overall < 3.5 * steady);
    sim_recording_free(&r);
}

/* joint angles of a recorded skeleton (head first), as sim_state_joint_angles defines them */
static void angles_of(const double *x, const double *y, int np, double *th) {
    for (int j = 0; j + 2 < np; j++) {
        double a = atan2(y[j] - y[j + 1], x[j] - x[j + 1]);
        double b = atan2(y[j + 1] - y[j + 2], x[j + 1] - x[j + 2]);
        th[j] = remainder(b - a, 2 * M_PI);
    }
}

static void t_replay_follows_the_recording(void **state) {
    (void)state;
    TU_SHARED_OR_SKIP(kymo, "kymograms/omega_turn.npy");
    char set[4200];
    snprintf(set, sizeof set, "replay.file=%s", kymo);
    const char *sets[] = {set};
    scene sc;
    sim_model *m = build("replay-omega.scene", sets, 1, &sc);
    assert_int_equal(sim_model_segments(m), 25);
    /* the recording, read independently of the scene code */
    io_recording rec;
    char err[1024];
    assert_int_equal(io_read(kymo, NULL, &rec, err, sizeof err), WC_OK);
    const io_worm *w = &rec.worms[0];
    assert_int_equal(w->npts, 26); /* 24 joint angles -> 25 rods -> 26 points */
    double fps = w->fps;
    assert_true(fabs(fps - 32.0) < 1e-9);
    sim_state *s = NULL;
    assert_int_equal(sim_state_create(m, &s, err, sizeof err), WC_OK);
    double th[24], rth[24], worst = 0, sum2 = 0;
    int nsum = 0;
    long steps_per_check = lround(0.5 / sim_model_dt(m)); /* every 0.5 s = 16 recorded frames */
    for (int c = 1; c <= 36; c++) {
        for (long k = 0; k < steps_per_check; k++) {
            int rc = sim_step(m, s, err, sizeof err);
            if (rc) print_message("%s\n", err);
            assert_int_equal(rc, WC_OK);
        }
        int f = (int)lround(sim_state_time(s) * fps);
        assert_true(fabs(f / fps - sim_state_time(s)) < 1e-9);
        sim_state_joint_angles(m, s, th, NULL);
        angles_of(w->x + (size_t)f * 26, w->y + (size_t)f * 26, 26, rth);
        for (int j = 0; j < 24; j++) {
            double e = fabs(th[j] - rth[j]);
            worst = fmax(worst, e);
            sum2 += e * e;
            nsum++;
        }
    }
    double rms = sqrt(sum2 / nsum);
    print_message("replay: joint angles vs recording: RMS %.4f rad, worst %.4f rad\n", rms, worst);
    assert_true(rms < 0.02);
    assert_true(worst < 0.1);
    sim_state_free(s);
    io_recording_free(&rec);

    /* the drag carries the body through the recorded turn */
    s = NULL;
    assert_int_equal(sim_state_create(m, &s, err, sizeof err), WC_OK);
    sim_run_def rd = {sc.seconds, sc.fps, sc.npts};
    sim_recording r;
    assert_int_equal(sim_run(m, s, &rd, &r, err, sizeof err), WC_OK);
    sim_kinematics k;
    assert_int_equal(sim_kinematics_measure(r.t, r.x, r.y, r.nframes, r.npts, 0, NULL, &k, err, sizeof err), WC_OK);
    print_message("replay: head-tail %.3f L, heading change %.1f deg, path %.0f um\n",
                  k.min_head_tail_distance_body_lengths, k.heading_change_deg, k.path_length_um);
    assert_true(k.min_head_tail_distance_body_lengths < 0.1);
    assert_true(k.path_length_um > 500);
    assert_true(fabs(k.heading_change_deg) > 20);
    sim_recording_free(&r);
    sim_state_free(s);
    sim_model_free(m);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(t_omega_turn),
        cmocka_unit_test(t_escape_in_order),
        cmocka_unit_test(t_replay_follows_the_recording),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
