/* commands_priv.h — the CLI's subcommands. Each lives in app/cmd_<name>.c and returns the exit code
 * (0 ok, 1 runtime error such as bad input data, 2 usage error). Add a subcommand by declaring it
 * here and adding one row to the table in main.c. */
#ifndef WC_APP_COMMANDS_H
#define WC_APP_COMMANDS_H

typedef int (*wc_cmd_fn)(int argc, char **argv); /* argv[0] is the subcommand name */

typedef struct wc_command {
    const char *name;    /* subcommand as typed */
    wc_cmd_fn fn;        /* entry point */
    const char *summary; /* one line for `wormcrawl --help` */
} wc_command;

/* The subcommands (app/cmd_<name>.c). */
int cmd_predict(int argc, char **argv); /* RFT path prediction of one recording */
int cmd_info(int argc, char **argv);    /* JSON description of what a file holds */
int cmd_fit(int argc, char **argv);     /* best-fit drag ratio K for many recordings */
int cmd_render(int argc, char **argv);  /* offscreen movie / PNG frames of a worm (OSMesa) */
int cmd_sweep(int argc, char **argv);   /* simulate a scene over swept parameters (CSV table) */
int cmd_merge(int argc, char **argv);   /* join --shard tables of sweep or fit */
int cmd_convert(int argc, char **argv); /* a recording to WCON, CSV or Tierpsy HDF5 */

#endif
