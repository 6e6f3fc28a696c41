/* plot_page.c — the one entry to cairo of every figure (cairo_api_priv.h): plot_page_open opens
 * cairo (once per process) and makes the figure's image and context, plot_page_close writes the
 * PNG and frees both. No figure calls plot_cairo_load or creates an image surface itself. */
#include "plot/cairo_api_priv.h"

#include <stdio.h>

int plot_page_open(int W, int H, cairo_surface_t **sf, cairo_t **cr, char *err, size_t errlen) {
    *sf = NULL;
    *cr = NULL;
    if (plot_cairo_load(err, errlen)) return -1;
    cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H);
    if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS) {
        snprintf(err, errlen, "plot: cannot create a %dx%d image: %s", W, H,
                 cairo_status_to_string(cairo_surface_status(s)));
        cairo_surface_destroy(s);
        return -1;
    }
    *sf = s;
    *cr = cairo_create(s);
    return 0;
}

void plot_page_free(cairo_surface_t *sf, cairo_t *cr) {
    if (cr) cairo_destroy(cr);
    if (sf) cairo_surface_destroy(sf);
}

static cairo_status_t png_to_file(void *closure, const unsigned char *data, unsigned int len) {
    return fwrite(data, 1, len, (FILE *)closure) == len ? CAIRO_STATUS_SUCCESS : CAIRO_STATUS_WRITE_ERROR;
}

int plot_page_close(cairo_surface_t *sf, cairo_t *cr, FILE *f, char *err, size_t errlen) {
    cairo_status_t st = cairo_status(cr);
    cairo_destroy(cr);
    if (st == CAIRO_STATUS_SUCCESS) {
        cairo_surface_flush(sf);
        st = cairo_surface_write_to_png_stream(sf, png_to_file, f);
    }
    cairo_surface_destroy(sf);
    if (st != CAIRO_STATUS_SUCCESS) {
        snprintf(err, errlen, "plot: %s", cairo_status_to_string(st));
        return -1;
    }
    return 0;
}
