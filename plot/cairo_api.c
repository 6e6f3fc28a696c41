/* cairo_api.c — opening cairo on first use (cairo_api_priv.h). */
#define PLOT_CAIRO_NO_REDIRECT
#include "plot/cairo_api_priv.h"
#include "base/base_dl_priv.h"

#include <pthread.h>

plot_cairo_api plot_cairo;
int plot_cairo_ready;

#ifndef WC_SONAME /* set by CMakeLists.txt from the library the build found */
#define WC_SONAME "libcairo.so.2"
#endif
static const char *const k_names[] = {WC_SONAME, "libcairo.so.2", "libcairo.so", NULL};
#define PLOT_CAIRO_NAME(s) #s,
static const char *const k_syms[] = {PLOT_CAIRO_SYMS(PLOT_CAIRO_NAME) NULL};
#define PLOT_CAIRO_SLOT(s) (void *)&plot_cairo.s,
static void *const k_slots[] = {PLOT_CAIRO_SYMS(PLOT_CAIRO_SLOT) NULL};
static wc_dl_lib k_lib = {k_names, "libcairo2", k_syms, k_slots, ""};
static pthread_once_t g_once = PTHREAD_ONCE_INIT;

static void load(void) {
    wc_dl_open(&k_lib);
    plot_cairo_ready = k_lib.err[0] == 0;
}

int plot_cairo_load(char *err, size_t errlen) {
    pthread_once(&g_once, load);
    return wc_dl_status(&k_lib, err, errlen) == 0 ? 0 : -1;
}
