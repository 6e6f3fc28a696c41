/* testutil.h — helpers shared by the cmocka test programs. */
#ifndef WC_TESTUTIL_H
#define WC_TESTUTIL_H
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

/* Path of a file under ../shared/data (WC_SHARED_DATA), or NULL when absent.
 * Returns a pointer to a static buffer valid until the next call. */
const char *tu_shared(const char *relpath);
/* Like tu_shared but prints a visible "SKIP: ..." line and calls cmocka's skip() when absent. */
#define TU_SHARED_OR_SKIP(var, rel)                                                     \
    const char *var = tu_shared(rel);                                                   \
    do {                                                                                \
        if (!var) {                                                                     \
            print_message("SKIP: shared data '%s' is absent (../shared/data)\n", rel); \
            skip();                                                                     \
        }                                                                               \
    } while (0)
/* Path of a committed fixture under tests/fixtures (WC_FIXTURES). Static buffer. */
const char *tu_fixture(const char *relpath);
/* A fresh path in the build's test scratch dir (WC_TMP); name is made unique per process. */
const char *tu_tmppath(const char *name);
/* Write text to a file; returns 0 on success. */
int tu_write_file(const char *path, const void *data, size_t n);
/* Read a whole file into a malloc'd NUL-terminated buffer (caller frees); NULL on error. */
char *tu_read_file(const char *path, size_t *n);
/* Run a shell command, capture stdout into a malloc'd buffer; returns exit status (or -1). */
int tu_run(const char *cmd, char **out);
/* The wormcrawl executable under test ($WC_CLI, else "wormcrawl" from PATH). */
const char *tu_cli(void);
/* Path of scenes/NAME in the source tree (found from WC_FIXTURES). Static buffer. */
const char *tu_scene(const char *name);
/* Run `wormcrawl ARGS` (ARGS from fmt, shell-quoted by the caller) with stdout discarded and
 * stderr written to errpath (NULL: discarded); returns the exit status. */
int tu_cli_run(const char *errpath, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* 1 when path exists. */
int tu_exists(const char *path);
/* Number of entries in path's directory named basename(path) + ".tmp*" (what an atomic writer
 * leaves behind when it fails to clean up), or -1 when the directory cannot be read. */
int tu_leftovers(const char *path);
/* Width of the PNG file at path (fails the test unless it is a PNG of more than 1000 bytes). */
unsigned tu_png_width(const char *path);
/* Relative difference |a-b|/max(|a|,|b|,tiny). */
double tu_reldiff(double a, double b);

#endif

/* A numeric CSV fixture: '#' comment lines, one header line, then rows. Fields that are empty
 * or not numbers read as NaN (labels keep their text in `label`, the first field of each row). */
typedef struct tu_csv {
    int ncols, nrows;
    char **names;    /* [ncols] */
    double *v;       /* [nrows*ncols] */
    char **label;    /* [nrows] first field as text */
} tu_csv;
/* Load a CSV; returns 0 on success. */
int tu_csv_load(const char *path, tu_csv *c);
/* Column index by header name, or -1. */
int tu_csv_col(const tu_csv *c, const char *name);
/* Value at row r of the named column (fails the test if the column is missing). */
double tu_csv_get(const tu_csv *c, int r, const char *name);
/* Free a loaded CSV. */
void tu_csv_free(tu_csv *c);
