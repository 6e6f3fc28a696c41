/* fuzz_wcon_zip.c — zipped WCON (.wcon.zip, libzip) through io_read_wcon on a file: archive
 * structure, entry choice, chunk links between entries. See fuzz_common.h. */
#include "fuzz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    const char *path = fz_write("fuzz.wcon.zip", data, size);
    io_read_def def = io_read_default_def();
    fz_read_file(io_read_wcon, path, &def);
    return 0;
}
