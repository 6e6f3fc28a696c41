/* fuzz_seeds.c — writes the seed corpora of the fuzz targets: OUT/<target>/ for every target,
 * small valid files of its format from tests/samples.c (several sizes and layouts). The run
 * script (tests/fuzz/run.sh) adds the committed fixtures (tests/fixtures/wcon, the scenes folder),
 * the regression inputs of tests/bad and, when present beside the checkout, the WCON
 * conformance suite of ../shared/data (never copied into the repository).
 *   fuzz_seeds OUT */
#define _POSIX_C_SOURCE 200809L
#include "samples.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char *out;
static int failures;

static const char *dir(const char *target) {
    static char p[4096];
    snprintf(p, sizeof p, "%s/%s", out, target);
    if (mkdir(p, 0777) != 0 && errno != EEXIST) {
        perror(p);
        exit(1);
    }
    return p;
}

static const char *file(const char *target, const char *name) {
    static char p[4200];
    snprintf(p, sizeof p, "%s/%s", dir(target), name);
    return p;
}

static void check(int rc, const char *what) {
    if (rc != 0) {
        fprintf(stderr, "fuzz_seeds: cannot write %s\n", what);
        failures++;
    }
}

/* A MAT v7.3 file without its 512-byte MATLAB header: what fuzz_mat73 takes. */
static void strip_header(const char *src, const char *dst) {
    FILE *f = fopen(src, "rb");
    if (!f) return check(-1, src);
    static unsigned char buf[1 << 20];
    size_t n = fread(buf, 1, sizeof buf, f);
    fclose(f);
    remove(src);
    if (n <= 512) return check(-1, src);
    FILE *g = fopen(dst, "wb");
    if (!g || fwrite(buf + 512, 1, n - 512, g) != n - 512) check(-1, dst);
    if (g) fclose(g);
}

/* fuzz_rft input (see fuzz_rft.c): a crawling worm, int16 coordinates in 0.1 um, with flags. */
static void rft_seed(const char *name, int npts, int flags, int gap_tenths, int nframes, int nan_frame,
                     int jump_frame) {
    FILE *f = fopen(file("rft", name), "wb");
    if (!f) return check(-1, name);
    unsigned char h[5] = {(unsigned char)(npts - 3), (unsigned char)flags, (unsigned char)gap_tenths, 0x70, 0x0b};
    fwrite(h, 1, 5, f); /* fps = 1 + 2928/100 = 30.28 */
    for (int fr = 0; fr < nframes; fr++) {
        uint16_t dt = fr == jump_frame ? 0xFFFF : 33;
        fwrite(&dt, 2, 1, f);
        for (int c = 0; c < 2; c++)
            for (int p = 0; p < npts; p++) {
                double s = (double)p / (npts - 1);
                double v = c == 0 ? 1000.0 * s + 4.0 * fr : 60.0 * sin(6.2831853 * (s / 0.65 - fr / 60.0));
                int16_t q = fr == nan_frame ? INT16_MIN : (int16_t)lround(v * 10.0 / 4.0);
                fwrite(&q, 2, 1, f);
            }
    }
    fclose(f);
}

int main(int argc, char **argv) {
    if (argc != 2) {
        fprintf(stderr, "usage: fuzz_seeds OUTDIR\n");
        return 2;
    }
    out = argv[1];
    if (mkdir(out, 0777) != 0 && errno != EEXIST) {
        perror(out);
        return 1;
    }
    check(smp_wcon(file("wcon", "plain.wcon"), 4, 5, 0), "wcon");
    check(smp_wcon(file("wcon", "extras.wcon"), 3, 4, 1), "wcon");
    check(smp_wcon(file("wcon", "two.wcon"), 3, 3, 2), "wcon");
    check(smp_wcon(file("wcon", "long.wcon"), 40, 12, 0), "wcon");
    check(smp_wcon_zip(file("wcon_zip", "one.wcon.zip"), 4, 5), "zip");
    check(smp_wcon_zip_chunked(file("wcon_zip", "chunked.wcon.zip"), 3, 4), "zip");
    check(smp_csv(file("csv", "small.csv"), 6, 5), "csv");
    check(smp_csv(file("csv", "longer.csv"), 40, 12), "csv");
    check(smp_npy(file("npy", "f8.npy"), 8, 6, 0), "npy");
    check(smp_npy(file("npy", "f4_fortran.npy"), 6, 5, 1), "npy");
    check(smp_npy(file("npy", "v2.npy"), 5, 24, 2), "npy");
    check(smp_wt2_mat(file("mat5", "wt2_z.mat"), SMP_MAT5, 1, 6, 8), "mat5");
    check(smp_wt2_mat(file("mat5", "wt2_plain.mat"), SMP_MAT5, 0, 5, 6), "mat5");
    check(smp_eigen_mat(file("mat5", "eigen.mat"), SMP_MAT5, 8), "mat5");
    const char *tmp = file("mat73", "tmp.mat");
    char tmpc[4200];
    snprintf(tmpc, sizeof tmpc, "%s", tmp);
    check(smp_wt2_mat(tmpc, SMP_MAT73, 0, 5, 6), "mat73");
    strip_header(tmpc, file("mat73", "wt2.h5"));
    check(smp_wt2_mat(tmpc, SMP_MAT73, 1, 5, 6), "mat73");
    strip_header(tmpc, file("mat73", "wt2_z.h5"));
    check(smp_eigen_mat(tmpc, SMP_MAT73, 6), "mat73");
    strip_header(tmpc, file("mat73", "eigen.h5"));
    check(smp_tierpsy(file("tierpsy", "featuresN.hdf5"), 1, 0, 1, 5, 6), "tierpsy");
    check(smp_tierpsy(file("tierpsy", "featuresN_z.hdf5"), 1, 1, 2, 5, 6), "tierpsy");
    check(smp_tierpsy(file("tierpsy", "skeletons.hdf5"), 0, 0, 2, 4, 5), "tierpsy");
    check(smp_tierpsy(file("tierpsy", "skeletons_z.hdf5"), 0, 1, 1, 6, 5), "tierpsy");
    rft_seed("plain", 12, 1, 10, 30, -1, -1);
    rft_seed("fit", 10, 1 | 4, 10, 40, -1, -1);
    rft_seed("power", 8, 1 | 2 | 4, 10, 12, -1, -1);
    rft_seed("gaps", 9, 1 | 4, 3, 30, 7, 20);
    rft_seed("body", 7, 8 | 16 | 32, 10, 20, 5, -1);
    return failures ? 1 : 0;
}
