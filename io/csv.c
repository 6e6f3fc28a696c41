/* csv.c — skeletons as CSV: io_read_csv / io_write_csv.
 *
 * Layout (strict): a header line
 *   frame,t_s,x0_um,y0_um,x1_um,y1_um,...,x{n-1}_um,y{n-1}_um
 * then one row per frame: frame number (integer, increasing), time in seconds (finite,
 * strictly increasing), then the points in micrometres. An empty field (or "nan") is a
 * missing value; a frame with any missing coordinate is a frame without a skeleton (all NaN).
 * Records are read by base's RFC 4180 reader (wc_csv: quoted fields, CRLF); a UTF-8 byte order
 * mark is tolerated, blank lines are skipped, fields are trimmed of spaces. Errors name the line
 * and column: "FILE: line 7, column 4 (y0_um): ...".
 * The writer prints numbers in base's one number format (wc_fmt_num: the shortest form that
 * reads back to the same double), so a write -> read round trip is exact.
 */
#define _POSIX_C_SOURCE 200809L
#include "io/io_priv.h"

#include <errno.h>

/* Expected name of column c (0-based). */
static void col_name(int c, char *buf, size_t n) {
    if (c == 0) snprintf(buf, n, "frame");
    else if (c == 1) snprintf(buf, n, "t_s");
    else snprintf(buf, n, "%c%d_um", (c % 2 == 0) ? 'x' : 'y', (c - 2) / 2);
}

static char *trim(char *s) {
    while (*s == ' ' || *s == '\t') s++;
    size_t n = strlen(s);
    while (n && (s[n - 1] == ' ' || s[n - 1] == '\t')) s[--n] = 0;
    return s;
}

/* Parse a number field: 0 ok (NaN for empty/"nan"), -1 not a number. */
static int parse_num(const char *s, double *v) {
    if (!*s || strcmp(s, "nan") == 0 || strcmp(s, "NaN") == 0 || strcmp(s, "NAN") == 0) {
        *v = NAN;
        return 0;
    }
    char *end;
    errno = 0;
    double d = strtod(s, &end);
    if (end == s || *end) return -1;
    if (isnan(d)) d = NAN;
    *v = d;
    return 0;
}

/* The rows read so far. */
typedef struct rows {
    const char *path;
    int ncols, npts, nf, cap;
    long long last_frame;
    double *T, *X, *Y;
} rows;

static int check_header(rows *r, const wc_csv *c, char *err, size_t errlen) {
    r->ncols = c->n;
    if (r->ncols < 4 || r->ncols % 2)
        return wc_fail(WC_EFORMAT, err, errlen,
                       "%s: line 1: header has %d columns: expected frame,t_s,x0_um,y0_um,... (an even number >= 4)",
                       r->path, r->ncols);
    for (int k = 0; k < r->ncols; k++) {
        char want[32];
        col_name(k, want, sizeof want);
        const char *got = trim(c->field[k]);
        if (strcmp(got, want) != 0)
            return wc_fail(WC_EFORMAT, err, errlen, "%s: line 1, column %d: expected '%s', found '%.40s'", r->path, k + 1,
                           want, got);
    }
    r->npts = (r->ncols - 2) / 2;
    return WC_OK;
}

static int grow(rows *r, char *err, size_t errlen) {
    int cap = r->cap ? r->cap * 2 : 256;
    if (cap > INT32_MAX / (r->npts + 1)) return wc_fail(WC_EFORMAT, err, errlen, "%s: too many rows", r->path);
    double *t = realloc(r->T, (size_t)cap * sizeof *t);
    if (t) r->T = t;
    double *x = realloc(r->X, (size_t)cap * r->npts * sizeof *x);
    if (x) r->X = x;
    double *y = realloc(r->Y, (size_t)cap * r->npts * sizeof *y);
    if (y) r->Y = y;
    if (!t || !x || !y) return wc_fail(WC_ENOMEM, err, errlen, "%s: out of memory", r->path);
    r->cap = cap;
    return WC_OK;
}

/* The frame number and time of a row. */
static int row_frame_time(rows *r, const wc_csv *c, char *err, size_t errlen) {
    const char *fs = trim(c->field[0]);
    char *end;
    errno = 0;
    long long fr = strtoll(fs, &end, 10);
    if (!*fs || *end || errno || fr < 0)
        return wc_fail(WC_EFORMAT, err, errlen, "%s: line %d, column 1 (frame): '%.40s' is not a frame number", r->path,
                       c->line, fs);
    if (r->nf > 0 && fr <= r->last_frame)
        return wc_fail(WC_EFORMAT, err, errlen, "%s: line %d, column 1 (frame): %lld does not follow frame %lld",
                       r->path, c->line, fr, r->last_frame);
    r->last_frame = fr;
    double t;
    const char *ts = trim(c->field[1]);
    if (parse_num(ts, &t))
        return wc_fail(WC_EFORMAT, err, errlen, "%s: line %d, column 2 (t_s): '%.40s' is not a number", r->path, c->line,
                       ts);
    if (!isfinite(t))
        return wc_fail(WC_EVALUE, err, errlen, "%s: line %d, column 2 (t_s): time must be a finite number", r->path,
                       c->line);
    if (r->nf > 0 && !(t > r->T[r->nf - 1]))
        return wc_fail(WC_EVALUE, err, errlen, "%s: line %d, column 2 (t_s): time %.17g s does not increase", r->path,
                       c->line, t);
    r->T[r->nf] = t;
    return WC_OK;
}

static int read_row(rows *r, const wc_csv *c, char *err, size_t errlen) {
    if (c->n != r->ncols)
        return wc_fail(WC_EFORMAT, err, errlen, "%s: line %d: %d fields, expected %d as in the header", r->path, c->line,
                       c->n, r->ncols);
    int rc = r->nf == r->cap ? grow(r, err, errlen) : WC_OK;
    if (rc == WC_OK) rc = row_frame_time(r, c, err, errlen);
    for (int k = 2; rc == WC_OK && k < r->ncols; k++) {
        double v;
        const char *vs = trim(c->field[k]);
        char name[32];
        col_name(k, name, sizeof name);
        if (parse_num(vs, &v))
            return wc_fail(WC_EFORMAT, err, errlen, "%s: line %d, column %d (%s): '%.40s' is not a number", r->path,
                           c->line, k + 1, name, vs);
        if (isinf(v))
            return wc_fail(WC_EVALUE, err, errlen, "%s: line %d, column %d (%s): infinite value", r->path, c->line,
                           k + 1, name);
        int p = (k - 2) / 2;
        if (k % 2 == 0) r->X[(size_t)r->nf * r->npts + p] = v;
        else r->Y[(size_t)r->nf * r->npts + p] = v;
    }
    if (rc == WC_OK) r->nf++;
    return rc;
}

static int build(rows *r, io_recording *rec, char *err, size_t errlen) {
    if (io_rec_single(rec, "csv", r->nf, r->npts) != WC_OK)
        return wc_fail(WC_ENOMEM, err, errlen, "%s: out of memory", r->path);
    io_worm *w = &rec->worms[0];
    memcpy(w->t, r->T, (size_t)r->nf * sizeof *r->T);
    memcpy(w->x, r->X, (size_t)r->nf * r->npts * sizeof *r->X);
    memcpy(w->y, r->Y, (size_t)r->nf * r->npts * sizeof *r->Y);
    io_blank_partial_frames(w);
    w->fps = io_estimate_fps(w->t, r->nf);
    snprintf(rec->units_t, sizeof rec->units_t, "s");
    snprintf(rec->units_x, sizeof rec->units_x, "um");
    snprintf(rec->units_y, sizeof rec->units_y, "um");
    return WC_OK;
}

int io_read_csv(const char *path, const io_read_def *def, io_recording *rec, char *err, size_t errlen) {
    if (!path || !rec) return wc_fail(WC_EARG, err, errlen, "io_read_csv: no file given");
    memset(rec, 0, sizeof *rec);
    if (def && def->worm && strcmp(def->worm, "1") != 0)
        return wc_fail(WC_EARG, err, errlen, "%s: worm: no worm '%s' (single-worm file: its id is 1)", path,
                       def->worm);
    wc_buf text = {0};
    int rc = wc_read_file(path, &text, err, errlen);
    if (rc == WC_OK && text.n && memchr(text.s, 0, text.n))
        rc = wc_fail(WC_EFORMAT, err, errlen, "%s: not a text file (NUL byte)", path);
    rows r = {path, 0, 0, 0, 0, 0, NULL, NULL, NULL};
    wc_csv c = {0};
    c.p = text.s ? text.s : "";
    if (text.n >= 3 && memcmp(c.p, "\xEF\xBB\xBF", 3) == 0) c.p += 3; /* UTF-8 byte order mark */
    int maxf = (def && def->max_frames > 0) ? def->max_frames : 0, nrec = 0, got;
    while (rc == WC_OK && (got = wc_csv_next(&c)) != 0) {
        if (got < 0) {
            rc = wc_fail(WC_ENOMEM, err, errlen, "%s: out of memory", path);
            break;
        }
        if (nrec++ == 0) {
            rc = check_header(&r, &c, err, errlen);
            continue;
        }
        if (c.n == 1 && *trim(c.field[0]) == 0) continue; /* blank line */
        if (maxf && r.nf >= maxf) break;
        rc = read_row(&r, &c, err, errlen);
    }
    if (rc == WC_OK && nrec == 0) rc = wc_fail(WC_EFORMAT, err, errlen, "%s: line 1: empty file (no header)", path);
    if (rc == WC_OK && r.nf == 0) rc = wc_fail(WC_EVALUE, err, errlen, "%s: line 2: no frames after the header", path);
    if (rc == WC_OK) rc = build(&r, rec, err, errlen);
    wc_csv_free(&c);
    wc_buf_free(&text);
    free(r.T);
    free(r.X);
    free(r.Y);
    if (rc != WC_OK) io_recording_free(rec);
    return rc;
}

int io_write_csv(const io_worm *w, wc_write_fn fn, void *ctx, char *err, size_t errlen) {
    if (!w || !fn) return wc_fail(WC_EARG, err, errlen, "csv: no worm or no output given");
    if (w->nframes < 0 || w->npts < 1 || (w->nframes > 0 && (!w->t || !w->x || !w->y)))
        return wc_fail(WC_EARG, err, errlen, "csv: worm %s: nothing to write (%d frames x %d points)", w->id,
                       w->nframes, w->npts);
    for (int f = 0; f < w->nframes; f++) {
        if (!isfinite(w->t[f]))
            return wc_fail(WC_EARG, err, errlen, "csv: worm %s: frame %d: time is not finite", w->id, f);
        for (int p = 0; p < w->npts; p++)
            if (isinf(w->x[(size_t)f * w->npts + p]) || isinf(w->y[(size_t)f * w->npts + p]))
                return wc_fail(WC_EARG, err, errlen, "csv: worm %s: frame %d, point %d: infinite coordinate",
                               w->id, f, p);
    }
    wc_buf b = {0};
    int rc = WC_OK;
    char num[WC_NUM_MAX];
    wc_buf_puts(&b, "frame,t_s");
    for (int p = 0; p < w->npts; p++) wc_buf_printf(&b, ",x%d_um,y%d_um", p, p);
    wc_buf_puts(&b, "\n");
    if (b.oom) rc = wc_fail(WC_ENOMEM, err, errlen, "csv: out of memory");
    else if (fn(ctx, b.s, b.n)) rc = wc_fail(WC_EWRITE, err, errlen, "csv: header: write failed");
    for (int f = 0; rc == WC_OK && f < w->nframes; f++) {
        b.n = 0;
        wc_buf_printf(&b, "%d,", f);
        wc_buf_put(&b, num, (size_t)wc_fmt_num(num, w->t[f]));
        for (int p = 0; p < w->npts; p++) {
            double xy[2] = {w->x[(size_t)f * w->npts + p], w->y[(size_t)f * w->npts + p]};
            for (int k = 0; k < 2; k++) {
                wc_buf_put(&b, ",", 1);
                if (!isnan(xy[k])) wc_buf_put(&b, num, (size_t)wc_fmt_num(num, xy[k])); /* empty = missing */
            }
        }
        wc_buf_puts(&b, "\n");
        if (b.oom) rc = wc_fail(WC_ENOMEM, err, errlen, "csv: out of memory");
        else if (fn(ctx, b.s, b.n)) rc = wc_fail(WC_EWRITE, err, errlen, "csv: frame %d: write failed", f);
    }
    wc_buf_free(&b);
    return rc;
}
