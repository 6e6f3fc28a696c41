/* tierpsy.c — Tierpsy Tracker HDF5 reader (io_read_tierpsy), HDF5 C API.
 *
 * Layouts (Tierpsy/tierpsy-tracker docs/OUTPUTS.md and analysis/feat_init/smooth_skeletons_table.py,
 * analysis/feat_create/obtainFeaturesHelper.py, helper/params/read_attrs.py):
 *   *_featuresN.hdf5  /coordinates/skeletons  float32 (n_skeletons, n_points, 2), already
 *                     multiplied by microns_per_pixel (xy_units "micrometers", else "pixels");
 *                     /trajectories_data table: worm_index_joined, timestamp_raw, frame_number,
 *                     skeleton_id (row of /coordinates/skeletons, -1 = none), ...
 *   *_skeletons.hdf5  /skeleton (n_rows, n_points, 2) in pixels, row = skeleton_id (or the
 *                     table row), has_skeleton / is_good_skel flags in /trajectories_data.
 * Unit attributes (Tierpsy's copy_unit_conversions) sit on /trajectories_data (we also look on
 * /plate_worms): fps, expected_fps, time_units ("seconds" | "frames"), microns_per_pixel,
 * xy_units ("micrometers" | "pixels"), ventral_side, is_WT2.
 *
 * We return every worm (worm_index_joined value) of the file, in increasing index, or only the
 * one io_read_def.worm names (an unknown one is an error listing them). Frames are a worm's
 * table rows sorted
 * by timestamp_raw (frame_number when timestamp_raw is absent or has NaN; duplicates keep the
 * first row, as Tierpsy does); t = timestamp / fps. A row without a skeleton (skeleton_id -1,
 * has_skeleton 0, is_good_skel 0, or NaN coordinates) is a NaN frame.
 * Uncalibrated files (Tierpsy's defaults fps = 1 / time_units "frames", microns_per_pixel = 1 /
 * xy_units "pixels") are read as they are: units_t = "frames" / units_x = "pixels", metadata
 * "time_calibrated" / "xy_calibrated" false and the recording's t_uncalibrated / xy_uncalibrated
 * set, which io_read refuses unless given the frame rate / pixel size (io/io_calib.c). Stage motion of Worm Tracker 2 skeletons
 * files is not added (featuresN files of WT2 videos already carry it).
 * The strain comes from /experiment_info (a JSON string Tierpsy copies from the experiment's
 * metadata; ignored when absent or damaged).
 * Damage HDF5 itself does not catch is refused before it reaches H5Dread: extents that promise
 * far more data than the file stores (a damaged dataspace made a 15 kB file ask for 50 GB) and
 * number types that are not standard IEEE / integer layouts (a damaged float description
 * overflows a stack buffer inside HDF5's converter). Found by flipping bytes of test files.
 * HDF5's automatic error printing is switched off during a read and restored afterwards.
 */
#define _POSIX_C_SOURCE 200809L
#include "io/io.h"
#include "io/h5_guard_priv.h"
#include "io/io_priv.h"

#include <errno.h>
#include "io/hdf5_api_priv.h"
#include <yajl/yajl_tree.h>

#define TD "/trajectories_data"

typedef struct {
    const char *path;
    char *err;
    size_t errlen;
    hid_t fid;
    double budget; /* io_read_def's memory limit, bytes */
} tctx;

/* ---- attributes ---- */

static const char *const ATTR_OBJS[] = {TD, "/plate_worms", NULL};

/* Open attribute name on the first object of ATTR_OBJS that has it; where gets that object. */
static hid_t open_attr(hid_t fid, const char *name, const char **where) {
    for (int i = 0; ATTR_OBJS[i]; i++) {
        if (H5Lexists(fid, ATTR_OBJS[i], H5P_DEFAULT) <= 0) continue;
        if (H5Aexists_by_name(fid, ATTR_OBJS[i], name, H5P_DEFAULT) > 0) {
            hid_t a = H5Aopen_by_name(fid, ATTR_OBJS[i], name, H5P_DEFAULT, H5P_DEFAULT);
            if (a >= 0) {
                *where = ATTR_OBJS[i];
                return a;
            }
        }
    }
    return -1;
}

/* Numeric attribute: 1 found (value in *v), 0 absent, negative = error written. */
static int attr_num(tctx *c, const char *name, double *v, const char **where_out) {
    const char *where = TD;
    hid_t a = open_attr(c->fid, name, &where);
    if (a < 0) return 0;
    if (where_out) *where_out = where;
    hid_t t = H5Aget_type(a), s = H5Aget_space(a);
    H5T_class_t cls = H5Tget_class(t);
    hssize_t np = H5Sget_simple_extent_npoints(s);
    int rc = 1;
    if (cls != H5T_INTEGER && cls != H5T_FLOAT) {
        rc = wc_fail(WC_EFORMAT, c->err, c->errlen, "%s: %s@%s: expected a number, found %s", c->path, where, name,
                     cls == H5T_STRING ? "a string" : "a non-numeric value");
    } else if (np != 1) {
        rc = wc_fail(WC_EFORMAT, c->err, c->errlen, "%s: %s@%s: expected one number, found %lld values", c->path,
                     where, name, (long long)np);
    } else if (H5Aread(a, H5T_NATIVE_DOUBLE, v) < 0) {
        rc = wc_fail(WC_EFORMAT, c->err, c->errlen, "%s: %s@%s: cannot be read", c->path, where, name);
    }
    H5Tclose(t);
    H5Sclose(s);
    H5Aclose(a);
    return rc;
}

/* String attribute: 1 found, 0 absent or not a string. */
static int attr_str(tctx *c, const char *name, char *out, size_t n) {
    const char *where = TD;
    out[0] = 0;
    hid_t a = open_attr(c->fid, name, &where);
    if (a < 0) return 0;
    hid_t t = H5Aget_type(a), s = H5Aget_space(a);
    int ok = 0;
    if (H5Tget_class(t) == H5T_STRING && H5Sget_simple_extent_npoints(s) == 1) {
        if (H5Tis_variable_str(t) > 0) {
            hid_t mt = H5Tcopy(H5T_C_S1);
            H5Tset_size(mt, H5T_VARIABLE);
            char *vs = NULL;
            if (H5Aread(a, mt, &vs) >= 0 && vs) {
                snprintf(out, n, "%s", vs);
                ok = 1;
            }
            if (vs) H5free_memory(vs);
            H5Tclose(mt);
        } else {
            size_t sz = H5Tget_size(t);
            if (sz > 0 && sz < 65536) {
                char *b = calloc(sz + 1, 1);
                if (b && H5Aread(a, t, b) >= 0) {
                    snprintf(out, n, "%s", b);
                    ok = 1;
                }
                free(b);
            }
        }
    }
    H5Tclose(t);
    H5Sclose(s);
    H5Aclose(a);
    /* trim trailing blanks (fixed-length space padding) */
    size_t k = strlen(out);
    while (k && (out[k - 1] == ' ')) out[--k] = 0;
    return ok;
}

/* ---- table fields ---- */

/* 1 when t is one of HDF5's standard number types (IEEE floats, 8-64-bit integers, either byte
 * order). Anything else in a tracker's file is a damaged type description, which HDF5's
 * converters trust (a damaged float layout overflows a buffer inside H5T__bit_get_d). */
static int std_number_type(hid_t t) {
    const hid_t std[] = {H5T_IEEE_F32LE, H5T_IEEE_F32BE, H5T_IEEE_F64LE, H5T_IEEE_F64BE, H5T_STD_I8LE,
                         H5T_STD_I8BE,   H5T_STD_U8LE,   H5T_STD_U8BE,   H5T_STD_I16LE, H5T_STD_I16BE,
                         H5T_STD_U16LE,  H5T_STD_U16BE,  H5T_STD_I32LE,  H5T_STD_I32BE, H5T_STD_U32LE,
                         H5T_STD_U32BE,  H5T_STD_I64LE,  H5T_STD_I64BE,  H5T_STD_U64LE, H5T_STD_U64BE};
    for (size_t i = 0; i < sizeof std / sizeof std[0]; i++)
        if (H5Tequal(t, std[i]) > 0) return 1;
    return 0;
}

/* Read numeric field name of the compound table into out[nrows] as doubles.
 * Returns 1 read, 0 absent, negative = error written. */
static int read_field(tctx *c, hid_t dset, hid_t ftype, const char *name, double *out) {
    int idx = H5Tget_member_index(ftype, name);
    if (idx < 0) return 0;
    hid_t mt = H5Tget_member_type(ftype, (unsigned)idx);
    H5T_class_t cls = H5Tget_class(mt);
    size_t msize = H5Tget_size(mt), off = H5Tget_member_offset(ftype, (unsigned)idx), tsize = H5Tget_size(ftype);
    int stdt = std_number_type(mt);
    H5Tclose(mt);
    /* HDF5 trusts the stored layout when converting; a damaged one must not reach H5Dread */
    if (msize == 0 || tsize == 0 || off > tsize || msize > tsize - off)
        return wc_fail(WC_EFORMAT, c->err, c->errlen, "%s: " TD ".%s: damaged table layout", c->path, name);
    if (cls != H5T_INTEGER && cls != H5T_FLOAT)
        return wc_fail(WC_EFORMAT, c->err, c->errlen, "%s: " TD ".%s: expected numbers, found %s", c->path, name,
                       cls == H5T_STRING ? "strings" : "a non-numeric type");
    if (!stdt)
        return wc_fail(WC_EFORMAT, c->err, c->errlen, "%s: " TD ".%s: not a standard number type (damaged type description)",
                       c->path, name);
    hid_t mem = H5Tcreate(H5T_COMPOUND, sizeof(double));
    herr_t e = -1;
    if (mem >= 0 && H5Tinsert(mem, name, 0, H5T_NATIVE_DOUBLE) >= 0)
        e = H5Dread(dset, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, out);
    if (mem >= 0) H5Tclose(mem);
    if (e < 0)
        return wc_fail(WC_EFORMAT, c->err, c->errlen, "%s: " TD ".%s: cannot be read (corrupt or truncated file)",
                       c->path, name);
    return 1;
}

/* A dataset whose extent promises far more data than the file stores is damaged (or a sparse
 * array of fill values, which no tracker writes): reading it would fill gigabytes with nothing.
 * deflate cannot compress by more than ~1032:1, so allow 1100x the stored bytes plus one chunk. */
static int check_extent(tctx *c, hid_t dset, const char *name, hsize_t nelem, size_t elsize) {
    hsize_t stored = H5Dget_storage_size(dset);
    double need = (double)nelem * (double)elsize, chunk = 0;
    hid_t pl = H5Dget_create_plist(dset);
    if (pl >= 0) {
        if (H5Pget_layout(pl) == H5D_CHUNKED) {
            hsize_t cd[8];
            int nd = H5Pget_chunk(pl, 8, cd);
            chunk = (double)elsize;
            for (int i = 0; i < nd; i++) chunk *= (double)cd[i];
        }
        H5Pclose(pl);
    }
    if (need > 1100.0 * (double)stored + chunk)
        return wc_fail(WC_EFORMAT, c->err, c->errlen,
                       "%s: %s: claims %.0f bytes of data but the file stores %llu (damaged dataset)", c->path, name,
                       need, (unsigned long long)stored);
    /* read as doubles: up to 8 bytes per element */
    if (need / (double)elsize * 8.0 > c->budget)
        return wc_fail(WC_ELIMIT, c->err, c->errlen, "%s: %s: %.0f elements need %.3g MB, over the memory limit of %.3g MB",
                       c->path, name, need / (double)elsize, need / (double)elsize * 8.0 / 1e6, c->budget / 1e6);
    return 0;
}

/* Tierpsy's /experiment_info: a scalar string dataset holding a JSON object (strain, sex,
 * stage, ...). Copies its "strain" into strain[n] when present; anything missing, damaged or
 * over 1 MB is ignored (the recording itself does not depend on it). */
static void read_experiment_info(const tctx *c, char *strain, size_t n) {
    hid_t fid = c->fid;
    tctx quiet = *c; /* a damaged /experiment_info is skipped, not an error */
    quiet.err = NULL;
    quiet.errlen = 0;
    if (H5Lexists(fid, "/experiment_info", H5P_DEFAULT) <= 0) return;
    hid_t d = H5Dopen2(fid, "/experiment_info", H5P_DEFAULT);
    if (d < 0) return;
    hid_t t = H5Dget_type(d), sp = H5Dget_space(d);
    char *text = NULL;
    if (t >= 0 && sp >= 0 && H5Tget_class(t) == H5T_STRING && H5Sget_simple_extent_npoints(sp) == 1) {
        if (H5Tis_variable_str(t) > 0) {
            hid_t mt = H5Tcopy(H5T_C_S1);
            H5Tset_size(mt, H5T_VARIABLE);
            char *v = NULL;
            if (H5Dread(d, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, &v) >= 0 && v) {
                if (strlen(v) < (1u << 20)) text = strdup(v);
                H5free_memory(v);
            }
            H5Tclose(mt);
        } else {
            size_t sz = H5Tget_size(t);
            if (sz > 0 && sz < (1u << 20) && check_extent(&quiet, d, "/experiment_info", 1, sz) == 0) {
                hid_t mt = H5Tcopy(H5T_C_S1);
                H5Tset_size(mt, sz + 1);
                H5Tset_strpad(mt, H5T_STR_NULLTERM);
                text = calloc(1, sz + 1);
                if (text && H5Dread(d, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, text) < 0) {
                    free(text);
                    text = NULL;
                }
                H5Tclose(mt);
            }
        }
    }
    if (sp >= 0) H5Sclose(sp);
    if (t >= 0) H5Tclose(t);
    H5Dclose(d);
    if (!text) return;
    yajl_val root = yajl_tree_parse(text, NULL, 0);
    const char *key[] = {"strain", NULL};
    yajl_val v = root ? yajl_tree_get(root, key, yajl_t_string) : NULL;
    if (v && YAJL_GET_STRING(v)) snprintf(strain, n, "%s", YAJL_GET_STRING(v));
    yajl_tree_free(root);
    free(text);
}

typedef struct {
    double ts;
    int row;
} trow;

static int cmp_trow(const void *a, const void *b) {
    const trow *u = a, *v = b;
    if (u->ts != v->ts) return u->ts < v->ts ? -1 : 1;
    return (u->row > v->row) - (u->row < v->row);
}

static int cmp_ll(const void *a, const void *b) {
    long long u = *(const long long *)a, v = *(const long long *)b;
    return (u > v) - (u < v);
}

static int is_microns(const char *u) {
    return strcmp(u, "micrometers") == 0 || strcmp(u, "microns") == 0 || strcmp(u, "micrometres") == 0 ||
           strcmp(u, "um") == 0;
}

/* ---- the read, stage by stage ------------------------------------------------------------------ */

/* Everything one read holds; every stage returns WC_OK or the error it wrote, and tread_free
 * releases whatever was opened or allocated by then. */
typedef struct tread {
    tctx c;
    const io_read_def *def;
    int featuresN;         /* /coordinates/skeletons (um) rather than /skeleton (pixels) */
    const char *skpath;
    hid_t td, tdtype, tdspace, sk, skspace, memspace;
    int nr;                                         /* table rows */
    double *wi, *tsr, *fno, *sid, *hs, *good;       /* table columns */
    int have_ts, have_fn, have_sid, have_hs, have_good;
    long long *uniq;                                /* the worms read, increasing */
    int nu;
    trow *rows;                                     /* the chosen worms' rows */
    long long *skidx;                               /* per frame of a worm: skeleton row, -1 = none */
    double fps, mpp, is_wt2, xy_factor;
    int have_tu, have_mpp, t_cal, xy_cal;
    char time_units[32], xy_units[32], ventral[32];
    hsize_t dims[3];                                /* skeletons, points, 2 */
    int npts;
    long long nsk;
    double *blk, *blk_all;                          /* skeletons read: one worm's range, or all */
} tread;

static void tread_free(tread *t) {
    free(t->wi);
    free(t->tsr);
    free(t->fno);
    free(t->sid);
    free(t->hs);
    free(t->good);
    free(t->uniq);
    free(t->rows);
    free(t->skidx);
    free(t->blk);
    free(t->blk_all);
    if (t->memspace >= 0) H5Sclose(t->memspace);
    if (t->skspace >= 0) H5Sclose(t->skspace);
    if (t->sk >= 0) H5Dclose(t->sk);
    if (t->tdspace >= 0) H5Sclose(t->tdspace);
    if (t->tdtype >= 0) H5Tclose(t->tdtype);
    if (t->td >= 0) H5Dclose(t->td);
    if (t->c.fid >= 0) H5Fclose(t->c.fid);
}

/* Open: an HDF5 file with a skeleton array and the /trajectories_data table (1-D, compound). */
static int open_file(tread *t) {
    const char *path = t->c.path;
    char *err = t->c.err;
    size_t errlen = t->c.errlen;
    if (H5Fis_hdf5(path) <= 0) return wc_fail(WC_EFORMAT, err, errlen, "%s: file: not an HDF5 file", path);
    t->c.fid = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (t->c.fid < 0)
        return wc_fail(WC_EFORMAT, err, errlen, "%s: file: cannot be opened as HDF5 (corrupt or truncated)", path);
    hid_t fid = t->c.fid;
    /* the headers of every object read below, before HDF5 decodes their attributes (h5_guard.c) */
    static const char *const objs[] = {TD, "/plate_worms", "/coordinates", "/coordinates/skeletons", "/skeleton",
                                       "/experiment_info", NULL};
    for (int i = 0; objs[i]; i++) {
        int grc = io_h5_check_object(path, fid, objs[i], err, errlen);
        if (grc) return grc;
    }
    if (H5Lexists(fid, "/coordinates", H5P_DEFAULT) > 0 && H5Lexists(fid, "/coordinates/skeletons", H5P_DEFAULT) > 0) {
        t->featuresN = 1;
        t->skpath = "/coordinates/skeletons";
    } else if (H5Lexists(fid, "/skeleton", H5P_DEFAULT) > 0) {
        t->skpath = "/skeleton";
    } else {
        return wc_fail(WC_ENOTFORMAT, err, errlen,
                       "%s: /coordinates/skeletons: missing, and no /skeleton either (not a Tierpsy featuresN or "
                       "skeletons file)", path);
    }
    if (H5Lexists(fid, TD, H5P_DEFAULT) <= 0) return wc_fail(WC_EFORMAT, err, errlen, "%s: " TD ": missing", path);
    t->td = H5Dopen2(fid, TD, H5P_DEFAULT);
    if (t->td < 0) return wc_fail(WC_EFORMAT, err, errlen, "%s: " TD ": not a dataset (or unreadable)", path);
    t->tdtype = H5Dget_type(t->td);
    t->tdspace = H5Dget_space(t->td);
    if (H5Tget_class(t->tdtype) != H5T_COMPOUND)
        return wc_fail(WC_EFORMAT, err, errlen, "%s: " TD ": expected a table (compound dataset)", path);
    if (H5Sget_simple_extent_ndims(t->tdspace) != 1)
        return wc_fail(WC_EFORMAT, err, errlen, "%s: " TD ": expected a 1-D table, found %d dimensions", path,
                       H5Sget_simple_extent_ndims(t->tdspace));
    hsize_t nr_h = 0;
    H5Sget_simple_extent_dims(t->tdspace, &nr_h, NULL);
    if (nr_h == 0) return wc_fail(WC_EVALUE, err, errlen, "%s: " TD ": no rows", path);
    if (nr_h > (hsize_t)INT32_MAX) return wc_fail(WC_EFORMAT, err, errlen, "%s: " TD ": too many rows", path);
    int rc = check_extent(&t->c, t->td, TD, nr_h, H5Tget_size(t->tdtype));
    if (rc == WC_OK && (double)nr_h * 9 * sizeof(double) > t->c.budget) /* the nine per-row arrays */
        rc = wc_fail(WC_ELIMIT, err, errlen, "%s: " TD ": %llu rows need %.3g MB, over the memory limit of %.3g MB", path,
                     (unsigned long long)nr_h, (double)nr_h * 72 / 1e6, t->c.budget / 1e6);
    t->nr = (int)nr_h;
    return rc;
}

/* The table's columns: worm index, timestamp_raw / frame_number, skeleton_id and the flags. */
static int read_table(tread *t) {
    const char *path = t->c.path;
    size_t nr = (size_t)t->nr;
    t->wi = malloc(nr * sizeof *t->wi);
    t->tsr = malloc(nr * sizeof *t->tsr);
    t->fno = malloc(nr * sizeof *t->fno);
    t->sid = malloc(nr * sizeof *t->sid);
    t->hs = malloc(nr * sizeof *t->hs);
    t->good = malloc(nr * sizeof *t->good);
    t->uniq = malloc(nr * sizeof *t->uniq);
    t->rows = malloc(nr * sizeof *t->rows);
    t->skidx = malloc(nr * sizeof *t->skidx);
    if (!t->wi || !t->tsr || !t->fno || !t->sid || !t->hs || !t->good || !t->uniq || !t->rows || !t->skidx)
        return wc_fail(WC_ENOMEM, t->c.err, t->c.errlen, "%s: " TD ": out of memory", path);
    int r = read_field(&t->c, t->td, t->tdtype, "worm_index_joined", t->wi);
    if (r < 0) return r;
    if (r == 0) return wc_fail(WC_EFORMAT, t->c.err, t->c.errlen, "%s: " TD ".worm_index_joined: missing", path);
    if ((t->have_ts = read_field(&t->c, t->td, t->tdtype, "timestamp_raw", t->tsr)) < 0) return t->have_ts;
    if ((t->have_fn = read_field(&t->c, t->td, t->tdtype, "frame_number", t->fno)) < 0) return t->have_fn;
    if ((t->have_sid = read_field(&t->c, t->td, t->tdtype, "skeleton_id", t->sid)) < 0) return t->have_sid;
    if ((t->have_hs = read_field(&t->c, t->td, t->tdtype, "has_skeleton", t->hs)) < 0) return t->have_hs;
    if ((t->have_good = read_field(&t->c, t->td, t->tdtype, "is_good_skel", t->good)) < 0) return t->have_good;
    if (!t->have_ts && !t->have_fn)
        return wc_fail(WC_EFORMAT, t->c.err, t->c.errlen, "%s: " TD ": no timestamp_raw or frame_number field", path);
    if (t->featuresN && !t->have_sid)
        return wc_fail(WC_EFORMAT, t->c.err, t->c.errlen, "%s: " TD ".skeleton_id: missing", path);
    return WC_OK;
}

/* The worms: every worm index of the table (increasing), or the one io_read_def.worm names. */
static int choose_worms(tread *t) {
    const char *path = t->c.path;
    int nu = 0;
    for (int i = 0; i < t->nr; i++) {
        double w = t->wi[i];
        if (!isfinite(w) || w != floor(w))
            return wc_fail(WC_EFORMAT, t->c.err, t->c.errlen, "%s: " TD ".worm_index_joined: row %d: %g is not a worm index",
                           path, i, w);
        if (w >= 0) t->uniq[nu++] = (long long)w;
    }
    qsort(t->uniq, (size_t)nu, sizeof *t->uniq, cmp_ll);
    int k = 0;
    for (int i = 0; i < nu; i++)
        if (k == 0 || t->uniq[i] != t->uniq[k - 1]) t->uniq[k++] = t->uniq[i];
    t->nu = nu = k;
    if (nu == 0)
        return wc_fail(WC_EVALUE, t->c.err, t->c.errlen, "%s: " TD ".worm_index_joined: no valid worm (all rows are -1)",
                       path);
    const io_read_def *def = t->def;
    if (!def || !def->worm) return WC_OK;
    char list[256];
    size_t o = 0;
    list[0] = 0;
    for (int i = 0; i < nu && o < sizeof list - 24; i++)
        o += (size_t)snprintf(list + o, sizeof list - o, "%s%lld", i ? ", " : "", t->uniq[i]);
    if (o >= sizeof list - 24) snprintf(list + o, sizeof list - o, ", ...");
    char *end;
    errno = 0;
    long long want = strtoll(def->worm, &end, 10);
    int found = 0;
    if (!*def->worm || *end || errno) found = -1;
    for (int i = 0; i < nu && found == 0; i++) found = t->uniq[i] == want;
    if (found != 1)
        return wc_fail(WC_EARG, t->c.err, t->c.errlen, "%s: " TD ".worm_index_joined: no worm '%s' (worms: %s)", path,
                       def->worm, list);
    t->uniq[0] = want;
    t->nu = 1;
    return WC_OK;
}

/* Units: fps (else expected_fps), microns_per_pixel, time_units, xy_units, ventral_side, is_WT2, and
 * Tierpsy's own rules for what counts as calibrated. */
static int read_units(tread *t) {
    tctx *c = &t->c;
    double v;
    t->fps = 1.0;
    t->mpp = t->is_wt2 = NAN;
    t->have_tu = attr_str(c, "time_units", t->time_units, sizeof t->time_units);
    int have_xu = attr_str(c, "xy_units", t->xy_units, sizeof t->xy_units);
    attr_str(c, "ventral_side", t->ventral, sizeof t->ventral);
    const char *fps_name = "fps", *fps_obj = TD, *mpp_obj = TD;
    int have_fps = attr_num(c, "fps", &v, &fps_obj);
    if (have_fps < 0) return have_fps;
    if (!have_fps) { /* Tierpsy: fps falls back to expected_fps */
        fps_name = "expected_fps";
        if ((have_fps = attr_num(c, "expected_fps", &v, &fps_obj)) < 0) return have_fps;
    }
    if (have_fps) {
        if (!isfinite(v) || v <= 0)
            return wc_fail(WC_EVALUE, c->err, c->errlen, "%s: %s@%s: %g is not a valid frame rate", c->path, fps_obj,
                           fps_name, v);
        t->fps = v;
    }
    t->have_mpp = attr_num(c, "microns_per_pixel", &v, &mpp_obj);
    if (t->have_mpp < 0) return t->have_mpp;
    if (t->have_mpp) {
        if (!isfinite(v) || v <= 0)
            return wc_fail(WC_EVALUE, c->err, c->errlen, "%s: %s@microns_per_pixel: %g is not a valid scale", c->path,
                           mpp_obj, v);
        t->mpp = v;
    }
    tctx cq = *c; /* is_WT2 is informational only: no error if it is not a number */
    cq.err = NULL;
    cq.errlen = 0;
    if (attr_num(&cq, "is_WT2", &v, NULL) == 1) t->is_wt2 = v;
    /* Tierpsy's defaults: fps = 1 means frames unless time_units says otherwise */
    t->t_cal = have_fps && (t->have_tu ? strcmp(t->time_units, "frames") != 0 : t->fps != 1.0);
    if (!t->t_cal) t->fps = 1.0;
    /* Tierpsy's read rule: xy_units if given, else micrometres unless microns_per_pixel is 1 */
    t->xy_cal = have_xu ? is_microns(t->xy_units) : (t->have_mpp && t->mpp != 1.0);
    t->xy_factor = 1.0;
    if (!t->featuresN && t->xy_cal) {
        if (!t->have_mpp)
            return wc_fail(WC_EFORMAT, c->err, c->errlen, "%s: " TD "@microns_per_pixel: missing (xy_units is '%s')",
                           c->path, t->xy_units);
        t->xy_factor = t->mpp;
    }
    return WC_OK;
}

/* The skeleton array: (skeletons, points, 2) of a standard number type, within the stored bytes. */
static int open_skeletons(tread *t) {
    const char *path = t->c.path, *skpath = t->skpath;
    char *err = t->c.err;
    size_t errlen = t->c.errlen;
    t->sk = H5Dopen2(t->c.fid, skpath, H5P_DEFAULT);
    if (t->sk < 0) return wc_fail(WC_EFORMAT, err, errlen, "%s: %s: not a dataset (or unreadable)", path, skpath);
    t->skspace = H5Dget_space(t->sk);
    hid_t sktype = H5Dget_type(t->sk);
    H5T_class_t skcls = H5Tget_class(sktype);
    int skstd = std_number_type(sktype);
    size_t es = H5Tget_size(sktype);
    H5Tclose(sktype);
    int rank = H5Sget_simple_extent_ndims(t->skspace);
    if (rank != 3)
        return wc_fail(WC_EFORMAT, err, errlen, "%s: %s: expected 3 dimensions (skeletons, points, 2), found %d", path,
                       skpath, rank);
    hsize_t *dims = t->dims;
    H5Sget_simple_extent_dims(t->skspace, dims, NULL);
    if (dims[2] != 2)
        return wc_fail(WC_EFORMAT, err, errlen, "%s: %s: last dimension is %llu, expected 2 (x, y)", path, skpath,
                       (unsigned long long)dims[2]);
    if (skcls != H5T_FLOAT && skcls != H5T_INTEGER)
        return wc_fail(WC_EFORMAT, err, errlen, "%s: %s: expected numbers, found %s", path, skpath,
                       skcls == H5T_STRING ? "strings" : "a non-numeric type");
    if (!skstd)
        return wc_fail(WC_EFORMAT, err, errlen, "%s: %s: not a standard number type (damaged type description)", path,
                       skpath);
    int rc = check_extent(&t->c, t->sk, skpath, dims[0] * dims[1] * dims[2], es);
    if (rc != WC_OK) return rc;
    if (dims[1] < 2)
        return wc_fail(WC_EVALUE, err, errlen, "%s: %s: %llu points per skeleton: a skeleton needs at least 2", path,
                       skpath, (unsigned long long)dims[1]);
    if (dims[1] > 100000) return wc_fail(WC_EFORMAT, err, errlen, "%s: %s: too large", path, skpath);
    t->npts = (int)dims[1];
    t->nsk = (long long)dims[0];
    return WC_OK;
}

/* Several worms: the skeleton array read once (the worms' skeletons interleave in
 * *_skeletons.hdf5, where a per-worm range would re-read most of it for every worm). */
static int read_all_skeletons(tread *t) {
    const char *path = t->c.path;
    if ((hsize_t)t->nsk * t->dims[1] * 2 > ((hsize_t)1 << 31))
        return wc_fail(WC_EFORMAT, t->c.err, t->c.errlen, "%s: %s: too many skeletons to read at once (choose a worm)",
                       path, t->skpath);
    t->blk_all = malloc((size_t)t->nsk * (size_t)t->npts * 2 * sizeof *t->blk_all);
    if (!t->blk_all) return wc_fail(WC_ENOMEM, t->c.err, t->c.errlen, "%s: %s: out of memory", path, t->skpath);
    if (H5Dread(t->sk, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, t->blk_all) < 0)
        return wc_fail(WC_EFORMAT, t->c.err, t->c.errlen, "%s: %s: cannot be read (corrupt or truncated file)", path,
                       t->skpath);
    return WC_OK;
}

/* A worm's rows (wr[nw]) in time order: timestamp_raw, or frame_number where it has NaN; equal
 * times keep the first row, as Tierpsy does. Returns the frames kept (<= max_frames) or < 0. */
static int order_rows(tread *t, long long wid, trow *wr, int nw) {
    int use_ts = t->have_ts;
    for (int i = 0; i < nw && use_ts; i++)
        if (!isfinite(t->tsr[wr[i].row])) use_ts = 0;
    if (!use_ts && !t->have_fn)
        return wc_fail(WC_EFORMAT, t->c.err, t->c.errlen,
                       "%s: " TD ".timestamp_raw: worm %lld: not finite, and no frame_number field", t->c.path, wid);
    for (int i = 0; i < nw; i++) {
        double ts = use_ts ? t->tsr[wr[i].row] : t->fno[wr[i].row];
        if (!isfinite(ts))
            return wc_fail(WC_EFORMAT, t->c.err, t->c.errlen, "%s: " TD ".frame_number: row %d: not a finite number",
                           t->c.path, wr[i].row);
        wr[i].ts = ts;
    }
    qsort(wr, (size_t)nw, sizeof *wr, cmp_trow);
    int k = 0;
    for (int i = 0; i < nw; i++)
        if (k == 0 || wr[i].ts != wr[k - 1].ts) wr[k++] = wr[i]; /* duplicates: the first row */
    if (t->def && t->def->max_frames > 0 && t->def->max_frames < k) k = t->def->max_frames;
    if ((hsize_t)k * t->dims[1] > (hsize_t)INT32_MAX)
        return wc_fail(WC_EFORMAT, t->c.err, t->c.errlen, "%s: %s: worm %lld: too large", t->c.path, t->skpath, wid);
    return k;
}

/* The skeleton row of each of the worm's frames (-1 = none) into skidx, and their range [*lo, *hi]. */
static int skeleton_rows(tread *t, const trow *wr, int nw, long long *lo, long long *hi) {
    *lo = *hi = -1;
    for (int i = 0; i < nw; i++) {
        int row = wr[i].row;
        double s = t->have_sid ? t->sid[row] : (double)row;
        if (t->have_hs && t->hs[row] == 0) s = -1;
        if (t->have_good && t->good[row] == 0) s = -1;
        if (!isfinite(s) || s != floor(s) || s < -1 || s >= (double)t->nsk)
            return wc_fail(WC_EFORMAT, t->c.err, t->c.errlen,
                           "%s: " TD ".skeleton_id: row %d: %g is outside %s (0..%lld, or -1)", t->c.path, row, s,
                           t->skpath, t->nsk - 1);
        long long si = (long long)s;
        if (si >= 0) {
            if (*lo < 0 || si < *lo) *lo = si;
            if (si > *hi) *hi = si;
        }
        t->skidx[i] = si;
    }
    return WC_OK;
}

/* One worm's skeleton rows lo..hi read into t->blk (a hyperslab of the array). */
static int read_range(tread *t, long long wid, long long lo, long long hi) {
    const char *path = t->c.path;
    hsize_t cnt = (hsize_t)(hi - lo + 1);
    if (cnt * t->dims[1] * 2 > ((hsize_t)1 << 31))
        return wc_fail(WC_EFORMAT, t->c.err, t->c.errlen, "%s: %s: worm %lld spans too many skeletons", path, t->skpath,
                       wid);
    free(t->blk);
    t->blk = malloc((size_t)cnt * (size_t)t->npts * 2 * sizeof *t->blk);
    if (!t->blk) return wc_fail(WC_ENOMEM, t->c.err, t->c.errlen, "%s: %s: out of memory", path, t->skpath);
    hsize_t start[3] = {(hsize_t)lo, 0, 0}, count[3] = {cnt, t->dims[1], 2};
    if (t->memspace >= 0) H5Sclose(t->memspace);
    t->memspace = -1;
    if (H5Sselect_hyperslab(t->skspace, H5S_SELECT_SET, start, NULL, count, NULL) < 0 ||
        (t->memspace = H5Screate_simple(3, count, NULL)) < 0 ||
        H5Dread(t->sk, H5T_NATIVE_DOUBLE, t->memspace, t->skspace, H5P_DEFAULT, t->blk) < 0)
        return wc_fail(WC_EFORMAT, t->c.err, t->c.errlen, "%s: %s: cannot be read (corrupt or truncated file)", path,
                       t->skpath);
    return WC_OK;
}

/* Worm wid (its rows wr[nw]) into w. */
static int read_worm(tread *t, long long wid, trow *wr, int nw, io_worm *w) {
    nw = order_rows(t, wid, wr, nw);
    if (nw < 0) return nw;
    long long lo, hi;
    int rc = skeleton_rows(t, wr, nw, &lo, &hi);
    if (rc != WC_OK) return rc;
    if (t->blk_all) lo = 0; /* index the whole array */
    else if (lo >= 0 && (rc = read_range(t, wid, lo, hi)) != WC_OK) return rc;
    if (io_worm_alloc(w, nw, t->npts) != WC_OK)
        return wc_fail(WC_ENOMEM, t->c.err, t->c.errlen, "%s: out of memory", t->c.path);
    snprintf(w->id, sizeof w->id, "%lld", wid);
    int npts = t->npts;
    for (int i = 0; i < nw; i++) {
        long long si = t->skidx[i];
        w->t[i] = wr[i].ts / t->fps;
        double *x = w->x + (size_t)i * npts, *y = w->y + (size_t)i * npts;
        if (si < 0) {
            for (int p = 0; p < npts; p++) x[p] = y[p] = NAN;
            continue;
        }
        const double *bb = (t->blk_all ? t->blk_all : t->blk) + (size_t)(si - lo) * npts * 2;
        for (int p = 0; p < npts; p++) {
            if (isinf(bb[2 * p]) || isinf(bb[2 * p + 1]))
                return wc_fail(WC_EVALUE, t->c.err, t->c.errlen, "%s: %s: skeleton %lld, point %d: infinite coordinate",
                               t->c.path, t->skpath, si, p);
            x[p] = bb[2 * p] * t->xy_factor;
            y[p] = bb[2 * p + 1] * t->xy_factor;
        }
    }
    io_blank_partial_frames(w);
    w->fps = t->fps;
    snprintf(w->head, sizeof w->head, "L"); /* Tierpsy: head = first index */
    if (strcmp(t->ventral, "clockwise") == 0) snprintf(w->ventral, sizeof w->ventral, "CW");
    else if (strcmp(t->ventral, "anticlockwise") == 0 || strcmp(t->ventral, "counterclockwise") == 0)
        snprintf(w->ventral, sizeof w->ventral, "CCW");
    else if (t->ventral[0]) snprintf(w->ventral, sizeof w->ventral, "?");
    return WC_OK;
}

/* Every chosen worm: its rows grouped (by worm index, in uniq's order), then read one by one. */
static int read_worms(tread *t, io_recording *rec) {
    int nsel = 0;
    for (int i = 0; i < t->nr; i++)
        if (t->wi[i] >= 0 && (t->nu > 1 || (long long)t->wi[i] == t->uniq[0])) {
            t->rows[nsel].row = i;
            t->rows[nsel].ts = t->wi[i]; /* group key for now */
            nsel++;
        }
    qsort(t->rows, (size_t)nsel, sizeof *t->rows, cmp_trow); /* by worm index, then row */
    int rc = io_rec_multi(rec, t->featuresN ? "tierpsy-featuresN" : "tierpsy-skeletons", t->nu);
    if (rc != WC_OK) return wc_fail(rc, t->c.err, t->c.errlen, "%s: out of memory", t->c.path);
    if (t->nu > 1 && t->nsk > 0 && (rc = read_all_skeletons(t)) != WC_OK) return rc;
    int g0 = 0;
    for (int wk = 0; wk < t->nu && rc == WC_OK; wk++) {
        int g1 = g0;
        while (g1 < nsel && (long long)t->wi[t->rows[g1].row] == t->uniq[wk]) g1++;
        rc = read_worm(t, t->uniq[wk], t->rows + g0, g1 - g0, &rec->worms[wk]);
        g0 = g1;
    }
    return rc;
}

/* Units as read, the strain from /experiment_info, and the metadata. */
static int finish(tread *t, io_recording *rec) {
    rec->t_to_s = 1.0 / t->fps;
    rec->xy_to_um = t->xy_factor;
    rec->t_uncalibrated = !t->t_cal;
    rec->xy_uncalibrated = !t->xy_cal;
    /* featuresN coordinates are already pixels x microns_per_pixel; skeletons files' we scaled */
    rec->um_per_px = !t->xy_cal ? 1.0 : t->have_mpp ? t->mpp : 0.0;
    snprintf(rec->units_t, sizeof rec->units_t, "%s", !t->t_cal ? "frames" : t->have_tu ? t->time_units : "");
    snprintf(rec->units_x, sizeof rec->units_x, "%s", t->featuresN ? (t->xy_cal ? "micrometers" : "pixels") : "pixels");
    snprintf(rec->units_y, sizeof rec->units_y, "%s", rec->units_x);
    read_experiment_info(&t->c, rec->strain, sizeof rec->strain);
    io_meta meta;
    io_meta_begin(&meta);
    wc_json_kstr(&meta.j, "software", "Tierpsy Tracker");
    if (t->nu == 1) wc_json_knum(&meta.j, "worm_index", (double)t->uniq[0]);
    wc_json_kbool(&meta.j, "time_calibrated", t->t_cal);
    wc_json_kbool(&meta.j, "xy_calibrated", t->xy_cal);
    if (t->t_cal) wc_json_knum(&meta.j, "fps", t->fps);
    if (t->have_mpp) wc_json_knum(&meta.j, "microns_per_pixel", t->mpp);
    if (t->ventral[0]) wc_json_kstr(&meta.j, "ventral_side", t->ventral);
    if (!isnan(t->is_wt2)) wc_json_kbool(&meta.j, "is_WT2", t->is_wt2 != 0);
    if (rec->strain[0]) wc_json_kstr(&meta.j, "strain", rec->strain);
    if (io_meta_end(&meta, rec) != WC_OK)
        return wc_fail(WC_ENOMEM, t->c.err, t->c.errlen, "%s: metadata: out of memory", t->c.path);
    return WC_OK;
}

int io_read_tierpsy(const char *path, const io_read_def *def, io_recording *rec, char *err, size_t errlen) {
    return io_locked_read(io_read_tierpsy_unlocked, path, def, rec, err, errlen);
}

int io_read_tierpsy_unlocked(const char *path, const io_read_def *def, io_recording *rec, char *err,
                             size_t errlen) {
    if (!path || !rec) return wc_fail(WC_EARG, err, errlen, "io_read_tierpsy: no file given");
    memset(rec, 0, sizeof *rec);
    FILE *fp = fopen(path, "rb");
    if (!fp) return wc_fail(WC_EOPEN, err, errlen, "%s: cannot open: %s", path, strerror(errno));
    fclose(fp);
    io_h5_state h5s; /* error printing off, no HDF5 shutdown at exit (h5_guard.c) */
    io_h5_begin(&h5s);
    tread t;
    memset(&t, 0, sizeof t);
    t.c = (tctx){path, err, errlen, -1, (double)io_limit_bytes(def, path)};
    t.def = def;
    t.td = t.tdtype = t.tdspace = t.sk = t.skspace = t.memspace = -1;
    int rc = open_file(&t);
    if (rc == WC_OK) rc = read_table(&t);
    if (rc == WC_OK) rc = choose_worms(&t);
    if (rc == WC_OK) rc = read_units(&t);
    if (rc == WC_OK) rc = open_skeletons(&t);
    if (rc == WC_OK) rc = read_worms(&t, rec);
    if (rc == WC_OK) rc = finish(&t, rec);
    tread_free(&t);
    io_h5_end(&h5s);
    if (rc != WC_OK) io_recording_free(rec);
    return rc;
}
