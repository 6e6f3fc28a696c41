/* cairo_api_priv.h — the cairo entry points plot/ calls (plot_path.c, plot_sweep.c), from a table
 * that plot_cairo_load() fills with dlopen on first use (base/base_dl_priv.h says why and how):
 * include this instead of <cairo.h>, and every figure reaches cairo through plot_page_open() (plot_page.c),
 * which opens it on first use: nothing is called before that returns 0. Linked, cairo with
 * fontconfig, freetype, pixman and X11's client libraries cost every process ~1.7 million
 * instructions and ~17 shared libraries at start-up (BENCHMARKS.md, start-up).
 * A new cairo call needs its name in PLOT_CAIRO_SYMS and a #define line below; until both are
 * there the link fails (cairo is not linked). */
#ifndef WORMCRAWL_PLOT_CAIRO_API_PRIV_H
#define WORMCRAWL_PLOT_CAIRO_API_PRIV_H

#include <cairo.h>
#include <stddef.h>

#define PLOT_CAIRO_SYMS(X) \
    X(cairo_arc) \
    X(cairo_clip) \
    X(cairo_close_path) \
    X(cairo_create) \
    X(cairo_curve_to) \
    X(cairo_debug_reset_static_data) \
    X(cairo_destroy) \
    X(cairo_fill) \
    X(cairo_fill_preserve) \
    X(cairo_image_surface_create) \
    X(cairo_line_to) \
    X(cairo_move_to) \
    X(cairo_new_sub_path) \
    X(cairo_paint) \
    X(cairo_rectangle) \
    X(cairo_restore) \
    X(cairo_rotate) \
    X(cairo_save) \
    X(cairo_select_font_face) \
    X(cairo_set_dash) \
    X(cairo_set_font_size) \
    X(cairo_set_line_cap) \
    X(cairo_set_line_join) \
    X(cairo_set_line_width) \
    X(cairo_set_source_rgb) \
    X(cairo_set_source_rgba) \
    X(cairo_show_text) \
    X(cairo_status) \
    X(cairo_status_to_string) \
    X(cairo_stroke) \
    X(cairo_surface_destroy) \
    X(cairo_surface_flush) \
    X(cairo_surface_status) \
    X(cairo_surface_write_to_png_stream) \
    X(cairo_text_extents) \
    X(cairo_translate) \
    /* end */

typedef struct plot_cairo_api {
#define PLOT_CAIRO_MEMBER(s) __typeof__(&s) s;
    PLOT_CAIRO_SYMS(PLOT_CAIRO_MEMBER)
#undef PLOT_CAIRO_MEMBER
} plot_cairo_api;

extern plot_cairo_api plot_cairo;
extern int plot_cairo_ready; /* 1 once plot_cairo_load has filled the table */

/* Open cairo once per process: 0, or -1 with a one-line message in err. Thread-safe. */
int plot_cairo_load(char *err, size_t errlen);

/* Every figure's entry to cairo (plot_page.c): open cairo when it is not yet open, make a W x H
 * RGB24 image and its context. 0, or -1 with a one-line message in err (then nothing to free). */
#include <stdio.h>
int plot_page_open(int W, int H, cairo_surface_t **sf, cairo_t **cr, char *err, size_t errlen);
/* Write the figure as PNG to f and free the context and image: 0, or -1 with "plot: ..." in err. */
int plot_page_close(cairo_surface_t *sf, cairo_t *cr, FILE *f, char *err, size_t errlen);
/* Free a page without writing it (a scratch context, e.g. for measuring text). */
void plot_page_free(cairo_surface_t *sf, cairo_t *cr);

#ifndef PLOT_CAIRO_NO_REDIRECT
#define cairo_arc (*plot_cairo.cairo_arc)
#define cairo_clip (*plot_cairo.cairo_clip)
#define cairo_close_path (*plot_cairo.cairo_close_path)
#define cairo_create (*plot_cairo.cairo_create)
#define cairo_curve_to (*plot_cairo.cairo_curve_to)
#define cairo_debug_reset_static_data (*plot_cairo.cairo_debug_reset_static_data)
#define cairo_destroy (*plot_cairo.cairo_destroy)
#define cairo_fill (*plot_cairo.cairo_fill)
#define cairo_fill_preserve (*plot_cairo.cairo_fill_preserve)
#define cairo_image_surface_create (*plot_cairo.cairo_image_surface_create)
#define cairo_line_to (*plot_cairo.cairo_line_to)
#define cairo_move_to (*plot_cairo.cairo_move_to)
#define cairo_new_sub_path (*plot_cairo.cairo_new_sub_path)
#define cairo_paint (*plot_cairo.cairo_paint)
#define cairo_rectangle (*plot_cairo.cairo_rectangle)
#define cairo_restore (*plot_cairo.cairo_restore)
#define cairo_rotate (*plot_cairo.cairo_rotate)
#define cairo_save (*plot_cairo.cairo_save)
#define cairo_select_font_face (*plot_cairo.cairo_select_font_face)
#define cairo_set_dash (*plot_cairo.cairo_set_dash)
#define cairo_set_font_size (*plot_cairo.cairo_set_font_size)
#define cairo_set_line_cap (*plot_cairo.cairo_set_line_cap)
#define cairo_set_line_join (*plot_cairo.cairo_set_line_join)
#define cairo_set_line_width (*plot_cairo.cairo_set_line_width)
#define cairo_set_source_rgb (*plot_cairo.cairo_set_source_rgb)
#define cairo_set_source_rgba (*plot_cairo.cairo_set_source_rgba)
#define cairo_show_text (*plot_cairo.cairo_show_text)
#define cairo_status (*plot_cairo.cairo_status)
#define cairo_status_to_string (*plot_cairo.cairo_status_to_string)
#define cairo_stroke (*plot_cairo.cairo_stroke)
#define cairo_surface_destroy (*plot_cairo.cairo_surface_destroy)
#define cairo_surface_flush (*plot_cairo.cairo_surface_flush)
#define cairo_surface_status (*plot_cairo.cairo_surface_status)
#define cairo_surface_write_to_png_stream (*plot_cairo.cairo_surface_write_to_png_stream)
#define cairo_text_extents (*plot_cairo.cairo_text_extents)
#define cairo_translate (*plot_cairo.cairo_translate)
#endif
#endif
