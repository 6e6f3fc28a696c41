/* tierpsy_write.c — a recording as a Tierpsy Tracker-style *_featuresN.hdf5 (io_write_tierpsy).
 *
 * The layout our reader (tierpsy.c) and Tierpsy's own analysis read (docs/OUTPUTS.md):
 *   /coordinates/skeletons  float32 (n_skeletons, n_points, 2), micrometres, point 0 the head;
 *   /coordinates/widths     float32 (n_skeletons, n_points), the body's width at each point,
 *                           micrometres (as Tierpsy's featuresN files hold it), written when any
 *                           worm has widths (io_worm.width_um; NaN for a worm without);
 *   /trajectories_data      one row per worm and frame: worm_index_joined (int32),
 *                           frame_number (int32), timestamp_raw (float64, frames: t * fps),
 *                           skeleton_id (int32, the row of /coordinates/skeletons, -1 = none),
 *                           has_skeleton (uint8); its attributes fps, expected_fps,
 *                           time_units "seconds", microns_per_pixel 1, xy_units "micrometers",
 *                           ventral_side ("clockwise", "anticlockwise" or "unknown"), is_WT2 0;
 *   /experiment_info        a JSON string: {"strain": ...}.
 * Worm indices: the worms' ids when they all are distinct non-negative integers, else 1, 2, ...
 * in order. Every worm must have the same points per frame (the dataset is 3-d) and one frame
 * rate (timestamp_raw counts frames); a frame with a missing skeleton keeps its row with
 * skeleton_id -1. Coordinates are rounded to float32 (as Tierpsy stores them: ~1e-7 relative).
 *
 * HDF5 writes by file name, so this writer takes a path (not a byte callback); the caller makes
 * it atomic by passing a temporary name (io_convert does, through wc_txn_path). Runs under io's
 * HDF5 lock (serial HDF5 is not thread-safe). HDF5's own error printing is off meanwhile.
 */
#define _POSIX_C_SOURCE 200809L
#include "io/io.h"
#include "io/io_priv.h"

#include "io/hdf5_api_priv.h" /* HDF5 through dlopen, opened below on first use */

typedef struct {
    int32_t worm_index_joined;
    int32_t frame_number;
    double timestamp_raw;
    int32_t skeleton_id;
    uint8_t has_skeleton;
} tw_row;

#define WERR(code, ...) wc_error(code, err, errlen, name, NULL, __VA_ARGS__)

/* 1 when id is a decimal integer in [0, INT32_MAX]. */
static int int_id(const char *id, long *v) {
    if (!id[0]) return 0;
    char *end;
    long x = strtol(id, &end, 10);
    if (*end || x < 0 || x > INT32_MAX) return 0;
    *v = x;
    return 1;
}

static int complete(const io_worm *w, int f) {
    for (int p = 0; p < w->npts; p++)
        if (!isfinite(w->x[(size_t)f * w->npts + p]) || !isfinite(w->y[(size_t)f * w->npts + p])) return 0;
    return 1;
}

static herr_t set_attr_num(hid_t obj, const char *name, double v) {
    hid_t sp = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(obj, name, H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT);
    herr_t rc = a < 0 ? -1 : H5Awrite(a, H5T_NATIVE_DOUBLE, &v);
    if (a >= 0) H5Aclose(a);
    H5Sclose(sp);
    return rc;
}

static herr_t set_attr_str(hid_t obj, const char *name, const char *s) {
    hid_t sp = H5Screate(H5S_SCALAR), t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, strlen(s) > 0 ? strlen(s) : 1);
    hid_t a = H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
    herr_t rc = a < 0 ? -1 : H5Awrite(a, t, s);
    if (a >= 0) H5Aclose(a);
    H5Tclose(t);
    H5Sclose(sp);
    return rc;
}

/* The frame rate every worm is sampled at: the file's, else the median of the times. */
static double common_fps(const io_recording *rec) {
    double fps = NAN;
    for (int i = 0; i < rec->nworms && !isfinite(fps); i++) {
        const io_worm *w = &rec->worms[i];
        fps = w->fps > 0 && isfinite(w->fps) ? w->fps : io_estimate_fps(w->t, w->nframes);
    }
    return fps;
}

static int write_locked(const io_recording *rec, const char *path, const char *name, char *err, size_t errlen) {
    const int nw = rec->nworms;
    if (nw < 1) return WERR(WC_EVALUE, "the recording has no worms to write");
    const int npts = rec->worms[0].npts;
    for (int i = 0; i < nw; i++) {
        const io_worm *w = &rec->worms[i];
        if (w->holds != IO_HOLDS_SKELETON || w->npts < 2)
            return WERR(WC_EVALUE, "worm %s holds no skeletons (a Tierpsy file stores skeletons)", w->id);
        if (w->npts != npts)
            return WERR(WC_EVALUE, "worm %s has %d points per skeleton, worm %s %d: a Tierpsy file needs one "
                        "count (choose a worm with --worm)", w->id, w->npts, rec->worms[0].id, npts);
    }
    double fps = common_fps(rec);
    if (!(fps > 0 && isfinite(fps))) return WERR(WC_EVALUE, "no frame rate: fewer than two frames and none in the file");
    /* worm indices */
    long *idx = malloc(sizeof(long) * (size_t)nw);
    if (!idx) return WERR(WC_ENOMEM, "out of memory");
    int numeric = 1;
    for (int i = 0; i < nw && numeric; i++) {
        numeric = int_id(rec->worms[i].id, &idx[i]);
        for (int k = 0; k < i && numeric; k++) numeric = idx[k] != idx[i];
    }
    if (!numeric)
        for (int i = 0; i < nw; i++) idx[i] = i + 1;
    size_t nrows = 0, nsk = 0;
    for (int i = 0; i < nw; i++) {
        const io_worm *w = &rec->worms[i];
        nrows += (size_t)w->nframes;
        for (int f = 0; f < w->nframes; f++) nsk += (size_t)complete(w, f);
    }
    if (nrows > INT32_MAX || nsk > INT32_MAX) {
        free(idx);
        return WERR(WC_EVALUE, "too many frames for int32 indices");
    }
    tw_row *rows = calloc(nrows ? nrows : 1, sizeof *rows);
    float *sk = malloc(sizeof(float) * 2 * (size_t)npts * (nsk ? nsk : 1));
    int any_width = 0;
    for (int i = 0; i < nw; i++) any_width |= rec->worms[i].width_um != NULL;
    float *wd = any_width ? malloc(sizeof(float) * (size_t)npts * (nsk ? nsk : 1)) : NULL;
    if (!rows || !sk || (any_width && !wd)) {
        free(idx);
        free(rows);
        free(sk);
        free(wd);
        return WERR(WC_ENOMEM, "out of memory");
    }
    size_t r = 0, s = 0;
    for (int i = 0; i < nw; i++) {
        const io_worm *w = &rec->worms[i];
        for (int f = 0; f < w->nframes; f++, r++) {
            double ts = w->t[f] * fps;
            rows[r].worm_index_joined = (int32_t)idx[i];
            rows[r].timestamp_raw = ts;
            rows[r].frame_number = (int32_t)fmax(fmin(llround(ts), INT32_MAX), INT32_MIN);
            if (complete(w, f)) {
                rows[r].skeleton_id = (int32_t)s;
                rows[r].has_skeleton = 1;
                for (int p = 0; p < npts; p++) {
                    sk[(s * npts + p) * 2] = (float)w->x[(size_t)f * npts + p];
                    sk[(s * npts + p) * 2 + 1] = (float)w->y[(size_t)f * npts + p];
                    if (wd) wd[s * npts + p] = w->width_um ? (float)w->width_um[(size_t)f * npts + p] : NAN;
                }
                s++;
            } else {
                rows[r].skeleton_id = -1;
            }
        }
    }
    free(idx);

    int rc = WC_OK;
    hid_t fid = -1, dcpl = -1, rt = -1, sp = -1, td = -1, g = -1, ds = -1;
    fid = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (fid < 0) {
        rc = WERR(WC_EWRITE, "HDF5 cannot create the file");
        goto done;
    }
    dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_obj_track_times(dcpl, 0); /* no time stamps inside: the same input gives the same bytes */
    rt = H5Tcreate(H5T_COMPOUND, sizeof(tw_row));
    H5Tinsert(rt, "worm_index_joined", HOFFSET(tw_row, worm_index_joined), H5T_STD_I32LE);
    H5Tinsert(rt, "frame_number", HOFFSET(tw_row, frame_number), H5T_STD_I32LE);
    H5Tinsert(rt, "timestamp_raw", HOFFSET(tw_row, timestamp_raw), H5T_IEEE_F64LE);
    H5Tinsert(rt, "skeleton_id", HOFFSET(tw_row, skeleton_id), H5T_STD_I32LE);
    H5Tinsert(rt, "has_skeleton", HOFFSET(tw_row, has_skeleton), H5T_STD_U8LE);
    hsize_t d1 = nrows;
    sp = H5Screate_simple(1, &d1, NULL);
    td = H5Dcreate2(fid, "/trajectories_data", rt, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    if (td < 0 || (nrows && H5Dwrite(td, rt, H5S_ALL, H5S_ALL, H5P_DEFAULT, rows) < 0)) {
        rc = WERR(WC_EWRITE, "/trajectories_data: HDF5 write failed");
        goto done;
    }
    const char *ven = rec->worms[0].ventral;
    const char *ventral = !strcmp(ven, "CW") ? "clockwise" : !strcmp(ven, "CCW") ? "anticlockwise" : "unknown";
    if (set_attr_num(td, "fps", fps) < 0 || set_attr_num(td, "expected_fps", fps) < 0 ||
        set_attr_str(td, "time_units", "seconds") < 0 || set_attr_num(td, "microns_per_pixel", 1.0) < 0 ||
        set_attr_str(td, "xy_units", "micrometers") < 0 || set_attr_str(td, "ventral_side", ventral) < 0 ||
        set_attr_num(td, "is_WT2", 0.0) < 0) {
        rc = WERR(WC_EWRITE, "/trajectories_data: HDF5 cannot write the unit attributes");
        goto done;
    }
    H5Sclose(sp);
    hsize_t d3[3] = {nsk, (hsize_t)npts, 2};
    sp = H5Screate_simple(3, d3, NULL);
    g = H5Gcreate2(fid, "/coordinates", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    ds = g < 0 ? -1 : H5Dcreate2(fid, "/coordinates/skeletons", H5T_IEEE_F32LE, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    if (ds < 0 || (nsk && H5Dwrite(ds, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, sk) < 0)) {
        rc = WERR(WC_EWRITE, "/coordinates/skeletons: HDF5 write failed");
        goto done;
    }
    if (wd) {
        H5Sclose(sp);
        sp = H5Screate_simple(2, d3, NULL); /* (n_skeletons, n_points) */
        hid_t wds = H5Dcreate2(fid, "/coordinates/widths", H5T_IEEE_F32LE, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
        int bad = wds < 0 || (nsk && H5Dwrite(wds, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, wd) < 0);
        if (wds >= 0) H5Dclose(wds);
        if (bad) {
            rc = WERR(WC_EWRITE, "/coordinates/widths: HDF5 write failed");
            goto done;
        }
    }
    {
        /* /experiment_info: {"strain": ...} through the one JSON writer */
        wc_json_doc doc;
        wc_json *j = wc_json_doc_open(&doc);
        wc_json_obj(j);
        wc_json_kstr(j, "strain", rec->strain[0] ? rec->strain : NULL);
        wc_json_obj_end(j);
        char *text = wc_json_doc_take(&doc);
        if (text) {
            hid_t es = H5Screate(H5S_SCALAR), et = H5Tcopy(H5T_C_S1);
            H5Tset_size(et, strlen(text));
            hid_t ed = H5Dcreate2(fid, "/experiment_info", et, es, H5P_DEFAULT, dcpl, H5P_DEFAULT);
            if (ed < 0 || H5Dwrite(ed, et, H5S_ALL, H5S_ALL, H5P_DEFAULT, text) < 0)
                rc = WERR(WC_EWRITE, "/experiment_info: HDF5 write failed");
            if (ed >= 0) H5Dclose(ed);
            H5Tclose(et);
            H5Sclose(es);
            free(text);
        } else {
            rc = WERR(WC_ENOMEM, "out of memory");
        }
    }
done:
    if (ds >= 0) H5Dclose(ds);
    if (g >= 0) H5Gclose(g);
    if (td >= 0) H5Dclose(td);
    if (sp >= 0) H5Sclose(sp);
    if (rt >= 0) H5Tclose(rt);
    if (dcpl >= 0) H5Pclose(dcpl);
    if (fid >= 0 && H5Fclose(fid) < 0 && rc == WC_OK) rc = WERR(WC_EWRITE, "HDF5 cannot close the file");
    free(rows);
    free(sk);
    free(wd);
    return rc;
}

int io_write_tierpsy_named(const io_recording *rec, const char *path, const char *name, char *err,
                           size_t errlen) {
    if (!rec || !path) return wc_fail(WC_EARG, err, errlen, "io_write_tierpsy: no recording or file name");
    char lerr[512];
    if (io_hdf5_load(lerr, sizeof lerr) != WC_OK)
        return wc_error(WC_EOPEN, err, errlen, name ? name : path, NULL, "%s", lerr);
    io_hdf5_lock();
    H5E_auto2_t fn;
    void *data;
    H5Eget_auto2(H5E_DEFAULT, &fn, &data);
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    int rc = write_locked(rec, path, name ? name : path, err, errlen);
    H5Eset_auto2(H5E_DEFAULT, fn, data);
    io_hdf5_unlock();
    return rc;
}

int io_write_tierpsy(const io_recording *rec, const char *path, char *err, size_t errlen) {
    return io_write_tierpsy_named(rec, path, path, err, errlen);
}
