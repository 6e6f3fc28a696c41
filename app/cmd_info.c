/* cmd_info.c — `wormcrawl info`: one JSON object describing what a recording file holds. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <string.h>

#include "app/cli_util_priv.h"
#include "app/commands_priv.h"

#define CMD "info"

static const cli_opt k_opts[] = {
    CLI_ROW_WORM(0, "describe only this worm"),
    CLI_ROW_FRAMES(0, "read only the first N frames"),
    CLI_ROW_MAX_FRAMES(0),
    CLI_ROW_MAX_MEMORY(0),
    CLI_ROW_BASIS(0, "eigenworm basis .mat for eigenworm input\n"
                     "(default: eigenWorms.mat beside FILE)"),
    CLI_ROWS_CALIB(0),
};

static const cli_cmd k_cmd = {
    CMD, "usage: wormcrawl info FILE... [options]",
    "Describe what was read from FILE as one JSON object on stdout: format, file, chunks,\n"
    "strain, metadata (the file's own, embedded), units as read and as converted (seconds,\n"
    "micrometres, and the factors), and per worm: id, frames, points per frame, what it\n"
    "holds (skeleton, centroid or perimeter), frames with a skeleton, fps, duration,\n"
    "time_gaps (steps longer than 1.5 frame intervals: count, longest in s, frames\n"
    "missing), nan_gaps (runs of frames without any point inside the recording: count,\n"
    "longest step across one in s, frames missing, frames before the first and after the\n"
    "last position), head and ventral side, body length (the file's, or computed from the\n"
    "points) and whether the file is posture only (no lab-frame path). An uncalibrated file\n"
    "(frames, pixels) is described as it is (units.converted says so) unless --fps and\n"
    "--um-per-px calibrate it.\n"
    "Several files give one JSON object per line, in order.\n",
    k_opts, CLI_NOPTS(k_opts),
    "Exit status: 0 ok, 1 unreadable or malformed input (the others are still described),\n"
    "2 bad usage.\n",
    1, -1, "missing FILE argument", NULL};

/* Describe one file on one line of stdout. Returns the exit status for it. */
static int info_one(const char *file, const cli_rft_opts *o) {
    char err[1024] = "";
    io_recording rec;
    memset(&rec, 0, sizeof rec);
    if (cli_read(file, o, &rec, err, sizeof err) != WC_OK) {
        fprintf(stderr, "%s\n", err[0] ? err : "wormcrawl info: cannot read the file");
        return CLI_EXIT_RUNTIME;
    }

    cli_json cj;
    io_recording_write_json(&rec, file, cli_json_open(&cj));
    int rc = cli_json_close(&cj, stdout);
    io_recording_free(&rec);
    if (rc != 0) {
        fprintf(stderr, "wormcrawl info: stdout: write failed\n");
        return CLI_EXIT_RUNTIME;
    }
    return CLI_EXIT_OK;
}

int cmd_info(int argc, char **argv) {
    cli_rft_opts o = cli_rft_opts_default();
    o.uncalibrated_ok = 1;
    cli_args a;
    int rc = cli_parse(&k_cmd, argc, argv, &o, &a);
    if (rc >= 0) return rc;
    int status = CLI_EXIT_OK;
    for (int i = 0; i < a.npos; i++)
        if (info_one(a.pos[i], &o) != CLI_EXIT_OK) status = CLI_EXIT_RUNTIME;
    cli_args_free(&a);
    return status;
}
