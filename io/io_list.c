/* io_list.c — the recordings a command line names (io_list_recordings): files, directories
 * (recursively, in byte order of names, so a listing is the same on every machine) and glob
 * patterns.
 *
 * A directory of runs holds wormcrawl's own outputs beside its recordings: `run` writes worm.wcon
 * (a recording), path.csv and summary.json (not recordings), and `fit`, `predict` and `sweep`
 * write CSV tables. Those are not errors to report for every run, so a directory listing leaves
 * out, and counts, the files wormcrawl writes that are not recordings, by content, not name:
 *   - a .csv whose first line is not the skeleton CSV's header (io_read_csv reads only
 *     "frame,t_s,x0_um,..."), so nothing readable is ever left out;
 *   - a .json that is run's summary (an object whose first key is "scene").
 * A file named explicitly is always taken (its read reports what it is).
 */
#define _POSIX_C_SOURCE 200809L
#include "io/io_priv.h"

#include <dirent.h>
#include <glob.h>
#include <strings.h>
#include <sys/stat.h>



static int io_path_list_add(io_path_list *l, const char *s) {
    if (l->n == l->cap) {
        int cap = l->cap ? 2 * l->cap : 64;
        char **nv = realloc(l->v, sizeof(char *) * (size_t)cap);
        if (!nv) return WC_ENOMEM;
        l->v = nv;
        l->cap = cap;
    }
    if (!(l->v[l->n] = strdup(s))) return WC_ENOMEM;
    l->n++;
    return WC_OK;
}

void io_path_list_free(io_path_list *l) {
    if (!l) return;
    for (int i = 0; i < l->n; i++) free(l->v[i]);
    free(l->v);
    memset(l, 0, sizeof *l);
}

static int has_ext(const char *name, const char *ext) {
    size_t n = strlen(name), m = strlen(ext);
    return n > m && strcasecmp(name + n - m, ext) == 0;
}

/* The first bytes of a file (NUL-terminated, leading whitespace skipped); "" if unreadable. */
static void head_of(const char *path, char *b, size_t n) {
    b[0] = 0;
    FILE *f = fopen(path, "rb");
    if (!f) return;
    size_t k = fread(b, 1, n - 1, f);
    fclose(f);
    b[k] = 0;
    size_t i = 0;
    while (b[i] == ' ' || b[i] == '\t' || b[i] == '\r' || b[i] == '\n') i++;
    if (i) memmove(b, b + i, k - i + 1);
}

/* 1 when a file in a directory is one of wormcrawl's own outputs that is not a recording. */
static int own_output(const char *path, const char *name) {
    char h[64];
    if (has_ext(name, ".csv")) {
        head_of(path, h, sizeof h);
        return strncmp(h, "frame,t_s,", 10) != 0 && strncmp(h, "\xef\xbb\xbf" "frame,t_s,", 13) != 0;
    }
    if (has_ext(name, ".json")) {
        head_of(path, h, sizeof h);
        if (h[0] != '{') return 0;
        const char *p = h + 1;
        while (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n') p++;
        return strncmp(p, "\"scene\"", 7) == 0;
    }
    return 0;
}

static int cmp_str(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

static int add_dir(io_path_list *l, const char *dir, int depth) {
    if (depth > 64) return WC_OK;
    DIR *d = opendir(dir);
    if (!d) return WC_OK;
    io_path_list names = {0};
    struct dirent *e;
    int rc = WC_OK;
    while ((e = readdir(d)))
        if (e->d_name[0] != '.' && io_path_list_add(&names, e->d_name) != WC_OK) rc = WC_ENOMEM;
    closedir(d);
    if (names.n) qsort(names.v, (size_t)names.n, sizeof(char *), cmp_str);
    for (int i = 0; i < names.n && rc == WC_OK; i++) {
        size_t len = strlen(dir) + strlen(names.v[i]) + 2;
        char *p = malloc(len);
        if (!p) {
            rc = WC_ENOMEM;
            break;
        }
        snprintf(p, len, "%s%s%s", dir, dir[strlen(dir) - 1] == '/' ? "" : "/", names.v[i]);
        struct stat st;
        if (stat(p, &st) == 0) {
            if (S_ISDIR(st.st_mode)) {
                rc = add_dir(l, p, depth + 1);
            } else if (S_ISREG(st.st_mode) && io_reader_for_extension(names.v[i])) {
                if (!own_output(p, names.v[i])) {
                    rc = io_path_list_add(l, p);
                } else {
                    if (l->skipped++ == 0) snprintf(l->skipped_first, sizeof l->skipped_first, "%s", p);
                }
            }
        }
        free(p);
    }
    io_path_list_free(&names);
    return rc;
}

int io_list_recordings(const char *in, io_path_list *l, char *err, size_t errlen) {
    int rc;
    struct stat st;
    if (stat(in, &st) == 0) {
        rc = S_ISDIR(st.st_mode) ? add_dir(l, in, 0) : io_path_list_add(l, in);
    } else if (strpbrk(in, "*?[")) {
        glob_t g;
        memset(&g, 0, sizeof g);
        if (glob(in, 0, NULL, &g) == 0) {
            rc = WC_OK;
            for (size_t i = 0; i < g.gl_pathc && rc == WC_OK; i++) {
                if (stat(g.gl_pathv[i], &st) == 0 && S_ISDIR(st.st_mode)) rc = add_dir(l, g.gl_pathv[i], 0);
                else rc = io_path_list_add(l, g.gl_pathv[i]);
            }
        } else {
            rc = io_path_list_add(l, in); /* no match: becomes an error when read */
        }
        globfree(&g);
    } else {
        rc = io_path_list_add(l, in); /* missing: becomes an error when read */
    }
    if (rc != WC_OK) return wc_error(rc, err, errlen, in, NULL, "out of memory listing recordings");
    return WC_OK;
}
