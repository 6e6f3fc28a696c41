/* limits_priv.h — private to io/: the resource limits of io_read_def (limit_frames, limit_bytes),
 * checked by the readers before they allocate a worm's arrays. */
#ifndef WORMCRAWL_LIMITS_PRIV_H
#define WORMCRAWL_LIMITS_PRIV_H

#include "io/io.h"

#include <stdarg.h>
#include <stdio.h>

static inline int lim_fail(char *err, size_t errlen, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static inline int lim_fail(char *err, size_t errlen, const char *fmt, ...) {
    if (err && errlen) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err, errlen, fmt, ap);
        va_end(ap);
    }
    return WC_ELIMIT;
}

/* The limits of def (io_read_def.limit_frames, limit_bytes) for a worm of nframes x npts about
 * to be allocated from path: WC_OK, or WC_ELIMIT with "FILE: place: ..." in err. */
static inline int io_check_limits(const io_read_def *def, const char *path, const char *place, long long nframes,
                                  long long npts, char *err, size_t errlen) {
    long long lf = def ? def->limit_frames : IO_DEFAULT_LIMIT_FRAMES;
    if (lf > 0 && nframes > lf)
        return lim_fail(err, errlen, "%s: %s: %lld frames exceed the frame limit of %lld", path, place, nframes,
                       lf);
    double need = (double)nframes * ((double)npts * 2.0 + 1.0) * sizeof(double);
    double lim = (double)io_limit_bytes(def, path);
    if (need > lim)
        return lim_fail(err, errlen, "%s: %s: %lld frames of %lld points need %.3g MB, over the memory limit of %.3g MB",
                       path, place, nframes, npts, need / 1e6, lim / 1e6);
    return WC_OK;
}

#endif
