/* render.h — headless movies of crawling worms: OSMesa (llvmpipe) offscreen OpenGL, PNG frames
 * (libpng) and H.264 MP4 (raw RGB frames streamed into an `ffmpeg` child process).
 *
 * The renderer sees only a small scene description (render_frame_desc): per worm a centreline and
 * radius profile, the track so far, a camera, and overlay text. It never sees simulator or file
 * state, so simulated runs and recordings render alike.
 *
 * Coordinates: lab frame, micrometres, +x to the right and +y UP in the image (mathematical
 * convention); z (height above the agar) towards the viewer. The camera is orthographic, looking
 * straight down on the plate. Pixel coordinates: x right, y down, pixel (i, j) covers
 * [i, i+1) x [j, j+1), so its centre is (i + 0.5, j + 0.5).
 * Images: caller-owned RGB buffers, 3 bytes per pixel, rows top to bottom, no padding.
 * Determinism: the same def + frame description gives bit-identical pixels (same Mesa build,
 * any LP_NUM_THREADS); render_frame has no hidden state between frames.
 * Errors: functions return 0 (WC_OK) or a negative WC_E* status (base/base.h) and write a one-line message
 * "FILE: place: what is wrong" to err (errlen bytes, may be 0). Nothing here exits or prints.
 */
#ifndef WORMCRAWL_RENDER_H
#define WORMCRAWL_RENDER_H

#include <stddef.h>
#include <stdint.h>

#include "base/base.h"

#ifdef __cplusplus
extern "C" {
#endif

#define RENDER_MAX_PANELS 2 /* side-by-side panels per frame */
#define RENDER_MAX_WORMS 4  /* worms per panel (overlay comparison) */
#define RENDER_MAX_PATHS 4  /* annotation paths per panel (observed / predicted centroid paths) */
#define RENDER_MAX_SIZE 8192 /* largest width or height, px */

/* Which side of the body is ventral, looking down on the image (+y up), going head -> tail. */
enum {
    RENDER_VENTRAL_UNKNOWN = 0, /* no dorsal/ventral tint */
    RENDER_VENTRAL_LEFT = 1,    /* ventral on the left of the head->tail direction */
    RENDER_VENTRAL_RIGHT = -1   /* ventral on the right */
};

/* What a panel's worms move in: the background, the track and the shadow follow from it. */
enum {
    RENDER_MEDIUM_AGAR = 0,  /* crawling on an agar plate: grainy agar, the track as a groove,
                                the drop shadow on the surface (the default) */
    RENDER_MEDIUM_LIQUID = 1 /* swimming in a liquid (buffer, a viscous solution): a clear flat
                                background (def.liquid_rgb, no grain), no track (a swimmer leaves
                                no groove), a fainter, further shadow (the body is above the
                                dish's floor, not on it) */
};

/* ---- context ------------------------------------------------------------------------------ */

/* Image size, anti-aliasing, lighting and colours; fixed for the lifetime of a context. */
typedef struct render_def {
    int width, height;       /* output image size, px (1..RENDER_MAX_SIZE) */
    int msaa;                /* multisample anti-aliasing samples: 0 or 1 = off (edges are then
                                smoothed by 1-px alpha fringes), 2, 4, 8 */
    double light_dir[3];     /* direction towards the key light (x right, y up, z out of the
                                plate); need not be unit length; z must be > 0 */
    double shadow;           /* drop-shadow darkness 0..1 (0 = no shadow) */
    double agar_grain;       /* amplitude of the agar texture, 0..1 (0 = flat agar) */
    double vignette;         /* soft light fall-off towards the panel corners, 0..1 */
    double groove_depth;     /* how strongly the track (groove) is shaded, 0..1 (0 = invisible) */
    uint8_t agar_rgb[3];     /* agar colour under the light */
    uint8_t liquid_rgb[3];   /* liquid (RENDER_MEDIUM_LIQUID panels) colour under the light */
    uint8_t body_rgb[3];     /* worm body colour (before lighting) */
    uint8_t ventral_rgb[3];  /* colour the ventral side is tinted towards */
    uint8_t head_rgb[3];     /* head marker colour: drawn flat, unlit, exactly this value */
    uint8_t text_rgb[3];     /* overlay text and scale bar colour */
} render_def;

/* Defaults: 640x480, no MSAA (1-px outline fringes instead: MSAA costs ~3x on llvmpipe), light
 * from the upper left, soft shadow, beige agar with grain, a pale grey-blue liquid. */
render_def render_default_def(void);

typedef struct render_ctx render_ctx; /* opaque: OSMesa context, framebuffers, shaders */

/* Create an offscreen context for def (~0.1 s; the first frame takes another ~0.1 s while
 * llvmpipe compiles). A context may be used from one thread at a time; several contexts may
 * exist at once (each render_frame makes its own current). */
int render_create(const render_def *def, render_ctx **out, char *err, size_t errlen);
/* Destroy a context (NULL is fine). */
void render_destroy(render_ctx *ctx);
/* The def the context was created with. */
const render_def *render_get_def(const render_ctx *ctx);
/* OpenGL renderer string, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)". */
const char *render_gl_renderer(const render_ctx *ctx);

/* ---- scene description -------------------------------------------------------------------- */

/* One worm in a panel. Arrays are borrowed for the duration of render_frame. */
typedef struct render_worm {
    int npts;                /* centreline points (>= 2); 49 for Worm Tracker / WCON data */
    const double *x, *y;     /* [npts] centreline, um, lab frame; point 0 is the head */
    const double *radius;    /* [npts] body radius, um; NULL = render_radius_profile() of the
                                centreline's length */
    int ventral;             /* RENDER_VENTRAL_* */
    int head_marker;         /* 1 = draw the head marker (flat disc in def.head_rgb), 0 = not */
    uint8_t tint[3];         /* body colour multiplier /255 (255,255,255 = def.body_rgb as is) */
    int ntrack;              /* points of the track so far (0 = none) */
    const double *track_x;   /* [ntrack] groove path, um, oldest first */
    const double *track_y;
    double track_width_um;   /* groove width, um (0 = 1.4 x the largest body radius); drawn at
                                least 5 px wide */
} render_worm;

/* A path drawn as a flat coloured line on the agar (under the worms), e.g. the observed and the
 * RFT-predicted centroid paths. */
typedef struct render_path {
    int n;                   /* points (>= 2 to draw anything) */
    const double *x, *y;     /* [n] um, lab frame; a NaN point breaks the line */
    uint8_t rgb[3];          /* colour, drawn exactly (anti-aliased edges) */
    double width_px;         /* line width, px (0 = 2) */
} render_path;

/* Orthographic top-down camera of one panel. */
typedef struct render_camera {
    double cx_um, cy_um;     /* lab point shown at the panel centre, um */
    double width_um;         /* lab width shown across the panel, um (> 0); the height shown is
                                width_um * panel height / panel width */
} render_camera;

/* One panel: panels split the image into equal columns, left to right. */
typedef struct render_panel {
    render_camera camera;
    int nworms;                          /* 0..RENDER_MAX_WORMS, drawn in order (last on top) */
    render_worm worms[RENDER_MAX_WORMS];
    int npaths;                          /* 0..RENDER_MAX_PATHS, drawn after the grooves */
    render_path paths[RENDER_MAX_PATHS];
    const char *title;                   /* caption at the top left (NULL = none) */
    const char *label;                   /* behaviour label at the top right (NULL = none) */
    double plate_cx_um, plate_cy_um;     /* centre of the agar plate, um */
    double plate_radius_um;              /* plate radius, um; 0 = agar everywhere (no rim) */
    int medium;                          /* RENDER_MEDIUM_* (0 = agar) */
    double scale_bar_um;                 /* scale bar length, um: 0 = automatic (1-2-5 series,
                                            about a fifth of the panel), < 0 = no scale bar */
} render_panel;

/* Everything drawn in one frame. Text is ASCII plus the UTF-8 micro sign (U+00B5). */
typedef struct render_frame_desc {
    int npanels;                         /* 1..RENDER_MAX_PANELS */
    render_panel panels[RENDER_MAX_PANELS];
    double t_s;                          /* time stamp shown at the bottom right, s (NaN = none) */
} render_frame_desc;

/* Defaults: one worm with head marker, no ventral tint, untinted. Arrays are left NULL. */
render_worm render_default_worm(void);
/* Defaults: one panel, camera at the origin 2000 um wide, no worms, agar, automatic scale bar,
 * no time stamp (NaN). */
render_frame_desc render_default_frame(void);

/* Where one render_frame call spent its time, milliseconds (wall clock). */
typedef struct render_stats {
    double draw_ms;      /* geometry + GL draw calls, until the GPU work is finished (glFinish) */
    double readback_ms;  /* MSAA resolve + glReadPixels into the caller's buffer */
    double overlay_ms;   /* text, scale bar and dividers drawn on the CPU */
    int triangles;       /* triangles submitted */
} render_stats;

/* Draw frame into rgb (def.width * def.height * 3 bytes, rgb_size checked). stats may be NULL.
 * The context is not observably changed: the result depends only on def and frame. */
int render_frame(const render_ctx *ctx, const render_frame_desc *frame, uint8_t *rgb,
                 size_t rgb_size, render_stats *stats, char *err, size_t errlen);

/* ---- geometry helpers (pure functions) ---------------------------------------------------- */

/* Size of each panel in px when the image has npanels columns. */
void render_panel_size(const render_def *def, int npanels, int *w_px, int *h_px);
/* Image pixel coordinates (x right, y down, continuous: pixel centres at +0.5) of the lab point
 * (x_um, y_um) in panel `panel` of frame. Returns WC_EARG for a bad panel index. */
int render_project(const render_def *def, const render_frame_desc *frame, int panel, double x_um,
                   double y_um, double *px, double *py);
/* Tapered body radius, um, at npts points equally spaced head to tail: an ellipse-like profile
 * r_max_um * sqrt(1 - ((2u - 1) / 1.008)^2) (u = 0 head, 1 tail), about 13 % of r_max at the tips
 * (the elliptical taper common in worm body models). */
void render_radius_profile(int npts, double r_max_um, double *r_um);
/* Typical maximum body radius, um, for a body length, um: length / 22.4 (40 um at 895 um). */
double render_radius_for_length(double length_um);
/* Camera that shows all n points (um) with a margin (fraction of the extent, e.g. 0.1) in a panel
 * of aspect w/h; width at least min_width_um. NaN points are skipped. */
render_camera render_camera_fit(const double *x_um, const double *y_um, int n, double aspect,
                                double margin, double min_width_um);
/* Follow camera: move cam's centre towards (x_um, y_um) as a critically damped spring with time
 * constant tau_s after dt_s seconds; vel holds the spring's velocity (um/s, 2 values, start at 0).
 * tau_s <= 0 jumps to the target. Width is unchanged. */
void render_camera_follow(render_camera *cam, double vel_um_s[2], double x_um, double y_um,
                          double dt_s, double tau_s);

/* ---- writers --------------------------------------------------------------------------------- */

/* Encode an RGB image (w x h, rows top-down) as PNG into fn (libpng, zlib level 6). */
int render_write_png(wc_write_fn fn, void *fnctx, const uint8_t *rgb, int w, int h, char *err,
                     size_t errlen);
/* Write a PNG file atomically (temporary file beside path, renamed on success). */
int render_write_png_file(const char *path, const uint8_t *rgb, int w, int h, char *err,
                          size_t errlen);

/* MP4 (H.264) output through an ffmpeg child process. */
typedef struct render_mp4_def {
    int width, height;       /* frame size, px (even numbers: yuv420p needs them) */
    double fps;              /* frames per second (> 0) */
    int crf;                 /* x264 constant rate factor 0..51: quality, lower = better (23) */
    const char *preset;      /* x264 preset ("veryfast"); NULL = "veryfast" */
    const char *ffmpeg;      /* ffmpeg executable, searched in PATH ("ffmpeg"); NULL = "ffmpeg" */
    int queue;               /* frames buffered between the caller and the pipe writer thread
                                (>= 1; 2 = double buffering) */
} render_mp4_def;

/* Defaults: 640x480, 30 fps, crf 23, preset veryfast, "ffmpeg", queue 2. */
render_mp4_def render_mp4_default_def(void);

typedef struct render_mp4 render_mp4; /* opaque */

/* Encoder-side timing, milliseconds (wall clock) and counts. */
typedef struct render_mp4_stats {
    int frames;              /* frames accepted */
    double wait_ms;          /* total time the caller waited in render_mp4_write (queue full) */
    double copy_ms;          /* total time copying frames into the queue */
    double close_ms;         /* time render_mp4_close waited for ffmpeg to finish */
    double ffmpeg_cpu_ms;    /* ffmpeg's user+system CPU time (after close) */
} render_mp4_stats;

/* Start ffmpeg writing H.264 into a temporary file beside path (renamed to path on close). */
int render_mp4_open(render_mp4 **out, const char *path, const render_mp4_def *def, char *err,
                    size_t errlen);
/* Queue one frame (width*height*3 bytes, copied; returns once it is queued). */
int render_mp4_write(render_mp4 *m, const uint8_t *rgb, char *err, size_t errlen);
/* Flush, wait for ffmpeg, rename the file into place, free m. On failure the temporary file is
 * removed. stats may be NULL. */
int render_mp4_close(render_mp4 *m, render_mp4_stats *stats, char *err, size_t errlen);
/* Stop ffmpeg, delete the temporary file, free m (NULL is fine). */
void render_mp4_abort(render_mp4 *m);

#ifdef __cplusplus
}
#endif
#endif
