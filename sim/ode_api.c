/* ode_api.c — opening ODE on first use (ode_api_priv.h). */
#define SIM_ODE_NO_REDIRECT
#include "sim/ode_api_priv.h"
#include "base/base_dl_priv.h"

#include <pthread.h>

sim_ode_api sim_ode;

#ifndef WC_SONAME /* set by CMakeLists.txt from the library the build found */
#define WC_SONAME "libode.so.8"
#endif
static const char *const k_names[] = {WC_SONAME, "libode.so.8", "libode.so", NULL};
#define SIM_ODE_NAME(s) #s,
static const char *const k_syms[] = {SIM_ODE_SYMS(SIM_ODE_NAME) NULL};
#define SIM_ODE_SLOT(s) (void *)&sim_ode.s,
static void *const k_slots[] = {SIM_ODE_SYMS(SIM_ODE_SLOT) NULL};
static wc_dl_lib k_lib = {k_names, "libode8", k_syms, k_slots, ""};
static pthread_once_t g_once = PTHREAD_ONCE_INIT;

static void load(void) { wc_dl_open(&k_lib); }

int sim_ode_load(char *err, size_t errlen) {
    pthread_once(&g_once, load);
    return wc_dl_status(&k_lib, err, errlen);
}
