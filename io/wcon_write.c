/* wcon_write.c — WCON writer, through base's JSON writer (wc_json) into a byte callback.
 *
 * Output: units {"t":"s","x":"um","y":"um"} (plus cx/cy when any worm has a centroid, px/py and
 * width when any has widths), metadata, and one data record per worm with arrayed t and x/y as
 * arrays of arrays (NaN -> null). A worm with widths (io_worm.width_um: simulated worms) also gets
 * its contour per frame as WCON's point perimeter, px/py from io_worm_contour (the midline offset
 * by half the width along its normals, head first, counterclockwise, "ptail" the tail tip's
 * index, all null for a frame without a skeleton), and the widths themselves under the custom key
 * "@wormcrawl": {"width": [[um per point] per frame]} (what open-worm-analysis-toolbox's
 * NormalizedWorm and Tierpsy's features take). Numbers are in wc_json's one format, the shortest of %.15g/%.16g/%.17g that
 * reads back to the same double, so write -> read is exact.
 * Metadata: strain (from rec->strain), the unit-free fields of rec->metadata_json that the
 * schema allows as they are (id, lab, who, timestamp, food, media, protocol, interpolate;
 * sex and stage only when they are among the schema's values), and "software" as a list:
 * the source's software entries, then {"name":"wormcrawl","version":...}. Fields whose
 * values carry units (temperature, humidity, age, arena) and custom '@' tags are dropped,
 * since this file's units block would not describe them. rec->metadata_json must be a JSON
 * object text (or NULL): anything else is refused (WC_EVALUE), never silently left out.
 */
#include "io/io.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <yajl/yajl_tree.h>

#include "wormcrawl.h"

#define WERR_NAME "wcon writer"

/* Re-emit a parsed JSON value (numbers exactly as the source wrote them). */
static void gen_tree(wc_json *j, yajl_val v) {
    if (YAJL_IS_STRING(v)) wc_json_str(j, v->u.string);
    else if (YAJL_IS_NUMBER(v)) wc_json_number_text(j, v->u.number.r, strlen(v->u.number.r));
    else if (YAJL_IS_TRUE(v)) wc_json_bool(j, 1);
    else if (YAJL_IS_FALSE(v)) wc_json_bool(j, 0);
    else if (YAJL_IS_OBJECT(v)) {
        wc_json_obj(j);
        for (size_t i = 0; i < v->u.object.len; i++) {
            wc_json_key(j, v->u.object.keys[i]);
            gen_tree(j, v->u.object.values[i]);
        }
        wc_json_obj_end(j);
    } else if (YAJL_IS_ARRAY(v)) {
        wc_json_arr(j);
        for (size_t i = 0; i < v->u.array.len; i++) gen_tree(j, v->u.array.values[i]);
        wc_json_arr_end(j);
    } else {
        wc_json_null(j);
    }
}

static int is_string_or_strings(yajl_val v) {
    if (YAJL_IS_STRING(v)) return 1;
    if (!YAJL_IS_ARRAY(v)) return 0;
    for (size_t i = 0; i < v->u.array.len; i++)
        if (!YAJL_IS_STRING(v->u.array.values[i])) return 0;
    return 1;
}

static int in_list(const char *s, const char *const *list) {
    for (; *list; list++)
        if (strcmp(s, *list) == 0) return 1;
    return 0;
}

/* Is metadata field k (value v) written as it is? */
static int copied(const char *k, yajl_val v) {
    static const char *const sexes[] = {"hermaphrodite", "male", NULL};
    static const char *const stages[] = {"L1", "L2", "L3", "L4", "adult", "dauer", NULL};
    if (!strcmp(k, "id") || !strcmp(k, "timestamp") || !strcmp(k, "food") || !strcmp(k, "media"))
        return YAJL_IS_STRING(v);
    if (!strcmp(k, "who") || !strcmp(k, "protocol")) return is_string_or_strings(v);
    if (!strcmp(k, "lab")) return YAJL_IS_OBJECT(v);
    if (!strcmp(k, "interpolate")) return YAJL_IS_OBJECT(v) || YAJL_IS_ARRAY(v);
    if (!strcmp(k, "sex")) return YAJL_IS_STRING(v) && in_list(v->u.string, sexes);
    if (!strcmp(k, "stage")) return YAJL_IS_STRING(v) && in_list(v->u.string, stages);
    return 0;
}

/* meta: the parsed rec->metadata_json (an object) or NULL. */
static void gen_metadata(wc_json *j, const io_recording *rec, yajl_val meta) {
    wc_json_obj(j);
    yajl_val software = NULL;
    for (size_t i = 0; meta && i < meta->u.object.len; i++) {
        const char *k = meta->u.object.keys[i];
        yajl_val v = meta->u.object.values[i];
        if (!strcmp(k, "software")) software = v;
        else if (copied(k, v)) {
            wc_json_key(j, k);
            gen_tree(j, v);
        }
    }
    if (rec->strain[0]) wc_json_kstr(j, "strain", rec->strain);
    wc_json_key(j, "software");
    wc_json_arr(j);
    if (software && YAJL_IS_OBJECT(software)) gen_tree(j, software);
    if (software && YAJL_IS_ARRAY(software))
        for (size_t i = 0; i < software->u.array.len; i++)
            if (YAJL_IS_OBJECT(software->u.array.values[i])) gen_tree(j, software->u.array.values[i]);
    wc_json_obj(j);
    wc_json_kstr(j, "name", "wormcrawl");
    wc_json_kstr(j, "version", WORMCRAWL_VERSION);
    wc_json_obj_end(j);
    wc_json_arr_end(j);
    wc_json_obj_end(j);
}

static void gen_values(wc_json *j, const char *key, const double *v, size_t n) {
    wc_json_key(j, key);
    wc_json_arr(j);
    for (size_t i = 0; i < n; i++) wc_json_num(j, v[i]);
    wc_json_arr_end(j);
}

int io_worm_contour(const io_worm *w, int f, double *px, double *py) {
    int n = w->npts;
    if (!w->width_um || n < 3 || f < 0 || f >= w->nframes) return 0;
    const double *x = w->x + (size_t)f * n, *y = w->y + (size_t)f * n, *wd = w->width_um + (size_t)f * n;
    for (int p = 0; p < n; p++)
        if (!isfinite(x[p]) || !isfinite(y[p]) || !isfinite(wd[p])) return 0;
    /* head tip, the right-hand side (of the head -> tail direction) to the tail tip, back along
     * the left: counterclockwise with x right and y up */
    px[0] = x[0], py[0] = y[0];
    px[n - 1] = x[n - 1], py[n - 1] = y[n - 1];
    for (int p = 1; p < n - 1; p++) {
        double tx = x[p + 1] - x[p - 1], ty = y[p + 1] - y[p - 1], l = hypot(tx, ty);
        double nx = l > 0 ? -ty / l : 0, ny = l > 0 ? tx / l : 0, h = 0.5 * wd[p]; /* left normal */
        px[p] = x[p] - h * nx, py[p] = y[p] - h * ny;
        px[2 * n - 2 - p] = x[p] + h * nx, py[2 * n - 2 - p] = y[p] + h * ny;
    }
    return 2 * n - 2;
}

/* px, py, ptail and the widths ("@wormcrawl": {"width": ...}) of a worm with widths. */
static void gen_contours(wc_json *j, const io_worm *w) {
    size_t nf = (size_t)w->nframes, np = (size_t)w->npts, nc = 2 * np - 2;
    double *c = malloc(2 * nc * sizeof *c);
    if (!c) {
        j->status = WC_ENOMEM;
        return;
    }
    for (int k = 0; k < 2; k++) {
        wc_json_key(j, k ? "py" : "px");
        wc_json_arr(j);
        for (size_t f = 0; f < nf; f++) {
            int m = io_worm_contour(w, (int)f, c, c + nc);
            wc_json_arr(j);
            for (size_t p = 0; p < nc; p++) wc_json_num(j, m ? c[k * nc + p] : NAN);
            wc_json_arr_end(j);
        }
        wc_json_arr_end(j);
    }
    free(c);
    wc_json_key(j, "ptail");
    wc_json_num(j, (double)(np - 1));
    wc_json_key(j, "@wormcrawl");
    wc_json_obj(j);
    wc_json_key(j, "width");
    wc_json_arr(j);
    for (size_t f = 0; f < nf; f++) {
        wc_json_arr(j);
        for (size_t p = 0; p < np; p++) wc_json_num(j, w->width_um[f * np + p]);
        wc_json_arr_end(j);
    }
    wc_json_arr_end(j);
    wc_json_obj_end(j);
}

/* 1 when a worm's contours are written: widths at 3 points or more. */
static int has_contours(const io_worm *w) { return w->width_um && w->npts >= 3; }

static void gen_worm(wc_json *j, const io_worm *w) {
    size_t nf = (size_t)w->nframes, np = (size_t)w->npts;
    wc_json_obj(j);
    wc_json_kstr(j, "id", w->id);
    gen_values(j, "t", w->t, nf);
    const double *xy[2] = {w->x, w->y};
    const char *names[2] = {"x", "y"};
    for (int c = 0; c < 2; c++) {
        wc_json_key(j, names[c]);
        wc_json_arr(j);
        for (size_t f = 0; f < nf; f++) {
            wc_json_arr(j);
            for (size_t p = 0; p < np; p++) wc_json_num(j, xy[c][f * np + p]);
            wc_json_arr_end(j);
        }
        wc_json_arr_end(j);
    }
    if (w->cx && w->cy) {
        gen_values(j, "cx", w->cx, nf);
        gen_values(j, "cy", w->cy, nf);
    }
    if (has_contours(w)) gen_contours(j, w);
    if (strcmp(w->head, "L") == 0 || strcmp(w->head, "R") == 0 || strcmp(w->head, "?") == 0)
        wc_json_kstr(j, "head", w->head);
    if (strcmp(w->ventral, "CW") == 0 || strcmp(w->ventral, "CCW") == 0 || strcmp(w->ventral, "?") == 0)
        wc_json_kstr(j, "ventral", w->ventral);
    wc_json_obj_end(j);
}

/* What can be written: every worm with frames has points and finite, increasing times. */
static int check_worms(const io_recording *rec, int *any_centroid, int *any_contour, char *err, size_t errlen) {
    *any_centroid = *any_contour = 0;
    for (int i = 0; i < rec->nworms; i++) {
        const io_worm *w = &rec->worms[i];
        if (w->nframes <= 0) continue; /* nothing to write: WCON needs a non-empty t */
        if (w->npts <= 0 || !w->t || !w->x || !w->y)
            return wc_fail(WC_EVALUE, err, errlen, WERR_NAME ": worm \"%s\": no points", w->id);
        for (int f = 0; f < w->nframes; f++)
            if (!isfinite(w->t[f]) || (f > 0 && !(w->t[f] > w->t[f - 1])))
                return wc_fail(WC_EVALUE, err, errlen, WERR_NAME ": worm \"%s\": t[%d] = %g is not a finite, increasing time",
                               w->id, f, w->t[f]);
        if (w->cx && w->cy) *any_centroid = 1;
        if (has_contours(w)) *any_contour = 1;
    }
    return WC_OK;
}

int io_write_wcon(const io_recording *rec, wc_write_fn fn, void *ctx, char *err, size_t errlen) {
    if (err && errlen) err[0] = 0;
    if (!rec || !fn) return wc_fail(WC_EARG, err, errlen, WERR_NAME ": no recording or no output given");
    int any_centroid, any_contour;
    int rc = check_worms(rec, &any_centroid, &any_contour, err, errlen);
    if (rc != WC_OK) return rc;
    yajl_val meta = NULL;
    if (rec->metadata_json) {
        char why[160] = "";
        meta = yajl_tree_parse(rec->metadata_json, why, sizeof why);
        if (!meta || !YAJL_IS_OBJECT(meta)) {
            yajl_tree_free(meta);
            for (char *p = why; *p; p++)
                if (*p == '\n') *p = ' ';
            return wc_fail(WC_EVALUE, err, errlen, WERR_NAME ": metadata: not a JSON object (%s)",
                           why[0] ? why : "another JSON value");
        }
    }
    wc_json j;
    wc_json_begin(&j, fn, ctx);
    wc_json_obj(&j);
    wc_json_key(&j, "units");
    wc_json_obj(&j);
    const char *uk[] = {"t", "s", "x", "um", "y", "um", "cx", "um", "cy", "um"};
    for (int i = 0; i < (any_centroid ? 10 : 6); i += 2) wc_json_kstr(&j, uk[i], uk[i + 1]);
    if (any_contour) {
        wc_json_kstr(&j, "px", "um");
        wc_json_kstr(&j, "py", "um");
        wc_json_kstr(&j, "width", "um"); /* the custom "@wormcrawl" widths */
    }
    wc_json_obj_end(&j);
    wc_json_key(&j, "metadata");
    gen_metadata(&j, rec, meta);
    wc_json_key(&j, "data");
    wc_json_arr(&j);
    for (int i = 0; i < rec->nworms && j.status == WC_OK; i++)
        if (rec->worms[i].nframes > 0) gen_worm(&j, &rec->worms[i]);
    wc_json_arr_end(&j);
    wc_json_obj_end(&j);
    wc_json_raw(&j, "\n", 1);
    rc = wc_json_end(&j);
    yajl_tree_free(meta);
    if (rc == WC_EWRITE) return wc_fail(rc, err, errlen, WERR_NAME ": output could not be written");
    if (rc != WC_OK) return wc_fail(WC_EWRITE, err, errlen, WERR_NAME ": JSON generation failed");
    return WC_OK;
}
