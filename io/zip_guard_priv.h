/* zip_guard_priv.h — private to io/: the memory limit of a zipped WCON, checked from the archive's
 * directory before anything is inflated (zip_guard.c). */
#ifndef WORMCRAWL_ZIP_GUARD_PRIV_H
#define WORMCRAWL_ZIP_GUARD_PRIV_H

#include <stddef.h>

/* Decoded arrays per byte of WCON text, at most: "0," is 2 bytes of text and a double of 8, kept
 * once in the file's units while arrays grow by doubling. */
#define IO_ZIP_BYTES_PER_TEXT_BYTE 8.0

/* WC_ELIMIT (message "FILE: archive: ...") when the entries of the zip archive at path
 * decompress to more than budget / IO_ZIP_BYTES_PER_TEXT_BYTE bytes; else WC_OK. */
int io_zip_guard(const char *path, size_t budget, char *err, size_t errlen);

#endif
