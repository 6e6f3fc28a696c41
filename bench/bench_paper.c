/* bench_paper.c — recordings at the scale of Keaveny & Brown's study, and how fast they are read.
 *
 *   bench_paper gen DIR N [FRAMES=27000]   write N recordings into DIR/{wcon,mat5,mat73,tierpsy}/
 *   bench_paper read [-r REPEAT] FILE...    read each file REPEAT times (io_read), print the medians
 *
 * gen: real postures — the eigenworm recordings in ../shared/data/eigenworms (four animals of
 * ~27,000 frames, 49-point skeletons built as Motif_Analysis' angle2skel), continued in reverse
 * when a recording is shorter than FRAMES — moved along the plate by linear RFT at a known drag
 * ratio K (tests/synth.c, the reference discretisation; K log-uniform in 10..300, recording i
 * gets the i-th value of a fixed sequence), placed at (20, 20) mm and rounded to 1 nm as a Worm
 * Tracker 2 export is. Each recording is written four ways:
 *   wcon/rec_NNNN.wcon                     WCON (io_write_wcon), one record with arrayed t
 *   mat5/rec_NNNN_features.mat             Worm Tracker 2 features, MAT v5, zlib-compressed
 *   mat73/rec_NNNN_features.mat            the same in MAT v7.3 (HDF5)
 *   tierpsy/rec_NNNN_skeletons.hdf5        Tierpsy skeletons: /trajectories_data and /skeleton
 *                                          (float32 pixels, 10 um per pixel; chunks of 25 frames,
 *                                          Tierpsy's filters: shuffle, zlib 5, fletcher32)
 * and DIR/truth.csv lists file,K. 30 frames per second.
 *
 * read: per file the median of REPEAT reads (after one untimed read; wall and thread CPU time), in
 * MB/s of the file and of decoded skeleton data (t, x and y as doubles: 8 * nframes * (2 * npts
 * + 1) bytes). The CPU time is what the other jobs of a shared machine disturb least.
 */
#define _GNU_SOURCE
#include "io/io.h"
#include "tests/synth.h"

#include <errno.h>
#include <hdf5.h>
#include <malloc.h>
#include <math.h>
#include <matio.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include "base/base.h"

#define NPTS 49
#define FPS 30.0

static double cpu_now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int cmpd(const void *a, const void *b) {
    double p = *(const double *)a, q = *(const double *)b;
    return p < q ? -1 : p > q;
}

/* ---- postures ------------------------------------------------------------------------------ */

typedef struct {
    int nframes;
    double *x, *y; /* [nframes * NPTS], um, each frame centred on its centre of mass */
} postures;

static const char *const k_eigen[] = {"N2_2010-10-01___11_43_48.mat", "N2_2011-03-09___15_15_59.mat",
                                      "goa-1_2010-02-26___11_43_28.mat", "unc-1_2011-10-04___13_18_41.mat"};

static int load_postures(const char *shared, int k, postures *P) {
    char path[4096];
    snprintf(path, sizeof path, "%s/eigenworms/%s", shared, k_eigen[k]);
    io_recording r;
    char err[512];
    if (io_read_eigenworm(path, NULL, &r, err, sizeof err)) {
        fprintf(stderr, "bench_paper: %s\n", err);
        return -1;
    }
    const io_worm *w = &r.worms[0];
    if (w->npts != NPTS) {
        fprintf(stderr, "bench_paper: %s: %d points per frame, not %d\n", path, w->npts, NPTS);
        io_recording_free(&r);
        return -1;
    }
    P->nframes = w->nframes;
    P->x = malloc(sizeof(double) * NPTS * (size_t)w->nframes);
    P->y = malloc(sizeof(double) * NPTS * (size_t)w->nframes);
    if (!P->x || !P->y) return -1;
    for (int f = 0; f < w->nframes; f++) {
        const double *x = w->x + (size_t)f * NPTS, *y = w->y + (size_t)f * NPTS;
        double cx = 0, cy = 0;
        for (int p = 0; p + 1 < NPTS; p++) { /* trapezoid rule, as the kernels */
            cx += 0.5 * (x[p] + x[p + 1]);
            cy += 0.5 * (y[p] + y[p + 1]);
        }
        cx /= NPTS - 1;
        cy /= NPTS - 1;
        for (int p = 0; p < NPTS; p++) {
            P->x[(size_t)f * NPTS + p] = x[p] - cx;
            P->y[(size_t)f * NPTS + p] = y[p] - cy;
        }
    }
    io_recording_free(&r);
    return 0;
}

/* ---- writers ------------------------------------------------------------------------------- */

static int write_wcon(const char *path, const io_worm *w) {
    io_recording rec;
    memset(&rec, 0, sizeof rec);
    snprintf(rec.format, sizeof rec.format, "wcon");
    snprintf(rec.strain, sizeof rec.strain, "synthetic");
    rec.nworms = 1;
    rec.worms = (io_worm *)w;
    rec.t_to_s = rec.xy_to_um = 1;
    rec.nchunks = 1;
    FILE *f = fopen(path, "wb");
    if (!f) return -1;
    char err[256];
    int rc = io_write_wcon(&rec, wc_write_stdio, f, err, sizeof err);
    if (fclose(f) || rc) {
        fprintf(stderr, "bench_paper: %s: %s\n", path, rc ? err : strerror(errno));
        return -1;
    }
    return 0;
}

static matvar_t *mdbl(size_t r, size_t c, const double *d) {
    size_t dims[2] = {r, c};
    return Mat_VarCreate(NULL, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, (void *)d, 0);
}

static matvar_t *mstruct(const char *name) {
    size_t dims[2] = {1, 1};
    return Mat_VarCreateStruct(name, 2, dims, NULL, 0);
}

static void madd(matvar_t *s, const char *field, matvar_t *v) {
    Mat_VarAddStructField(s, field);
    Mat_VarSetStructFieldByName(s, field, 0, v);
}

/* Worm Tracker 2 features layout: worm.posture.skeleton.x/y (49 x frames, the same memory order
 * as io_worm's frame-major arrays), worm.morphology.length, info.video.resolution.fps. */
static int write_mat(const char *path, const io_worm *w, enum mat_ft ver) {
    mat_t *mat = Mat_CreateVer(path, NULL, ver);
    if (!mat) return -1;
    double fps = w->fps, *len = malloc(sizeof(double) * (size_t)w->nframes);
    for (int f = 0; f < w->nframes; f++) len[f] = w->length_um;
    matvar_t *worm = mstruct("worm"), *posture = mstruct(NULL), *skel = mstruct(NULL), *morph = mstruct(NULL);
    madd(skel, "x", mdbl(NPTS, (size_t)w->nframes, w->x));
    madd(skel, "y", mdbl(NPTS, (size_t)w->nframes, w->y));
    madd(posture, "skeleton", skel);
    madd(worm, "posture", posture);
    madd(morph, "length", mdbl(1, (size_t)w->nframes, len));
    madd(worm, "morphology", morph);
    matvar_t *info = mstruct("info"), *video = mstruct(NULL), *res = mstruct(NULL);
    madd(res, "fps", mdbl(1, 1, &fps));
    madd(video, "resolution", res);
    madd(info, "video", video);
    int rc = Mat_VarWrite(mat, worm, MAT_COMPRESSION_ZLIB) || Mat_VarWrite(mat, info, MAT_COMPRESSION_ZLIB);
    Mat_VarFree(worm);
    Mat_VarFree(info);
    Mat_Close(mat);
    free(len);
    return rc ? -1 : 0;
}

typedef struct {
    int worm_index_joined, frame_number, skeleton_id, timestamp_raw;
    float timestamp_time, coord_x, coord_y;
    unsigned char has_skeleton, is_good_skel;
} trow;

static void attr_d(hid_t obj, const char *name, double v) {
    hid_t sp = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(obj, name, H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_DOUBLE, &v);
    H5Aclose(a);
    H5Sclose(sp);
}

static hid_t tierpsy_dcpl(int rank, const hsize_t *chunk) {
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(dcpl, rank, chunk);
    H5Pset_fletcher32(dcpl);
    H5Pset_shuffle(dcpl);
    H5Pset_deflate(dcpl, 5);
    return dcpl;
}

static int write_tierpsy(const char *path, const io_worm *w) {
    const double mpp = 10.0; /* microns per pixel */
    int n = w->nframes;
    hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (f < 0) return -1;
    trow *rows = calloc((size_t)n, sizeof *rows);
    float *sk = malloc(sizeof(float) * (size_t)n * NPTS * 2);
    for (int i = 0; i < n; i++) {
        rows[i].worm_index_joined = 1;
        rows[i].frame_number = rows[i].timestamp_raw = rows[i].skeleton_id = i;
        rows[i].timestamp_time = (float)(i / FPS);
        rows[i].coord_x = (float)(w->x[(size_t)i * NPTS + NPTS / 2] / mpp);
        rows[i].coord_y = (float)(w->y[(size_t)i * NPTS + NPTS / 2] / mpp);
        rows[i].has_skeleton = rows[i].is_good_skel = 1;
        for (int p = 0; p < NPTS; p++) {
            sk[((size_t)i * NPTS + p) * 2] = (float)(w->x[(size_t)i * NPTS + p] / mpp);
            sk[((size_t)i * NPTS + p) * 2 + 1] = (float)(w->y[(size_t)i * NPTS + p] / mpp);
        }
    }
    hid_t t = H5Tcreate(H5T_COMPOUND, sizeof(trow));
    H5Tinsert(t, "timestamp_raw", HOFFSET(trow, timestamp_raw), H5T_NATIVE_INT32);
    H5Tinsert(t, "timestamp_time", HOFFSET(trow, timestamp_time), H5T_NATIVE_FLOAT);
    H5Tinsert(t, "worm_index_joined", HOFFSET(trow, worm_index_joined), H5T_NATIVE_INT32);
    H5Tinsert(t, "coord_x", HOFFSET(trow, coord_x), H5T_NATIVE_FLOAT);
    H5Tinsert(t, "coord_y", HOFFSET(trow, coord_y), H5T_NATIVE_FLOAT);
    H5Tinsert(t, "frame_number", HOFFSET(trow, frame_number), H5T_NATIVE_INT32);
    H5Tinsert(t, "skeleton_id", HOFFSET(trow, skeleton_id), H5T_NATIVE_INT32);
    H5Tinsert(t, "has_skeleton", HOFFSET(trow, has_skeleton), H5T_NATIVE_UINT8);
    H5Tinsert(t, "is_good_skel", HOFFSET(trow, is_good_skel), H5T_NATIVE_UINT8);
    hsize_t d = (hsize_t)n, maxd = H5S_UNLIMITED, ch = 1000;
    hid_t s = H5Screate_simple(1, &d, &maxd);
    hid_t dcpl = tierpsy_dcpl(1, &ch);
    hid_t td = H5Dcreate2(f, "/trajectories_data", t, s, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    int rc = td < 0 || H5Dwrite(td, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, rows) < 0;
    if (td >= 0) {
        attr_d(td, "fps", FPS);
        attr_d(td, "microns_per_pixel", mpp);
        H5Dclose(td);
    }
    H5Pclose(dcpl);
    H5Sclose(s);
    H5Tclose(t);
    hsize_t d3[3] = {(hsize_t)n, NPTS, 2}, m3[3] = {H5S_UNLIMITED, NPTS, 2}, c3[3] = {25, NPTS, 2};
    s = H5Screate_simple(3, d3, m3);
    dcpl = tierpsy_dcpl(3, c3);
    hid_t sd = H5Dcreate2(f, "/skeleton", H5T_IEEE_F32LE, s, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    rc |= sd < 0 || H5Dwrite(sd, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, sk) < 0;
    if (sd >= 0) H5Dclose(sd);
    H5Pclose(dcpl);
    H5Sclose(s);
    rc |= H5Fclose(f) < 0;
    free(rows);
    free(sk);
    return rc ? -1 : 0;
}

/* ---- gen ----------------------------------------------------------------------------------- */

static int mkdir_p(const char *d) { return mkdir(d, 0777) == 0 || errno == EEXIST ? 0 : -1; }

static int gen(const char *dir, int n, int frames) {
    const char *shared = getenv("SHARED_DATA") ? getenv("SHARED_DATA") : "../shared/data";
    postures P[4];
    for (int k = 0; k < 4; k++)
        if (load_postures(shared, k, &P[k])) return 1;
    char sub[4][4200];
    static const char *const subs[4] = {"wcon", "mat5", "mat73", "tierpsy"};
    if (mkdir_p(dir)) return 1;
    for (int k = 0; k < 4; k++) {
        snprintf(sub[k], sizeof sub[k], "%s/%s", dir, subs[k]);
        if (mkdir_p(sub[k])) return 1;
    }
    char tp[4200];
    snprintf(tp, sizeof tp, "%s/truth.csv", dir);
    FILE *truth = fopen(tp, "w");
    if (!truth) return 1;
    fprintf(truth, "file,K\n");
    double *Ks = malloc(sizeof(double) * (size_t)n);
    for (int i = 0; i < n; i++) { /* a fixed low-discrepancy sequence in log K over 10..300 */
        double u = fmod(0.5 + i * 0.6180339887498949, 1.0);
        Ks[i] = 10.0 * pow(30.0, u);
        fprintf(truth, "rec_%04d,%.17g\n", i, Ks[i]);
    }
    fclose(truth);
    int fail = 0;
    double t0 = wc_now();
#pragma omp parallel for schedule(dynamic, 1) reduction(| : fail)
    for (int i = 0; i < n; i++) {
        const postures *src = &P[i % 4];
        size_t np = (size_t)frames * NPTS;
        double *bx = malloc(sizeof(double) * np), *by = malloc(sizeof(double) * np);
        double *X = malloc(sizeof(double) * np), *Y = malloc(sizeof(double) * np);
        double *t = malloc(sizeof(double) * (size_t)frames);
        int start = (i / 4) * 1009 % (src->nframes > 1 ? src->nframes : 1);
        for (int f = 0; f < frames; f++) { /* forward from start, then back and forth */
            int period = 2 * src->nframes - 2, g = (start + f) % (period > 0 ? period : 1);
            if (g >= src->nframes) g = period - g;
            memcpy(bx + (size_t)f * NPTS, src->x + (size_t)g * NPTS, sizeof(double) * NPTS);
            memcpy(by + (size_t)f * NPTS, src->y + (size_t)g * NPTS, sizeof(double) * NPTS);
            t[f] = f / FPS;
        }
        if (synth_move_linear(bx, by, NPTS, frames, Ks[i], X, Y)) {
            fprintf(stderr, "bench_paper: recording %d: the RFT placement did not converge\n", i);
            fail = 1;
        } else {
            for (size_t j = 0; j < np; j++) { /* to the plate, to 1 nm as WT2's export */
                X[j] = round((X[j] + 20000.0) * 1000.0) / 1000.0;
                Y[j] = round((Y[j] + 20000.0) * 1000.0) / 1000.0;
            }
            io_worm w;
            memset(&w, 0, sizeof w);
            snprintf(w.id, sizeof w.id, "1");
            w.nframes = frames;
            w.npts = NPTS;
            w.t = t;
            w.x = X;
            w.y = Y;
            w.fps = FPS;
            w.length_um = IO_POSTURE_DEFAULT_LENGTH_UM;
            char p[4400];
            snprintf(p, sizeof p, "%s/rec_%04d.wcon", sub[0], i);
            fail |= write_wcon(p, &w) != 0;
#pragma omp critical(bench_paper_hdf5)
            { /* HDF5 (serial build) and libmatio: one thread at a time */
                snprintf(p, sizeof p, "%s/rec_%04d_features.mat", sub[1], i);
                fail |= write_mat(p, &w, MAT_FT_MAT5) != 0;
                snprintf(p, sizeof p, "%s/rec_%04d_features.mat", sub[2], i);
                fail |= write_mat(p, &w, MAT_FT_MAT73) != 0;
                snprintf(p, sizeof p, "%s/rec_%04d_skeletons.hdf5", sub[3], i);
                fail |= write_tierpsy(p, &w) != 0;
            }
        }
        free(bx);
        free(by);
        free(X);
        free(Y);
        free(t);
    }
    fprintf(stderr, "bench_paper: %d recordings of %d frames in %.1f s -> %s\n", n, frames, wc_now() - t0, dir);
    for (int k = 0; k < 4; k++) {
        free(P[k].x);
        free(P[k].y);
    }
    free(Ks);
    return fail;
}

/* ---- read ---------------------------------------------------------------------------------- */

static int readbench(int argc, char **argv) {
    int repeat = 5, first = 0;
    if (argc > 1 && strcmp(argv[0], "-r") == 0) {
        repeat = atoi(argv[1]);
        first = 2;
    }
    if (repeat < 1 || first >= argc) return 2;
    printf("%-34s %7s %8s %9s %9s %10s %12s %12s\n", "file", "frames", "file_MB", "median_s", "cpu_s", "file_MB/s",
           "decoded_MB/s", "(cpu) MB/s");
    double *ts = malloc(sizeof(double) * (size_t)repeat), *cs = malloc(sizeof(double) * (size_t)repeat);
    for (int a = first; a < argc; a++) {
        struct stat st;
        if (stat(argv[a], &st)) {
            fprintf(stderr, "bench_paper: %s: %s\n", argv[a], strerror(errno));
            return 1;
        }
        long nf = 0, np = 0;
        for (int r = -1; r < repeat; r++) {
            io_recording rec;
            char err[512];
            double t0 = wc_now(), c0 = cpu_now();
            if (io_read(argv[a], NULL, &rec, err, sizeof err)) {
                fprintf(stderr, "bench_paper: %s\n", err);
                return 1;
            }
            double dt = wc_now() - t0, dc = cpu_now() - c0;
            if (r >= 0) {
                ts[r] = dt;
                cs[r] = dc;
            }
            nf = rec.worms[0].nframes;
            np = rec.worms[0].npts;
            io_recording_free(&rec);
        }
        qsort(ts, (size_t)repeat, sizeof *ts, cmpd);
        qsort(cs, (size_t)repeat, sizeof *cs, cmpd);
        double med = ts[repeat / 2], cmed = cs[repeat / 2], dec = 8.0 * (double)nf * (2.0 * (double)np + 1.0);
        const char *name = argv[a] + strlen(argv[a]); /* the last two components of the path */
        for (int slashes = 0; name > argv[a]; name--)
            if (name[-1] == '/' && ++slashes == 2) break;
        printf("%-34s %7ld %8.1f %9.4f %9.4f %10.0f %12.0f %12.0f\n", name, nf, st.st_size / 1e6, med, cmed,
               st.st_size / 1e6 / med, dec / 1e6 / med, dec / 1e6 / cmed);
        fflush(stdout);
    }
    free(ts);
    free(cs);
    return 0;
}

int main(int argc, char **argv) {
    /* as the CLI (app/main.c): keep freed memory, so repeated reads measure the readers */
    mallopt(M_MMAP_THRESHOLD, 64 << 20);
    mallopt(M_TRIM_THRESHOLD, 256 << 20);
    if (argc >= 4 && strcmp(argv[1], "gen") == 0) {
        int n = atoi(argv[3]), frames = argc > 4 ? atoi(argv[4]) : 27000;
        if (n < 1 || frames < 2) return 2;
        return gen(argv[2], n, frames);
    }
    if (argc >= 3 && strcmp(argv[1], "read") == 0) {
        int rc = readbench(argc - 2, argv + 2);
        if (rc != 2) return rc;
    }
    fprintf(stderr, "usage: bench_paper gen DIR N [FRAMES=27000]\n"
                    "       bench_paper read [-r REPEAT] FILE...\n");
    return 2;
}
