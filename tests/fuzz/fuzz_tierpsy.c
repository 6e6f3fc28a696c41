/* fuzz_tierpsy.c — Tierpsy HDF5 files (io_read_tierpsy: /trajectories_data table, skeleton arrays,
 * unit attributes, /experiment_info), featuresN and skeletons layouts. See fuzz_common.h. */
#include "fuzz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    const char *path = fz_write("fuzz.hdf5", data, size);
    io_read_def def = io_read_default_def();
    fz_read_file(io_read_tierpsy, path, &def);
    return 0;
}
