/* bench_render.c — end-to-end movie throughput: render (OSMesa/llvmpipe) + stream to ffmpeg
 * (libx264) of a 25-segment worm crawling with a travelling-wave gait, with a follow camera and
 * its growing track, at 640x480 and 1280x720.
 *
 * The gait is generated here (no simulator needed): tangent angle
 *   psi(s, t) = A cos(2 pi (s / lambda - f t)),  A = 0.9 rad, lambda = 0.65 L, f = 0.5 Hz,
 * integrated over 25 equal segments (26 points) of a 1 mm body, which moves forward along its
 * axis at 60 % of the wave speed (slip 0.6), as a K ~ 10 crawler would.
 *
 * Per frame it reports (medians, ms): draw (geometry + GL until glFinish), readback (glReadPixels),
 * overlay (CPU text), queue (time render_mp4_write blocks + copies into the writer thread's
 * queue: the encode cost seen by the render thread); and per run: ffmpeg's CPU time per frame
 * (the encode itself, on the other core) and the end-to-end rate including ffmpeg's finish.
 *
 * usage: bench_render [--frames N] [--out DIR] [--size WxH]... (default 600 frames, TMPDIR or /tmp,
 *        640x480 and 1280x720)
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "render/render.h"
#include "base/base.h"

#define NSEG 25
#define NPTS (NSEG + 1)
#define PI 3.14159265358979323846

static int cmp_d(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int n) {
    qsort(v, (size_t)n, sizeof *v, cmp_d);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* Body at time t: head first, heading along +x, centre advancing at slip * wave speed. */
static void gait(double t, double *x, double *y) {
    const double L = 1000, A = 0.9, lam = 0.65, f = 0.5, slip = 0.6;
    double px = 0, py = 0, sx = 0, sy = 0;
    double tx[NPTS], ty[NPTS];
    tx[0] = ty[0] = 0;
    for (int i = 1; i < NPTS; i++) { /* tail-ward from the head */
        double s = (i - 0.5) / NSEG;
        double psi = A * cos(2 * PI * (s / lam - f * t));
        px -= L / NSEG * cos(psi);
        py -= L / NSEG * sin(psi);
        tx[i] = px;
        ty[i] = py;
    }
    for (int i = 0; i < NPTS; i++) {
        sx += tx[i];
        sy += ty[i];
    }
    double adv = slip * lam * L * f * t; /* wave speed lambda f (um/s) times slip */
    for (int i = 0; i < NPTS; i++) {
        x[i] = tx[i] - sx / NPTS + adv;
        y[i] = ty[i] - sy / NPTS;
    }
}

static int run(int w, int h, int nframes, const char *dir) {
    char path[4096], err[512] = "";
    snprintf(path, sizeof path, "%s/bench_render_%dx%d.mp4", dir, w, h);
    render_def d = render_default_def();
    d.width = w;
    d.height = h;
    render_ctx *ctx = NULL;
    double t0 = (1e3 * wc_now());
    if (render_create(&d, &ctx, err, sizeof err) != WC_OK) {
        fprintf(stderr, "bench_render: %s\n", err);
        return 1;
    }
    double t_create = (1e3 * wc_now()) - t0;
    render_mp4_def md = render_mp4_default_def();
    md.width = w;
    md.height = h;
    md.fps = 30;
    render_mp4 *m = NULL;
    size_t nbytes = (size_t)w * h * 3;
    uint8_t *rgb = malloc(nbytes);
    double *draw = malloc(nframes * sizeof *draw), *rb = malloc(nframes * sizeof *rb),
           *ov = malloc(nframes * sizeof *ov), *q = malloc(nframes * sizeof *q);
    double *trx = malloc((nframes + 1) * sizeof *trx), *try_ = malloc((nframes + 1) * sizeof *try_);
    if (!rgb || !draw || !rb || !ov || !q || !trx || !try_) return 1;
    /* first frame outside the timing: llvmpipe compiles its shaders on first use */
    double x[NPTS], y[NPTS];
    render_frame_desc f = render_default_frame();
    f.panels[0].title = "25-segment gait (bench)";
    f.panels[0].label = "forward";
    f.panels[0].nworms = 1;
    render_worm *wm = &f.panels[0].worms[0];
    wm->npts = NPTS;
    wm->x = x;
    wm->y = y;
    wm->ventral = RENDER_VENTRAL_LEFT;
    wm->track_x = trx;
    wm->track_y = try_;
    render_camera cam = {0, 0, 2200};
    double vel[2] = {0, 0};
    gait(0, x, y);
    f.panels[0].camera = cam;
    double t1 = (1e3 * wc_now());
    if (render_frame(ctx, &f, rgb, nbytes, NULL, err, sizeof err) != WC_OK) goto fail;
    double t_first = (1e3 * wc_now()) - t1;

    double start = (1e3 * wc_now());
    if (render_mp4_open(&m, path, &md, err, sizeof err) != WC_OK) goto fail;
    for (int k = 0; k < nframes; k++) {
        double t = k / md.fps;
        gait(t, x, y);
        trx[k] = x[0];
        try_[k] = y[0];
        wm->ntrack = k + 1;
        double cx = 0, cy = 0;
        for (int i = 0; i < NPTS; i++) {
            cx += x[i];
            cy += y[i];
        }
        render_camera_follow(&cam, vel, cx / NPTS, cy / NPTS, 1.0 / md.fps, 0.6);
        f.panels[0].camera = cam;
        f.t_s = t;
        render_stats st;
        if (render_frame(ctx, &f, rgb, nbytes, &st, err, sizeof err) != WC_OK) goto fail;
        double a = (1e3 * wc_now());
        if (render_mp4_write(m, rgb, err, sizeof err) != WC_OK) goto fail;
        q[k] = (1e3 * wc_now()) - a;
        draw[k] = st.draw_ms;
        rb[k] = st.readback_ms;
        ov[k] = st.overlay_ms;
    }
    double render_done = (1e3 * wc_now());
    render_mp4_stats ms;
    {
        render_mp4 *mm = m;
        m = NULL;
        if (render_mp4_close(mm, &ms, err, sizeof err) != WC_OK) goto fail;
    }
    double total = (1e3 * wc_now()) - start;
    double md_draw = median(draw, nframes), md_rb = median(rb, nframes), md_ov = median(ov, nframes),
           md_q = median(q, nframes);
    printf("%dx%d, %d frames (%s)\n", w, h, nframes, render_gl_renderer(ctx));
    printf("  context %.0f ms, first frame %.0f ms (shader compile)\n", t_create, t_first);
    printf("  median per frame: draw %.2f ms, readback %.2f ms, overlay %.2f ms, queue to ffmpeg %.2f ms\n",
           md_draw, md_rb, md_ov, md_q);
    printf("  encode (ffmpeg/libx264 CPU, other process): %.2f ms/frame\n", ms.ffmpeg_cpu_ms / nframes);
    printf("  render loop %.1f fps; end to end incl. ffmpeg finish (%.0f ms): %.1f fps (%.2f ms/frame)\n",
           nframes / ((render_done - start) / 1e3), ms.close_ms, nframes / (total / 1e3), total / nframes);
    printf("  wrote %s\n", path);
    render_destroy(ctx);
    free(rgb);
    free(draw);
    free(rb);
    free(ov);
    free(q);
    free(trx);
    free(try_);
    return 0;
fail:
    fprintf(stderr, "bench_render: %s\n", err);
    render_mp4_abort(m);
    render_destroy(ctx);
    return 1;
}

int main(int argc, char **argv) {
    int nframes = 600;
    const char *dir = getenv("TMPDIR");
    if (!dir || !*dir) dir = "/tmp";
    int sizes[8][2], ns = 0;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--frames") == 0 && i + 1 < argc) nframes = atoi(argv[++i]);
        else if (strcmp(argv[i], "--out") == 0 && i + 1 < argc) dir = argv[++i];
        else if (strcmp(argv[i], "--size") == 0 && i + 1 < argc && ns < 8) {
            if (sscanf(argv[++i], "%dx%d", &sizes[ns][0], &sizes[ns][1]) == 2) ns++;
        } else {
            fprintf(stderr, "usage: bench_render [--frames N] [--out DIR] [--size WxH]...\n");
            return 2;
        }
    }
    if (nframes < 1) nframes = 1;
    if (ns == 0) {
        sizes[0][0] = 640;
        sizes[0][1] = 480;
        sizes[1][0] = 1280;
        sizes[1][1] = 720;
        ns = 2;
    }
    long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
    printf("bench_render: %ld CPUs, ffmpeg libx264 preset veryfast crf 23\n", ncpu);
    int rc = 0;
    for (int i = 0; i < ns; i++) rc |= run(sizes[i][0], sizes[i][1], nframes, dir);
    return rc;
}
