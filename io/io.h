/* io.h — recordings in and out: WCON (streaming, yajl), Worm Tracker 2 .mat (libmatio),
 * Tierpsy HDF5, eigenworm amplitude files, NumPy kymograms, and CSV.
 *
 * Every reader fills an io_recording: per worm, a frame-major array of skeleton points in
 * lab-frame micrometres and times in seconds, whatever units the file used.
 * Errors: functions return WC_OK (0) or a negative WC_E* status (base/base.h), with a
 * one-line message "FILE: place: what is wrong" written to err (errlen bytes, may be 0).
 * Nothing here calls exit(); the caller owns every buffer it passes in and frees what a
 * reader allocates with io_recording_free().
 */
#ifndef WORMCRAWL_IO_H
#define WORMCRAWL_IO_H

#include <stddef.h>
#include <stdio.h>

#include "base/base.h"

#ifdef __cplusplus
extern "C" {
#endif

/* What a worm record holds. */
typedef enum {
    IO_HOLDS_SKELETON = 0, /* npts >= 2 points along the midline per frame */
    IO_HOLDS_CENTROID = 1, /* one point per frame (centroid-only tracker) */
    IO_HOLDS_PERIMETER = 2 /* only an outline (no midline): x/y hold the centroid if given */
} io_holds;
/* "skeleton", "centroid", "perimeter" (as `wormcrawl info` and the Python package name them). */
const char *io_holds_name(io_holds h);

/* One tracked animal. Arrays are frame-major: point p of frame f is x[f*npts + p]. */
typedef struct io_worm {
    char id[64];         /* worm id as a string (WCON "id"; "1" for single-worm formats) */
    int nframes;         /* number of time points */
    int npts;            /* points per frame (1 for a centroid-only record) */
    double *t;           /* [nframes] time, s (increasing); NaN never appears here */
    double *x, *y;       /* [nframes*npts] lab-frame position, um; NaN = no skeleton that frame */
    double *cx, *cy;     /* [nframes] centroid, um, when the file gives one (WCON cx/cy); else NULL */
    double *width_um;    /* [nframes*npts] body width across the midline at each point, um, when
                            known (simulated worms: twice the body radius); else NULL. The WCON
                            writer derives contours from it (io_worm_contour) */
    double fps;          /* nominal frame rate, 1/s (from the file, else median 1/dt; NaN if 1 frame) */
    double length_um;    /* mean body length from the file, um; NaN if the file has none */
    int posture_only;    /* 1 when the file has no lab-frame path (eigenworms, kymograms) */
    io_holds holds;      /* what x/y hold */
    int has_perimeter;   /* WCON: a perimeter (px/py or walk) was present */
    char head[8];        /* WCON "head": "L", "R", "?" or "" */
    char ventral[8];     /* WCON "ventral": "CW", "CCW", "?" or "" */
} io_worm;

/* A file read into memory. */
typedef struct io_recording {
    char format[24];        /* "wcon", "wt2-mat", "tierpsy-featuresN", "tierpsy-skeletons",
                               "eigenworm", "npy-kymogram", "csv" */
    int nworms;
    io_worm *worms;         /* [nworms] */
    char strain[128];       /* metadata strain or "" */
    char units_t[48];       /* units as read from the file ("" when the format fixes them) */
    char units_x[48];
    char units_y[48];
    double t_to_s;          /* factor applied to t to get seconds */
    double xy_to_um;        /* factor applied to x,y to get micrometres */
    char *metadata_json;    /* metadata as a compact JSON object text (malloc'd) or NULL */
    int nchunks;            /* WCON: number of files read (files.next chain), else 1 */
    /* Calibration, as the file gave it (readers set these; io_read applies the overrides of
     * io_read_def and then describes the result). */
    int t_uncalibrated;     /* 1: the file's times are frame numbers (no frame rate: Tierpsy's
                               fps 1 / time_units "frames"); t holds them unscaled */
    int xy_uncalibrated;    /* 1: coordinates are pixels (no pixel size: Tierpsy's
                               microns_per_pixel 1 / xy_units "pixels"); x, y hold them unscaled */
    double um_per_px;       /* the pixel size the file's coordinates were scaled with, um (Tierpsy's
                               microns_per_pixel; 1 while uncalibrated), 0 when the file gives
                               coordinates in a length unit (WCON, CSV, Worm Tracker 2) */
    int posture_units;      /* 1: coordinates are body lengths scaled by length_um (eigenworm
                               amplitudes, kymograms): no pixel size applies */
    double fps_set;         /* the --fps override applied (1/s), NaN when none */
    double um_per_px_set;   /* the --um-per-px override applied (um), NaN when none */
    int worms_dropped;      /* worms left out by io_read_def.min_frames */
} io_recording;

/* Options shared by the readers. */
typedef struct io_read_def {
    const char *worm;       /* worm id to keep (NULL = all); for Tierpsy the worm index, e.g. "3";
                               an id the file lacks is WC_EARG with the ids it has */
    int max_frames;         /* keep at most this many frames per worm (0 = all) */
    const char *eigen_basis;/* eigenworm basis .mat (NULL = look for eigenWorms.mat beside the file) */
    long long limit_frames; /* refuse (WC_ELIMIT) a worm with more frames than this, after
                               max_frames (default IO_DEFAULT_LIMIT_FRAMES; 0 = no limit) */
    size_t limit_bytes;     /* refuse (WC_ELIMIT) a file whose decoded data would need more bytes than
                               this, checked before the reader allocates them; 0 = automatic,
                               IO_AUTO_LIMIT_BYTES of the file's size (SIZE_MAX = no limit) */
    /* Calibration overrides, applied by io_read after any reader: */
    double fps;             /* frame rate, 1/s (0 = the file's): times are rescaled so that the
                               worm's nominal frame rate is fps (frame numbers become frame / fps) */
    double um_per_px;       /* pixel size, um (0 = the file's): coordinates the file gives in pixels
                               (or scaled from pixels, Tierpsy) are rescaled to this pixel size; a
                               file in a length unit or in body lengths is WC_EARG */
    int min_frames;         /* keep only worms with at least this many frames (0 = all); none left
                               is WC_EVALUE */
    int uncalibrated_ok;    /* 0 (default): a file in frames or pixels without the override is
                               WC_EVALUE naming it; 1: read as it is (t in frames, x in pixels,
                               flagged in t_uncalibrated / xy_uncalibrated), e.g. to describe it */
} io_read_def;

/* Default frame limit: 10 million frames per worm (3.8 days at 30 fps). */
#define IO_DEFAULT_LIMIT_FRAMES 10000000LL
/* Automatic memory limit for a file of file_bytes bytes: 64 MiB + 64x its size, at most 16 GiB.
 * Real recordings decode to 2-20x their size (compressed skeletons, eigenworm amplitudes rebuilt
 * into skeletons); a damaged size field or a decompression bomb asks for far more. */
#define IO_AUTO_LIMIT_BYTES(file_bytes)                                                  \
    ((double)(file_bytes) * 64.0 + 64.0 * 1048576.0 > 16.0 * 1073741824.0                \
         ? (size_t)(16.0 * 1073741824.0)                                                 \
         : (size_t)((double)(file_bytes) * 64.0 + 64.0 * 1048576.0))
/* The memory limit def sets for the file at path (resolves the automatic limit). */
size_t io_limit_bytes(const io_read_def *def, const char *path);


/* Defaults: all worms, all frames, basis found beside the file, the file's calibration,
 * uncalibrated files refused, the limits above. */
io_read_def io_read_default_def(void);

/* Apply def's overrides (fps, um_per_px), refusal of uncalibrated input and min_frames to a
 * recording a reader has just filled (io_read does this; path is for messages). WC_OK or a WC_E*
 * status with err filled (rec is then left as it was read). */
int io_apply_read_def(const char *path, const io_read_def *def, io_recording *rec, char *err, size_t errlen);

/* Frame rate from times, 1/s: 1 / the median step, refined when the times are rounded to a
 * resolution r (all multiples of 10^-k, k = 0..6) coarse against the step (median >= 3 r) and at
 * least 3/4 of the steps are one of two neighbouring multiples of r within r of the median (a
 * regular rate rounded down or up: 30 Hz at 0.01 s gives steps of 0.03 and 0.04 s, median alone
 * 33.3 Hz): then 1 / the mean of those steps, which leaves dropped frames out. Irregular times
 * keep the median. NaN with fewer than 2 frames or no positive step. */
double io_estimate_fps(const double *t, int n);

/* ---- recordings named on a command line (io/io_list.c) ---- */

typedef struct io_path_list {
    int n, cap;
    char **v;              /* [n] paths (malloc'd) */
    int skipped;           /* files in directories left out as wormcrawl's own outputs */
    char skipped_first[256]; /* the first of them, for a message */
} io_path_list;

/* Append the recordings `in` names to l: a file as it is (also one that does not exist: its read
 * then reports), a directory's recording files recursively in byte order of names, or a glob
 * pattern's matches. In directories, files wormcrawl writes itself are skipped (counted in
 * l->skipped): CSV files whose header is not the skeleton CSV's ("frame,t_s,...": path.csv and the
 * tables of fit, predict and sweep) and run's summary.json (a JSON object whose first key is
 * "scene"). WC_OK or WC_ENOMEM. */
int io_list_recordings(const char *in, io_path_list *l, char *err, size_t errlen);
void io_path_list_free(io_path_list *l);

/* Read any supported file, chosen by content and extension (.wcon/.json/.zip, .mat, .hdf5/.h5,
 * .npy, .csv; see io_readers). Fills rec (zeroed first); returns WC_OK or a WC_E* status.
 * Thread-safe: readers that call HDF5 or libmatio are serialised inside io (a process-wide lock),
 * so io_read may be called from parallel threads (the others then run in parallel). */
int io_read(const char *path, const io_read_def *def, io_recording *rec, char *err, size_t errlen);

/* A reader: same contract as io_read. */
typedef int (*io_read_fn)(const char *path, const io_read_def *def, io_recording *rec, char *err,
                          size_t errlen);

/* One entry of the reader table io_read dispatches on. */
typedef struct io_reader {
    const char *name;                      /* "wcon", "wt2-mat", "eigenworm", "tierpsy", ... */
    int (*sniff)(const unsigned char *head, size_t n); /* 1 when the first n (<= 128) bytes are
                                              this format's signature; NULL = no signature */
    const char *const *extensions;         /* NULL-terminated, e.g. {".wcon", ".json", ".zip"} */
    io_read_fn read;                       /* the reader (unlocked: io_read takes the lock) */
    int needs_lock;                        /* 1 = calls HDF5 / libmatio (serialised by io) */
} io_reader;

/* The reader table, in the order io_read tries it: by content (sniff) first, then by extension;
 * a reader that finds a file is not of its format returns WC_ENOTFORMAT and the next one tries. */
const io_reader *io_readers(int *n);
/* The first reader whose extensions match path (e.g. to pick recordings in a directory), or NULL. */
const io_reader *io_reader_for_extension(const char *path);

/* Format-specific readers (same contract as io_read; thread-safe in the same way). A file that is
 * readable but not of the reader's format gives WC_ENOTFORMAT. */
int io_read_wcon(const char *path, const io_read_def *def, io_recording *rec, char *err, size_t errlen);
int io_read_wt2_mat(const char *path, const io_read_def *def, io_recording *rec, char *err, size_t errlen);
int io_read_tierpsy(const char *path, const io_read_def *def, io_recording *rec, char *err, size_t errlen);
int io_read_eigenworm(const char *path, const io_read_def *def, io_recording *rec, char *err, size_t errlen);
/* The eigenworm basis of an eigenWorms.mat (variable eigenWorms, nbasis x nangles): *e
 * [nbasis * nangles] row-major (malloc'd). Under io's HDF5/matio lock. */
int io_read_eigen_basis(const char *path, double **e, int *nbasis, int *nangles, char *err, size_t errlen);
int io_read_npy_kymogram(const char *path, const io_read_def *def, io_recording *rec, char *err, size_t errlen);
/* Body length, um, given to posture-only records whose file has none (eigenworm amplitudes,
 * elegansbot kymograms): io_worm.length_um = this and metadata "body_length_is_default": true. */
#define IO_POSTURE_DEFAULT_LENGTH_UM 1000.0
/* CSV skeletons: header "frame,t_s,x0_um,y0_um,x1_um,y1_um,..."; one row per frame; empty = NaN. */
int io_read_csv(const char *path, const io_read_def *def, io_recording *rec, char *err, size_t errlen);

/* WCON from an in-memory buffer (no chunk following); name is used in messages. */
int io_read_wcon_buffer(const char *name, const char *buf, size_t len, const io_read_def *def,
                        io_recording *rec, char *err, size_t errlen);

/* The contour of frame f of a worm with widths (w->width_um): the midline offset by half the width
 * along its normals, as WCON's point perimeter wants it: the head tip first, one side to the tail
 * tip (index npts - 1, WCON's "ptail"), back along the other side, counterclockwise (x right, y
 * up); 2 npts - 2 points into px, py (caller-sized). Returns the number of points, 0 when the
 * frame has no skeleton or the worm no widths. */
int io_worm_contour(const io_worm *w, int f, double *px, double *py);

/* Free everything a reader allocated and zero the struct (safe on a zeroed struct). */
void io_recording_free(io_recording *rec);
/* Index of the worm with this id, or -1. */
int io_recording_find(const io_recording *rec, const char *id);

/* ---- writers: stb-style, bytes go to a wc_write_fn (base.h) so tests capture them in memory ---- */

/* Write a recording as WCON (units t=s, x=y=um), valid against wcon_schema.json. The metadata
 * (rec->metadata_json) must be a JSON object text or NULL: anything else is WC_EVALUE, never
 * silently dropped. */
int io_write_wcon(const io_recording *rec, wc_write_fn fn, void *ctx, char *err, size_t errlen);
/* Write one worm's skeletons as CSV (header "frame,t_s,x0_um,y0_um,..."). */
int io_write_csv(const io_worm *w, wc_write_fn fn, void *ctx, char *err, size_t errlen);
/* What rec (read from file) holds, as one JSON object into g: format, file, chunks, strain,
 * metadata, units (read, converted, overrides, factors), nworms and worms, each worm's object
 * from io_worm_write_json (io/io_info.c; the object of `wormcrawl info`). */
void io_recording_write_json(const io_recording *rec, const char *file, wc_json *g);
/* One worm as a JSON object into g: id, frames, points, what it holds, frames with a skeleton
 * and with a position, fps, duration, time gaps (steps over 1.5 frame intervals), NaN gaps,
 * head, ventral side, length (the file's, else the mean skeleton's), posture_only. */
void io_worm_write_json(const io_worm *w, wc_json *g);

/* Write a recording as a Tierpsy Tracker-style *_featuresN.hdf5 (io/tierpsy_write.c): skeletons
 * in /coordinates/skeletons (float32, um), one /trajectories_data row per worm and frame, fps and
 * calibration attributes, the strain in /experiment_info; readable by io_read and Tierpsy. Every
 * worm needs the same points per frame. HDF5 writes by name, so this takes a path (write to a
 * temporary and rename for an atomic file, as io_convert does). */
int io_write_tierpsy(const io_recording *rec, const char *path, char *err, size_t errlen);

/* ---- conversion (io/io_convert.c): the pipeline of `wormcrawl convert` ---- */

typedef enum {
    IO_OUT_AUTO = 0,   /* from the output's extension */
    IO_OUT_WCON = 1,   /* .wcon, .json */
    IO_OUT_CSV = 2,    /* .csv: skeletons of one worm */
    IO_OUT_TIERPSY = 3 /* .hdf5, .h5: Tierpsy featuresN-style */
} io_out_format;

typedef struct io_convert_def {
    io_read_def read;      /* worm to keep (NULL = all), max_frames (0 = all; counted inside the
                              time window), eigenworm basis */
    double from_s, to_s;   /* keep frames with from_s <= t <= to_s, s (NaN = open end) */
    io_out_format format;  /* IO_OUT_AUTO: from the output's name */
} io_convert_def;

typedef struct io_convert_stats {
    int worms, frames;     /* written */
    char format[16];       /* "wcon", "csv", "tierpsy" */
} io_convert_stats;

/* Defaults: every worm and frame, format from the output's name. */
io_convert_def io_convert_default_def(void);
/* The format an output name asks for (IO_OUT_AUTO when the extension says nothing). */
io_out_format io_out_format_for(const char *path);
const char *io_out_format_name(io_out_format f);
/* Keep each worm's frames with from_s <= t <= to_s (NaN = open), at most max_frames (0 = all),
 * in place. WC_EVALUE when a worm keeps no frame, WC_EARG when from_s > to_s. */
int io_recording_window(io_recording *rec, double from_s, double to_s, int max_frames, char *err,
                        size_t errlen);
/* Read in, keep the worm and frames asked for, write out in the format asked for, atomically
 * (nothing is left at out on failure; out may not be in). st may be NULL. */
int io_convert(const char *in, const char *out, const io_convert_def *def, io_convert_stats *st, char *err,
               size_t errlen);

/* Deprecated (transitional, for app/ until it moves to wc_txn of base/base.h, which this wraps):
 * one atomic output file. io_atomic_open creates "path.tmpXXXXXX" beside path ("-" = stdout);
 * commit renames it over path, abort deletes it. */
typedef struct io_atomic {
    FILE *f;
    wc_txn *txn;
} io_atomic;
int io_atomic_open(io_atomic *a, const char *path, char *err, size_t errlen);
int io_atomic_commit(io_atomic *a, char *err, size_t errlen);
void io_atomic_abort(io_atomic *a);

/* Table fields (the CSV of predict, fit, sweep): a text field, quoted (RFC 4180) when it holds
 * a comma, quote or newline (NULL writes nothing); a number as "%.10g", empty when NaN/Inf. */
void io_csv_field(FILE *f, const char *s);
void io_csv_num(FILE *f, double v);

/* Free a worm's arrays (t, x, y, cx, cy, width_um) and set them NULL; the struct stays. */
void io_worm_free(io_worm *w);
/* Keep only worm k of rec (freeing the others' arrays): rec then holds one worm. IO_EARG when k
 * is out of range. */
int io_recording_keep_worm(io_recording *rec, int k);

#ifdef __cplusplus
}
#endif
#endif
