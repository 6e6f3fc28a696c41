/* fuzz_npy.c — NumPy .npy kymograms (io_read_npy_kymogram: the header dict parser, dtype, shape,
 * byte order, Fortran order). See fuzz_common.h. */
#include "fuzz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    const char *path = fz_write("fuzz.npy", data, size);
    io_read_def def = io_read_default_def();
    fz_read_file(io_read_npy_kymogram, path, &def);
    return 0;
}
