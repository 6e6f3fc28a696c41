/* test_sim_numerics.c — numerical properties of the simulator:
 *   - determinism: the same scene gives bit-identical skeletons, in one process (two states of
 *     one model, with other simulations in between), in two threads at once, and across two
 *     `wormcrawl run` processes (worm.wcon and path.csv byte for byte);
 *   - convergence: halving the time step or doubling the number of segments changes the crawling
 *     speed by less than 2 %;
 *   - the health check: explicit drag with a step 20x its stability limit, and a body too weak
 *     to follow its muscles, are stopped with an error naming the simulated time, while the
 *     implicit scheme runs the same step; a failed `wormcrawl run` writes no output files.
 * Runs are 10 s (4.5 undulation cycles: enough for a speed to 0.1 %) or shorter. */
#define _DEFAULT_SOURCE
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <pthread.h>
#include <sys/stat.h>

#include "scenes/scene.h"
#include "sim/sim.h"
#include "testutil.h"

static sim_model *build(const char *name, const char *const *sets, int nsets, scene *sc,
                        char *err, size_t errlen) {
    scene_default(sc);
    assert_int_equal(scene_load(tu_scene(name), sc, err, errlen), WC_OK);
    for (int i = 0; i < nsets; i++) assert_int_equal(scene_set(sc, sets[i], err, errlen), WC_OK);
    sim_model *m = NULL;
    int rc = scene_build(sc, &m, err, errlen);
    if (rc) print_message("%s\n", err);
    assert_int_equal(rc, WC_OK);
    return m;
}

/* run a model from a fresh state; returns the sim_run code */
static int run_model(const sim_model *m, const scene *sc, sim_recording *r, char *err, size_t n) {
    sim_state *s = NULL;
    assert_int_equal(sim_state_create(m, &s, err, n), WC_OK);
    sim_run_def rd = {sc->seconds, sc->fps, sc->npts};
    int rc = sim_run(m, s, &rd, r, err, n);
    sim_state_free(s);
    return rc;
}

static double speed_of(const char *const *sets, int nsets) {
    char err[1024];
    scene sc;
    sim_model *m = build("forward.scene", sets, nsets, &sc, err, sizeof err);
    sim_recording r;
    assert_int_equal(run_model(m, &sc, &r, err, sizeof err), WC_OK);
    sim_kinematics k;
    assert_int_equal(sim_kinematics_measure(r.t, r.x, r.y, r.nframes, r.npts, 0, NULL, &k, err, sizeof err), WC_OK);
    sim_recording_free(&r);
    sim_model_free(m);
    return k.mean_speed_um_s;
}

static void t_deterministic_in_process(void **state) {
    (void)state;
    char err[1024];
    scene sc;
    const char *sets[] = {"run.duration_s=4"};
    sim_model *m = build("escape.scene", sets, 1, &sc, err, sizeof err);
    sim_recording a, b, c;
    assert_int_equal(run_model(m, &sc, &a, err, sizeof err), WC_OK);
    /* another simulation (different model, its own ODE world) in between */
    scene sc2;
    sim_model *m2 = build("swim.scene", sets, 1, &sc2, err, sizeof err);
    assert_int_equal(run_model(m2, &sc2, &c, err, sizeof err), WC_OK);
    assert_int_equal(run_model(m, &sc, &b, err, sizeof err), WC_OK);
    assert_int_equal(a.nframes, b.nframes);
    size_t n = (size_t)a.nframes * a.npts;
    assert_memory_equal(a.x, b.x, n * sizeof(double));
    assert_memory_equal(a.y, b.y, n * sizeof(double));
    assert_memory_equal(a.heading, b.heading, (size_t)a.nframes * sizeof(double));
    /* and it is not trivially so: the swim differs */
    assert_true(memcmp(a.x, c.x, n * sizeof(double)) != 0);
    sim_recording_free(&a);
    sim_recording_free(&b);
    sim_recording_free(&c);
    sim_model_free(m);
    sim_model_free(m2);
}

typedef struct {
    const sim_model *m;
    const scene *sc;
    sim_recording r;
    int rc;
} job;

static void *run_job(void *arg) {
    job *j = arg;
    char err[512];
    sim_state *s = NULL;
    j->rc = sim_state_create(j->m, &s, err, sizeof err);
    if (j->rc) return NULL;
    sim_run_def rd = {j->sc->seconds, j->sc->fps, j->sc->npts};
    j->rc = sim_run(j->m, s, &rd, &j->r, err, sizeof err);
    sim_state_free(s);
    return NULL;
}

static void t_deterministic_across_threads(void **state) {
    (void)state;
    /* two states of one model stepped at the same time in two threads (each has its own ODE
     * world) give the same skeletons as a run on the main thread */
    char err[1024];
    scene sc;
    const char *sets[] = {"run.duration_s=3"};
    sim_model *m = build("omega.scene", sets, 1, &sc, err, sizeof err);
    sim_recording ref;
    assert_int_equal(run_model(m, &sc, &ref, err, sizeof err), WC_OK);
    job jobs[2];
    pthread_t th[2];
    for (int i = 0; i < 2; i++) {
        memset(&jobs[i], 0, sizeof jobs[i]);
        jobs[i].m = m;
        jobs[i].sc = &sc;
        assert_int_equal(pthread_create(&th[i], NULL, run_job, &jobs[i]), 0);
    }
    for (int i = 0; i < 2; i++) {
        assert_int_equal(pthread_join(th[i], NULL), 0);
        assert_int_equal(jobs[i].rc, WC_OK);
        assert_int_equal(jobs[i].r.nframes, ref.nframes);
        size_t n = (size_t)ref.nframes * ref.npts * sizeof(double);
        assert_memory_equal(jobs[i].r.x, ref.x, n);
        assert_memory_equal(jobs[i].r.y, ref.y, n);
        sim_recording_free(&jobs[i].r);
    }
    sim_recording_free(&ref);
    sim_model_free(m);
}

static void t_deterministic_across_processes(void **state) {
    (void)state;
    const char *cli = getenv("WC_CLI");
    if (!cli) {
        print_message("SKIP: WC_CLI is not set\n");
        skip();
    }
    char d1[4096], d2[4096], cmd[12000];
    snprintf(d1, sizeof d1, "%s", tu_tmppath("det1"));
    snprintf(d2, sizeof d2, "%s", tu_tmppath("det2"));
    for (int k = 0; k < 2; k++) {
        snprintf(cmd, sizeof cmd, "'%s' run '%s' -q -o '%s' --seconds 5", cli, tu_scene("omega.scene"), k ? d2 : d1);
        char *out = NULL;
        assert_int_equal(tu_run(cmd, &out), 0);
        free(out);
    }
    const char *names[] = {"worm.wcon", "path.csv"};
    for (int i = 0; i < 2; i++) {
        char p1[4200], p2[4200];
        snprintf(p1, sizeof p1, "%s/%s", d1, names[i]);
        snprintf(p2, sizeof p2, "%s/%s", d2, names[i]);
        size_t n1 = 0, n2 = 0;
        char *b1 = tu_read_file(p1, &n1), *b2 = tu_read_file(p2, &n2);
        assert_non_null(b1);
        assert_non_null(b2);
        assert_true(n1 > 1000);
        assert_int_equal(n1, n2);
        assert_memory_equal(b1, b2, n1);
        free(b1);
        free(b2);
    }
}

/* the prescribed wave on the stiff body of the first simulator (the mechanics alone) */
#define PRESCRIBED "proprio.enabled=0", "body.stiffness_Nm2=1e-13", "run.duration_s=10"

static void t_converges_in_dt_and_n(void **state) {
    (void)state;
    const char *pre[] = {PRESCRIBED};
    double base = speed_of(pre, 3);                            /* N = 25, dt = 1/60 s */
    const char *half_dt[] = {PRESCRIBED, "run.dt_s=0.00834"};  /* dt = 1/120 s */
    const char *twice_n[] = {PRESCRIBED, "body.segments=50"};
    double v_dt = speed_of(half_dt, 4), v_n = speed_of(twice_n, 4);
    print_message("speed %.3f um/s; dt/2: %.3f (%+.3f %%); 2N: %.3f (%+.3f %%)\n", base, v_dt,
                  100 * (v_dt / base - 1), v_n, 100 * (v_n / base - 1));
    assert_true(base > 100);
    assert_true(fabs(v_dt / base - 1) < 0.02);
    assert_true(fabs(v_n / base - 1) < 0.02);
    /* the straight-segment quadrature converges too, but more slowly (1/N^2 with a larger
     * constant): doubling N moves it by more, which shows the check can see a difference */
    const char *seg[] = {PRESCRIBED, "drag.quadrature=segment"};
    const char *seg2[] = {PRESCRIBED, "drag.quadrature=segment", "body.segments=50"};
    double s1 = speed_of(seg, 4), s2 = speed_of(seg2, 5);
    print_message("segment quadrature: N=25 %.3f, N=50 %.3f (%+.3f %%)\n", s1, s2, 100 * (s2 / s1 - 1));
    assert_true(fabs(s2 / s1 - 1) > fabs(v_n / base - 1));
    /* the proprioceptive gait (forward.scene as it is) does not depend on the time step either:
     * its switches are dated back to their threshold crossings and its bias is drawn on a fixed
     * grid (in N it is not converged at 25 segments: README.md) */
    double g1 = speed_of(NULL, 0);
    const char *g_dt[] = {"run.dt_s=0.00417"}; /* 1/240 s */
    double g2 = speed_of(g_dt, 1);
    print_message("proprioceptive gait: speed %.3f um/s, dt/4: %.3f (%+.3f %%)\n", g1, g2, 100 * (g2 / g1 - 1));
    assert_true(fabs(g2 / g1 - 1) < 0.02);
}

static void t_health_check_stops_unstable_runs(void **state) {
    (void)state;
    char err[1024];
    scene sc;
    const char *sets[] = {"drag.scheme=explicit", "run.dt_s=1e-3", "run.duration_s=1"};
    sim_model *m = build("forward.scene", sets, 3, &sc, err, sizeof err);
    double lim = sim_model_explicit_dt_limit(m);
    print_message("explicit drag: stability limit %.3g s, step %.3g s\n", lim, sim_model_dt(m));
    assert_true(sim_model_dt(m) > 20 * lim);
    sim_recording r;
    err[0] = 0;
    int rc = run_model(m, &sc, &r, err, sizeof err);
    print_message("%s\n", err);
    assert_int_equal(rc, WC_EUNSTABLE);
    /* the message names the simulated time, which is where the run stopped */
    double t_fail = NAN;
    const char *p = strstr(err, "t = ");
    assert_non_null(p);
    assert_int_equal(sscanf(p, "t = %lf s", &t_fail), 1);
    assert_true(t_fail > 0 && t_fail < 1.0);
    assert_true(fabs(r.sim_seconds - t_fail) < 1e-3);
    sim_recording_free(&r);
    sim_model_free(m);

    /* the implicit scheme at the same step is fine */
    const char *ok[] = {"run.dt_s=1e-3", "run.duration_s=1"};
    m = build("forward.scene", ok, 2, &sc, err, sizeof err);
    assert_int_equal(run_model(m, &sc, &r, err, sizeof err), WC_OK);
    sim_recording_free(&r);
    sim_model_free(m);

    /* a body 1e4 times too weak for its muscles against agar drag fails the shape check */
    const char *weak[] = {"body.stiffness_Nm2=1e-17", "run.duration_s=2", "health.max_shape_error_per_L=3"};
    m = build("forward.scene", weak, 3, &sc, err, sizeof err);
    rc = run_model(m, &sc, &r, err, sizeof err);
    print_message("%s\n", err);
    assert_int_equal(rc, WC_EUNSTABLE);
    assert_non_null(strstr(err, "shape error"));
    assert_non_null(strstr(err, "t = "));
    sim_recording_free(&r);
    sim_model_free(m);
}

static void t_failed_run_writes_nothing(void **state) {
    (void)state;
    const char *cli = getenv("WC_CLI");
    if (!cli) {
        print_message("SKIP: WC_CLI is not set\n");
        skip();
    }
    char d[4096], cmd[12000], p[4200];
    snprintf(d, sizeof d, "%s", tu_tmppath("unstable"));
    snprintf(cmd, sizeof cmd, "'%s' run '%s' -q -o '%s' --set drag.scheme=explicit --set run.dt_s=1e-3 2>&1",
             cli, tu_scene("forward.scene"), d);
    char *out = NULL;
    int rc = tu_run(cmd, &out);
    assert_int_equal(rc, 1);
    assert_non_null(out);
    assert_non_null(strstr(out, "t = "));
    free(out);
    const char *names[] = {"worm.wcon", "path.csv", "summary.json"};
    for (int i = 0; i < 3; i++) {
        struct stat st;
        snprintf(p, sizeof p, "%s/%s", d, names[i]);
        assert_int_not_equal(stat(p, &st), 0);
    }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(t_deterministic_in_process),
        cmocka_unit_test(t_deterministic_across_threads),
        cmocka_unit_test(t_deterministic_across_processes),
        cmocka_unit_test(t_converges_in_dt_and_n),
        cmocka_unit_test(t_health_check_stops_unstable_runs),
        cmocka_unit_test(t_failed_run_writes_nothing),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
