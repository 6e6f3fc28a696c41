/* hdf5_api.c — opening HDF5 on first use (hdf5_api_priv.h). */
#define IO_HDF5_NO_REDIRECT
#include "io/hdf5_api_priv.h"
#include "base/base_dl_priv.h"

#include <pthread.h>

io_hdf5_api io_hdf5;

#ifndef WC_SONAME /* set by CMakeLists.txt from the library the build found */
#define WC_SONAME "libhdf5_serial.so.103"
#endif
static const char *const k_names[] = {WC_SONAME, "libhdf5_serial.so.103", "libhdf5_serial.so", NULL};
#define IO_HDF5_NAME(s) #s,
static const char *const k_syms[] = {IO_HDF5_SYMS(IO_HDF5_NAME) NULL};
#define IO_HDF5_SLOT(s) (void *)&io_hdf5.s,
static void *const k_slots[] = {IO_HDF5_SYMS(IO_HDF5_SLOT) NULL};
static wc_dl_lib k_lib = {k_names, "libhdf5-103-1", k_syms, k_slots, ""};
static pthread_once_t g_once = PTHREAD_ONCE_INIT;

static void load(void) { wc_dl_open(&k_lib); }

int io_hdf5_load(char *err, size_t errlen) {
    pthread_once(&g_once, load);
    return wc_dl_status(&k_lib, err, errlen);
}
