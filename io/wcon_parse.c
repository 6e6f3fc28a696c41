/* wcon_parse.c — the WCON reader's event layer (layers: io/wcon_read.c): JSON events, from yajl's
 * callback parser or the simdjson fast path (wcon_fast_priv.h), walk the WCON structure on a small
 * stack of frames (top level, units, files, data records and their fields) and stage each record's
 * fields for wcon_record.c; the metadata object is re-serialised for metadata_json. Also the two
 * parsers' drivers over a source (parse_yajl, parse_fast). */
#define _XOPEN_SOURCE 700
#include "io/wcon_priv.h"

const char *const wcon_unit_keys[UK_N] = {"t", "x", "y", "ox", "oy", "cx", "cy", "px", "py"};
const char *const wcon_rec_keys[RK_WIDTH + 1] = {"",   "id", "t",  "x",  "y",    "px",      "py",  "ox",
                                                 "oy", "cx", "cy", "head", "ventral", "walk", "ptail",
                                                 "@wormcrawl", "@wormcrawl.width"};

/* ---- metadata capture ------------------------------------------------------------------------ */

static int meta_ok(fparse *P, yajl_gen_status s) {
    if (s == yajl_gen_status_ok) return 1;
    return PERR(P, WC_EFORMAT, "metadata: cannot be re-serialised (nested too deeply?)");
}

static int meta_done(fparse *P) {
    const unsigned char *buf;
    size_t len;
    if (yajl_gen_get_buf(P->meta, &buf, &len) != yajl_gen_status_ok) return meta_ok(P, yajl_gen_generation_complete);
    char *s = malloc(len + 1);
    if (!s) return NOMEM(P);
    memcpy(s, buf, len);
    s[len] = 0;
    free(P->R->metadata_json);
    P->R->metadata_json = s;
    P->R->have_meta = 1;
    yajl_gen_free(P->meta);
    P->meta = NULL;
    return 1;
}

/* ---- callbacks -------------------------------------------------------------------------------- */

static rag *rag_for(record *r, int key);

static int push_frame(fparse *P, int kind, int key) {
    if (P->depth >= MAX_STACK) return PERR(P, WC_EFORMAT, "nesting too deep");
    P->st[P->depth].kind = kind;
    P->st[P->depth].key = key;
    P->st[P->depth].idx = 0;
    P->depth++;
    P->hot = NULL;
    if (kind == K_RAG_IN) {
        rag *g = rag_for(&P->R->rec, key);
        if (g->keep) P->hot = &g->v;
    }
    return 1;
}

static int skip_value(fparse *P, int vt) {
    if (vt == V_MAP || vt == V_ARR) P->skip = 1;
    return 1;
}

static const char *vt_name(int vt) {
    switch (vt) {
    case V_NULL: return "null";
    case V_BOOL: return "a boolean";
    case V_NUM: return "a number";
    case V_STR: return "a string";
    case V_MAP: return "an object";
    default: return "an array";
    }
}

static rag *rag_for(record *r, int key) {
    switch (key) {
    case RK_X: return &r->x;
    case RK_Y: return &r->y;
    case RK_PX: return &r->px;
    case RK_WIDTH: return &r->width;
    default: return &r->py;
    }
}

static vfield *vf_for(record *r, int key) {
    switch (key) {
    case RK_OX: return &r->ox;
    case RK_OY: return &r->oy;
    case RK_CX: return &r->cx;
    default: return &r->cy;
    }
}

static int num_or_err(fparse *P, const char *s, size_t n, double *v, const char *field) {
    int rc = json_number(s, n, v);
    if (rc == 0) return 1;
    if (rc == -2) return NOMEM(P);
    char where[160], num[48];
    wcon_copy_text(num, sizeof num, s, n);
    return PERR(P, WC_EVALUE, "%s: %s: number %s is out of range", wcon_rec_place(P, where, sizeof where), field, num);
}

/* Store one number (or NaN for null) into a rag from inside its outer or inner array. */
static inline int rag_value(fparse *P, rag *g, double v, int inner) {
    if (g->keep) {
        if (dvec_push(&g->v, v)) return NOMEM(P);
        if (!inner && ivec_push(&g->cnt, v == v ? 1 : -1)) return NOMEM(P);
    } else if (inner) {
        if (v == v) {
            g->cur_sum += v;
            g->cur_n++;
        }
    } else {
        if (dvec_push(&g->sum, v == v ? v : 0) || ivec_push(&g->nsum, v == v) || ivec_push(&g->cnt, v == v ? 1 : -1))
            return NOMEM(P);
    }
    return 1;
}

static int type_err(fparse *P, const char *field, int vt, const char *want) {
    char where[160];
    return PERR(P, WC_EFORMAT, "%s: %s: expected %s, found %s", wcon_rec_place(P, where, sizeof where), field, want, vt_name(vt));
}

static int rec_value(fparse *P, sframe *fr, int vt, const char *s, size_t n) {
    record *r = &P->R->rec;
    double v;
    switch (fr->key) {
    case RK_ID:
        if (vt == V_STR || vt == V_NUM) {
            if (n >= sizeof r->id) {
                char where[160];
                return PERR(P, WC_EFORMAT, "%s: id is longer than %zu bytes", wcon_rec_place(P, where, sizeof where), sizeof r->id - 1);
            }
            wcon_copy_text(r->id, sizeof r->id, s, n);
            r->has_id = 1;
            return 1;
        }
        return type_err(P, "id", vt, "a string");
    case RK_T:
        r->t_present = 1;
        if (vt == V_NUM) {
            if (!num_or_err(P, s, n, &v, "t")) return 0;
            r->t_bare = 1;
            return dvec_push(&r->t, v) ? NOMEM(P) : 1;
        }
        if (vt == V_ARR) return push_frame(P, K_T_ARR, RK_T);
        return type_err(P, "t", vt, "an array of numbers");
    case RK_X: case RK_Y: case RK_PX: case RK_PY: {
        rag *g = rag_for(r, fr->key);
        const char *name = wcon_rec_keys[fr->key];
        if (vt == V_NULL && (fr->key == RK_PX || fr->key == RK_PY)) return 1;
        g->present = 1;
        if (vt == V_NUM) {
            if (!num_or_err(P, s, n, &v, name)) return 0;
            g->bare = 1;
            return rag_value(P, g, v, 0);
        }
        if (vt == V_ARR) return push_frame(P, K_RAG_OUT, fr->key);
        return type_err(P, name, vt, "an array of numbers or of arrays of numbers");
    }
    case RK_OX: case RK_OY: case RK_CX: case RK_CY: {
        vfield *f = vf_for(r, fr->key);
        const char *name = wcon_rec_keys[fr->key];
        if (vt == V_NULL) return 1;
        f->present = 1;
        if (vt == V_NUM) {
            if (!num_or_err(P, s, n, &v, name)) return 0;
            f->bare = 1;
            return dvec_push(&f->v, v) ? NOMEM(P) : 1;
        }
        if (vt == V_ARR) return push_frame(P, K_VEC, fr->key);
        return type_err(P, name, vt, "an array of numbers");
    }
    case RK_HEAD: case RK_VENTRAL: {
        sfield *f = fr->key == RK_HEAD ? &r->head : &r->ventral;
        const char *name = wcon_rec_keys[fr->key];
        if (vt == V_NULL) return 1;
        f->present = 1;
        if (vt == V_STR) {
            int c = fr->key == RK_HEAD ? wcon_head_code(s, n) : wcon_ventral_code(s, n);
            if (c < 0) {
                char where[160], val[32];
                wcon_copy_text(val, sizeof val, s, n);
                return PERR(P, WC_EFORMAT, "%s: %s \"%s\" is not %s", wcon_rec_place(P, where, sizeof where), name, val,
                            fr->key == RK_HEAD ? "\"L\", \"R\" or \"?\"" : "\"CW\", \"CCW\" or \"?\"");
            }
            f->bare = 1;
            return bvec_push(&f->v, (unsigned char)c) ? NOMEM(P) : 1;
        }
        if (vt == V_ARR) return push_frame(P, K_STR_ARR, fr->key);
        return type_err(P, name, vt, "a string or an array of strings");
    }
    case RK_WALK:
        if (vt == V_NULL) return 1;
        r->walk.present = 1;
        if (vt == V_MAP) {
            r->walk.bare = 1;
            r->walk.npx = r->walk.has_n = r->walk.has_4 = 0;
            return push_frame(P, K_WALK, WK_OTHER);
        }
        if (vt == V_ARR) return push_frame(P, K_WALK_ARR, RK_WALK);
        return type_err(P, "walk", vt, "an object or an array of objects");
    case RK_WORMCRAWL: /* our writer's custom object: its widths are read, the rest skipped */
        if (vt == V_MAP) return push_frame(P, K_WORMCRAWL, RK_OTHER);
        return skip_value(P, vt);
    default:
        return skip_value(P, vt);
    }
}

/* A value at the top level: the one object. */
static int top_level(fparse *P, int vt) {
    if (P->finished_top) return PERR(P, WC_EFORMAT, "text after the top-level object");
    if (vt != V_MAP) return PERR(P, WC_EFORMAT, "top level is %s, not a JSON object", vt_name(vt));
    P->started = 1;
    return push_frame(P, K_TOP, TK_OTHER);
}

/* The value of a top-level key: units, metadata, data, files (anything else is skipped). */
static int top_value(fparse *P, sframe *fr, int vt) {
    reader *R = P->R;
    record *r = &R->rec;
    switch (fr->key) {
    case TK_UNITS:
        if (vt != V_MAP) return PERR(P, WC_EFORMAT, "units: expected an object, found %s", vt_name(vt));
        /* a second units object would silently replace the first (as a duplicate in data is) */
        if (P->saw_units) return PERR(P, WC_EFORMAT, "duplicate top-level key \"units\"");
        P->saw_units = 1;
        return push_frame(P, K_UNITS, UK_N);
    case TK_META:
        if (vt == V_NULL) return 1;
        if (vt != V_MAP) return PERR(P, WC_EFORMAT, "metadata: expected an object, found %s", vt_name(vt));
        if (R->have_meta) return skip_value(P, vt);
        P->meta = yajl_gen_alloc(NULL);
        if (!P->meta) return NOMEM(P);
        P->meta_depth = 1;
        P->meta_strain_key = 0;
        return meta_ok(P, yajl_gen_map_open(P->meta));
    case TK_DATA:
        P->saw_data = 1;
        if (vt == V_MAP) {
            P->data_array = 0;
            P->rec_index = 0;
            wcon_record_reset(r);
            return push_frame(P, K_REC, RK_OTHER);
        }
        if (vt == V_ARR) {
            P->data_array = 1;
            return push_frame(P, K_DATA_ARR, 0);
        }
        return PERR(P, WC_EFORMAT, "data: expected a record or an array of records, found %s", vt_name(vt));
    case TK_FILES:
        if (vt == V_NULL) return 1;
        if (vt != V_MAP) return PERR(P, WC_EFORMAT, "files: expected an object, found %s", vt_name(vt));
        return push_frame(P, K_FILES, FK_OTHER);
    default:
        return skip_value(P, vt);
    }
}

/* units.KEY: a unit string, parsed when the file ends. */
static int units_value(fparse *P, sframe *fr, int vt, const char *s, size_t n) {
    if (fr->key == UK_N) return skip_value(P, vt);
    if (vt != V_STR)
        return PERR(P, WC_EFORMAT, "units.%s: expected a string, found %s", wcon_unit_keys[fr->key], vt_name(vt));
    free(P->units[fr->key]);
    P->units[fr->key] = malloc(n + 1);
    if (!P->units[fr->key]) return NOMEM(P);
    memcpy(P->units[fr->key], s, n);
    P->units[fr->key][n] = 0;
    return 1;
}

/* files.current / next / prev: a name, or (next, prev) a list of names. */
static int files_value(fparse *P, sframe *fr, int vt, const char *s, size_t n) {
    int key = fr->key;
    size_t idx = fr->idx++;
    if (fr->kind == K_FILES && key == FK_OTHER) return skip_value(P, vt);
    const char *kname = key == FK_CURRENT ? "current" : key == FK_NEXT ? "next" : "prev";
    if (vt == V_NULL) return 1;
    if (fr->kind == K_FILES && vt == V_ARR && key != FK_CURRENT) return push_frame(P, K_FILES_LIST, key);
    if (vt != V_STR) {
        if (fr->kind == K_FILES_LIST)
            return PERR(P, WC_EFORMAT, "files.%s[%zu]: expected a file name, found %s", kname, idx, vt_name(vt));
        return PERR(P, WC_EFORMAT, "files.%s: expected a file name, found %s", kname, vt_name(vt));
    }
    char *name = malloc(n + 1);
    if (!name) return NOMEM(P);
    memcpy(name, s, n);
    name[n] = 0;
    if (key == FK_CURRENT) {
        free(P->cur_name);
        P->cur_name = name;
        return 1;
    }
    if (svec_push(key == FK_NEXT ? &P->next : &P->prev, name)) {
        free(name);
        return NOMEM(P);
    }
    return 1;
}

/* An element of t, x / y / px / py (outer or inner array), ox / oy / cx / cy, head / ventral. */
static int array_value(fparse *P, sframe *fr, int vt, const char *s, size_t n) {
    record *r = &P->R->rec;
    char field[96];
    double v;
    switch (fr->kind) {
    case K_T_ARR: {
        size_t i = fr->idx++;
        if (vt == V_NUM && json_number(s, n, &v) == 0) return dvec_push(&r->t, v) ? NOMEM(P) : 1;
        snprintf(field, sizeof field, "t[%zu]", i);
        if (vt == V_NUM) return num_or_err(P, s, n, &v, field);
        if (vt == V_NULL) {
            char where[160];
            return PERR(P, WC_EFORMAT, "%s: %s is null (times must be numbers)", wcon_rec_place(P, where, sizeof where), field);
        }
        return type_err(P, field, vt, "a number");
    }
    case K_RAG_OUT: {
        rag *g = rag_for(r, fr->key);
        size_t i = fr->idx++;
        if (vt == V_NUM) {
            if (!num_or_err(P, s, n, &v, wcon_rec_keys[fr->key])) return 0;
            return rag_value(P, g, v, 0);
        }
        if (vt == V_NULL) return rag_value(P, g, NAN, 0);
        if (vt == V_ARR) {
            g->nested = 1;
            g->cur_sum = 0;
            g->cur_n = 0;
            return push_frame(P, K_RAG_IN, fr->key);
        }
        snprintf(field, sizeof field, "%s[%zu]", wcon_rec_keys[fr->key], i);
        return type_err(P, field, vt, "a number, null or an array of numbers");
    }
    case K_RAG_IN: {
        rag *g = rag_for(r, fr->key);
        size_t j = fr->idx++;
        if (vt == V_NUM) {
            if (g->keep) { /* the hot path: one coordinate */
                if (json_number(s, n, &v) != 0) return num_or_err(P, s, n, &v, wcon_rec_keys[fr->key]);
                if (g->v.n == g->v.cap && dvec_reserve_hint(&g->v, g->v.n + 1, &P->R->hint)) return NOMEM(P);
                g->v.v[g->v.n++] = v;
                return 1;
            }
            if (!num_or_err(P, s, n, &v, wcon_rec_keys[fr->key])) return 0;
            return rag_value(P, g, v, 1);
        }
        if (vt == V_NULL) return rag_value(P, g, NAN, 1);
        snprintf(field, sizeof field, "%s[%zu][%zu]", wcon_rec_keys[fr->key], P->st[P->depth - 2].idx - 1, j);
        if (vt == V_ARR) {
            char where[160];
            return PERR(P, WC_EFORMAT, "%s: %s: arrays nested too deeply", wcon_rec_place(P, where, sizeof where), field);
        }
        return type_err(P, field, vt, "a number or null");
    }
    case K_VEC: {
        vfield *f = vf_for(r, fr->key);
        size_t i = fr->idx++;
        if (vt == V_NUM && json_number(s, n, &v) == 0) return dvec_push(&f->v, v) ? NOMEM(P) : 1;
        if (vt == V_NULL) return dvec_push(&f->v, NAN) ? NOMEM(P) : 1;
        snprintf(field, sizeof field, "%s[%zu]", wcon_rec_keys[fr->key], i);
        if (vt == V_NUM) return num_or_err(P, s, n, &v, field);
        return type_err(P, field, vt, "a number or null");
    }
    case K_STR_ARR: {
        sfield *f = fr->key == RK_HEAD ? &r->head : &r->ventral;
        size_t i = fr->idx++;
        snprintf(field, sizeof field, "%s[%zu]", wcon_rec_keys[fr->key], i);
        if (vt == V_NULL) return bvec_push(&f->v, fr->key == RK_HEAD ? HEAD_UNK : VEN_UNK) ? NOMEM(P) : 1;
        if (vt != V_STR) return type_err(P, field, vt, "a string");
        int c = fr->key == RK_HEAD ? wcon_head_code(s, n) : wcon_ventral_code(s, n);
        if (c < 0) {
            char where[160], val[32];
            wcon_copy_text(val, sizeof val, s, n);
            return PERR(P, WC_EFORMAT, "%s: %s \"%s\" is not %s", wcon_rec_place(P, where, sizeof where), field, val,
                        fr->key == RK_HEAD ? "\"L\", \"R\" or \"?\"" : "\"CW\", \"CCW\" or \"?\"");
        }
        return bvec_push(&f->v, (unsigned char)c) ? NOMEM(P) : 1;
    }
    }
    return 1;
}

/* walk: an array of walk objects, one walk object, or its px / n arrays. */
static int walk_value(fparse *P, sframe *fr, int vt, const char *s, size_t n) {
    record *r = &P->R->rec;
    char field[96];
    double v;
    switch (fr->kind) {
    case K_WALK_ARR: {
        size_t i = fr->idx++;
        if (vt == V_NULL)
            return dvec_push(&r->walk.mx, NAN) || dvec_push(&r->walk.my, NAN) ? NOMEM(P) : 1;
        if (vt == V_MAP) {
            r->walk.npx = r->walk.has_n = r->walk.has_4 = 0;
            return push_frame(P, K_WALK, WK_OTHER);
        }
        snprintf(field, sizeof field, "walk[%zu]", i);
        return type_err(P, field, vt, "an object");
    }
    case K_WALK: {
        walkfield *wk = &r->walk;
        snprintf(field, sizeof field, "walk[%zu]", wk->mx.n);
        switch (fr->key) {
        case WK_PX:
            if (vt == V_ARR) return push_frame(P, K_WALK_PX, 0);
            return type_err(P, field, vt, "\"px\" as an array of 3 numbers");
        case WK_N:
            if (vt == V_NUM) {
                if (!num_or_err(P, s, n, &wk->n, field)) return 0;
                wk->has_n = 1;
                return 1;
            }
            if (vt == V_ARR) return push_frame(P, K_WALK_N, 0);
            return type_err(P, field, vt, "\"n\" as a number or 2 numbers");
        case WK_4:
            if (vt != V_STR) return type_err(P, field, vt, "\"4\" as a base64 string");
            free(wk->b64);
            wk->b64 = malloc(n + 1);
            if (!wk->b64) return NOMEM(P);
            memcpy(wk->b64, s, n);
            wk->b64[n] = 0;
            wk->has_4 = 1;
            return 1;
        default:
            return skip_value(P, vt);
        }
    }
    case K_WALK_PX:
    case K_WALK_N: {
        walkfield *wk = &r->walk;
        size_t i = fr->idx++;
        snprintf(field, sizeof field, "walk[%zu].%s[%zu]", wk->mx.n, fr->kind == K_WALK_PX ? "px" : "n", i);
        if (vt != V_NUM) return type_err(P, field, vt, "a number");
        if (!num_or_err(P, s, n, &v, field)) return 0;
        if (fr->kind == K_WALK_PX) {
            if (i < 3) wk->px[i] = v;
            wk->npx = (int)(i + 1);
        } else if (i == 0) {
            wk->n = v;
            wk->has_n = 1;
        }
        return 1;
    }
    }
    return 1;
}

static int on_value(fparse *P, int vt, const char *s, size_t n) {
    if (P->depth == 0) return top_level(P, vt);
    sframe *fr = &P->st[P->depth - 1];
    switch (fr->kind) {
    case K_TOP: return top_value(P, fr, vt);
    case K_UNITS: return units_value(P, fr, vt, s, n);
    case K_FILES:
    case K_FILES_LIST: return files_value(P, fr, vt, s, n);
    case K_DATA_ARR:
        if (vt != V_MAP) return PERR(P, WC_EFORMAT, "data[%zu]: expected a record object, found %s", fr->idx, vt_name(vt));
        P->rec_index = fr->idx++;
        wcon_record_reset(&P->R->rec);
        return push_frame(P, K_REC, RK_OTHER);
    case K_REC: return rec_value(P, fr, vt, s, n);
    case K_WORMCRAWL:
        if (fr->key == RK_WIDTH) {
            rag *g = &P->R->rec.width;
            if (g->present) {
                char where[160];
                return PERR(P, WC_EFORMAT, "%s: duplicate key \"@wormcrawl.width\"", wcon_rec_place(P, where, sizeof where));
            }
            if (vt == V_NULL) return 1;
            if (vt != V_ARR) return type_err(P, wcon_rec_keys[RK_WIDTH], vt, "an array of arrays of numbers");
            g->present = 1;
            return push_frame(P, K_RAG_OUT, RK_WIDTH);
        }
        return skip_value(P, vt);
    case K_T_ARR:
    case K_RAG_OUT:
    case K_RAG_IN:
    case K_VEC:
    case K_STR_ARR: return array_value(P, fr, vt, s, n);
    default: return walk_value(P, fr, vt, s, n);
    }
}

static int on_key(fparse *P, const char *k, size_t n) {
    sframe *fr = &P->st[P->depth - 1];
#define KEYIS(lit) (n == sizeof(lit) - 1 && memcmp(k, lit, n) == 0)
    switch (fr->kind) {
    case K_TOP:
        fr->key = KEYIS("units") ? TK_UNITS : KEYIS("metadata") ? TK_META : KEYIS("data") ? TK_DATA
                : KEYIS("files") ? TK_FILES : TK_OTHER;
        return 1;
    case K_UNITS:
        fr->key = UK_N;
        for (int i = 0; i < UK_N; i++)
            if (strlen(wcon_unit_keys[i]) == n && memcmp(wcon_unit_keys[i], k, n) == 0) fr->key = i;
        return 1;
    case K_FILES:
        fr->key = KEYIS("current") || KEYIS("this") ? FK_CURRENT : KEYIS("next") ? FK_NEXT
                : KEYIS("prev") ? FK_PREV : FK_OTHER;
        return 1;
    case K_REC: {
        int key = RK_OTHER;
        if (n > 0 && k[0] != '@') {
            for (int i = 1; i <= RK_PTAIL; i++)
                if (strlen(wcon_rec_keys[i]) == n && memcmp(wcon_rec_keys[i], k, n) == 0) key = i;
        }
        if (key != RK_OTHER) {
            record *r = &P->R->rec;
            if (r->seen & (1u << key)) {
                char where[160];
                return PERR(P, WC_EFORMAT, "%s: duplicate key \"%s\"", wcon_rec_place(P, where, sizeof where), wcon_rec_keys[key]);
            }
            r->seen |= 1u << key;
        }
        if (key == RK_OTHER && KEYIS("@wormcrawl")) key = RK_WORMCRAWL;
        fr->key = key == RK_PTAIL ? RK_OTHER : key;
        return 1;
    }
    case K_WORMCRAWL:
        fr->key = KEYIS("width") ? RK_WIDTH : RK_OTHER;
        return 1;
    case K_WALK:
        fr->key = KEYIS("px") ? WK_PX : KEYIS("n") ? WK_N : KEYIS("4") ? WK_4 : WK_OTHER;
        return 1;
    default:
        return 1;
    }
#undef KEYIS
}

static int on_end(fparse *P) {
    if (P->depth <= 0) return 1;
    sframe fr = P->st[--P->depth];
    P->hot = NULL;
    record *r = &P->R->rec;
    switch (fr.kind) {
    case K_TOP:
        P->finished_top = 1;
        return 1;
    case K_REC:
        return wcon_finish_record(P);
    case K_RAG_IN: {
        rag *g = rag_for(r, fr.key);
        if (fr.idx > INT32_MAX) return PERR(P, WC_EFORMAT, "too many points in one frame");
        if (ivec_push(&g->cnt, (int)fr.idx)) return NOMEM(P);
        if (!g->keep && (dvec_push(&g->sum, g->cur_sum) || ivec_push(&g->nsum, g->cur_n))) return NOMEM(P);
        return 1;
    }
    case K_WALK:
        return wcon_walk_end(P);
    default:
        return 1;
    }
}

static int cb_null(void *c) {
    fparse *P = c;
    if (P->skip) return 1;
    if (P->meta_depth) return meta_ok(P, yajl_gen_null(P->meta));
    return on_value(P, V_NULL, NULL, 0);
}

static int cb_bool(void *c, int b) {
    fparse *P = c;
    if (P->skip) return 1;
    if (P->meta_depth) return meta_ok(P, yajl_gen_bool(P->meta, b));
    return on_value(P, V_BOOL, NULL, 0);
}

static int cb_number(void *c, const char *s, size_t n) {
    fparse *P = c;
    dvec *h = P->hot; /* the hot lane: a coordinate of an x or y frame (nothing is skipped there) */
    double v;
    if (h && json_number(s, n, &v) == 0) {
        P->st[P->depth - 1].idx++;
        if (h->n == h->cap && dvec_reserve_hint(h, h->n + 1, &P->R->hint)) return NOMEM(P);
        h->v[h->n++] = v;
        return 1;
    }
    if (P->skip) return 1;
    if (P->meta_depth) return meta_ok(P, yajl_gen_number(P->meta, s, n));
    return on_value(P, V_NUM, s, n);
}

static int cb_string(void *c, const unsigned char *s, size_t n) {
    fparse *P = c;
    if (P->skip) return 1;
    if (P->meta_depth) {
        if (P->meta_depth == 1 && P->meta_strain_key) wcon_copy_text(P->R->strain, sizeof P->R->strain, (const char *)s, n);
        return meta_ok(P, yajl_gen_string(P->meta, s, n));
    }
    return on_value(P, V_STR, (const char *)s, n);
}

static int cb_start_map(void *c) {
    fparse *P = c;
    if (P->skip) {
        P->skip++;
        return 1;
    }
    if (P->meta_depth) {
        P->meta_depth++;
        return meta_ok(P, yajl_gen_map_open(P->meta));
    }
    return on_value(P, V_MAP, NULL, 0);
}

static int cb_map_key(void *c, const unsigned char *k, size_t n) {
    fparse *P = c;
    if (P->skip) return 1;
    if (P->meta_depth) {
        if (P->meta_depth == 1) P->meta_strain_key = n == 6 && memcmp(k, "strain", 6) == 0;
        return meta_ok(P, yajl_gen_string(P->meta, k, n));
    }
    return on_key(P, (const char *)k, n);
}

static int cb_end_map(void *c) {
    fparse *P = c;
    if (P->skip) {
        P->skip--;
        return 1;
    }
    if (P->meta_depth) {
        if (!meta_ok(P, yajl_gen_map_close(P->meta))) return 0;
        if (--P->meta_depth == 0) return meta_done(P);
        return 1;
    }
    return on_end(P);
}

static int cb_start_array(void *c) {
    fparse *P = c;
    if (P->skip) {
        P->skip++;
        return 1;
    }
    if (P->meta_depth) {
        P->meta_depth++;
        return meta_ok(P, yajl_gen_array_open(P->meta));
    }
    return on_value(P, V_ARR, NULL, 0);
}

static int cb_end_array(void *c) {
    fparse *P = c;
    if (P->skip) {
        P->skip--;
        return 1;
    }
    if (P->meta_depth) {
        P->meta_depth--;
        return meta_ok(P, yajl_gen_array_close(P->meta));
    }
    return on_end(P);
}

static const yajl_callbacks wcon_callbacks = {
    cb_null, cb_bool, NULL, NULL, cb_number, cb_string,
    cb_start_map, cb_map_key, cb_end_map, cb_start_array, cb_end_array,
};

/* The fast path's number event: its value (when it has one) is used where cb_number would
 * convert the text itself with json_number (a skeleton point; both round correctly, so the
 * doubles are the same), the text everywhere else. */
static int cb_number_value(void *c, const char *s, size_t n, const double *value) {
    fparse *P = c;
    dvec *h = P->hot; /* set only inside a frame array of x or y, where nothing is skipped */
    if (value && h) {
        P->st[P->depth - 1].idx++;
        if (h->n == h->cap && dvec_reserve_hint(h, h->n + 1, &P->R->hint)) return NOMEM(P);
        h->v[h->n++] = *value;
        return 1;
    }
    return cb_number(c, s, n);
}

/* The bulk lane: the points of a frame array of x or y, k at a time. */
static int cb_want_numbers(void *c) { return ((fparse *)c)->hot != NULL; }

static int cb_numbers(void *c, const double *v, size_t k) {
    fparse *P = c;
    P->st[P->depth - 1].idx += k;
    if (dvec_reserve_hint(P->hot, P->hot->n + k, &P->R->hint)) return NOMEM(P);
    return dvec_append(P->hot, v, k) ? NOMEM(P) : 1;
}

static const wcon_fast_events wcon_fast_callbacks = {
    cb_null,      cb_bool,        cb_number_value, cb_string,       cb_start_map,   cb_map_key,
    cb_end_map,   cb_start_array, cb_end_array,    cb_want_numbers, cb_numbers,
};

/* ---- streaming a source ----------------------------------------------------------------------- */

static long src_read(source *s, char *out, size_t n) {
    if (s->f) {
        size_t k = fread(out, 1, n, s->f);
        if (k < n && ferror(s->f)) return -1;
        return (long)k;
    }
    if (s->z) {
        zip_int64_t k = zip_fread(s->z, out, n);
        return k < 0 ? -1 : (long)k;
    }
    size_t k = s->len - s->pos < n ? s->len - s->pos : n;
    memcpy(out, s->buf + s->pos, k);
    s->pos += k;
    return (long)k;
}

void wcon_fparse_free(fparse *P) {
    if (P->meta) yajl_gen_free(P->meta);
    for (int k = 0; k < UK_N; k++) free(P->units[k]);
    free(P->cur_name);
    for (size_t i = 0; i < P->next.n; i++) free(P->next.v[i]);
    for (size_t i = 0; i < P->prev.n; i++) free(P->prev.v[i]);
    svec_free(&P->next);
    svec_free(&P->prev);
}

static size_t count_nl(const char *b, size_t n) {
    size_t c = 0;
    const char *e = b + n;
    while (b < e && (b = memchr(b, '\n', (size_t)(e - b))) != NULL) {
        c++;
        b++;
    }
    return c;
}

/* A yajl syntax error: "line L, byte B" (B is the 1-based position of the offending byte). */
static void syntax_err(fparse *P, yajl_handle h, const unsigned char *chunk, size_t chunklen, unsigned long long before,
                       size_t lines_before, size_t off, int at_eof) {
    unsigned char *msg = yajl_get_error(h, 0, chunk, chunklen);
    char text[160] = "syntax error";
    if (msg) {
        wcon_copy_text(text, sizeof text, (const char *)msg, strlen((const char *)msg));
        size_t L = strlen(text);
        while (L && (text[L - 1] == '\n' || text[L - 1] == ' ' || text[L - 1] == '.')) text[--L] = 0;
        yajl_free_error(h, msg);
    }
    size_t line = lines_before + (chunk ? count_nl((const char *)chunk, off) : 0) + 1;
    PERR(P, WC_EFORMAT, "line %zu, byte %llu: JSON %s%s", line, before + off, text, at_eof ? " (file truncated?)" : "");
}

static long src_read_cb(void *s, char *out, size_t n) { return src_read(s, out, n); }

/* The fast path over one source: 1 when it parsed it, 0 when everything must be read again
 * with yajl (R->fast_failed set, and R->rc so that no further file is read). */
static int parse_fast(reader *R, fparse *P, const char *name, source *src) {
    wcon_fast_input in = {src->size, src_read_cb, src};
    if (R->fast(&in, &wcon_fast_callbacks, P) == WCON_FAST_OK && !R->rc) return 1;
    R->fast_failed = 1;
    if (!R->rc) wcon_set_err(R, WC_EFORMAT, name, "fast path declined");
    return 0;
}

/* yajl over one source: 1 when it parsed it, 0 on an error (set in R). */
static int parse_yajl(reader *R, fparse *P, const char *name, source *src) {
    char *buf = malloc(WCON_CHUNK);
    yajl_handle h = yajl_alloc(&wcon_callbacks, NULL, P);
    if (!buf || !h) {
        free(buf);
        if (h) yajl_free(h);
        wcon_set_err(R, WC_ENOMEM, name, "out of memory");
        return 0;
    }
    unsigned long long before = 0;
    size_t lines = 0;
    int nonws = 0, failed = 0;
    for (;;) {
        long k = src_read(src, buf, WCON_CHUNK);
        if (k < 0) {
            wcon_set_err(R, WC_EOPEN, name, "read error after byte %llu", before);
            failed = 1;
            break;
        }
        if (k == 0) break;
        for (long i = 0; !nonws && i < k; i++)
            if (buf[i] != ' ' && buf[i] != '\t' && buf[i] != '\n' && buf[i] != '\r') nonws = 1;
        yajl_status st = yajl_parse(h, (const unsigned char *)buf, (size_t)k);
        if (st != yajl_status_ok) {
            if (st == yajl_status_error)
                syntax_err(P, h, (const unsigned char *)buf, (size_t)k, before, lines, yajl_get_bytes_consumed(h), 0);
            else if (!R->rc)
                wcon_set_err(R, WC_EFORMAT, name, "parse stopped");
            failed = 1;
            break;
        }
        lines += count_nl(buf, (size_t)k);
        before += (unsigned long long)k;
    }
    if (!failed) {
        if (!nonws) {
            wcon_set_err(R, WC_EFORMAT, name, "file is empty");
            failed = 1;
        } else {
            yajl_status st = yajl_complete_parse(h);
            if (st == yajl_status_error) {
                syntax_err(P, h, NULL, 0, before, lines, 0, 1);
                failed = 1;
            } else if (st != yajl_status_ok) {
                failed = 1;
            }
        }
    }
    yajl_free(h);
    free(buf);
    return !failed;
}

/* Parse one WCON text; the caller then reads P->next/prev. Returns WC_OK or the error code. */
int wcon_parse_source(reader *R, fparse *P, const char *name, source *src) {
    memset(P, 0, sizeof *P);
    P->R = R;
    P->name = name;
    if (!R->hint_bytes || R->nchunks == 0) { /* a zip's total reserves once, at its first entry */
        R->hint.each = (R->hint_bytes ? R->hint_bytes : src->size) / 12;
        R->hint.left = 2 * R->hint.each; /* x and y */
    }
    if (R->fast ? parse_fast(R, P, name, src) : parse_yajl(R, P, name, src)) {
        if (!P->saw_units) wcon_set_err(R, WC_EFORMAT, name, "no \"units\" object (required)");
        else if (!P->saw_data) wcon_set_err(R, WC_EFORMAT, name, "no \"data\" (required)");
        else if (wcon_convert_file(P) == 0) R->nchunks++;
    }
    if (!R->rc && R->first_name[0] == 0) snprintf(R->first_name, sizeof R->first_name, "%s", name);
    return R->rc;
}

