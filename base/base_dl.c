/* base_dl.c — opening a shared library on first use and filling its table (base_dl_priv.h). */
#define _GNU_SOURCE /* RTLD_DEFAULT */
#include "base/base_dl_priv.h"
#include "base/base.h"

#include <dlfcn.h>
#include <stdio.h>
#include <string.h>

void wc_dl_open(wc_dl_lib *L) {
    void *h = NULL;
    char first[256] = "";
    for (size_t i = 0; L->names[i] && !h; i++) {
        h = dlopen(L->names[i], RTLD_NOW | RTLD_GLOBAL);
        if (!h && !first[0]) {
            const char *e = dlerror();
            snprintf(first, sizeof first, "%s", e ? e : L->names[i]);
        }
    }
    if (!h) {
        snprintf(L->err, sizeof L->err, "cannot load %s (%s); install the Debian package %s", L->names[0], first,
                 L->package);
        return;
    }
    for (size_t i = 0; L->syms[i]; i++) {
        /* The process's own scope first, as the dynamic linker would resolve the name for a
         * linked library: a program that also links the library directly and uses one of its
         * variables (a test writing HDF5 files reads H5T_STD_I32LE_g) holds a copy of that
         * variable (a copy relocation) which the library itself then uses, not the one in the
         * library's data that dlsym(h) would return. */
        void *p = dlsym(RTLD_DEFAULT, L->syms[i]);
        if (!p) p = dlsym(h, L->syms[i]);
        if (!p) {
            snprintf(L->err, sizeof L->err, "%s has no %s (a version too old for wormcrawl?)", L->names[0], L->syms[i]);
            return;
        }
        memcpy(L->slots[i], &p, sizeof p);
    }
}

int wc_dl_status(const wc_dl_lib *L, char *err, size_t errlen) {
    if (L->err[0]) return wc_error(WC_EOPEN, err, errlen, NULL, NULL, "%s", L->err);
    return WC_OK;
}
