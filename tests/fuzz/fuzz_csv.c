/* fuzz_csv.c — CSV skeletons (io_read_csv). See fuzz_common.h. */
#include "fuzz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    const char *path = fz_write("fuzz.csv", data, size);
    io_read_def def = io_read_default_def();
    fz_read_file(io_read_csv, path, &def);
    return 0;
}
