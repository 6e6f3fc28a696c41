/* base_dl_priv.h — opening a shared library the first time a module needs it (private to the
 * library's modules).
 *
 * Why: every library an executable links is loaded, relocated and initialised at start-up, needed
 * or not; HDF5 alone (with libcurl and its TLS, Kerberos and LDAP) cost every process 12 million
 * instructions and 558 page faults before main (BENCHMARKS.md, start-up). A module whose library
 * is heavy calls it through a table of pointers instead, filled here with dlopen and dlsym on first
 * use, once per process (thread-safe).
 *
 * How a module uses it (io/hdf5_api_priv.h is an example): an X-macro list of the functions (and
 * variables) it calls; a struct of typed pointers made from the list; after the struct, one
 * `#define name (*table.name)` per entry, so call sites stay exactly as written against the
 * library's header; one wc_dl_lib describing the library (soname candidates, Debian package, the
 * symbol names and where each address goes); a load function (pthread_once of wc_dl_open, then
 * wc_dl_status) called at the module's entry point (its gate) before any call. The library itself is no longer linked, so a function that is
 * called but missing from the list fails the link instead of crashing at run time. */
#ifndef WORMCRAWL_BASE_DL_PRIV_H
#define WORMCRAWL_BASE_DL_PRIV_H

#include <stddef.h>

typedef struct wc_dl_lib {
    const char *const *names; /* file names to try, in order, NULL-terminated (sonames first) */
    const char *package;      /* the Debian package that provides it, for the message */
    const char *const *syms;  /* symbol names, NULL-terminated */
    void *const *slots;       /* for each symbol, the address of the table entry to fill */
    char err[512];            /* the load's message; "" when it succeeded */
} wc_dl_lib;

/* Open the library and fill its table; call it from the module's pthread_once routine, so it
 * runs once per process. The library stays loaded for the life of the process. */
void wc_dl_open(wc_dl_lib *lib);
/* After wc_dl_open: WC_OK, or WC_EOPEN with a one-line message naming the library, dlopen's
 * reason and the Debian package to install (or the symbol it lacks). */
int wc_dl_status(const wc_dl_lib *lib, char *err, size_t errlen);

#endif
