/* fuzz_common.h — shared by the libFuzzer targets in tests/fuzz/ (one fuzz_<reader>.c each).
 *
 * Every target calls the library's public entry points (io_read_*, scene_load, rft_*), exactly
 * as a user's program would, and then checks what the library promises for every input:
 *  - failure: a non-zero code, a one-line message naming the file, nothing left allocated in the
 *    recording;
 *  - success: every worm with frames and points, times finite and increasing,
 *    coordinates finite or NaN (NaN = no skeleton), never infinite.
 * A broken promise aborts, which libFuzzer reports like a crash. Inputs that readers open by name
 * are written to one file in a private temporary directory (on /dev/shm when there is one).
 * Recordings that read are also preprocessed and predicted at a fixed drag ratio when they are
 * small, so the readers' output reaches the RFT pipeline as well.
 */
#ifndef WC_FUZZ_COMMON_H
#define WC_FUZZ_COMMON_H

#define _POSIX_C_SOURCE 200809L
#include <fcntl.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "io/io.h"
#include "rft/rft.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerInitialize(int *argc, char ***argv);

static char fz_dir[512];

/* A private directory for the input file (and whatever a target writes beside it). */
static const char *fz_tmpdir(void) {
    if (fz_dir[0]) return fz_dir;
    struct stat st;
    const char *base = stat("/dev/shm", &st) == 0 && S_ISDIR(st.st_mode) && access("/dev/shm", W_OK) == 0
                           ? "/dev/shm"
                           : (getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    snprintf(fz_dir, sizeof fz_dir, "%s/wcfuzz.XXXXXX", base);
    if (!mkdtemp(fz_dir)) {
        perror("mkdtemp");
        abort();
    }
    return fz_dir;
}

static void fz_cleanup(void) {
    if (!fz_dir[0]) return;
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", fz_dir);
    if (system(cmd) != 0) { /* best effort */ }
}

/* Write bytes to DIR/name (replacing it) and return the path (static buffer). */
static const char *fz_write(const char *name, const void *data, size_t size) {
    static char path[700];
    if (!fz_dir[0]) {
        fz_tmpdir();
        atexit(fz_cleanup);
    }
    snprintf(path, sizeof path, "%s/%s", fz_dir, name);
    int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0600);
    if (fd < 0) {
        perror(path);
        abort();
    }
    const uint8_t *p = data;
    while (size) {
        ssize_t w = write(fd, p, size);
        if (w <= 0) {
            perror("write");
            abort();
        }
        p += w;
        size -= (size_t)w;
    }
    close(fd);
    return path;
}

#define FZ_CHECK(cond, ...)                                                   \
    do {                                                                      \
        if (!(cond)) {                                                        \
            fprintf(stderr, "fuzz check failed: %s: ", #cond);                \
            fprintf(stderr, __VA_ARGS__);                                     \
            fputc('\n', stderr);                                              \
            abort();                                                          \
        }                                                                     \
    } while (0)

/* The error contract: named file (or, for messages about a file the input names, some file),
 * one line, nothing allocated. */
static void fz_check_failure(int rc, const char *err, const char *name, const io_recording *rec) {
    FZ_CHECK(rc < 0, "rc %d", rc);
    FZ_CHECK(err[0] != 0, "empty message for rc %d", rc);
    FZ_CHECK(strchr(err, '\n') == NULL && strchr(err, '\r') == NULL, "message has a line break: %s", err);
    if (name) FZ_CHECK(strstr(err, name) != NULL, "message does not name %s: %s", name, err);
    FZ_CHECK(rec->nworms == 0 && rec->worms == NULL && rec->metadata_json == NULL,
             "failed read left %d worms allocated", rec->nworms);
}

/* What a successful read promises (a WCON file may hold no worm at all: "data": []). */
static void fz_check_recording(const io_recording *rec) {
    FZ_CHECK(rec->nworms >= 0 && (rec->nworms == 0 || rec->worms), "success with %d worms", rec->nworms);
    for (int i = 0; i < rec->nworms; i++) {
        const io_worm *w = &rec->worms[i];
        FZ_CHECK(w->nframes >= 1 && w->npts >= 1, "worm %d: %d frames x %d points", i, w->nframes, w->npts);
        FZ_CHECK(w->t && w->x && w->y, "worm %d: missing arrays", i);
        for (int f = 0; f < w->nframes; f++) {
            FZ_CHECK(isfinite(w->t[f]), "worm %d: t[%d] = %g", i, f, w->t[f]);
            if (f) FZ_CHECK(w->t[f] > w->t[f - 1], "worm %d: t[%d] = %.17g after %.17g", i, f, w->t[f], w->t[f - 1]);
        }
        for (size_t k = 0; k < (size_t)w->nframes * (size_t)w->npts; k++)
            FZ_CHECK(!isinf(w->x[k]) && !isinf(w->y[k]), "worm %d: infinite coordinate at %zu", i, k);
    }
}

/* Preprocess and predict the first worm with skeletons (small recordings only: the point is the
 * code paths, not the physics). Any failure must be a clean error. */
static void fz_predict(const io_recording *rec) {
    for (int i = 0; i < rec->nworms; i++) {
        const io_worm *w = &rec->worms[i];
        if (w->holds != IO_HOLDS_SKELETON || w->npts < 3 || w->nframes < 2 || w->nframes > 2000 ||
            (size_t)w->nframes * (size_t)w->npts > 200000)
            continue;
        rft_preproc_def pd = rft_preproc_default_def();
        if (isfinite(w->length_um) && w->length_um > 0) pd.length_um = w->length_um;
        rft_track tr;
        char err[512] = "";
        int rc = rft_preprocess(w->t, w->fps, w->x, w->y, w->nframes, w->npts, &pd, &tr, err, sizeof err);
        if (rc != WC_OK) {
            FZ_CHECK(err[0] && !strchr(err, '\n'), "preprocess rc %d, message '%s'", rc, err);
            return;
        }
        rft_predict_def d = rft_predict_default_def();
        d.fit_ratio = 0;
        d.ratio = 20.0;
        rft_prediction p;
        rc = rft_predict(&tr, &d, w->posture_only, &p, err, sizeof err);
        if (rc == WC_OK) {
            FZ_CHECK(p.nrows >= 2, "prediction with %d rows", p.nrows);
            rft_prediction_free(&p);
        } else {
            FZ_CHECK(err[0] && !strchr(err, '\n'), "predict rc %d, message '%s'", rc, err);
        }
        rft_track_free(&tr);
        return;
    }
}

/* Read with fn, check the contract, free. */
typedef int (*fz_reader)(const char *, const io_read_def *, io_recording *, char *, size_t);
static void fz_read_file(fz_reader fn, const char *path, const io_read_def *def) {
    io_recording rec;
    char err[1024] = "";
    int rc = fn(path, def, &rec, err, sizeof err);
    if (rc == WC_OK) {
        fz_check_recording(&rec);
        fz_predict(&rec);
        io_recording_free(&rec);
    } else {
        fz_check_failure(rc, err, fz_dir, &rec);
    }
}

#endif
