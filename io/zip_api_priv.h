/* zip_api_priv.h — the libzip entry points io/ calls (wcon_read.c), from a table that
 * io_zip_load() fills with dlopen on first use (base/base_dl_priv.h says why and how): include this
 * instead of <zip.h>, and call io_zip_load() at the gate (read_zip) before any call.
 * A new libzip call needs its name in IO_ZIP_SYMS and a #define line below; until both are there
 * the link fails (libzip is not linked). */
#ifndef WORMCRAWL_IO_ZIP_API_PRIV_H
#define WORMCRAWL_IO_ZIP_API_PRIV_H

#include <zip.h>
#include <stddef.h>

#define IO_ZIP_SYMS(X) \
    X(zip_close) \
    X(zip_error_fini) \
    X(zip_error_init_with_code) \
    X(zip_error_strerror) \
    X(zip_fclose) \
    X(zip_fopen) \
    X(zip_fread) \
    X(zip_get_name) \
    X(zip_get_num_entries) \
    X(zip_name_locate) \
    X(zip_open) \
    X(zip_stat) \
    X(zip_stat_index) \
    X(zip_strerror) \
    X(zip_stat_init) \
    /* end */

typedef struct io_zip_api {
#define IO_ZIP_MEMBER(s) __typeof__(&s) s;
    IO_ZIP_SYMS(IO_ZIP_MEMBER)
#undef IO_ZIP_MEMBER
} io_zip_api;

extern io_zip_api io_zip;

/* Open libzip once per process: WC_OK, or WC_EOPEN with a one-line message. Thread-safe. */
int io_zip_load(char *err, size_t errlen);

#ifndef IO_ZIP_NO_REDIRECT
#define zip_close (*io_zip.zip_close)
#define zip_error_fini (*io_zip.zip_error_fini)
#define zip_error_init_with_code (*io_zip.zip_error_init_with_code)
#define zip_error_strerror (*io_zip.zip_error_strerror)
#define zip_fclose (*io_zip.zip_fclose)
#define zip_fopen (*io_zip.zip_fopen)
#define zip_fread (*io_zip.zip_fread)
#define zip_get_name (*io_zip.zip_get_name)
#define zip_get_num_entries (*io_zip.zip_get_num_entries)
#define zip_name_locate (*io_zip.zip_name_locate)
#define zip_open (*io_zip.zip_open)
#define zip_stat (*io_zip.zip_stat)
#define zip_stat_index (*io_zip.zip_stat_index)
#define zip_strerror (*io_zip.zip_strerror)
#define zip_stat_init (*io_zip.zip_stat_init)
#endif
#endif
