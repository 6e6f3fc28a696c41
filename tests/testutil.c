/* testutil.c — helpers shared by the cmocka test programs. */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

static char g_buf[4][4096];
static int g_next;

static char *next_buf(void) {
    char *b = g_buf[g_next];
    g_next = (g_next + 1) % 4;
    return b;
}

const char *tu_shared(const char *relpath) {
    const char *root = getenv("WC_SHARED_DATA");
    if (!root) root = "../shared/data";
    char *b = next_buf();
    snprintf(b, 4096, "%s/%s", root, relpath);
    struct stat st;
    if (stat(b, &st) != 0) return NULL;
    return b;
}

const char *tu_fixture(const char *relpath) {
    const char *root = getenv("WC_FIXTURES");
    if (!root) root = "tests/fixtures";
    char *b = next_buf();
    snprintf(b, 4096, "%s/%s", root, relpath);
    return b;
}

const char *tu_tmppath(const char *name) {
    const char *root = getenv("WC_TMP");
    if (!root) root = "/tmp";
    char *b = next_buf();
    snprintf(b, 4096, "%s/tu_%ld_%s", root, (long)getpid(), name);
    return b;
}

int tu_write_file(const char *path, const void *data, size_t n) {
    FILE *f = fopen(path, "wb");
    if (!f) return -1;
    size_t w = fwrite(data, 1, n, f);
    if (fclose(f) != 0 || w != n) return -1;
    return 0;
}

char *tu_read_file(const char *path, size_t *n) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    size_t cap = 4096, len = 0;
    char *buf = malloc(cap);
    size_t r;
    while (buf && (r = fread(buf + len, 1, cap - len - 1, f)) > 0) {
        len += r;
        if (cap - len < 2) {
            char *nb = realloc(buf, cap * 2);
            if (!nb) { free(buf); buf = NULL; break; }
            buf = nb;
            cap *= 2;
        }
    }
    fclose(f);
    if (!buf) return NULL;
    buf[len] = 0;
    if (n) *n = len;
    return buf;
}

int tu_run(const char *cmd, char **out) {
    FILE *p = popen(cmd, "r");
    if (!p) return -1;
    size_t cap = 4096, len = 0;
    char *buf = malloc(cap);
    size_t r;
    while (buf && (r = fread(buf + len, 1, cap - len - 1, p)) > 0) {
        len += r;
        if (cap - len < 2) {
            char *nb = realloc(buf, cap * 2);
            if (!nb) { free(buf); buf = NULL; break; }
            buf = nb;
            cap *= 2;
        }
    }
    int st = pclose(p);
    if (buf) buf[len] = 0;
    if (out) *out = buf; else free(buf);
    if (st == -1) return -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

double tu_reldiff(double a, double b) {
    double m = fmax(fabs(a), fabs(b));
    if (m < 1e-300) return 0.0;
    return fabs(a - b) / m;
}

static char *dupstr(const char *s, size_t n) {
    char *d = malloc(n + 1);
    if (!d) return NULL;
    memcpy(d, s, n);
    d[n] = 0;
    return d;
}

int tu_csv_load(const char *path, tu_csv *c) {
    memset(c, 0, sizeof *c);
    char *buf = tu_read_file(path, NULL);
    if (!buf) return -1;
    int cap = 64;
    c->v = NULL;
    char *line = buf, *next;
    int have_header = 0;
    for (; line && *line; line = next) {
        next = strchr(line, '\n');
        if (next) *next++ = 0;
        size_t len = strlen(line);
        if (len && line[len - 1] == '\r') line[--len] = 0;
        if (len == 0 || line[0] == '#') continue;
        /* split on commas */
        int nf = 1;
        for (char *p = line; *p; p++) nf += *p == ',';
        if (!have_header) {
            c->ncols = nf;
            c->names = calloc((size_t)nf, sizeof(char *));
            char *p = line;
            for (int i = 0; i < nf; i++) {
                char *e = strchr(p, ',');
                size_t n = e ? (size_t)(e - p) : strlen(p);
                c->names[i] = dupstr(p, n);
                p = e ? e + 1 : p + n;
            }
            have_header = 1;
            c->v = malloc(sizeof(double) * (size_t)cap * nf);
            c->label = malloc(sizeof(char *) * (size_t)cap);
            continue;
        }
        if (c->nrows == cap) {
            cap *= 2;
            c->v = realloc(c->v, sizeof(double) * (size_t)cap * c->ncols);
            c->label = realloc(c->label, sizeof(char *) * (size_t)cap);
        }
        char *p = line;
        for (int i = 0; i < c->ncols; i++) {
            char *e = p ? strchr(p, ',') : NULL;
            size_t n = p ? (e ? (size_t)(e - p) : strlen(p)) : 0;
            double val = NAN;
            if (p && n) {
                char tmp[128];
                size_t m = n < sizeof tmp - 1 ? n : sizeof tmp - 1;
                memcpy(tmp, p, m);
                tmp[m] = 0;
                char *end;
                double d = strtod(tmp, &end);
                if (end != tmp && *end == 0) val = d;
            }
            if (i == 0) c->label[c->nrows] = dupstr(p ? p : "", n);
            c->v[(size_t)c->nrows * c->ncols + i] = val;
            p = (p && e) ? e + 1 : NULL;
        }
        c->nrows++;
    }
    free(buf);
    return have_header ? 0 : -1;
}

int tu_csv_col(const tu_csv *c, const char *name) {
    for (int i = 0; i < c->ncols; i++)
        if (strcmp(c->names[i], name) == 0) return i;
    return -1;
}

double tu_csv_get(const tu_csv *c, int r, const char *name) {
    int j = tu_csv_col(c, name);
    if (j < 0) {
        print_error("fixture has no column '%s'\n", name);
        fail();
    }
    return c->v[(size_t)r * c->ncols + j];
}

void tu_csv_free(tu_csv *c) {
    for (int i = 0; i < c->ncols; i++) free(c->names[i]);
    for (int r = 0; r < c->nrows; r++) free(c->label[r]);
    free(c->names);
    free(c->label);
    free(c->v);
    memset(c, 0, sizeof *c);
}

const char *tu_cli(void) {
    const char *c = getenv("WC_CLI");
    return c && *c ? c : "wormcrawl";
}

const char *tu_scene(const char *name) {
    static char buf[4096];
    const char *fx = getenv("WC_FIXTURES");
    snprintf(buf, sizeof buf, "%s/../../scenes/%s", fx ? fx : "tests/fixtures", name);
    return buf;
}

int tu_cli_run(const char *errpath, const char *fmt, ...) {
    char args[16384], cmd[20000];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(args, sizeof args, fmt, ap);
    va_end(ap);
    snprintf(cmd, sizeof cmd, "'%s' %s >/dev/null 2>'%s'", tu_cli(), args, errpath ? errpath : "/dev/null");
    char *out = NULL;
    int rc = tu_run(cmd, &out);
    free(out);
    return rc;
}

unsigned tu_png_width(const char *path) {
    size_t n = 0;
    char *b = tu_read_file(path, &n);
    assert_non_null(b);
    assert_true(n > 1000);
    assert_memory_equal(b, "\x89PNG\r\n\x1a\n", 8);
    const unsigned char *u = (const unsigned char *)b + 16; /* IHDR width, big-endian */
    unsigned w = (unsigned)u[0] << 24 | (unsigned)u[1] << 16 | (unsigned)u[2] << 8 | u[3];
    free(b);
    return w;
}

int tu_exists(const char *path) {
    struct stat st;
    return stat(path, &st) == 0;
}

int tu_leftovers(const char *path) {
    char dir[4096], pre[600];
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (!slash) return -1;
    snprintf(pre, sizeof pre, "%s.tmp", slash + 1);
    *slash = 0;
    DIR *d = opendir(dir);
    if (!d) return -1;
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)))
        if (strncmp(e->d_name, pre, strlen(pre)) == 0) n++;
    closedir(d);
    return n;
}
