/* io_convert.c — a recording from any readable format to WCON, CSV skeletons or a Tierpsy-style
 * HDF5 file (io_convert: the pipeline of `wormcrawl convert`), and the frame window it keeps
 * (io_recording_window).
 *
 * Stages: read (io_read, with the worm and the frame cap of io_read_def) -> keep the worm asked
 * for -> keep the frames in [from_s, to_s] and at most max_frames -> write, atomically (wc_txn:
 * a temporary beside the output, renamed when complete; an output that is the input is refused).
 * The output format follows the output's extension unless given: .wcon/.json WCON (valid
 * against wcon_schema.json), .csv CSV skeletons (one worm), .hdf5/.h5 Tierpsy featuresN-style.
 */
#define _POSIX_C_SOURCE 200809L
#include "io/io.h"
#include "io/io_priv.h"

#include <strings.h>

io_convert_def io_convert_default_def(void) {
    io_convert_def d;
    memset(&d, 0, sizeof d);
    d.read = io_read_default_def();
    d.from_s = NAN;
    d.to_s = NAN;
    d.format = IO_OUT_AUTO;
    return d;
}

static int ends_with_ci(const char *s, const char *suffix) {
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcasecmp(s + n - m, suffix) == 0;
}

io_out_format io_out_format_for(const char *path) {
    if (ends_with_ci(path, ".wcon") || ends_with_ci(path, ".json")) return IO_OUT_WCON;
    if (ends_with_ci(path, ".csv")) return IO_OUT_CSV;
    if (ends_with_ci(path, ".hdf5") || ends_with_ci(path, ".h5")) return IO_OUT_TIERPSY;
    return IO_OUT_AUTO;
}

const char *io_out_format_name(io_out_format f) {
    switch (f) {
    case IO_OUT_WCON: return "wcon";
    case IO_OUT_CSV: return "csv";
    case IO_OUT_TIERPSY: return "tierpsy";
    default: return "auto";
    }
}

int io_recording_window(io_recording *rec, double from_s, double to_s, int max_frames, char *err,
                        size_t errlen) {
    if (!isnan(from_s) && !isnan(to_s) && !(from_s <= to_s))
        return wc_fail(WC_EARG, err, errlen, "--from %g s is after --to %g s", from_s, to_s);
    for (int i = 0; i < rec->nworms; i++) {
        io_worm *w = &rec->worms[i];
        int k = 0;
        for (int f = 0; f < w->nframes && (max_frames <= 0 || k < max_frames); f++) {
            if ((!isnan(from_s) && w->t[f] < from_s) || (!isnan(to_s) && w->t[f] > to_s)) continue;
            if (k != f) {
                w->t[k] = w->t[f];
                memmove(w->x + (size_t)k * w->npts, w->x + (size_t)f * w->npts, sizeof(double) * (size_t)w->npts);
                memmove(w->y + (size_t)k * w->npts, w->y + (size_t)f * w->npts, sizeof(double) * (size_t)w->npts);
                if (w->cx) w->cx[k] = w->cx[f];
                if (w->cy) w->cy[k] = w->cy[f];
                if (w->width_um)
                    memmove(w->width_um + (size_t)k * w->npts, w->width_um + (size_t)f * w->npts,
                            sizeof(double) * (size_t)w->npts);
            }
            k++;
        }
        if (k == 0) {
            if (isnan(from_s) && isnan(to_s))
                return wc_fail(WC_EVALUE, err, errlen, "worm %s has no frames", w->id);
            return wc_fail(WC_EVALUE, err, errlen, "worm %s has no frame between %g s and %g s (its times: %g .. %g s)",
                           w->id, isnan(from_s) ? -INFINITY : from_s, isnan(to_s) ? INFINITY : to_s,
                           w->nframes ? w->t[0] : NAN, w->nframes ? w->t[w->nframes - 1] : NAN);
        }
        w->nframes = k;
    }
    return WC_OK;
}

/* Keep only the worm with this id (the readers are asked for it; make sure that is all). */
static int keep_worm(io_recording *rec, const char *in, const char *id, char *err, size_t errlen) {
    int k = io_recording_find(rec, id);
    if (k < 0) {
        char ids[512] = "";
        size_t n = 0;
        for (int i = 0; i < rec->nworms && n + 70 < sizeof ids; i++)
            n += (size_t)snprintf(ids + n, sizeof ids - n, "%s%s", i ? ", " : "", rec->worms[i].id);
        return wc_error(WC_EARG, err, errlen, in, "--worm", "no worm '%s' (worms: %s)", id, ids[0] ? ids : "none");
    }
    for (int i = 0; i < rec->nworms; i++)
        if (i != k) io_worm_free(&rec->worms[i]);
    if (k != 0) rec->worms[0] = rec->worms[k];
    rec->nworms = 1;
    return WC_OK;
}

static int write_out(const io_recording *rec, io_out_format fmt, const char *out, wc_txn *t, char *err,
                     size_t errlen) {
    if (fmt == IO_OUT_TIERPSY) {
        const char *tmp = NULL;
        int rc = wc_txn_path(t, out, &tmp, err, errlen);
        if (rc == WC_OK) rc = io_write_tierpsy_named(rec, tmp, out, err, errlen);
        return rc;
    }
    FILE *f = NULL;
    int rc = wc_txn_file(t, out, &f, err, errlen);
    if (rc != WC_OK) return rc;
    if (fmt == IO_OUT_CSV) {
        if (rec->nworms != 1) {
            char ids[512] = "";
            size_t n = 0;
            for (int i = 0; i < rec->nworms && n + 70 < sizeof ids; i++)
                n += (size_t)snprintf(ids + n, sizeof ids - n, "%s%s", i ? ", " : "", rec->worms[i].id);
            return wc_error(WC_EARG, err, errlen, out, NULL,
                            "a CSV file holds one worm and the input has %d (%s): choose one with --worm",
                            rec->nworms, ids);
        }
        return io_write_csv(&rec->worms[0], wc_write_stdio, f, err, errlen);
    }
    return io_write_wcon(rec, wc_write_stdio, f, err, errlen);
}

int io_convert(const char *in, const char *out, const io_convert_def *def, io_convert_stats *st, char *err,
               size_t errlen) {
    io_convert_def dd = io_convert_default_def();
    if (!def) def = &dd;
    if (st) memset(st, 0, sizeof *st);
    if (!in || !out) return wc_fail(WC_EARG, err, errlen, "io_convert: no input or output given");
    io_out_format fmt = def->format != IO_OUT_AUTO ? def->format : io_out_format_for(out);
    if (fmt == IO_OUT_AUTO)
        return wc_error(WC_EARG, err, errlen, out, NULL,
                        "cannot tell the output format from the name (.wcon, .json, .csv, .hdf5 or .h5; or give --format)");
    io_read_def rd = def->read;
    int windowed = !isnan(def->from_s) || !isnan(def->to_s);
    if (windowed) rd.max_frames = 0; /* the cap counts frames inside the window */
    io_recording rec;
    int rc = io_read(in, &rd, &rec, err, errlen);
    if (rc != WC_OK) return rc;
    if (rc == WC_OK && def->read.worm) rc = keep_worm(&rec, in, def->read.worm, err, errlen);
    if (rc == WC_OK) {
        char e2[512] = "";
        rc = io_recording_window(&rec, def->from_s, def->to_s, windowed ? def->read.max_frames : 0, e2, sizeof e2);
        if (rc != WC_OK) wc_error(rc, err, errlen, in, NULL, "%s", e2);
    }
    if (rc == WC_OK) {
        wc_txn *t = wc_txn_begin();
        if (!t) rc = wc_fail(WC_ENOMEM, err, errlen, "out of memory");
        if (rc == WC_OK) rc = wc_txn_input(t, in);
        if (rc == WC_OK) rc = write_out(&rec, fmt, out, t, err, errlen);
        if (rc == WC_OK) rc = wc_txn_commit(t, err, errlen);
        else wc_txn_abort(t);
    }
    if (rc == WC_OK && st) {
        st->worms = rec.nworms;
        for (int i = 0; i < rec.nworms; i++) st->frames += rec.worms[i].nframes;
        snprintf(st->format, sizeof st->format, "%s", io_out_format_name(fmt));
    }
    io_recording_free(&rec);
    return rc;
}
