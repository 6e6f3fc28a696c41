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
    {WC_ELIMIT, "WC_ELIMIT", "over a resource limit"},
    {WC_EINTR, "WC_EINTR", "interrupted"},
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

/* Length of the valid UTF-8 sequence at s (1..4), or 0 when s does not start one. */
static size_t utf8_len(const unsigned char *s) {
    unsigned c = s[0];
    size_t n = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
    if (n == 0 || (n == 2 && c < 0xC2) || (n == 4 && c > 0xF4)) return 0;
    for (size_t i = 1; i < n; i++)
        if ((s[i] & 0xC0) != 0x80) return 0;
    if (n == 3 && ((c == 0xE0 && s[1] < 0xA0) || (c == 0xED && s[1] >= 0xA0))) return 0; /* overlong, surrogate */
    if (n == 4 && ((c == 0xF0 && s[1] < 0x90) || (c == 0xF4 && s[1] >= 0x90))) return 0;
    return n;
}

static size_t clean_len(const unsigned char *c) {
    return c[0] < 0x20 || c[0] == 0x7F ? 0 : utf8_len(c);
}

void wc_escape_line(char *msg, size_t cap) {
    if (!msg || !cap) return;
    const unsigned char *s = (const unsigned char *)msg;
    size_t i = 0;
    for (size_t n; s[i] && (n = clean_len(s + i)) != 0;) i += n;
    if (!s[i]) return; /* clean: the usual case */
    char *copy = strdup(msg);
    if (!copy) {
        msg[i] = 0; /* cut at the first bad byte rather than print it */
        return;
    }
    const unsigned char *c = (const unsigned char *)copy;
    size_t o = i;
    for (size_t n; c[i] && o + 1 < cap; i += n) {
        n = clean_len(c + i);
        if (n == 0) {
            if (o + 5 > cap) break;
            snprintf(msg + o, cap - o, "\\x%02X", c[i]);
            o += 4;
            n = 1;
        } else {
            if (o + n + 1 > cap) break;
            memcpy(msg + o, c + i, n);
            o += n;
        }
    }
    msg[o] = 0;
    free(copy);
}

int wc_verror(int code, char *err, size_t errlen, const char *file, const char *place,
                  const char *fmt, va_list ap) {
    if (!err || errlen == 0) return code;
    err[0] = 0;
    size_t k = put_part(err, errlen, 0, file);
    k = put_part(err, errlen, k, place);
    if (k < errlen) vsnprintf(err + k, errlen - k, fmt, ap);
    wc_escape_line(err, errlen);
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
