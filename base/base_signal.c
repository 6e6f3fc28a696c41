/* base_signal.c — SIGINT / SIGTERM as a request to stop (see base.h, "interrupts").
 *
 * A long command (render, sweep, fit) installs the handler once; the first signal only records
 * its number, so the loop that polls wc_interrupted() stops at the next safe point: render after
 * the frame it is drawing (its transaction then removes the temporary movie or frame directory),
 * sweep and fit after the tasks already running (journalled, so --resume picks up from there).
 * A second signal ends the process at once with the default action, for a user who insists.
 * SA_RESTART keeps reads and writes going through the first signal. */
#define _POSIX_C_SOURCE 200809L
#include "base/base.h"

#include <signal.h>
#include <string.h>

static volatile sig_atomic_t g_signal;

static void on_signal(int sig) {
    if (g_signal) { /* the second one: the default action (terminate) */
        signal(sig, SIG_DFL);
        raise(sig);
        return;
    }
    g_signal = sig;
}

void wc_interrupt_install(void) {
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

int wc_interrupted(void) { return (int)g_signal; }
