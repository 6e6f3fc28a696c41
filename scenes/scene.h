/* scene.h — human-editable scene files (INI, read with inih) describing one simulation: the
 * body, the drag, the muscles and pattern generator, the behaviour timeline, and how long and
 * how often to record. A scene becomes a sim_model with scene_build().
 *
 * File format: "[section]" headers, "key = value" lines, comments start with ';' or '#'
 * (also after a value, with ';'). Every key is optional (defaults: sim_default_def() and
 * neuro_default_def()), may appear once, and unknown sections or keys, duplicate keys and bad
 * values are errors reported as "FILE:LINE: section.key: what is wrong". The keys, their units
 * and ranges are listed by scene_describe_keys() and documented in scenes/forward.scene.
 * Relative file names in a scene (replay.file) are relative to the scene file's directory.
 * An optional [sweep] section lists parameter values for `wormcrawl sweep` (scene_sweep); it does
 * not change the scene itself.
 */
#ifndef WORMCRAWL_SCENE_H
#define WORMCRAWL_SCENE_H

#include <stddef.h>
#include <stdio.h>

#include "base/base.h"
#include "neuro/neuro.h"
#include "sim/sim.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SCENE_PATH_MAX 4096
#define SCENE_SWEEP_MAX 8

/* One swept parameter of a [sweep] section (read by `wormcrawl sweep`): "ratio = LIST" sweeps
 * drag.ratio, "SECTION.KEY = LIST" any other scene key; LIST is "v1,v2,..." or
 * "FROM:TO:N" (N evenly spaced values) or "FROM:TO:Nlog" (N log-spaced values). */
typedef struct scene_sweep {
    char key[64];     /* full scene key, e.g. "drag.ratio" */
    char values[192]; /* the LIST text as written */
} scene_sweep;

typedef struct scene {
    char name[64];                   /* [scene] name (default: the file name without .scene) */
    char description[256];           /* [scene] description */
    char path[SCENE_PATH_MAX];       /* file read ("" for a scene built in code) */
    char dir[SCENE_PATH_MAX];        /* its directory ("." if none), base of relative paths */
    sim_def sim;                     /* body, drag, step, health, initial pose */
    neuro_def neuro;                 /* pattern generator, muscles, timeline */
    double seconds;                  /* [run] duration_s: simulated time, s (10) */
    double fps;                      /* [run] fps: output frame rate, 1/s (30) */
    int npts;                        /* [run] points: points per output skeleton (49) */
    double dt_max_s;                 /* [run] dt_s: largest time step, s (1/60); the step is the
                                        frame interval divided by ceil(interval / dt_s) */
    char replay_file[SCENE_PATH_MAX];/* [replay] file: posture recording (npy kymogram, WCON, ...) */
    char replay_worm[64];            /* [replay] worm: worm id in the file ("" = the first) */
    double replay_fps;               /* [replay] fps: override the file's frame rate (0 = file's) */
    int loaded_line[128];            /* internal: line each key was set on (duplicate check) */
    unsigned char given[128];        /* internal: 1 for each key the file or scene_set gave (a
                                        medium fills only the drag keys not given) */
    int nsweep;                      /* [sweep] entries, in file order (0..SCENE_SWEEP_MAX) */
    scene_sweep sweep[SCENE_SWEEP_MAX];
} scene;

/* A scene with every default (forward crawling on agar, 10 s at 30 fps). */
void scene_default(scene *sc);
/* Read a scene file on top of the defaults. */
int scene_load(const char *path, scene *sc, char *err, size_t errlen);
/* Apply one "section.key=value" assignment (as `wormcrawl run --set`); errors name the key. */
int scene_set(scene *sc, const char *assignment, char *err, size_t errlen);
/* The replay file's path (relative names joined to the scene's directory) in buf[n], or NULL when
 * the scene names none (the inputs a command must not overwrite: the scene and this file). */
const char *scene_replay_path(const scene *sc, char *buf, size_t n);
/* The time step scene_build will use, s. */
double scene_dt(const scene *sc);
/* The drag the scene's medium (drag.medium, rft_medium_lookup) gives, written into *sd: for the
 * linear law alpha_t and K from the medium table, except the keys the scene set itself (a
 * hand-set alpha_t or ratio wins). No medium: *sd unchanged. WC_OK or WC_EVALUE. */
int scene_apply_medium(const scene *sc, sim_def *sd, char *err, size_t errlen);
/* Build the model: checks everything, loads the replay file when the timeline replays. */
int scene_build(const scene *sc, sim_model **out, char *err, size_t errlen);
/* Print every key as "section.key  (units, range) default: meaning", one per line. */
void scene_describe_keys(FILE *f);
/* Write the scene's settings as INI text (all keys, current values): a reproducible record. */
int scene_write(const scene *sc, FILE *f);
/* The same as one JSON object {"section.key": value, ...} (numbers as numbers), written as the
 * next value of j (base's JSON writer). WC_OK or WC_ENOMEM. */
int scene_write_json(const scene *sc, wc_json *j);
/* scene_write_json as a text of its own (malloc'd; the caller frees), NULL when out of memory. */
char *scene_json_text(const scene *sc);

/* ---- running a scene: the pipeline of `wormcrawl run`, `sweep` and `render SCENE` -------- */

typedef struct scene_run_def {
    double seconds;  /* simulated time, s; 0 = the scene's run.duration_s (a smaller value
                        simulates only that far, as `render SCENE --to` does) */
    int measure;     /* 1 = measure the kinematics of the recording (default), 0 = do not */
} scene_run_def;

/* Defaults: the scene's duration, kinematics measured. */
scene_run_def scene_run_default_def(void);

/* Everything a run produced; the caller owns it and frees it with scene_result_free. */
typedef struct scene_result {
    sim_model *model;     /* the model built from the scene (timeline, body, drag) */
    sim_state *state;     /* its state at the end of the run (health maxima, time, steps) */
    sim_recording rec;    /* the frames */
    sim_kinematics kin;   /* measures of rec; NaN when not measured or when measuring failed */
    int kin_status;       /* 0, or why the measures are missing (kin_err: one line) */
    char kin_err[512];
    double wall_s;        /* wall-clock time of the simulation itself, s */
} scene_result;

/* Build the scene's model and a state, run it for def->seconds (def NULL: defaults) sampling
 * the scene's frame rate and points, and measure the recording. Returns 0, or the failing
 * stage's code with "FILE: what" in err (nothing kept in out). A run too short to measure is
 * not a failure: kin_status says so. */
int scene_run(const scene *sc, const scene_run_def *def, scene_result *out, char *err, size_t errlen);
/* Free a result (a zeroed one is fine). */
void scene_result_free(scene_result *r);
/* The run as WCON (what `wormcrawl run` writes as worm.wcon): the recording's skeletons, centre
 * of mass and widths (twice the body's radius profile), metadata protocol / media / software with
 * the scene's settings (a JSON object text, e.g. scene_json_text; NULL writes null). The arrays are
 * borrowed from res, not copied. WC_OK or io_write_wcon's / WC_ENOMEM's code, err filled. */
/* The run's summary.json: the scene, the model's drag and timeline, the run's numbers (steps,
 * health, wall time) and the gait's measures, the settings text embedded; one line. WC_OK, or
 * WC_EWRITE (fn failed) / WC_EARG. */
int scene_result_write_summary(const scene *sc, const scene_result *res, const char *settings, wc_write_fn fn,
                               void *ctx);
int scene_result_write_wcon(const scene *sc, const scene_result *res, const char *settings, wc_write_fn fn,
                            void *ctx, char *err, size_t errlen);

/* ---- parameter grids: the task list of `wormcrawl sweep` --------------------------------- */

#define SCENE_GRID_MAX (SCENE_SWEEP_MAX + 8) /* swept keys at most */
#define SCENE_GRID_VALLEN 40                 /* longest value text + 1 */

/* One swept key and its values, as text (what a scene file or --set would say). */
typedef struct scene_grid_dim {
    char key[64];                 /* full scene key, e.g. "drag.ratio" */
    int nv;
    char (*v)[SCENE_GRID_VALLEN]; /* [nv] */
} scene_grid_dim;

/* The Cartesian product of the swept keys' values. Task i takes, for each key, the value of
 * its index in row-major order (the last key varies fastest). Zero-initialise. */
typedef struct scene_grid {
    int ndims;
    scene_grid_dim dims[SCENE_GRID_MAX];
} scene_grid;

/* Sweep key over LIST ("v1,v2,...", "FROM:TO:N" or "FROM:TO:Nlog"; generated values rounded to
 * 6 significant digits), replacing that key's values if it is swept already. */
int scene_grid_set(scene_grid *g, const char *key, const char *list, char *err, size_t errlen);
/* Stop sweeping key (no-op when it is not swept). */
void scene_grid_drop(scene_grid *g, const char *key);
/* The scene's own [sweep] section as a grid. Errors name "FILE: sweep.KEY". */
int scene_grid_from_scene(const scene *sc, scene_grid *g, char *err, size_t errlen);
/* Number of tasks (1 for no swept key), or -1 beyond max. */
long scene_grid_tasks(const scene_grid *g, long max);
/* The value index of every key for task i. */
void scene_grid_index(const scene_grid *g, long i, long *idx);
/* The scene of task i: base with its value of every swept key (and no [sweep] entries). */
int scene_grid_task(const scene *base, const scene_grid *g, long i, scene *out, char *err, size_t errlen);
/* Check that base accepts every value of every key (before running anything). */
int scene_grid_check(const scene *base, const scene_grid *g, char *err, size_t errlen);
/* The table column of a key: "ratio" for drag.ratio, else the key. */
const char *scene_grid_column(const char *key);
/* The index of key in g, or -1. */
int scene_grid_find(const scene_grid *g, const char *key);
void scene_grid_free(scene_grid *g);

#ifdef __cplusplus
}
#endif
#endif
