/* test_io_limits.c — readers refuse, before allocating, what a file claims but does not hold:
 * MAT v5 dimensions against the bytes of the data (libmatio trusts them: a 49 kB file claiming
 * 2,000,000 frames was read, 4.6 GB, exit 0), struct nesting, decompression bombs, NumPy shapes
 * against the file size; and the frame and memory limits of io_read_def hold for every reader.
 * The files are written by tests/samples.c and damaged here. */
#define _GNU_SOURCE /* memmem */
#include "testutil.h"
#include "io/io.h"
#include "samples.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void expect(const char *path, const io_read_def *def, int code, const char *want1, const char *want2) {
    io_recording r;
    char err[1024] = "";
    int rc = io_read(path, def, &r, err, sizeof err);
    if (rc != code || !strstr(err, path) || (want1 && !strstr(err, want1)) || (want2 && !strstr(err, want2)) ||
        strchr(err, '\n'))
        fail_msg("%s: rc %d (want %d): %s (want '%s', '%s')", path, rc, code, err, want1 ? want1 : "",
                 want2 ? want2 : "");
    assert_null(r.worms);
}

static void t_mat5_dims_against_bytes(void **s) {
    (void)s;
    for (int z = 0; z < 2; z++) {
        const char *p = tu_tmppath(z ? "dims_z.mat" : "dims.mat");
        assert_int_equal(smp_wt2_mat(p, SMP_MAT5, z, 60, 49), 0);
        io_recording r;
        char err[512];
        assert_int_equal(io_read(p, NULL, &r, err, sizeof err), WC_OK); /* the original reads */
        assert_int_equal(r.worms[0].nframes, 60);
        io_recording_free(&r);
        assert_int_equal(smp_patch_mat5_dims(p, 49, 60, 49, 2000000), 1);
        expect(p, NULL, WC_EFORMAT, "worm.posture.skeleton.x: claims 49 x 2000000 elements", "holds 23520 bytes");
        remove(p);
    }
}

static void t_mat5_eigen_dims(void **s) {
    (void)s;
    const char *p = tu_tmppath("eigen_dims.mat"), *b = tu_tmppath("eigenWorms.mat");
    assert_int_equal(smp_eigen_mat(p, SMP_MAT5, 80), 0);
    assert_int_equal(smp_basis_mat(b), 0);
    io_read_def d = io_read_default_def();
    d.eigen_basis = b;
    io_recording r;
    char err[512];
    assert_int_equal(io_read(p, &d, &r, err, sizeof err), WC_OK);
    io_recording_free(&r);
    /* 6 x 80 -> 6 x 500,000,000: 24 GB once rebuilt into skeletons */
    assert_int_equal(smp_patch_mat5_dims(p, 6, 80, 6, 500000000), 1);
    expect(p, &d, WC_EFORMAT, "timeSeriesNoNaN: claims 6 x 500000000 elements", "damaged dimensions");
    remove(p);
    remove(b);
}

static void t_mat5_nesting_and_bombs(void **s) {
    (void)s;
    const char *p = tu_tmppath("nested.mat");
    assert_int_equal(smp_mat5_nested(p, 10), 0);
    expect(p, NULL, WC_EFORMAT, "worm.posture: missing", NULL); /* fine structurally: just not a features file */
    assert_int_equal(smp_mat5_nested(p, 200), 0);
    expect(p, NULL, WC_EFORMAT, "worm.a.a.a", "nested more than 32 levels deep");
    /* 16 MB of zeros in a 16 kB file, read with a 4 MB limit: refused before anything is inflated
     * into memory (tests/bad has one at the automatic limit: 400 MB from 400 kB) */
    assert_int_equal(smp_mat5_zeros(p, 2000000), 0);
    io_read_def d = io_read_default_def();
    d.limit_bytes = 4 << 20;
    expect(p, &d, WC_ELIMIT, "decompresses to more than the memory limit of 4.19 MB", NULL);
    /* at the automatic limit it is read structurally and refused as not a features file */
    expect(p, NULL, WC_EFORMAT, "worm: expected a struct", NULL);
    remove(p);
}

static void t_limits_every_reader(void **s) {
    (void)s;
    struct { const char *name; int (*mk)(const char *); int frames; } files[] = {
        {"lim.wcon", NULL, 40}, {"lim.csv", NULL, 40}, {"lim.npy", NULL, 40},
        {"lim_v5.mat", NULL, 40}, {"lim_v73.mat", NULL, 40}, {"lim.hdf5", NULL, 40},
    };
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        const char *p = tu_tmppath(files[i].name);
        switch (i) {
        case 0: assert_int_equal(smp_wcon(p, 40, 12, 0), 0); break;
        case 1: assert_int_equal(smp_csv(p, 40, 12), 0); break;
        case 2: assert_int_equal(smp_npy(p, 40, 10, 0), 0); break;
        case 3: assert_int_equal(smp_wt2_mat(p, SMP_MAT5, 1, 40, 12), 0); break;
        case 4: assert_int_equal(smp_wt2_mat(p, SMP_MAT73, 0, 40, 12), 0); break;
        case 5: assert_int_equal(smp_tierpsy(p, 1, 1, 1, 40, 12), 0); break;
        }
        io_read_def d = io_read_default_def();
        io_recording r;
        char err[512];
        int rc = io_read(p, &d, &r, err, sizeof err);
        if (rc) print_message("%s: %s\n", p, err);
        assert_int_equal(rc, WC_OK);
        assert_int_equal(r.worms[0].nframes, 40);
        io_recording_free(&r);
        d.limit_frames = 39;
        expect(p, &d, WC_ELIMIT, "exceed the frame limit of 39", NULL);
        d.limit_frames = 40;
        assert_int_equal(io_read(p, &d, &r, err, sizeof err), WC_OK);
        io_recording_free(&r);
        d.max_frames = 30; /* what is kept counts */
        d.limit_frames = 30;
        assert_int_equal(io_read(p, &d, &r, err, sizeof err), WC_OK);
        assert_int_equal(r.worms[0].nframes, 30);
        io_recording_free(&r);
        remove(p);
    }
}

static void t_memory_limit(void **s) {
    (void)s;
    const char *p = tu_tmppath("mem_v5.mat");
    assert_int_equal(smp_wt2_mat(p, SMP_MAT5, 1, 400, 49), 0);
    io_read_def d = io_read_default_def();
    d.limit_bytes = 100000; /* the skeletons alone are 400 x 49 x 2 doubles = 314 kB */
    expect(p, &d, WC_ELIMIT, "memory limit", NULL);
    d.limit_bytes = 0;
    io_recording r;
    char err[512];
    assert_int_equal(io_read(p, &d, &r, err, sizeof err), WC_OK);
    io_recording_free(&r);
    const char *h = tu_tmppath("mem.hdf5");
    assert_int_equal(smp_tierpsy(h, 1, 1, 1, 400, 49), 0);
    d.limit_bytes = 100000;
    expect(h, &d, WC_ELIMIT, "memory limit", NULL);
    const char *n = tu_tmppath("mem.npy");
    assert_int_equal(smp_npy(n, 400, 24, 0), 0);
    expect(n, &d, WC_ELIMIT, "memory limit", NULL);
    remove(p);
    remove(h);
    remove(n);
}

/* A .npy whose shape claims 2^31 / 26 frames of 24 angles in a 1 kB file: refused as truncated
 * before the 16 GB buffer is allocated. */
static void t_npy_shape_against_size(void **s) {
    (void)s;
    const char *p = tu_tmppath("shape.npy");
    assert_int_equal(smp_npy(p, 5, 24, 0), 0);
    size_t n;
    char *b = tu_read_file(p, &n);
    assert_non_null(b);
    char *q = memmem(b, n, "(5, 24), }", 10);
    assert_non_null(q);
    char patched[8192];
    size_t pre = (size_t)(q - b);
    const char *rep = "(82595524, 24), }"; /* 17 bytes over "(5, 24), }" and 7 of the padding spaces */
    assert_true(q[10] == ' ' && q[16] == ' ');
    memcpy(patched, b, pre);
    memcpy(patched + pre, rep, 17);
    memcpy(patched + pre + 17, q + 17, n - pre - 17);
    assert_int_equal(tu_write_file(p, patched, n), 0);
    expect(p, NULL, WC_EFORMAT, "data: truncated", "of 15858340608 bytes");
    free(b);
    remove(p);
}

/* The HDF5 object-header checks accept both header versions, continuation chunks and big attributes,
 * and refuse a damaged attribute message before HDF5 decodes it (libhdf5 read past and after freed
 * buffers decoding such messages, from H5Aexists_by_name). */
static void t_h5_headers(void **s) {
    (void)s;
    const char *p = tu_tmppath("h5v.hdf5");
    for (int latest = 0; latest < 2; latest++)
        for (int extra = 0; extra <= 12; extra += 3) {
            if (latest && extra > 3) continue;       /* more would go to dense storage */
            assert_int_equal(smp_tierpsy_attrs(p, latest, extra), 0);
            io_recording r;
            char err[512] = "";
            int rc = io_read(p, NULL, &r, err, sizeof err);
            if (rc) print_message("latest %d, %d extra attributes: %s\n", latest, extra, err);
            assert_int_equal(rc, WC_OK);
            assert_true(r.worms[0].fps == 25.0);
            size_t n;
            char *b = tu_read_file(p, &n);
            assert_non_null(b);
            if (latest) assert_non_null(memmem(b, n, "OHDR", 4));
            if (latest && extra) assert_non_null(memmem(b, n, "OCHK", 4)); /* a continuation block was needed */
            if (!latest && extra) assert_true(n > 8 * 100 * (size_t)extra);
            free(b);
            io_recording_free(&r);
        }
    /* a version-1 file whose fps attribute message claims a 65535-byte name */
    assert_int_equal(smp_tierpsy(p, 1, 0, 1, 8, 10), 0);
    size_t n;
    char *b = tu_read_file(p, &n);
    assert_non_null(b);
    /* attribute message v1: version 1, reserved, name size 4 ("fps" + NUL), then "fps\0" padded */
    char *q = NULL;
    for (size_t i = 0; i + 16 <= n && !q; i++)
        if (b[i] == 1 && b[i + 1] == 0 && b[i + 2] == 4 && b[i + 3] == 0 && !memcmp(b + i + 8, "fps\0", 4)) q = b + i;
    assert_non_null(q);
    q[2] = (char)0xFF;
    q[3] = (char)0xFF;
    assert_int_equal(tu_write_file(p, b, n), 0);
    expect(p, NULL, WC_EFORMAT, "/trajectories_data: attribute name of 65535 bytes outside the message", NULL);
    /* the same message with a datatype claiming a 16-bit exponent field in a 64-bit float that
     * starts past its precision */
    q[2] = 4;
    q[3] = 0;
    unsigned char *dt = (unsigned char *)q + 16; /* after the 8-byte header and the padded name */
    assert_int_equal(dt[0] & 0x0F, 1);           /* a float */
    dt[8 + 4] = 70;                              /* exponent location past the 64 bits */
    assert_int_equal(tu_write_file(p, b, n), 0);
    expect(p, NULL, WC_EFORMAT, "/trajectories_data: float datatype with an impossible bit layout", NULL);
    free(b);
    remove(p);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(t_mat5_dims_against_bytes), cmocka_unit_test(t_mat5_eigen_dims),
        cmocka_unit_test(t_mat5_nesting_and_bombs), cmocka_unit_test(t_limits_every_reader),
        cmocka_unit_test(t_memory_limit),           cmocka_unit_test(t_npy_shape_against_size),
        cmocka_unit_test(t_h5_headers),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
