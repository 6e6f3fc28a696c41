/* io_info.c — what a recording holds, as JSON (io.h): the object of `wormcrawl info` for a
 * recording (format, file, strain, metadata, units read and converted, calibration) and for each
 * of its worms (frames, skeletons, positions, fps, time gaps, NaN gaps, head, ventral side,
 * length). */
#define _POSIX_C_SOURCE 200809L
#include "io/io.h"

#include <math.h>
#include <stdlib.h>

static void str_or_null(wc_json *g, const char *key, const char *s) {
    wc_json_key(g, key);
    wc_json_str(g, s && s[0] ? s : NULL);
}

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median_dt(const double *t, int n) {
    if (n < 2) return NAN;
    double *d = malloc(sizeof(double) * (size_t)(n - 1));
    if (!d) return NAN;
    for (int i = 0; i + 1 < n; i++) d[i] = t[i + 1] - t[i];
    qsort(d, (size_t)(n - 1), sizeof(double), cmp_double);
    double m = (n - 1) % 2 ? d[(n - 1) / 2] : 0.5 * (d[(n - 1) / 2 - 1] + d[(n - 1) / 2]);
    free(d);
    return m;
}

void io_worm_write_json(const io_worm *w, wc_json *g) {
    wc_json_obj(g);
    wc_json_key(g, "id");
    wc_json_str(g, w->id);
    wc_json_key(g, "frames");
    wc_json_int(g, w->nframes);
    wc_json_key(g, "points_per_frame");
    wc_json_int(g, w->npts);
    wc_json_key(g, "holds");
    wc_json_str(g, io_holds_name(w->holds));

    /* frames with a complete skeleton, and the mean polyline length over them */
    int nskel = 0, nany = 0;
    double len_sum = 0;
    /* runs of frames without any position (NaN rows), as in WT2 files */
    int first_any = -1, last_any = -1, nan_runs = 0, nan_frames = 0;
    double nan_longest = 0;
    for (int f = 0; f < w->nframes; f++) {
        const double *x = w->x + (size_t)f * w->npts, *y = w->y + (size_t)f * w->npts;
        int all = 1, any = 0;
        for (int p = 0; p < w->npts; p++) {
            if (isfinite(x[p]) && isfinite(y[p]))
                any = 1;
            else
                all = 0;
        }
        nany += any;
        if (any) {
            if (last_any >= 0 && f > last_any + 1) {
                nan_runs++;
                nan_frames += f - last_any - 1;
                nan_longest = fmax(nan_longest, w->t[f] - w->t[last_any]);
            }
            if (first_any < 0) first_any = f;
            last_any = f;
        }
        if (all && w->holds == IO_HOLDS_SKELETON && w->npts >= 2) {
            nskel++;
            for (int p = 0; p + 1 < w->npts; p++) len_sum += hypot(x[p + 1] - x[p], y[p + 1] - y[p]);
        }
    }
    wc_json_key(g, "frames_with_skeleton");
    wc_json_int(g, nskel);
    wc_json_key(g, "frames_with_position");
    wc_json_int(g, nany);
    wc_json_key(g, "has_centroid");
    wc_json_bool(g, w->cx != NULL && w->cy != NULL);
    wc_json_key(g, "has_perimeter");
    wc_json_bool(g, w->has_perimeter);

    wc_json_key(g, "fps");
    wc_json_num(g, w->fps);
    double dur = w->nframes > 0 ? w->t[w->nframes - 1] - w->t[0] : NAN;
    wc_json_key(g, "duration_s");
    wc_json_num(g, w->nframes > 0 ? dur : NAN);
    wc_json_key(g, "t_first_s");
    wc_json_num(g, w->nframes > 0 ? w->t[0] : NAN);
    wc_json_key(g, "t_last_s");
    wc_json_num(g, w->nframes > 0 ? w->t[w->nframes - 1] : NAN);

    /* time gaps: steps longer than 1.5 nominal frame intervals */
    double dt = (isfinite(w->fps) && w->fps > 0) ? 1.0 / w->fps : median_dt(w->t, w->nframes);
    int ngaps = 0;
    long missing = 0;
    double longest = 0;
    if (isfinite(dt) && dt > 0) {
        for (int f = 0; f + 1 < w->nframes; f++) {
            double step = w->t[f + 1] - w->t[f];
            if (step > 1.5 * dt) {
                ngaps++;
                if (step > longest) longest = step;
                missing += lround(step / dt) - 1;
            }
        }
    }
    wc_json_key(g, "time_gaps");
    wc_json_obj(g);
    wc_json_key(g, "count");
    wc_json_int(g, ngaps);
    wc_json_key(g, "longest_s");
    wc_json_num(g, longest);
    wc_json_key(g, "missing_frames");
    wc_json_int(g, missing);
    wc_json_obj_end(g);

    wc_json_key(g, "nan_gaps");
    wc_json_obj(g);
    wc_json_key(g, "count");
    wc_json_int(g, nan_runs);
    wc_json_key(g, "longest_s");
    wc_json_num(g, nan_longest);
    wc_json_key(g, "missing_frames");
    wc_json_int(g, nan_frames);
    wc_json_key(g, "leading_frames");
    wc_json_int(g, first_any < 0 ? w->nframes : first_any);
    wc_json_key(g, "trailing_frames");
    wc_json_int(g, last_any < 0 ? 0 : w->nframes - 1 - last_any);
    wc_json_obj_end(g);

    str_or_null(g, "head", w->head);
    str_or_null(g, "ventral", w->ventral);

    wc_json_key(g, "length_um");
    wc_json_obj(g);
    wc_json_key(g, "value");
    if (isfinite(w->length_um)) {
        wc_json_num(g, w->length_um);
        str_or_null(g, "source", "file");
    } else if (nskel > 0) {
        wc_json_num(g, len_sum / nskel);
        str_or_null(g, "source", "computed");
    } else {
        wc_json_num(g, NAN);
        str_or_null(g, "source", NULL);
    }
    wc_json_obj_end(g);

    wc_json_key(g, "posture_only");
    wc_json_bool(g, w->posture_only);
    wc_json_obj_end(g);
}

void io_recording_write_json(const io_recording *rec, const char *file, wc_json *g) {
    wc_json_obj(g);
    str_or_null(g, "format", rec->format);
    str_or_null(g, "file", file);
    wc_json_key(g, "chunks");
    wc_json_int(g, rec->nchunks);
    str_or_null(g, "strain", rec->strain);
    wc_json_key(g, "metadata");
    wc_json_embed(g, rec->metadata_json);

    wc_json_key(g, "units");
    wc_json_obj(g);
    wc_json_key(g, "read");
    wc_json_obj(g);
    str_or_null(g, "t", rec->units_t);
    str_or_null(g, "x", rec->units_x);
    str_or_null(g, "y", rec->units_y);
    wc_json_obj_end(g);
    wc_json_key(g, "converted");
    wc_json_obj(g);
    str_or_null(g, "t", rec->t_uncalibrated ? "frames" : "s"); /* uncalibrated: as the file gave it */
    str_or_null(g, "x", rec->xy_uncalibrated ? "pixels" : "um");
    str_or_null(g, "y", rec->xy_uncalibrated ? "pixels" : "um");
    wc_json_key(g, "calibrated");
    wc_json_bool(g, !rec->t_uncalibrated && !rec->xy_uncalibrated);
    wc_json_key(g, "fps_override");
    wc_json_num(g, rec->fps_set);
    wc_json_key(g, "um_per_px_override");
    wc_json_num(g, rec->um_per_px_set);
    wc_json_key(g, "t_to_s");
    wc_json_num(g, rec->t_to_s);
    wc_json_key(g, "xy_to_um");
    wc_json_num(g, rec->xy_to_um);
    wc_json_obj_end(g);
    wc_json_obj_end(g);

    wc_json_key(g, "nworms");
    wc_json_int(g, rec->nworms);
    wc_json_key(g, "worms");
    wc_json_arr(g);
    for (int i = 0; i < rec->nworms; i++) io_worm_write_json(&rec->worms[i], g);
    wc_json_arr_end(g);
    wc_json_obj_end(g);
}
