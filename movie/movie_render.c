/* movie_render.c — the movie of one or two worm sources (movie.h), in stages: the time window,
 * the output target (checked before any work), the GL context and buffers, the cameras, then
 * per frame: compose the scene description, move the cameras, render, write; finally close the
 * movie or move the frame directory into place. */
#define _POSIX_C_SOURCE 200809L
#include "movie/movie.h"

#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "movie/movie_priv.h"
#include "render/render.h"

movie_def movie_default_def(void) {
    movie_def d;
    memset(&d, 0, sizeof d);
    d.width = 640;
    d.height = 480;
    d.fps = 30;
    d.speed = 1;
    d.camera = MOVIE_CAMERA_FOLLOW;
    d.from_s = d.to_s = NAN;
    d.crf = 23;
    return d;
}

const char *movie_unsupported_ext(const char *path) {
    static const char *const ext[] = {".avi", ".mov", ".mkv", ".webm", ".gif", ".m4v", ".mpg", ".mpeg", ".wmv",
                                      ".flv", ".ogv", ".ts",  ".jpg", ".jpeg", ".tif", ".tiff", ".bmp", ".webp",
                                      ".svg", ".pdf", ".apng", NULL};
    for (const char *const *e = ext; *e; e++)
        if (wc_path_has_ext(path, *e)) return *e;
    return NULL;
}

movie_output movie_output_kind(const char *path) {
    if (wc_path_has_ext(path, ".mp4")) return MOVIE_OUT_MP4;
    if (wc_path_has_ext(path, ".png")) return MOVIE_OUT_PNG;
    return movie_unsupported_ext(path) ? MOVIE_OUT_UNSUPPORTED : MOVIE_OUT_DIR;
}

/* ---- postures ------------------------------------------------------------------------------- */

int movie_posture_at(const movie_source *s, double t, double *x, double *y) {
    int n = s->npts, N = s->nframes;
    if (t < s->t[0] - 0.5 || t > s->t[N - 1] + 0.5) return -1;
    int lo = 0, hi = N - 1;
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (s->t[mid] <= t) lo = mid;
        else hi = mid;
    }
    if (N == 1 || t <= s->t[0] || t >= s->t[N - 1]) {
        int f = t <= s->t[0] ? 0 : N - 1;
        memcpy(x, s->x + (size_t)f * n, (size_t)n * sizeof *x);
        memcpy(y, s->y + (size_t)f * n, (size_t)n * sizeof *y);
        return f;
    }
    double t0 = s->t[lo], t1 = s->t[hi];
    if (t1 - t0 <= 1.0) {
        double a = (t - t0) / (t1 - t0);
        const double *x0 = s->x + (size_t)lo * n, *x1 = s->x + (size_t)hi * n;
        const double *y0 = s->y + (size_t)lo * n, *y1 = s->y + (size_t)hi * n;
        for (int p = 0; p < n; p++) {
            x[p] = x0[p] + a * (x1[p] - x0[p]);
            y[p] = y0[p] + a * (y1[p] - y0[p]);
        }
        return a < 0.5 ? lo : hi;
    }
    int f = (t - t0 <= t1 - t) ? lo : hi;
    if (fabs(s->t[f] - t) > 0.5) return -1;
    memcpy(x, s->x + (size_t)f * n, (size_t)n * sizeof *x);
    memcpy(y, s->y + (size_t)f * n, (size_t)n * sizeof *y);
    return f;
}

/* Fill worm w of a frame from source s at time ts; returns the frame index used or -1. */
static int fill_worm(render_worm *w, const movie_source *s, double ts, double *px, double *py) {
    int f = movie_posture_at(s, ts, px, py);
    if (f < 0) return -1;
    *w = render_default_worm();
    w->npts = s->npts;
    w->x = px;
    w->y = py;
    w->radius = s->radius;
    w->ventral = s->ventral;
    /* track (groove): the head's path from the start of the recording (the groove exists before
     * the window opens) to the last frame at or before ts; the rest is under the head */
    int lo = 0, hi = s->nframes; /* count of frames with t <= ts */
    while (lo < hi) {
        int mid = (lo + hi) / 2;
        if (s->t[mid] <= ts) lo = mid + 1;
        else hi = mid;
    }
    w->ntrack = lo;
    w->track_x = s->hx;
    w->track_y = s->hy;
    return f;
}

void movie_mean_point(const double *x, const double *y, int n, double *cx, double *cy) {
    double a = 0, b = 0;
    for (int i = 0; i < n; i++) {
        a += x[i];
        b += y[i];
    }
    *cx = a / n;
    *cy = b / n;
}

/* A camera showing every skeleton point of a (and b, may be NULL). */
static render_camera plate_camera(const movie_source *a, const movie_source *b, double aspect, double min_w) {
    size_t cap = 0, n = 0;
    const movie_source *srcs[2] = {a, b};
    for (int k = 0; k < 2; k++)
        if (srcs[k]) cap += (size_t)srcs[k]->nframes * srcs[k]->npts;
    double *xs = malloc(cap * sizeof *xs), *ys = malloc(cap * sizeof *ys);
    if (xs && ys)
        for (int k = 0; k < 2; k++) {
            const movie_source *s = srcs[k];
            if (!s) continue;
            memcpy(xs + n, s->x, (size_t)s->nframes * s->npts * sizeof *xs);
            memcpy(ys + n, s->y, (size_t)s->nframes * s->npts * sizeof *ys);
            n += (size_t)s->nframes * s->npts;
        }
    render_camera c = render_camera_fit(xs ? xs : (double[]){0}, ys ? ys : (double[]){0}, (int)n, aspect, 0.08, min_w);
    free(xs);
    free(ys);
    return c;
}

/* ---- the output target ------------------------------------------------------------------------ */

static int is_frame_name(const char *n) { return strncmp(n, "frame_", 6) == 0 && wc_path_has_ext(n, ".png"); }

/* Remove frame_* (and nothing else) from dir, then the dir if rmdir_too. */
static void clear_frames(const char *dir, int rmdir_too) {
    DIR *d = opendir(dir);
    if (d) {
        struct dirent *e;
        char p[4352];
        while ((e = readdir(d))) {
            if (strncmp(e->d_name, "frame_", 6) != 0) continue;
            snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
            unlink(p);
        }
        closedir(d);
    }
    if (rmdir_too) rmdir(dir);
}

/* May dir be replaced? (does not exist, or holds only frame_*.png) */
static int check_out_dir(const char *dir, char *err, size_t errlen) {
    struct stat st;
    if (stat(dir, &st) != 0) return 0;
    if (!S_ISDIR(st.st_mode))
        return wc_fail(WC_EWRITE, err, errlen, "%s: exists and is not a directory (use OUT.mp4 or FRAME.png for files)", dir);
    DIR *d = opendir(dir);
    if (!d) return wc_fail(WC_EWRITE, err, errlen, "%s: cannot read: %s", dir, strerror(errno));
    struct dirent *e;
    int bad = 0;
    while ((e = readdir(d)))
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..") && !is_frame_name(e->d_name)) bad = 1;
    closedir(d);
    if (bad) return wc_fail(WC_EWRITE, err, errlen, "%s: holds files other than frame_*.png; refusing to replace it", dir);
    return WC_OK;
}

/* ---- one render --------------------------------------------------------------------------------- */

typedef struct job {
    const movie_def *d;
    const movie_source *a, *b;
    const movie_paths *p;
    const char *output;
    movie_output kind;
    double from, to, cmp_shift;
    int nout, side, npanels;
    render_def rd;
    render_ctx *ctx;
    render_mp4 *mp4;
    uint8_t *rgb;
    size_t nbytes;
    double *px, *py, *qx, *qy;
    render_camera cam[2];
    double vel[2][2];
    int cam_init[2];
    double view;
    char path_title[400], both[400];
    char outdir[4096];
    wc_txn *txn;            /* the output directory, filled under the temporary name tmpdir */
    const char *tmpdir;
} job;

/* The time window on a's axis and the number of frames. */
static int job_window(job *j, char *err, size_t errlen) {
    const movie_source *a = j->a;
    double t_first = a->t[0], t_last = a->t[a->nframes - 1];
    j->from = isfinite(j->d->from_s) ? j->d->from_s : t_first;
    j->to = isfinite(j->d->to_s) ? j->d->to_s : t_last;
    if (j->from > t_last || j->to < t_first)
        return wc_fail(WC_EARG, err, errlen, "%.900s: --from/--to: window [%g, %g] s is outside the recording (%g..%g s)",
                       a->path, j->from, j->to, t_first, t_last);
    j->nout = j->kind == MOVIE_OUT_PNG ? 1 : (int)floor((j->to - j->from) * j->d->fps / j->d->speed + 1e-9) + 1;
    if (j->nout > 10000000) return wc_fail(WC_EARG, err, errlen, "%s: %d frames is too many", j->output, j->nout);
    /* time bounded by what the recording holds: a window across a long gap (a 6-frame file with a
     * 1e5 s gap asked for 3 million frames, hours of rendering) is refused, not rendered */
    long held = 0;
    double gap = 0, gap_at = t_first;
    for (int i = 0; i < a->nframes; i++) {
        if (a->t[i] >= j->from && a->t[i] <= j->to) held++;
        if (i && a->t[i] - a->t[i - 1] > gap && a->t[i] > j->from && a->t[i - 1] < j->to) {
            gap = a->t[i] - a->t[i - 1];
            gap_at = a->t[i - 1];
        }
    }
    if (j->kind != MOVIE_OUT_PNG && (double)j->nout > 100.0 * (double)held + 300.0) {
        return wc_fail(WC_EVALUE, err, errlen,
                       "%.900s: the window %g..%g s holds %ld recorded frames but would need %d movie frames (a gap of "
                       "%g s after %g s): choose a window with --from/--to",
                       a->path, j->from, j->to, held, j->nout, gap, gap_at);
    }
    /* the compare input runs on its own clock, its first frame aligned with INPUT's first frame */
    j->cmp_shift = j->b ? j->b->t[0] - t_first : 0;
    return WC_OK;
}

/* Check the output target before any work; a directory is filled under a temporary name. */
static int job_target(job *j, char *err, size_t errlen) {
    if (j->kind != MOVIE_OUT_DIR) {
        if (wc_path_is_dir(j->output)) return wc_fail(WC_EWRITE, err, errlen, "%s: is a directory", j->output);
        return WC_OK;
    }
    snprintf(j->outdir, sizeof j->outdir, "%s", j->output);
    size_t L = strlen(j->outdir);
    while (L > 1 && j->outdir[L - 1] == '/') j->outdir[--L] = 0;
    int rc = check_out_dir(j->outdir, err, errlen);
    if (rc != WC_OK) return rc;
    if (!(j->txn = wc_txn_begin())) return wc_fail(WC_ENOMEM, err, errlen, "%s: out of memory", j->outdir);
    return wc_txn_dir(j->txn, j->outdir, &j->tmpdir, err, errlen);
}

/* The GL context, the image and posture buffers and the MP4 encoder. */
static int job_open(job *j, char *err, size_t errlen) {
    const movie_def *d = j->d;
    j->rd = render_default_def();
    j->rd.width = d->width;
    j->rd.height = d->height;
    j->rd.msaa = d->msaa;
    int rc = render_create(&j->rd, &j->ctx, err, errlen);
    if (rc != WC_OK) return wc_wrap(rc, err, errlen, j->output, NULL, err); /* the renderer's own code */
    j->nbytes = (size_t)d->width * d->height * 3;
    j->rgb = malloc(j->nbytes);
    j->px = malloc((size_t)j->a->npts * sizeof *j->px);
    j->py = malloc((size_t)j->a->npts * sizeof *j->py);
    if (j->b) {
        j->qx = malloc((size_t)j->b->npts * sizeof *j->qx);
        j->qy = malloc((size_t)j->b->npts * sizeof *j->qy);
    }
    if (!j->rgb || !j->px || !j->py || (j->b && (!j->qx || !j->qy)))
        return wc_fail(WC_ENOMEM, err, errlen, "%s: out of memory", j->output);
    if (j->kind == MOVIE_OUT_MP4) {
        render_mp4_def md = render_mp4_default_def();
        md.width = d->width;
        md.height = d->height;
        md.fps = d->fps;
        md.crf = d->crf;
        return render_mp4_open(&j->mp4, j->output, &md, err, errlen);
    }
    return WC_OK;
}

/* Panels, view width and, for the plate camera, the fixed cameras. */
static void job_cameras(job *j) {
    j->side = j->b && !j->d->overlay;
    j->npanels = j->side ? 2 : 1;
    int pw, ph;
    render_panel_size(&j->rd, j->npanels, &pw, &ph);
    double aspect = (double)pw / ph;
    double L = j->a->length_um;
    if (j->b && j->b->length_um > L) L = j->b->length_um;
    j->view = j->d->view_um > 0 ? j->d->view_um : 2.2 * L;
    if (j->d->camera != MOVIE_CAMERA_PLATE) return;
    /* the whole recordings, not just the window: the view is the same for any --from/--to */
    if (j->side) {
        j->cam[0] = plate_camera(j->a, NULL, aspect, 1.5 * L);
        j->cam[1] = plate_camera(j->b, NULL, aspect, 1.5 * L);
        /* same scale in both panels */
        double wmax = j->cam[0].width_um > j->cam[1].width_um ? j->cam[0].width_um : j->cam[1].width_um;
        j->cam[0].width_um = j->cam[1].width_um = wmax;
    } else {
        j->cam[0] = plate_camera(j->a, j->b, aspect, 1.5 * L);
    }
}

/* The scene description of output frame k at recording time ts (cameras not yet set). */
/* Frames of s at or before time t (binary search: times increase). */
static int frames_upto(const movie_source *s, double t) {
    int lo = 0, hi = s->nframes;
    while (lo < hi) {
        int mid = (lo + hi) / 2;
        if (s->t[mid] <= t) lo = mid + 1;
        else hi = mid;
    }
    return lo;
}

/* A comparison's centroid path so far (none for posture-only input: it has no lab path). */
static void add_centroid_path(render_panel *pan, const movie_source *s, double t, const uint8_t rgb[3]) {
    if (s->posture_only || pan->npaths >= RENDER_MAX_PATHS) return;
    render_path *pa = &pan->paths[pan->npaths++];
    *pa = (render_path){frames_upto(s, t), s->cx, s->cy, {rgb[0], rgb[1], rgb[2]}, 2.0};
}

static void compose(job *j, double ts, render_frame_desc *f) {
    const movie_source *a = j->a, *b = j->b;
    *f = render_default_frame();
    f->npanels = j->npanels;
    f->t_s = ts;
    render_panel *p0 = &f->panels[0], *p1 = &f->panels[1];
    p0->title = a->title;
    p0->medium = a->medium; /* one panel with two worms: the first's medium */
    int fa = fill_worm(&p0->worms[0], a, ts, j->px, j->py);
    p0->nworms = fa >= 0 ? 1 : 0;
    p0->label = fa >= 0 ? a->label[fa] : "no skeleton";
    const movie_paths *pp = j->p;
    if (pp && pp->n > 0) {
        int np = 0;
        while (np < pp->n && pp->t[np] <= ts + 1e-9) np++;
        p0->npaths = 2;
        p0->paths[0] = (render_path){np, pp->ox, pp->oy, {40, 90, 200}, 2.0};  /* observed: blue */
        p0->paths[1] = (render_path){np, pp->px, pp->py, {230, 120, 20}, 2.0}; /* predicted: orange */
        p0->title = j->path_title;
    }
    if (!b) return;
    render_panel *pc = j->side ? p1 : p0;
    render_worm *wb = &pc->worms[j->side ? 0 : pc->nworms];
    int fb = fill_worm(wb, b, ts + j->cmp_shift, j->qx, j->qy);
    if (fb >= 0) {
        if (!j->side) {
            const uint8_t tint[3] = {150, 190, 255};
            memcpy(wb->tint, tint, 3);
        }
        pc->nworms++;
    }
    if (j->side) {
        p1->title = b->title;
        p1->medium = b->medium;
        p1->label = fb >= 0 ? b->label[fb] : "no skeleton";
    } else {
        p0->title = j->both;
    }
    /* each worm's centre-of-mass path so far, in its own panel (or both in one): A blue, B orange */
    if (!(pp && pp->n > 0)) {
        const uint8_t blue[3] = {40, 90, 200}, orange[3] = {230, 120, 20};
        add_centroid_path(p0, a, ts, blue);
        add_centroid_path(pc, b, ts + j->cmp_shift, orange);
    }
}

/* Move the follow cameras (after dt_s of recording time) and put the cameras in the frame. */
static void place_cameras(job *j, render_frame_desc *f) {
    for (int pi = 0; pi < j->npanels; pi++) {
        render_panel *pan = &f->panels[pi];
        if (j->d->camera == MOVIE_CAMERA_PLATE) {
            pan->camera = j->cam[pi];
            continue;
        }
        render_camera *cam = &j->cam[pi];
        const render_worm *wt = pan->nworms > 0 ? &pan->worms[0] : NULL;
        if (!j->cam_init[pi]) {
            if (!wt) { /* nothing to follow yet: start at the first posture */
                const movie_source *s = pi == 0 ? j->a : j->b;
                cam->cx_um = s->cx[0];
                cam->cy_um = s->cy[0];
            } else {
                movie_mean_point(wt->x, wt->y, wt->npts, &cam->cx_um, &cam->cy_um);
                j->cam_init[pi] = 1;
            }
            cam->width_um = j->view;
        } else if (wt) {
            double cx, cy;
            movie_mean_point(wt->x, wt->y, wt->npts, &cx, &cy);
            render_camera_follow(cam, j->vel[pi], cx, cy, j->d->speed / j->d->fps, 0.6);
        }
        pan->camera = *cam;
    }
}

/* Render frame k and hand it to the output. */
static int job_frame(job *j, int k, render_stats *st, char *err, size_t errlen) {
    render_frame_desc f;
    double ts = j->from + k * j->d->speed / j->d->fps;
    compose(j, ts, &f);
    place_cameras(j, &f);
    char rerr[512] = "";
    int rc = render_frame(j->ctx, &f, j->rgb, j->nbytes, st, rerr, sizeof rerr);
    if (rc != WC_OK) return wc_fail(rc, err, errlen, "%s: frame %d: %s", j->output, k, rerr);
    int w = j->d->width, h = j->d->height;
    if (j->kind == MOVIE_OUT_MP4) {
        rc = render_mp4_write(j->mp4, j->rgb, err, errlen);
    } else if (j->kind == MOVIE_OUT_DIR) {
        char png[4400];
        snprintf(png, sizeof png, "%s/frame_%06d.png", j->tmpdir, k);
        rc = render_write_png_file(png, j->rgb, w, h, err, errlen);
    } else {
        rc = render_write_png_file(j->output, j->rgb, w, h, err, errlen);
    }
    return rc;
}

/* Close the movie, or move the frame directory into place. */
static int job_finish(job *j, char *err, size_t errlen) {
    if (j->mp4) {
        render_mp4 *m = j->mp4;
        j->mp4 = NULL;
        render_mp4_stats ms;
        int rc = render_mp4_close(m, &ms, err, errlen);
        if (rc != WC_OK) return rc;
    }
    if (j->txn) {
        if (wc_path_is_dir(j->outdir)) clear_frames(j->outdir, 1); /* check_out_dir: frames only */
        wc_txn *t = j->txn;
        j->txn = NULL;
        return wc_txn_commit(t, err, errlen); /* the frame directory into place */
    }
    return WC_OK;
}

static void job_free(job *j) {
    if (j->mp4) render_mp4_abort(j->mp4);
    wc_txn_abort(j->txn); /* removes the temporary frame directory */
    render_destroy(j->ctx);
    free(j->rgb);
    free(j->px);
    free(j->py);
    free(j->qx);
    free(j->qy);
}

int movie_render(const movie_def *d, const movie_source *a, const movie_source *b, const movie_paths *p,
                 const char *output, movie_progress_fn progress, void *progress_ctx, movie_stats *stats,
                 char *err, size_t errlen) {
    if (stats) memset(stats, 0, sizeof *stats);
    if (!d || !a || a->nframes < 1 || !output || (b && b->nframes < 1))
        return wc_fail(WC_EARG, err, errlen, "movie: render: nothing to draw");
    if (movie_output_kind(output) == MOVIE_OUT_UNSUPPORTED)
        return wc_fail(WC_EARG, err, errlen,
                       "%s: %s is not written here: give OUT.mp4 (H.264), FRAME.png or a directory for PNG frames "
                       "(convert with ffmpeg afterwards)",
                       output, movie_unsupported_ext(output));
    job *j = calloc(1, sizeof *j);
    if (!j) return wc_fail(WC_ENOMEM, err, errlen, "%s: out of memory", output);
    j->d = d;
    j->a = a;
    j->b = b;
    j->p = p;
    j->output = output;
    j->kind = movie_output_kind(output);
    if (p) snprintf(j->path_title, sizeof j->path_title, "%s: observed (blue), RFT (orange)", a->title);
    if (b) snprintf(j->both, sizeof j->both, "%s vs %s (blue)", a->title, b->title);
    int rc = job_window(j, err, errlen);
    if (rc == 0) rc = job_target(j, err, errlen);
    if (rc == 0) rc = job_open(j, err, errlen);
    double t0 = wc_now(), sum_draw = 0, sum_read = 0;
    if (rc == 0) {
        job_cameras(j);
        for (int k = 0; k < j->nout && rc == 0; k++) {
            render_stats st;
            memset(&st, 0, sizeof st);
            rc = job_frame(j, k, &st, err, errlen);
            if (rc == 0 && wc_interrupted()) /* stop after this frame: job_free removes the temporaries */
                rc = wc_fail(WC_EINTR, err, errlen, "%s: interrupted by signal %d after frame %d of %d: nothing written",
                             output, wc_interrupted(), k + 1, j->nout);
            sum_draw += st.draw_ms;
            sum_read += st.readback_ms;
            if (rc == 0 && progress) progress(progress_ctx, k + 1, j->nout);
        }
    }
    if (rc == 0) rc = job_finish(j, err, errlen);
    if (rc == 0 && stats) {
        stats->frames = j->nout;
        stats->seconds = wc_now() - t0;
        stats->draw_ms = sum_draw / j->nout;
        stats->readback_ms = sum_read / j->nout;
    }
    job_free(j);
    free(j);
    return rc;
}
