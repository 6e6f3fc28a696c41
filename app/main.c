/* main.c — `wormcrawl` command-line entry point: dispatches to the subcommands. */
#define _GNU_SOURCE
#include <errno.h>
#include <stdio.h>
#include <string.h>
#ifdef __GLIBC__
#include <malloc.h>
#include <stdint.h>
#include <stdlib.h>
#include <sys/mman.h>
#endif

#include "app/commands_priv.h"
#include "wormcrawl.h"

int cmd_run(int argc, char **argv);     /* simulate a scene (app/cmd_run.c) */
int cmd_compare(int argc, char **argv); /* kinematic measures of two recordings (app/cmd_compare.c) */
int cmd_calibrate(int argc, char **argv); /* a scene's muscle drive fitted to a recording (app/cmd_calibrate.c) */

/* The subcommands (one file each: app/cmd_<name>.c, declared in commands_priv.h). One row each; the
 * {NULL} row ends the table. */
static const wc_command k_commands[] = {
    {"predict", cmd_predict, "predict a worm's path from its postures (resistive force theory)"},
    {"info", cmd_info, "describe what a recording file holds (JSON)"},
    {"fit", cmd_fit, "fit the drag ratio K for many recordings (CSV table)"},
    {"render", cmd_render, "render a worm to an MP4 movie or PNG frames (offscreen OpenGL)"},
    {"run", cmd_run, "simulate a worm scene (ODE body, muscles, RFT drag) to WCON + summary"},
    {"compare", cmd_compare, "kinematic measures of two recordings side by side"},
    {"calibrate", cmd_calibrate, "fit a scene's muscle drive to a recording's gait (writes the scene)"},
    {"sweep", cmd_sweep, "simulate a scene over swept drag ratios / scene keys (CSV table, plot)"},
    {"merge", cmd_merge, "join the --shard tables of sweep or fit into one"},
    {"convert", cmd_convert, "convert a recording to WCON, CSV skeletons or Tierpsy-style HDF5"},
    {NULL, NULL, NULL}};

static void usage(FILE *f) {
    fprintf(f,
            "usage: wormcrawl <command> [options]\n"
            "       wormcrawl --help | --version\n\n"
            "commands:\n");
    for (const wc_command *c = k_commands; c->name; c++) fprintf(f, "  %-10s %s\n", c->name, c->summary);
    fprintf(f, "\nRun 'wormcrawl <command> --help' for a command's options.\n");
}

/* Huge pages for the arrays a command allocates. On these virtual machines the first touch of a
 * 4 KiB page costs ~10-30 us, and a 3,000-frame predict touched ~1,400 fresh heap pages (2,130
 * page faults in all). The heap is grown by 60 MiB here, marked for transparent huge pages (2 MiB,
 * zeroed at once by the kernel) and handed back to malloc, which keeps it (M_TRIM_THRESHOLD) and
 * carves the command's arrays out of it: the same predict takes ~400-700 faults. Nothing is
 * touched until used; without THP (or with it off) madvise does nothing. */
static void heap_huge_pages(void) {
#if defined(__GLIBC__) && defined(MADV_HUGEPAGE)
    const size_t n = (size_t)60 << 20, huge = (size_t)2 << 20;
    char *p = malloc(n);
    if (!p) return;
    uintptr_t a = ((uintptr_t)p + huge - 1) & ~(uintptr_t)(huge - 1), b = ((uintptr_t)p + n) & ~(uintptr_t)(huge - 1);
    if (b > a) madvise((void *)a, b - a, MADV_HUGEPAGE);
    free(p);
#endif
}

/* A command's status once its output is out: stdout that cannot be written (a full disk,
 * > /dev/full, a closed pipe) fails a command that had succeeded, with one line saying so. */
static int finish(const char *name, int rc) {
    errno = 0;
    int bad = fflush(stdout) != 0 || ferror(stdout);
    if (bad && rc == 0) {
        fprintf(stderr, "wormcrawl%s%s: stdout: write failed: %s\n", name ? " " : "", name ? name : "",
                errno ? strerror(errno) : "I/O error");
        return 1;
    }
    return rc;
}

int main(int argc, char **argv) {
#ifdef __GLIBC__
    /* Keep freed memory for reuse instead of returning every large block to the kernel: on
     * these virtual machines a page fault costs ~15 us, which doubled the time of a 3000-frame
     * fit when every recording's arrays were freshly mapped (see BENCHMARKS.md). */
    mallopt(M_MMAP_THRESHOLD, 64 << 20);
    mallopt(M_TRIM_THRESHOLD, 256 << 20);
#endif
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    if (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0 || strcmp(argv[1], "help") == 0) {
        usage(stdout);
        return finish(NULL, 0);
    }
    if (strcmp(argv[1], "--version") == 0 || strcmp(argv[1], "-V") == 0) {
        printf("wormcrawl %s\n", WORMCRAWL_VERSION);
        return finish(NULL, 0);
    }
    for (const wc_command *c = k_commands; c->name; c++)
        if (strcmp(argv[1], c->name) == 0) {
            heap_huge_pages();
            return finish(c->name, c->fn(argc - 1, argv + 1));
        }
    fprintf(stderr, "wormcrawl: unknown command '%s' (try 'wormcrawl --help')\n", argv[1]);
    return 2;
}
