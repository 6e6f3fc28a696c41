/* fuzz_mat.c — MATLAB files through io_read (Worm Tracker 2 features, then eigenworm amplitudes
 * against a valid basis written beside the input). Built twice:
 *   fuzz_mat5   the input is a whole MAT v5 file (libmatio's v5 path, our tag walk, zlib);
 *   fuzz_mat73  the input is the HDF5 part of a MAT v7.3 file, after the fixed 512-byte MATLAB
 *               header (libmatio's v7.3 path through HDF5), so mutations land on HDF5 structure.
 * See fuzz_common.h. */
#include "fuzz_common.h"

#include <matio.h>

static char basis_path[700];

/* The 7 x 48 eigenworm basis the amplitude files are rebuilt with (any finite values do). */
static void write_basis(void) {
    snprintf(basis_path, sizeof basis_path, "%s/eigenWorms.mat", fz_tmpdir());
    double E[7 * 48];
    for (int i = 0; i < 7 * 48; i++) E[i] = sin(0.37 * i) * 0.3;
    mat_t *m = Mat_CreateVer(basis_path, NULL, MAT_FT_MAT5);
    size_t dims[2] = {7, 48};
    matvar_t *v = Mat_VarCreate("eigenWorms", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, E, 0);
    if (!m || !v || Mat_VarWrite(m, v, MAT_COMPRESSION_NONE) != 0) {
        fprintf(stderr, "fuzz_mat: cannot write the basis\n");
        abort();
    }
    Mat_VarFree(v);
    Mat_Close(m);
}

int LLVMFuzzerInitialize(int *argc, char ***argv) {
    (void)argc;
    (void)argv;
    fz_tmpdir();
    atexit(fz_cleanup);
    write_basis();
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    io_read_def def = io_read_default_def();
    def.eigen_basis = basis_path;
#ifdef FUZZ_MAT73
    /* MATLAB 7.3 header: 116 bytes of text, 8 of subsystem offset, version 0x0200, "IM", then
     * zeros to the HDF5 superblock at 512 */
    static uint8_t *buf;
    static size_t cap;
    if (cap < size + 512) {
        free(buf);
        cap = size + 512;
        buf = malloc(cap);
        if (!buf) abort();
    }
    memset(buf, 0, 512);
    memset(buf, ' ', 116);
    static const char text[] = "MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Jan  1 00:00:00 2024 HDF5 schema 1.00 .";
    memcpy(buf, text, sizeof text - 1);
    buf[124] = 0x00;
    buf[125] = 0x02;
    buf[126] = 'I';
    buf[127] = 'M';
    memcpy(buf + 512, data, size);
    const char *path = fz_write("fuzz.mat", buf, size + 512);
#else
    const char *path = fz_write("fuzz.mat", data, size);
#endif
    fz_read_file(io_read, path, &def);
    return 0;
}
