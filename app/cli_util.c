/* cli_util.c — helpers shared by the subcommands (see cli_util_priv.h). */
#define _POSIX_C_SOURCE 200809L
#include "app/cli_util_priv.h"

#include <stdlib.h>
#include <string.h>

/* ---- option parsing ------------------------------------------------------------------ */

const int cli_fit_methods[2] = {RFT_FIT_BRENT, RFT_FIT_NELDER_MEAD};

cli_rft_opts cli_rft_opts_default(void) {
    cli_rft_opts o;
    memset(&o, 0, sizeof o);
    o.max_gap_s = 1.0;
    o.method = RFT_FIT_BRENT;
    o.body_frame = -1;
    o.limit_frames = (int)IO_DEFAULT_LIMIT_FRAMES;
    o.limit_bytes = 0;
    return o;
}

int cli_parse_size(void *field, const char *value, char *msg, size_t msglen) {
    if (wc_parse_size(value, field) == WC_OK) return 0;
    snprintf(msg, msglen, "expected a size in bytes with an optional k/M/G/T suffix, or auto, got '%s'", value);
    return -1;
}

/* Say which option raises a limit the input ran into. */
void cli_limit_hint(char *err, size_t errlen) {
    size_t n = strlen(err);
    const char *h = strstr(err, "frame limit") ? " (raise it with --max-frames N)"
                    : strstr(err, "memory limit") ? " (raise it with --max-memory SIZE)" : "";
    if (n + strlen(h) < errlen) memcpy(err + n, h, strlen(h) + 1);
}

/* ---- reading ------------------------------------------------------------------------- */

io_read_def cli_read_def(const cli_rft_opts *o) {
    io_read_def d = io_read_default_def();
    if (o) {
        d.worm = o->worm;
        d.max_frames = o->max_frames;
        d.eigen_basis = o->basis;
        d.limit_frames = o->limit_frames;
        d.limit_bytes = o->limit_bytes;
        d.fps = o->fps;
        d.um_per_px = o->um_per_px;
        d.min_frames = o->min_frames;
        d.uncalibrated_ok = o->uncalibrated_ok;
    }
    return d;
}

int cli_read(const char *path, const cli_rft_opts *o, io_recording *rec, char *err, size_t errlen) {
    io_read_def d = cli_read_def(o);
    int rc = io_read(path, &d, rec, err, errlen);
    if (rc == WC_ELIMIT) cli_limit_hint(err, errlen);
    if (rc != WC_OK) return rc;
    /* Readers are asked for one worm; make sure that is what we got. */
    if (o && o->worm) {
        int k = io_recording_find(rec, o->worm);
        if (k < 0) {
            snprintf(err, errlen, "%s: --worm: no worm with id '%s'", path, o->worm);
            io_recording_free(rec);
            return WC_EARG;
        }
        io_recording_keep_worm(rec, k);
    }
    if (o && o->max_frames > 0) {
        /* Same for the frame limit: enforce it even if a reader ignores it. */
        for (int i = 0; i < rec->nworms; i++)
            if (rec->worms[i].nframes > o->max_frames) rec->worms[i].nframes = o->max_frames;
    }
    return WC_OK;
}

/* ---- JSON on stdout ------------------------------------------------------------------ */

int cli_json_close(cli_json *c, FILE *f) {
    char *s = wc_json_doc_take(c);
    int rc = s && fputs(s, f) != EOF && fputc('\n', f) != EOF && fflush(f) == 0 ? 0 : -1;
    free(s);
    return rc;
}
