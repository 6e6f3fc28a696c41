/* matio_api.c — opening libmatio on first use (matio_api_priv.h). */
#define IO_MATIO_NO_REDIRECT
#include "io/matio_api_priv.h"
#include "base/base_dl_priv.h"

#include <pthread.h>

io_matio_api io_matio;

#ifndef WC_SONAME /* set by CMakeLists.txt from the library the build found */
#define WC_SONAME "libmatio.so.11"
#endif
static const char *const k_names[] = {WC_SONAME, "libmatio.so.11", "libmatio.so", NULL};
#define IO_MATIO_NAME(s) #s,
static const char *const k_syms[] = {IO_MATIO_SYMS(IO_MATIO_NAME) NULL};
#define IO_MATIO_SLOT(s) (void *)&io_matio.s,
static void *const k_slots[] = {IO_MATIO_SYMS(IO_MATIO_SLOT) NULL};
static wc_dl_lib k_lib = {k_names, "libmatio11", k_syms, k_slots, ""};
static pthread_once_t g_once = PTHREAD_ONCE_INIT;

static void load(void) { wc_dl_open(&k_lib); }

int io_matio_load(char *err, size_t errlen) {
    pthread_once(&g_once, load);
    return wc_dl_status(&k_lib, err, errlen);
}
