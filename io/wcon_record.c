/* wcon_record.c — the WCON reader's record interpretation (layers: io/wcon_read.c). A data record
 * arrives field by field from the event layer (wcon_parse.c) into the staging of wcon_priv.h; at
 * its closing brace wcon_finish_record checks it, lays its frames out, takes positions from the
 * centroid or perimeter when it has no midline, turns "head":"R" frames around and appends it to
 * its worm. No parser is known here: any event source that fills the staging can feed it. */
#define _XOPEN_SOURCE 700
#include "io/wcon_priv.h"

/* ---- errors ------------------------------------------------------------------------------ */

/* Record the first error of a read ("name: what"); returns 0 so callbacks can stop yajl. */
int wcon_set_err(reader *R, int rc, const char *name, const char *fmt, ...) {
    if (R->rc) return 0;
    R->rc = rc;
    va_list ap;
    va_start(ap, fmt);
    wc_verror(rc, R->err, R->errlen, name, NULL, fmt, ap);
    va_end(ap);
    return 0;
}


/* "data[3] (id "1")" — where the current record is. */
const char *wcon_rec_place(fparse *P, char *buf, size_t n) {
    record *r = &P->R->rec;
    int k = P->data_array ? snprintf(buf, n, "data[%zu]", P->rec_index) : snprintf(buf, n, "data");
    if (r->has_id && k >= 0 && (size_t)k < n) snprintf(buf + k, n - (size_t)k, " (id \"%s\")", r->id);
    return buf;
}

void wcon_copy_text(char *dst, size_t dstlen, const char *s, size_t n) {
    if (n >= dstlen) n = dstlen - 1;
    memcpy(dst, s, n);
    dst[n] = 0;
}

/* ---- worms -------------------------------------------------------------------------------- */

static size_t hash_id(const char *s) {
    uint64_t h = 1469598103934665603ULL;
    for (; *s; s++) h = (h ^ (unsigned char)*s) * 1099511628211ULL;
    return (size_t)h;
}

static long worm_find(reader *R, const char *id) {
    if (!R->hashcap) return -1;
    size_t m = R->hashcap - 1, i = hash_id(id) & m;
    while (R->hash[i]) {
        size_t k = R->hash[i] - 1;
        if (strcmp(R->worms[k]->id, id) == 0) return (long)k;
        i = (i + 1) & m;
    }
    return -1;
}

static int hash_insert(reader *R, size_t k) {
    size_t m = R->hashcap - 1, i = hash_id(R->worms[k]->id) & m;
    while (R->hash[i]) i = (i + 1) & m;
    R->hash[i] = k + 1;
    return 0;
}

static wacc *worm_get(reader *R, const char *id) {
    long k = worm_find(R, id);
    if (k >= 0) return R->worms[k];
    if ((R->nworms + 1) * 2 > R->hashcap) {
        size_t nc = R->hashcap ? R->hashcap * 2 : 64;
        size_t *nh = calloc(nc, sizeof *nh);
        if (!nh) return NULL;
        free(R->hash);
        R->hash = nh;
        R->hashcap = nc;
        for (size_t i = 0; i < R->nworms; i++) hash_insert(R, i);
    }
    if (R->nworms == R->capworms) {
        size_t nc = R->capworms ? R->capworms * 2 : 8;
        wacc **nw = realloc(R->worms, nc * sizeof *nw);
        if (!nw) return NULL;
        R->worms = nw;
        R->capworms = nc;
    }
    wacc *w = calloc(1, sizeof *w);
    if (!w) return NULL;
    snprintf(w->id, sizeof w->id, "%s", id);
    R->worms[R->nworms] = w;
    hash_insert(R, R->nworms);
    R->nworms++;
    return w;
}

void wcon_wacc_free(wacc *w) {
    if (!w) return;
    dvec_free(&w->wd);
    dvec_free(&w->t);
    ivec_free(&w->cnt);
    dvec_free(&w->x);
    dvec_free(&w->y);
    dvec_free(&w->ox.d);
    dvec_free(&w->oy.d);
    dvec_free(&w->cx.d);
    dvec_free(&w->cy.d);
    bvec_free(&w->src.b);
    bvec_free(&w->head.b);
    bvec_free(&w->ventral.b);
    free(w);
}

static void rag_free(rag *g) {
    dvec_free(&g->v);
    ivec_free(&g->cnt);
    dvec_free(&g->sum);
    ivec_free(&g->nsum);
}

static void record_free(record *r) {
    dvec_free(&r->t);
    rag_free(&r->x);
    rag_free(&r->y);
    rag_free(&r->px);
    rag_free(&r->py);
    rag_free(&r->width);
    dvec_free(&r->ox.v);
    dvec_free(&r->oy.v);
    dvec_free(&r->cx.v);
    dvec_free(&r->cy.v);
    bvec_free(&r->head.v);
    bvec_free(&r->ventral.v);
    dvec_free(&r->walk.mx);
    dvec_free(&r->walk.my);
    free(r->walk.b64);
    ivec_free(&r->fc);
    dvec_free(&r->tmpx);
    dvec_free(&r->tmpy);
}

static void rag_reset(rag *g, int keep) {
    g->present = g->bare = g->nested = 0;
    g->keep = keep;
    g->v.n = g->cnt.n = g->sum.n = g->nsum.n = 0;
    g->cur_sum = 0;
    g->cur_n = 0;
}

void wcon_record_reset(record *r) {
    r->id[0] = 0;
    r->has_id = 0;
    r->t_present = r->t_bare = 0;
    r->t.n = 0;
    rag_reset(&r->x, 1);
    rag_reset(&r->y, 1);
    rag_reset(&r->px, 0);
    rag_reset(&r->py, 0);
    rag_reset(&r->width, 1);
    vfield *vs[] = {&r->ox, &r->oy, &r->cx, &r->cy};
    for (int i = 0; i < 4; i++) {
        vs[i]->present = vs[i]->bare = 0;
        vs[i]->v.n = 0;
    }
    r->head.present = r->head.bare = 0;
    r->head.v.n = 0;
    r->ventral.present = r->ventral.bare = 0;
    r->ventral.v.n = 0;
    r->walk.present = r->walk.bare = 0;
    r->walk.mx.n = r->walk.my.n = 0;
    free(r->walk.b64);
    r->walk.b64 = NULL;
    r->seen = 0;
    r->fc.n = 0;
}

void wcon_reader_free(reader *R) {
    for (size_t i = 0; i < R->nworms; i++) wcon_wacc_free(R->worms[i]);
    free(R->worms);
    free(R->hash);
    free(R->metadata_json);
    record_free(&R->rec);
    memset(R, 0, sizeof *R);
}

/* ---- record interpretation ----------------------------------------------------------------- */

int wcon_head_code(const char *s, size_t n) {
    if ((n == 1 && s[0] == 'L') || (n == 4 && memcmp(s, "left", 4) == 0)) return HEAD_L;
    if ((n == 1 && s[0] == 'R') || (n == 5 && memcmp(s, "right", 5) == 0)) return HEAD_R;
    if (n == 1 && s[0] == '?') return HEAD_UNK;
    return -1;
}

int wcon_ventral_code(const char *s, size_t n) {
    if (n == 2 && strncasecmp(s, "CW", 2) == 0) return VEN_CW;
    if (n == 3 && strncasecmp(s, "CCW", 3) == 0) return VEN_CCW;
    if (n == 1 && s[0] == '?') return VEN_UNK;
    return -1;
}

/* Frames of a staged x/y (keep) field: fills cnt_out[nt] with slots per frame and
 * null_out[nt] with 1 for null frames. Returns 0 or sets an error. */
static int rag_layout(fparse *P, const rag *g, const char *name, size_t nt, int t_bare, int *cnt_out,
                      unsigned char *null_out, const char *where) {
    size_t L = g->cnt.n;
    if (g->bare) {
        if (nt != 1) return PERR(P, WC_EFORMAT, "%s: %s is a single number but t has %zu times", where, name, nt), -1;
        cnt_out[0] = 1;
        null_out[0] = 0;
        return 0;
    }
    if (!g->nested && L != nt && t_bare) { /* "t":1.3, "x":[1,2,3]: one frame of L points */
        cnt_out[0] = (int)L;
        null_out[0] = 0;
        return 0;
    }
    if (L != nt)
        return PERR(P, WC_EFORMAT, "%s: %s has %zu frames but t has %zu", where, name, L, nt), -1;
    for (size_t i = 0; i < nt; i++) {
        int c = g->cnt.v[i];
        cnt_out[i] = c < 0 ? 1 : c;
        null_out[i] = c < 0;
    }
    return 0;
}

/* Per-frame mean of a staged perimeter coordinate (px or py); out[nt]. */
static int perim_means(fparse *P, const rag *g, const char *name, size_t nt, int t_bare, double *out,
                       int *counts, const char *where) {
    size_t L = g->sum.n;
    if (g->bare || (!g->nested && L != nt && t_bare)) {
        if (nt != 1) return PERR(P, WC_EFORMAT, "%s: %s is a single frame but t has %zu times", where, name, nt), -1;
        double s = 0;
        long k = 0, slots = 0;
        for (size_t i = 0; i < L; i++) {
            s += g->sum.v[i];
            k += g->nsum.v[i];
            slots += g->cnt.v[i] < 0 ? 1 : g->cnt.v[i];
        }
        out[0] = k ? s / (double)k : NAN;
        counts[0] = (int)slots;
        return 0;
    }
    if (L != nt) return PERR(P, WC_EFORMAT, "%s: %s has %zu frames but t has %zu", where, name, L, nt), -1;
    for (size_t i = 0; i < nt; i++) {
        out[i] = g->nsum.v[i] ? g->sum.v[i] / g->nsum.v[i] : NAN;
        counts[i] = g->cnt.v[i] < 0 ? 1 : g->cnt.v[i];
    }
    return 0;
}

/* Value of a local-constant-or-arrayed field at frame i (after length checks). */
static inline double vf_at(const vfield *f, size_t i) { return f->bare ? f->v.v[0] : f->v.v[i]; }

static int vf_check(fparse *P, const vfield *f, const char *name, size_t nt, const char *where) {
    if (!f->present || f->bare) return 0;
    if (f->v.n != nt) return PERR(P, WC_EFORMAT, "%s: %s has %zu values but t has %zu", where, name, f->v.n, nt), -1;
    return 0;
}

static int sf_check(fparse *P, const sfield *f, const char *name, size_t nt, const char *where) {
    if (!f->present || f->bare) return 0;
    if (f->v.n != nt) return PERR(P, WC_EFORMAT, "%s: %s has %zu values but t has %zu", where, name, f->v.n, nt), -1;
    return 0;
}

static int lazyd_on(lazyd *a, size_t nframes, double def) {
    if (a->on) return 0;
    a->on = 1;
    a->d.n = 0;
    return dvec_fill(&a->d, def, nframes);
}

static int lazyb_on(lazyb *a, size_t nframes, unsigned char def) {
    if (a->on) return 0;
    a->on = 1;
    a->b.n = 0;
    return bvec_fill(&a->b, def, nframes);
}

/* Append the staged per-frame field (or defaults) to a worm's lazy array. */
static int push_vf(lazyd *a, const vfield *f, size_t F0, size_t nt, double def) {
    if (f->present) {
        if (lazyd_on(a, F0, def)) return -1;
        if (dvec_reserve(&a->d, a->d.n + nt)) return -1;
        for (size_t i = 0; i < nt; i++) a->d.v[a->d.n++] = vf_at(f, i);
        return 0;
    }
    return a->on ? dvec_fill(&a->d, def, nt) : 0;
}

/* The fields a record must have, and the lengths they must agree on. 1 or 0 (error set). */
static int check_fields(fparse *P, record *r, size_t nt, const char *where) {
    if (nt > INT32_MAX) return PERR(P, WC_EFORMAT, "%s: too many time points", where);
    for (size_t i = 1; i < nt; i++)
        if (!(r->t.v[i] > r->t.v[i - 1]))
            return PERR(P, WC_EFORMAT, "%s: t[%zu] = %.17g does not increase from t[%zu] = %.17g", where, i,
                        r->t.v[i], i - 1, r->t.v[i - 1]);
    if (r->x.present != r->y.present)
        return PERR(P, WC_EFORMAT, "%s: %s without %s", where, r->x.present ? "x" : "y", r->x.present ? "y" : "x");
    if (r->px.present != r->py.present)
        return PERR(P, WC_EFORMAT, "%s: %s without %s", where, r->px.present ? "px" : "py", r->px.present ? "py" : "px");
    if (r->ox.present != r->oy.present)
        return PERR(P, WC_EFORMAT, "%s: %s without %s", where, r->ox.present ? "ox" : "oy", r->ox.present ? "oy" : "ox");
    if (r->cx.present != r->cy.present)
        return PERR(P, WC_EFORMAT, "%s: %s without %s", where, r->cx.present ? "cx" : "cy", r->cx.present ? "cy" : "cx");
    if (!r->x.present && !r->px.present && !r->walk.present && !r->cx.present)
        return PERR(P, WC_EFORMAT, "%s: no \"x\" and \"y\"", where);
    if (vf_check(P, &r->ox, "ox", nt, where) || vf_check(P, &r->oy, "oy", nt, where) ||
        vf_check(P, &r->cx, "cx", nt, where) || vf_check(P, &r->cy, "cy", nt, where) ||
        sf_check(P, &r->head, "head", nt, where) || sf_check(P, &r->ventral, "ventral", nt, where))
        return 0;
    if (r->walk.present) {
        size_t L = r->walk.mx.n;
        if (r->walk.bare ? nt != 1 : L != nt)
            return PERR(P, WC_EFORMAT, "%s: walk has %zu entries but t has %zu", where, L, nt);
    }
    return 1;
}

/* x and y: frames laid out (a null frame on one side only becomes NaN frames on both). */
static int layout_midline(fparse *P, record *r, size_t nt, const char *where) {
    int *cx = malloc(nt * sizeof *cx), *cy = malloc(nt * sizeof *cy);
    unsigned char *nx = malloc(nt), *ny = malloc(nt);
    int ok = cx && cy && nx && ny;
    if (!ok) NOMEM(P);
    if (ok) ok = rag_layout(P, &r->x, "x", nt, r->t_bare, cx, nx, where) == 0 &&
                 rag_layout(P, &r->y, "y", nt, r->t_bare, cy, ny, where) == 0;
    int same = 1;
    for (size_t i = 0; ok && i < nt; i++) {
        if (nx[i] || ny[i]) {
            if (cx[i] != cy[i] || nx[i] != ny[i]) same = 0;
            r->fc.v[i] = cx[i] > cy[i] ? cx[i] : cy[i];
        } else if (cx[i] != cy[i]) {
            PERR(P, WC_EFORMAT, "%s: x has %d points but y has %d at t[%zu]", where, cx[i], cy[i], i);
            ok = 0;
        } else {
            r->fc.v[i] = cx[i];
        }
    }
    if (ok && !same) { /* a null frame on one side only: rebuild both with NaN frames */
        r->tmpx.n = r->tmpy.n = 0;
        size_t ox = 0, oy = 0;
        for (size_t i = 0; ok && i < nt; i++) {
            size_t k = (size_t)r->fc.v[i];
            if (nx[i] || ny[i]) {
                ok = dvec_fill(&r->tmpx, NAN, k) == 0 && dvec_fill(&r->tmpy, NAN, k) == 0;
            } else {
                ok = dvec_append(&r->tmpx, r->x.v.v + ox, k) == 0 && dvec_append(&r->tmpy, r->y.v.v + oy, k) == 0;
            }
            ox += (size_t)cx[i];
            oy += (size_t)cy[i];
            if (!ok) NOMEM(P);
        }
        if (ok) {
            dvec_swap(&r->tmpx, &r->x.v);
            dvec_swap(&r->tmpy, &r->y.v);
        }
    }
    free(cx);
    free(cy);
    free(nx);
    free(ny);
    if (!ok) return 0;
    int allzero = 1;
    for (size_t i = 0; i < nt && allzero; i++)
        if (r->fc.v[i] > 0) allzero = 0;
    if (allzero) return PERR(P, WC_EVALUE, "%s: x and y hold no points (empty arrays)", where);
    return 1;
}

/* No midline: positions from the centroid, else the perimeter's mean point; *src says which. */
static int positions_without_midline(fparse *P, record *r, size_t nt, const char *where, int *src) {
    r->x.v.n = r->y.v.n = 0;
    if (dvec_reserve(&r->x.v, nt) || dvec_reserve(&r->y.v, nt)) return NOMEM(P);
    if (r->cx.present) {
        *src = SRC_CENTROID;
        for (size_t i = 0; i < nt; i++) {
            r->x.v.v[i] = vf_at(&r->cx, i);
            r->y.v.v[i] = vf_at(&r->cy, i);
        }
    } else if (r->px.present) {
        *src = SRC_PERIM;
        int *ca = malloc(nt * sizeof *ca), *cb = malloc(nt * sizeof *cb);
        if (!ca || !cb) {
            free(ca);
            free(cb);
            return NOMEM(P);
        }
        int ok = perim_means(P, &r->px, "px", nt, r->t_bare, r->x.v.v, ca, where) == 0 &&
                 perim_means(P, &r->py, "py", nt, r->t_bare, r->y.v.v, cb, where) == 0;
        for (size_t i = 0; ok && i < nt; i++)
            if (ca[i] != cb[i]) {
                PERR(P, WC_EFORMAT, "%s: px has %d points but py has %d at t[%zu]", where, ca[i], cb[i], i);
                ok = 0;
            }
        free(ca);
        free(cb);
        if (!ok) return 0;
    } else {
        *src = SRC_PERIM;
        for (size_t i = 0; i < nt; i++) {
            r->x.v.v[i] = r->walk.mx.v[i];
            r->y.v.v[i] = r->walk.my.v[i];
        }
    }
    r->x.v.n = r->y.v.n = nt;
    for (size_t i = 0; i < nt; i++) r->fc.v[i] = 1;
    return 1;
}

/* A perimeter beside a midline: its x and y must still agree frame by frame. */
static int check_perimeter(fparse *P, record *r, size_t nt, const char *where) {
    int *ca = malloc(nt * sizeof *ca), *cb = malloc(nt * sizeof *cb);
    double *m = malloc(nt * sizeof *m);
    int ok = ca && cb && m;
    if (!ok) NOMEM(P);
    if (ok)
        ok = perim_means(P, &r->px, "px", nt, r->t_bare, m, ca, where) == 0 &&
             perim_means(P, &r->py, "py", nt, r->t_bare, m, cb, where) == 0;
    for (size_t i = 0; ok && i < nt; i++)
        if (ca[i] != cb[i]) {
            PERR(P, WC_EFORMAT, "%s: px has %d points but py has %d at t[%zu]", where, ca[i], cb[i], i);
            ok = 0;
        }
    free(ca);
    free(cb);
    free(m);
    if (!ok) return 0;
    return 1;
}

/* head "R": reverse that frame's points (and flip its ventral side: CW is counted from the
 * first point). */
/* "@wormcrawl": {"width": ...}: one width per midline point, frame by frame (a null or empty
 * frame: NaN widths). Laid out like x into r->width.v (r->fc's points per frame). */
static int layout_widths(fparse *P, record *r, size_t nt, const char *where) {
    rag *g = &r->width;
    if (g->cnt.n != nt)
        return PERR(P, WC_EFORMAT, "%s: @wormcrawl.width has %zu frames but t has %zu", where, g->cnt.n, nt);
    r->tmpx.n = 0;
    size_t off = 0;
    for (size_t i = 0; i < nt; i++) {
        int c = g->cnt.v[i], k = r->fc.v[i];
        size_t used = c < 0 ? 1 : (size_t)c;
        if (c <= 0 || !g->nested) {
            if (c > 0 && !g->nested)
                return PERR(P, WC_EFORMAT, "%s: @wormcrawl.width[%zu]: expected an array of widths", where, i);
            if (dvec_fill(&r->tmpx, NAN, (size_t)k)) return NOMEM(P);
        } else if (c != k) {
            return PERR(P, WC_EFORMAT, "%s: @wormcrawl.width has %d values but x has %d points at t[%zu]", where, c, k, i);
        } else if (dvec_append(&r->tmpx, g->v.v + off, (size_t)k)) {
            return NOMEM(P);
        }
        off += used;
    }
    dvec_swap(&r->tmpx, &g->v);
    return 1;
}

static int flip_heads(fparse *P, record *r, size_t nt) {
    if (r->ventral.present && r->ventral.bare && !r->head.bare) { /* flips frame by frame */
        unsigned char c = r->ventral.v.v[0];
        r->ventral.v.n = 0;
        if (bvec_fill(&r->ventral.v, c, nt)) return NOMEM(P);
        r->ventral.bare = 0;
    }
    size_t off = 0;
    for (size_t i = 0; i < nt; i++) {
        size_t k = (size_t)r->fc.v[i];
        int code = r->head.bare ? r->head.v.v[0] : r->head.v.v[i];
        if (code == HEAD_R) {
            for (size_t a = off, b = off + k; a + 1 < b; a++, b--) {
                double t = r->x.v.v[a];
                r->x.v.v[a] = r->x.v.v[b - 1];
                r->x.v.v[b - 1] = t;
                t = r->y.v.v[a];
                r->y.v.v[a] = r->y.v.v[b - 1];
                r->y.v.v[b - 1] = t;
                if (r->width.present) {
                    t = r->width.v.v[a];
                    r->width.v.v[a] = r->width.v.v[b - 1];
                    r->width.v.v[b - 1] = t;
                }
            }
        }
        off += k;
    }
    if (r->ventral.present) {
        for (size_t i = 0; i < r->ventral.v.n; i++) {
            int code = r->head.bare ? r->head.v.v[0] : r->head.v.v[i];
            unsigned char *vc = &r->ventral.v.v[i];
            if (code == HEAD_R) *vc = *vc == VEN_CW ? VEN_CCW : *vc == VEN_CCW ? VEN_CW : *vc;
        }
    }
    return 1;
}

/* An id of a worm left out for io_read_def.worm, kept (once, up to the buffer) for the message
 * listing the ids the file has. */
static void note_other_id(reader *R, const char *id) {
    char q[80];
    snprintf(q, sizeof q, "\"%.64s\"", id);
    if (strstr(R->other_ids, q)) return; /* seen */
    size_t len = strlen(R->other_ids), n = strlen(q);
    if (len + n + 8 >= sizeof R->other_ids) {
        if (!strstr(R->other_ids, "...")) snprintf(R->other_ids + len, sizeof R->other_ids - len, ", ...");
        return;
    }
    snprintf(R->other_ids + len, sizeof R->other_ids - len, "%s%s", len ? ", " : "", q);
    R->nother_ids++;
}

/* Append the record to its worm (created on first sight); src: where positions came from. */
static int append_to_worm(fparse *P, record *r, size_t nt, int src) {
    reader *R = P->R;
    wacc *w = worm_get(R, r->id);
    if (!w) return NOMEM(P);
    size_t F0 = w->t.n, P0 = w->x.n, np = r->x.v.n;
    int ok = 1;
    if (r->width.present && !w->wd_on) { /* the first widths of this worm: NaN for what came before */
        ok = dvec_fill(&w->wd, NAN, P0) == 0;
        w->wd_on = 1;
    }
    if (ok && w->wd_on)
        ok = r->width.present ? dvec_append(&w->wd, r->width.v.v, np) == 0 : dvec_fill(&w->wd, NAN, np) == 0;
    if (!ok) return NOMEM(P);
    if (F0 == 0) dvec_swap(&w->t, &r->t);
    else ok = dvec_append(&w->t, r->t.v, nt) == 0;
    if (ok) ok = ivec_append(&w->cnt, r->fc.v, nt) == 0;
    if (ok) {
        if (F0 == 0 && w->x.n == 0) {
            dvec_swap(&w->x, &r->x.v);
            dvec_swap(&w->y, &r->y.v);
        } else {
            ok = dvec_reserve_hint(&w->x, w->x.n + r->x.v.n, &R->hint) == 0 &&
                 dvec_reserve_hint(&w->y, w->y.n + r->y.v.n, &R->hint) == 0 &&
                 dvec_append(&w->x, r->x.v.v, r->x.v.n) == 0 && dvec_append(&w->y, r->y.v.v, r->y.v.n) == 0;
        }
    }
    if (ok) ok = push_vf(&w->ox, &r->ox, F0, nt, 0.0) == 0 && push_vf(&w->oy, &r->oy, F0, nt, 0.0) == 0;
    if (ok) ok = push_vf(&w->cx, &r->cx, F0, nt, NAN) == 0 && push_vf(&w->cy, &r->cy, F0, nt, NAN) == 0;
    if (ok && (src != SRC_XY || w->src.on)) {
        ok = lazyb_on(&w->src, F0, SRC_XY) == 0 && bvec_fill(&w->src.b, (unsigned char)src, nt) == 0;
    }
    sfield *sf[2] = {&r->head, &r->ventral};
    lazyb *lb[2] = {&w->head, &w->ventral};
    for (int k = 0; ok && k < 2; k++) {
        if (sf[k]->present) {
            ok = lazyb_on(lb[k], F0, 0) == 0 && bvec_reserve(&lb[k]->b, lb[k]->b.n + nt) == 0;
            for (size_t i = 0; ok && i < nt; i++) lb[k]->b.v[lb[k]->b.n++] = sf[k]->bare ? sf[k]->v.v[0] : sf[k]->v.v[i];
        } else if (lb[k]->on) {
            ok = bvec_fill(&lb[k]->b, 0, nt) == 0;
        }
    }
    if (!ok) return NOMEM(P);
    if (r->px.present || r->walk.present) w->has_perimeter = 1;
    if (r->ox.present) P->used_o = 1;
    if (r->cx.present) P->used_c = 1;
    if (src == SRC_PERIM) P->used_p = 1;
    return 1;
}

int wcon_finish_record(fparse *P) {
    record *r = &P->R->rec;
    char where[160];
    wcon_rec_place(P, where, sizeof where);
    P->nrec++;
    if (!r->has_id) return PERR(P, WC_EFORMAT, "%s: no \"id\"", where);
    if (!r->t_present) return PERR(P, WC_EFORMAT, "%s: no \"t\"", where);
    size_t nt = r->t.n;
    if (nt == 0) return PERR(P, WC_EFORMAT, "%s: t is empty", where);
    if (!check_fields(P, r, nt, where)) return 0;
    if (ivec_reserve(&r->fc, nt)) return NOMEM(P);
    r->fc.n = nt;
    int src = SRC_XY;
    if (r->x.present ? !layout_midline(P, r, nt, where) : !positions_without_midline(P, r, nt, where, &src)) return 0;
    if (r->px.present && r->x.present && !check_perimeter(P, r, nt, where)) return 0;
    if (r->width.present && (!r->x.present || !layout_widths(P, r, nt, where))) {
        if (!r->x.present) r->width.present = 0; /* no midline: nothing to give widths to */
        else return 0;
    }
    if (r->head.present && !flip_heads(P, r, nt)) return 0;
    const io_read_def *def = P->R->def;
    if (def && def->worm && strcmp(def->worm, r->id) != 0) { /* not wanted: remember its id */
        note_other_id(P->R, r->id);
        return 1;
    }
    return append_to_worm(P, r, nt, src);
}

/* ---- walk (pixel-walk perimeter) ------------------------------------------------------------ */

static int b64val(unsigned char c) {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+' || c == '-') return 62;
    if (c == '/' || c == '_') return 63;
    return -1;
}

/* Close one walk object: its mean pixel position (NaN for an empty walk). */
int wcon_walk_end(fparse *P) {
    walkfield *wk = &P->R->rec.walk;
    char where[160];
    wcon_rec_place(P, where, sizeof where);
    size_t idx = wk->mx.n;
    if (wk->npx < 3 || !wk->has_n)
        return PERR(P, WC_EFORMAT, "%s: walk[%zu] needs \"px\" (3 numbers) and \"n\"", where, idx);
    double mx = wk->px[0], my = wk->px[1]; /* n = 0: the start pixel alone */
    if (!(wk->n >= 0) || wk->n != floor(wk->n) || wk->n > 1e9)
        return PERR(P, WC_EFORMAT, "%s: walk[%zu].n is not a step count", where, idx);
    size_t n = (size_t)wk->n;
    if (n > 0) {
        if (!wk->b64) return PERR(P, WC_EFORMAT, "%s: walk[%zu] has no \"4\" steps", where, idx);
        size_t len = strlen(wk->b64), nbytes = 0;
        unsigned char *bytes = malloc(len * 3 / 4 + 3);
        if (!bytes) return NOMEM(P);
        unsigned acc = 0;
        int bits = 0;
        for (size_t i = 0; i < len; i++) {
            unsigned char c = (unsigned char)wk->b64[i];
            if (c == '=') break;
            int v = b64val(c);
            if (v < 0) {
                free(bytes);
                return PERR(P, WC_EFORMAT, "%s: walk[%zu].4 is not base64", where, idx);
            }
            acc = (acc << 6) | (unsigned)v;
            bits += 6;
            if (bits >= 8) {
                bits -= 8;
                bytes[nbytes++] = (unsigned char)((acc >> bits) & 0xFF);
            }
        }
        if (n > 4 * nbytes) {
            free(bytes);
            return PERR(P, WC_EFORMAT, "%s: walk[%zu] declares %zu steps but holds %zu", where, idx, n, 4 * nbytes);
        }
        /* n steps visit n+1 pixels: the start and the pixel after each step; the step back to
         * the start is implicit (the spec's square: "Mg" = -y, -x, +y gives its 4 corners). */
        double gx = 0, gy = 0, sx = 0, sy = 0;
        for (size_t i = 0; i < n; i++) {
            int step = (bytes[i >> 2] >> (2 * (i & 3))) & 3;
            if (step == 0) gx -= 1;
            else if (step == 1) gx += 1;
            else if (step == 2) gy -= 1;
            else gy += 1;
            sx += gx;
            sy += gy;
        }
        free(bytes);
        mx = wk->px[0] + wk->px[2] * sx / (double)(n + 1);
        my = wk->px[1] + wk->px[2] * sy / (double)(n + 1);
    }
    free(wk->b64);
    wk->b64 = NULL;
    if (dvec_push(&wk->mx, mx) || dvec_push(&wk->my, my)) return NOMEM(P);
    return 1;
}

