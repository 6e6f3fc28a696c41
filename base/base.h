/* base.h — the ground floor every wormcrawl module stands on (prefix wc_): one status code space
 * with one message formatter, atomic output files and directories, one JSON writer, a growable
 * byte buffer, a CSV record reader, a monotonic clock, path helpers, number formatting.
 * It knows nothing of worms; nothing here exits or prints.
 *
 * STATUS CODES. Every library function that can fail returns a wc_status: WC_OK (0) or one
 * negative WC_E* code, the same code space in every module (as SQLite's), plus a one-line
 * message written into a caller-supplied buffer (char *err, size_t errlen; err may be NULL or
 * errlen 0), shaped
 *
 *     FILE: place: what is wrong          e.g.  run.wcon: data[3] (id "1"): t is empty
 *
 * where FILE is the file the problem is in (or the module, "sim", "render", when there is no
 * file) and place the field, line, frame or key. The code says what kind of failure it is, the
 * message says where and why; callers decide by the code, never by the text.
 * The cause travels with the code: a function that fails because a function it called failed
 * returns that function's code unchanged and may put its own context in front of the message
 * (wc_wrap): scene_build of a scene whose replay file is truncated returns the reader's
 * WC_EFORMAT with "forward.scene: replay.file: omega.wcon: line 3, byte 9: ...".
 *
 * ATOMIC OUTPUT (wc_txn). A command's outputs are written as one transaction: each output file
 * or directory is first created under a temporary name beside its final one
 * ("PATH.tmpXXXXXX", mode 0666 / 0777 & ~umask, the umask read once per process); commit
 * closes every one (checking for write errors) and only then renames each into place; abort
 * (or a failed commit) removes every temporary. So a failure never leaves a half-written file
 * and never clobbers an old one. Outputs may be files written through a FILE*, files written
 * by name by another program (ffmpeg) or directories filled by the caller. "-" is stdout,
 * written directly. Writing through: an existing output that is not a regular file (a device,
 * a FIFO, /dev/stdout) is written directly; a symbolic link is followed and its target
 * replaced. An output that is the same file (device + inode) as a registered input
 * (wc_txn_input) is refused, so no command overwrites its own input.
 *
 * WRITERS are stb-style: bytes go to a wc_write_fn callback (a FILE*, a wc_buf, a test's
 * capture), so the library never decides where output goes.
 *
 * JSON (wc_json): one writer for every JSON text the project writes: compact, keys in the
 * order given, strings escaped once here (as yajl does: \" \\ \b \f \n \r \t, other control
 * bytes as \u00XX, UTF-8 passed through), numbers in one format: the shortest of %.15g, %.16g,
 * %.17g that reads back to the same double (so write -> read is exact), NaN and infinities as
 * null. Usage errors (a value where a key is expected, unbalanced close) and write errors are
 * remembered and returned by wc_json_end.
 */
#ifndef WORMCRAWL_BASE_H
#define WORMCRAWL_BASE_H

#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- status codes ------------------------------------------------------------------------- */

typedef enum wc_status {
    WC_OK = 0,
    WC_EARG = -1,       /* bad argument or parameter from the caller (NULL, out of range, unknown id) */
    WC_EOPEN = -2,      /* a file is missing or cannot be read */
    WC_EFORMAT = -3,    /* malformed content: syntax, shapes, types, unknown keys */
    WC_EVALUE = -4,     /* well-formed but unusable value (NaN where forbidden, too few frames, ...) */
    WC_ENOMEM = -5,     /* allocation failed */
    WC_EWRITE = -6,     /* output could not be written */
    WC_ENOTFORMAT = -7, /* the file is not of the format a reader reads (io tries the next one) */
    WC_ENOCONV = -8,    /* a solver did not converge */
    WC_EUNSTABLE = -9,  /* the simulation's health check stopped the run */
    WC_EODE = -10,      /* the physics engine (ODE) failed */
    WC_EGL = -11,       /* OSMesa / OpenGL failed */
    WC_EEXEC = -12,     /* a child process (ffmpeg) could not be started or failed */
    WC_ELIMIT = -13,    /* the input would need more frames or memory than the caller's limits allow
                           (io_read_def / rft_preproc_def limit_frames, limit_bytes) */
    WC_EINTR = -14      /* stopped by SIGINT / SIGTERM (wc_interrupt_install); nothing written */
} wc_status;

/* "WC_EFORMAT", ... ("WC_E?" for an unknown code). */
const char *wc_status_name(int code);
/* A short description: "malformed content", ... */
const char *wc_status_text(int code);

/* The one message formatter. Writes "file: place: what" into err (parts that are NULL or ""
 * are left out, with their ": "), as one printable line: control bytes (newlines included) and
 * bytes that are not valid UTF-8 — names and values a file put there — become \xNN
 * (wc_escape_line), and returns
 * code, so that `return wc_error(WC_EFORMAT, err, errlen, path, "t", "not a number");` works. */
int wc_error(int code, char *err, size_t errlen, const char *file, const char *place,
             const char *fmt, ...) __attribute__((format(printf, 6, 7)));
/* Rewrite control bytes, DEL and invalid UTF-8 in the NUL-terminated s (cap bytes of room) as
 * \xNN, in place, truncating at cap; valid UTF-8 is kept. (A fuzzed zip whose entry name held a
 * newline made a two-line message.) */
void wc_escape_line(char *s, size_t cap);
/* The same with a va_list. */
int wc_verror(int code, char *err, size_t errlen, const char *file, const char *place, const char *fmt,
              va_list ap);
/* The same with the whole message in fmt ("%s: line %d: ..."). */
int wc_fail(int code, char *err, size_t errlen, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
/* Put context in front of a callee's message: err = "file: place: cause" (cause may be err
 * itself, or NULL/"" for the description of code). Returns code, the callee's code. */
int wc_wrap(int code, char *err, size_t errlen, const char *file, const char *place,
            const char *cause);

/* Library version, "0.1.0" (WORMCRAWL_VERSION of wormcrawl.h). */
const char *wc_version(void);

/* ---- byte sinks ------------------------------------------------------------------------------ */

/* Byte sink: return 0 on success, non-zero to abort the write. */
typedef int (*wc_write_fn)(void *ctx, const void *data, size_t n);
/* A sink writing to a FILE* (ctx). */
int wc_write_stdio(void *file, const void *data, size_t n);

/* ---- growable buffer ------------------------------------------------------------------------- */

/* Bytes, always NUL-terminated once anything was put (s may be NULL while empty). An
 * allocation failure sets oom and makes further puts no-ops. Zero-initialise to start. */
typedef struct wc_buf {
    char *s;
    size_t n, cap;
    int oom;
} wc_buf;

/* Make room for n more bytes (plus the NUL); WC_OK or WC_ENOMEM. */
int wc_buf_reserve(wc_buf *b, size_t n);
void wc_buf_put(wc_buf *b, const void *data, size_t n);
void wc_buf_puts(wc_buf *b, const char *s);
void wc_buf_printf(wc_buf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* A wc_write_fn appending to a wc_buf (ctx); fails once the buffer is out of memory. */
int wc_buf_write(void *buf, const void *data, size_t n);
/* Hand the bytes over (caller frees; "" rather than NULL when empty; NULL after oom) and reset. */
char *wc_buf_take(wc_buf *b);
void wc_buf_free(wc_buf *b);

/* Read a whole file into b (NUL-terminated). WC_EOPEN (message "path: cannot open: why" or
 * "path: read error") or WC_ENOMEM. */
int wc_read_file(const char *path, wc_buf *b, char *err, size_t errlen);

/* ---- interrupts --------------------------------------------------------------------------- */

/* SIGINT and SIGTERM as a request to stop: after wc_interrupt_install (process-wide, for
 * programs: the library never installs it itself) the first signal only sets what
 * wc_interrupted returns (the signal number, 0 before any), so a long loop can stop at a safe
 * point and abort its transaction (movie_render returns WC_EINTR after removing its
 * temporaries); a second signal terminates the process at once. */
void wc_interrupt_install(void);
int wc_interrupted(void);

/* ---- atomic output: a transaction of files and directories --------------------------------- */

typedef struct wc_txn wc_txn; /* opaque */

/* A new, empty transaction (NULL when out of memory). */
wc_txn *wc_txn_begin(void);
/* Register an input: no output of this transaction may be the same file (device + inode).
 * A path that does not exist is ignored. WC_OK or WC_ENOMEM. */
int wc_txn_input(wc_txn *t, const char *path);
/* Add an output file written through *f ("-" = stdout, written directly). Errors: WC_EWRITE
 * "path: cannot create: why", WC_EARG "path: is the input file ..." / "path: is a directory". */
int wc_txn_file(wc_txn *t, const char *path, FILE **f, char *err, size_t errlen);
/* Add an output file another program writes by name: creates it empty and returns its temporary
 * name in *tmp (valid until commit or abort). */
int wc_txn_path(wc_txn *t, const char *path, const char **tmp, char *err, size_t errlen);
/* Add an output directory: creates an empty temporary directory and returns its name in *tmp.
 * At commit it replaces path, which must then be absent or an empty directory. */
int wc_txn_dir(wc_txn *t, const char *path, const char **tmp, char *err, size_t errlen);
/* Close every output (a write error fails the commit), then rename each into place in the order
 * they were added. Frees t whatever happens; on failure every temporary is removed. Errors:
 * WC_EWRITE "path: write failed", "path: cannot rename into place: why". */
int wc_txn_commit(wc_txn *t, char *err, size_t errlen);
/* Before any work: each output (NULL and "-" skipped) can be created (a temporary is made beside
 * it and removed; an existing device or FIFO is not opened) and none is one of the inputs
 * (device + inode, links followed). WC_OK, or WC_EARG "OUT: is an input of this command ..." /
 * WC_EWRITE "OUT: cannot create: why" in err. */
int wc_txn_check(const char *const *outs, int nout, const char *const *ins, int nin, char *err, size_t errlen);
/* Close and remove every temporary, free t (NULL is fine). */
void wc_txn_abort(wc_txn *t);
/* The permission bits a new file gets under this process's umask: 0666 & ~umask (read once). */
unsigned wc_file_mode(void);

/* ---- JSON writer ----------------------------------------------------------------------------- */

#define WC_JSON_DEPTH 64
#define WC_JSON_BUF 4096

/* Caller-owned writer state (stb-style; no allocation). Start it with wc_json_begin. */
typedef struct wc_json {
    wc_write_fn fn;
    void *ctx;
    int status;                          /* WC_OK, or the first error */
    int depth;                           /* open objects and arrays */
    unsigned char open[WC_JSON_DEPTH];   /* per level: '{' or '[' */
    unsigned char items[WC_JSON_DEPTH];  /* per level: items written so far (0 or 1) */
    int after_key;                       /* a key was written: a value comes next */
    int top;                             /* top-level values written */
    size_t n;
    char buf[WC_JSON_BUF];               /* bytes not yet given to fn */
} wc_json;

void wc_json_begin(wc_json *j, wc_write_fn fn, void *ctx);
/* Flush. WC_OK, WC_EWRITE (fn failed), WC_EARG (misuse, or objects left open). */
int wc_json_end(wc_json *j);
/* A JSON text built in memory (metadata fields, a command's document printed whole): open gives
 * the writer, take ends it and returns the text (malloc'd, "" when empty), or NULL on misuse or
 * out of memory; either way the buffer is freed. */
typedef struct wc_json_doc {
    wc_json j;
    wc_buf b;
} wc_json_doc;
wc_json *wc_json_doc_open(wc_json_doc *d);
char *wc_json_doc_take(wc_json_doc *d);
void wc_json_obj(wc_json *j);      /* { */
void wc_json_obj_end(wc_json *j);  /* } */
void wc_json_arr(wc_json *j);      /* [ */
void wc_json_arr_end(wc_json *j);  /* ] */
void wc_json_key(wc_json *j, const char *key);
void wc_json_str(wc_json *j, const char *s); /* NULL writes null */
void wc_json_strn(wc_json *j, const char *s, size_t n);
void wc_json_num(wc_json *j, double v);      /* the one number format; NaN/Inf write null */
void wc_json_int(wc_json *j, long long v);
void wc_json_bool(wc_json *j, int v);
void wc_json_null(wc_json *j);
/* A number token exactly as a source document wrote it (re-emitting parsed JSON). */
void wc_json_number_text(wc_json *j, const char *text, size_t n);
/* A JSON text (e.g. a file's metadata) as one value: checked with yajl first, then re-emitted
 * (numbers as written). Text that does not parse writes null and returns WC_EFORMAT. */
int wc_json_embed(wc_json *j, const char *json);
/* Key and value in one call. */
void wc_json_kstr(wc_json *j, const char *key, const char *s);
void wc_json_knum(wc_json *j, const char *key, double v);
void wc_json_kint(wc_json *j, const char *key, long long v);
void wc_json_kbool(wc_json *j, const char *key, int v);
/* Bytes between top-level values (e.g. "\n" after each object of a JSON-lines stream). */
void wc_json_raw(wc_json *j, const char *s, size_t n);

/* The one number format, into buf (WC_NUM_MAX bytes): shortest %.{15,16,17}g reading back to
 * v, '.' as decimal point whatever the locale. Returns the length. Non-finite: "nan", "inf",
 * "-inf" (JSON writes null instead). */
#define WC_NUM_MAX 32
int wc_fmt_num(char *buf, double v);

/* ---- CSV records ----------------------------------------------------------------------------- */

/* One record of RFC 4180 text: fields separated by commas, a field in double quotes may hold
 * commas, newlines and "" (a quote); a record ends at \n, \r\n or \r. Fields are NUL-terminated
 * copies, valid until the next read. Zero-initialise; free with wc_csv_free. */
typedef struct wc_csv {
    const char *p;  /* the next unread byte (set it to the text's start) */
    int line;       /* line number of the record just read (1-based; 0 before the first) */
    int next_line;  /* internal: line number at p */
    int n;          /* fields of the record just read */
    char **field;   /* [n] */
    int cap;
    wc_buf text;    /* internal: storage of the fields */
    size_t *off;    /* internal */
    int offcap;
} wc_csv;

/* Read the record at c->p: 1 read (c->n fields), 0 at the end of the text, WC_ENOMEM. */
int wc_csv_next(wc_csv *c);
void wc_csv_free(wc_csv *c);

/* ---- clock, paths, numbers ------------------------------------------------------------------- */

/* Monotonic clock, seconds (for timings only; never in results). */
double wc_now(void);
/* The last component of a path (a pointer into it). */
const char *wc_path_base(const char *path);
/* The directory part of a path: "." when it has none, "/" for "/x". WC_OK or WC_EARG (too long). */
int wc_path_dir(const char *path, char *out, size_t outlen);
/* dir/name (name itself when it is absolute or dir is "" or "."). WC_OK or WC_EARG (too long). */
int wc_path_join(const char *dir, const char *name, char *out, size_t outlen);
/* 1 when path names an existing directory. */
int wc_path_is_dir(const char *path);
/* 1 when path ends in ext (".wcon"), compared without case. */
int wc_path_has_ext(const char *path, const char *ext);
/* mkdir -p (mode 0777 & ~umask); WC_OK or WC_EWRITE (errno set). */
int wc_mkdirs(const char *path);

/* "Nice" numbers for scale bars and axis steps: 1, 2 or 5 (and 2.5 with WC_NICE_QUARTER) times
 * a power of ten, the one nearest to x (WC_NICE_NEAREST; a tie gives the smaller) or the largest
 * not above x (WC_NICE_FLOOR). 0 for x <= 0 or NaN. */
enum { WC_NICE_NEAREST = 0, WC_NICE_FLOOR = 1, WC_NICE_QUARTER = 2 };
double wc_nice(double x, unsigned flags);
/* A byte count: a number with an optional k/M/G/T suffix (powers of 1024; "B" / "iB" may follow),
 * or "auto" (0). WC_OK, or WC_EARG for anything else (nothing under 1 byte, no NaN). */
int wc_parse_size(const char *value, size_t *out);
/* A whole decimal number in [lo, hi] (the whole text: no sign-only, no trailing characters, no
 * overflow). WC_OK with *out set, or WC_EARG with *out untouched. */
int wc_parse_int(const char *s, int lo, int hi, int *out);
/* A finite number (strtod's syntax, the whole text). WC_OK with *out set, or WC_EARG untouched. */
int wc_parse_double(const char *s, double *out);

#ifdef __cplusplus
}
#endif
#endif
