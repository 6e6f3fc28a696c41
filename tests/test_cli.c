/* test_cli.c — the `wormcrawl` command-line tool: predict, info and fit, run as a program
 * (WC_CLI) on synthetic recordings the test writes itself and on ../shared/data.
 *
 * The synthetic worm crawls along its own track: the track has tangent angle
 * psi(s) = psi0 sin(2 pi s / lambda) in arclength s, and the body (length L) occupies the stretch
 * [c t, c t + L] of it, head at the front. That is exactly no slip, so the observed centre of mass
 * moves by lambda J0(psi0) per wave period (the track's x period), and linear RFT at K -> infinity
 * must reproduce it; at finite K the travelling-sinusoid formula of physics.md gives the slip. */
#define _XOPEN_SOURCE 700
#include "testutil.h"
#include "synth.h"

#include <cairo.h>
#include <dirent.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <yajl/yajl_tree.h>

/* ---- synthetic travelling-wave worm on its own track ---------------------------------- */

#define SY_NPTS 49
#define SY_L 1000.0        /* body length, um */
#define SY_LAMBDA 650.0    /* wavelength along the body (= along the track), um */
#define SY_C 250.0         /* wave speed along the body = crawling speed along the track, um/s */
#define SY_FPS 30.0
#define SY_PERIOD (SY_LAMBDA / SY_C)                         /* 2.6 s */
#define SY_NFRAMES ((int)lround(2 * SY_PERIOD * SY_FPS) + 1) /* two periods: 157 frames */
#define SY_ROT 0.4         /* the whole track is rotated by this (rad) and offset */
#define SY_OX 5000.0
#define SY_OY 3000.0

typedef struct track {
    double psi0, h;
    int n;
    double *x, *y; /* [n] points at s = i*h */
} track;

static double psi_at(const track *tr, double s) { return tr->psi0 * sin(2 * M_PI * s / SY_LAMBDA); }

static void track_build(track *tr, double psi0, double smax) {
    tr->psi0 = psi0;
    tr->h = 0.5;
    tr->n = (int)(smax / tr->h) + 3;
    tr->x = malloc(sizeof(double) * tr->n);
    tr->y = malloc(sizeof(double) * tr->n);
    assert_non_null(tr->x);
    assert_non_null(tr->y);
    tr->x[0] = tr->y[0] = 0;
    for (int i = 1; i < tr->n; i++) { /* Simpson on each step */
        double s0 = (i - 1) * tr->h, a = psi_at(tr, s0), b = psi_at(tr, s0 + 0.5 * tr->h),
               c = psi_at(tr, s0 + tr->h);
        tr->x[i] = tr->x[i - 1] + tr->h / 6 * (cos(a) + 4 * cos(b) + cos(c));
        tr->y[i] = tr->y[i - 1] + tr->h / 6 * (sin(a) + 4 * sin(b) + sin(c));
    }
}

/* Point at arclength s: cubic Hermite between table points with the exact tangents. */
static void track_point(const track *tr, double s, double *x, double *y) {
    int i = (int)floor(s / tr->h);
    if (i < 0) i = 0;
    if (i > tr->n - 2) i = tr->n - 2;
    double u = (s - i * tr->h) / tr->h, h = tr->h;
    double p0 = psi_at(tr, i * h), p1 = psi_at(tr, (i + 1) * h);
    double h00 = 2 * u * u * u - 3 * u * u + 1, h10 = u * u * u - 2 * u * u + u,
           h01 = -2 * u * u * u + 3 * u * u, h11 = u * u * u - u * u;
    double lx = h00 * tr->x[i] + h10 * h * cos(p0) + h01 * tr->x[i + 1] + h11 * h * cos(p1);
    double ly = h00 * tr->y[i] + h10 * h * sin(p0) + h01 * tr->y[i + 1] + h11 * h * sin(p1);
    *x = SY_OX + cos(SY_ROT) * lx - sin(SY_ROT) * ly;
    *y = SY_OY + sin(SY_ROT) * lx + cos(SY_ROT) * ly;
}

/* Skeleton of frame f (head = point 0 at the front). */
static void synth_frame(const track *tr, int f, double *x, double *y) {
    double front = SY_L + SY_C * f / SY_FPS;
    for (int p = 0; p < SY_NPTS; p++) track_point(tr, front - p * SY_L / (SY_NPTS - 1), &x[p], &y[p]);
}

/* Centre of mass (trapezoid rule over the uniform-arclength points). */
static void synth_cm(const double *x, const double *y, double *cx, double *cy) {
    double sx = 0, sy = 0;
    for (int p = 0; p < SY_NPTS; p++) {
        double w = (p == 0 || p == SY_NPTS - 1) ? 0.5 : 1.0;
        sx += w * x[p];
        sy += w * y[p];
    }
    *cx = sx / (SY_NPTS - 1);
    *cy = sy / (SY_NPTS - 1);
}

/* Write the synthetic worm as a CSV skeleton file; frames in [skip_from, skip_to) are left out
 * (a gap in t). */
static void write_synth_csv(const char *path, double psi0, int nframes, int skip_from, int skip_to) {
    track tr;
    track_build(&tr, psi0, SY_L + SY_C * nframes / SY_FPS + 10);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "frame,t_s");
    for (int p = 0; p < SY_NPTS; p++) fprintf(f, ",x%d_um,y%d_um", p, p);
    fprintf(f, "\n");
    double x[SY_NPTS], y[SY_NPTS];
    for (int fr = 0; fr < nframes; fr++) {
        if (fr >= skip_from && fr < skip_to) continue;
        synth_frame(&tr, fr, x, y);
        fprintf(f, "%d,%.9g", fr, fr / SY_FPS);
        for (int p = 0; p < SY_NPTS; p++) fprintf(f, ",%.10g,%.10g", x[p], y[p]);
        fprintf(f, "\n");
    }
    assert_int_equal(fclose(f), 0);
    free(tr.x);
    free(tr.y);
}

/* Observed centre-of-mass displacement from frame 0 to frame f, computed here. */
static void synth_displacement(double psi0, int f, double *dx, double *dy) {
    track tr;
    track_build(&tr, psi0, SY_L + SY_C * f / SY_FPS + 10);
    double x[SY_NPTS], y[SY_NPTS], x0, y0, x1, y1;
    synth_frame(&tr, 0, x, y);
    synth_cm(x, y, &x0, &y0);
    synth_frame(&tr, f, x, y);
    synth_cm(x, y, &x1, &y1);
    *dx = x1 - x0;
    *dy = y1 - y0;
    free(tr.x);
    free(tr.y);
}

static const char *synth_path(void) {
    static char p[4096];
    if (!p[0]) {
        snprintf(p, sizeof p, "%s", tu_tmppath("synth.csv"));
        write_synth_csv(p, 0.7, SY_NFRAMES, -1, -1);
    }
    return p;
}

/* ---- running the CLI -------------------------------------------------------------------- */

static const char *cli(void) {
    const char *c = getenv("WC_CLI");
    if (!c) {
        print_message("SKIP: WC_CLI is not set\n");
        skip();
    }
    return c;
}

/* Run "wormcrawl ARGS"; stdout in *out (may be NULL). With want_stderr, stderr replaces stdout. */
static int run(char **out, int want_stderr, const char *fmt, ...) {
    /* sized to fit: the conformance test passes every file of the suite on one command line,
     * and the checkout's path length is unknown */
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(NULL, 0, fmt, ap);
    va_end(ap);
    char *args = malloc((size_t)n + 1);
    va_start(ap, fmt);
    vsnprintf(args, (size_t)n + 1, fmt, ap);
    va_end(ap);
    size_t cap = (size_t)n + strlen(cli()) + 64;
    char *cmd = malloc(cap);
    if (want_stderr)
        snprintf(cmd, cap, "'%s' %s 2>&1 >/dev/null", cli(), args);
    else
        snprintf(cmd, cap, "'%s' %s 2>/dev/null", cli(), args);
    int rc = tu_run(cmd, out);
    free(cmd);
    free(args);
    return rc;
}

static int count_lines(const char *s) {
    int n = 0;
    for (; *s; s++) n += *s == '\n';
    return n;
}

static int file_exists(const char *p) {
    struct stat st;
    return stat(p, &st) == 0;
}

/* No "<base>.tmp*" left beside a path. */
static void assert_no_temp(const char *path) {
    char dir[4096];
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    const char *base = slash ? slash + 1 : path;
    char prefix[4200];
    snprintf(prefix, sizeof prefix, "%s.tmp", base);
    if (slash) *slash = 0; else snprintf(dir, sizeof dir, ".");
    DIR *d = opendir(dir);
    assert_non_null(d);
    struct dirent *e;
    while ((e = readdir(d)))
        if (strncmp(e->d_name, prefix, strlen(prefix)) == 0) {
            print_message("temporary file left behind: %s/%s\n", dir, e->d_name);
            fail();
        }
    closedir(d);
}

/* ---- CSV and JSON helpers ------------------------------------------------------------------ */

typedef struct csv_table {
    int nrows, ncols;
    char ***cell; /* [nrows][ncols] (header is row 0); strings point into buf */
    char *buf;
} csv_table;

/* Split a CSV in place (RFC 4180 quoting, no newlines inside fields). */
static void csv_parse(char *text, csv_table *t) {
    memset(t, 0, sizeof *t);
    assert_non_null(text);
    t->buf = text;
    int cap = 16;
    t->cell = malloc(sizeof(char **) * cap);
    char *line = text;
    while (line && *line) {
        char *nl = strchr(line, '\n');
        if (nl) *nl = 0;
        int nc = 1;
        for (char *p = line; *p; p++) nc += *p == ','; /* upper bound */
        char **row = malloc(sizeof(char *) * nc);
        int k = 0;
        char *r = line;
        for (;;) {
            char *w = r, *start = r;
            if (*r == '"') { /* quoted: unescape "" in place */
                r++;
                while (*r && !(*r == '"' && r[1] != '"')) {
                    if (*r == '"') r++;
                    *w++ = *r++;
                }
                if (*r == '"') r++;
            } else {
                while (*r && *r != ',') *w++ = *r++;
            }
            char sep = *r;
            *w = 0;
            row[k++] = start;
            if (sep != ',') break;
            r++;
        }
        if (t->nrows == cap) t->cell = realloc(t->cell, sizeof(char **) * (cap *= 2));
        if (t->nrows == 0) t->ncols = k;
        assert_int_equal(k, t->ncols);
        t->cell[t->nrows++] = row;
        line = nl ? nl + 1 : NULL;
    }
}

static void csv_free(csv_table *t) {
    for (int i = 0; i < t->nrows; i++) free(t->cell[i]);
    free(t->cell);
    free(t->buf);
}

static double num(const char *s) {
    char *e;
    double v = strtod(s, &e);
    assert_true(e != s && *e == 0);
    return v;
}

static yajl_val json_parse(const char *text) {
    char eb[256];
    yajl_val v = yajl_tree_parse(text, eb, sizeof eb);
    if (!v) print_message("JSON does not parse: %s\n%s\n", eb, text);
    assert_non_null(v);
    assert_true(YAJL_IS_OBJECT(v));
    return v;
}

static yajl_val jget(yajl_val obj, const char *key) {
    const char *path[] = {key, NULL};
    return yajl_tree_get(obj, path, yajl_t_any);
}

static const char *jstr(yajl_val obj, const char *key) {
    yajl_val v = jget(obj, key);
    if (!YAJL_IS_STRING(v)) print_message("key '%s' is not a string\n", key);
    assert_true(YAJL_IS_STRING(v));
    return YAJL_GET_STRING(v);
}

static double jnum(yajl_val obj, const char *key) {
    yajl_val v = jget(obj, key);
    if (!YAJL_IS_NUMBER(v)) print_message("key '%s' is not a number\n", key);
    assert_true(YAJL_IS_NUMBER(v));
    return YAJL_GET_DOUBLE(v);
}

/* ---- predict -------------------------------------------------------------------------------- */

static void t_help(void **s) {
    (void)s;
    const char *cmds[] = {"predict", "info", "fit"};
    for (int i = 0; i < 3; i++) {
        char *out = NULL;
        assert_int_equal(run(&out, 0, "%s --help", cmds[i]), 0);
        char want[64];
        snprintf(want, sizeof want, "usage: wormcrawl %s", cmds[i]);
        assert_non_null(strstr(out, want));
        free(out);
    }
    char *out = NULL;
    assert_int_equal(run(&out, 0, "--help"), 0);
    for (int i = 0; i < 3; i++) assert_non_null(strstr(out, cmds[i]));
    free(out);
}

static void t_bad_options(void **s) {
    (void)s;
    const char *f = synth_path();
    struct {
        const char *args, *name;
    } cases[] = {
        {"predict '%s' --ratio -3", "--ratio"},
        {"predict '%s' --ratio abc", "--ratio"},
        {"predict '%s' --ratio 0", "--ratio"},
        {"predict '%s' --model foo", "--model"},
        {"predict '%s' --phi -1 --model power", "--phi"},
        {"predict '%s' --fit-method simplex", "--fit-method"},
        {"predict '%s' --max-gap x", "--max-gap"},
        {"predict '%s' --frames 1", "--frames"},
        {"predict '%s' --plot-size 10", "--plot-size"},
        {"predict '%s' --frobnicate", "--frobnicate"},
        {"predict '%s' --ratio", "--ratio"},
        {"predict '%s' -o", "-o"},
        {"info '%s' --bogus", "--bogus"},
        {"fit '%s' -j 0 -o x.csv", "-j"},
        {"fit '%s' --fit-method x -o x.csv", "--fit-method"},
        {"fit '%s'", "-o"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char args[1024], *err = NULL;
        snprintf(args, sizeof args, cases[i].args, f);
        int rc = run(&err, 1, "%s", args);
        if (rc != 2 || count_lines(err) != 1 || !strstr(err, cases[i].name))
            print_message("case '%s': exit %d, stderr: %s\n", args, rc, err);
        assert_int_equal(rc, 2);
        assert_int_equal(count_lines(err), 1);
        assert_non_null(strstr(err, cases[i].name));
        free(err);
    }
    char *err = NULL;
    assert_int_equal(run(&err, 1, "predict"), 2); /* missing FILE */
    assert_int_equal(count_lines(err), 1);
    free(err);
    assert_int_equal(run(NULL, 0, "frobnicate"), 2);
}

static void t_predict_csv(void **s) {
    (void)s;
    const char *f = synth_path();
    const char *out = tu_tmppath("path.csv");
    char *so = NULL;
    assert_int_equal(run(&so, 0, "predict '%s' --ratio 1e6 -o '%s'", f, out), 0);
    free(so);
    assert_no_temp(out);
    csv_table t;
    char *text = tu_read_file(out, NULL);
    assert_non_null(text);
    const char *hdr = "frame,t_s,obs_x_um,obs_y_um,pred_x_um,pred_y_um\n";
    assert_true(strncmp(text, hdr, strlen(hdr)) == 0);
    csv_parse(text, &t);
    assert_int_equal(t.ncols, 6);
    assert_int_equal(t.nrows, 1 + SY_NFRAMES);
    /* first row: the origin is the first observed centre of mass */
    assert_true(fabs(num(t.cell[1][2])) < 1e-6 && fabs(num(t.cell[1][3])) < 1e-6);
    assert_true(fabs(num(t.cell[1][4])) < 1e-6 && fabs(num(t.cell[1][5])) < 1e-6);
    for (int r = 1; r < t.nrows; r++) {
        assert_int_equal((int)num(t.cell[r][0]), r - 1);
        assert_true(fabs(num(t.cell[r][1]) - (r - 1) / SY_FPS) < 1e-6);
    }
    /* the observed displacement over two periods: 2 lambda J0(psi0) along the rotated x axis,
     * and the same as the centre of mass computed here */
    double dx, dy;
    synth_displacement(0.7, SY_NFRAMES - 1, &dx, &dy);
    const double d_exact = 2 * SY_LAMBDA * j0(0.7);
    assert_true(fabs(hypot(dx, dy) - d_exact) < 1e-3 * d_exact);
    const char **last = (const char **)t.cell[t.nrows - 1];
    double ox = num(last[2]), oy = num(last[3]), px = num(last[4]), py = num(last[5]);
    if (fabs(ox - dx) > 2e-3 * d_exact || fabs(oy - dy) > 2e-3 * d_exact)
        print_message("observed end (%g, %g), expected (%g, %g)\n", ox, oy, dx, dy);
    assert_true(fabs(ox - dx) < 2e-3 * d_exact && fabs(oy - dy) < 2e-3 * d_exact);
    /* no slip: the predicted path follows the observed one */
    if (hypot(px - ox, py - oy) > 0.01 * d_exact)
        print_message("K = 1e6: predicted end (%g, %g), observed (%g, %g)\n", px, py, ox, oy);
    assert_true(hypot(px - ox, py - oy) < 0.01 * d_exact);
    double maxdev = 0;
    for (int r = 1; r < t.nrows; r++)
        maxdev = fmax(maxdev, hypot(num(t.cell[r][4]) - num(t.cell[r][2]), num(t.cell[r][5]) - num(t.cell[r][3])));
    assert_true(maxdev < 0.01 * d_exact);
    csv_free(&t);

    /* -o - writes the same CSV to stdout */
    char *stdout_csv = NULL;
    assert_int_equal(run(&stdout_csv, 0, "predict '%s' --ratio 1e6 -o -", f), 0);
    char *again = tu_read_file(out, NULL);
    assert_string_equal(stdout_csv, again);
    free(stdout_csv);
    free(again);
    unlink(out);
}

/* Smallest K at which the travelling-sinusoid formula gives >= 98 % of the no-slip speed:
 * (K-1)s2 / (1 + (K-1)s2) >= 0.98 with s2 = <sin^2 psi> = (1 - J0(2 psi0))/2. */
static double k_no_slip_min(double psi0) { return 1 + 49 / ((1 - j0(2 * psi0)) / 2); }

static const char *k_json_keys[] = {"model", "ratio", "phi", "diverged", "frames", "segments",
                                    "fit_error", "obs_distance_um", "pred_distance_um", "seconds"};

static void t_predict_json(void **s) {
    (void)s;
    const char *f = synth_path();
    char *out = NULL;
    assert_int_equal(run(&out, 0, "predict '%s' --json", f), 0);
    assert_int_equal(count_lines(out), 1);
    yajl_val v = json_parse(out);
    assert_true(v->u.object.len >= 10);
    for (int i = 0; i < 10; i++) assert_string_equal(v->u.object.keys[i], k_json_keys[i]);
    assert_string_equal(jstr(v, "model"), "linear");
    assert_true(YAJL_IS_NULL(jget(v, "phi")));
    assert_int_equal((int)jnum(v, "frames"), SY_NFRAMES);
    assert_int_equal((int)jnum(v, "segments"), 1);
    assert_true(jnum(v, "seconds") >= 0);
    /* the synthetic worm does not slip: the fit must find a K at which RFT predicts at least
     * 98 % of the no-slip speed, or report that no slip fits best */
    assert_true(YAJL_IS_TRUE(jget(v, "diverged")) || jnum(v, "ratio") > k_no_slip_min(0.7));
    /* the observed path length is at least the net displacement */
    assert_true(jnum(v, "obs_distance_um") >= 2 * SY_LAMBDA * j0(0.7) * 0.999);
    yajl_tree_free(v);
    free(out);
}

/* Finite K: the travelling-sinusoid formula (physics.md) gives the speed relative to no slip,
 * (K-1)<sin^2 psi> / (1 + (K-1)<sin^2 psi>), <sin^2 psi> = (1 - J0(2 psi0))/2. */
static void t_predict_slip_at_k(void **s) {
    (void)s;
    const char *f = synth_path();
    const double ks[] = {7, 40};
    for (int i = 0; i < 2; i++) {
        const char *out = tu_tmppath("slip.csv");
        assert_int_equal(run(NULL, 0, "predict '%s' --ratio %g -o '%s'", f, ks[i], out), 0);
        csv_table t;
        csv_parse(tu_read_file(out, NULL), &t);
        const char **last = (const char **)t.cell[t.nrows - 1];
        double obs = hypot(num(last[2]), num(last[3])), pred = hypot(num(last[4]), num(last[5]));
        double s2 = (1 - j0(1.4)) / 2, want = (ks[i] - 1) * s2 / (1 + (ks[i] - 1) * s2);
        print_message("K = %g: predicted/observed displacement %.4f, infinite-body formula %.4f\n",
                      ks[i], pred / obs, want);
        assert_true(fabs(pred / obs - want) < 0.05 * want);
        csv_free(&t);
        unlink(out);
    }
}

static void t_predict_gap_segments(void **s) {
    (void)s;
    /* 40 frames (1.33 s) missing in the middle: two segments at the default 1 s limit, one
     * (gap filled) with --max-gap 2 */
    const char *f = tu_tmppath("gap.csv");
    write_synth_csv(f, 0.7, SY_NFRAMES, 60, 100);
    char *out = NULL;
    assert_int_equal(run(&out, 0, "predict '%s' --ratio 40 --json", f), 0);
    yajl_val v = json_parse(out);
    assert_int_equal((int)jnum(v, "segments"), 2);
    assert_int_equal((int)jnum(v, "frames"), SY_NFRAMES - 40);
    yajl_tree_free(v);
    free(out);
    assert_int_equal(run(&out, 0, "predict '%s' --ratio 40 --json --max-gap 2", f), 0);
    v = json_parse(out);
    assert_int_equal((int)jnum(v, "segments"), 1);
    assert_int_equal((int)jnum(v, "frames"), SY_NFRAMES);
    yajl_tree_free(v);
    free(out);
    /* --frames keeps the first N */
    assert_int_equal(run(&out, 0, "predict '%s' --ratio 40 --json --frames 50", f), 0);
    v = json_parse(out);
    assert_int_equal((int)jnum(v, "frames"), 50);
    yajl_tree_free(v);
    free(out);
    unlink(f);
}

static void t_predict_bad_file(void **s) {
    (void)s;
    const char *bad = tu_tmppath("broken.csv");
    const char *text = "frame,t_s,x0_um,y0_um,x1_um,y1_um\n0,0,1,2,3,4\n1,0.033,1,2,oops,4\n";
    assert_int_equal(tu_write_file(bad, text, strlen(text)), 0);
    const char *out = tu_tmppath("never.csv");
    const char *png = tu_tmppath("never.png");
    unlink(out);
    char *err = NULL;
    assert_int_equal(run(&err, 1, "predict '%s' -o '%s' --plot '%s'", bad, out, png), 1);
    assert_int_equal(count_lines(err), 1);
    assert_true(strncmp(err, bad, strlen(bad)) == 0); /* "FILE: place: what" */
    free(err);
    assert_false(file_exists(out));
    assert_false(file_exists(png));
    assert_no_temp(out);
    /* a pre-existing output is left untouched */
    const char *keep = "keep me\n";
    assert_int_equal(tu_write_file(out, keep, strlen(keep)), 0);
    assert_int_equal(run(NULL, 0, "predict '%s' -o '%s'", bad, out), 1);
    char *after = tu_read_file(out, NULL);
    assert_string_equal(after, keep);
    free(after);
    /* a missing file */
    assert_int_equal(run(&err, 1, "predict /nonexistent/x.wcon -o '%s'", out), 1);
    assert_int_equal(count_lines(err), 1);
    assert_non_null(strstr(err, "/nonexistent/x.wcon"));
    free(err);
    after = tu_read_file(out, NULL);
    assert_string_equal(after, keep);
    free(after);
    assert_no_temp(out);
    unlink(out);
    unlink(bad);
}

/* Pixels of the PNG close to a colour. */
static int count_colour(cairo_surface_t *img, double r, double g, double b, double tol) {
    int w = cairo_image_surface_get_width(img), h = cairo_image_surface_get_height(img);
    int stride = cairo_image_surface_get_stride(img), n = 0;
    const unsigned char *d = cairo_image_surface_get_data(img);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            uint32_t px = *(const uint32_t *)(d + (size_t)y * stride + 4 * x);
            double pr = ((px >> 16) & 255) / 255.0, pg = ((px >> 8) & 255) / 255.0, pb = (px & 255) / 255.0;
            if (fabs(pr - r) < tol && fabs(pg - g) < tol && fabs(pb - b) < tol) n++;
        }
    return n;
}

static void t_predict_plot(void **s) {
    (void)s;
    const char *f = synth_path();
    const char *png = tu_tmppath("fig.png");
    assert_int_equal(run(NULL, 0, "predict '%s' --plot '%s' --plot-size 1000x640", f, png), 0);
    assert_no_temp(png);
    cairo_surface_t *img = cairo_image_surface_create_from_png(png);
    assert_int_equal(cairo_surface_status(img), CAIRO_STATUS_SUCCESS);
    assert_int_equal(cairo_image_surface_get_width(img), 1000);
    assert_int_equal(cairo_image_surface_get_height(img), 640);
    cairo_surface_flush(img);
    int total = 1000 * 640;
    int white = count_colour(img, 1, 1, 1, 0.02) + count_colour(img, 0.985, 0.985, 0.975, 0.02);
    /* not blank: paths, worm and text cover a few per cent of the figure */
    assert_true(total - white > total / 100);
    /* the observed path (black), the best fit (red), K = 7 (blue), no slip (green) and the head
     * marker (orange) are all drawn */
    const double col[5][3] = {{0.05, 0.05, 0.05}, {0.85, 0.15, 0.1}, {0.15, 0.4, 0.85},
                              {0.1, 0.6, 0.25}, {0.9, 0.55, 0.0}};
    /* legend samples alone give ~100 px a colour; no slip lies under the best fit here */
    const int min_px[5] = {300, 300, 150, 10, 30};
    for (int i = 0; i < 5; i++) {
        int n = count_colour(img, col[i][0], col[i][1], col[i][2], 0.1);
        if (n <= min_px[i]) print_message("colour %d: %d pixels\n", i, n);
        assert_true(n > min_px[i]);
    }
    cairo_surface_destroy(img);
    unlink(png);
}

/* ---- real data -------------------------------------------------------------------------------- */

static void t_predict_wt2(void **s) {
    (void)s;
    TU_SHARED_OR_SKIP(mat, "wt2/CB4853_short_features.mat");
    char *out = NULL;
    assert_int_equal(run(&out, 0, "predict '%s' --json", mat), 0);
    yajl_val v = json_parse(out);
    /* 400 skeleton frames plus 99 missing in short gaps (filled), trailing 207 dropped */
    assert_int_equal((int)jnum(v, "frames"), 499);
    assert_int_equal((int)jnum(v, "segments"), 1);
    double K = jnum(v, "ratio");
    /* the centroid moves ~4 mm in 16.6 s */
    double obs = jnum(v, "obs_distance_um");
    assert_true(obs > 3500 && obs < 7000);
    yajl_tree_free(v);
    free(out);
    /* Keaveny & Brown: K = 7 (dragging experiments) undershoots the observed path */
    assert_int_equal(run(&out, 0, "predict '%s' --json --ratio 7", mat), 0);
    v = json_parse(out);
    assert_true(jnum(v, "pred_distance_um") < 0.8 * obs);
    assert_true(jnum(v, "ratio") == 7);
    yajl_tree_free(v);
    free(out);
    /* the same skeletons as WCON give the same fit */
    const char *wcon = tu_shared("wt2/CB4853_short.wcon");
    if (wcon) {
        char w[4096];
        snprintf(w, sizeof w, "%s", wcon);
        assert_int_equal(run(&out, 0, "predict '%s' --json", w), 0);
        yajl_val v2 = json_parse(out);
        assert_true(tu_reldiff(jnum(v2, "ratio"), K) < 1e-6);
        assert_int_equal((int)jnum(v2, "frames"), 499);
        yajl_tree_free(v2);
        free(out);
    }
}

static void t_predict_posture_only(void **s) {
    (void)s;
    TU_SHARED_OR_SKIP(ew, "eigenworms/N2_2010-10-01___11_43_48.mat");
    const char *csv = tu_tmppath("ew.csv");
    char *err = NULL;
    assert_int_equal(run(&err, 1, "predict '%s' --frames 300 --ratio 100 -o '%s'", ew, csv), 0);
    free(err);
    csv_table t;
    csv_parse(tu_read_file(csv, NULL), &t);
    assert_int_equal(t.nrows, 301);
    for (int r = 1; r < t.nrows; r++) {
        assert_string_equal(t.cell[r][2], "");
        assert_string_equal(t.cell[r][3], "");
        assert_true(isfinite(num(t.cell[r][4])));
    }
    csv_free(&t);
    unlink(csv);
    /* K cannot be fitted without an observed path */
    assert_int_equal(run(&err, 1, "predict '%s' --frames 300 --ratio fit", ew), 1);
    assert_int_equal(count_lines(err), 1);
    free(err);
    char *out = NULL;
    assert_int_equal(run(&out, 0, "predict '%s' --frames 300 --json --ratio 100", ew), 0);
    yajl_val v = json_parse(out);
    assert_true(YAJL_IS_NULL(jget(v, "obs_distance_um")));
    assert_true(jnum(v, "pred_distance_um") > 0);
    yajl_tree_free(v);
    free(out);
}

/* ---- info ---------------------------------------------------------------------------------- */

static yajl_val info_json(const char *path) {
    char *out = NULL;
    int rc = run(&out, 0, "info '%s'", path);
    if (rc != 0) print_message("info %s: exit %d\n", path, rc);
    assert_int_equal(rc, 0);
    assert_int_equal(count_lines(out), 1);
    yajl_val v = json_parse(out);
    free(out);
    const char *keys[] = {"format", "file", "chunks", "strain", "metadata", "units", "worms"};
    for (int i = 0; i < 7; i++) {
        if (!jget(v, keys[i])) print_message("info %s: no key '%s'\n", path, keys[i]);
        assert_non_null(jget(v, keys[i]));
    }
    assert_true(YAJL_IS_ARRAY(jget(v, "worms")));
    return v;
}

static yajl_val worm_at(yajl_val v, size_t i) {
    yajl_val w = jget(v, "worms");
    assert_true(i < w->u.array.len);
    return w->u.array.values[i];
}

static int cmp_str(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

static void t_info_conformance_all(void **s) {
    (void)s;
    TU_SHARED_OR_SKIP(dir, "wcon-conformance");
    char d[4096];
    snprintf(d, sizeof d, "%s", dir);
    DIR *dd = opendir(d);
    assert_non_null(dd);
    char *names[512];
    int n = 0;
    struct dirent *e;
    while ((e = readdir(dd)) && n < 512) {
        size_t l = strlen(e->d_name);
        if ((l > 5 && strcmp(e->d_name + l - 5, ".wcon") == 0) || (l > 4 && strcmp(e->d_name + l - 4, ".zip") == 0)) {
            names[n] = malloc(strlen(d) + l + 2);
            sprintf(names[n], "%s/%s", d, e->d_name);
            n++;
        }
    }
    closedir(dd);
    assert_true(n >= 80);
    qsort(names, (size_t)n, sizeof names[0], cmp_str);
    /* one process for all files (start-up dominates the run time): one JSON line per file */
    size_t cap = 256;
    for (int i = 0; i < n; i++) cap += strlen(names[i]) + 3;
    char *args = malloc(cap);
    strcpy(args, "info");
    for (int i = 0; i < n; i++) {
        strcat(args, " '");
        strcat(args, names[i]);
        strcat(args, "'");
    }
    char *out = NULL, *err = NULL;
    int rc = run(&out, 0, "%s", args);
    if (rc != 0) {
        run(&err, 1, "%s", args);
        print_message("info failed (exit %d): %s\n", rc, err);
        free(err);
    }
    assert_int_equal(rc, 0);
    assert_int_equal(count_lines(out), n);
    char *line = out;
    for (int i = 0; i < n; i++) {
        char *nl = strchr(line, '\n');
        *nl = 0;
        yajl_val v = json_parse(line);
        const char *keys[] = {"format", "file", "chunks", "strain", "metadata", "units", "worms"};
        for (int k = 0; k < 7; k++) assert_non_null(jget(v, keys[k]));
        assert_string_equal(jstr(v, "format"), "wcon");
        assert_string_equal(jstr(v, "file"), names[i]);
        yajl_val worms = jget(v, "worms");
        assert_true(YAJL_IS_ARRAY(worms));
        for (size_t k = 0; k < worms->u.array.len; k++) {
            yajl_val w = worms->u.array.values[k];
            const char *holds = jstr(w, "holds");
            assert_true(strcmp(holds, "skeleton") == 0 || strcmp(holds, "centroid") == 0 ||
                        strcmp(holds, "perimeter") == 0);
            assert_true(jnum(w, "frames") >= 1);
            assert_true(jnum(w, "points_per_frame") >= 1);
        }
        yajl_tree_free(v);
        line = nl + 1;
        free(names[i]);
    }
    free(out);
    free(args);
}

static void t_info_conformance_values(void **s) {
    (void)s;
    TU_SHARED_OR_SKIP(spine, "wcon-conformance/data_spine.wcon");
    yajl_val v = info_json(spine);
    const char *ut[] = {"units", "read", "x", NULL};
    assert_string_equal(YAJL_GET_STRING(yajl_tree_get(v, ut, yajl_t_string)), "mm");
    const char *fx[] = {"units", "converted", "xy_to_um", NULL};
    assert_true(fabs(YAJL_GET_DOUBLE(yajl_tree_get(v, fx, yajl_t_number)) - 1000) < 1e-9);
    yajl_val w = worm_at(v, 0);
    assert_string_equal(jstr(w, "id"), "123");
    assert_int_equal((int)jnum(w, "frames"), 1);
    assert_int_equal((int)jnum(w, "points_per_frame"), 5);
    assert_string_equal(jstr(w, "holds"), "skeleton");
    /* four steps of (0.2, 0.3) mm */
    const char *lv[] = {"length_um", "value", NULL}, *ls[] = {"length_um", "source", NULL};
    assert_true(fabs(YAJL_GET_DOUBLE(yajl_tree_get(w, lv, yajl_t_number)) - 4000 * sqrt(0.13)) < 1e-6);
    assert_string_equal(YAJL_GET_STRING(yajl_tree_get(w, ls, yajl_t_string)), "computed");
    yajl_tree_free(v);

    TU_SHARED_OR_SKIP(times, "wcon-conformance/examples_all_times.wcon");
    v = info_json(times);
    assert_int_equal(jget(v, "worms")->u.array.len, 6);
    /* worm "3": five records merged, t = 0 1 5 11 15 16 19 26 33 34 */
    yajl_val w3 = NULL;
    for (size_t i = 0; i < 6; i++)
        if (strcmp(jstr(worm_at(v, i), "id"), "3") == 0) w3 = worm_at(v, i);
    assert_non_null(w3);
    assert_int_equal((int)jnum(w3, "frames"), 10);
    assert_int_equal((int)jnum(w3, "points_per_frame"), 2);
    assert_true(fabs(jnum(w3, "duration_s") - 34) < 1e-9);
    /* median step 4 s: steps of 7 s exceed 1.5 intervals, the 6 s one does not */
    const char *gc[] = {"time_gaps", "count", NULL}, *gl[] = {"time_gaps", "longest_s", NULL};
    assert_int_equal((int)YAJL_GET_INTEGER(yajl_tree_get(w3, gc, yajl_t_number)), 2);
    assert_true(fabs(YAJL_GET_DOUBLE(yajl_tree_get(w3, gl, yajl_t_number)) - 7) < 1e-9);
    yajl_tree_free(v);

    TU_SHARED_OR_SKIP(cen, "wcon-conformance/data_centroids.wcon");
    v = info_json(cen);
    w = worm_at(v, 0);
    assert_int_equal((int)jnum(w, "frames"), 2);
    assert_int_equal((int)jnum(w, "points_per_frame"), 1);
    assert_true(YAJL_IS_TRUE(jget(w, "has_centroid")));
    yajl_tree_free(v);

    TU_SHARED_OR_SKIP(multi, "wcon-conformance/multiworm.wcon");
    v = info_json(multi);
    assert_string_equal(jstr(v, "strain"), "CB4856");
    const char *lab[] = {"metadata", "lab", "name", NULL};
    assert_string_equal(YAJL_GET_STRING(yajl_tree_get(v, lab, yajl_t_string)), "Behavioural Genomics");
    yajl_tree_free(v);

    TU_SHARED_OR_SKIP(foot, "wcon-conformance/units_length_foot.wcon");
    v = info_json(foot);
    const char *rx[] = {"units", "read", "x", NULL};
    assert_string_equal(YAJL_GET_STRING(yajl_tree_get(v, rx, yajl_t_string)), "ft");
    assert_true(fabs(YAJL_GET_DOUBLE(yajl_tree_get(v, fx, yajl_t_number)) - 304800) < 1e-6);
    yajl_tree_free(v);

    TU_SHARED_OR_SKIP(minimal, "wcon-conformance/minimal.wcon");
    v = info_json(minimal);
    assert_int_equal(jget(v, "worms")->u.array.len, 0);
    yajl_tree_free(v);
}

static void t_info_shared_files(void **s) {
    (void)s;
    TU_SHARED_OR_SKIP(mat, "wt2/CB4853_short_features.mat");
    yajl_val v = info_json(mat);
    yajl_val w = worm_at(v, 0);
    assert_int_equal((int)jnum(w, "frames"), 706);
    assert_int_equal((int)jnum(w, "points_per_frame"), 49);
    assert_int_equal((int)jnum(w, "frames_with_skeleton"), 400);
    assert_true(fabs(jnum(w, "fps") - 30.03) < 0.01);
    /* 99 frames missing in short gaps, frames 499-705 (207) after the worm hit the boundary */
    const char *nm[] = {"nan_gaps", "missing_frames", NULL}, *nt[] = {"nan_gaps", "trailing_frames", NULL},
               *nl[] = {"nan_gaps", "leading_frames", NULL};
    assert_int_equal((int)YAJL_GET_INTEGER(yajl_tree_get(w, nm, yajl_t_number)), 99);
    assert_int_equal((int)YAJL_GET_INTEGER(yajl_tree_get(w, nt, yajl_t_number)), 207);
    assert_int_equal((int)YAJL_GET_INTEGER(yajl_tree_get(w, nl, yajl_t_number)), 0);
    const char *lsrc[] = {"length_um", "source", NULL}, *lval[] = {"length_um", "value", NULL};
    assert_string_equal(YAJL_GET_STRING(yajl_tree_get(w, lsrc, yajl_t_string)), "file");
    assert_true(fabs(YAJL_GET_DOUBLE(yajl_tree_get(w, lval, yajl_t_number)) - 894.9) < 0.5);
    assert_true(YAJL_IS_FALSE(jget(w, "posture_only")));
    yajl_tree_free(v);

    TU_SHARED_OR_SKIP(wcon, "wt2/CB4853_short.wcon");
    v = info_json(wcon);
    w = worm_at(v, 0);
    /* frames without a skeleton are left out of the WCON: gaps in t */
    assert_int_equal((int)jnum(w, "frames"), 400);
    const char *gc[] = {"time_gaps", "count", NULL};
    assert_true(YAJL_GET_INTEGER(yajl_tree_get(w, gc, yajl_t_number)) > 0);
    yajl_tree_free(v);

    TU_SHARED_OR_SKIP(npy, "kymograms/omega_turn.npy");
    v = info_json(npy);
    w = worm_at(v, 0);
    assert_int_equal((int)jnum(w, "frames"), 600);
    assert_true(YAJL_IS_TRUE(jget(w, "posture_only")));
    yajl_tree_free(v);

    TU_SHARED_OR_SKIP(ewdir, "eigenworms");
    char d[4096];
    snprintf(d, sizeof d, "%s", ewdir);
    DIR *dd = opendir(d);
    assert_non_null(dd);
    struct dirent *e;
    while ((e = readdir(dd))) {
        size_t l = strlen(e->d_name);
        if (l < 5 || strcmp(e->d_name + l - 4, ".mat") != 0 || strcmp(e->d_name, "eigenWorms.mat") == 0)
            continue;
        char p[8192];
        snprintf(p, sizeof p, "%s/%s", d, e->d_name);
        v = info_json(p);
        w = worm_at(v, 0);
        assert_true(jnum(w, "frames") > 20000);
        assert_true(YAJL_IS_TRUE(jget(w, "posture_only")));
        yajl_tree_free(v);
    }
    closedir(dd);
}

static void t_info_bad_file(void **s) {
    (void)s;
    const char *bad = tu_tmppath("bad.wcon");
    const char *text = "{\"units\":{\"t\":\"s\",\"x\":\"mm\",\"y\":\"mm\"}, \"data\":[{\"id\":1, \"t\":[0], ";
    assert_int_equal(tu_write_file(bad, text, strlen(text)), 0);
    char *err = NULL, *out = NULL;
    assert_int_equal(run(&err, 1, "info '%s'", bad), 1);
    assert_int_equal(count_lines(err), 1);
    assert_true(strncmp(err, bad, strlen(bad)) == 0);
    free(err);
    assert_int_equal(run(&out, 0, "info '%s'", bad), 1);
    assert_string_equal(out, ""); /* nothing on stdout */
    free(out);
    unlink(bad);
}

/* ---- fit ------------------------------------------------------------------------------------ */

static void t_fit_table(void **s) {
    (void)s;
    const char *a = synth_path();
    char b[4096], bad[4096], c[4096];
    snprintf(b, sizeof b, "%s", tu_tmppath("synth_b.csv"));
    write_synth_csv(b, 0.5, 100, -1, -1);
    snprintf(bad, sizeof bad, "%s", tu_tmppath("fit_broken.csv"));
    const char *junk = "frame,t_s,x0_um\nnonsense\n";
    assert_int_equal(tu_write_file(bad, junk, strlen(junk)), 0);
    snprintf(c, sizeof c, "%s", tu_tmppath("synth_c.csv"));
    write_synth_csv(c, 0.9, 120, 40, 80);
    const char *wt2 = tu_shared("wt2/CB4853_short.wcon");
    char extra[4200] = "";
    if (wt2) snprintf(extra, sizeof extra, "'%s'", wt2);

    char t1[4096], t2[4096];
    snprintf(t1, sizeof t1, "%s", tu_tmppath("fit1.csv"));
    snprintf(t2, sizeof t2, "%s", tu_tmppath("fit2.csv"));
    char *sum1 = NULL, *sum2 = NULL;
    assert_int_equal(run(&sum1, 0, "fit '%s' '%s' '%s' '%s' %s -j 1 -o '%s'", a, b, bad, c, extra, t1), 1);
    assert_int_equal(run(&sum2, 0, "fit '%s' '%s' '%s' '%s' %s -j 2 -o '%s'", a, b, bad, c, extra, t2), 1);
    char *x1 = tu_read_file(t1, NULL), *x2 = tu_read_file(t2, NULL);
    assert_non_null(x1);
    assert_non_null(x2);
    assert_string_equal(x1, x2); /* deterministic regardless of -j */
    assert_string_equal(sum1, sum2);
    free(x2);
    csv_table t;
    csv_parse(x1, &t);
    assert_int_equal(t.ncols, 12);
    const char *hdr[] = {"file", "worm", "strain", "frames", "K", "diverged", "fit_error",
                         "obs_distance_um", "pred_distance_um", "error", "K_lo", "K_hi"};
    for (int i = 0; i < 12; i++) assert_string_equal(t.cell[0][i], hdr[i]);
    assert_int_equal(t.nrows, 1 + 4 + (wt2 ? 1 : 0));
    /* input order */
    assert_string_equal(t.cell[1][0], a);
    assert_string_equal(t.cell[2][0], b);
    assert_string_equal(t.cell[3][0], bad);
    assert_string_equal(t.cell[4][0], c);
    /* the broken file: an error row, empty numbers */
    assert_true(strlen(t.cell[3][9]) > 0);
    assert_string_equal(t.cell[3][4], "");
    /* the synthetic worms follow their tracks: a K with at most 2 % slip, or no slip */
    const double psi0[5] = {0, 0.7, 0.5, 0, 0.9};
    for (int r = 1; r <= 4; r++) {
        if (r == 3) continue;
        assert_string_equal(t.cell[r][9], "");
        assert_true(strcmp(t.cell[r][5], "1") == 0 || num(t.cell[r][4]) > k_no_slip_min(psi0[r]));
    }
    assert_int_equal((int)num(t.cell[1][3]), SY_NFRAMES);
    assert_int_equal((int)num(t.cell[2][3]), 100);
    assert_int_equal((int)num(t.cell[4][3]), 80); /* 40 frames missing, two segments */
    if (wt2) {
        assert_string_equal(t.cell[5][9], "");
        assert_int_equal((int)num(t.cell[5][3]), 499);
        assert_true(num(t.cell[5][4]) > 1);
        assert_string_equal(t.cell[5][2], "CB4853");
        assert_non_null(strstr(sum1, "CB4853"));
    }
    csv_free(&t);
    free(sum1);
    free(sum2);

    /* all good -> exit 0 */
    assert_int_equal(run(NULL, 0, "fit '%s' '%s' -o '%s'", a, b, t1), 0);
    unlink(t1);
    unlink(t2);
    unlink(b);
    unlink(c);
    unlink(bad);
}

/* Postures moved by linear RFT at a known K (tests/synth.c), written as CSV at 30 fps: the fit
 * through the whole tool (CSV reader, preprocessing, Brent) must recover K. */
static void write_moved_csv(const char *path, double K, int nf) {
    const int np = 49;
    double *BX = malloc(sizeof(double) * np * nf), *BY = malloc(sizeof(double) * np * nf);
    double *X = malloc(sizeof(double) * np * nf), *Y = malloc(sizeof(double) * np * nf);
    assert_true(BX && BY && X && Y);
    synth_wave(0.9, 0.65, 0.4 / SY_FPS, np, nf, BX, BY); /* 0.4 Hz, wavelength 0.65 L */
    assert_int_equal(synth_move_linear(BX, BY, np, nf, K, X, Y), 0);
    assert_int_equal(synth_write_csv(path, X, Y, nf, np, 1000.0, SY_FPS), 0);
    free(BX);
    free(BY);
    free(X);
    free(Y);
}

static void t_fit_recovers_k(void **s) {
    (void)s;
    const double ks[] = {5, 40, 150};
    char paths[3][4096], args[16000] = "fit -j 2";
    for (int i = 0; i < 3; i++) {
        char name[64];
        snprintf(name, sizeof name, "moved_k%g.csv", ks[i]);
        snprintf(paths[i], sizeof paths[i], "%s", tu_tmppath(name));
        write_moved_csv(paths[i], ks[i], 120);
        strcat(args, " '");
        strcat(args, paths[i]);
        strcat(args, "'");
    }
    char table[4096];
    snprintf(table, sizeof table, "%s", tu_tmppath("moved_fit.csv"));
    char *sum = NULL;
    assert_int_equal(run(&sum, 0, "%s -o '%s'", args, table), 0);
    /* the summary: one strain row "(unknown)" with n = 3 and the median of the three K */
    assert_non_null(strstr(sum, "(unknown)"));
    free(sum);
    csv_table t;
    csv_parse(tu_read_file(table, NULL), &t);
    assert_int_equal(t.nrows, 4);
    for (int i = 0; i < 3; i++) {
        double K = num(t.cell[i + 1][4]);
        print_message("moved at K = %g: fitted %.6g\n", ks[i], K);
        assert_true(fabs(K - ks[i]) < 1e-3 * ks[i]);
        assert_string_equal(t.cell[i + 1][5], "0");
        assert_int_equal((int)num(t.cell[i + 1][3]), 120);
    }
    csv_free(&t);
    /* the same through predict --fit-method nelder-mead (the reference's fminsearch, tol 1e-2) */
    char *out = NULL;
    assert_int_equal(run(&out, 0, "predict '%s' --json --fit-method nelder-mead", paths[1]), 0);
    yajl_val v = json_parse(out);
    assert_true(fabs(jnum(v, "ratio") - 40) < 0.02 * 40);
    assert_string_equal(jstr(v, "fit_method"), "nelder-mead");
    yajl_tree_free(v);
    free(out);
    for (int i = 0; i < 3; i++) unlink(paths[i]);
    unlink(table);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(t_help),
        cmocka_unit_test(t_bad_options),
        cmocka_unit_test(t_predict_csv),
        cmocka_unit_test(t_predict_json),
        cmocka_unit_test(t_predict_slip_at_k),
        cmocka_unit_test(t_predict_gap_segments),
        cmocka_unit_test(t_predict_bad_file),
        cmocka_unit_test(t_predict_plot),
        cmocka_unit_test(t_predict_wt2),
        cmocka_unit_test(t_predict_posture_only),
        cmocka_unit_test(t_info_conformance_all),
        cmocka_unit_test(t_info_conformance_values),
        cmocka_unit_test(t_info_shared_files),
        cmocka_unit_test(t_info_bad_file),
        cmocka_unit_test(t_fit_table),
        cmocka_unit_test(t_fit_recovers_k),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    unlink(synth_path());
    return rc;
}
