/* io_priv.h — private to io/: what the readers share. The lock that serialises HDF5 and
 * libmatio, the lock-free halves of the readers that need it (the public io_read_* functions
 * take the lock and call these; the reader table calls these under io_read's lock), and small
 * helpers: worm allocation with single-worm defaults, frame clean-up, the median frame rate. */
#ifndef WORMCRAWL_IO_PRIV_H
#define WORMCRAWL_IO_PRIV_H

#include "io/io.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Call fn with the process-wide HDF5/matio lock held. */
int io_locked_read(io_read_fn fn, const char *path, const io_read_def *def, io_recording *rec, char *err,
                   size_t errlen);
/* Take / release the same lock around other HDF5 calls (io_write_tierpsy). */
void io_hdf5_lock(void);
void io_hdf5_unlock(void);
/* io_write_tierpsy writing to path (a temporary) with messages naming name (the output). */
int io_write_tierpsy_named(const io_recording *rec, const char *path, const char *name, char *err,
                           size_t errlen);
/* The readers that call HDF5 / libmatio, without the lock. */
int io_read_wt2_mat_unlocked(const char *path, const io_read_def *def, io_recording *rec, char *err,
                             size_t errlen);
int io_read_eigenworm_unlocked(const char *path, const io_read_def *def, io_recording *rec, char *err,
                               size_t errlen);
int io_read_tierpsy_unlocked(const char *path, const io_read_def *def, io_recording *rec, char *err,
                             size_t errlen);

/* Allocate one worm of nframes x npts (t, x, y zeroed) with single-worm defaults: id "1", fps
 * and length NaN, holds a skeleton (a centroid for npts == 1). WC_OK or WC_ENOMEM. */
int io_worm_alloc(io_worm *w, int nframes, int npts);
/* Give rec one worm of nframes x npts and set its format tag. WC_OK or WC_ENOMEM. */
int io_rec_single(io_recording *rec, const char *format, int nframes, int npts);
/* Give rec nworms empty worms (allocate each with io_worm_alloc) and set its format tag. */
int io_rec_multi(io_recording *rec, const char *format, int nworms);
/* A frame with any non-finite coordinate holds no usable skeleton: make all of it NaN, so that
 * "x[f*npts] is NaN" is the one test for a missing frame. */
void io_blank_partial_frames(io_worm *w);
/* The metadata object of a recording, written with base's JSON writer: io_meta_begin opens the
 * object, io_meta_end closes it and hands the text to rec->metadata_json (WC_OK or WC_ENOMEM;
 * the buffer is freed either way). */
typedef struct io_meta {
    wc_buf buf;
    wc_json j;
} io_meta;
void io_meta_begin(io_meta *m);
int io_meta_end(io_meta *m, io_recording *rec);


#endif
