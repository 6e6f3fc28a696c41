/* io_table.c — small helpers over io's structures: table fields for the CSV the commands write,
 * and keeping one worm of a recording (io.h). */
#include "io/io.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void io_csv_field(FILE *f, const char *s) {
    if (!s) return;
    if (strpbrk(s, ",\"\r\n") == NULL) {
        fputs(s, f);
        return;
    }
    fputc('"', f);
    for (const char *p = s; *p; p++) {
        if (*p == '"') fputc('"', f);
        fputc(*p, f);
    }
    fputc('"', f);
}

void io_csv_num(FILE *f, double v) {
    if (isfinite(v)) fprintf(f, "%.10g", v);
}

const char *io_holds_name(io_holds h) {
    switch (h) {
    case IO_HOLDS_SKELETON: return "skeleton";
    case IO_HOLDS_CENTROID: return "centroid";
    case IO_HOLDS_PERIMETER: return "perimeter";
    }
    return "unknown";
}

void io_worm_free(io_worm *w) {
    if (!w) return;
    free(w->t);
    free(w->x);
    free(w->y);
    free(w->cx);
    free(w->cy);
    free(w->width_um);
    w->t = w->x = w->y = w->cx = w->cy = w->width_um = NULL;
}

int io_recording_keep_worm(io_recording *rec, int k) {
    if (!rec || k < 0 || k >= rec->nworms) return WC_EARG;
    for (int i = 0; i < rec->nworms; i++)
        if (i != k) io_worm_free(&rec->worms[i]);
    if (k != 0) rec->worms[0] = rec->worms[k];
    rec->nworms = 1;
    return WC_OK;
}
