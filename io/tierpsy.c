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

    H5E_auto2_t old_fn = NULL;
    void *old_data = NULL;
    H5Eget_auto2(H5E_DEFAULT, &old_fn, &old_data);
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);

    tctx c = {path, err, errlen, -1};
    int rc = WC_OK;
    hid_t td = -1, tdtype = -1, tdspace = -1, sk = -1, skspace = -1, memspace = -1;
    double *wi = NULL, *tsr = NULL, *fno = NULL, *sid = NULL, *hs = NULL, *good = NULL, *blk = NULL, *blk_all = NULL;
    long long *uniq = NULL, *skidx = NULL;
    trow *rows = NULL;

    if (H5Fis_hdf5(path) <= 0) {
        rc = wc_fail(WC_EFORMAT, err, errlen, "%s: file: not an HDF5 file", path);
        goto done;
    }
    c.fid = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (c.fid < 0) {
        rc = wc_fail(WC_EFORMAT, err, errlen, "%s: file: cannot be opened as HDF5 (corrupt or truncated)", path);
        goto done;
    }
    int featuresN = 0;
    const char *skpath = NULL;
    if (H5Lexists(c.fid, "/coordinates", H5P_DEFAULT) > 0 &&
        H5Lexists(c.fid, "/coordinates/skeletons", H5P_DEFAULT) > 0) {
        featuresN = 1;
        skpath = "/coordinates/skeletons";
    } else if (H5Lexists(c.fid, "/skeleton", H5P_DEFAULT) > 0) {
        skpath = "/skeleton";
    } else {
        rc = wc_fail(WC_ENOTFORMAT, err, errlen,
                     "%s: /coordinates/skeletons: missing, and no /skeleton either (not a Tierpsy featuresN or "
                     "skeletons file)", path);
        goto done;
    }
    if (H5Lexists(c.fid, TD, H5P_DEFAULT) <= 0) {
        rc = wc_fail(WC_EFORMAT, err, errlen, "%s: " TD ": missing", path);
        goto done;
    }
    td = H5Dopen2(c.fid, TD, H5P_DEFAULT);
    if (td < 0) {
        rc = wc_fail(WC_EFORMAT, err, errlen, "%s: " TD ": not a dataset (or unreadable)", path);
        goto done;
    }
    tdtype = H5Dget_type(td);
    tdspace = H5Dget_space(td);
    if (H5Tget_class(tdtype) != H5T_COMPOUND) {
        rc = wc_fail(WC_EFORMAT, err, errlen, "%s: " TD ": expected a table (compound dataset)", path);
        goto done;
    }
    if (H5Sget_simple_extent_ndims(tdspace) != 1) {
        rc = wc_fail(WC_EFORMAT, err, errlen, "%s: " TD ": expected a 1-D table, found %d dimensions", path,
                     H5Sget_simple_extent_ndims(tdspace));
        goto done;
    }
    hsize_t nr_h = 0;
    H5Sget_simple_extent_dims(tdspace, &nr_h, NULL);
    if (nr_h == 0) {
        rc = wc_fail(WC_EVALUE, err, errlen, "%s: " TD ": no rows", path);
        goto done;
    }
    if (nr_h > (hsize_t)INT32_MAX) {
        rc = wc_fail(WC_EFORMAT, err, errlen, "%s: " TD ": too many rows", path);
        goto done;
    }
    if ((rc = check_extent(&c, td, TD, nr_h, H5Tget_size(tdtype))) != 0) goto done;
    int nr = (int)nr_h;
    wi = malloc((size_t)nr * sizeof *wi);
    tsr = malloc((size_t)nr * sizeof *tsr);
    fno = malloc((size_t)nr * sizeof *fno);
    sid = malloc((size_t)nr * sizeof *sid);
    hs = malloc((size_t)nr * sizeof *hs);
    good = malloc((size_t)nr * sizeof *good);
    uniq = malloc((size_t)nr * sizeof *uniq);
    rows = malloc((size_t)nr * sizeof *rows);
    skidx = malloc((size_t)nr * sizeof *skidx);
    if (!wi || !tsr || !fno || !sid || !hs || !good || !uniq || !rows || !skidx) {
        rc = wc_fail(WC_ENOMEM, err, errlen, "%s: " TD ": out of memory", path);
        goto done;
    }
    int r;
    if ((r = read_field(&c, td, tdtype, "worm_index_joined", wi)) < 0) { rc = r; goto done; }
    if (r == 0) {
        rc = wc_fail(WC_EFORMAT, err, errlen, "%s: " TD ".worm_index_joined: missing", path);
        goto done;
    }
    int have_ts, have_fn, have_sid, have_hs, have_good;
    if ((have_ts = read_field(&c, td, tdtype, "timestamp_raw", tsr)) < 0) { rc = have_ts; goto done; }
    if ((have_fn = read_field(&c, td, tdtype, "frame_number", fno)) < 0) { rc = have_fn; goto done; }
    if ((have_sid = read_field(&c, td, tdtype, "skeleton_id", sid)) < 0) { rc = have_sid; goto done; }
    if ((have_hs = read_field(&c, td, tdtype, "has_skeleton", hs)) < 0) { rc = have_hs; goto done; }
    if ((have_good = read_field(&c, td, tdtype, "is_good_skel", good)) < 0) { rc = have_good; goto done; }
    if (!have_ts && !have_fn) {
        rc = wc_fail(WC_EFORMAT, err, errlen, "%s: " TD ": no timestamp_raw or frame_number field", path);
        goto done;
    }
    if (featuresN && !have_sid) {
        rc = wc_fail(WC_EFORMAT, err, errlen, "%s: " TD ".skeleton_id: missing", path);
        goto done;
    }

    /* the worms present */
    int nu = 0;
    for (int i = 0; i < nr; i++) {
        if (!isfinite(wi[i]) || wi[i] != floor(wi[i])) {
            rc = wc_fail(WC_EFORMAT, err, errlen, "%s: " TD ".worm_index_joined: row %d: %g is not a worm index",
                         path, i, wi[i]);
            goto done;
        }
        if (wi[i] >= 0) uniq[nu++] = (long long)wi[i];
    }
    qsort(uniq, (size_t)nu, sizeof *uniq, cmp_ll);
    int k = 0;
    for (int i = 0; i < nu; i++)
        if (k == 0 || uniq[i] != uniq[k - 1]) uniq[k++] = uniq[i];
    nu = k;
    if (nu == 0) {
        rc = wc_fail(WC_EVALUE, err, errlen, "%s: " TD ".worm_index_joined: no valid worm (all rows are -1)", path);
        goto done;
    }
    char list[256];
    {
        size_t o = 0;
        list[0] = 0;
        for (int i = 0; i < nu && o < sizeof list - 24; i++)
            o += (size_t)snprintf(list + o, sizeof list - o, "%s%lld", i ? ", " : "", uniq[i]);
        if (o >= sizeof list - 24 && nu > 0) snprintf(list + o, sizeof list - o, ", ...");
    }
    /* which worms: the one asked for, else every worm in the file */
    long long want = -1;
    if (def && def->worm) {
        char *end;
        errno = 0;
        want = strtoll(def->worm, &end, 10);
        int found = 0;
        if (!*def->worm || *end || errno) found = -1;
        for (int i = 0; i < nu && found == 0; i++) found = uniq[i] == want;
        if (found != 1) {
            rc = wc_fail(WC_EARG, err, errlen, "%s: " TD ".worm_index_joined: no worm '%s' (worms: %s)", path,
                         def->worm, list);
            goto done;
        }
        uniq[0] = want;
        nu = 1;
    }

    /* units */
    double fps = 1.0, mpp = NAN, v;
    char time_units[32], xy_units[32], ventral[32];
    int have_tu = attr_str(&c, "time_units", time_units, sizeof time_units);
    int have_xu = attr_str(&c, "xy_units", xy_units, sizeof xy_units);
    attr_str(&c, "ventral_side", ventral, sizeof ventral);
    const char *fps_name = "fps", *fps_obj = TD, *mpp_obj = TD;
    int have_fps = attr_num(&c, "fps", &v, &fps_obj);
    if (have_fps < 0) { rc = have_fps; goto done; }
    if (!have_fps) { /* Tierpsy: fps falls back to expected_fps */
        fps_name = "expected_fps";
        if ((have_fps = attr_num(&c, "expected_fps", &v, &fps_obj)) < 0) { rc = have_fps; goto done; }
    }
    if (have_fps) {
        if (!isfinite(v) || v <= 0) {
            rc = wc_fail(WC_EVALUE, err, errlen, "%s: %s@%s: %g is not a valid frame rate", path, fps_obj, fps_name, v);
            goto done;
        }
        fps = v;
    }
    int have_mpp = attr_num(&c, "microns_per_pixel", &v, &mpp_obj);
    if (have_mpp < 0) { rc = have_mpp; goto done; }
    if (have_mpp) {
        if (!isfinite(v) || v <= 0) {
            rc = wc_fail(WC_EVALUE, err, errlen, "%s: %s@microns_per_pixel: %g is not a valid scale", path, mpp_obj, v);
            goto done;
        }
        mpp = v;
    }
    double is_wt2 = NAN;
    tctx cq = c; /* is_WT2 is informational only: no error if it is not a number */
    cq.err = NULL;
    cq.errlen = 0;
    if (attr_num(&cq, "is_WT2", &v, NULL) == 1) is_wt2 = v;
    /* Tierpsy's defaults: fps = 1 means frames unless time_units says otherwise */
    int t_cal = have_fps && (have_tu ? strcmp(time_units, "frames") != 0 : fps != 1.0);
    if (!t_cal) fps = 1.0;
    /* Tierpsy's read rule: xy_units if given, else micrometres unless microns_per_pixel is 1 */
    int xy_cal = have_xu ? is_microns(xy_units) : (have_mpp && mpp != 1.0);
    double xy_factor = 1.0;
    if (!featuresN && xy_cal) {
        if (!have_mpp) {
            rc = wc_fail(WC_EFORMAT, err, errlen, "%s: " TD "@microns_per_pixel: missing (xy_units is '%s')", path,
                         xy_units);
            goto done;
        }
        xy_factor = mpp;
    }

    /* skeleton array */
    sk = H5Dopen2(c.fid, skpath, H5P_DEFAULT);
    if (sk < 0) {
        rc = wc_fail(WC_EFORMAT, err, errlen, "%s: %s: not a dataset (or unreadable)", path, skpath);
        goto done;
    }
    skspace = H5Dget_space(sk);
    hid_t sktype = H5Dget_type(sk);
    H5T_class_t skcls = H5Tget_class(sktype);
    int skstd = std_number_type(sktype);
    H5Tclose(sktype);
    int rank = H5Sget_simple_extent_ndims(skspace);
    hsize_t dims[3] = {0, 0, 0};
    if (rank != 3) {
        rc = wc_fail(WC_EFORMAT, err, errlen, "%s: %s: expected 3 dimensions (skeletons, points, 2), found %d",
                     path, skpath, rank);
        goto done;
    }
    H5Sget_simple_extent_dims(skspace, dims, NULL);
    if (dims[2] != 2) {
        rc = wc_fail(WC_EFORMAT, err, errlen, "%s: %s: last dimension is %llu, expected 2 (x, y)", path, skpath,
                     (unsigned long long)dims[2]);
        goto done;
    }
    if (skcls != H5T_FLOAT && skcls != H5T_INTEGER) {
        rc = wc_fail(WC_EFORMAT, err, errlen, "%s: %s: expected numbers, found %s", path, skpath,
                     skcls == H5T_STRING ? "strings" : "a non-numeric type");
        goto done;
    }
    if (!skstd) {
        rc = wc_fail(WC_EFORMAT, err, errlen, "%s: %s: not a standard number type (damaged type description)", path,
                     skpath);
        goto done;
    }
    {
        hid_t st = H5Dget_type(sk);
        size_t es = H5Tget_size(st);
        H5Tclose(st);
        if ((rc = check_extent(&c, sk, skpath, dims[0] * dims[1] * dims[2], es)) != 0) goto done;
    }
    if (dims[1] < 2) {
        rc = wc_fail(WC_EVALUE, err, errlen, "%s: %s: %llu points per skeleton: a skeleton needs at least 2", path,
                     skpath, (unsigned long long)dims[1]);
        goto done;
    }
    if (dims[1] > 100000) {
        rc = wc_fail(WC_EFORMAT, err, errlen, "%s: %s: too large", path, skpath);
        goto done;
    }
    int npts = (int)dims[1];
    long long nsk = (long long)dims[0];

    /* all rows of the chosen worms, grouped by worm (in uniq's order), then each worm's in time
     * order */
    int nsel = 0;
    for (int i = 0; i < nr; i++)
        if (wi[i] >= 0 && (nu > 1 || (long long)wi[i] == uniq[0])) {
            rows[nsel].row = i;
            rows[nsel].ts = wi[i]; /* group key for now */
            nsel++;
        }
    qsort(rows, (size_t)nsel, sizeof *rows, cmp_trow); /* by worm index, then row */
    if ((rc = io_rec_multi(rec, featuresN ? "tierpsy-featuresN" : "tierpsy-skeletons", nu))) {
        rc = wc_fail(rc, err, errlen, "%s: out of memory", path);
        goto done;
    }
    /* several worms: read the skeleton array once (the worms' skeletons interleave in
     * *_skeletons.hdf5, where a per-worm range would re-read most of it for every worm) */
    if (nu > 1 && nsk > 0) {
        if ((hsize_t)nsk * dims[1] * 2 > ((hsize_t)1 << 31)) {
            rc = wc_fail(WC_EFORMAT, err, errlen, "%s: %s: too many skeletons to read at once (choose a worm)", path,
                         skpath);
            goto done;
        }
        blk_all = malloc((size_t)nsk * (size_t)npts * 2 * sizeof *blk_all);
        if (!blk_all) {
            rc = wc_fail(WC_ENOMEM, err, errlen, "%s: %s: out of memory", path, skpath);
            goto done;
        }
        if (H5Dread(sk, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, blk_all) < 0) {
            rc = wc_fail(WC_EFORMAT, err, errlen, "%s: %s: cannot be read (corrupt or truncated file)", path, skpath);
            goto done;
        }
    }
    int g0 = 0;
    for (int wk = 0; wk < nu; wk++) {
        long long wid = uniq[wk];
        int g1 = g0;
        while (g1 < nsel && (long long)wi[rows[g1].row] == wid) g1++;
        trow *wr = rows + g0;
        int nw = g1 - g0;
        g0 = g1;
        /* the worm's rows in time order: timestamp_raw, or frame_number where it has NaN */
        int use_ts = have_ts;
        for (int i = 0; i < nw && use_ts; i++)
            if (!isfinite(tsr[wr[i].row])) use_ts = 0;
        if (!use_ts && !have_fn) {
            rc = wc_fail(WC_EFORMAT, err, errlen, "%s: " TD ".timestamp_raw: worm %lld: not finite, and no frame_number field",
                         path, wid);
            goto done;
        }
        for (int i = 0; i < nw; i++) {
            double ts = use_ts ? tsr[wr[i].row] : fno[wr[i].row];
            if (!isfinite(ts)) {
                rc = wc_fail(WC_EFORMAT, err, errlen, "%s: " TD ".frame_number: row %d: not a finite number", path,
                             wr[i].row);
                goto done;
            }
            wr[i].ts = ts;
        }
        qsort(wr, (size_t)nw, sizeof *wr, cmp_trow);
        int k2 = 0;
        for (int i = 0; i < nw; i++)
            if (k2 == 0 || wr[i].ts != wr[k2 - 1].ts) wr[k2++] = wr[i]; /* duplicates: the first row */
        nw = k2;
        if (def && def->max_frames > 0 && def->max_frames < nw) nw = def->max_frames;
        if ((hsize_t)nw * dims[1] > (hsize_t)INT32_MAX) {
            rc = wc_fail(WC_EFORMAT, err, errlen, "%s: %s: worm %lld: too large", path, skpath, wid);
            goto done;
        }

        /* skeleton index of each frame (-1 = none) and the range to read */
        long long lo = -1, hi = -1;
        for (int i = 0; i < nw; i++) {
            int row = wr[i].row;
            double s = have_sid ? sid[row] : (double)row;
            if (have_hs && hs[row] == 0) s = -1;
            if (have_good && good[row] == 0) s = -1;
            if (!isfinite(s) || s != floor(s) || s < -1 || s >= (double)nsk) {
                rc = wc_fail(WC_EFORMAT, err, errlen, "%s: " TD ".skeleton_id: row %d: %g is outside %s (0..%lld, or -1)",
                             path, row, s, skpath, nsk - 1);
                goto done;
            }
            long long si = (long long)s;
            if (si >= 0) {
                if (lo < 0 || si < lo) lo = si;
                if (si > hi) hi = si;
            }
            skidx[i] = si;
        }
        free(blk);
        blk = NULL;
        if (blk_all) lo = 0; /* index the whole array */
        if (lo >= 0 && !blk_all) {
            hsize_t cnt = (hsize_t)(hi - lo + 1);
            if (cnt * dims[1] * 2 > ((hsize_t)1 << 31)) {
                rc = wc_fail(WC_EFORMAT, err, errlen, "%s: %s: worm %lld spans too many skeletons", path, skpath, wid);
                goto done;
            }
            blk = malloc((size_t)cnt * (size_t)npts * 2 * sizeof *blk);
            if (!blk) {
                rc = wc_fail(WC_ENOMEM, err, errlen, "%s: %s: out of memory", path, skpath);
                goto done;
            }
            hsize_t start[3] = {(hsize_t)lo, 0, 0}, count[3] = {cnt, dims[1], 2};
            if (memspace >= 0) H5Sclose(memspace);
            if (H5Sselect_hyperslab(skspace, H5S_SELECT_SET, start, NULL, count, NULL) < 0 ||
                (memspace = H5Screate_simple(3, count, NULL)) < 0 ||
                H5Dread(sk, H5T_NATIVE_DOUBLE, memspace, skspace, H5P_DEFAULT, blk) < 0) {
                rc = wc_fail(WC_EFORMAT, err, errlen, "%s: %s: cannot be read (corrupt or truncated file)", path,
                             skpath);
                goto done;
            }
        }

        io_worm *w = &rec->worms[wk];
        if (io_worm_alloc(w, nw, npts) != WC_OK) {
            rc = wc_fail(WC_ENOMEM, err, errlen, "%s: out of memory", path);
            goto done;
        }
        snprintf(w->id, sizeof w->id, "%lld", wid);
        for (int i = 0; i < nw; i++) {
            long long si = skidx[i];
            w->t[i] = wr[i].ts / fps;
            double *x = w->x + (size_t)i * npts, *y = w->y + (size_t)i * npts;
            if (si < 0) {
                for (int p = 0; p < npts; p++) x[p] = y[p] = NAN;
                continue;
            }
            const double *bb = (blk_all ? blk_all : blk) + (size_t)(si - lo) * npts * 2;
            for (int p = 0; p < npts; p++) {
                if (isinf(bb[2 * p]) || isinf(bb[2 * p + 1])) {
                    rc = wc_fail(WC_EVALUE, err, errlen, "%s: %s: skeleton %lld, point %d: infinite coordinate", path,
                                 skpath, si, p);
                    goto done;
                }
                x[p] = bb[2 * p] * xy_factor;
                y[p] = bb[2 * p + 1] * xy_factor;
            }
        }
        io_blank_partial_frames(w);
        w->fps = fps;
        snprintf(w->head, sizeof w->head, "L"); /* Tierpsy: head = first index */
        if (strcmp(ventral, "clockwise") == 0) snprintf(w->ventral, sizeof w->ventral, "CW");
        else if (strcmp(ventral, "anticlockwise") == 0 || strcmp(ventral, "counterclockwise") == 0)
            snprintf(w->ventral, sizeof w->ventral, "CCW");
        else if (ventral[0]) snprintf(w->ventral, sizeof w->ventral, "?");
    }
    rec->t_to_s = 1.0 / fps;
    rec->xy_to_um = xy_factor;
    rec->t_uncalibrated = !t_cal;
    rec->xy_uncalibrated = !xy_cal;
    /* featuresN coordinates are already pixels x microns_per_pixel; skeletons files' we scaled */
    rec->um_per_px = !xy_cal ? 1.0 : have_mpp ? mpp : 0.0;
    snprintf(rec->units_t, sizeof rec->units_t, "%s", !t_cal ? "frames" : have_tu ? time_units : "");
    snprintf(rec->units_x, sizeof rec->units_x, "%s", featuresN ? (xy_cal ? "micrometers" : "pixels") : "pixels");
    snprintf(rec->units_y, sizeof rec->units_y, "%s", rec->units_x);

    read_experiment_info(&c, rec->strain, sizeof rec->strain);
    io_meta meta;
    io_meta_begin(&meta);
    wc_json_kstr(&meta.j, "software", "Tierpsy Tracker");
    if (nu == 1) wc_json_knum(&meta.j, "worm_index", (double)uniq[0]);
    wc_json_kbool(&meta.j, "time_calibrated", t_cal);
    wc_json_kbool(&meta.j, "xy_calibrated", xy_cal);
    if (t_cal) wc_json_knum(&meta.j, "fps", fps);
    if (have_mpp) wc_json_knum(&meta.j, "microns_per_pixel", mpp);
    if (ventral[0]) wc_json_kstr(&meta.j, "ventral_side", ventral);
    if (!isnan(is_wt2)) wc_json_kbool(&meta.j, "is_WT2", is_wt2 != 0);
    if (rec->strain[0]) wc_json_kstr(&meta.j, "strain", rec->strain);
    if (io_meta_end(&meta, rec) != WC_OK) {
        rc = wc_fail(WC_ENOMEM, err, errlen, "%s: metadata: out of memory", path);
        goto done;
    }
    rc = WC_OK;

done:
    free(wi);
    free(tsr);
    free(fno);
    free(sid);
    free(hs);
    free(good);
    free(uniq);
    free(rows);
    free(skidx);
    free(blk);
    free(blk_all);
    if (memspace >= 0) H5Sclose(memspace);
    if (skspace >= 0) H5Sclose(skspace);
    if (sk >= 0) H5Dclose(sk);
    if (tdspace >= 0) H5Sclose(tdspace);
    if (tdtype >= 0) H5Tclose(tdtype);
    if (td >= 0) H5Dclose(td);
    if (c.fid >= 0) H5Fclose(c.fid);
    H5Eset_auto2(H5E_DEFAULT, old_fn, old_data);
    if (rc != WC_OK) io_recording_free(rec);
    return rc;
}
