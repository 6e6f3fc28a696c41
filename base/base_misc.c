/* base_misc.c — the monotonic clock, path helpers, nice numbers, the one number format and sizes. */
#define _POSIX_C_SOURCE 200809L
#include "base/base.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <time.h>

double wc_now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---- paths ------------------------------------------------------------------------------- */

const char *wc_path_base(const char *path) {
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

int wc_path_dir(const char *path, char *out, size_t outlen) {
    const char *slash = strrchr(path, '/');
    int k = !slash ? snprintf(out, outlen, ".")
                   : snprintf(out, outlen, "%.*s", (int)(slash == path ? 1 : slash - path), path);
    return k < 0 || (size_t)k >= outlen ? WC_EARG : WC_OK;
}

int wc_path_join(const char *dir, const char *name, char *out, size_t outlen) {
    int k;
    if (name[0] == '/' || !dir[0] || strcmp(dir, ".") == 0) k = snprintf(out, outlen, "%s", name);
    else k = snprintf(out, outlen, "%s%s%s", dir, dir[strlen(dir) - 1] == '/' ? "" : "/", name);
    return k < 0 || (size_t)k >= outlen ? WC_EARG : WC_OK;
}

int wc_path_is_dir(const char *path) {
    struct stat st;
    return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

int wc_path_has_ext(const char *path, const char *ext) {
    size_t n = strlen(path), m = strlen(ext);
    return n >= m && strcasecmp(path + n - m, ext) == 0;
}

int wc_mkdirs(const char *path) {
    struct stat st;
    if (stat(path, &st) == 0) {
        if (S_ISDIR(st.st_mode)) return WC_OK;
        errno = ENOTDIR;
        return WC_EWRITE;
    }
    char *tmp = strdup(path);
    if (!tmp) return WC_ENOMEM;
    int rc = WC_OK;
    for (char *p = tmp + 1; *p && rc == WC_OK; p++) {
        if (*p != '/') continue;
        *p = 0;
        if (stat(tmp, &st) != 0 && mkdir(tmp, 0777) != 0 && errno != EEXIST) rc = WC_EWRITE;
        *p = '/';
    }
    if (rc == WC_OK && mkdir(tmp, 0777) != 0 && errno != EEXIST) rc = WC_EWRITE;
    int e = errno;
    free(tmp);
    errno = e;
    return rc;
}

/* ---- numbers ------------------------------------------------------------------------------ */

double wc_nice(double x, unsigned flags) {
    if (!(x > 0) || !isfinite(x)) return 0;
    static const double k_steps[] = {1, 2, 5, 10}, k_quarter[] = {1, 2, 2.5, 5, 10};
    const double *steps = (flags & WC_NICE_QUARTER) ? k_quarter : k_steps;
    int ns = (flags & WC_NICE_QUARTER) ? 5 : 4;
    double p = pow(10.0, floor(log10(x)));
    if (flags & WC_NICE_FLOOR) {
        double best = p / 10 * steps[ns - 2]; /* below p when x sits just under a power of ten */
        for (int i = 0; i < ns; i++)
            if (steps[i] * p <= x) best = steps[i] * p;
        return best;
    }
    double best = p;
    for (int i = 0; i < ns; i++)
        if (fabs(steps[i] * p - x) < fabs(best - x)) best = steps[i] * p;
    return best;
}

int wc_fmt_num(char *buf, double v) {
    if (isnan(v)) return snprintf(buf, WC_NUM_MAX, "nan");
    if (isinf(v)) return snprintf(buf, WC_NUM_MAX, v > 0 ? "inf" : "-inf");
    int k = 0;
    for (int prec = 15; prec <= 17; prec++) {
        k = snprintf(buf, WC_NUM_MAX, "%.*g", prec, v);
        if (strtod(buf, NULL) == v) break;
    }
    for (char *p = buf; *p; p++)
        if (*p == ',') *p = '.'; /* a non-C LC_NUMERIC must not leak into files */
    return k;
}

/* ---- numbers -------------------------------------------------------------------------------- */

int wc_parse_int(const char *s, int lo, int hi, int *out) {
    if (!s || !*s) return WC_EARG;
    errno = 0;
    char *end = NULL;
    long v = strtol(s, &end, 10);
    if (end == s || *end != '\0' || errno == ERANGE || v < lo || v > hi) return WC_EARG;
    *out = (int)v;
    return WC_OK;
}

int wc_parse_double(const char *s, double *out) {
    if (!s || !*s) return WC_EARG;
    errno = 0;
    char *end = NULL;
    double v = strtod(s, &end);
    if (end == s || *end != '\0' || errno == ERANGE || !isfinite(v)) return WC_EARG;
    *out = v;
    return WC_OK;
}

/* ---- sizes ----------------------------------------------------------------------------------- */

int wc_parse_size(const char *value, size_t *out) {
    if (strcmp(value, "auto") == 0) {
        *out = 0;
        return WC_OK;
    }
    char *end = NULL;
    errno = 0;
    double v = strtod(value, &end);
    double mul = 1;
    if (end && *end) {
        switch (end[0]) {
        case 'k': case 'K': mul = 1024.0; break;
        case 'm': case 'M': mul = 1048576.0; break;
        case 'g': case 'G': mul = 1073741824.0; break;
        case 't': case 'T': mul = 1099511627776.0; break;
        default: mul = 0;
        }
        if (mul && end[1] && !(end[1] == 'B' && !end[2]) && !(end[1] == 'i' && end[2] == 'B' && !end[3])) mul = 0;
    }
    if (end == value || errno || !mul || !(v * mul >= 1) || !(v * mul < 1.8e19)) return WC_EARG;
    *out = (size_t)(v * mul);
    return WC_OK;
}
