/* cli_util_priv.h — helpers shared by the subcommands: the common RFT options, reading a worm,
 * JSON documents through base's writer. Exit codes follow commands_priv.h:
 * 0 ok, 1 runtime error (bad input data, unwritable output), 2 usage error. */
#ifndef WC_APP_CLI_UTIL_H
#define WC_APP_CLI_UTIL_H

#include <limits.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>

#include "app/cli_table_priv.h"
#include "base/base.h"
#include "io/io.h"
#include "rft/rft.h"
#include "wormcrawl.h"

/* ---- option parsing ------------------------------------------------------------------ */

/* Options common to the RFT commands (predict, fit). */
typedef struct cli_rft_opts {
    const char *worm;     /* --worm ID or NULL */
    int max_frames;       /* --frames N (0 = all) */
    const char *basis;    /* --basis FILE or NULL */
    double max_gap_s;     /* --max-gap S */
    int method;           /* --fit-method (rft_fit_method) */
    int body_frame;       /* --body-frame 1, --lab-frame 0, default -1 */
    int limit_frames;     /* --max-frames N: refuse more frames per worm, read or on the
                             preprocessing grid (default IO_DEFAULT_LIMIT_FRAMES) */
    size_t limit_bytes;   /* --max-memory SIZE: bytes any one decoded data set may take
                             (0 = automatic, relative to the input's size) */
    double fps;           /* --fps F (0 = the file's frame rate) */
    double um_per_px;     /* --um-per-px P (0 = the file's pixel size) */
    int min_frames;       /* --min-frames N (0 = every worm) */
    int uncalibrated_ok;  /* read frames / pixels as they are (info) */
} cli_rft_opts;

/* Defaults: all frames, 1 s gap limit, Brent, body frame only for posture-only input. */
cli_rft_opts cli_rft_opts_default(void);
/* Table rows of the common RFT options (cli_table_priv.h) for a cli_rft_opts at offset OFF in a
 * command's options struct, with the command's own help text H. */
extern const int cli_fit_methods[2];
#define CLI_ROW_WORM(OFF, H) \
    {"--worm", NULL, "ID", CLI_STR, (OFF) + offsetof(cli_rft_opts, worm), .flags = CLI_NONEMPTY, .expect = "worm id", .help = H}
#define CLI_ROW_FRAMES(OFF, H) {"--frames", NULL, "N", CLI_INT, (OFF) + offsetof(cli_rft_opts, max_frames), 2, INT_MAX, .help = H}
#define CLI_ROW_BASIS(OFF, H) \
    {"--basis", NULL, "FILE", CLI_STR, (OFF) + offsetof(cli_rft_opts, basis), .flags = CLI_NONEMPTY, .expect = "file name", .help = H}
#define CLI_ROW_MAX_GAP(OFF, H) \
    {"--max-gap", NULL, "S", CLI_DOUBLE, (OFF) + offsetof(cli_rft_opts, max_gap_s), 0, INFINITY, \
     .expect = "a number of seconds >= 0", .help = H}
#define CLI_ROW_FIT_METHOD(OFF) \
    {"--fit-method", NULL, "M", CLI_CHOICE, (OFF) + offsetof(cli_rft_opts, method), .choices = "brent|nelder-mead", \
     .values = cli_fit_methods, \
     .help = "brent (default; bounded search in log K, K in 1..1e6, a best K\n" \
             ">= 1e4 is reported as diverged) or nelder-mead (the reference's\n" \
             "fminsearch from K0 = 50, tolerances 1e-2)"}
/* "--max-memory 512M": a byte count with an optional k/M/G/T suffix (powers of 1024), or "auto". */
int cli_parse_size(void *field, const char *value, char *msg, size_t msglen);
#define CLI_ROW_MAX_FRAMES(OFF) \
    {"--max-frames", NULL, "N", CLI_INT, (OFF) + offsetof(cli_rft_opts, limit_frames), 1, INT_MAX, \
     .help = "refuse input with more than N frames per worm, read or after\n" \
             "filling gaps (default 10000000), before allocating for them"}
#define CLI_ROW_MAX_MEMORY(OFF) \
    {"--max-memory", NULL, "SIZE", CLI_CALL, (OFF) + offsetof(cli_rft_opts, limit_bytes), .fn = cli_parse_size, \
     .help = "refuse input whose decoded data (one array set: a file's\n" \
             "skeletons, a MAT or HDF5 variable, the frame grid) would need more\n" \
             "than SIZE bytes (k, M, G suffixes); default auto: 64 MiB + 64x\n" \
             "the file's size (the grid: 64 MiB + 32x the skeletons read)"}
/* The calibration overrides and the minimum track length (io_read_def's fps, um_per_px,
 * min_frames): three rows. */
#define CLI_ROWS_CALIB(OFF) \
    {"--fps", NULL, "F", CLI_DOUBLE, (OFF) + offsetof(cli_rft_opts, fps), 0, 1e6, CLI_LO_OPEN, \
     .expect = "a frame rate > 0 (1/s)", \
     .help = "the recording's frame rate, 1/s: required for a file in frame numbers\n" \
             "(uncalibrated Tierpsy: fps 1); else times are rescaled to it"}, \
    {"--um-per-px", NULL, "P", CLI_DOUBLE, (OFF) + offsetof(cli_rft_opts, um_per_px), 0, 1e6, CLI_LO_OPEN, \
     .expect = "a pixel size > 0 (um)", \
     .help = "pixel size, um: required for a file in pixels (uncalibrated\n" \
             "Tierpsy); replaces a Tierpsy file's microns_per_pixel"}, \
    {"--min-frames", NULL, "N", CLI_INT, (OFF) + offsetof(cli_rft_opts, min_frames), 1, INT_MAX, \
     .help = "leave out worms tracked for fewer than N frames (multi-worm files)"}
#define CLI_ROW_BODY_FRAME(OFF, H) {"--body-frame", NULL, NULL, CLI_FLAG, (OFF) + offsetof(cli_rft_opts, body_frame), .help = H}
#define CLI_ROW_LAB_FRAME(OFF, H) \
    {"--lab-frame", NULL, NULL, CLI_FLAG, (OFF) + offsetof(cli_rft_opts, body_frame), .flags = CLI_SET_ZERO, .help = H}
/* ---- reading ------------------------------------------------------------------------- */

/* A limit's message (WC_ELIMIT) gets the option that raises it appended. */
void cli_limit_hint(char *err, size_t errlen);
/* The io_read_def of the options: worm, frame limit, basis, calibration overrides, min frames. */
io_read_def cli_read_def(const cli_rft_opts *o);
/* io_read with the options' worm / frame limit / basis, calibration and limits. Returns WC_OK or
 * a WC_E* status, err filled (a limit's message says which option raises it). */
int cli_read(const char *path, const cli_rft_opts *o, io_recording *rec, char *err, size_t errlen);

/* ---- JSON on stdout ------------------------------------------------------------------ */

/* A command's JSON document: base's one writer (wc_json) into memory, printed whole at the end
 * (so a command that fails half-way prints no half document). */
typedef wc_json_doc cli_json;
/* Start a document; returns the writer to emit into. */
#define cli_json_open wc_json_doc_open
/* The text plus a newline to f, and free; 0, or -1 (misuse or a write error). */
int cli_json_close(cli_json *c, FILE *f);

#endif
