/* batch_merge.c — joining the shard tables of `sweep --shard` and `fit --shard` into the table an
 * unsharded run writes (batch.h). Every part starts with the columns task = "i/T" and run (the
 * run's identity and the row's checksum: parts of different runs and rows edited by hand are
 * refused); the rows are put in task order (several rows of one task, the worms of one file,
 * keep their order) and the two columns are dropped. */
#define _POSIX_C_SOURCE 200809L
#include "batch/batch.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct mrow {
    long task;
    int part, seq;
    const char *text; /* the row after "task," up to and including its newline */
    size_t len;
} mrow;

static int cmp_mrow(const void *a, const void *b) {
    const mrow *x = a, *y = b;
    if (x->task != y->task) return (x->task > y->task) - (x->task < y->task);
    if (x->part != y->part) return (x->part > y->part) - (x->part < y->part);
    return (x->seq > y->seq) - (x->seq < y->seq);
}

/* A whole file, NUL-terminated and ending in a newline (when not empty). */
static char *slurp(const char *path, char *err, size_t errlen) {
    FILE *f = fopen(path, "rb");
    if (!f) {
        snprintf(err, errlen, "%s: cannot open", path);
        return NULL;
    }
    char *buf = NULL;
    size_t cap = 0, len = 0, n;
    char chunk[65536];
    while ((n = fread(chunk, 1, sizeof chunk, f)) > 0) {
        if (len + n + 2 > cap) {
            cap = 2 * (len + n + 2);
            char *nb = realloc(buf, cap);
            if (!nb) {
                free(buf);
                fclose(f);
                snprintf(err, errlen, "%s: out of memory", path);
                return NULL;
            }
            buf = nb;
        }
        memcpy(buf + len, chunk, n);
        len += n;
    }
    fclose(f);
    if (!buf) buf = calloc(1, 2);
    if (!buf) {
        snprintf(err, errlen, "%s: out of memory", path);
        return NULL;
    }
    if (len > 0 && buf[len - 1] != '\n') buf[len++] = '\n';
    buf[len] = 0;
    return buf;
}

typedef struct merge {
    const char *const *parts;
    char **texts;
    char *header;
    mrow *rows;
    int nrows, cap;
    long total;
    unsigned long long run; /* the run identity of the first row read */
    int have_run;
} merge;

/* The rows of part p (its text in m->texts[p]). 0 or -1 with err. */
static int read_part(merge *m, int p, char *err, size_t errlen) {
    const char *name = m->parts[p], *buf = m->texts[p];
    const char *nl = strchr(buf, '\n');
    if (strncmp(buf, "task,", 5) != 0 || !nl) {
        snprintf(err, errlen, "%s:1: not a shard table (the first column must be 'task'; write it with --shard)", name);
        return -1;
    }
    if (strncmp(buf, "task,run,", 9) != 0) {
        snprintf(err, errlen, "%s:1: no run column (a shard table of an older wormcrawl: run the shard again)", name);
        return -1;
    }
    size_t hl = (size_t)(nl - buf) + 1;
    if (!m->header) {
        if (!(m->header = strndup(buf, hl))) return snprintf(err, errlen, "%s: out of memory", name), -1;
    } else if (strlen(m->header) != hl || strncmp(m->header, buf, hl) != 0) {
        snprintf(err, errlen, "%s:1: header differs from %s's", name, m->parts[0]);
        return -1;
    }
    const char *q = nl + 1;
    for (int line = 2, seq = 0; *q; line++) {
        const char *start = q;
        char **fl = NULL;
        int nf = batch_csv_record(&q, &fl);
        if (nf < 0) return snprintf(err, errlen, "%s: out of memory", name), -1;
        if (nf == 1 && fl[0][0] == 0) { /* blank line */
            batch_csv_free(fl, nf);
            continue;
        }
        long ti = -1, tt = -1;
        char c;
        if (nf < 2 || sscanf(fl[0], "%ld/%ld%c", &ti, &tt, &c) != 2 || ti < 0 || tt < 1 || ti >= tt) {
            snprintf(err, errlen, "%s:%d: task: expected i/T, got '%s'", name, line, nf > 0 ? fl[0] : "");
            batch_csv_free(fl, nf);
            return -1;
        }
        /* the run identity, the same in every row of every part, and the row's checksum */
        unsigned long long run = 0;
        unsigned sum = 0;
        int idlen = 0;
        if (nf < 3 || sscanf(fl[1], "%16llx.%8x%n", &run, &sum, &idlen) != 2 || fl[1][idlen] != 0) {
            snprintf(err, errlen, "%s:%d: run: expected RUN.SUM, got '%s'", name, line, nf > 1 ? fl[1] : "");
            batch_csv_free(fl, nf);
            return -1;
        }
        batch_csv_free(fl, nf);
        if (!m->have_run) {
            m->run = run;
            m->have_run = 1;
        } else if (run != m->run) {
            snprintf(err, errlen, "%s:%d: from another run than %s (run %016llx, not %016llx: another scene, "
                     "inputs, option or shard count)", name, line, m->parts[0], run, m->run);
            return -1;
        }
        const char *c1 = strchr(start, ','), *rest = c1 ? strchr(c1 + 1, ',') : NULL;
        if (!rest) {
            snprintf(err, errlen, "%s:%d: expected task,run,...", name, line);
            return -1;
        }
        rest++;
        size_t rl = (size_t)(q - rest);
        while (rl > 0 && (rest[rl - 1] == '\n' || rest[rl - 1] == '\r')) rl--;
        uint64_t s = batch_hash(BATCH_HASH_INIT, rest, rl);
        if ((unsigned)(s ^ (s >> 32)) != sum) {
            snprintf(err, errlen, "%s:%d: task %ld: the row does not match its checksum (edited by hand?)", name, line, ti);
            return -1;
        }
        if (m->total < 0) m->total = tt;
        if (tt != m->total) {
            snprintf(err, errlen, "%s:%d: task %ld/%ld: the parts disagree on the number of tasks (%ld)", name, line, ti,
                     tt, m->total);
            return -1;
        }
        if (m->nrows == m->cap) {
            m->cap = m->cap ? 2 * m->cap : 256;
            mrow *nr = realloc(m->rows, sizeof(mrow) * (size_t)m->cap);
            if (!nr) return snprintf(err, errlen, "%s: out of memory", name), -1;
            m->rows = nr;
        }
        m->rows[m->nrows++] = (mrow){ti, p, seq++, rest, (size_t)(q - rest)};
    }
    return 0;
}

/* Every task once, from one part. */
static int check_tasks(const merge *m, char *err, size_t errlen) {
    long expect = 0, total = m->total < 0 ? 0 : m->total;
    for (int r = 0; r < m->nrows; r++) {
        const mrow *w = &m->rows[r];
        if (w->task == expect) {
            expect++;
            continue;
        }
        if (r > 0 && w->task == w[-1].task) {
            if (w->part != w[-1].part) {
                snprintf(err, errlen, "task %ld is in both %s and %s", w->task, m->parts[w[-1].part], m->parts[w->part]);
                return -1;
            }
            continue; /* several rows of one task (fit: worms of one file) */
        }
        break;
    }
    if (expect != total) {
        snprintf(err, errlen, "task %ld of %ld is in no part (a shard missing?)", expect, total);
        return -1;
    }
    return 0;
}

int batch_merge(const char *const *parts, int nparts, char **out, size_t *outlen, char *err, size_t errlen) {
    *out = NULL;
    *outlen = 0;
    merge m = {parts, calloc((size_t)(nparts > 0 ? nparts : 1), sizeof(char *)), NULL, NULL, 0, 0, -1, 0, 0};
    int rc = m.texts ? 0 : -1;
    if (rc) snprintf(err, errlen, "out of memory");
    for (int p = 0; p < nparts && rc == 0; p++) {
        if (!(m.texts[p] = slurp(parts[p], err, errlen))) rc = -1;
        else rc = read_part(&m, p, err, errlen);
    }
    if (rc == 0) {
        qsort(m.rows, (size_t)m.nrows, sizeof(mrow), cmp_mrow);
        rc = check_tasks(&m, err, errlen);
    }
    if (rc == 0) {
        FILE *f = open_memstream(out, outlen);
        if (!f) {
            snprintf(err, errlen, "out of memory");
            rc = -1;
        } else {
            fputs(m.header ? m.header + 9 : "", f); /* without task,run, */
            for (int r = 0; r < m.nrows; r++) fwrite(m.rows[r].text, 1, m.rows[r].len, f);
            if (fclose(f) != 0) rc = -1;
        }
    }
    if (m.texts)
        for (int p = 0; p < nparts; p++) free(m.texts[p]);
    free(m.texts);
    free(m.header);
    free(m.rows);
    if (rc) {
        free(*out);
        *out = NULL;
        *outlen = 0;
    }
    return rc;
}
