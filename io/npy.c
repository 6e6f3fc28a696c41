/* npy.c — NumPy .npy kymogram reader (io_read_npy_kymogram).
 *
 * The .npy format (numpy.lib.format) is small enough to parse here rather than add a
 * dependency: magic "\x93NUMPY", a version byte pair (1.0: 2-byte little-endian header length;
 * 2.0 / 3.0: 4-byte; 3.0 allows UTF-8 in the header), then a Python dict literal such as
 *   {'descr': '<f8', 'fortran_order': False, 'shape': (600, 24), }
 * padded with spaces and a newline, then the raw array. We accept float64 / float32 in either
 * byte order, C or Fortran order, 2-D shape (frames, joint angles).
 *
 * Kymogram -> skeleton, following TaegonChung/elegansbot (Worm.run / xy_tip_log): the 24
 * values of a row are the relative angles between consecutive rods of a 25-rod chain, head
 * first (xy_tip_log[..., 0] is the head tip, "track_head"). elegansbot's default
 * polarity_clockwise=False (used by its example for this kymogram) stores the rod orientations
 * as s_{j+1} = s_j - theta_j; we do the same, with the head rod's orientation s_0 = 0 (the
 * direction from the head tip, point 0, to point 1), rods of equal length L / nrods and
 * point_{j+1} = point_j + (L / nrods) (cos s_j, sin s_j). So the n joint angles give n + 1 rods
 * and n + 2 points (26 for the elegansbot chain), head first, with the same shape elegansbot
 * draws, up to a rigid motion. L = IO_POSTURE_DEFAULT_LENGTH_UM (1000 um: elegansbot's default L = 1 mm),
 * 32 fps (the rate of the data set; elegansbot's omega-turn example), posture_only = 1.
 * NaN angles mark a missing frame; infinite angles are an error.
 */
#define _POSIX_C_SOURCE 200809L
#include "io/io.h"
#include "io/io_priv.h"
#include "io/limits_priv.h"

#include <sys/stat.h>

#include <ctype.h>
#include <errno.h>

#define KYMO_FPS 32.0

typedef struct {
    char descr[16];
    int fortran;
    int have_descr, have_fortran, have_shape;
    int ndim;
    long long shape[8];
} npy_header;

static const char *skip_ws(const char *p, const char *e) {
    while (p < e && (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r')) p++;
    return p;
}

/* Parse a quoted Python string literal (no escapes needed for our keys/values). */
static const char *parse_str(const char *p, const char *e, char *out, size_t n) {
    if (p >= e || (*p != '\'' && *p != '"')) return NULL;
    char q = *p++;
    size_t k = 0;
    while (p < e && *p != q) {
        if (*p == '\\') return NULL;
        if (k + 1 < n) out[k++] = *p;
        p++;
    }
    if (p >= e) return NULL;
    out[k] = 0;
    return p + 1;
}

/* Parse the header dict; on error writes "header: ..." detail into msg. */
static int parse_header(const char *p, const char *e, npy_header *h, char *msg, size_t msglen) {
    memset(h, 0, sizeof *h);
    p = skip_ws(p, e);
    if (p >= e || *p != '{') {
        snprintf(msg, msglen, "header: expected a dict '{...}'");
        return -1;
    }
    p++;
    for (;;) {
        p = skip_ws(p, e);
        if (p < e && *p == '}') break;
        char key[32];
        const char *q = parse_str(p, e, key, sizeof key);
        if (!q) {
            snprintf(msg, msglen, "header: expected a quoted key or '}'");
            return -1;
        }
        p = skip_ws(q, e);
        if (p >= e || *p != ':') {
            snprintf(msg, msglen, "header: %s: expected ':'", key);
            return -1;
        }
        p = skip_ws(p + 1, e);
        if (strcmp(key, "descr") == 0) {
            if (h->have_descr) { snprintf(msg, msglen, "header: descr: given twice"); return -1; }
            q = parse_str(p, e, h->descr, sizeof h->descr);
            if (!q) { snprintf(msg, msglen, "header: descr: expected a quoted type string"); return -1; }
            h->have_descr = 1;
            p = q;
        } else if (strcmp(key, "fortran_order") == 0) {
            if (h->have_fortran) { snprintf(msg, msglen, "header: fortran_order: given twice"); return -1; }
            if (e - p >= 4 && memcmp(p, "True", 4) == 0) { h->fortran = 1; p += 4; }
            else if (e - p >= 5 && memcmp(p, "False", 5) == 0) { h->fortran = 0; p += 5; }
            else { snprintf(msg, msglen, "header: fortran_order: expected True or False"); return -1; }
            h->have_fortran = 1;
        } else if (strcmp(key, "shape") == 0) {
            if (h->have_shape) { snprintf(msg, msglen, "header: shape: given twice"); return -1; }
            if (p >= e || *p != '(') { snprintf(msg, msglen, "header: shape: expected a tuple '(...)'"); return -1; }
            p++;
            for (;;) {
                p = skip_ws(p, e);
                if (p < e && *p == ')') { p++; break; }
                if (p >= e || !isdigit((unsigned char)*p)) {
                    snprintf(msg, msglen, "header: shape: expected a non-negative integer");
                    return -1;
                }
                long long v = 0;
                while (p < e && isdigit((unsigned char)*p)) {
                    if (v > (long long)1e15) { snprintf(msg, msglen, "header: shape: dimension too large"); return -1; }
                    v = v * 10 + (*p - '0');
                    p++;
                }
                if (p < e && *p == 'L') p++; /* Python 2 long suffix */
                if (h->ndim >= 8) { snprintf(msg, msglen, "header: shape: too many dimensions"); return -1; }
                h->shape[h->ndim++] = v;
                p = skip_ws(p, e);
                if (p < e && *p == ',') { p++; continue; }
                if (p < e && *p == ')') { p++; break; }
                snprintf(msg, msglen, "header: shape: expected ',' or ')'");
                return -1;
            }
            h->have_shape = 1;
        } else {
            snprintf(msg, msglen, "header: unknown key '%s'", key);
            return -1;
        }
        p = skip_ws(p, e);
        if (p < e && *p == ',') { p++; continue; }
        if (p < e && *p == '}') break;
        snprintf(msg, msglen, "header: %s: expected ',' or '}' after the value", key);
        return -1;
    }
    if (!h->have_descr) { snprintf(msg, msglen, "header: descr: missing"); return -1; }
    if (!h->have_fortran) { snprintf(msg, msglen, "header: fortran_order: missing"); return -1; }
    if (!h->have_shape) { snprintf(msg, msglen, "header: shape: missing"); return -1; }
    return 0;
}

static double load_elem(const unsigned char *b, int size, int big) {
    unsigned char t[8];
    for (int i = 0; i < size; i++) t[i] = big ? b[size - 1 - i] : b[i];
    /* host is little-endian (x86-64, aarch64); checked at compile time below */
    if (size == 8) {
        double d;
        memcpy(&d, t, 8);
        return d;
    }
    float f;
    memcpy(&f, t, 4);
    return f;
}

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "npy.c assumes a little-endian host"
#endif

/* The .npy preamble and header: magic, version, header length, then the dict: a 2-D float64 or
 * float32 array (size 8 or 4 bytes, big = big-endian). *data_off is where the data start. */
static int read_npy_header(FILE *f, const char *path, npy_header *h, int *size, int *big, size_t *data_off, char *err,
                           size_t errlen) {
    unsigned char pre[12];
    size_t got = fread(pre, 1, 10, f);
    if (got < 8 || memcmp(pre, "\x93NUMPY", 6) != 0)
        return wc_fail(WC_EFORMAT, err, errlen, "%s: magic: not a NumPy .npy file", path);
    int major = pre[6];
    size_t hlen, pre_len;
    if (major == 1) {
        if (got < 10) return wc_fail(WC_EFORMAT, err, errlen, "%s: header: truncated", path);
        hlen = (size_t)pre[8] | ((size_t)pre[9] << 8);
        pre_len = 10;
    } else if (major == 2 || major == 3) {
        if (got < 10 || fread(pre + 10, 1, 2, f) != 2)
            return wc_fail(WC_EFORMAT, err, errlen, "%s: header: truncated", path);
        hlen = (size_t)pre[8] | ((size_t)pre[9] << 8) | ((size_t)pre[10] << 16) | ((size_t)pre[11] << 24);
        pre_len = 12;
    } else {
        return wc_fail(WC_EFORMAT, err, errlen, "%s: version: unsupported .npy version %d.%d", path, pre[6], pre[7]);
    }
    if (hlen == 0 || hlen > (1u << 20))
        return wc_fail(WC_EFORMAT, err, errlen, "%s: header: implausible header length %zu", path, hlen);
    unsigned char *hdr = malloc(hlen);
    if (!hdr) return wc_fail(WC_ENOMEM, err, errlen, "%s: header: out of memory", path);
    size_t nread = fread(hdr, 1, hlen, f);
    char msg[160];
    int bad = nread != hlen;
    if (!bad && parse_header((const char *)hdr, (const char *)hdr + hlen, h, msg, sizeof msg) != 0) bad = 2;
    free(hdr);
    if (bad == 1)
        return wc_fail(WC_EFORMAT, err, errlen, "%s: header: truncated (%zu header bytes announced)", path, hlen);
    if (bad == 2) return wc_fail(WC_EFORMAT, err, errlen, "%s: %s", path, msg);
    *size = 0;
    *big = 0;
    if (strcmp(h->descr, "<f8") == 0) *size = 8;
    else if (strcmp(h->descr, ">f8") == 0) { *size = 8; *big = 1; }
    else if (strcmp(h->descr, "<f4") == 0) *size = 4;
    else if (strcmp(h->descr, ">f4") == 0) { *size = 4; *big = 1; }
    else
        return wc_fail(WC_EFORMAT, err, errlen,
                       "%s: header: descr: '%s' is not supported (need float64 '<f8' or float32 '<f4')", path, h->descr);
    if (h->ndim != 2)
        return wc_fail(WC_EFORMAT, err, errlen, "%s: header: shape: expected 2-D (frames, joint angles), found %d-D",
                       path, h->ndim);
    *data_off = pre_len + hlen;
    return WC_OK;
}

int io_read_npy_kymogram(const char *path, const io_read_def *def, io_recording *rec, char *err,
                         size_t errlen) {
    if (!path || !rec) return wc_fail(WC_EARG, err, errlen, "io_read_npy_kymogram: no file given");
    memset(rec, 0, sizeof *rec);
    if (def && def->worm && strcmp(def->worm, "1") != 0)
        return wc_fail(WC_EARG, err, errlen, "%s: worm: no worm '%s' (single-worm file: its id is 1)", path,
                       def->worm);
    FILE *f = fopen(path, "rb");
    if (!f) return wc_fail(WC_EOPEN, err, errlen, "%s: cannot open: %s", path, strerror(errno));
    int rc = WC_OK;
    unsigned char *data = NULL;
    double *th = NULL;
    npy_header h;
    int size = 0, big = 0;
    size_t data_off = 0;
    rc = read_npy_header(f, path, &h, &size, &big, &data_off, err, errlen);
    if (rc != WC_OK) goto done;
    long long nfr = h.shape[0], nj = h.shape[1];
    if (nfr == 0) { rc = wc_fail(WC_EVALUE, err, errlen, "%s: header: shape: no frames (0 x %lld)", path, nj); goto done; }
    if (nj == 0) {
        rc = wc_fail(WC_EVALUE, err, errlen, "%s: header: shape: no joint angles (%lld x 0)", path, nfr);
        goto done;
    }
    if (nj > 100000 || nfr > (long long)INT32_MAX / (nj + 2)) {
        rc = wc_fail(WC_EFORMAT, err, errlen, "%s: header: shape: (%lld, %lld) is too large", path, nfr, nj);
        goto done;
    }
    size_t nbytes = (size_t)nfr * (size_t)nj * (size_t)size;
    {   /* the data must be in the file before anything is allocated for them */
        struct stat st;
        if (fstat(fileno(f), &st) == 0 && S_ISREG(st.st_mode) &&
            (double)nbytes > (double)st.st_size - (double)data_off) {
            double have = (double)st.st_size - (double)data_off;
            rc = wc_fail(WC_EFORMAT, err, errlen, "%s: data: truncated: %.0f of %zu bytes after the %zu-byte header",
                         path, have > 0 ? have : 0.0, nbytes, data_off);
            goto done;
        }
    }
    if ((rc = io_check_limits(def, path, "data", def && def->max_frames > 0 && def->max_frames < nfr ? def->max_frames : nfr,
                              nj + 2, err, errlen)))
        goto done;
    data = malloc(nbytes);
    if (!data) { rc = wc_fail(WC_ENOMEM, err, errlen, "%s: data: out of memory", path); goto done; }
    size_t rd = fread(data, 1, nbytes, f);
    if (rd != nbytes) {
        rc = wc_fail(WC_EFORMAT, err, errlen, "%s: data: truncated: %zu of %zu bytes after the %zu-byte header",
                     path, rd, nbytes, data_off);
        goto done;
    }
    if (fgetc(f) != EOF) {
        rc = wc_fail(WC_EFORMAT, err, errlen, "%s: data: extra bytes after the %lld x %lld array", path, nfr, nj);
        goto done;
    }

    int nf = (int)nfr, nja = (int)nj;
    if (def && def->max_frames > 0 && def->max_frames < nf) nf = def->max_frames;
    int nrod = nja + 1, npts = nja + 2;
    double len = IO_POSTURE_DEFAULT_LENGTH_UM, seg = len / nrod;
    th = malloc((size_t)nja * sizeof *th);
    if (!th || io_rec_single(rec, "npy-kymogram", nf, npts) != WC_OK) {
        rc = wc_fail(WC_ENOMEM, err, errlen, "%s: data: out of memory", path);
        goto done;
    }
    io_worm *w = &rec->worms[0];
    for (int fr = 0; fr < nf; fr++) {
        int missing = 0;
        for (int j = 0; j < nja; j++) {
            size_t idx = h.fortran ? (size_t)j * (size_t)nfr + (size_t)fr : (size_t)fr * (size_t)nja + (size_t)j;
            th[j] = load_elem(data + idx * (size_t)size, size, big);
            if (isinf(th[j])) {
                rc = wc_fail(WC_EVALUE, err, errlen, "%s: data: frame %d, joint %d: infinite angle", path, fr, j);
                goto done;
            }
            if (isnan(th[j])) missing = 1;
        }
        double *x = w->x + (size_t)fr * npts, *y = w->y + (size_t)fr * npts;
        w->t[fr] = fr / KYMO_FPS;
        if (missing) {
            for (int p = 0; p < npts; p++) x[p] = y[p] = NAN;
            continue;
        }
        double s = 0.0; /* head rod orientation */
        x[0] = y[0] = 0.0;
        for (int r = 0; r < nrod; r++) {
            if (r > 0) s -= th[r - 1]; /* elegansbot, polarity_clockwise=False */
            x[r + 1] = x[r] + seg * cos(s);
            y[r + 1] = y[r] + seg * sin(s);
        }
    }
    w->fps = KYMO_FPS;
    w->length_um = len;
    w->posture_only = 1;
    snprintf(w->head, sizeof w->head, "L");
    rec->t_to_s = 1.0 / KYMO_FPS;
    rec->xy_to_um = len;
    rec->posture_units = 1;
    {
        io_meta meta;
        io_meta_begin(&meta);
        wc_json_kstr(&meta.j, "source", "elegansbot kymogram");
        wc_json_knum(&meta.j, "n_rods", nrod);
        wc_json_kint(&meta.j, "joint_angle_sign", -1);
        wc_json_knum(&meta.j, "body_length_um", len);
        wc_json_kbool(&meta.j, "body_length_is_default", 1);
        wc_json_kbool(&meta.j, "fps_is_default", 1);
        if (io_meta_end(&meta, rec) != WC_OK) {
            rc = wc_fail(WC_ENOMEM, err, errlen, "%s: metadata: out of memory", path);
            goto done;
        }
    }
    rc = WC_OK;
done:
    fclose(f);
    free(data);
    free(th);
    if (rc != WC_OK) io_recording_free(rec);
    return rc;
}
