/* io_calib.c — what io_read does after any reader: the calibration overrides of io_read_def (a
 * frame rate, a pixel size), the refusal of uncalibrated input, and the minimum track length.
 *
 * Calibration is the reader's to describe and io's to apply, once, for every format: a reader says
 * what the file gave (times in frame numbers, coordinates in pixels, the pixel size it scaled
 * them with, or body-length units) in the io_recording's calibration fields, and
 * io_apply_read_def rescales. An uncalibrated file is never read silently as seconds and
 * micrometres: without the override it is refused with a message naming the override, unless the
 * caller asks to see the file as it is (uncalibrated_ok, e.g. `wormcrawl info`).
 *
 * --fps F rescales every worm's times by (its nominal frame rate) / F, so frame numbers (Tierpsy's
 * fps 1) become frame / F and a file in seconds at 25 Hz is stretched to F; the nominal rate is
 * the file's, else io_estimate_fps of the times. --um-per-px P rescales coordinates by
 * P / (the pixel size the file used: 1 for pixels, Tierpsy's microns_per_pixel for a calibrated
 * featuresN file), which is why a file in a length unit (WCON, CSV, Worm Tracker 2) or in body
 * lengths (eigenworms, kymograms) refuses it: it has no pixels to resize.
 */
#include "io/io_priv.h"

static void scale(double *v, size_t n, double s) {
    if (!v) return;
    for (size_t i = 0; i < n; i++) v[i] *= s;
}

int io_apply_read_def(const char *path, const io_read_def *def, io_recording *rec, char *err, size_t errlen) {
    io_read_def dd = io_read_default_def();
    if (!def) def = &dd;
    rec->fps_set = rec->um_per_px_set = NAN;
    double F = def->fps, P = def->um_per_px;
    if (F < 0 || !isfinite(F)) return wc_error(WC_EARG, err, errlen, path, "--fps", "%g is not a frame rate", F);
    if (P < 0 || !isfinite(P)) return wc_error(WC_EARG, err, errlen, path, "--um-per-px", "%g is not a pixel size", P);
    if (P > 0 && rec->posture_units)
        return wc_error(WC_EARG, err, errlen, path, "--um-per-px",
                        "the %s file gives postures in body lengths, not pixels (the body length sets the scale)",
                        rec->format);
    if (P > 0 && !rec->xy_uncalibrated && !(rec->um_per_px > 0))
        return wc_error(WC_EARG, err, errlen, path, "--um-per-px",
                        "coordinates are in %s, a length unit, not pixels: no pixel size to override",
                        rec->units_x[0] ? rec->units_x : "micrometres");
    if (!def->uncalibrated_ok && rec->t_uncalibrated && !(F > 0))
        return wc_error(WC_EVALUE, err, errlen, path, NULL,
                        "uncalibrated: times are frame numbers (the file gives no frame rate); give the frame "
                        "rate with --fps");
    if (!def->uncalibrated_ok && rec->xy_uncalibrated && !(P > 0))
        return wc_error(WC_EVALUE, err, errlen, path, NULL,
                        "uncalibrated: coordinates are pixels (the file gives no pixel size); give the pixel "
                        "size in micrometres with --um-per-px");
    /* minimum track length: checked before anything changes */
    int keep = 0, longest = 0;
    for (int i = 0; i < rec->nworms; i++) {
        if (rec->worms[i].nframes > longest) longest = rec->worms[i].nframes;
        keep += def->min_frames <= 0 || rec->worms[i].nframes >= def->min_frames;
    }
    if (keep == 0 && rec->nworms > 0)
        return wc_error(WC_EVALUE, err, errlen, path, "--min-frames",
                        "no worm has %d frames or more (the longest of %d has %d)", def->min_frames, rec->nworms,
                        longest);

    if (F > 0) {
        double s0 = NAN;
        for (int i = 0; i < rec->nworms; i++) {
            io_worm *w = &rec->worms[i];
            double f0 = w->fps > 0 ? w->fps : io_estimate_fps(w->t, w->nframes);
            if (f0 > 0) {
                double s = f0 / F;
                scale(w->t, (size_t)w->nframes, s);
                if (isnan(s0)) s0 = s;
            }
            w->fps = F;
        }
        if (!isnan(s0) && isfinite(rec->t_to_s)) rec->t_to_s *= s0;
        rec->t_uncalibrated = 0;
        rec->fps_set = F;
    }
    if (P > 0) {
        double s = P / (rec->um_per_px > 0 ? rec->um_per_px : 1.0);
        for (int i = 0; i < rec->nworms; i++) {
            io_worm *w = &rec->worms[i];
            size_t np = (size_t)w->nframes * (size_t)w->npts;
            scale(w->x, np, s);
            scale(w->y, np, s);
            scale(w->cx, (size_t)w->nframes, s);
            scale(w->cy, (size_t)w->nframes, s);
            scale(w->width_um, np, s);
            if (isfinite(w->length_um)) w->length_um *= s;
        }
        if (isfinite(rec->xy_to_um)) rec->xy_to_um *= s;
        rec->xy_uncalibrated = 0;
        rec->um_per_px = P;
        rec->um_per_px_set = P;
    }
    if (def->min_frames > 0 && keep < rec->nworms) {
        int k = 0;
        for (int i = 0; i < rec->nworms; i++) {
            if (rec->worms[i].nframes >= def->min_frames) rec->worms[k++] = rec->worms[i];
            else io_worm_free(&rec->worms[i]);
        }
        rec->worms_dropped = rec->nworms - k;
        rec->nworms = k;
    }
    return WC_OK;
}
