/* cli_util.h — helpers shared by the subcommands: the common RFT options, reading a worm,
 * JSON output through yajl_gen, CSV quoting and wall-clock timing. Exit codes follow commands.h:
 * 0 ok, 1 runtime error (bad input data, unwritable output), 2 usage error. */
#ifndef WC_APP_CLI_UTIL_H
#define WC_APP_CLI_UTIL_H

#include <limits.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>

#include <yajl/yajl_gen.h>

#include "cli_table.h"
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
    double fps;           /* --fps F (0 = the file's frame rate) */
    double um_per_px;     /* --um-per-px P (0 = the file's pixel size) */
    int min_frames;       /* --min-frames N (0 = every worm) */
    int uncalibrated_ok;  /* read frames / pixels as they are (info) */
} cli_rft_opts;

/* Defaults: all frames, 1 s gap limit, Brent, body frame only for posture-only input. */
cli_rft_opts cli_rft_opts_default(void);
/* Table rows of the common RFT options (cli_table.h) for a cli_rft_opts at offset OFF in a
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

/* The io_read_def of the options: worm, frame limit, basis, calibration overrides, min frames. */
io_read_def cli_read_def(const cli_rft_opts *o);
/* io_read with the options' worm / frame limit / basis. Returns WC_OK or a WC_E* status, err filled. */
int cli_read(const char *path, const cli_rft_opts *o, io_recording *rec, char *err, size_t errlen);
/* Name of io_holds: "skeleton", "centroid", "perimeter". */
const char *cli_holds_name(io_holds h);
/* Preprocess a worm's skeletons for RFT with the options' gap limit. Checks that the worm holds
 * skeletons. Returns 0 or -1 with a one-line "FILE: worm ID: what" message in err. */
int cli_worm_track(const char *path, const io_worm *w, const cli_rft_opts *o, rft_track *tr,
                   char *err, size_t errlen);

/* ---- JSON ---------------------------------------------------------------------------- */

/* A generator writing compactly into memory (validate UTF-8 off; caller frees). */
yajl_gen cli_json_new(void);
/* Emit a string key (NUL-terminated). */
void cli_json_key(yajl_gen g, const char *key);
/* Emit a string value; NULL emits null. */
void cli_json_str(yajl_gen g, const char *s);
/* Emit a number with round-trip precision ("%.17g"); NaN and +-Inf emit null. */
void cli_json_num(yajl_gen g, double v);
/* Emit an integer. */
void cli_json_int(yajl_gen g, long long v);
/* Emit a boolean. */
void cli_json_bool(yajl_gen g, int v);
/* Re-emit an existing JSON text (e.g. a file's metadata) as a value; emits null and returns -1
 * when it does not parse. */
int cli_json_embed(yajl_gen g, const char *json);
/* Write the generated text plus a newline to f and free the generator; 0 on success. */
int cli_json_finish(yajl_gen g, FILE *f);

/* ---- misc ---------------------------------------------------------------------------- */

/* Write a CSV field, quoted (RFC 4180) when it holds a comma, quote or newline. */
void cli_csv_field(FILE *f, const char *s);
/* Write a number as a CSV field ("%.10g"); NaN/Inf give an empty field. */
void cli_csv_num(FILE *f, double v);
/* Monotonic wall clock, s. */
double cli_now(void);
/* The last path component of a path (pointer into it). */
const char *cli_basename(const char *path);

#endif
