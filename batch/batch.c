/* batch.c — shards, content hashes, the resume journal and CSV records (batch.h). */
#define _POSIX_C_SOURCE 200809L
#include "batch/batch.h"
#include "base/base.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- shards ------------------------------------------------------------------------------ */

int batch_shard_parse(const char *s, batch_shard *sh, char *err, size_t errlen) {
    char buf[128];
    sh->k = sh->n = 0;
    if (strcmp(s, "slurm") == 0) {
        const char *id = getenv("SLURM_ARRAY_TASK_ID"), *cnt = getenv("SLURM_ARRAY_TASK_COUNT");
        if (!id || !cnt) {
            snprintf(err, errlen, "slurm: SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT are not set");
            return -1;
        }
        snprintf(buf, sizeof buf, "%s/%s", id, cnt);
        s = buf;
    }
    const char *slash = strchr(s, '/');
    char kk[64];
    if (!slash || (size_t)(slash - s) >= sizeof kk) {
        snprintf(err, errlen, "expected K/N (e.g. 1/4), got '%s'", s);
        return -1;
    }
    memcpy(kk, s, (size_t)(slash - s));
    kk[slash - s] = 0;
    int n = 0, k = 0;
    if (wc_parse_int(slash + 1, 1, 1000000, &n) != 0 || wc_parse_int(kk, 0, n, &k) != 0) {
        snprintf(err, errlen, "expected K/N with N >= 1 and K in 0..N, got '%s'", s);
        return -1;
    }
    sh->k = k;
    sh->n = n;
    return 0;
}

int batch_shard_opt(void *shard, const char *s, char *err, size_t errlen) {
    return batch_shard_parse(s, shard, err, errlen);
}

int batch_shard_has(const batch_shard *sh, int i) {
    if (!sh || sh->n <= 0) return 1;
    return i % sh->n == sh->k % sh->n;
}

/* ---- hashes -------------------------------------------------------------------------------- */

/* FNV-1a's step on 8-byte words in four independent lanes (then the tail bytes one by one), the
 * lanes folded and mixed at the end. Byte at a time, the multiply chain took 30 % of a batch fit
 * of 27,000-frame WCON files (every input is hashed for the journal); this is ~10x faster. The
 * value is a journal key only: it changed with this function, so journals written before it
 * re-run their tasks once. */
uint64_t batch_hash(uint64_t h, const void *p, size_t n) {
    const unsigned char *b = p;
    const uint64_t P = 0x100000001b3ULL;
    uint64_t l[4] = {h, h ^ 0x9e3779b97f4a7c15ULL, h ^ 0xc2b2ae3d27d4eb4fULL, h ^ 0x165667b19e3779f9ULL};
    size_t i = 0;
    for (; i + 32 <= n; i += 32)
        for (int k = 0; k < 4; k++) {
            uint64_t w;
            memcpy(&w, b + i + 8 * (size_t)k, 8);
            l[k] = (l[k] ^ w) * P;
            l[k] ^= l[k] >> 31;
        }
    if (i) h = ((l[0] * P ^ l[1]) * P ^ l[2]) * P ^ l[3];
    for (; i < n; i++) {
        h ^= b[i];
        h *= P;
    }
    if (n >= 32) { /* finaliser (splitmix64's): every input bit reaches every output bit */
        h ^= h >> 30;
        h *= 0xbf58476d1ce4e5b9ULL;
        h ^= h >> 27;
        h *= 0x94d049bb133111ebULL;
        h ^= h >> 31;
    }
    return h;
}

uint64_t batch_hash_str(uint64_t h, const char *s) { return batch_hash(h, s ? s : "", strlen(s ? s : "") + 1); }

int batch_hash_file(const char *path, uint64_t *h) {
    FILE *f = fopen(path, "rb");
    if (!f) return -1;
    unsigned char buf[65536];
    uint64_t x = *h;
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, f)) > 0) x = batch_hash(x, buf, n);
    int bad = ferror(f);
    fclose(f);
    if (bad) return -1;
    *h = x;
    return 0;
}

/* ---- shard rows -------------------------------------------------------------------------------- */

void batch_shard_row(FILE *f, long task, long ntasks, uint64_t run, const char *row, size_t len) {
    uint64_t s = batch_hash(BATCH_HASH_INIT, row, len);
    fprintf(f, "%ld/%ld,%016llx.%08x,", task, ntasks, (unsigned long long)run, (unsigned)(s ^ (s >> 32)));
    fwrite(row, 1, len, f);
    fputc('\n', f);
}

/* ---- journal --------------------------------------------------------------------------------- */

static int journal_add(batch_journal *j, uint64_t h, char *text) {
    if (j->n == j->cap) {
        int cap = j->cap ? 2 * j->cap : 64;
        uint64_t *nh = realloc(j->hash, sizeof(uint64_t) * (size_t)cap);
        if (!nh) return -1;
        j->hash = nh;
        char **nt = realloc(j->text, sizeof(char *) * (size_t)cap);
        if (!nt) return -1;
        j->text = nt;
        j->cap = cap;
    }
    j->hash[j->n] = h;
    j->text[j->n] = text;
    j->n++;
    return 0;
}

int batch_journal_load(const char *path, batch_journal *j) {
    memset(j, 0, sizeof *j);
    FILE *f = fopen(path, "rb");
    if (!f) return 0;
    char line[128];
    while (fgets(line, sizeof line, f)) {
        unsigned long long h, sum = 0;
        size_t len;
        char nl;
        int k = sscanf(line, "%16llx %zu %16llx%c", &h, &len, &sum, &nl);
        if (k != 4 && sscanf(line, "%16llx %zu%c", &h, &len, &nl) == 3) k = 2; /* no checksum: not reused */
        if ((k != 4 && k != 2) || nl != '\n' || len > (1u << 26)) break;
        char *text = malloc(len + 1);
        if (!text) {
            fclose(f);
            return -1;
        }
        if (fread(text, 1, len, f) != len || fgetc(f) != '\n') { /* cut short: a killed run */
            free(text);
            break;
        }
        text[len] = 0;
        if (k != 4 || batch_hash(BATCH_HASH_INIT, text, len) != (uint64_t)sum) {
            free(text); /* damaged (a flipped digit) or unchecked: the task runs again */
            continue;
        }
        if (journal_add(j, (uint64_t)h, text) != 0) {
            free(text);
            fclose(f);
            return -1;
        }
    }
    fclose(f);
    return 0;
}

const char *batch_journal_find(const batch_journal *j, uint64_t hash) {
    for (int i = j->n - 1; i >= 0; i--) /* the latest record wins */
        if (j->hash[i] == hash) return j->text[i];
    return NULL;
}

int batch_journal_append(FILE *f, uint64_t hash, const char *text) {
    size_t len = strlen(text);
    fprintf(f, "%016llx %zu %016llx\n", (unsigned long long)hash, len,
            (unsigned long long)batch_hash(BATCH_HASH_INIT, text, len));
    fwrite(text, 1, len, f);
    fputc('\n', f);
    return fflush(f) == 0 && !ferror(f) ? 0 : -1;
}

void batch_journal_free(batch_journal *j) {
    for (int i = 0; i < j->n; i++) free(j->text[i]);
    free(j->hash);
    free(j->text);
    memset(j, 0, sizeof *j);
}

int batch_check_outputs(const char *table, const char *const *other, int nother, const char *const *ins, int nin,
                        char *err, size_t errlen) {
    char jpath[4200];
    snprintf(jpath, sizeof jpath, "%s.done", table);
    const char *outs[8] = {table, strcmp(table, "-") ? jpath : NULL};
    int n = 2;
    for (int i = 0; i < nother && n < 8; i++) outs[n++] = other[i];
    return wc_txn_check(outs, n, ins, nin, err, errlen);
}

void batch_interrupt_note(char *buf, size_t n, int sig, int ndone, int ntasks, const char *what, const char *table) {
    int journal = strcmp(table, "-") != 0;
    snprintf(buf, n, "interrupted by signal %d: %d of %d %s done%s%s%s; no table written", sig, ndone, ntasks, what,
             journal ? " and journalled in " : "", journal ? table : "", journal ? ".done (finish with --resume)" : "");
}

/* ---- CSV ------------------------------------------------------------------------------------------ */

int batch_csv_record(const char **pp, char ***fields) {
    const char *p = *pp;
    *fields = NULL;
    if (!*p) return 0;
    int n = 0, cap = 0;
    char **fl = NULL;
    for (;;) {
        size_t cap_s = 64, len = 0;
        char *s = malloc(cap_s);
        if (!s) goto oom;
        int quoted = *p == '"';
        if (quoted) p++;
        for (;;) {
            char c = *p;
            if (!c) break;
            if (quoted) {
                if (c == '"') {
                    if (p[1] == '"') {
                        p += 2;
                        c = '"';
                    } else {
                        p++;
                        quoted = 0;
                        continue;
                    }
                } else {
                    p++;
                }
            } else {
                if (c == ',' || c == '\n' || c == '\r') break;
                p++;
            }
            if (len + 2 > cap_s) {
                cap_s *= 2;
                char *ns = realloc(s, cap_s);
                if (!ns) {
                    free(s);
                    goto oom;
                }
                s = ns;
            }
            s[len++] = c;
        }
        s[len] = 0;
        if (n == cap) {
            cap = cap ? 2 * cap : 16;
            char **nf = realloc(fl, sizeof(char *) * (size_t)cap);
            if (!nf) {
                free(s);
                goto oom;
            }
            fl = nf;
        }
        fl[n++] = s;
        if (*p == ',') {
            p++;
            continue;
        }
        if (*p == '\r') p++;
        if (*p == '\n') p++;
        break;
    }
    *pp = p;
    *fields = fl;
    return n;
oom:
    batch_csv_free(fl, n);
    return -1;
}

void batch_csv_free(char **fields, int n) {
    if (!fields) return;
    for (int i = 0; i < n; i++) free(fields[i]);
    free(fields);
}


int batch_journal_begin(const char *table, int resume, batch_journal *j, FILE **jf, char *note, size_t notelen) {
    memset(j, 0, sizeof *j);
    *jf = NULL;
    if (note && notelen) note[0] = 0;
    if (strcmp(table, "-") == 0) return 0;
    char jpath[4200];
    snprintf(jpath, sizeof jpath, "%s.done", table);
    if (resume && batch_journal_load(jpath, j) != 0) {
        if (note && notelen) snprintf(note, notelen, "%s: out of memory", jpath);
        return -1;
    }
    /* the complete records (a cut-short or damaged one dropped) into a new journal that replaces
     * the old one atomically, never rewritten in place: a crash here leaves the old journal
     * whole; then appended to */
    wc_txn *t = wc_txn_begin();
    FILE *nf = NULL;
    char terr[256];
    int ok = t && wc_txn_file(t, jpath, &nf, terr, sizeof terr) == WC_OK;
    for (int r = 0; ok && r < j->n; r++) ok = batch_journal_append(nf, j->hash[r], j->text[r]) == 0;
    if (ok) {
        ok = wc_txn_commit(t, terr, sizeof terr) == WC_OK;
        t = NULL;
    }
    wc_txn_abort(t);
    if (ok) *jf = fopen(jpath, "ab");
    if (!*jf && note && notelen) snprintf(note, notelen, "%s: cannot write the journal (no --resume later)", jpath);
    return 0;
}
