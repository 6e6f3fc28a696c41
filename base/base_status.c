/* base_status.c — the status code space, the one message formatter and the library version. */
#define _POSIX_C_SOURCE 200809L
#include "base/base.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "wormcrawl.h"

static const struct {
    int code;
    const char *name, *text;
} k_status[] = {
    {WC_OK, "WC_OK", "ok"},
    {WC_EARG, "WC_EARG", "bad argument"},
    {WC_EOPEN, "WC_EOPEN", "cannot open"},
    {WC_EFORMAT, "WC_EFORMAT", "malformed content"},
    {WC_EVALUE, "WC_EVALUE", "unusable value"},
    {WC_ENOMEM, "WC_ENOMEM", "out of memory"},
    {WC_EWRITE, "WC_EWRITE", "write failed"},
    {WC_ENOTFORMAT, "WC_ENOTFORMAT", "not of this format"},
    {WC_ENOCONV, "WC_ENOCONV", "did not converge"},
    {WC_EUNSTABLE, "WC_EUNSTABLE", "numerically unstable"},
    {WC_EODE, "WC_EODE", "physics engine failed"},
    {WC_EGL, "WC_EGL", "OpenGL failed"},
    {WC_EEXEC, "WC_EEXEC", "child process failed"},
};

const char *wc_status_name(int code) {
    for (size_t i = 0; i < sizeof k_status / sizeof k_status[0]; i++)
        if (k_status[i].code == code) return k_status[i].name;
    return "WC_E?";
}

const char *wc_status_text(int code) {
    for (size_t i = 0; i < sizeof k_status / sizeof k_status[0]; i++)
        if (k_status[i].code == code) return k_status[i].text;
    return "unknown error";
}

const char *wc_version(void) { return WORMCRAWL_VERSION; }

/* Append "part: " unless part is empty; returns the new length (clamped to the buffer). */
static size_t put_part(char *err, size_t errlen, size_t k, const char *part) {
    if (!part || !part[0] || k >= errlen) return k;
    int w = snprintf(err + k, errlen - k, "%s: ", part);
    if (w < 0) return k;
    k += (size_t)w;
    return k < errlen ? k : errlen - 1;
}

static void one_line(char *s) {
    for (; *s; s++)
        if (*s == '\n' || *s == '\r') *s = ' ';
}

int wc_verror(int code, char *err, size_t errlen, const char *file, const char *place,
                  const char *fmt, va_list ap) {
    if (!err || errlen == 0) return code;
    err[0] = 0;
    size_t k = put_part(err, errlen, 0, file);
    k = put_part(err, errlen, k, place);
    if (k < errlen) vsnprintf(err + k, errlen - k, fmt, ap);
    one_line(err);
    return code;
}

int wc_error(int code, char *err, size_t errlen, const char *file, const char *place, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    wc_verror(code, err, errlen, file, place, fmt, ap);
    va_end(ap);
    return code;
}

int wc_fail(int code, char *err, size_t errlen, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    wc_verror(code, err, errlen, NULL, NULL, fmt, ap);
    va_end(ap);
    return code;
}

int wc_wrap(int code, char *err, size_t errlen, const char *file, const char *place, const char *cause) {
    if (!err || errlen == 0) return code;
    if (!cause || !cause[0]) cause = wc_status_text(code);
    char *copy = strdup(cause); /* cause may be err itself */
    if (!copy) return code;     /* keep the callee's message as it is */
    wc_error(code, err, errlen, file, place, "%s", copy);
    free(copy);
    return code;
}
