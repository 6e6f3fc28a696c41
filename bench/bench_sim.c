/* bench_sim.c — real-time factor of the whole-animal simulation (simulated seconds per wall
 * second, one core, no rendering, no output): crawling (K = 40) and swimming (K = 1.5) at
 * N = 25 and 49 segments, curled in self-contact, the same with contact off, and how the cost
 * grows with N, K and the time step, with the cost of
 * each stage (muscles, drag, integrate, contact, check). Each number is the median of --reps runs.
 *
 *   bench_sim [--reps R] [--seconds S] [--only LABEL]   (defaults: 5 repetitions of 20 simulated
 *                                                       seconds; --only runs that one case)
 * Instruction counts per step for A/B comparisons (exact on a shared machine):
 *   valgrind --tool=callgrind --toggle-collect=sim_step bench_sim --reps 1 --seconds 10 --only "crawl, contact off"
 *   (callgrind's total / 600 steps)
 */
#define _DEFAULT_SOURCE
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "neuro/neuro.h"
#include "sim/sim.h"
#include "base/base.h"

static int cmp(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

typedef struct {
    const char *label;
    int n;
    double K;
    int swim;   /* 1 = swimming gait; 2 = curled into self-contact */
    double dt;
    int contact; /* self-contact on (default) */
} config;

/* curled: a replayed curvature closing from 5 to 7 /L over 1 s, then held: from about 1.5 s on
 * the head presses on the tail end (self-contact every step), as in the tests */
static double k_curl[48];

/* median real-time factor, and the median per-step stage times (us) */
static double measure(const config *c, int reps, double seconds, double *stage_us, double *us_step) {
    sim_def d = sim_default_def();
    neuro_def nd = neuro_default_def();
    d.body.segments = c->n;
    d.drag.ratio = c->K;
    d.step.dt_s = c->dt;
    d.step.erp = 0.9;
    d.step.profile = 1;
    d.contact.enabled = c->contact;
    if (c->swim == 2) {
        for (int i = 0; i < 24; i++) {
            k_curl[i] = 5.0 / 25;
            k_curl[24 + i] = 7.0 / 25;
        }
        nd.replay.angles = k_curl;
        nd.replay.nframes = 2;
        nd.replay.njoints = 24;
        nd.replay.fps = 1;
        nd.nevents = 1;
        nd.events[0].behaviour = NEURO_REPLAY;
        nd.events[0].start_s = 0;
    } else if (c->swim) {
        d.drag.alpha_t_Ns_m2 = 3e-3;
        nd.forward.frequency_hz = 1.76;
        nd.forward.wavelength_L = 1.52;
        nd.forward.amplitude_per_L = 4.3;
    }
    char err[512];
    sim_model *m = NULL;
    if (sim_model_create(&d, &nd, &m, err, sizeof err)) {
        fprintf(stderr, "bench_sim: %s\n", err);
        exit(1);
    }
    double *rtf = malloc(sizeof(double) * reps), *st[SIM_NSTAGES], *per = malloc(sizeof(double) * reps);
    for (int k = 0; k < SIM_NSTAGES; k++) st[k] = malloc(sizeof(double) * reps);
    long steps = lround(seconds / c->dt);
    for (int r = 0; r < reps; r++) {
        sim_state *s = NULL;
        if (sim_state_create(m, &s, err, sizeof err)) {
            fprintf(stderr, "bench_sim: %s\n", err);
            exit(1);
        }
        double t0 = wc_now();
        for (long i = 0; i < steps; i++)
            if (sim_step(m, s, err, sizeof err)) {
                fprintf(stderr, "bench_sim: %s: %s\n", c->label, err);
                exit(1);
            }
        double wall = wc_now() - t0;
        rtf[r] = steps * c->dt / wall;
        per[r] = wall / steps * 1e6;
        double p[SIM_NSTAGES];
        sim_state_profile(s, p);
        for (int k = 0; k < SIM_NSTAGES; k++) st[k][r] = p[k] / steps * 1e6;
        sim_state_free(s);
    }
    qsort(rtf, reps, sizeof(double), cmp);
    qsort(per, reps, sizeof(double), cmp);
    for (int k = 0; k < SIM_NSTAGES; k++) {
        qsort(st[k], reps, sizeof(double), cmp);
        stage_us[k] = st[k][reps / 2];
        free(st[k]);
    }
    double med = rtf[reps / 2];
    *us_step = per[reps / 2];
    free(rtf);
    free(per);
    sim_model_free(m);
    return med;
}

static void row(const config *c, int reps, double seconds) {
    double st[SIM_NSTAGES], us;
    double rtf = measure(c, reps, seconds, st, &us);
    printf("%-28s %4d %7.1f %8.5f %9.1f %9.1f   %6.1f %6.1f %7.1f %7.1f %6.1f\n", c->label, c->n, c->K, c->dt,
           us, rtf, st[0], st[1], st[2], st[3], st[4]);
    fflush(stdout);
}

int main(int argc, char **argv) {
    int reps = 5;
    double seconds = 20;
    const char *only = NULL;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--reps") && i + 1 < argc) reps = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--seconds") && i + 1 < argc) seconds = atof(argv[++i]);
        else if (!strcmp(argv[i], "--only") && i + 1 < argc) only = argv[++i];
        else {
            fprintf(stderr, "usage: bench_sim [--reps R] [--seconds S] [--only LABEL]\n");
            return 2;
        }
    }
    if (reps < 1 || !(seconds > 0)) return 2;
    const double dt = 1.0 / 60.0;
    printf("bench_sim: median of %d runs of %g simulated s each; real-time factor = simulated s per wall s\n",
           reps, seconds);
    printf("%-28s %4s %7s %8s %9s %9s   %6s %6s %7s %7s %6s\n", "case", "N", "K", "dt_s", "us/step", "RTF",
           "musc", "drag", "integr", "contact", "check");
    const config targets[] = {
        {"crawl (target >= 100x)", 25, 40, 0, dt, 1},
        {"swim (target >= 100x)", 25, 1.5, 1, dt, 1},
        {"curled, in contact", 25, 40, 2, dt, 1},
        {"crawl N=49 (target >= 20x)", 49, 40, 0, dt, 1},
        {"swim N=49", 49, 1.5, 1, dt, 1},
        {"crawl, contact off", 25, 40, 0, dt, 0},
        {"curled, contact off", 25, 40, 2, dt, 0},
    };
    for (int i = 0; i < 7; i++)
        if (!only || !strcmp(only, targets[i].label)) row(&targets[i], reps, seconds);
    if (only) return 0; /* one case, e.g. under callgrind */
    printf("-- cost against N (crawl, K = 40)\n");
    const int Ns[] = {12, 25, 49, 100};
    for (int i = 0; i < 4; i++) {
        config c = {"crawl", Ns[i], 40, 0, dt, 1};
        row(&c, reps, Ns[i] >= 100 ? seconds / 4 : seconds);
    }
    printf("-- cost against K (N = 25)\n");
    const double Ks[] = {1, 1.5, 10, 40, 100, 1000};
    for (int i = 0; i < 6; i++) {
        config c = {"crawl gait", 25, Ks[i], 0, dt, 1};
        row(&c, reps, seconds);
    }
    printf("-- cost against the time step (N = 25, K = 40)\n");
    const double dts[] = {1.0 / 30, 1.0 / 60, 1.0 / 120, 1.0 / 240};
    for (int i = 0; i < 4; i++) {
        config c = {"crawl", 25, 40, 0, dts[i], 1};
        row(&c, reps, seconds);
    }
    return 0;
}
