/* zip_api.c — opening libzip on first use (zip_api_priv.h). */
#define IO_ZIP_NO_REDIRECT
#include "io/zip_api_priv.h"
#include "base/base_dl_priv.h"

#include <pthread.h>

io_zip_api io_zip;

#ifndef WC_SONAME /* set by CMakeLists.txt from the library the build found */
#define WC_SONAME "libzip.so.4"
#endif
static const char *const k_names[] = {WC_SONAME, "libzip.so.4", "libzip.so", NULL};
#define IO_ZIP_NAME(s) #s,
static const char *const k_syms[] = {IO_ZIP_SYMS(IO_ZIP_NAME) NULL};
#define IO_ZIP_SLOT(s) (void *)&io_zip.s,
static void *const k_slots[] = {IO_ZIP_SYMS(IO_ZIP_SLOT) NULL};
static wc_dl_lib k_lib = {k_names, "libzip4", k_syms, k_slots, ""};
static pthread_once_t g_once = PTHREAD_ONCE_INIT;

static void load(void) { wc_dl_open(&k_lib); }

int io_zip_load(char *err, size_t errlen) {
    pthread_once(&g_once, load);
    return wc_dl_status(&k_lib, err, errlen);
}
