/* cmd_sweep.c — `wormcrawl sweep`: simulate a scene over the Cartesian product of swept scene
 * keys (drag ratio K and any other), every combination an independent single-threaded task run
 * in parallel (OpenMP, dynamic schedule), one table row per task in task order. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <omp.h>

#include "batch/batch.h"
#include "app/cli_util_priv.h"
#include "app/commands_priv.h"
#include "scenes/scene.h"
#include "sim/sim.h"

#define CMD "sweep"

typedef struct sweep_opts {
    const char *out, *plot;
    cli_list sets; /* --ratio, --set, --seconds in command-line order */
    int jobs, resume, timing, verbose;
    batch_shard shard;
} sweep_opts;

#define S(m) offsetof(sweep_opts, m)
static const cli_opt k_opts[] = {
    {"--output", "-o", "FILE", CLI_STR, S(out), .flags = CLI_NONEMPTY, .expect = "file name",
     .help = "the table (required); '-' = stdout"},
    {"--ratio", NULL, "LIST", CLI_LIST, S(sets), .help = "drag ratios K (same as --set drag.ratio=LIST)"},
    {"--set", NULL, "SEC.KEY=LIST", CLI_LIST, S(sets), .help = "sweep (or, one value, override) a scene key; repeatable"},
    {"--seconds", NULL, "S", CLI_LIST, S(sets), .help = "simulated time per task (same as --set run.duration_s=S)"},
    {"--jobs", "-j", "N", CLI_INT, S(jobs), 1, 4096, .expect = "a number of threads >= 1",
     .help = "tasks run at once (default: number of cores)"},
    {"--shard", NULL, "K/N", CLI_CALL, S(shard), .fn = batch_shard_opt,
     .help = "run only tasks i with i mod N == K mod N (K in 0..N, so 0-based\n"
             "and 1-based numbering both work); the table then starts with a\n"
             "column task = \"i/T\" (T tasks in all) for 'wormcrawl merge'.\n"
             "--shard slurm = $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT"},
    {"--resume", NULL, NULL, CLI_FLAG, S(resume),
     .help = "skip tasks already recorded in TABLE.csv.done (the journal every\n"
             "run appends to as tasks finish; keyed by a hash of the effective\n"
             "scene), e.g. after a killed run; without --resume it is restarted"},
    {"--no-timing", NULL, NULL, CLI_FLAG, S(timing), .flags = CLI_SET_ZERO,
     .help = "leave wall_seconds empty (byte-reproducible tables)"},
    {"--plot", NULL, "FILE.png", CLI_STR, S(plot), .flags = CLI_NONEMPTY, .expect = "file name",
     .help = "slip and speed vs K (log axis) with the analytic travelling-\n"
             "sinusoid curve of physics.md; when the scene has proprioception\n"
             "on, also frequency and wavelength vs K with Fang-Yen et al.\n"
             "2010's gait in buffer and at 28 Pa s (see scenes/gait-sweep.scene)"},
    {"--verbose", "-v", NULL, CLI_FLAG, S(verbose),
     .help = "report on stderr how many tasks ran and how many were resumed"},
};
#undef S

static const cli_cmd k_cmd = {
    CMD, "usage: wormcrawl sweep SCENE [--ratio LIST] [--set SEC.KEY=LIST]... -o TABLE.csv [options]",
    "Simulate SCENE (as 'wormcrawl run') for every combination of the swept values: the\n"
    "scene's [sweep] section (sweep.ratio = LIST, sweep.SEC.KEY = LIST), then --ratio and\n"
    "--set on the command line (which replace a scene entry for the same key). LIST is\n"
    "  v1,v2,...        the values themselves\n"
    "  FROM:TO:N        N evenly spaced values from FROM to TO\n"
    "  FROM:TO:Nlog     N log-spaced values (FROM, TO > 0)\n"
    "Generated values are rounded to 6 significant digits (the value used is the one written).\n"
    "A --set with a single value is a plain override, not a table column.\n"
    "Tasks are numbered in row-major order of the swept keys (the last one varies fastest).\n"
    "TABLE.csv has one row per task, in task order, with columns\n"
    "  [task,] KEY... ,mean_speed_um_s,slip,frequency_hz,wavelength_body_lengths,amplitude,\n"
    "  heading_change_deg,wall_seconds,error\n"
    "(KEY: the swept scene keys, 'ratio' for drag.ratio; measures as in 'wormcrawl run';\n"
    "error: empty, or why that task failed, e.g. the health check). Rows do not depend on -j.\n",
    k_opts, CLI_NOPTS(k_opts),
    "Progress (tasks done, time, an estimate of the time left) is shown on stderr when it is a\n"
    "terminal.\n"
    "Exit status: 0 all tasks ran, 1 some task failed (its row says why; the table is still\n"
    "written) or a file could not be written, 2 bad usage or scene.\n",
    1, 1, "no scene file given", "more than one scene given ('%s')"};

/* The grid: the scene's [sweep] section, then --ratio / --set / --seconds in command-line order
 * (a --set with one value is an override that also stops sweeping that key). Returns -1 to go
 * on, else the exit status (usage error printed). */
static int build_grid(const sweep_opts *so, const char *scene_path, scene *base, scene_grid *g) {
    char err[2048];
    if (scene_grid_from_scene(base, g, err, sizeof err)) {
        fprintf(stderr, "wormcrawl sweep: %s\n", err);
        return CLI_EXIT_USAGE;
    }
    for (int i = 0; i < so->sets.n; i++) {
        const char *name = so->sets.item[i].opt->name, *v = so->sets.item[i].value;
        if (!strcmp(name, "--ratio")) {
            if (scene_grid_set(g, "drag.ratio", v, err, sizeof err)) return cli_usage_error(CMD, "--ratio: %s", err);
            continue;
        }
        char a[256], key[64];
        if (!strcmp(name, "--seconds")) {
            snprintf(a, sizeof a, "run.duration_s=%s", v);
            if (scene_set(base, a, err, sizeof err)) return cli_usage_error(CMD, "%s", err);
            continue;
        }
        const char *eq = strchr(v, '=');
        if (!eq || (size_t)(eq - v) >= sizeof key || eq == v)
            return cli_usage_error(CMD, "--set %s: expected SECTION.KEY=LIST", v);
        snprintf(key, sizeof key, "%.*s", (int)(eq - v), v);
        if (!strchr(eq + 1, ',') && !strchr(eq + 1, ':')) { /* one value: an override */
            if (scene_set(base, v, err, sizeof err)) return cli_usage_error(CMD, "%s", err);
            scene_grid_drop(g, key);
        } else if (scene_grid_set(g, key, eq + 1, err, sizeof err)) {
            return cli_usage_error(CMD, "--set %s", err);
        }
    }
    (void)scene_path;
    return -1;
}

/* Refuse grids that cannot be run before running anything. -1 to go on, else 2 (printed). */
static int check_grid(const scene *base, const scene_grid *g, long *ntasks) {
    char err[2048];
    *ntasks = scene_grid_tasks(g, 1000000);
    if (*ntasks < 0) return cli_usage_error(CMD, "more than 1000000 combinations");
    /* a swept drag ratio under the power law would give identical rows */
    int kr = scene_grid_find(g, "drag.ratio");
    if (base->sim.drag.law == SIM_DRAG_POWER && kr >= 0 && g->dims[kr].nv > 1 && scene_grid_find(g, "drag.law") < 0)
        return cli_usage_error(CMD, "the drag ratio is swept but drag.law = power ignores it: give one value "
                                    "(--ratio 40) and sweep drag.phi or drag.beta_n, or set drag.law=linear");
    if (scene_grid_check(base, g, err, sizeof err)) return cli_usage_error(CMD, "%s", err);
    return -1;
}

/* The tasks of this shard, their journal keys, their rows (resumed or run) and whether they failed. */
typedef struct tasks {
    long ntasks;
    int n;
    long *id;
    uint64_t *hash;
    char **text;
    int *failed;
} tasks;

static void tasks_free(tasks *t) {
    for (int j = 0; t->text && j < t->n; j++) free(t->text[j]);
    free(t->text);
    free(t->id);
    free(t->hash);
    free(t->failed);
}

static int tasks_init(tasks *t, const scene *base, const scene_grid *g, long ntasks, const batch_shard *shard,
                      int timing) {
    memset(t, 0, sizeof *t);
    t->ntasks = ntasks;
    t->id = malloc(sizeof(long) * (size_t)ntasks);
    t->text = calloc((size_t)ntasks, sizeof(char *));
    t->hash = malloc(sizeof(uint64_t) * (size_t)ntasks);
    t->failed = calloc((size_t)ntasks, sizeof(int));
    if (!t->id || !t->text || !t->hash || !t->failed) {
        fprintf(stderr, "wormcrawl sweep: out of memory\n");
        return -1;
    }
    for (long i = 0; i < ntasks; i++)
        if (batch_shard_has(shard, (int)i)) t->id[t->n++] = i;
    scene *sc = malloc(sizeof *sc);
    char err[2048];
    for (int j = 0; sc && j < t->n; j++) {
        if (scene_grid_task(base, g, t->id[j], sc, err, sizeof err)) {
            fprintf(stderr, "wormcrawl sweep: %s\n", err);
            free(sc);
            return -1;
        }
        t->hash[j] = batch_sweep_hash(sc, timing);
    }
    free(sc);
    return 0;
}

/* Run the tasks not resumed, in parallel; finished rows go to the journal as they come. */
static int run_tasks(tasks *t, const scene *base, const scene_grid *g, int jobs, int timing, FILE *jf) {
    int nrun = 0, todo = 0, done = 0;
    if (jobs <= 0) jobs = omp_get_num_procs();
    if (jobs > t->n) jobs = t->n > 0 ? t->n : 1;
    for (int j = 0; j < t->n; j++) todo += t->text[j] == NULL;
    const int tty = todo > 0 && isatty(2); /* progress on a terminal only */
    const double t0 = wc_now();
    if (tty) fprintf(stderr, "swept 0/%d tasks", todo);
#pragma omp parallel for schedule(dynamic) num_threads(jobs) reduction(+ : nrun)
    for (int j = 0; j < t->n; j++) {
        if (t->text[j] || wc_interrupted()) continue; /* interrupted: no new task starts */
        scene sc;
        char terr[512];
        if (scene_grid_task(base, g, t->id[j], &sc, terr, sizeof terr)) continue;
        t->text[j] = batch_sweep_run(&sc, timing, &t->failed[j]);
        nrun++;
        if (t->text[j] && !t->failed[j] && jf) {
#pragma omp critical(sweep_journal)
            batch_journal_append(jf, t->hash[j], t->text[j]);
        }
        if (tty) {
#pragma omp critical(sweep_progress)
            {
                double el = wc_now() - t0;
                done++;
                fprintf(stderr, "\rswept %d/%d tasks, %.0f s, about %.0f s left ", done, todo, el,
                        el / done * (todo - done));
                fflush(stderr);
            }
        }
    }
    if (tty) fputc('\n', stderr);
    return nrun;
}

/* The table, atomically; 0 all rows fine, 1 some failed, -1 not written (printed). */
static int write_table(const char *out, const scene_grid *g, const tasks *t, uint64_t run) {
    char err[1024];
    io_atomic a;
    if (io_atomic_open(&a, out, err, sizeof err) != WC_OK) {
        fprintf(stderr, "%s\n", err);
        return -1;
    }
    int anyfail = 0;
    batch_sweep_header(a.f, g, run != 0);
    for (int j = 0; j < t->n; j++) {
        batch_sweep_row(a.f, g, t->id[j], t->ntasks, run, t->text[j]);
        if (!t->text[j] || t->failed[j]) anyfail = 1;
    }
    if (ferror(a.f)) {
        fprintf(stderr, "%s: write failed\n", out);
        io_atomic_abort(&a);
        return -1;
    }
    if (io_atomic_commit(&a, err, sizeof err) != WC_OK) {
        fprintf(stderr, "%s\n", err);
        return -1;
    }
    return anyfail;
}

int cmd_sweep(int argc, char **argv) {
    sweep_opts so;
    memset(&so, 0, sizeof so);
    so.timing = 1;
    cli_args args;
    int rc = cli_parse(&k_cmd, argc, argv, &so, &args);
    if (rc >= 0) return rc;
    const char *scene_path = args.pos[0], *out = so.out;
    cli_args_free(&args);
    char err[2048], note[4400];
    scene base;
    scene_default(&base);
    if (scene_load(scene_path, &base, err, sizeof err)) {
        fprintf(stderr, "wormcrawl sweep: %s\n", err);
        return CLI_EXIT_USAGE;
    }
    scene_grid g;
    memset(&g, 0, sizeof g);
    long ntasks = 0;
    rc = build_grid(&so, scene_path, &base, &g);
    if (rc < 0 && !out) rc = cli_usage_error(CMD, "-o: the output table is required");
    if (rc < 0 && so.resume && strcmp(out, "-") == 0) rc = cli_usage_error(CMD, "--resume needs a table file, not '-'");
    if (rc < 0) rc = check_grid(&base, &g, &ntasks);
    if (rc >= 0) {
        scene_grid_free(&g);
        return rc;
    }
    int status = CLI_EXIT_RUNTIME;
    char rp[2 * SCENE_PATH_MAX + 2]; /* before any task: the outputs can be written, none is an input */
    const char *ins[2] = {scene_path, scene_replay_path(&base, rp, sizeof rp)};
    if (batch_check_outputs(out, &so.plot, 1, ins, ins[1] ? 2 : 1, note, sizeof note) != WC_OK) {
        fprintf(stderr, "wormcrawl sweep: %s\n", note);
        scene_grid_free(&g);
        return CLI_EXIT_RUNTIME;
    }
    tasks t;
    batch_journal jr;
    FILE *jf = NULL;
    if (tasks_init(&t, &base, &g, ntasks, &so.shard, so.timing) != 0) goto done;
    if (batch_journal_begin(out, so.resume, &jr, &jf, note, sizeof note) != 0) {
        fprintf(stderr, "wormcrawl sweep: %s\n", note);
        goto done;
    }
    if (note[0]) fprintf(stderr, "wormcrawl sweep: %s\n", note);
    int nresumed = 0;
    for (int j = 0; so.resume && j < t.n; j++) {
        const char *txt = batch_journal_find(&jr, t.hash[j]);
        if (!txt) continue;
        t.text[j] = strdup(txt);
        double mv[5];
        batch_sweep_measures(txt, mv, &t.failed[j]);
        nresumed++;
    }
    wc_interrupt_install(); /* SIGINT / SIGTERM: the tasks running finish and are journalled */
    int nrun = run_tasks(&t, &base, &g, so.jobs, so.timing, jf);
    if (jf) fclose(jf);
    batch_journal_free(&jr);
    if (wc_interrupted()) {
        batch_interrupt_note(note, sizeof note, wc_interrupted(), nrun + nresumed, t.n, "tasks", out);
        fprintf(stderr, "wormcrawl sweep: %s\n", note);
        status = 128 + wc_interrupted();
        goto done;
    }
    if (so.verbose)
        fprintf(stderr, "wormcrawl sweep: %ld tasks, %d in this shard: %d run, %d resumed from %s.done\n", ntasks, t.n,
                nrun, nresumed, out);
    int tab = write_table(out, &g, &t, so.shard.n > 0 ? batch_sweep_run_id(&base, &g, so.timing, &so.shard) : 0);
    if (tab < 0) goto done;
    status = tab ? CLI_EXIT_RUNTIME : CLI_EXIT_OK;
    for (int j = 0; tab && j < t.n; j++)
        if (t.failed[j]) fprintf(stderr, "wormcrawl sweep: task %ld failed (see its row)\n", t.id[j]);
    if (so.plot) {
        if (batch_sweep_plot(so.plot, &base, &g, t.id, t.n, t.text, note, sizeof note, err, sizeof err) != 0) {
            fprintf(stderr, "%s\n", err);
            status = CLI_EXIT_RUNTIME;
        }
        if (note[0]) fprintf(stderr, "wormcrawl sweep: %s\n", note);
    }
done:
    tasks_free(&t);
    scene_grid_free(&g);
    return status;
}
