/* wcon_priv.h — private to io/: what the layers of the WCON reader share (see io/wcon_read.c for
 * the layers): the growable arrays, a record staged from the events, the per-worm accumulation,
 * the reader and per-file parse state, and the functions each layer offers the others. */
#ifndef WORMCRAWL_WCON_PRIV_H
#define WORMCRAWL_WCON_PRIV_H

#include "io/io.h"
#include "io/wcon_fast_priv.h"
#include "io/wcon_number_priv.h"
#include "io/wcon_units_priv.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <yajl/yajl_gen.h>
#include <yajl/yajl_parse.h>
#include "io/zip_api_priv.h" /* libzip through dlopen: read_zip opens it (io_zip_load) */

#define WCON_CHUNK (64 * 1024)
#define WCON_MAX_FILES 100000

/* ---- growable arrays ------------------------------------------------------------------ */

#define VEC_TYPE(T, name)                                                           \
    typedef struct {                                                                \
        T *v;                                                                       \
        size_t n, cap;                                                              \
    } name;                                                                         \
    static inline int name##_reserve(name *a, size_t need) {                        \
        if (need <= a->cap) return 0;                                               \
        size_t nc = a->cap ? a->cap : 64;                                           \
        while (nc < need) {                                                         \
            if (nc > SIZE_MAX / 4 / sizeof(T)) return -1;                           \
            nc *= 2;                                                                \
        }                                                                           \
        T *q = realloc(a->v, nc * sizeof(T));                                       \
        if (!q) return -1;                                                          \
        a->v = q;                                                                   \
        a->cap = nc;                                                                \
        return 0;                                                                   \
    }                                                                               \
    static inline int name##_push(name *a, T x) {                                   \
        if (a->n == a->cap && name##_reserve(a, a->n + 1)) return -1;               \
        a->v[a->n++] = x;                                                           \
        return 0;                                                                   \
    }                                                                               \
    static inline int name##_append(name *a, const T *x, size_t k) {                \
        if (k == 0) return 0;                                                       \
        if (name##_reserve(a, a->n + k)) return -1;                                 \
        memcpy(a->v + a->n, x, k * sizeof(T));                                      \
        a->n += k;                                                                  \
        return 0;                                                                   \
    }                                                                               \
    static inline int name##_fill(name *a, T x, size_t k) {                         \
        if (name##_reserve(a, a->n + k)) return -1;                                 \
        for (size_t i_ = 0; i_ < k; i_++) a->v[a->n++] = x;                         \
        return 0;                                                                   \
    }                                                                               \
    static inline void name##_free(name *a) {                                       \
        free(a->v);                                                                 \
        a->v = NULL;                                                                \
        a->n = a->cap = 0;                                                          \
    }                                                                               \
    static inline void name##_swap(name *a, name *b) {                              \
        name t_ = *a;                                                               \
        *a = *b;                                                                    \
        *b = t_;                                                                    \
    }

VEC_TYPE(double, dvec)
VEC_TYPE(int, ivec)

/* Growing the arrays that hold a file's points (a frame array of x or y, a worm's x and y):
 * once one outgrows 4 Ki values it is reserved for the whole source at once (h->each values:
 * what the source's text can hold at 12 bytes per value), instead of being copied at every
 * doubling; h->left is what may still be reserved that way for this source (x and y of one
 * recording: many worms never reserve more than that in all). Reserved pages are not touched
 * until written; each copy touched fresh pages (~15 us each on the project's virtual machines)
 * and left the freed ones behind, which put the peak memory at twice the arrays. Falls back to
 * plain growth when the reservation fails. */
typedef struct {
    size_t each, left;
} grow_hint;

static inline int dvec_reserve_hint(dvec *a, size_t need, grow_hint *h) {
    if (need <= a->cap) return 0;
    size_t want = h->each < h->left ? h->each : h->left;
    if (need > 4096 && need < want && a->cap < want) {
        double *q = realloc(a->v, want * sizeof *q);
        if (q) {
            a->v = q;
            a->cap = want;
            h->left -= want;
            return 0;
        }
    }
    return dvec_reserve(a, need);
}
VEC_TYPE(unsigned char, bvec)
VEC_TYPE(char *, svec)

/* ---- record staging --------------------------------------------------------------------- */

/* x, y, px, py: a number, or an array whose elements are numbers, nulls or arrays of numbers. */
typedef struct {
    int present, bare, nested;
    int keep;       /* keep every value (x, y) or only per-element sums (px, py) */
    dvec v;         /* values, NaN for null (keep) */
    ivec cnt;       /* per element: number of values, -1 for a null element (one NaN slot) */
    dvec sum;       /* !keep: per element sum of finite values */
    ivec nsum;      /* !keep: per element count of finite values */
    double cur_sum; /* !keep: running sum inside an inner array */
    int cur_n;
} rag;

/* ox, oy, cx, cy: a number (local constant) or an array of numbers/nulls. */
typedef struct {
    int present, bare;
    dvec v;
} vfield;

/* head, ventral: a string (local constant) or an array of strings/nulls, as codes. */
typedef struct {
    int present, bare;
    bvec v;
} sfield;

/* walk: one object, or an array of objects/nulls; reduced to each walk's mean point. */
typedef struct {
    int present, bare;
    dvec mx, my;
    double px[3];
    int npx, has_n, has_4;
    double n;
    char *b64;
} walkfield;

typedef struct {
    char id[64];
    int has_id;
    int t_present, t_bare;
    dvec t;
    rag x, y, px, py;
    rag width; /* "@wormcrawl": {"width": [[um per point] per frame]} (our own writer's widths) */
    vfield ox, oy, cx, cy;
    sfield head, ventral;
    walkfield walk;
    unsigned seen; /* one bit per known key, to catch duplicates */
    ivec fc;       /* resolved points per frame */
    dvec tmpx, tmpy;
} record;

enum { SRC_XY = 0, SRC_PERIM = 1, SRC_CENTROID = 2 };
enum { HEAD_NONE = 0, HEAD_L = 1, HEAD_R = 2, HEAD_UNK = 3 };
enum { VEN_NONE = 0, VEN_CW = 1, VEN_CCW = 2, VEN_UNK = 3 };

/* ---- per-worm accumulation ---------------------------------------------------------------- */

typedef struct {
    dvec d;
    int on;
} lazyd;
typedef struct {
    bvec b;
    int on;
} lazyb;

typedef struct {
    char id[64];
    dvec t;       /* per frame, file units until the file ends, then seconds */
    ivec cnt;     /* per frame: points */
    dvec x, y;    /* flat points, frame after frame */
    lazyd ox, oy; /* per frame origin (0 when absent) */
    lazyd cx, cy; /* per frame centroid (NaN when absent) */
    lazyb src;    /* per frame SRC_* */
    lazyb head, ventral;
    dvec wd;      /* widths, flat like x (when wd_on; NaN where a record had none) */
    int wd_on;
    int has_perimeter;
    size_t conv_f, conv_p; /* frames / points already converted */
} wacc;

typedef struct {
    const io_read_def *def;
    wacc **worms;
    size_t nworms, capworms;
    size_t *hash; /* index+1, 0 empty */
    size_t hashcap;
    char *metadata_json;
    int have_meta;
    char strain[128];
    char units_t[48], units_x[48], units_y[48];
    double t_to_s, xy_to_um;
    int have_units;
    int nchunks;
    char first_name[512];
    char *err;
    size_t errlen;
    int rc;
    record rec;
    wcon_fast_parse_fn fast; /* the simdjson fast path (wcon_fast_priv.h), NULL = yajl only */
    int fast_failed;         /* it declined or stopped: read everything again with yajl */
    grow_hint hint;          /* reservations for the current source's points (dvec_reserve_hint) */
    size_t hint_bytes;       /* text of every source to come when known in advance (a zip's entries) */
    char other_ids[256];     /* ids of worms skipped for def->worm, ", "-separated (for the message
                                when the asked-for id is not there) */
    int nother_ids;
} reader;

/* ---- per-file parse state ---------------------------------------------------------------- */

enum {
    K_TOP, K_UNITS, K_FILES, K_FILES_LIST, K_DATA_ARR, K_REC, K_T_ARR, K_RAG_OUT, K_RAG_IN,
    K_VEC, K_STR_ARR, K_WALK_ARR, K_WALK, K_WALK_PX, K_WALK_N, K_WORMCRAWL
};
enum { TK_OTHER, TK_UNITS, TK_META, TK_DATA, TK_FILES };
enum { UK_T, UK_X, UK_Y, UK_OX, UK_OY, UK_CX, UK_CY, UK_PX, UK_PY, UK_N };
extern const char *const wcon_unit_keys[UK_N]; /* "t", "x", "y", "ox", ... */
enum { FK_OTHER, FK_CURRENT, FK_NEXT, FK_PREV };
enum {
    RK_OTHER, RK_ID, RK_T, RK_X, RK_Y, RK_PX, RK_PY, RK_OX, RK_OY, RK_CX, RK_CY, RK_HEAD,
    RK_VENTRAL, RK_WALK, RK_PTAIL,
    RK_WORMCRAWL, /* the custom "@wormcrawl" object of a record (not a WCON key) */
    RK_WIDTH      /* its "width" (named "@wormcrawl.width" in messages) */
};
extern const char *const wcon_rec_keys[RK_WIDTH + 1]; /* "", "id", "t", "x", ... */
enum { WK_OTHER, WK_PX, WK_N, WK_4 };
enum { V_NULL, V_BOOL, V_NUM, V_STR, V_MAP, V_ARR };

#define MAX_STACK 16

typedef struct {
    int kind, key;
    size_t idx;
} sframe;

typedef struct {
    reader *R;
    const char *name;
    sframe st[MAX_STACK];
    int depth;
    long skip;
    yajl_gen meta;
    int meta_depth, meta_strain_key;
    int started, finished_top, saw_units, saw_data;
    char *units[UK_N];
    int data_array;
    size_t rec_index, nrec;
    int used_o, used_c, used_p, used_cpos;
    char *cur_name;
    svec next, prev;
    dvec *hot; /* the points of the innermost frame array of x or y while it is open (fast path) */
} fparse;

/* ---- a source of WCON text --------------------------------------------------------------- */

/* A file, a zip entry or a buffer in memory. */
typedef struct {
    FILE *f;
    zip_file_t *z;
    const char *buf;
    size_t len, pos;
    size_t size; /* bytes of text when known (file size, zip entry size, buffer length), else 0 */
} source;

/* ---- between the layers -------------------------------------------------------------------- */

/* Record the first error of a read ("name: what"); returns 0 so callbacks can stop a parser. */
int wcon_set_err(reader *R, int rc, const char *name, const char *fmt, ...) __attribute__((format(printf, 4, 5)));
#define PERR(P, rc, ...) wcon_set_err((P)->R, (rc), (P)->name, __VA_ARGS__)
#define NOMEM(P) PERR((P), WC_ENOMEM, "out of memory")
/* "data[3] (id "1")" — where the current record is (into buf). */
const char *wcon_rec_place(fparse *P, char *buf, size_t n);
/* Copy n bytes of s as a NUL-terminated text (truncated to dstlen). */
void wcon_copy_text(char *dst, size_t dstlen, const char *s, size_t n);

/* wcon_record.c: record interpretation. */
void wcon_record_reset(record *r);
int wcon_head_code(const char *s, size_t n);    /* HEAD_*, -1 when not a head value */
int wcon_ventral_code(const char *s, size_t n); /* VEN_*, -1 when not a ventral value */
/* The closing brace of a data record: check it, interpret it, append it to its worm. Returns 1
 * (go on) or 0 with the error set. */
int wcon_finish_record(fparse *P);
/* The closing brace of a walk object: its mean pixel position. 1 or 0 (error set). */
int wcon_walk_end(fparse *P);
void wcon_wacc_free(wacc *w);
void wcon_reader_free(reader *R);

/* wcon_parse.c: the event layer and the two parsers. */
/* Parse one WCON text from src (the fast path when R->fast, else yajl), convert its frames;
 * the caller then reads P->next / P->prev. Returns WC_OK or the error code (set in R). */
int wcon_parse_source(reader *R, fparse *P, const char *name, source *src);
void wcon_fparse_free(fparse *P);

/* wcon_build.c: units and the recording. */
/* At the end of a file: check its units and convert the frames it added to um and s. 0 or -1. */
int wcon_convert_file(fparse *P);
/* Every worm read into rec (sorted by time, duplicates dropped, summaries). */
int wcon_finish(reader *R, io_recording *rec);

#endif
