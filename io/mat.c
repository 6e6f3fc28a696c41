/* mat.c — MATLAB readers (libmatio, MAT v5 and v7.3):
 *   io_read_wt2_mat   Worm Tracker 2 features files (worm.posture.skeleton.x/.y, lab frame, um)
 *   io_read_eigenworm eigenworm amplitude files (timeSeriesNoNaN) + eigenworm basis (eigenWorms)
 *
 * Worm Tracker 2 features (Schafer lab; aexbrown/modes2movement demo data):
 *   worm.posture.skeleton.x, .y   npts x nframes, um, point 1 = head, NaN = no skeleton
 *   info.video.resolution.fps     frame rate (required; finite, > 0); t = frame / fps, frame from 0
 *   worm.morphology.length        per-frame length (um); length_um = mean of the finite values
 *   info.experiment.worm.*        strain, ventralSide, agarSide, ... (strings -> metadata_json)
 *
 * Eigenworm amplitudes (aexbrown/Motif_Analysis sample data): timeSeriesNoNaN is nmodes x
 * nframes, basis eigenWorms is nbasis x nangles (7 x 48). Skeletons are rebuilt as that
 * repository's reconstructAngles + angle2skel do (demo.m of modes2movement):
 *   angle_i = sum over k = 1..nmodes (in that order) of a_k * eigenWorms(k, i)
 *   point_0 = (0, 0); point_{i+1} = point_i + (cos(angle_i) * L / nangles, sin(angle_i) * L / nangles)
 * so the arclength is exactly L. The files carry no length: L = IO_POSTURE_DEFAULT_LENGTH_UM (1000 um;
 * the reference reconstructs with arclength 1, i.e. body-length units, so xy_to_um = L),
 * frame rate 30 fps (the data set's documented rate), posture_only = 1.
 *
 * Common to the non-WCON readers: one worm, id "1" (io_read_def.worm must be NULL or "1"; Tierpsy:
 * the chosen worm index), a
 * frame with any NaN coordinate becomes an all-NaN frame (no skeleton), infinite values are an
 * error, io_read_def.max_frames keeps the first frames. A file with a single frame is returned as
 * it is; path prediction downstream needs at least 2 frames and says so.
 *
 * libmatio logs nothing unless Mat_LogInit is called (we never call it); HDF5's automatic error
 * printing (MAT v7.3) is switched off while a file is read and restored afterwards.
 */
#define _POSIX_C_SOURCE 200809L
#include "io/io.h"
#include "io/h5_guard_priv.h"
#include "io/io_priv.h"
#include "io/limits_priv.h"
#include "io/mat_guard_priv.h"

#include <errno.h>
#include "io/hdf5_api_priv.h"
#include "io/matio_api_priv.h"
#include <sys/stat.h>

#define EIGEN_FPS 30.0

/* ---- HDF5 error-printing guard (libmatio reads v7.3 through HDF5) ---- */
typedef io_h5_state h5_quiet;

static void quiet_begin(h5_quiet *q) { io_h5_begin(q); } /* also: no HDF5 shutdown at exit */

static void quiet_end(const h5_quiet *q) { io_h5_end(q); }

/* ---- matio helpers ---- */

static const char *class_name(const matvar_t *v) {
    switch (v->class_type) {
    case MAT_C_EMPTY: return "an empty array";
    case MAT_C_CELL: return "a cell array";
    case MAT_C_STRUCT: return "a struct";
    case MAT_C_OBJECT: return "an object";
    case MAT_C_CHAR: return "a char array (text)";
    case MAT_C_SPARSE: return "a sparse matrix";
    case MAT_C_FUNCTION: return "a function handle";
    case MAT_C_OPAQUE: return "an opaque object";
    default: return v->isLogical ? "a logical array" : "a numeric array";
    }
}

static size_t nelems(const matvar_t *v) {
    size_t n = 1;
    for (int i = 0; i < v->rank; i++) n *= v->dims[i];
    return v->rank > 0 ? n : 0;
}

static int is_numeric_class(enum matio_classes c) {
    return c == MAT_C_DOUBLE || c == MAT_C_SINGLE || c == MAT_C_INT8 || c == MAT_C_UINT8 ||
           c == MAT_C_INT16 || c == MAT_C_UINT16 || c == MAT_C_INT32 || c == MAT_C_UINT32 ||
           c == MAT_C_INT64 || c == MAT_C_UINT64;
}

/* Field i of a 1x1 struct, checked: libmatio's own accessors trust the field table, and a
 * damaged file can leave names or data missing. */
static matvar_t *field_at(matvar_t *s, unsigned i) {
    if (!s || s->class_type != MAT_C_STRUCT || nelems(s) != 1 || !s->internal) return NULL;
    unsigned nf = Mat_VarGetNumberOfFields(s);
    if (i >= nf || !s->data || s->nbytes < (size_t)nf * sizeof(matvar_t *)) return NULL;
    return ((matvar_t **)s->data)[i];
}

/* Field of a 1x1 struct by name, or NULL. */
static matvar_t *field(matvar_t *s, const char *name) {
    if (!s || s->class_type != MAT_C_STRUCT || !s->internal) return NULL;
    unsigned nf = Mat_VarGetNumberOfFields(s);
    char *const *names = Mat_VarGetStructFieldnames(s);
    if (!names) return NULL;
    for (unsigned i = 0; i < nf; i++)
        if (names[i] && strcmp(names[i], name) == 0) return field_at(s, i);
    return NULL;
}

/* Bytes per element of a numeric storage type (0 = not numeric). */
static int type_size(enum matio_types t) {
    switch (t) {
    case MAT_T_DOUBLE: case MAT_T_INT64: case MAT_T_UINT64: return 8;
    case MAT_T_SINGLE: case MAT_T_INT32: case MAT_T_UINT32: return 4;
    case MAT_T_INT16: case MAT_T_UINT16: return 2;
    case MAT_T_INT8: case MAT_T_UINT8: return 1;
    default: return 0;
    }
}

/* Walk a dotted path below root ("posture.skeleton.x"); on failure report the first missing
 * or non-struct component. prefix is root's own name, used in messages. */
static int walk(matvar_t *root, const char *prefix, const char *dotted, matvar_t **out,
                const char *file, char *err, size_t errlen) {
    char path[256], place[300];
    snprintf(path, sizeof path, "%s", dotted);
    snprintf(place, sizeof place, "%s", prefix);
    matvar_t *cur = root;
    char *save = NULL;
    for (char *tok = strtok_r(path, ".", &save); tok; tok = strtok_r(NULL, ".", &save)) {
        if (cur->class_type != MAT_C_STRUCT)
            return wc_fail(WC_EFORMAT, err, errlen, "%s: %s: expected a struct, found %s", file,
                           place, class_name(cur));
        if (nelems(cur) != 1)
            return wc_fail(WC_EFORMAT, err, errlen, "%s: %s: expected a 1x1 struct, found %zu elements",
                           file, place, nelems(cur));
        size_t len = strlen(place);
        snprintf(place + len, sizeof place - len, ".%s", tok);
        matvar_t *next = field(cur, tok);
        if (!next) return wc_fail(WC_EFORMAT, err, errlen, "%s: %s: missing", file, place);
        cur = next;
    }
    *out = cur;
    return WC_OK;
}

/* Copy a real, dense, 2-D numeric array into a malloc'd column-major double array. */
static int numeric2d(const matvar_t *v, const char *file, const char *place, double **out,
                     size_t *rows, size_t *cols, char *err, size_t errlen) {
    *out = NULL;
    if (!is_numeric_class(v->class_type) || v->isLogical)
        return wc_fail(WC_EFORMAT, err, errlen, "%s: %s: expected a numeric array, found %s", file,
                       place, class_name(v));
    if (v->isComplex)
        return wc_fail(WC_EFORMAT, err, errlen, "%s: %s: complex values are not allowed", file, place);
    if (v->rank != 2)
        return wc_fail(WC_EFORMAT, err, errlen, "%s: %s: expected a 2-D array, found %d dimensions",
                       file, place, v->rank);
    if (!v->dims) return wc_fail(WC_EFORMAT, err, errlen, "%s: %s: no dimensions", file, place);
    size_t n = nelems(v);
    *rows = v->dims[0];
    *cols = v->dims[1];
    if (v->dims[1] && v->dims[0] > SIZE_MAX / v->dims[1])
        return wc_fail(WC_EFORMAT, err, errlen, "%s: %s: impossible size", file, place);
    if (n) { /* validate before allocating: the data must really be there */
        int ts = type_size(v->data_type);
        if (ts == 0)
            return wc_fail(WC_EFORMAT, err, errlen, "%s: %s: unsupported storage type %d", file, place,
                           (int)v->data_type);
        if (!v->data || v->data_size != ts || n > SIZE_MAX / (size_t)ts || v->nbytes < n * (size_t)ts)
            return wc_fail(WC_EFORMAT, err, errlen, "%s: %s: data missing or truncated", file, place);
    }
    double *d = malloc((n ? n : 1) * sizeof *d);
    if (!d) return wc_fail(WC_ENOMEM, err, errlen, "%s: %s: out of memory", file, place);
    if (n) {
        const void *p = v->data;
        for (size_t i = 0; i < n; i++) {
            switch (v->data_type) {
            case MAT_T_DOUBLE: d[i] = ((const double *)p)[i]; break;
            case MAT_T_SINGLE: d[i] = ((const float *)p)[i]; break;
            case MAT_T_INT8: d[i] = ((const int8_t *)p)[i]; break;
            case MAT_T_UINT8: d[i] = ((const uint8_t *)p)[i]; break;
            case MAT_T_INT16: d[i] = ((const int16_t *)p)[i]; break;
            case MAT_T_UINT16: d[i] = ((const uint16_t *)p)[i]; break;
            case MAT_T_INT32: d[i] = ((const int32_t *)p)[i]; break;
            case MAT_T_UINT32: d[i] = ((const uint32_t *)p)[i]; break;
            case MAT_T_INT64: d[i] = (double)((const int64_t *)p)[i]; break;
            case MAT_T_UINT64: d[i] = (double)((const uint64_t *)p)[i]; break;
            default:
                free(d);
                return wc_fail(WC_EFORMAT, err, errlen, "%s: %s: unsupported storage type %d", file,
                               place, (int)v->data_type);
            }
        }
    }
    *out = d;
    return WC_OK;
}

/* Text of a char row vector as UTF-8 (empty -> ""); returns 0 if v is not text. */
static int mat_text(const matvar_t *v, char *buf, size_t n) {
    buf[0] = 0;
    if (!v || v->class_type != MAT_C_CHAR || n == 0 || !v->dims) return 0;
    size_t ne = nelems(v);
    if (v->rank != 2 || (ne && v->dims[0] != 1)) return 0; /* only row strings */
    if (ne && (!v->data || v->data_size <= 0 || v->nbytes < ne * (size_t)v->data_size)) return 0;
    size_t o = 0;
    for (size_t i = 0; i < ne; i++) {
        uint32_t c;
        if (v->data_size == 1) c = ((const uint8_t *)v->data)[i];
        else if (v->data_size == 2) c = ((const uint16_t *)v->data)[i];
        else if (v->data_size == 4) c = ((const uint32_t *)v->data)[i];
        else return 0;
        if (c == 0) break;
        char u[4];
        size_t k;
        if (c < 0x80) { u[0] = (char)c; k = 1; }
        else if (c < 0x800) { u[0] = (char)(0xC0 | (c >> 6)); u[1] = (char)(0x80 | (c & 0x3F)); k = 2; }
        else if (c >= 0xD800 && c < 0xE000) { u[0] = '?'; k = 1; }
        else if (c < 0x10000) {
            u[0] = (char)(0xE0 | (c >> 12)); u[1] = (char)(0x80 | ((c >> 6) & 0x3F));
            u[2] = (char)(0x80 | (c & 0x3F)); k = 3;
        } else { u[0] = '?'; k = 1; }
        if (o + k + 1 > n) break;
        memcpy(buf + o, u, k);
        o += k;
    }
    buf[o] = 0;
    return 1;
}

/* Real scalar of numeric class; returns 0 if v is not one. */
static int mat_scalar(const matvar_t *v, double *out) {
    if (!v || !is_numeric_class(v->class_type) || v->isComplex || v->isLogical || nelems(v) != 1)
        return 0;
    double *d;
    size_t r, c;
    if (numeric2d(v, "", "", &d, &r, &c, NULL, 0) != WC_OK) return 0;
    *out = d[0];
    free(d);
    return 1;
}

/* Write key: {"name":"text",...} for the non-empty text fields of struct s (skip others; nothing
 * at all when none). */
static void json_text_fields(wc_json *j, const char *key, matvar_t *s) {
    if (!s || s->class_type != MAT_C_STRUCT || nelems(s) != 1) return;
    unsigned nf = Mat_VarGetNumberOfFields(s);
    char *const *names = Mat_VarGetStructFieldnames(s);
    if (!names || nf == 0) return;
    int opened = 0;
    for (unsigned i = 0; i < nf; i++) {
        matvar_t *f = field_at(s, i);
        char text[512];
        if (!names[i] || !mat_text(f, text, sizeof text) || !text[0]) continue;
        if (!opened) {
            wc_json_key(j, key);
            wc_json_obj(j);
            opened = 1;
        }
        wc_json_kstr(j, names[i], text);
    }
    if (opened) wc_json_obj_end(j);
}

/* Open a MAT file: WC_EOPEN if it cannot be opened at all, WC_EFORMAT if not a MAT file. A v5
 * file is walked first (io_mat5_guard: dimensions against the bytes held, completeness, the
 * memory limit), because libmatio allocates whatever a header claims; a v7.3 file (HDF5) has its
 * whole tree checked (io_h5_check_tree). */
static int open_mat(const char *path, const io_read_def *def, mat_t **mat, char *err, size_t errlen) {
    *mat = NULL;
    FILE *f = fopen(path, "rb");
    if (!f) return wc_fail(WC_EOPEN, err, errlen, "%s: cannot open: %s", path, strerror(errno));
    /* MAT v7.3: version 0x0200 in the 128-byte header */
    unsigned char hdr[128];
    if (fread(hdr, 1, sizeof hdr, f) == sizeof hdr &&
        ((hdr[126] == 'I' && hdr[127] == 'M' && hdr[124] == 0x00 && hdr[125] == 0x02) ||
         (hdr[126] == 'M' && hdr[127] == 'I' && hdr[124] == 0x02 && hdr[125] == 0x00))) {
        struct stat st;
        if (fstat(fileno(f), &st) == 0 && st.st_size <= 512) {
            fclose(f);
            return wc_fail(WC_EFORMAT, err, errlen, "%s: file: truncated (a MAT v7.3 header and no HDF5 data)", path);
        }
        int rc = io_h5_check_tree(path, io_limit_bytes(def, path), err, errlen);
        if (rc) {
            fclose(f);
            return rc;
        }
    }
    *mat = Mat_Open(path, MAT_ACC_RDONLY);
    if (!*mat) {
        fclose(f);
        return wc_fail(WC_EFORMAT, err, errlen, "%s: file: not a readable MAT file (v5 or v7.3), or corrupt",
                       path);
    }
    int rc = WC_OK;
    fclose(f);
    if (Mat_GetVersion(*mat) == MAT_FT_MAT5) rc = io_mat5_guard(path, io_limit_bytes(def, path), err, errlen);
    if (rc) {
        Mat_Close(*mat);
        *mat = NULL;
    }
    return rc;
}

static int check_single_worm(const char *path, const io_read_def *def, char *err, size_t errlen) {
    if (def && def->worm && strcmp(def->worm, "1") != 0)
        return wc_fail(WC_EARG, err, errlen, "%s: worm: no worm '%s' (single-worm file: its id is 1)",
                       path, def->worm);
    return WC_OK;
}

/* ---- Worm Tracker 2 features ---- */

int io_read_wt2_mat(const char *path, const io_read_def *def, io_recording *rec, char *err, size_t errlen) {
    return io_locked_read(io_read_wt2_mat_unlocked, path, def, rec, err, errlen);
}

int io_read_wt2_mat_unlocked(const char *path, const io_read_def *def, io_recording *rec, char *err,
                             size_t errlen) {
    if (!path || !rec) return wc_fail(WC_EARG, err, errlen, "io_read_wt2_mat: no file given");
    memset(rec, 0, sizeof *rec);
    int rc = check_single_worm(path, def, err, errlen);
    if (rc) return rc;
    h5_quiet q;
    quiet_begin(&q);
    mat_t *mat = NULL;
    matvar_t *worm = NULL, *info = NULL;
    double *X = NULL, *Y = NULL, *L = NULL;
    rc = open_mat(path, def, &mat, err, errlen);
    if (rc) goto done;

    worm = Mat_VarRead(mat, "worm");
    if (!worm) {
        rc = wc_fail(WC_ENOTFORMAT, err, errlen,
                     "%s: worm: no variable 'worm' (not a Worm Tracker 2 features file)", path);
        goto done;
    }
    matvar_t *vx, *vy;
    if ((rc = walk(worm, "worm", "posture.skeleton.x", &vx, path, err, errlen))) goto done;
    if ((rc = walk(worm, "worm", "posture.skeleton.y", &vy, path, err, errlen))) goto done;
    size_t xr, xc, yr, yc;
    if ((rc = numeric2d(vx, path, "worm.posture.skeleton.x", &X, &xr, &xc, err, errlen))) goto done;
    if ((rc = numeric2d(vy, path, "worm.posture.skeleton.y", &Y, &yr, &yc, err, errlen))) goto done;
    if (xr != yr || xc != yc) {
        rc = wc_fail(WC_EFORMAT, err, errlen,
                     "%s: worm.posture.skeleton: x is %zu x %zu but y is %zu x %zu (points x frames)",
                     path, xr, xc, yr, yc);
        goto done;
    }
    if (xr < 2) {
        rc = wc_fail(WC_EVALUE, err, errlen,
                     "%s: worm.posture.skeleton.x: %zu point(s) per frame: a skeleton needs at least 2",
                     path, xr);
        goto done;
    }
    if (xc == 0) {
        rc = wc_fail(WC_EVALUE, err, errlen, "%s: worm.posture.skeleton.x: no frames (%zu x 0)", path, xr);
        goto done;
    }
    if (xr > 100000 || xc > (size_t)INT32_MAX / xr) {
        rc = wc_fail(WC_EFORMAT, err, errlen, "%s: worm.posture.skeleton.x: %zu x %zu is too large",
                     path, xr, xc);
        goto done;
    }

    info = Mat_VarRead(mat, "info");
    if (!info) {
        rc = wc_fail(WC_EFORMAT, err, errlen, "%s: info: no variable 'info' (frame rate unknown)", path);
        goto done;
    }
    matvar_t *vfps;
    if ((rc = walk(info, "info", "video.resolution.fps", &vfps, path, err, errlen))) goto done;
    double fps;
    if (!mat_scalar(vfps, &fps)) {
        rc = wc_fail(WC_EFORMAT, err, errlen, "%s: info.video.resolution.fps: expected a number, found %s",
                     path, nelems(vfps) != 1 && is_numeric_class(vfps->class_type) ? "an array"
                                                                                   : class_name(vfps));
        goto done;
    }
    if (!isfinite(fps) || fps <= 0) {
        rc = wc_fail(WC_EVALUE, err, errlen, "%s: info.video.resolution.fps: %g is not a valid frame rate",
                     path, fps);
        goto done;
    }

    /* optional body length */
    double length = NAN;
    matvar_t *morph = field(worm, "morphology");
    matvar_t *vlen = field(morph, "length");
    if (vlen) {
        size_t lr, lc;
        if ((rc = numeric2d(vlen, path, "worm.morphology.length", &L, &lr, &lc, err, errlen))) goto done;
        double s = 0;
        size_t k = 0;
        for (size_t i = 0; i < lr * lc; i++)
            if (isfinite(L[i])) {
                s += L[i];
                k++;
            }
        if (k) length = s / (double)k;
    }

    int npts = (int)xr;
    int nf = (int)xc;
    if (def && def->max_frames > 0 && def->max_frames < nf) nf = def->max_frames;
    if ((rc = io_check_limits(def, path, "worm.posture.skeleton", nf, npts, err, errlen))) goto done;
    if ((rc = io_rec_single(rec, "wt2-mat", nf, npts))) {
        rc = wc_fail(rc, err, errlen, "%s: worm.posture.skeleton: out of memory", path);
        goto done;
    }
    io_worm *w = &rec->worms[0];
    for (int f = 0; f < nf; f++) {
        w->t[f] = f / fps;
        for (int p = 0; p < npts; p++) {
            double a = X[(size_t)f * xr + p], b = Y[(size_t)f * xr + p];
            if (isinf(a) || isinf(b)) {
                rc = wc_fail(WC_EVALUE, err, errlen, "%s: worm.posture.skeleton.%c: frame %d, point %d: infinite value",
                             path, isinf(a) ? 'x' : 'y', f, p);
                goto done;
            }
            w->x[(size_t)f * npts + p] = a;
            w->y[(size_t)f * npts + p] = b;
        }
    }
    io_blank_partial_frames(w);
    w->fps = fps;
    w->length_um = length;
    snprintf(w->head, sizeof w->head, "L"); /* point 1 = head */
    rec->t_to_s = 1.0 / fps;                /* file time unit: frames */
    rec->xy_to_um = 1.0;

    /* metadata */
    matvar_t *exper = field(info, "experiment");
    matvar_t *ew = field(exper, "worm");
    char text[256];
    if (mat_text(field(ew, "strain"), rec->strain, sizeof rec->strain)) { /* strain or "" */ }
    if (mat_text(field(ew, "ventralSide"), text, sizeof text) && text[0]) {
        const char *v = strcmp(text, "clockwise") == 0 ? "CW"
                        : (strcmp(text, "anticlockwise") == 0 || strcmp(text, "counterclockwise") == 0) ? "CCW"
                        : "?";
        snprintf(w->ventral, sizeof w->ventral, "%s", v);
    }
    io_meta meta;
    io_meta_begin(&meta);
    wc_json_kstr(&meta.j, "software", "Worm Tracker 2");
    json_text_fields(&meta.j, "worm", ew);
    json_text_fields(&meta.j, "environment", field(exper, "environment"));
    json_text_fields(&meta.j, "lab", field(info, "lab"));
    json_text_fields(&meta.j, "wt2", field(info, "wt2"));
    if (io_meta_end(&meta, rec) != WC_OK) {
        rc = wc_fail(WC_ENOMEM, err, errlen, "%s: info: out of memory", path);
        goto done;
    }
    rc = WC_OK;

done:
    free(X);
    free(Y);
    free(L);
    if (worm) Mat_VarFree(worm);
    if (info) Mat_VarFree(info);
    if (mat) Mat_Close(mat);
    quiet_end(&q);
    if (rc != WC_OK) io_recording_free(rec);
    return rc;
}

/* ---- eigenworm amplitudes ---- */

/* Read the basis eigenWorms (nbasis x nangles) from bpath. */
static int read_basis(const char *bpath, const io_read_def *def, double **E, size_t *nb, size_t *na, char *err,
                      size_t errlen) {
    mat_t *mat = NULL;
    int rc = open_mat(bpath, def, &mat, err, errlen);
    if (rc) return rc;
    matvar_t *v = Mat_VarRead(mat, "eigenWorms");
    if (!v) {
        Mat_Close(mat);
        return wc_fail(WC_EFORMAT, err, errlen, "%s: eigenWorms: no variable 'eigenWorms' (not an eigenworm basis)",
                       bpath);
    }
    rc = numeric2d(v, bpath, "eigenWorms", E, nb, na, err, errlen);
    Mat_VarFree(v);
    Mat_Close(mat);
    if (rc) return rc;
    if (*nb == 0 || *na == 0) {
        free(*E);
        *E = NULL;
        return wc_fail(WC_EVALUE, err, errlen, "%s: eigenWorms: empty basis (%zu x %zu)", bpath, *nb, *na);
    }
    for (size_t i = 0; i < *nb * *na; i++)
        if (!isfinite((*E)[i])) {
            size_t r = i % *nb, c = i / *nb;
            free(*E);
            *E = NULL;
            return wc_fail(WC_EVALUE, err, errlen, "%s: eigenWorms: row %zu, column %zu: not a finite number",
                           bpath, r + 1, c + 1);
        }
    return WC_OK;
}

int io_read_eigen_basis(const char *path, double **e, int *nbasis, int *nangles, char *err, size_t errlen) {
    *e = NULL;
    *nbasis = *nangles = 0;
    if (!path) return wc_fail(WC_EARG, err, errlen, "io_read_eigen_basis: no file given");
    double *E = NULL;
    size_t nb = 0, na = 0;
    int rc = io_hdf5_load(err, errlen); /* HDF5 and libmatio are opened on first use */
    if (rc == WC_OK) rc = io_matio_load(err, errlen);
    if (rc != WC_OK) return rc;
    io_hdf5_lock();
    h5_quiet q;
    quiet_begin(&q);
    io_read_def rd = io_read_default_def();
    rc = read_basis(path, &rd, &E, &nb, &na, err, errlen);
    quiet_end(&q);
    io_hdf5_unlock();
    if (rc) return rc;
    if (nb > 1000 || na > 100000) {
        free(E);
        return wc_fail(WC_EVALUE, err, errlen, "%s: eigenWorms: %zu x %zu is not an eigenworm basis", path, nb, na);
    }
    double *R = malloc(nb * na * sizeof *R);
    if (!R) {
        free(E);
        return wc_fail(WC_ENOMEM, err, errlen, "%s: out of memory", path);
    }
    for (size_t r = 0; r < nb; r++) /* MATLAB's column-major to row-major */
        for (size_t c = 0; c < na; c++) R[r * na + c] = E[c * nb + r];
    free(E);
    *e = R;
    *nbasis = (int)nb;
    *nangles = (int)na;
    return WC_OK;
}

int io_read_eigenworm(const char *path, const io_read_def *def, io_recording *rec, char *err, size_t errlen) {
    return io_locked_read(io_read_eigenworm_unlocked, path, def, rec, err, errlen);
}

int io_read_eigenworm_unlocked(const char *path, const io_read_def *def, io_recording *rec, char *err,
                               size_t errlen) {
    if (!path || !rec) return wc_fail(WC_EARG, err, errlen, "io_read_eigenworm: no file given");
    memset(rec, 0, sizeof *rec);
    int rc = check_single_worm(path, def, err, errlen);
    if (rc) return rc;
    h5_quiet q;
    quiet_begin(&q);
    mat_t *mat = NULL;
    matvar_t *ts = NULL;
    double *A = NULL, *E = NULL, *ang = NULL;
    char *bpath = NULL;
    rc = open_mat(path, def, &mat, err, errlen);
    if (rc) goto done;
    ts = Mat_VarRead(mat, "timeSeriesNoNaN");
    if (!ts) {
        rc = wc_fail(WC_ENOTFORMAT, err, errlen,
                     "%s: timeSeriesNoNaN: no variable 'timeSeriesNoNaN' (not an eigenworm amplitude file)", path);
        goto done;
    }
    size_t nm, nfr;
    if ((rc = numeric2d(ts, path, "timeSeriesNoNaN", &A, &nm, &nfr, err, errlen))) goto done;
    if (nm == 0 || nfr == 0) {
        rc = wc_fail(WC_EVALUE, err, errlen, "%s: timeSeriesNoNaN: empty (%zu modes x %zu frames)", path, nm, nfr);
        goto done;
    }
    if (nfr > (size_t)INT32_MAX / 1024) {
        rc = wc_fail(WC_EFORMAT, err, errlen, "%s: timeSeriesNoNaN: %zu frames is too many", path, nfr);
        goto done;
    }

    /* basis: the caller's, else eigenWorms.mat beside the file */
    if (def && def->eigen_basis) {
        bpath = strdup(def->eigen_basis);
    } else {
        const char *slash = strrchr(path, '/');
        size_t dl = slash ? (size_t)(slash - path + 1) : 0;
        bpath = malloc(dl + sizeof "eigenWorms.mat");
        if (bpath) {
            memcpy(bpath, path, dl);
            memcpy(bpath + dl, "eigenWorms.mat", sizeof "eigenWorms.mat");
        }
    }
    if (!bpath) {
        rc = wc_fail(WC_ENOMEM, err, errlen, "%s: eigenWorms: out of memory", path);
        goto done;
    }
    struct stat st;
    if (stat(bpath, &st) != 0) {
        rc = wc_fail(WC_EOPEN, err, errlen,
                     def && def->eigen_basis
                         ? "%s: eigen basis: cannot open '%s'"
                         : "%s: eigen basis: no eigenworm basis: '%s' is absent (set io_read_def.eigen_basis)",
                     path, bpath);
        goto done;
    }
    size_t nb, na;
    if ((rc = read_basis(bpath, def, &E, &nb, &na, err, errlen))) goto done;
    if (nm > nb) {
        rc = wc_fail(WC_EFORMAT, err, errlen,
                     "%s: timeSeriesNoNaN: %zu amplitude rows but the basis '%s' has only %zu eigenworms",
                     path, nm, wc_path_base(bpath), nb);
        goto done;
    }
    if (na + 1 > 100000) {
        rc = wc_fail(WC_EFORMAT, err, errlen, "%s: eigenWorms: %zu angles is too many", bpath, na);
        goto done;
    }

    int npts = (int)na + 1;
    int nf = (int)nfr;
    if (def && def->max_frames > 0 && def->max_frames < nf) nf = def->max_frames;
    if ((rc = io_check_limits(def, path, "timeSeriesNoNaN", nf, npts, err, errlen))) goto done;
    double len = IO_POSTURE_DEFAULT_LENGTH_UM;
    ang = malloc(na * sizeof *ang);
    if (!ang || io_rec_single(rec, "eigenworm", nf, npts) != WC_OK) {
        rc = wc_fail(WC_ENOMEM, err, errlen, "%s: timeSeriesNoNaN: out of memory", path);
        goto done;
    }
    io_worm *w = &rec->worms[0];
    for (int f = 0; f < nf; f++) {
        const double *a = A + (size_t)f * nm;
        double *x = w->x + (size_t)f * npts, *y = w->y + (size_t)f * npts;
        w->t[f] = f / EIGEN_FPS;
        int missing = 0;
        for (size_t k = 0; k < nm; k++) {
            if (isinf(a[k])) {
                rc = wc_fail(WC_EVALUE, err, errlen, "%s: timeSeriesNoNaN: frame %d, mode %zu: infinite amplitude",
                             path, f, k + 1);
                goto done;
            }
            if (isnan(a[k])) missing = 1;
        }
        if (missing) {
            for (int p = 0; p < npts; p++) x[p] = y[p] = NAN;
            continue;
        }
        /* reconstructAngles: start from zeros, add a_k * eigenWorms(k, :) for k = 1..nm */
        for (size_t i = 0; i < na; i++) ang[i] = 0.0;
        for (size_t k = 0; k < nm; k++)
            for (size_t i = 0; i < na; i++) ang[i] = ang[i] + a[k] * E[k + i * nb];
        /* angle2skel with meanAngle 0: [0; cumsum(cos(angle) * arclength / numAngles)] */
        x[0] = 0.0;
        y[0] = 0.0;
        for (size_t i = 0; i < na; i++) {
            x[i + 1] = x[i] + cos(ang[i]) * len / (double)na;
            y[i + 1] = y[i] + sin(ang[i]) * len / (double)na;
        }
    }
    w->fps = EIGEN_FPS;
    w->length_um = len;
    w->posture_only = 1;
    snprintf(w->head, sizeof w->head, "L");
    rec->t_to_s = 1.0 / EIGEN_FPS;
    rec->xy_to_um = len; /* reconstruction unit: body lengths */
    rec->posture_units = 1;

    io_meta meta;
    io_meta_begin(&meta);
    wc_json_kstr(&meta.j, "eigen_basis", wc_path_base(bpath));
    wc_json_knum(&meta.j, "n_modes", (double)nm);
    wc_json_knum(&meta.j, "body_length_um", len);
    wc_json_kbool(&meta.j, "body_length_is_default", 1);
    wc_json_kbool(&meta.j, "fps_is_default", 1);
    if (io_meta_end(&meta, rec) != WC_OK) {
        rc = wc_fail(WC_ENOMEM, err, errlen, "%s: metadata: out of memory", path);
        goto done;
    }
    rc = WC_OK;

done:
    free(A);
    free(E);
    free(ang);
    free(bpath);
    if (ts) Mat_VarFree(ts);
    if (mat) Mat_Close(mat);
    quiet_end(&q);
    if (rc != WC_OK) io_recording_free(rec);
    return rc;
}
