/* fuzz_wcon.c — WCON text through io_read_wcon_buffer (the streaming yajl reader, units parser,
 * merging of records and ids); see fuzz_common.h for what is checked. */
#include "fuzz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    io_recording rec;
    char err[1024] = "";
    io_read_def def = io_read_default_def();
    int rc = io_read_wcon_buffer("fuzz.wcon", (const char *)data, size, &def, &rec, err, sizeof err);
    if (rc == WC_OK) {
        fz_check_recording(&rec);
        fz_predict(&rec);
        io_recording_free(&rec);
    } else {
        fz_check_failure(rc, err, "fuzz.wcon", &rec);
    }
    return 0;
}
