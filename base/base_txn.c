/* base_txn.c — atomic output: a transaction of files and directories (see base.h).
 *
 * Each output is an entry {kind, final path, temporary path, FILE*}. Adding an output creates its
 * temporary at once (mkstemp / mkdtemp beside the final path, so the rename stays on one file
 * system), commit runs in two phases — close and check every output, then rename every one —
 * so a write error in the last output leaves all of them unrenamed, and abort removes what was
 * created. Where issue 13's hardening goes:
 *   - removing temporaries on SIGINT/SIGTERM: every temporary is created in tmp_create and
 *     removed in tmp_remove; a process-wide list kept there is what a signal handler walks;
 *   - "all or none" when a rename fails half-way: rename_all keeps the old targets under a
 *     second name (hard links) first and puts them back on failure;
 *   - outputs written through (devices, FIFOs: WC_OUT_DIRECT), symbolic links followed to their
 *     target and outputs that are an input (device + inode) are handled in resolve_target.
 */
#define _DEFAULT_SOURCE /* mkdtemp, realpath */
#include "base/base.h"

#include <dirent.h>
#include <errno.h>
#include <limits.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

typedef enum { WC_OUT_FILE, WC_OUT_PATH, WC_OUT_DIR, WC_OUT_STDOUT, WC_OUT_DIRECT } out_kind;

typedef struct out_entry {
    out_kind kind;
    char *path; /* final name (a symbolic link's target) */
    char *tmp;  /* temporary name (NULL for stdout and direct outputs) */
    FILE *f;
} out_entry;

typedef struct in_file {
    dev_t dev;
    ino_t ino;
} in_file;

struct wc_txn {
    out_entry *out;
    int n, cap;
    in_file *in;
    int nin, capin;
};

/* ---- the umask, read once ------------------------------------------------------------------ */

static mode_t g_umask;
static pthread_once_t g_umask_once = PTHREAD_ONCE_INIT;

static void read_umask(void) {
    g_umask = umask(022); /* umask can only be read by setting it: restored at once */
    umask(g_umask);
}

unsigned wc_file_mode(void) {
    pthread_once(&g_umask_once, read_umask);
    return (unsigned)(0666 & ~g_umask);
}

static mode_t dir_mode(void) {
    pthread_once(&g_umask_once, read_umask);
    return 0777 & ~g_umask;
}

/* ---- temporaries ----------------------------------------------------------------------------- */

/* Create the temporary of e (file or directory) beside e->path. */
static int tmp_create(out_entry *e) {
    size_t n = strlen(e->path);
    e->tmp = malloc(n + sizeof ".tmpXXXXXX");
    if (!e->tmp) {
        errno = ENOMEM;
        return -1;
    }
    memcpy(e->tmp, e->path, n);
    memcpy(e->tmp + n, ".tmpXXXXXX", sizeof ".tmpXXXXXX");
    if (e->kind == WC_OUT_DIR) {
        if (!mkdtemp(e->tmp)) goto fail;
        (void)chmod(e->tmp, dir_mode()); /* mkdtemp makes 0700 */
        return 0;
    }
    int fd = mkstemp(e->tmp);
    if (fd < 0) goto fail;
    (void)fchmod(fd, (mode_t)wc_file_mode()); /* mkstemp makes 0600 */
    if (e->kind == WC_OUT_PATH) return close(fd);
    e->f = fdopen(fd, "wb");
    if (!e->f) {
        int k = errno;
        close(fd);
        unlink(e->tmp);
        errno = k;
        goto fail;
    }
    return 0;
fail:
    free(e->tmp);
    e->tmp = NULL;
    return -1;
}

/* Remove a directory's entries, then the directory itself (only what a temporary holds). */
static void remove_tree(const char *dir) {
    DIR *d = opendir(dir);
    if (d) {
        struct dirent *de;
        while ((de = readdir(d)) != NULL) {
            if (!strcmp(de->d_name, ".") || !strcmp(de->d_name, "..")) continue;
            size_t n = strlen(dir) + strlen(de->d_name) + 2;
            char *p = malloc(n);
            if (!p) continue;
            snprintf(p, n, "%s/%s", dir, de->d_name);
            struct stat st;
            if (lstat(p, &st) == 0 && S_ISDIR(st.st_mode)) remove_tree(p);
            else unlink(p);
            free(p);
        }
        closedir(d);
    }
    rmdir(dir);
}

static void tmp_remove(out_entry *e) {
    if (!e->tmp) return;
    if (e->kind == WC_OUT_DIR) remove_tree(e->tmp);
    else unlink(e->tmp);
    free(e->tmp);
    e->tmp = NULL;
}

/* ---- the transaction --------------------------------------------------------------------------- */

wc_txn *wc_txn_begin(void) { return calloc(1, sizeof(wc_txn)); }

int wc_txn_input(wc_txn *t, const char *path) {
    struct stat st;
    if (!t || !path || stat(path, &st) != 0) return WC_OK;
    if (t->nin == t->capin) {
        int cap = t->capin ? 2 * t->capin : 8;
        in_file *in = realloc(t->in, (size_t)cap * sizeof *in);
        if (!in) return WC_ENOMEM;
        t->in = in;
        t->capin = cap;
    }
    t->in[t->nin].dev = st.st_dev;
    t->in[t->nin].ino = st.st_ino;
    t->nin++;
    return WC_OK;
}

static out_entry *new_entry(wc_txn *t) {
    if (t->n == t->cap) {
        int cap = t->cap ? 2 * t->cap : 4;
        out_entry *o = realloc(t->out, (size_t)cap * sizeof *o);
        if (!o) return NULL;
        t->out = o;
        t->cap = cap;
    }
    out_entry *e = &t->out[t->n];
    memset(e, 0, sizeof *e);
    return e;
}

/* The name to write: a symbolic link's target; WC_OUT_DIRECT for an existing non-regular file
 * (device, FIFO); refuses an input, and a directory where a file is wanted. *final is malloc'd. */
static int resolve_target(wc_txn *t, const char *path, out_kind *kind, char **final, char *err, size_t errlen) {
    struct stat st, lst;
    *final = NULL;
    int exists = stat(path, &st) == 0;
    if (exists) {
        for (int i = 0; i < t->nin; i++)
            if (t->in[i].dev == st.st_dev && t->in[i].ino == st.st_ino)
                return wc_error(WC_EARG, err, errlen, path, NULL, "is an input of this command (refusing to overwrite it)");
        if (S_ISDIR(st.st_mode) && *kind != WC_OUT_DIR)
            return wc_error(WC_EARG, err, errlen, path, NULL, "is a directory");
        if (!S_ISDIR(st.st_mode) && !S_ISREG(st.st_mode) && *kind == WC_OUT_FILE) *kind = WC_OUT_DIRECT;
    }
    if (exists && lstat(path, &lst) == 0 && S_ISLNK(lst.st_mode)) *final = realpath(path, NULL);
    if (!*final) *final = strdup(path);
    if (!*final) return wc_error(WC_ENOMEM, err, errlen, path, NULL, "out of memory");
    return WC_OK;
}

static int add(wc_txn *t, out_kind kind, const char *path, out_entry **out, char *err, size_t errlen) {
    *out = NULL;
    if (!t || !path || !path[0]) return wc_error(WC_EARG, err, errlen, "txn", NULL, "no output path given");
    out_entry *e = new_entry(t);
    if (!e) return wc_error(WC_ENOMEM, err, errlen, path, NULL, "out of memory");
    if (kind == WC_OUT_FILE && strcmp(path, "-") == 0) {
        e->kind = WC_OUT_STDOUT;
        e->f = stdout;
        if (!(e->path = strdup(path))) return wc_error(WC_ENOMEM, err, errlen, path, NULL, "out of memory");
        t->n++;
        *out = e;
        return WC_OK;
    }
    int rc = resolve_target(t, path, &kind, &e->path, err, errlen);
    if (rc != WC_OK) return rc;
    e->kind = kind;
    if (kind == WC_OUT_DIRECT) {
        e->f = fopen(e->path, "wb");
        if (!e->f) {
            rc = wc_error(WC_EWRITE, err, errlen, path, NULL, "cannot open: %s", strerror(errno));
            free(e->path);
            return rc;
        }
    } else if (tmp_create(e) != 0) {
        rc = wc_error(WC_EWRITE, err, errlen, path, NULL, "cannot create: %s", strerror(errno));
        free(e->path);
        return rc;
    }
    t->n++;
    *out = e;
    return WC_OK;
}

int wc_txn_file(wc_txn *t, const char *path, FILE **f, char *err, size_t errlen) {
    out_entry *e;
    *f = NULL;
    int rc = add(t, WC_OUT_FILE, path, &e, err, errlen);
    if (rc == WC_OK) *f = e->f;
    return rc;
}

int wc_txn_path(wc_txn *t, const char *path, const char **tmp, char *err, size_t errlen) {
    out_entry *e;
    *tmp = NULL;
    int rc = add(t, WC_OUT_PATH, path, &e, err, errlen);
    if (rc == WC_OK) *tmp = e->tmp;
    return rc;
}

int wc_txn_dir(wc_txn *t, const char *path, const char **tmp, char *err, size_t errlen) {
    out_entry *e;
    *tmp = NULL;
    int rc = add(t, WC_OUT_DIR, path, &e, err, errlen);
    if (rc == WC_OK) *tmp = e->tmp;
    return rc;
}

static void free_txn(wc_txn *t) {
    for (int i = 0; i < t->n; i++) {
        out_entry *e = &t->out[i];
        if (e->f && e->f != stdout) fclose(e->f);
        tmp_remove(e);
        free(e->path);
    }
    free(t->out);
    free(t->in);
    free(t);
}

void wc_txn_abort(wc_txn *t) {
    if (t) free_txn(t);
}

/* Phase 1: close every output, checking for write errors. */
static int close_all(wc_txn *t, char *err, size_t errlen) {
    int rc = WC_OK;
    for (int i = 0; i < t->n; i++) {
        out_entry *e = &t->out[i];
        if (!e->f) continue;
        int bad;
        if (e->f == stdout) bad = fflush(stdout) != 0 || ferror(stdout);
        else {
            bad = ferror(e->f);
            if (fclose(e->f) != 0) bad = 1;
        }
        e->f = NULL;
        if (bad && rc == WC_OK) rc = wc_error(WC_EWRITE, err, errlen, e->path, NULL, "write failed");
    }
    return rc;
}

/* Phase 2: every temporary to its final name, in the order added, all or none: an existing
 * regular target is first kept under a second name (a hard link, "TMP.old"); when a rename fails
 * half-way, the targets already replaced get their old bytes back (or are removed when they were
 * new), so the outputs stay the old set; after the last rename the kept names are removed. */
static int rename_all(wc_txn *t, char *err, size_t errlen) {
    char **old = calloc((size_t)(t->n > 0 ? t->n : 1), sizeof *old);
    int *fresh = calloc((size_t)(t->n > 0 ? t->n : 1), sizeof *fresh);
    if (!old || !fresh) {
        free(old);
        free(fresh);
        return wc_error(WC_ENOMEM, err, errlen, "txn", NULL, "out of memory");
    }
    int rc = WC_OK, i;
    for (i = 0; i < t->n && rc == WC_OK; i++) {
        out_entry *e = &t->out[i];
        if (!e->tmp) continue;
        struct stat st;
        int exists = lstat(e->path, &st) == 0;
        if (exists && S_ISREG(st.st_mode)) {
            size_t n = strlen(e->tmp);
            if ((old[i] = malloc(n + 5)) != NULL) {
                memcpy(old[i], e->tmp, n);
                memcpy(old[i] + n, ".old", 5);
                if (link(e->path, old[i]) != 0) { /* no hard links here: no way back for this one */
                    free(old[i]);
                    old[i] = NULL;
                }
            }
        } else {
            fresh[i] = !exists; /* an empty directory replaced stays replaced on failure */
        }
        if (rename(e->tmp, e->path) != 0) {
            rc = wc_error(WC_EWRITE, err, errlen, e->path, NULL, "cannot rename into place: %s", strerror(errno));
            if (old[i]) unlink(old[i]);
            free(old[i]);
            old[i] = NULL;
            break;
        }
        free(e->tmp);
        e->tmp = NULL;
    }
    for (int k = 0; k < t->n; k++) {
        if (rc != WC_OK && k < i && !t->out[k].tmp) { /* already in place: put the old one back */
            if (old[k]) rename(old[k], t->out[k].path);
            else if (fresh[k] && t->out[k].kind != WC_OUT_DIR) unlink(t->out[k].path);
            else if (fresh[k]) remove_tree(t->out[k].path);
        } else if (old[k]) {
            unlink(old[k]);
        }
        free(old[k]);
    }
    free(old);
    free(fresh);
    return rc;
}

int wc_txn_commit(wc_txn *t, char *err, size_t errlen) {
    if (!t) return wc_error(WC_EARG, err, errlen, "txn", NULL, "no transaction");
    int rc = close_all(t, err, errlen);
    if (rc == WC_OK) rc = rename_all(t, err, errlen);
    free_txn(t); /* removes whatever temporary is left */
    return rc;
}

int wc_txn_check(const char *const *outs, int nout, const char *const *ins, int nin, char *err, size_t errlen) {
    wc_txn *t = wc_txn_begin();
    if (!t) return wc_fail(WC_ENOMEM, err, errlen, "out of memory");
    int rc = WC_OK;
    for (int i = 0; i < nin && rc == WC_OK; i++) rc = wc_txn_input(t, ins[i]);
    for (int i = 0; i < nout && rc == WC_OK; i++) {
        const char *o = outs[i];
        if (!o || strcmp(o, "-") == 0) continue;
        struct stat st;
        FILE *f;
        if (stat(o, &st) == 0 && !S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode)) {
            /* a device or FIFO is written through: only make sure it is not an input (opening
             * a FIFO here would wait for its reader) */
            for (int k = 0; k < nin && rc == WC_OK; k++) {
                struct stat si;
                if (stat(ins[k], &si) == 0 && si.st_dev == st.st_dev && si.st_ino == st.st_ino)
                    rc = wc_error(WC_EARG, err, errlen, o, NULL, "is an input of this command (refusing to overwrite it)");
            }
            continue;
        }
        rc = wc_txn_file(t, o, &f, err, errlen); /* an empty temporary beside it, removed below */
    }
    wc_txn_abort(t);
    return rc;
}
