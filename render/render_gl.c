/* render_gl.c — the OSMesa/OpenGL side of the renderer: context, framebuffers, shaders and the
 * passes of one frame.
 *
 * Passes per panel (orthographic, looking straight down; +y up on screen):
 *   1. agar: a grid of vertex colours fixed in lab coordinates (value noise at the grid points, so
 *      the grain moves with the plate under a follow camera), a soft vignette and a gentle gradient
 *      towards the light; optional plate rim. (Per-pixel noise in a fragment shader cost ~5 ms per
 *      640x480 frame on llvmpipe; the grid costs ~0.5 ms.) A liquid panel (RENDER_MEDIUM_LIQUID)
 *      is the same grid without grain in def.liquid_rgb, and skips pass 2;
 *   2. grooves: the track strips shade the agar multiplicatively as a shallow trough lit from the
 *      key light; the stencil buffer makes overlapping strips shade each pixel only once;
 *   2b. annotation paths (flat coloured lines, e.g. observed vs predicted centroid path);
 *   3. shadow: soft ribbons offset away from the light write their darkness into destination
 *      alpha with GL_MAX (so self-crossings do not darken twice), then one quad multiplies the
 *      colour by (1 - alpha);
 *   4. worms: one tube mesh each (upper half only, hemispherical caps), depth-tested, Blinn-Phong
 *      with a darkened rim (brightfield look), dorsal/ventral tint and a darker gut core;
 *   5. head markers: flat unlit discs, exactly def.head_rgb.
 * Rendering goes to a multisampled FBO, is resolved with glBlitFramebuffer and read back with
 * glReadPixels. The projection flips y so the bottom-up GL rows arrive top-down (ready for PNG and
 * ffmpeg rawvideo) with no row copy. Text overlays are drawn afterwards on the CPU.
 * OSMesa alone (no libGL/GLU: engine-notes.md) exports the GL entry points; it is loaded with
 * dlopen on the first render_create (render_glapi_priv.h), and every call goes through GL(name).
 */
#define _POSIX_C_SOURCE 200809L
#include "render/render_glapi_priv.h"

#include "render/render_priv.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef struct render_scratch {
    render_mesh mesh;
    render_curve curve[RENDER_MAX_WORMS];
} render_scratch;

enum { P_VCOL, P_GROOVE, P_SHADOW, P_WORM, P_FLAT, P_COUNT };
enum { U_L, U_A, U_B, U_C, U_COUNT };

struct render_ctx {
    render_def def;
    OSMesaContext osm;
    unsigned char *dummy; /* 16x16 RGBA buffer OSMesa needs to make the context current */
    GLuint fbo_ms, rb_ms_color, rb_ms_depth;
    GLuint fbo, rb_color, rb_depth;
    GLuint prog[P_COUNT];
    GLint uni[P_COUNT][U_COUNT];
    int msaa;
    char renderer[128];
    render_scratch *s; /* mutable scratch: fully rewritten by every frame */
};

/* ---- shaders (GLSL 1.20, compatibility profile: gl_Vertex / gl_Normal / gl_MultiTexCoord0) ---- */

static const char *k_vs =
    "#version 120\n"
    "varying vec3 v_n; varying vec3 v_t; varying vec2 v_p;\n"
    "void main() {\n"
    "  gl_Position = gl_ModelViewProjectionMatrix * gl_Vertex;\n"
    "  v_n = gl_Normal; v_t = gl_MultiTexCoord0.xyz; v_p = gl_Vertex.xy;\n"
    "}\n";

/* Vertex colour carried in the normal slot (agar grid, plate rim factors). */
static const char *k_fs_vcol =
    "#version 120\n"
    "varying vec3 v_n; varying vec3 v_t; varying vec2 v_p;\n"
    "void main() { gl_FragColor = vec4(v_n, 0.0); }\n";

/* u_L light dir; A.x groove depth. A shallow trough: its walls are lit from the key light and its
 * edges show as thin dark lines (refraction at the groove's rims in brightfield). Output 0.5*f for
 * the (DST_COLOR, SRC_COLOR) blend, which gives dst*f. */
static const char *k_fs_groove =
    "#version 120\n"
    "varying vec3 v_n; varying vec3 v_t; varying vec2 v_p;\n"
    "uniform vec3 u_L; uniform vec3 u_A;\n"
    "void main() {\n"
    "  vec2 q = v_n.xy; float r = min(length(q), 1.0);\n"
    "  vec3 N = normalize(vec3(-0.5 * q, 1.0));\n"
    "  float f = 1.0 + u_A.x * (0.8 * (dot(N, u_L) / u_L.z - 1.0) - 0.08) * (1.0 - r * r);\n"
    "  float e = (r - 0.82) / 0.11;\n"
    "  f *= 1.0 - u_A.x * 0.35 * exp(-e * e);\n"
    "  f = mix(f, 1.0, smoothstep(0.92, 1.0, r));\n"
    "  float s = 0.5 * f;\n"
    "  gl_FragColor = vec4(s, s, s, 1.0);\n"
    "}\n";

/* A.x strength, A.y core radius (fraction of the half-width at full darkness). */
static const char *k_fs_shadow =
    "#version 120\n"
    "varying vec3 v_n; varying vec3 v_t; varying vec2 v_p;\n"
    "uniform vec3 u_A;\n"
    "void main() {\n"
    "  float d = length(v_t.xy);\n"
    "  float a = u_A.x * (1.0 - smoothstep(u_A.y, 1.0, d));\n"
    "  gl_FragColor = vec4(0.0, 0.0, 0.0, a);\n"
    "}\n";

/* u_L light; A body rgb; B ventral rgb; C.x ventral side (+1 left, -1 right, 0 none). */
static const char *k_fs_worm =
    "#version 120\n"
    "varying vec3 v_n; varying vec3 v_t; varying vec2 v_p;\n"
    "uniform vec3 u_L; uniform vec3 u_A; uniform vec3 u_B; uniform vec3 u_C;\n"
    "void main() {\n"
    "  vec3 N = normalize(v_n);\n"
    "  float s = v_t.x, along = v_t.y;\n"
    "  float diff = max(dot(N, u_L), 0.0);\n"
    "  vec3 H = normalize(u_L + vec3(0.0, 0.0, 1.0));\n"
    "  float spec = pow(max(dot(N, H), 0.0), 30.0);\n"
    "  vec3 base = u_A;\n"
    "  if (u_C.x != 0.0) base = mix(base, u_B, 0.65 * smoothstep(-0.15, 0.75, s * u_C.x));\n"
    "  float core = exp(-s * s / 0.10) * smoothstep(0.05, 0.20, along) * (1.0 - smoothstep(0.85, 0.97, along));\n"
    "  base *= 1.0 - 0.16 * core;\n"
    "  float rim = smoothstep(0.0, 0.55, N.z);\n"
    "  vec3 c = base * (0.42 + 0.70 * diff) * mix(0.50, 1.0, rim) + vec3(0.20 * spec);\n"
    "  gl_FragColor = vec4(c, v_t.z);\n"
    "}\n";

/* A: colour; alpha = coverage (1 except on anti-aliasing fringes). */
static const char *k_fs_flat =
    "#version 120\n"
    "varying vec3 v_n; varying vec3 v_t; varying vec2 v_p;\n"
    "uniform vec3 u_A;\n"
    "void main() { gl_FragColor = vec4(u_A, v_t.z); }\n";

/* Mesa's OSMesa (22.x) leaks a few hundred bytes of bookkeeping per context it creates and per
 * first make-current (reproduced with a bare create/make-current/destroy loop). In sanitizer
 * builds those two calls run with LeakSanitizer paused, so leak checking stays meaningful for
 * everything else without a suppression list. */
#if defined(__SANITIZE_ADDRESS__)
#include <sanitizer/lsan_interface.h>
#define LSAN_PAUSE() __lsan_disable()
#define LSAN_RESUME() __lsan_enable()
#else
#define LSAN_PAUSE() ((void)0)
#define LSAN_RESUME() ((void)0)
#endif

render_def render_default_def(void) {
    render_def d;
    memset(&d, 0, sizeof d);
    d.width = 640;
    d.height = 480;
    d.msaa = 0;
    d.light_dir[0] = -0.45;
    d.light_dir[1] = 0.55;
    d.light_dir[2] = 0.70;
    d.shadow = 0.45;
    d.agar_grain = 1.0;
    d.vignette = 1.0;
    d.groove_depth = 0.6;
    const uint8_t agar[3] = {222, 214, 192}, body[3] = {150, 136, 112}, ventral[3] = {120, 96, 84},
                  head[3] = {230, 77, 51}, text[3] = {24, 24, 24};
    memcpy(d.agar_rgb, agar, 3);
    /* buffer in a dish under brightfield: cooler and lighter than the agar */
    const uint8_t liquid[3] = {214, 224, 230};
    memcpy(d.liquid_rgb, liquid, 3);
    memcpy(d.body_rgb, body, 3);
    memcpy(d.ventral_rgb, ventral, 3);
    memcpy(d.head_rgb, head, 3);
    memcpy(d.text_rgb, text, 3);
    return d;
}

render_worm render_default_worm(void) {
    render_worm w;
    memset(&w, 0, sizeof w);
    w.head_marker = 1;
    w.tint[0] = w.tint[1] = w.tint[2] = 255;
    return w;
}

render_frame_desc render_default_frame(void) {
    render_frame_desc f;
    memset(&f, 0, sizeof f);
    f.npanels = 1;
    for (int p = 0; p < RENDER_MAX_PANELS; p++) {
        f.panels[p].camera.width_um = 2000.0;
        for (int i = 0; i < RENDER_MAX_WORMS; i++) f.panels[p].worms[i] = render_default_worm();
    }
    f.t_s = NAN;
    return f;
}

const render_def *render_get_def(const render_ctx *ctx) { return &ctx->def; }
const char *render_gl_renderer(const render_ctx *ctx) { return ctx->renderer; }

void render_panel_size(const render_def *def, int npanels, int *w_px, int *h_px) {
    int x0, pw;
    render_panel_span(def->width, npanels, 0, &x0, &pw);
    *w_px = pw;
    *h_px = def->height;
}

int render_project(const render_def *def, const render_frame_desc *frame, int panel, double x_um,
                   double y_um, double *px, double *py) {
    if (!def || !frame || panel < 0 || panel >= frame->npanels || frame->npanels > RENDER_MAX_PANELS)
        return WC_EARG;
    int x0, pw;
    render_panel_span(def->width, frame->npanels, panel, &x0, &pw);
    const render_camera *c = &frame->panels[panel].camera;
    double s = c->width_um / pw; /* um per px */
    *px = x0 + 0.5 * pw + (x_um - c->cx_um) / s;
    *py = 0.5 * def->height - (y_um - c->cy_um) / s;
    return WC_OK;
}

/* ---- context -------------------------------------------------------------------------------- */

static int make_current(const render_ctx *ctx) {
    if (GL(OSMesaGetCurrentContext)() == ctx->osm) return 1;
    LSAN_PAUSE();
    int ok = GL(OSMesaMakeCurrent)(ctx->osm, ctx->dummy, GL_UNSIGNED_BYTE, 16, 16) == GL_TRUE;
    LSAN_RESUME();
    return ok;
}

static GLuint compile(GLenum type, const char *src, const char *name, char *err, size_t errlen) {
    GLuint sh = GL(glCreateShader)(type);
    GL(glShaderSource)(sh, 1, &src, NULL);
    GL(glCompileShader)(sh);
    GLint ok = 0;
    GL(glGetShaderiv)(sh, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[512] = "";
        GL(glGetShaderInfoLog)(sh, sizeof log, NULL, log);
        for (char *p = log; *p; p++)
            if (*p == '\n') *p = ' ';
        wc_fail(WC_EGL, err, errlen, "render: shader %s: %s", name, log);
        GL(glDeleteShader)(sh);
        return 0;
    }
    return sh;
}

static GLuint link_prog(GLuint vs, const char *fs_src, const char *name, char *err, size_t errlen) {
    GLuint fs = compile(GL_FRAGMENT_SHADER, fs_src, name, err, errlen);
    if (!fs) return 0;
    GLuint p = GL(glCreateProgram)();
    GL(glAttachShader)(p, vs);
    GL(glAttachShader)(p, fs);
    GL(glLinkProgram)(p);
    GL(glDeleteShader)(fs);
    GLint ok = 0;
    GL(glGetProgramiv)(p, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[512] = "";
        GL(glGetProgramInfoLog)(p, sizeof log, NULL, log);
        for (char *q = log; *q; q++)
            if (*q == '\n') *q = ' ';
        wc_fail(WC_EGL, err, errlen, "render: program %s: %s", name, log);
        GL(glDeleteProgram)(p);
        return 0;
    }
    return p;
}

static int check_def(const render_def *d, char *err, size_t errlen) {
    if (d->width < 1 || d->height < 1 || d->width > RENDER_MAX_SIZE || d->height > RENDER_MAX_SIZE) {
        return wc_fail(WC_EARG, err, errlen, "render: size: %dx%d is out of range (1..%d px)", d->width, d->height,
                    RENDER_MAX_SIZE);
    }
    if (!(d->msaa == 0 || d->msaa == 1 || d->msaa == 2 || d->msaa == 4 || d->msaa == 8)) {
        return wc_fail(WC_EARG, err, errlen, "render: msaa: %d samples (use 0, 1, 2, 4 or 8)", d->msaa);
    }
    for (int i = 0; i < 3; i++)
        if (!isfinite(d->light_dir[i])) {
            return wc_fail(WC_EARG, err, errlen, "render: light_dir: not finite");
        }
    if (!(d->light_dir[2] > 0)) {
        return wc_fail(WC_EARG, err, errlen, "render: light_dir: z must be > 0 (the light is above the plate)");
    }
    const double v[4] = {d->shadow, d->agar_grain, d->vignette, d->groove_depth};
    const char *names[4] = {"shadow", "agar_grain", "vignette", "groove_depth"};
    for (int i = 0; i < 4; i++)
        if (!(v[i] >= 0 && v[i] <= 1)) {
            return wc_fail(WC_EARG, err, errlen, "render: %s: %g is outside 0..1", names[i], v[i]);
        }
    return WC_OK;
}

static int make_fbo(render_ctx *ctx, char *err, size_t errlen) {
    int w = ctx->def.width, h = ctx->def.height;
    GLint maxrb = 0, maxs = 0;
    GL(glGetIntegerv)(GL_MAX_RENDERBUFFER_SIZE, &maxrb);
    GL(glGetIntegerv)(GL_MAX_SAMPLES, &maxs);
    if (w > maxrb || h > maxrb) {
        return wc_fail(WC_EARG, err, errlen, "render: size: %dx%d exceeds the renderer's limit %d", w, h, maxrb);
    }
    ctx->msaa = ctx->def.msaa > 1 ? ctx->def.msaa : 0;
    if (ctx->msaa > maxs) {
        return wc_fail(WC_EARG, err, errlen, "render: msaa: %d samples not supported (at most %d)", ctx->msaa, maxs);
    }
    GL(glGenFramebuffers)(1, &ctx->fbo);
    GL(glGenRenderbuffers)(1, &ctx->rb_color);
    GL(glGenRenderbuffers)(1, &ctx->rb_depth);
    GL(glBindRenderbuffer)(GL_RENDERBUFFER, ctx->rb_color);
    GL(glRenderbufferStorage)(GL_RENDERBUFFER, GL_RGBA8, w, h);
    GL(glBindRenderbuffer)(GL_RENDERBUFFER, ctx->rb_depth);
    GL(glRenderbufferStorage)(GL_RENDERBUFFER, GL_DEPTH24_STENCIL8, w, h);
    GL(glBindFramebuffer)(GL_FRAMEBUFFER, ctx->fbo);
    GL(glFramebufferRenderbuffer)(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, ctx->rb_color);
    GL(glFramebufferRenderbuffer)(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER, ctx->rb_depth);
    if (GL(glCheckFramebufferStatus)(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
        return wc_fail(WC_EGL, err, errlen, "render: framebuffer: incomplete (%dx%d)", w, h);
    }
    if (ctx->msaa) {
        GL(glGenFramebuffers)(1, &ctx->fbo_ms);
        GL(glGenRenderbuffers)(1, &ctx->rb_ms_color);
        GL(glGenRenderbuffers)(1, &ctx->rb_ms_depth);
        GL(glBindRenderbuffer)(GL_RENDERBUFFER, ctx->rb_ms_color);
        GL(glRenderbufferStorageMultisample)(GL_RENDERBUFFER, ctx->msaa, GL_RGBA8, w, h);
        GL(glBindRenderbuffer)(GL_RENDERBUFFER, ctx->rb_ms_depth);
        GL(glRenderbufferStorageMultisample)(GL_RENDERBUFFER, ctx->msaa, GL_DEPTH24_STENCIL8, w, h);
        GL(glBindFramebuffer)(GL_FRAMEBUFFER, ctx->fbo_ms);
        GL(glFramebufferRenderbuffer)(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, ctx->rb_ms_color);
        GL(glFramebufferRenderbuffer)(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER,
                                  ctx->rb_ms_depth);
        if (GL(glCheckFramebufferStatus)(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
            return wc_fail(WC_EGL, err, errlen, "render: framebuffer: multisampled (%d samples) incomplete", ctx->msaa);
        }
    }
    return WC_OK;
}

int render_create(const render_def *def, render_ctx **out, char *err, size_t errlen) {
    if (!out) return WC_EARG;
    *out = NULL;
    render_def dd = render_default_def();
    if (!def) def = &dd;
    int rc = check_def(def, err, errlen);
    if (rc) return rc;
    if (render_glapi_load(err, errlen) != 0) return WC_EGL;
    render_ctx *ctx = calloc(1, sizeof *ctx);
    if (!ctx) return WC_ENOMEM;
    ctx->def = *def;
    ctx->s = calloc(1, sizeof *ctx->s);
    ctx->dummy = calloc(16 * 16, 4);
    if (!ctx->s || !ctx->dummy) {
        render_destroy(ctx);
        return wc_fail(WC_ENOMEM, err, errlen, "render: context: out of memory");
    }
    LSAN_PAUSE();
    ctx->osm = GL(OSMesaCreateContextExt)(OSMESA_RGBA, 24, 8, 0, NULL);
    LSAN_RESUME();
    if (!ctx->osm) {
        render_destroy(ctx);
        return wc_fail(WC_EGL, err, errlen, "render: OSMesa: cannot create an offscreen context");
    }
    if (!make_current(ctx)) {
        render_destroy(ctx);
        return wc_fail(WC_EGL, err, errlen, "render: OSMesa: cannot make the context current");
    }
    const char *r = (const char *)GL(glGetString)(GL_RENDERER);
    snprintf(ctx->renderer, sizeof ctx->renderer, "%s", r ? r : "?");
    const char *ver = (const char *)GL(glGetString)(GL_VERSION);
    if (!ver || atof(ver) < 3.0) {
        wc_fail(WC_EGL, err, errlen, "render: OpenGL: version %s, need 3.0 (framebuffer objects)", ver ? ver : "?");
        render_destroy(ctx); /* ver belongs to the context */
        return WC_EGL;
    }
    rc = make_fbo(ctx, err, errlen);
    if (rc) {
        render_destroy(ctx);
        return rc;
    }
    GLuint vs = compile(GL_VERTEX_SHADER, k_vs, "vertex", err, errlen);
    if (!vs) {
        render_destroy(ctx);
        return WC_EGL;
    }
    const char *fs[P_COUNT] = {k_fs_vcol, k_fs_groove, k_fs_shadow, k_fs_worm, k_fs_flat};
    const char *names[P_COUNT] = {"vcol", "groove", "shadow", "worm", "flat"};
    const char *unames[U_COUNT] = {"u_L", "u_A", "u_B", "u_C"};
    for (int p = 0; p < P_COUNT; p++) {
        ctx->prog[p] = link_prog(vs, fs[p], names[p], err, errlen);
        if (!ctx->prog[p]) {
            GL(glDeleteShader)(vs);
            render_destroy(ctx);
            return WC_EGL;
        }
        for (int u = 0; u < U_COUNT; u++) ctx->uni[p][u] = GL(glGetUniformLocation)(ctx->prog[p], unames[u]);
    }
    GL(glDeleteShader)(vs);
    GLenum e = GL(glGetError)();
    if (e != GL_NO_ERROR) {
        render_destroy(ctx);
        return wc_fail(WC_EGL, err, errlen, "render: context: OpenGL error 0x%04x during setup", (unsigned)e);
    }
    *out = ctx;
    return WC_OK;
}

void render_destroy(render_ctx *ctx) {
    if (!ctx) return;
    if (ctx->osm) {
        if (make_current(ctx)) {
            for (int p = 0; p < P_COUNT; p++)
                if (ctx->prog[p]) GL(glDeleteProgram)(ctx->prog[p]);
            GLuint fb[2] = {ctx->fbo, ctx->fbo_ms};
            GLuint rb[4] = {ctx->rb_color, ctx->rb_depth, ctx->rb_ms_color, ctx->rb_ms_depth};
            GL(glDeleteFramebuffers)(2, fb);
            GL(glDeleteRenderbuffers)(4, rb);
        }
        GL(OSMesaMakeCurrent)(NULL, NULL, GL_UNSIGNED_BYTE, 0, 0);
        GL(OSMesaDestroyContext)(ctx->osm);
    }
    if (ctx->s) {
        render_mesh_free(&ctx->s->mesh);
        for (int i = 0; i < RENDER_MAX_WORMS; i++) render_curve_free(&ctx->s->curve[i]);
        free(ctx->s);
    }
    free(ctx->dummy);
    free(ctx);
}

/* ---- one frame ------------------------------------------------------------------------------ */

/* Draw indices [i0, i1) of m (i1 < 0: to the end). */
static void draw_range(render_mesh *m, int i0, int i1, int *tris) {
    if (i1 < 0) i1 = m->ni;
    if (i1 <= i0 || m->oom) return;
    const GLsizei stride = RENDER_VTX_FLOATS * sizeof(float);
    GL(glVertexPointer)(3, GL_FLOAT, stride, m->v);
    GL(glNormalPointer)(GL_FLOAT, stride, m->v + 3);
    GL(glTexCoordPointer)(3, GL_FLOAT, stride, m->v + 6);
    GL(glDrawElements)(GL_TRIANGLES, i1 - i0, GL_UNSIGNED_INT, m->idx + i0);
    *tris += (i1 - i0) / 3;
}

static void draw_mesh(render_mesh *m, int *tris) { draw_range(m, 0, -1, tris); }

static void u3(GLint loc, double a, double b, double c) {
    if (loc >= 0) GL(glUniform3f)(loc, (float)a, (float)b, (float)c);
}

static double worm_rmax(const render_curve *c) {
    double r = 0;
    for (int i = 0; i < c->n; i++)
        if (c->r[i] > r) r = c->r[i];
    return r;
}

static int check_frame(const render_frame_desc *f, char *err, size_t errlen) {
    if (f->npanels < 1 || f->npanels > RENDER_MAX_PANELS) {
        return wc_fail(WC_EARG, err, errlen, "render: frame: %d panels (1..%d)", f->npanels, RENDER_MAX_PANELS);
    }
    for (int p = 0; p < f->npanels; p++) {
        const render_panel *pan = &f->panels[p];
        const render_camera *c = &pan->camera;
        if (!isfinite(c->cx_um) || !isfinite(c->cy_um) || !(c->width_um > 0) || !isfinite(c->width_um)) {
            return wc_fail(WC_EARG, err, errlen, "render: panel %d: camera: centre must be finite and width > 0", p);
        }
        if (pan->npaths < 0 || pan->npaths > RENDER_MAX_PATHS) {
            return wc_fail(WC_EARG, err, errlen, "render: panel %d: %d paths (0..%d)", p, pan->npaths, RENDER_MAX_PATHS);
        }
        if (pan->nworms < 0 || pan->nworms > RENDER_MAX_WORMS) {
            return wc_fail(WC_EARG, err, errlen, "render: panel %d: %d worms (0..%d)", p, pan->nworms, RENDER_MAX_WORMS);
        }
        if (pan->medium != RENDER_MEDIUM_AGAR && pan->medium != RENDER_MEDIUM_LIQUID) {
            return wc_fail(WC_EARG, err, errlen, "render: panel %d: medium %d (RENDER_MEDIUM_AGAR or _LIQUID)", p,
                           pan->medium);
        }
    }
    return WC_OK;
}

/* ---- render_frame, stage by stage ------------------------------------------------------------
 * Per frame: set_frame_state, then per panel: panel_view (its viewport and scale), panel_curves
 * (the worms' centrelines), panel_projection, and the passes in drawing order: agar and plate rim,
 * grooves, annotation paths, shadows, worms, head markers; then read_back and the overlays. */

/* One panel's view: pixels, micrometres, the light, the worms' radii. */
typedef struct panel_view {
    const render_panel *pan;
    int x0, pw;
    double Wu, Hu, umpp, ox, oy, aa_um;
    double L[3], Ldir[2];
    double rmax[RENDER_MAX_WORMS];
} panel_view;

/* Clear every buffer and put GL into the state every panel starts from. */
static void set_frame_state(const render_ctx *ctx) {
    GL(glBindFramebuffer)(GL_FRAMEBUFFER, ctx->msaa ? ctx->fbo_ms : ctx->fbo);
    GL(glDisable)(GL_SCISSOR_TEST);
    GL(glColorMask)(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    GL(glDepthMask)(GL_TRUE);
    GL(glStencilMask)(0xFF);
    GL(glClearColor)(0, 0, 0, 0);
    GL(glClearDepth)(1.0);
    GL(glClearStencil)(0);
    GL(glClear)(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT);
    GL(glEnableClientState)(GL_VERTEX_ARRAY);
    GL(glEnableClientState)(GL_NORMAL_ARRAY);
    GL(glEnableClientState)(GL_TEXTURE_COORD_ARRAY);
    GL(glMatrixMode)(GL_MODELVIEW);
    GL(glLoadIdentity)();
    GL(glDisable)(GL_CULL_FACE);
}

/* Panel p's viewport (set, with its scissor), camera in micrometres and the light direction. */
static void panel_view_init(const render_ctx *ctx, const render_frame_desc *f, int p, panel_view *v) {
    const render_def *d = &ctx->def;
    int W = d->width, H = d->height;
    v->pan = &f->panels[p];
    const render_camera *cam = &v->pan->camera;
    render_panel_span(W, f->npanels, p, &v->x0, &v->pw);
    v->Wu = cam->width_um;
    v->Hu = cam->width_um * H / v->pw;
    v->umpp = v->Wu / v->pw;
    v->ox = cam->cx_um;
    v->oy = cam->cy_um;
    v->aa_um = ctx->msaa ? 0.0 : 1.2 * v->umpp; /* outline fringes replace MSAA */
    double Ln = sqrt(d->light_dir[0] * d->light_dir[0] + d->light_dir[1] * d->light_dir[1] +
                     d->light_dir[2] * d->light_dir[2]);
    for (int k = 0; k < 3; k++) v->L[k] = d->light_dir[k] / Ln;
    double Lxy = hypot(v->L[0], v->L[1]);
    v->Ldir[0] = Lxy > 0 ? v->L[0] / Lxy : 0;
    v->Ldir[1] = Lxy > 0 ? v->L[1] / Lxy : 0;
    GL(glViewport)(v->x0, 0, v->pw, H);
    GL(glScissor)(v->x0, 0, v->pw, H);
    GL(glEnable)(GL_SCISSOR_TEST);
}

/* Centrelines of the panel's worms (relative to the camera) into the scratch curves, their radii
 * into v->rmax; *zhi = the depth range's top. */
static int panel_curves(const render_ctx *ctx, int p, panel_view *v, double *zhi, char *err, size_t errlen) {
    render_scratch *s = ctx->s;
    *zhi = 1.0;
    for (int i = 0; i < v->pan->nworms; i++) {
        const render_worm *w = &v->pan->worms[i];
        char where[48];
        snprintf(where, sizeof where, "panel %d worm %d", p, i);
        /* Samples per segment: about one every 6 px, 1..4 (the outline is the only place the
         * tessellation shows: lighting is per pixel). */
        double seg = 0;
        if (w->npts >= 2 && w->x && w->y && isfinite(w->x[0]) && isfinite(w->x[1]) && isfinite(w->y[0]) &&
            isfinite(w->y[1]))
            seg = hypot(w->x[1] - w->x[0], w->y[1] - w->y[0]) / v->umpp;
        int sub = (int)ceil(seg / 6.0);
        sub = sub < 1 ? 1 : sub > 4 ? 4 : sub;
        int rc = render_curve_build(&s->curve[i], w, v->ox, v->oy, sub, err, errlen, where);
        if (rc) return rc;
        v->rmax[i] = worm_rmax(&s->curve[i]);
        if (1.5 * v->rmax[i] + 2.0 > *zhi) *zhi = 1.5 * v->rmax[i] + 2.0;
    }
    return WC_OK;
}

/* Orthographic projection of the panel, depth zlo..zhi. */
static void panel_projection(const panel_view *v, double zhi) {
    double proj[16] = {0};
    double zlo = -1.0;
    proj[0] = 2.0 / v->Wu;
    proj[5] = -2.0 / v->Hu; /* y flipped: GL row 0 (read first) is the top of the image */
    proj[10] = -2.0 / (zhi - zlo);
    proj[14] = (zhi + zlo) / (zhi - zlo);
    proj[15] = 1.0;
    GL(glMatrixMode)(GL_PROJECTION);
    GL(glLoadMatrixd)(proj);
}

/* 1. agar (grid of vertex colours in lab coordinates), plate rim */
static void pass_agar(const render_ctx *ctx, const panel_view *v, int *tris) {
    const render_def *d = &ctx->def;
    render_mesh *m = &ctx->s->mesh;
    const render_panel *pan = v->pan;
    GL(glDisable)(GL_DEPTH_TEST);
    GL(glDisable)(GL_STENCIL_TEST);
    GL(glDisable)(GL_BLEND);
    /* Full colour masks wherever possible: a partial mask makes llvmpipe read-modify-write
     * every pixel. Alpha stays 0 through the agar and groove passes (the shadow uses it). */
    GL(glColorMask)(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    GL(glUseProgram)(ctx->prog[P_VCOL]);
    /* a liquid is the same lattice without grain in the liquid's colour */
    const int liquid = v->pan->medium == RENDER_MEDIUM_LIQUID;
    const uint8_t *bg = liquid ? d->liquid_rgb : d->agar_rgb;
    const double agar[3] = {bg[0] / 255.0, bg[1] / 255.0, bg[2] / 255.0};
    render_mesh_clear(m);
    render_mesh_agar(m, v->ox, v->oy, v->Wu, v->Hu, v->umpp, v->pw, agar, liquid ? 0.0 : d->agar_grain, d->vignette,
                     v->Ldir);
    draw_mesh(m, tris);
    if (pan->plate_radius_um > 0) {
        render_mesh_clear(m);
        render_mesh_plate_rim(m, pan->plate_cx_um - v->ox, pan->plate_cy_um - v->oy, pan->plate_radius_um, v->Wu,
                              v->Hu, v->umpp);
        if (m->ni) {
            GL(glEnable)(GL_BLEND);
            GL(glBlendEquation)(GL_FUNC_ADD);
            GL(glBlendFunc)(GL_DST_COLOR, GL_ZERO);
            draw_mesh(m, tris);
            GL(glDisable)(GL_BLEND);
        }
    }
}

/* 2. grooves (on agar only: a swimmer leaves no track) */
static void pass_grooves(const render_ctx *ctx, const panel_view *v, int *tris) {
    const render_def *d = &ctx->def;
    render_mesh *m = &ctx->s->mesh;
    if (!(d->groove_depth > 0) || v->pan->medium == RENDER_MEDIUM_LIQUID) return;
    render_mesh_clear(m);
    for (int i = 0; i < v->pan->nworms; i++) {
        const render_worm *w = &v->pan->worms[i];
        if (w->ntrack < 2 || !w->track_x || !w->track_y) continue;
        double tw = w->track_width_um > 0 ? w->track_width_um : 1.4 * v->rmax[i];
        double hw = 0.5 * tw > 2.5 * v->umpp ? 0.5 * tw : 2.5 * v->umpp; /* stays legible zoomed out */
        render_mesh_track(m, w->track_x, w->track_y, w->ntrack, v->ox, v->oy, hw, 1.5 * v->umpp, 0);
    }
    if (!m->ni) return;
    GL(glUseProgram)(ctx->prog[P_GROOVE]);
    u3(ctx->uni[P_GROOVE][U_L], v->L[0], v->L[1], v->L[2]);
    u3(ctx->uni[P_GROOVE][U_A], d->groove_depth, 0, 0);
    GL(glEnable)(GL_BLEND);
    GL(glBlendEquation)(GL_FUNC_ADD);
    GL(glBlendFunc)(GL_DST_COLOR, GL_SRC_COLOR);
    GL(glEnable)(GL_STENCIL_TEST);
    GL(glStencilFunc)(GL_EQUAL, 0, 0xFF);
    GL(glStencilOp)(GL_KEEP, GL_KEEP, GL_INCR);
    draw_mesh(m, tris);
    GL(glDisable)(GL_STENCIL_TEST);
    GL(glDisable)(GL_BLEND);
}

/* 2b. annotation paths: flat colour, anti-aliased edges */
static void pass_paths(const render_ctx *ctx, const panel_view *v, int *tris) {
    render_mesh *m = &ctx->s->mesh;
    const render_panel *pan = v->pan;
    if (pan->npaths <= 0) return;
    GL(glUseProgram)(ctx->prog[P_FLAT]);
    GL(glEnable)(GL_BLEND);
    GL(glBlendEquation)(GL_FUNC_ADD);
    GL(glBlendFunc)(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    for (int i = 0; i < pan->npaths && i < RENDER_MAX_PATHS; i++) {
        const render_path *pa = &pan->paths[i];
        if (pa->n < 2 || !pa->x || !pa->y) continue;
        double wpx = pa->width_px > 0 ? pa->width_px : 2.0;
        render_mesh_clear(m);
        render_mesh_polyline(m, pa->x, pa->y, pa->n, v->ox, v->oy, 0.5 * wpx * v->umpp, v->umpp, 1.0 * v->umpp, 0);
        u3(ctx->uni[P_FLAT][U_A], pa->rgb[0] / 255.0, pa->rgb[1] / 255.0, pa->rgb[2] / 255.0);
        draw_mesh(m, tris);
    }
    GL(glDisable)(GL_BLEND);
}

/* 3. shadows: darkness into alpha (max), then colour *= 1 - alpha */
static void pass_shadows(const render_ctx *ctx, const panel_view *v, int *tris) {
    const render_def *d = &ctx->def;
    render_scratch *s = ctx->s;
    render_mesh *m = &s->mesh;
    const double *L = v->L, umpp = v->umpp, Wu = v->Wu, Hu = v->Hu;
    if (!(d->shadow > 0) || v->pan->nworms <= 0) return;
    const int liquid = v->pan->medium == RENDER_MEDIUM_LIQUID;
    render_mesh_clear(m);
    for (int i = 0; i < v->pan->nworms; i++) {
        /* height of the body's centre above the surface the shadow falls on: on agar the body
         * lies on it; a swimmer is about a body diameter above the dish's floor */
        double h = (liquid ? 2.5 : 0.8) * v->rmax[i];
        double dx = -L[0] / L[2] * h, dy = -L[1] / L[2] * h;
        render_mesh_ribbon(m, &s->curve[i], dx, dy, 1.0, 0.45 * v->rmax[i] + 1.5 * umpp, 0);
    }
    GL(glUseProgram)(ctx->prog[P_SHADOW]);
    u3(ctx->uni[P_SHADOW][U_A], liquid ? 0.5 * d->shadow : d->shadow, 0.35, 0);
    GL(glColorMask)(GL_FALSE, GL_FALSE, GL_FALSE, GL_TRUE);
    GL(glEnable)(GL_BLEND);
    GL(glBlendEquation)(GL_MAX);
    draw_mesh(m, tris);
    GL(glBlendEquation)(GL_FUNC_ADD);
    GL(glBlendFunc)(GL_ZERO, GL_ONE_MINUS_DST_ALPHA);
    GL(glColorMask)(GL_TRUE, GL_TRUE, GL_TRUE, GL_FALSE);
    GL(glUseProgram)(ctx->prog[P_FLAT]);
    u3(ctx->uni[P_FLAT][U_A], 0, 0, 0);
    /* only over the shadows' bounding box (clipped to the view): a full-panel pass with a
     * partial colour mask is one of the most expensive things llvmpipe does here */
    double bx0 = INFINITY, by0 = INFINITY, bx1 = -INFINITY, by1 = -INFINITY;
    for (int k = 0; k < m->nv; k++) {
        const float *q = m->v + (size_t)k * RENDER_VTX_FLOATS;
        bx0 = fmin(bx0, q[0]);
        bx1 = fmax(bx1, q[0]);
        by0 = fmin(by0, q[1]);
        by1 = fmax(by1, q[1]);
    }
    bx0 = fmax(bx0 - umpp, -Wu / 2);
    by0 = fmax(by0 - umpp, -Hu / 2);
    bx1 = fmin(bx1 + umpp, Wu / 2);
    by1 = fmin(by1 + umpp, Hu / 2);
    if (bx1 > bx0 && by1 > by0) {
        double xy[4][2] = {{bx0, by0}, {bx1, by0}, {bx1, by1}, {bx0, by1}};
        double zz[4][2] = {{0, 0}, {0, 0}, {0, 0}, {0, 0}};
        render_mesh_clear(m);
        render_mesh_quad(m, xy, 0, zz, zz);
        draw_mesh(m, tris);
    }
    GL(glDisable)(GL_BLEND);
    GL(glColorMask)(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
}

/* 4. worms */
static void pass_worms(const render_ctx *ctx, const panel_view *v, int *tris) {
    const render_def *d = &ctx->def;
    render_scratch *s = ctx->s;
    render_mesh *m = &s->mesh;
    GL(glEnable)(GL_DEPTH_TEST);
    GL(glDepthFunc)(GL_LESS);
    GL(glUseProgram)(ctx->prog[P_WORM]);
    for (int i = 0; i < v->pan->nworms; i++) {
        const render_worm *w = &v->pan->worms[i];
        const GLint *U = ctx->uni[P_WORM];
        double rpx = v->rmax[i] / v->umpp;
        int k = 2 * (int)ceil(rpx * 0.3); /* segments over the half circle, even, 6..12 */
        k = k < 6 ? 6 : k > 12 ? 12 : k;
        render_mesh_clear(m);
        int body = render_mesh_tube(m, &s->curve[i], k, 0.5 * v->rmax[i], v->aa_um);
        u3(U[U_L], v->L[0], v->L[1], v->L[2]);
        u3(U[U_A], d->body_rgb[0] * w->tint[0] / 65025.0, d->body_rgb[1] * w->tint[1] / 65025.0,
           d->body_rgb[2] * w->tint[2] / 65025.0);
        u3(U[U_B], d->ventral_rgb[0] * w->tint[0] / 65025.0, d->ventral_rgb[1] * w->tint[1] / 65025.0,
           d->ventral_rgb[2] * w->tint[2] / 65025.0);
        u3(U[U_C], w->ventral > 0 ? 1.0 : w->ventral < 0 ? -1.0 : 0.0, 0, 0);
        draw_range(m, 0, body, tris);
        if (v->aa_um > 0) { /* outline fringe: blended, depth-tested, no depth writes */
            GL(glEnable)(GL_BLEND);
            GL(glBlendFunc)(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
            GL(glDepthMask)(GL_FALSE);
            draw_range(m, body, -1, tris);
            GL(glDepthMask)(GL_TRUE);
            GL(glDisable)(GL_BLEND);
        }
    }
    GL(glDisable)(GL_DEPTH_TEST);
}

/* 5. head markers */
static void pass_heads(const render_ctx *ctx, const panel_view *v, int *tris) {
    const render_def *d = &ctx->def;
    render_scratch *s = ctx->s;
    render_mesh *m = &s->mesh;
    GL(glUseProgram)(ctx->prog[P_FLAT]);
    u3(ctx->uni[P_FLAT][U_A], d->head_rgb[0] / 255.0, d->head_rgb[1] / 255.0, d->head_rgb[2] / 255.0);
    render_mesh_clear(m);
    for (int i = 0; i < v->pan->nworms; i++) {
        if (!v->pan->worms[i].head_marker) continue;
        double r = 0.5 * v->rmax[i];
        if (r < 2.5 * v->umpp) r = 2.5 * v->umpp;
        render_mesh_disc(m, s->curve[i].x[0], s->curve[i].y[0], r, 0, 24, v->aa_um);
    }
    GL(glEnable)(GL_BLEND);
    GL(glBlendFunc)(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    draw_mesh(m, tris);
    GL(glDisable)(GL_BLEND);
}

/* Panel p, every pass. */
static int draw_panel(const render_ctx *ctx, const render_frame_desc *f, int p, int *tris, char *err,
                      size_t errlen) {
    panel_view v;
    panel_view_init(ctx, f, p, &v);
    double zhi;
    int rc = panel_curves(ctx, p, &v, &zhi, err, errlen);
    if (rc) return rc;
    panel_projection(&v, zhi);
    pass_agar(ctx, &v, tris);
    pass_grooves(ctx, &v, tris);
    pass_paths(ctx, &v, tris);
    pass_shadows(ctx, &v, tris);
    pass_worms(ctx, &v, tris);
    pass_heads(ctx, &v, tris);
    if (ctx->s->mesh.oom) return wc_fail(WC_ENOMEM, err, errlen, "render: panel %d: out of memory building geometry", p);
    return WC_OK;
}

/* The finished image into rgb (resolving MSAA first). */
static int read_back(const render_ctx *ctx, uint8_t *rgb, char *err, size_t errlen) {
    int W = ctx->def.width, H = ctx->def.height;
    if (ctx->msaa) {
        GL(glBindFramebuffer)(GL_READ_FRAMEBUFFER, ctx->fbo_ms);
        GL(glBindFramebuffer)(GL_DRAW_FRAMEBUFFER, ctx->fbo);
        GL(glBlitFramebuffer)(0, 0, W, H, 0, 0, W, H, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    }
    GL(glBindFramebuffer)(GL_READ_FRAMEBUFFER, ctx->fbo);
    GL(glPixelStorei)(GL_PACK_ALIGNMENT, 1);
    GL(glReadPixels)(0, 0, W, H, GL_RGB, GL_UNSIGNED_BYTE, rgb);
    GLenum e = GL(glGetError)();
    if (e != GL_NO_ERROR) return wc_fail(WC_EGL, err, errlen, "render: frame: OpenGL error 0x%04x", (unsigned)e);
    return WC_OK;
}

int render_frame(const render_ctx *ctx, const render_frame_desc *f, uint8_t *rgb, size_t rgb_size,
                 render_stats *stats, char *err, size_t errlen) {
    double t0 = 1e3 * wc_now();
    if (stats) memset(stats, 0, sizeof *stats);
    if (!ctx || !f || !rgb) {
        return wc_fail(WC_EARG, err, errlen, "render: frame: NULL argument");
    }
    const render_def *d = &ctx->def;
    int W = d->width, H = d->height;
    if (rgb_size < (size_t)W * (size_t)H * 3) {
        return wc_fail(WC_EARG, err, errlen, "render: frame: buffer of %zu bytes, need %zu (%dx%dx3)", rgb_size,
                    (size_t)W * (size_t)H * 3, W, H);
    }
    int rc = check_frame(f, err, errlen);
    if (rc) return rc;
    if (!make_current(ctx)) {
        return wc_fail(WC_EGL, err, errlen, "render: OSMesa: cannot make the context current");
    }
    int tris = 0;
    set_frame_state(ctx);
    for (int p = 0; p < f->npanels && rc == WC_OK; p++) rc = draw_panel(ctx, f, p, &tris, err, errlen);
    GL(glUseProgram)(0);
    GL(glDisable)(GL_SCISSOR_TEST);
    GL(glColorMask)(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    if (rc) return rc;
    GL(glFinish)();
    double t1 = 1e3 * wc_now();
    rc = read_back(ctx, rgb, err, errlen);
    double t2 = 1e3 * wc_now();
    if (rc) return rc;
    render_image im = {rgb, W, H, 0, 0, W, H};
    render_draw_overlays(&im, d, f);
    double t3 = 1e3 * wc_now();
    if (stats) {
        stats->draw_ms = t1 - t0;
        stats->readback_ms = t2 - t1;
        stats->overlay_ms = t3 - t2;
        stats->triangles = tris;
    }
    return WC_OK;
}
