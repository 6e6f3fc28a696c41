/* cmd_merge.c — `wormcrawl merge`: join the tables written by `sweep --shard` / `fit --shard`
 * (first column task = "i/T") into the table an unsharded run writes, and recompute the
 * per-strain summary of fit tables. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "batch/batch.h"
#include "app/cli_util_priv.h"
#include "app/commands_priv.h"

#define CMD "merge"

typedef struct merge_opts {
    const char *stable, *plot;
} merge_opts;

static const cli_opt k_opts[] = {
    {"--strain-table", NULL, "FILE", CLI_STR, offsetof(merge_opts, stable), .flags = CLI_NONEMPTY, .expect = "file name",
     .help = "fit tables: write the per-strain table (CSV: strain, n,\n"
             "median_K, K_25, K_75, percent_diverged, failed, unbounded,\n"
             "median_K_lo, median_K_hi)"},
    {"--plot", NULL, "FILE.png", CLI_STR, offsetof(merge_opts, plot), .flags = CLI_NONEMPTY, .expect = "file name",
     .help = "fit tables: Fig.-3A-style plot, strains ordered by median K"},
};

static const cli_cmd k_cmd = {
    CMD, "usage: wormcrawl merge OUT.csv PART.csv... [--strain-table S.csv] [--plot FIG.png]",
    "Join the shard tables of 'wormcrawl sweep --shard K/N' or 'wormcrawl fit --shard K/N'\n"
    "(their first column is task = \"i/T\": task i of T) into OUT.csv: rows in task order,\n"
    "the task column dropped, so OUT.csv is byte for byte the table of an unsharded run (up\n"
    "to timing columns). The parts must share one header and one T, and together hold every\n"
    "task exactly once (in any order of PART arguments). For fit tables (columns strain, K,\n"
    "diverged, error) the per-strain summary is recomputed and printed on stdout.\n",
    k_opts, CLI_NOPTS(k_opts),
    "Exit status: 0 ok, 1 unreadable / inconsistent / incomplete parts or unwritable output,\n"
    "2 bad usage.\n",
    2, -1, "expected OUT.csv and at least one PART.csv", NULL};

/* The per-strain summary of a fit table (columns strain, K, diverged, error): printed, and the
 * strain table and plot when asked for. 0, or -1 (reported). */
static int strain_summary(const char *table, const char *out, const char *stable, const char *plot) {
    batch_strain *st = NULL;
    int ns = batch_table_strains(table, &st);
    if (ns < 0) {
        if (!stable && !plot) return 0; /* a sweep table */
        fprintf(stderr, "wormcrawl merge: --strain-table / --plot need a fit table (columns strain, K, diverged, error)\n");
        return -1;
    }
    batch_strain_print(strcmp(out, "-") == 0 ? stderr : stdout, st, ns);
    char err[1024] = "";
    int rc = batch_strain_files(st, ns, stable, plot, err, sizeof err);
    if (rc) fprintf(stderr, "%s\n", err);
    free(st);
    return rc;
}

int cmd_merge(int argc, char **argv) {
    merge_opts mo = {NULL, NULL};
    cli_args args;
    int prc = cli_parse(&k_cmd, argc, argv, &mo, &args);
    if (prc >= 0) return prc;
    const char *out = args.pos[0];
    char *table = NULL, err[1024] = "";
    size_t len = 0;
    io_atomic a;
    int status = CLI_EXIT_RUNTIME;
    const char *outs[3] = {out, mo.stable, mo.plot};
    if (wc_txn_check(outs, 3, (const char *const *)args.pos + 1, args.npos - 1, err, sizeof err) != WC_OK) {
        fprintf(stderr, "wormcrawl merge: %s\n", err); /* e.g. OUT.csv is one of the parts */
    } else if (batch_merge((const char *const *)args.pos + 1, args.npos - 1, &table, &len, err, sizeof err) != 0) {
        fprintf(stderr, "wormcrawl merge: %s\n", err);
    } else if (io_atomic_open(&a, out, err, sizeof err) != WC_OK) {
        fprintf(stderr, "%s\n", err);
    } else if (fwrite(table, 1, len, a.f) != len || ferror(a.f)) {
        fprintf(stderr, "%s: write failed\n", out);
        io_atomic_abort(&a);
    } else if (io_atomic_commit(&a, err, sizeof err) != WC_OK) {
        fprintf(stderr, "%s\n", err);
    } else {
        status = strain_summary(table, out, mo.stable, mo.plot) == 0 ? CLI_EXIT_OK : CLI_EXIT_RUNTIME;
    }
    free(table);
    cli_args_free(&args);
    return status;
}
