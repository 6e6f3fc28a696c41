/* samples.c — small valid files of every format (see samples.h). */
#define _POSIX_C_SOURCE 200809L
#include "samples.h"

#include <hdf5.h>
#include <math.h>
#include <matio.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zip.h>
#include <zlib.h>

#define SMP_PI 3.14159265358979323846

/* The skeleton of frame f, point p, um: a 1 mm worm, a travelling wave moving forward. */
static void skel(int f, int p, int npts, double *x, double *y) {
    double s = (double)p / (npts - 1);
    *x = 1000.0 + 1000.0 * s + 4.0 * f;
    *y = 500.0 + 60.0 * sin(2 * SMP_PI * (s / 0.65 - f / 60.0));
}

/* ---- text formats ---- */

typedef struct {
    char *s;
    size_t n, cap;
} sbuf;

static void put(sbuf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void put(sbuf *b, const char *fmt, ...) {
    va_list ap;
    for (;;) {
        va_start(ap, fmt);
        int k = vsnprintf(b->s ? b->s + b->n : NULL, b->s ? b->cap - b->n : 0, fmt, ap);
        va_end(ap);
        if (k < 0) return;
        if (b->s && b->n + (size_t)k < b->cap) {
            b->n += (size_t)k;
            return;
        }
        size_t nc = b->cap ? b->cap * 2 : 4096;
        while (nc < b->n + (size_t)k + 1) nc *= 2;
        char *ns = realloc(b->s, nc);
        if (!ns) return;
        b->s = ns;
        b->cap = nc;
    }
}

static int save(const char *path, const void *data, size_t n) {
    FILE *f = fopen(path, "wb");
    if (!f) return -1;
    int ok = fwrite(data, 1, n, f) == n;
    if (fclose(f) != 0) ok = 0;
    return ok ? 0 : -1;
}

static void wcon_record(sbuf *b, const char *id, int nframes, int npts, int t0, int extras) {
    put(b, "{\"id\":\"%s\",\"t\":[", id);
    for (int f = 0; f < nframes; f++) put(b, "%s%.4f", f ? "," : "", (t0 + f) / 30.0);
    for (int c = 0; c < 2; c++) {
        put(b, "],\"%s\":[", c ? "y" : "x");
        for (int f = 0; f < nframes; f++) {
            put(b, "%s[", f ? "," : "");
            for (int p = 0; p < npts; p++) {
                double x, y;
                skel(t0 + f, p, npts, &x, &y);
                if (extras) x -= 1000.0, y -= 500.0; /* ox/oy carry the offset */
                put(b, "%s%.4f", p ? "," : "", (c ? y : x) / 1000.0);
            }
            put(b, "]");
        }
    }
    put(b, "]");
    if (extras) {
        put(b, ",\"ox\":1.0,\"oy\":[");
        for (int f = 0; f < nframes; f++) put(b, "%s0.5", f ? "," : "");
        put(b, "],\"cx\":[");
        for (int f = 0; f < nframes; f++) put(b, "%s1.5", f ? "," : "");
        put(b, "],\"cy\":[");
        for (int f = 0; f < nframes; f++) put(b, "%s0.5", f ? "," : "");
        put(b, "],\"head\":\"L\",\"ventral\":\"CW\",\"@XJ\":{\"q\":[1,2]}");
    }
    put(b, "}");
}

int smp_wcon(const char *path, int nframes, int npts, int variant) {
    sbuf b = {0};
    put(&b, "{\"units\":{\"t\":\"s\",\"x\":\"mm\",\"y\":\"mm\"");
    if (variant == 1) put(&b, ",\"ox\":\"mm\",\"oy\":\"mm\",\"cx\":\"mm\",\"cy\":\"mm\"");
    put(&b, "},");
    if (variant == 1)
        put(&b, "\"metadata\":{\"strain\":\"N2\",\"lab\":{\"location\":\"here\"},\"software\":{\"name\":\"samples\"}},");
    put(&b, "\"data\":[");
    wcon_record(&b, "1", nframes, npts, 0, variant == 1);
    if (variant == 2) {
        put(&b, ",");
        wcon_record(&b, "2", nframes, npts, 3, 0);
    }
    put(&b, "]}\n");
    int rc = b.s ? save(path, b.s, b.n) : -1;
    free(b.s);
    return rc;
}

static int zip_add_text(zip_t *z, const char *name, const char *text) {
    size_t n = strlen(text);
    char *copy = malloc(n ? n : 1);
    if (!copy) return -1;
    memcpy(copy, text, n);
    zip_source_t *src = zip_source_buffer(z, copy, n, 1);
    if (!src) {
        free(copy);
        return -1;
    }
    if (zip_file_add(z, name, src, ZIP_FL_OVERWRITE) < 0) {
        zip_source_free(src);
        return -1;
    }
    return 0;
}

int smp_wcon_zip(const char *path, int nframes, int npts) {
    sbuf b = {0};
    put(&b, "{\"units\":{\"t\":\"s\",\"x\":\"mm\",\"y\":\"mm\"},\"data\":[");
    wcon_record(&b, "1", nframes, npts, 0, 0);
    put(&b, "]}\n");
    remove(path);
    int zerr = 0;
    zip_t *z = zip_open(path, ZIP_CREATE | ZIP_TRUNCATE, &zerr);
    int rc = z && b.s ? zip_add_text(z, "worm.wcon", b.s) : -1;
    if (z && zip_close(z) != 0) rc = -1;
    free(b.s);
    return rc;
}

int smp_wcon_zip_chunked(const char *path, int nframes, int npts) {
    sbuf a = {0}, c = {0};
    put(&a, "{\"units\":{\"t\":\"s\",\"x\":\"mm\",\"y\":\"mm\"},\"files\":{\"current\":\"a.wcon\",\"next\":[\"b.wcon\"]},\"data\":[");
    wcon_record(&a, "1", nframes, npts, 0, 0);
    put(&a, "]}\n");
    put(&c, "{\"units\":{\"t\":\"s\",\"x\":\"mm\",\"y\":\"mm\"},\"files\":{\"current\":\"b.wcon\",\"prev\":[\"a.wcon\"]},\"data\":[");
    wcon_record(&c, "1", nframes, npts, nframes, 0);
    put(&c, "]}\n");
    remove(path);
    int zerr = 0;
    zip_t *z = zip_open(path, ZIP_CREATE | ZIP_TRUNCATE, &zerr);
    int rc = z && a.s && c.s && zip_add_text(z, "a.wcon", a.s) == 0 && zip_add_text(z, "b.wcon", c.s) == 0 ? 0 : -1;
    if (z && zip_close(z) != 0) rc = -1;
    free(a.s);
    free(c.s);
    return rc;
}

int smp_csv(const char *path, int nframes, int npts) {
    sbuf b = {0};
    put(&b, "frame,t_s");
    for (int p = 0; p < npts; p++) put(&b, ",x%d_um,y%d_um", p, p);
    put(&b, "\n");
    for (int f = 0; f < nframes; f++) {
        put(&b, "%d,%.6f", f, f / 30.0);
        for (int p = 0; p < npts; p++) {
            double x, y;
            skel(f, p, npts, &x, &y);
            if (f == 2) put(&b, ",,");
            else put(&b, ",%.3f,%.3f", x, y);
        }
        put(&b, "\n");
    }
    int rc = b.s ? save(path, b.s, b.n) : -1;
    free(b.s);
    return rc;
}

int smp_npy(const char *path, int nframes, int nangles, int variant) {
    char dict[160];
    int fortran = variant == 1, f4 = variant == 1;
    snprintf(dict, sizeof dict, "{'descr': '%s', 'fortran_order': %s, 'shape': (%d, %d), }", f4 ? ">f4" : "<f8",
             fortran ? "True" : "False", nframes, nangles);
    int v2 = variant == 2;
    size_t pre = v2 ? 12 : 10, hl = strlen(dict) + 1;
    size_t total = (pre + hl + 63) / 64 * 64;
    size_t es = f4 ? 4 : 8, nb = total + (size_t)nframes * nangles * es;
    unsigned char *b = calloc(1, nb);
    if (!b) return -1;
    memcpy(b, "\x93NUMPY", 6);
    b[6] = v2 ? 2 : 1;
    b[7] = 0;
    size_t hlen = total - pre;
    if (v2) {
        for (int i = 0; i < 4; i++) b[8 + i] = (unsigned char)(hlen >> (8 * i));
    } else {
        b[8] = (unsigned char)hlen;
        b[9] = (unsigned char)(hlen >> 8);
    }
    memset(b + pre, ' ', hlen);
    memcpy(b + pre, dict, strlen(dict));
    b[total - 1] = '\n';
    for (int f = 0; f < nframes; f++)
        for (int a = 0; a < nangles; a++) {
            double v = 0.3 * sin(2 * SMP_PI * (a / 16.0 - f / 20.0));
            size_t idx = fortran ? (size_t)a * nframes + f : (size_t)f * nangles + a;
            unsigned char *q = b + total + idx * es;
            if (f4) {
                float fv = (float)v;
                uint32_t u;
                memcpy(&u, &fv, 4);
                for (int i = 0; i < 4; i++) q[i] = (unsigned char)(u >> (24 - 8 * i)); /* big-endian */
            } else {
                memcpy(q, &v, 8); /* little-endian host */
            }
        }
    int rc = save(path, b, nb);
    free(b);
    return rc;
}

/* ---- MATLAB ---- */

static matvar_t *mdbl(const char *name, size_t r, size_t c, const double *d) {
    size_t dims[2] = {r, c};
    return Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, (void *)d, 0);
}

static matvar_t *mstr(const char *name, const char *s) {
    size_t dims[2] = {1, strlen(s)};
    return Mat_VarCreate(name, MAT_C_CHAR, MAT_T_UTF8, 2, dims, (void *)s, 0);
}

static matvar_t *mstruct(const char *name) {
    size_t dims[2] = {1, 1};
    return Mat_VarCreateStruct(name, 2, dims, NULL, 0);
}

static void madd(matvar_t *s, const char *fname, matvar_t *v) {
    Mat_VarAddStructField(s, fname);
    Mat_VarSetStructFieldByName(s, fname, 0, v);
}

static enum mat_ft mat_ver(int v) { return v == SMP_MAT73 ? MAT_FT_MAT73 : MAT_FT_MAT5; }

int smp_wt2_mat(const char *path, int mat_version, int compressed, int nframes, int npts) {
    size_t n = (size_t)nframes * npts;
    double *X = malloc(sizeof(double) * n), *Y = malloc(sizeof(double) * n), *L = malloc(sizeof(double) * nframes);
    if (!X || !Y || !L) {
        free(X); free(Y); free(L);
        return -1;
    }
    for (int f = 0; f < nframes; f++) {
        for (int p = 0; p < npts; p++) skel(f, p, npts, &X[(size_t)f * npts + p], &Y[(size_t)f * npts + p]);
        L[f] = 1000.0 + (f % 3);
    }
    if (nframes > 3)
        for (int p = 0; p < npts; p++) X[3 * (size_t)npts + p] = Y[3 * (size_t)npts + p] = NAN;
    remove(path);
    mat_t *m = Mat_CreateVer(path, NULL, mat_ver(mat_version));
    int rc = m ? 0 : -1;
    if (m) {
        enum matio_compression z = compressed ? MAT_COMPRESSION_ZLIB : MAT_COMPRESSION_NONE;
        matvar_t *worm = mstruct("worm"), *posture = mstruct(NULL), *sk = mstruct(NULL), *morph = mstruct(NULL);
        madd(sk, "x", mdbl(NULL, (size_t)npts, (size_t)nframes, X));
        madd(sk, "y", mdbl(NULL, (size_t)npts, (size_t)nframes, Y));
        madd(posture, "skeleton", sk);
        madd(worm, "posture", posture);
        madd(morph, "length", mdbl(NULL, 1, (size_t)nframes, L));
        madd(worm, "morphology", morph);
        if (Mat_VarWrite(m, worm, z) != 0) rc = -1;
        Mat_VarFree(worm);
        matvar_t *info = mstruct("info"), *video = mstruct(NULL), *res = mstruct(NULL), *ex = mstruct(NULL),
                 *ew = mstruct(NULL);
        double fps = 30.0;
        madd(res, "fps", mdbl(NULL, 1, 1, &fps));
        madd(video, "resolution", res);
        madd(info, "video", video);
        madd(ew, "strain", mstr(NULL, "N2"));
        madd(ew, "ventralSide", mstr(NULL, "clockwise"));
        madd(ex, "worm", ew);
        madd(info, "experiment", ex);
        if (Mat_VarWrite(m, info, z) != 0) rc = -1;
        Mat_VarFree(info);
        Mat_Close(m);
    }
    free(X);
    free(Y);
    free(L);
    return rc;
}

int smp_eigen_mat(const char *path, int mat_version, int nframes) {
    double *A = malloc(sizeof(double) * 6 * (size_t)nframes);
    if (!A) return -1;
    for (int f = 0; f < nframes; f++)
        for (int k = 0; k < 6; k++) A[(size_t)f * 6 + k] = 2.0 * sin(0.2 * f + k) / (k + 1);
    remove(path);
    mat_t *m = Mat_CreateVer(path, NULL, mat_ver(mat_version));
    int rc = -1;
    if (m) {
        matvar_t *v = mdbl("timeSeriesNoNaN", 6, (size_t)nframes, A);
        rc = v && Mat_VarWrite(m, v, MAT_COMPRESSION_NONE) == 0 ? 0 : -1;
        Mat_VarFree(v);
        Mat_Close(m);
    }
    free(A);
    return rc;
}

int smp_basis_mat(const char *path) {
    double E[7 * 48];
    for (int i = 0; i < 7 * 48; i++) E[i] = 0.3 * sin(0.37 * i);
    remove(path);
    mat_t *m = Mat_CreateVer(path, NULL, MAT_FT_MAT5);
    if (!m) return -1;
    matvar_t *v = mdbl("eigenWorms", 7, 48, E);
    int rc = v && Mat_VarWrite(m, v, MAT_COMPRESSION_NONE) == 0 ? 0 : -1;
    Mat_VarFree(v);
    Mat_Close(m);
    return rc;
}

/* ---- Tierpsy HDF5 ---- */

typedef struct {
    int32_t timestamp_raw;
    int32_t worm_index_joined;
    int32_t frame_number;
    int32_t skeleton_id;
    uint8_t has_skeleton;
    uint8_t is_good_skel;
} smp_row;

static void h5_attr_num(hid_t obj, const char *name, double v) {
    hid_t sp = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(obj, name, H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_DOUBLE, &v);
    H5Aclose(a);
    H5Sclose(sp);
}

static void h5_attr_str(hid_t obj, const char *name, const char *s) {
    hid_t sp = H5Screate(H5S_SCALAR), t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, strlen(s));
    hid_t a = H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, t, s);
    H5Aclose(a);
    H5Tclose(t);
    H5Sclose(sp);
}

static int tierpsy_write(const char *path, int featuresN, int compressed, int nworms, int nframes, int npts,
                         int latest, int extra_attrs);

int smp_tierpsy(const char *path, int featuresN, int compressed, int nworms, int nframes, int npts) {
    return tierpsy_write(path, featuresN, compressed, nworms, nframes, npts, 0, 0);
}

int smp_tierpsy_attrs(const char *path, int latest, int extra_attrs) {
    return tierpsy_write(path, 1, 0, 1, 8, 10, latest, extra_attrs);
}

static int tierpsy_write(const char *path, int featuresN, int compressed, int nworms, int nframes, int npts,
                         int latest, int extra_attrs) {
    H5E_auto2_t efn;
    void *edata;
    H5Eget_auto2(H5E_DEFAULT, &efn, &edata);
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    int nrows = nworms * nframes, rc = 0;
    smp_row *rows = calloc((size_t)nrows, sizeof *rows);
    float *sk = calloc((size_t)nrows * npts * 2, sizeof *sk);
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    if (latest) H5Pset_libver_bounds(fapl, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
    hid_t f = rows && sk ? H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, fapl) : -1;
    H5Pclose(fapl);
    if (f < 0) rc = -1;
    for (int i = 0; i < nrows && rc == 0; i++) {
        int w = i % nworms, fr = i / nworms;
        rows[i].timestamp_raw = fr;
        rows[i].frame_number = fr;
        rows[i].worm_index_joined = w + 1;
        int has = fr != 2;
        rows[i].skeleton_id = featuresN ? (has ? i : -1) : i;
        rows[i].has_skeleton = (uint8_t)has;
        rows[i].is_good_skel = (uint8_t)has;
        for (int p = 0; p < npts; p++) {
            double x, y;
            skel(fr, p, npts, &x, &y);
            sk[((size_t)i * npts + p) * 2] = (float)(x / 2.5 + 40 * w);
            sk[((size_t)i * npts + p) * 2 + 1] = (float)(y / 2.5);
        }
    }
    if (rc == 0) {
        hid_t t = H5Tcreate(H5T_COMPOUND, sizeof(smp_row));
        H5Tinsert(t, "timestamp_raw", HOFFSET(smp_row, timestamp_raw), H5T_NATIVE_INT32);
        H5Tinsert(t, "worm_index_joined", HOFFSET(smp_row, worm_index_joined), H5T_NATIVE_INT32);
        H5Tinsert(t, "frame_number", HOFFSET(smp_row, frame_number), H5T_NATIVE_INT32);
        H5Tinsert(t, "skeleton_id", HOFFSET(smp_row, skeleton_id), H5T_NATIVE_INT32);
        if (!featuresN) {
            H5Tinsert(t, "has_skeleton", HOFFSET(smp_row, has_skeleton), H5T_NATIVE_UINT8);
            H5Tinsert(t, "is_good_skel", HOFFSET(smp_row, is_good_skel), H5T_NATIVE_UINT8);
        }
        hsize_t d = (hsize_t)nrows, maxd = H5S_UNLIMITED, ch = 8;
        hid_t s = compressed ? H5Screate_simple(1, &d, &maxd) : H5Screate_simple(1, &d, NULL);
        hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
        if (compressed) {
            H5Pset_chunk(dcpl, 1, &ch);
            H5Pset_fletcher32(dcpl);
            H5Pset_shuffle(dcpl);
            H5Pset_deflate(dcpl, 5);
        }
        hid_t ds = H5Dcreate2(f, "/trajectories_data", t, s, H5P_DEFAULT, dcpl, H5P_DEFAULT);
        if (ds < 0 || H5Dwrite(ds, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, rows) < 0) rc = -1;
        h5_attr_num(ds, "fps", 25.0);
        h5_attr_num(ds, "microns_per_pixel", 2.5);
        h5_attr_str(ds, "xy_units", featuresN ? "micrometers" : "pixels");
        h5_attr_str(ds, "time_units", "seconds");
        h5_attr_str(ds, "ventral_side", "clockwise");
        for (int k = 0; k < extra_attrs && ds >= 0; k++) { /* big attributes: continuation chunks */
            double v[100];
            for (int i = 0; i < 100; i++) v[i] = k + i * 0.5;
            char an[32];
            snprintf(an, sizeof an, "extra_%d", k);
            hsize_t ad = 100;
            hid_t asp = H5Screate_simple(1, &ad, NULL);
            hid_t a = H5Acreate2(ds, an, H5T_IEEE_F64LE, asp, H5P_DEFAULT, H5P_DEFAULT);
            if (a < 0 || H5Awrite(a, H5T_NATIVE_DOUBLE, v) < 0) rc = -1;
            if (a >= 0) H5Aclose(a);
            H5Sclose(asp);
        }
        if (ds >= 0) H5Dclose(ds);
        H5Pclose(dcpl);
        H5Sclose(s);
        H5Tclose(t);
        hsize_t d3[3] = {(hsize_t)nrows, (hsize_t)npts, 2}, m3[3] = {H5S_UNLIMITED, (hsize_t)npts, 2},
                c3[3] = {8, (hsize_t)npts, 2};
        s = compressed ? H5Screate_simple(3, d3, m3) : H5Screate_simple(3, d3, NULL);
        dcpl = H5Pcreate(H5P_DATASET_CREATE);
        if (compressed) {
            H5Pset_chunk(dcpl, 3, c3);
            H5Pset_shuffle(dcpl);
            H5Pset_deflate(dcpl, 5);
        }
        hid_t g = featuresN ? H5Gcreate2(f, "/coordinates", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT) : -1;
        ds = H5Dcreate2(f, featuresN ? "/coordinates/skeletons" : "/skeleton", H5T_IEEE_F32LE, s, H5P_DEFAULT, dcpl,
                        H5P_DEFAULT);
        if (ds < 0 || H5Dwrite(ds, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, sk) < 0) rc = -1;
        if (ds >= 0) H5Dclose(ds);
        if (g >= 0) H5Gclose(g);
        H5Pclose(dcpl);
        H5Sclose(s);
        const char *info = "{\"strain\":\"N2\",\"sex\":\"hermaphrodite\"}";
        hid_t es = H5Screate(H5S_SCALAR), et = H5Tcopy(H5T_C_S1);
        H5Tset_size(et, strlen(info));
        hid_t ed = H5Dcreate2(f, "/experiment_info", et, es, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
        if (ed >= 0) {
            H5Dwrite(ed, et, H5S_ALL, H5S_ALL, H5P_DEFAULT, info);
            H5Dclose(ed);
        }
        H5Tclose(et);
        H5Sclose(es);
    }
    if (f >= 0 && H5Fclose(f) < 0) rc = -1;
    free(rows);
    free(sk);
    H5Eset_auto2(H5E_DEFAULT, efn, edata);
    return rc;
}

/* ---- damage ---- */

static unsigned char *slurp(const char *path, size_t *n) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    size_t cap = 1 << 16, len = 0;
    unsigned char *b = malloc(cap);
    for (;;) {
        if (!b) break;
        if (len == cap) {
            unsigned char *nb = realloc(b, cap *= 2);
            if (!nb) { free(b); b = NULL; break; }
            b = nb;
        }
        size_t k = fread(b + len, 1, cap - len, f);
        if (k == 0) break;
        len += k;
    }
    fclose(f);
    *n = len;
    return b;
}

static void le32(unsigned char *p, uint32_t v) {
    for (int i = 0; i < 4; i++) p[i] = (unsigned char)(v >> (8 * i));
}

static uint32_t get32(const unsigned char *p) {
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

/* find miINT32 (5), 8 bytes, rows, cols in b[0..n) and patch; returns 1 if done */
static int patch_dims(unsigned char *b, size_t n, int rows, int cols, int nr, int nc) {
    for (size_t i = 0; i + 16 <= n; i += 4)
        if (get32(b + i) == 5 && get32(b + i + 4) == 8 && get32(b + i + 8) == (uint32_t)rows &&
            get32(b + i + 12) == (uint32_t)cols) {
            le32(b + i + 8, (uint32_t)nr);
            le32(b + i + 12, (uint32_t)nc);
            return 1;
        }
    return 0;
}

int smp_patch_mat5_dims(const char *path, int rows, int cols, int new_rows, int new_cols) {
    size_t n;
    unsigned char *b = slurp(path, &n);
    if (!b || n < 128) {
        free(b);
        return -1;
    }
    FILE *out = NULL;
    int done = 0;
    unsigned char *o = malloc(n * 2 + 4096);
    size_t on = 128, off = 128;
    memcpy(o, b, 128);
    while (o && off + 8 <= n) {
        uint32_t type = get32(b + off), nb = get32(b + off + 4);
        if (off + 8 + nb > n) break;
        if (type == 15 && !done) {
            uLongf ulen = (uLongf)nb * 64 + (1 << 20);
            unsigned char *u = malloc(ulen);
            if (u && uncompress(u, &ulen, b + off + 8, nb) == Z_OK && patch_dims(u, ulen, rows, cols, new_rows, new_cols)) {
                uLongf clen = compressBound(ulen);
                unsigned char *c = malloc(clen);
                if (c && compress(c, &clen, u, ulen) == Z_OK) {
                    unsigned char *no = realloc(o, on + 8 + clen + (n - off));
                    if (no) {
                        o = no;
                        le32(o + on, 15);
                        le32(o + on + 4, (uint32_t)clen);
                        memcpy(o + on + 8, c, clen);
                        on += 8 + clen;
                        done = 1;
                        off += 8 + nb;
                        free(c);
                        free(u);
                        continue;
                    }
                }
                free(c);
            }
            free(u);
        } else if (!done && type == 14) {
            done = patch_dims(b + off + 8, nb, rows, cols, new_rows, new_cols);
        }
        size_t t = 8 + (size_t)nb;
        if (type == 14 && t % 8) t += 8 - t % 8;
        if (off + t > n) t = n - off;
        unsigned char *no = realloc(o, on + t + (n - off));
        if (!no) break;
        o = no;
        memcpy(o + on, b + off, t);
        on += t;
        off += t;
    }
    int rc = -1;
    if (o && (out = fopen(path, "wb")) != NULL) {
        rc = fwrite(o, 1, on, out) == on ? done : -1;
        if (fclose(out) != 0) rc = -1;
    }
    free(o);
    free(b);
    return rc;
}

/* append one element (tag + data + padding) to the growing buffer */
static void elem_put(sbuf *b, uint32_t type, const void *data, uint32_t n) {
    unsigned char tag[8];
    le32(tag, type);
    le32(tag + 4, n);
    size_t pad = (8 - n % 8) % 8;
    if (b->cap < b->n + 8 + n + pad + 1) {
        size_t nc = b->cap ? b->cap : 4096;
        while (nc < b->n + 8 + n + pad + 1) nc *= 2;
        char *ns = realloc(b->s, nc);
        if (!ns) return;
        b->s = ns;
        b->cap = nc;
    }
    memcpy(b->s + b->n, tag, 8);
    memcpy(b->s + b->n + 8, data, n);
    memset(b->s + b->n + 8 + n, 0, pad);
    b->n += 8 + n + pad;
}

/* the contents of a 1x1 struct with one field "a" holding inner (a miMATRIX body), or a 1x1 double */
static void nested_body(sbuf *out, int depth, const char *name) {
    unsigned char flags[8] = {0}, dims[8];
    le32(dims, 1);
    le32(dims + 4, 1);
    if (depth == 0) {
        flags[0] = 6; /* mxDOUBLE */
        elem_put(out, 6, flags, 8);
        elem_put(out, 5, dims, 8);
        elem_put(out, 1, name, (uint32_t)strlen(name));
        double one = 1.0;
        elem_put(out, 9, &one, 8);
        return;
    }
    flags[0] = 2; /* mxSTRUCT */
    elem_put(out, 6, flags, 8);
    elem_put(out, 5, dims, 8);
    elem_put(out, 1, name, (uint32_t)strlen(name));
    unsigned char flen[4];
    le32(flen, 8);
    elem_put(out, 5, flen, 4);
    char fname[8] = "a";
    elem_put(out, 1, fname, 8);
    sbuf inner = {0};
    nested_body(&inner, depth - 1, "");
    elem_put(out, 14, inner.s, (uint32_t)inner.n);
    free(inner.s);
}

static int mat5_file(const char *path, const void *body, size_t n, int compress_it) {
    unsigned char hdr[128];
    memset(hdr, ' ', 116);
    const char *text = "MATLAB 5.0 MAT-file, written by tests/samples.c";
    memcpy(hdr, text, strlen(text));
    memset(hdr + 116, 0, 8);
    hdr[124] = 0x00;
    hdr[125] = 0x01;
    hdr[126] = 'I';
    hdr[127] = 'M';
    FILE *f = fopen(path, "wb");
    if (!f) return -1;
    int ok = fwrite(hdr, 1, 128, f) == 128;
    if (compress_it) {
        uLongf clen = compressBound((uLong)n);
        unsigned char *c = malloc(clen);
        ok = ok && c && compress2(c, &clen, body, (uLong)n, 9) == Z_OK;
        unsigned char tag[8];
        le32(tag, 15);
        le32(tag + 4, (uint32_t)clen);
        ok = ok && fwrite(tag, 1, 8, f) == 8 && fwrite(c, 1, clen, f) == clen;
        free(c);
    } else {
        ok = ok && fwrite(body, 1, n, f) == n;
    }
    if (fclose(f) != 0) ok = 0;
    return ok ? 0 : -1;
}

int smp_mat5_nested(const char *path, int depth) {
    sbuf body = {0}, el = {0};
    nested_body(&body, depth, "worm");
    elem_put(&el, 14, body.s, (uint32_t)body.n);
    int rc = el.s ? mat5_file(path, el.s, el.n, 0) : -1;
    free(body.s);
    free(el.s);
    return rc;
}

int smp_mat5_zeros(const char *path, long long n) {
    sbuf el = {0};
    unsigned char flags[8] = {6}, dims[8];
    le32(dims, (uint32_t)n);
    le32(dims + 4, 1);
    size_t nb = (size_t)n * 8;
    /* miMATRIX body: flags, dims, name, then the data element of n doubles */
    size_t body_n = 16 + 16 + 16 + 8 + nb;
    unsigned char *body = calloc(1, 8 + body_n);
    if (!body) return -1;
    elem_put(&el, 6, flags, 8);
    elem_put(&el, 5, dims, 8);
    elem_put(&el, 1, "worm", 4);
    memcpy(body + 8, el.s, el.n);
    le32(body + 8 + el.n, 9);
    le32(body + 8 + el.n + 4, (uint32_t)nb);
    size_t total = 8 + el.n + 8 + nb;
    le32(body, 14);
    le32(body + 4, (uint32_t)(total - 8));
    int rc = mat5_file(path, body, total, 1);
    free(el.s);
    free(body);
    return rc;
}

int smp_tierpsy_zeros(const char *path, long nskel) {
    H5E_auto2_t efn;
    void *edata;
    H5Eget_auto2(H5E_DEFAULT, &efn, &edata);
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    int rc = 0;
    hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (f < 0) rc = -1;
    if (rc == 0) {
        smp_row rows[5];
        memset(rows, 0, sizeof rows);
        for (int i = 0; i < 5; i++) {
            rows[i].timestamp_raw = rows[i].frame_number = i;
            rows[i].worm_index_joined = 1;
            rows[i].skeleton_id = i;
        }
        hid_t t = H5Tcreate(H5T_COMPOUND, sizeof(smp_row));
        H5Tinsert(t, "timestamp_raw", HOFFSET(smp_row, timestamp_raw), H5T_NATIVE_INT32);
        H5Tinsert(t, "worm_index_joined", HOFFSET(smp_row, worm_index_joined), H5T_NATIVE_INT32);
        H5Tinsert(t, "frame_number", HOFFSET(smp_row, frame_number), H5T_NATIVE_INT32);
        H5Tinsert(t, "skeleton_id", HOFFSET(smp_row, skeleton_id), H5T_NATIVE_INT32);
        hsize_t d = 5;
        hid_t s = H5Screate_simple(1, &d, NULL);
        hid_t ds = H5Dcreate2(f, "/trajectories_data", t, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
        if (ds < 0 || H5Dwrite(ds, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, rows) < 0) rc = -1;
        h5_attr_num(ds, "fps", 25.0);
        if (ds >= 0) H5Dclose(ds);
        H5Sclose(s);
        H5Tclose(t);
        hsize_t d3[3] = {(hsize_t)nskel, 49, 2}, c3[3] = {10000, 49, 2};
        s = H5Screate_simple(3, d3, NULL);
        hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
        H5Pset_chunk(dcpl, 3, c3);
        H5Pset_deflate(dcpl, 9);
        hid_t g = H5Gcreate2(f, "/coordinates", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
        ds = H5Dcreate2(f, "/coordinates/skeletons", H5T_IEEE_F32LE, s, H5P_DEFAULT, dcpl, H5P_DEFAULT);
        float *zero = calloc((size_t)10000 * 49 * 2, sizeof *zero);
        for (long r0 = 0; ds >= 0 && zero && r0 < nskel && rc == 0; r0 += 10000) {
            hsize_t start[3] = {(hsize_t)r0, 0, 0}, cnt[3] = {(hsize_t)(nskel - r0 < 10000 ? nskel - r0 : 10000), 49, 2};
            hid_t ms = H5Screate_simple(3, cnt, NULL);
            H5Sselect_hyperslab(s, H5S_SELECT_SET, start, NULL, cnt, NULL);
            if (H5Dwrite(ds, H5T_NATIVE_FLOAT, ms, s, H5P_DEFAULT, zero) < 0) rc = -1;
            H5Sclose(ms);
        }
        if (!zero || ds < 0) rc = -1;
        free(zero);
        if (ds >= 0) H5Dclose(ds);
        if (g >= 0) H5Gclose(g);
        H5Pclose(dcpl);
        H5Sclose(s);
    }
    if (f >= 0 && H5Fclose(f) < 0) rc = -1;
    H5Eset_auto2(H5E_DEFAULT, efn, edata);
    return rc;
}

int smp_zip_file(const char *zip_path, const char *entry, const char *src) {
    remove(zip_path);
    int zerr = 0;
    zip_t *z = zip_open(zip_path, ZIP_CREATE | ZIP_TRUNCATE, &zerr);
    if (!z) return -1;
    zip_source_t *s = zip_source_file(z, src, 0, -1);
    zip_int64_t idx = s ? zip_file_add(z, entry, s, ZIP_FL_OVERWRITE) : -1;
    if (idx < 0) {
        if (s) zip_source_free(s);
        zip_discard(z);
        return -1;
    }
    zip_set_file_compression(z, (zip_uint64_t)idx, ZIP_CM_DEFLATE, 9);
    return zip_close(z) == 0 ? 0 : -1;
}
