/* cli_util.c — helpers shared by the subcommands (see cli_util.h). */
#define _POSIX_C_SOURCE 200809L
#include "cli_util.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <time.h>

#include <yajl/yajl_parse.h>

/* ---- option parsing ------------------------------------------------------------------ */

const int cli_fit_methods[2] = {RFT_FIT_BRENT, RFT_FIT_NELDER_MEAD};

cli_rft_opts cli_rft_opts_default(void) {
    cli_rft_opts o;
    memset(&o, 0, sizeof o);
    o.max_gap_s = 1.0;
    o.method = RFT_FIT_BRENT;
    o.body_frame = -1;
    return o;
}

/* ---- reading ------------------------------------------------------------------------- */

io_read_def cli_read_def(const cli_rft_opts *o) {
    io_read_def d = io_read_default_def();
    if (o) {
        d.worm = o->worm;
        d.max_frames = o->max_frames;
        d.eigen_basis = o->basis;
        d.fps = o->fps;
        d.um_per_px = o->um_per_px;
        d.min_frames = o->min_frames;
        d.uncalibrated_ok = o->uncalibrated_ok;
    }
    return d;
}

int cli_read(const char *path, const cli_rft_opts *o, io_recording *rec, char *err, size_t errlen) {
    io_read_def d = cli_read_def(o);
    int rc = io_read(path, &d, rec, err, errlen);
    if (rc != WC_OK) return rc;
    /* Readers are asked for one worm; make sure that is what we got. */
    if (o && o->worm) {
        int k = io_recording_find(rec, o->worm);
        if (k < 0) {
            snprintf(err, errlen, "%s: --worm: no worm with id '%s'", path, o->worm);
            io_recording_free(rec);
            return WC_EARG;
        }
        io_recording_keep_worm(rec, k);
    }
    if (o && o->max_frames > 0) {
        /* Same for the frame limit: enforce it even if a reader ignores it. */
        for (int i = 0; i < rec->nworms; i++)
            if (rec->worms[i].nframes > o->max_frames) rec->worms[i].nframes = o->max_frames;
    }
    return WC_OK;
}

const char *cli_holds_name(io_holds h) {
    switch (h) {
    case IO_HOLDS_SKELETON: return "skeleton";
    case IO_HOLDS_CENTROID: return "centroid";
    case IO_HOLDS_PERIMETER: return "perimeter";
    }
    return "unknown";
}

int cli_worm_track(const char *path, const io_worm *w, const cli_rft_opts *o, rft_track *tr,
                   char *err, size_t errlen) {
    memset(tr, 0, sizeof *tr);
    if (w->holds != IO_HOLDS_SKELETON || w->npts < 2) {
        snprintf(err, errlen, "%s: worm %s: holds %s data only, no skeletons to predict from", path,
                 w->id, cli_holds_name(w->holds));
        return -1;
    }
    rft_preproc_def pd = rft_preproc_default_def();
    pd.max_gap_s = o->max_gap_s;
    /* normalise by the file's own mean body length when it has one (Worm Tracker 2's
     * worm.morphology.length, as the reference code does); else by the skeletons' mean length */
    if (isfinite(w->length_um) && w->length_um > 0) pd.length_um = w->length_um;
    char rerr[512] = "";
    int rc = rft_preprocess(w->t, w->fps, w->x, w->y, w->nframes, w->npts, &pd, tr, rerr, sizeof rerr);
    if (rc != WC_OK) {
        snprintf(err, errlen, "%s: worm %s: %s", path, w->id, rerr[0] ? rerr : "preprocessing failed");
        rft_track_free(tr);
        return -1;
    }
    if (tr->nseg < 1) {
        snprintf(err, errlen, "%s: worm %s: no stretch of at least %d frames with a skeleton", path,
                 w->id, pd.min_frames);
        rft_track_free(tr);
        return -1;
    }
    return 0;
}

/* ---- JSON ---------------------------------------------------------------------------- */

yajl_gen cli_json_new(void) {
    yajl_gen g = yajl_gen_alloc(NULL);
    return g;
}

void cli_json_key(yajl_gen g, const char *key) {
    yajl_gen_string(g, (const unsigned char *)key, strlen(key));
}

void cli_json_str(yajl_gen g, const char *s) {
    if (!s)
        yajl_gen_null(g);
    else
        yajl_gen_string(g, (const unsigned char *)s, strlen(s));
}

void cli_json_num(yajl_gen g, double v) {
    if (!isfinite(v)) {
        yajl_gen_null(g);
        return;
    }
    char b[64];
    int n = snprintf(b, sizeof b, "%.17g", v);
    yajl_gen_number(g, b, (size_t)n);
}

void cli_json_int(yajl_gen g, long long v) { yajl_gen_integer(g, v); }

void cli_json_bool(yajl_gen g, int v) { yajl_gen_bool(g, v ? 1 : 0); }

/* yajl parser callbacks that forward every event to a generator (the yajl "reformat" idiom). */
static int fw_null(void *c) { return yajl_gen_null((yajl_gen)c) == yajl_gen_status_ok; }
static int fw_bool(void *c, int b) { return yajl_gen_bool((yajl_gen)c, b) == yajl_gen_status_ok; }
static int fw_number(void *c, const char *s, size_t l) {
    return yajl_gen_number((yajl_gen)c, s, l) == yajl_gen_status_ok;
}
static int fw_string(void *c, const unsigned char *s, size_t l) {
    return yajl_gen_string((yajl_gen)c, s, l) == yajl_gen_status_ok;
}
static int fw_map_open(void *c) { return yajl_gen_map_open((yajl_gen)c) == yajl_gen_status_ok; }
static int fw_map_close(void *c) { return yajl_gen_map_close((yajl_gen)c) == yajl_gen_status_ok; }
static int fw_arr_open(void *c) { return yajl_gen_array_open((yajl_gen)c) == yajl_gen_status_ok; }
static int fw_arr_close(void *c) { return yajl_gen_array_close((yajl_gen)c) == yajl_gen_status_ok; }

static const yajl_callbacks k_forward = {fw_null,     fw_bool,      NULL,       NULL,
                                         fw_number,   fw_string,    fw_map_open, fw_string,
                                         fw_map_close, fw_arr_open, fw_arr_close};

/* Syntax check first so a bad text never leaves a half-emitted value in g. */
static int json_valid(const char *json) {
    yajl_handle h = yajl_alloc(NULL, NULL, NULL);
    if (!h) return 0;
    int ok = yajl_parse(h, (const unsigned char *)json, strlen(json)) == yajl_status_ok &&
             yajl_complete_parse(h) == yajl_status_ok;
    yajl_free(h);
    return ok;
}

int cli_json_embed(yajl_gen g, const char *json) {
    if (!json || !json_valid(json)) {
        yajl_gen_null(g);
        return json ? -1 : 0;
    }
    yajl_handle h = yajl_alloc(&k_forward, NULL, g);
    if (!h) {
        yajl_gen_null(g);
        return -1;
    }
    int ok = yajl_parse(h, (const unsigned char *)json, strlen(json)) == yajl_status_ok &&
             yajl_complete_parse(h) == yajl_status_ok;
    yajl_free(h);
    return ok ? 0 : -1;
}

int cli_json_finish(yajl_gen g, FILE *f) {
    const unsigned char *buf = NULL;
    size_t len = 0;
    int rc = 0;
    if (yajl_gen_get_buf(g, &buf, &len) != yajl_gen_status_ok) rc = -1;
    if (rc == 0) {
        if (fwrite(buf, 1, len, f) != len || fputc('\n', f) == EOF || fflush(f) != 0) rc = -1;
    }
    yajl_gen_free(g);
    return rc;
}

/* ---- misc ---------------------------------------------------------------------------- */

void cli_csv_field(FILE *f, const char *s) {
    if (!s) return;
    if (strpbrk(s, ",\"\r\n") == NULL) {
        fputs(s, f);
        return;
    }
    fputc('"', f);
    for (const char *p = s; *p; p++) {
        if (*p == '"') fputc('"', f);
        fputc(*p, f);
    }
    fputc('"', f);
}

void cli_csv_num(FILE *f, double v) {
    if (isfinite(v)) fprintf(f, "%.10g", v);
}

double cli_now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

const char *cli_basename(const char *path) {
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}
