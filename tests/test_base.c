/* test_base.c — the ground floor (base/base.h): the message formatter and the cause passed on,
 * the JSON writer (escaping as yajl does, the one number format reading back exactly, misuse
 * caught, embedding), atomic output transactions (nothing visible before commit, nothing left
 * after abort or a failed commit, several outputs together, stdout, directories, devices and
 * FIFOs written through, symbolic links followed, an input refused as output, the umask
 * honoured), CSV records (RFC 4180 quoting and line numbers), paths and nice numbers. */
#define _DEFAULT_SOURCE /* mkfifo, symlink, realpath */
#include "testutil.h"
#include "base/base.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <yajl/yajl_gen.h>
#include <yajl/yajl_tree.h>

/* ---- messages ------------------------------------------------------------------------------- */

static void t_error_format(void **st) {
    (void)st;
    char err[128];
    assert_int_equal(wc_error(WC_EFORMAT, err, sizeof err, "run.wcon", "data[3]", "t is %s", "empty"), WC_EFORMAT);
    assert_string_equal(err, "run.wcon: data[3]: t is empty");
    wc_error(WC_EVALUE, err, sizeof err, NULL, "", "no %s\nnewline\r!", "file"); /* one line */
    assert_string_equal(err, "no file\\x0Anewline\\x0D!"); /* escaped (wc_escape_line) */
    wc_error(WC_EARG, err, sizeof err, "sim", NULL, "what");
    assert_string_equal(err, "sim: what");
    assert_int_equal(wc_fail(WC_EOPEN, err, sizeof err, "%s: cannot open", "x"), WC_EOPEN);
    assert_string_equal(err, "x: cannot open");
    /* truncated, still terminated; NULL buffers are fine */
    char small[8];
    wc_error(WC_EARG, small, sizeof small, "abcdef", "ghij", "klmnop");
    assert_int_equal(strlen(small), 7);
    assert_int_equal(wc_error(WC_ENOMEM, NULL, 0, "a", "b", "c"), WC_ENOMEM);
    /* the cause's message keeps its code and gets the caller's context in front, in place */
    wc_fail(WC_EFORMAT, err, sizeof err, "omega.wcon: line 3: bad");
    assert_int_equal(wc_wrap(WC_EFORMAT, err, sizeof err, "forward.scene", "replay.file", err), WC_EFORMAT);
    assert_string_equal(err, "forward.scene: replay.file: omega.wcon: line 3: bad");
    wc_wrap(WC_ENOMEM, err, sizeof err, "f", NULL, "");
    assert_string_equal(err, "f: out of memory");
    /* every code has a name and a description; the codes are distinct and negative */
    int codes[] = {WC_EARG, WC_EOPEN, WC_EFORMAT, WC_EVALUE, WC_ENOMEM, WC_EWRITE, WC_ENOTFORMAT,
                   WC_ENOCONV, WC_EUNSTABLE, WC_EODE, WC_EGL, WC_EEXEC};
    for (size_t i = 0; i < sizeof codes / sizeof codes[0]; i++) {
        assert_true(codes[i] < 0);
        assert_string_not_equal(wc_status_name(codes[i]), "WC_E?");
        for (size_t k = 0; k < i; k++) assert_int_not_equal(codes[i], codes[k]);
    }
    assert_string_equal(wc_status_name(WC_EFORMAT), "WC_EFORMAT");
    assert_string_equal(wc_status_name(42), "WC_E?");
}

/* ---- JSON ------------------------------------------------------------------------------------- */

static char *json_of(void (*fill)(wc_json *, const void *), const void *arg, int *status) {
    wc_buf b = {0};
    wc_json j;
    wc_json_begin(&j, wc_buf_write, &b);
    fill(&j, arg);
    *status = wc_json_end(&j);
    return wc_buf_take(&b);
}

static void fill_doc(wc_json *j, const void *arg) {
    (void)arg;
    wc_json_obj(j);
    wc_json_kstr(j, "name", "q\"uote \\ tab\t nl\n ctl\x01 \x1f del\x7f / \xc2\xb5m");
    wc_json_knum(j, "third", 1.0 / 3.0);
    wc_json_knum(j, "nan", NAN);
    wc_json_knum(j, "inf", -INFINITY);
    wc_json_kint(j, "n", -42);
    wc_json_kbool(j, "yes", 1);
    wc_json_key(j, "list");
    wc_json_arr(j);
    wc_json_num(j, 100);
    wc_json_num(j, 0.1);
    wc_json_null(j);
    wc_json_str(j, NULL);
    wc_json_arr(j);
    wc_json_arr_end(j);
    wc_json_obj(j);
    wc_json_obj_end(j);
    wc_json_arr_end(j);
    wc_json_obj_end(j);
}

/* The same document through yajl_gen: strings must come out byte for byte the same. */
static void t_json_writer(void **st) {
    (void)st;
    int status;
    char *s = json_of(fill_doc, NULL, &status);
    assert_int_equal(status, WC_OK);
    assert_non_null(strstr(s, "\"third\":0.3333333333333333,"));
    assert_non_null(strstr(s, "\"nan\":null,\"inf\":null,\"n\":-42,\"yes\":true,"));
    assert_non_null(strstr(s, "\"list\":[100,0.1,null,null,[],{}]}"));
    yajl_gen g = yajl_gen_alloc(NULL);
    const char *name = "q\"uote \\ tab\t nl\n ctl\x01 \x1f del\x7f / \xc2\xb5m";
    yajl_gen_string(g, (const unsigned char *)name, strlen(name));
    const unsigned char *yb;
    size_t yn;
    yajl_gen_get_buf(g, &yb, &yn);
    char want[256];
    snprintf(want, sizeof want, "{\"name\":%.*s,", (int)yn, (const char *)yb);
    yajl_gen_free(g);
    assert_memory_equal(s, want, strlen(want));
    /* and it parses back to the same text */
    yajl_val v = yajl_tree_parse(s, NULL, 0);
    assert_non_null(v);
    const char *kp[] = {"name", NULL};
    assert_string_equal(YAJL_GET_STRING(yajl_tree_get(v, kp, yajl_t_string)), name);
    yajl_tree_free(v);
    free(s);
}

/* Significant digits of a %g text: the mantissa's digits without leading zeros (trailing zeros
 * are never printed by %g). */
static int sig_digits(const char *s) {
    int n = 0, lead = 1;
    for (; *s && *s != 'e'; s++) {
        if (*s < '0' || *s > '9') continue;
        if (lead && *s == '0') continue;
        lead = 0;
        n++;
    }
    return n;
}

/* The one number format reads back to the same double, in the fewest of 15-17 digits. */
static void t_json_numbers(void **st) {
    (void)st;
    const double special[] = {0.0, -0.0, 1.0, 100.0, 1e15, 1e16, 1e300, 5e-324, 0.1, 1.0 / 3.0, 2.0 / 3.0,
                              123456.789, -9.87654321e-7, 1.7976931348623157e308, 2.2250738585072014e-308};
    char buf[WC_NUM_MAX];
    for (size_t i = 0; i < sizeof special / sizeof special[0]; i++) {
        int n = wc_fmt_num(buf, special[i]);
        assert_int_equal(n, (int)strlen(buf));
        assert_true(strtod(buf, NULL) == special[i]);
        assert_true(signbit(strtod(buf, NULL)) == signbit(special[i]));
    }
    wc_fmt_num(buf, 100.0);
    assert_string_equal(buf, "100"); /* not 1e+02 */
    wc_fmt_num(buf, 0.1);
    assert_string_equal(buf, "0.1"); /* not 0.10000000000000001 */
    unsigned long long x = 0x9E3779B97F4A7C15ull;
    for (int i = 0; i < 20000; i++) { /* random bit patterns: every finite double */
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        double v;
        memcpy(&v, &x, sizeof v);
        if (!isfinite(v)) continue;
        wc_fmt_num(buf, v);
        assert_true(strtod(buf, NULL) == v);
        int digits = sig_digits(buf);
        assert_true(digits <= 17);
        if (digits > 15) { /* more than 15 digits only when fewer do not read back */
            char shorter[400];
            snprintf(shorter, sizeof shorter, "%.*g", digits - 1, v);
            assert_true(strtod(shorter, NULL) != v);
        }
    }
    wc_fmt_num(buf, NAN);
    assert_string_equal(buf, "nan");
}

static void fill_misuse_value_as_key(wc_json *j, const void *a) {
    (void)a;
    wc_json_obj(j);
    wc_json_str(j, "a value where a key belongs");
    wc_json_obj_end(j);
}
static void fill_misuse_unbalanced(wc_json *j, const void *a) {
    (void)a;
    wc_json_arr(j);
    wc_json_obj_end(j);
}
static void fill_left_open(wc_json *j, const void *a) {
    (void)a;
    wc_json_obj(j);
    wc_json_key(j, "k");
}

static int failing_sink(void *ctx, const void *data, size_t n) {
    (void)data;
    size_t *left = ctx;
    if (n > *left) return -1;
    *left -= n;
    return 0;
}

static void t_json_errors(void **st) {
    (void)st;
    int status;
    free(json_of(fill_misuse_value_as_key, NULL, &status));
    assert_int_equal(status, WC_EARG);
    free(json_of(fill_misuse_unbalanced, NULL, &status));
    assert_int_equal(status, WC_EARG);
    free(json_of(fill_left_open, NULL, &status));
    assert_int_equal(status, WC_EARG);
    /* a failing sink: the error is remembered until the end (output larger than the buffer) */
    size_t left = 100;
    wc_json j;
    wc_json_begin(&j, failing_sink, &left);
    wc_json_arr(&j);
    for (int i = 0; i < 5000; i++) wc_json_num(&j, i / 7.0);
    wc_json_arr_end(&j);
    assert_int_equal(wc_json_end(&j), WC_EWRITE);
}

static void fill_embed(wc_json *j, const void *arg) {
    wc_json_obj(j);
    wc_json_key(j, "meta");
    wc_json_embed(j, arg);
    wc_json_kint(j, "after", 1);
    wc_json_obj_end(j);
}

static void t_json_embed(void **st) {
    (void)st;
    int status;
    char *s = json_of(fill_embed, "{\"a\": [1.50, -0e0, \"x\\\"y\"], \"b\": {\"c\": null, \"d\": true}}", &status);
    assert_int_equal(status, WC_OK);
    /* numbers as the source wrote them, structure and strings re-emitted compactly */
    assert_string_equal(s, "{\"meta\":{\"a\":[1.50,-0e0,\"x\\\"y\"],\"b\":{\"c\":null,\"d\":true}},\"after\":1}");
    free(s);
    s = json_of(fill_embed, "{\"a\": \"unterminated}", &status); /* never half a value */
    assert_int_equal(status, WC_OK);
    assert_string_equal(s, "{\"meta\":null,\"after\":1}");
    free(s);
}

/* ---- atomic output ------------------------------------------------------------------------------ */

static char *slurp(const char *path) { return tu_read_file(path, NULL); }

static void write_text(const char *path, const char *text) { assert_int_equal(tu_write_file(path, text, strlen(text)), 0); }

static void t_txn_commit_abort(void **st) {
    (void)st;
    char a[512], b[512], err[512];
    snprintf(a, sizeof a, "%s", tu_tmppath("txn_a.txt"));
    snprintf(b, sizeof b, "%s", tu_tmppath("txn_b.txt"));
    write_text(a, "old a\n");
    unlink(b);
    /* two outputs of one command: nothing visible before commit, both after */
    wc_txn *t = wc_txn_begin();
    FILE *fa, *fb;
    assert_int_equal(wc_txn_file(t, a, &fa, err, sizeof err), WC_OK);
    assert_int_equal(wc_txn_file(t, b, &fb, err, sizeof err), WC_OK);
    fputs("new a\n", fa);
    fputs("new b\n", fb);
    char *s = slurp(a);
    assert_string_equal(s, "old a\n"); /* the old file is untouched while writing */
    free(s);
    assert_false(tu_exists(b));
    assert_int_equal(tu_leftovers(a), 1);
    assert_int_equal(wc_txn_commit(t, err, sizeof err), WC_OK);
    s = slurp(a);
    assert_string_equal(s, "new a\n");
    free(s);
    s = slurp(b);
    assert_string_equal(s, "new b\n");
    free(s);
    assert_int_equal(tu_leftovers(a), 0);
    assert_int_equal(tu_leftovers(b), 0);
    /* the file gets 0666 & ~umask, not mkstemp's 0600 */
    struct stat sa;
    assert_int_equal(stat(a, &sa), 0);
    assert_int_equal(sa.st_mode & 0777, wc_file_mode());
    assert_int_equal(wc_file_mode(), 0666 & ~(unsigned)umask(umask(022)));
    /* abort: nothing changes, no temporary is left */
    t = wc_txn_begin();
    assert_int_equal(wc_txn_file(t, a, &fa, err, sizeof err), WC_OK);
    fputs("aborted\n", fa);
    wc_txn_abort(t);
    s = slurp(a);
    assert_string_equal(s, "new a\n");
    free(s);
    assert_int_equal(tu_leftovers(a), 0);
    wc_txn_abort(NULL);
    /* an output that cannot be created: the message names it, nothing is left of the others */
    t = wc_txn_begin();
    assert_int_equal(wc_txn_file(t, a, &fa, err, sizeof err), WC_OK);
    assert_int_equal(wc_txn_file(t, "/nonexistent-dir/x.csv", &fb, err, sizeof err), WC_EWRITE);
    assert_non_null(strstr(err, "/nonexistent-dir/x.csv: cannot create:"));
    wc_txn_abort(t);
    assert_int_equal(tu_leftovers(a), 0);
    unlink(a);
    unlink(b);
}

/* A write error in the last output leaves every output as it was (close all before renaming). */
static void t_txn_failed_commit(void **st) {
    (void)st;
    if (access("/dev/full", W_OK) != 0) skip();
    char a[512], err[512];
    snprintf(a, sizeof a, "%s", tu_tmppath("txn_keep.txt"));
    write_text(a, "kept\n");
    wc_txn *t = wc_txn_begin();
    FILE *fa, *ff;
    assert_int_equal(wc_txn_file(t, a, &fa, err, sizeof err), WC_OK);
    assert_int_equal(wc_txn_file(t, "/dev/full", &ff, err, sizeof err), WC_OK); /* a device: written through */
    fputs("replaced\n", fa);
    for (int i = 0; i < 20000; i++) fputs("more than a stdio buffer ", ff);
    assert_int_equal(wc_txn_commit(t, err, sizeof err), WC_EWRITE);
    assert_non_null(strstr(err, "/dev/full: write failed"));
    char *s = slurp(a);
    assert_string_equal(s, "kept\n");
    free(s);
    assert_int_equal(tu_leftovers(a), 0);
    unlink(a);
}

static void t_txn_special(void **st) {
    (void)st;
    char dir[512], link[512], target[512], fifo[512], err[512];
    /* a symbolic link: its target is replaced, the link stays */
    snprintf(target, sizeof target, "%s", tu_tmppath("txn_target.txt"));
    snprintf(link, sizeof link, "%s", tu_tmppath("txn_link.txt"));
    write_text(target, "target\n");
    unlink(link);
    assert_int_equal(symlink(target, link), 0);
    wc_txn *t = wc_txn_begin();
    FILE *f;
    assert_int_equal(wc_txn_file(t, link, &f, err, sizeof err), WC_OK);
    fputs("through the link\n", f);
    assert_int_equal(wc_txn_commit(t, err, sizeof err), WC_OK);
    struct stat ls;
    assert_int_equal(lstat(link, &ls), 0);
    assert_true(S_ISLNK(ls.st_mode));
    char *s = slurp(target);
    assert_string_equal(s, "through the link\n");
    free(s);
    /* an input of the command is refused as an output (same device and inode: the link too) */
    t = wc_txn_begin();
    assert_int_equal(wc_txn_input(t, target), WC_OK);
    assert_int_equal(wc_txn_file(t, link, &f, err, sizeof err), WC_EARG);
    assert_non_null(strstr(err, "is an input"));
    wc_txn_abort(t);
    s = slurp(target);
    assert_string_equal(s, "through the link\n");
    free(s);
    unlink(link);
    unlink(target);
    /* a FIFO is written through (no temporary beside it, no rename over it) */
    snprintf(fifo, sizeof fifo, "%s", tu_tmppath("txn_fifo"));
    unlink(fifo);
    assert_int_equal(mkfifo(fifo, 0600), 0);
    int rd = open(fifo, O_RDONLY | O_NONBLOCK);
    assert_true(rd >= 0);
    t = wc_txn_begin();
    assert_int_equal(wc_txn_file(t, fifo, &f, err, sizeof err), WC_OK);
    fputs("piped\n", f);
    assert_int_equal(wc_txn_commit(t, err, sizeof err), WC_OK);
    char got[16] = "";
    assert_int_equal(read(rd, got, sizeof got - 1), 6);
    assert_string_equal(got, "piped\n");
    close(rd);
    struct stat fs;
    assert_int_equal(stat(fifo, &fs), 0);
    assert_true(S_ISFIFO(fs.st_mode));
    unlink(fifo);
    /* a directory output: filled under its temporary name, renamed into place on commit */
    snprintf(dir, sizeof dir, "%s", tu_tmppath("txn_dir"));
    t = wc_txn_begin();
    const char *tmp = NULL;
    assert_int_equal(wc_txn_dir(t, dir, &tmp, err, sizeof err), WC_OK);
    struct stat ds;
    assert_int_equal(stat(tmp, &ds), 0);
    assert_int_equal(ds.st_mode & 0777, (0777 & ~(unsigned)umask(umask(022))));
    char inner[700];
    snprintf(inner, sizeof inner, "%s/frame.txt", tmp);
    write_text(inner, "x");
    assert_false(tu_exists(dir));
    assert_int_equal(wc_txn_commit(t, err, sizeof err), WC_OK);
    snprintf(inner, sizeof inner, "%s/frame.txt", dir);
    assert_true(tu_exists(inner));
    /* and one that is aborted leaves nothing, files inside included */
    char dir2[512];
    snprintf(dir2, sizeof dir2, "%s", tu_tmppath("txn_dir2"));
    t = wc_txn_begin();
    assert_int_equal(wc_txn_dir(t, dir2, &tmp, err, sizeof err), WC_OK);
    snprintf(inner, sizeof inner, "%s/frame.txt", tmp);
    write_text(inner, "x");
    wc_txn_abort(t);
    assert_int_equal(tu_leftovers(dir2), 0);
    /* a file output where a directory stands is refused */
    t = wc_txn_begin();
    assert_int_equal(wc_txn_file(t, dir, &f, err, sizeof err), WC_EARG);
    assert_non_null(strstr(err, "is a directory"));
    wc_txn_abort(t);
    snprintf(inner, sizeof inner, "%s/frame.txt", dir);
    unlink(inner);
    rmdir(dir);
}

/* ---- CSV records, paths, numbers ------------------------------------------------------------------ */

static void t_csv(void **st) {
    (void)st;
    const char *text = "a,b,c\r\n1,\"x, \"\"quoted\"\"\nover two lines\",3\n\n,,\nlast";
    wc_csv c = {0};
    c.p = text;
    assert_int_equal(wc_csv_next(&c), 1);
    assert_int_equal(c.line, 1);
    assert_int_equal(c.n, 3);
    assert_string_equal(c.field[2], "c");
    assert_int_equal(wc_csv_next(&c), 1);
    assert_int_equal(c.line, 2);
    assert_int_equal(c.n, 3);
    assert_string_equal(c.field[1], "x, \"quoted\"\nover two lines");
    assert_string_equal(c.field[2], "3");
    assert_int_equal(wc_csv_next(&c), 1); /* the blank line: one empty field */
    assert_int_equal(c.line, 4);
    assert_int_equal(c.n, 1);
    assert_string_equal(c.field[0], "");
    assert_int_equal(wc_csv_next(&c), 1);
    assert_int_equal(c.line, 5);
    assert_int_equal(c.n, 3);
    assert_int_equal(wc_csv_next(&c), 1);
    assert_int_equal(c.line, 6);
    assert_string_equal(c.field[0], "last");
    assert_int_equal(wc_csv_next(&c), 0);
    wc_csv_free(&c);
}

static void t_paths_nice_buf(void **st) {
    (void)st;
    char out[64];
    assert_string_equal(wc_path_base("a/b/c.wcon"), "c.wcon");
    assert_string_equal(wc_path_base("c.wcon"), "c.wcon");
    assert_int_equal(wc_path_dir("a/b/c.wcon", out, sizeof out), WC_OK);
    assert_string_equal(out, "a/b");
    wc_path_dir("c.wcon", out, sizeof out);
    assert_string_equal(out, ".");
    wc_path_dir("/c.wcon", out, sizeof out);
    assert_string_equal(out, "/");
    wc_path_join("a/b", "c.npy", out, sizeof out);
    assert_string_equal(out, "a/b/c.npy");
    wc_path_join("a/b/", "c.npy", out, sizeof out);
    assert_string_equal(out, "a/b/c.npy");
    wc_path_join("a", "/abs/c.npy", out, sizeof out);
    assert_string_equal(out, "/abs/c.npy");
    wc_path_join(".", "c.npy", out, sizeof out);
    assert_string_equal(out, "c.npy");
    assert_int_equal(wc_path_join("dir", "a-name-longer-than-the-buffer-holds-by-far-.npy", out, 16), WC_EARG);
    assert_true(wc_path_has_ext("X.WCON", ".wcon"));
    assert_false(wc_path_has_ext("x.wcon.zip", ".wcon"));
    /* nearest 1-2-5 (a tie gives the smaller), and floor with 2.5 */
    assert_true(wc_nice(140, WC_NICE_NEAREST) == 100);
    assert_true(wc_nice(160, WC_NICE_NEAREST) == 200);
    assert_true(wc_nice(350, WC_NICE_NEAREST) == 200);
    assert_true(wc_nice(360, WC_NICE_NEAREST) == 500);
    assert_true(wc_nice(8e-3, WC_NICE_NEAREST) == 1e-2);
    assert_true(wc_nice(260, WC_NICE_FLOOR | WC_NICE_QUARTER) == 250);
    assert_true(wc_nice(240, WC_NICE_FLOOR | WC_NICE_QUARTER) == 200);
    assert_true(wc_nice(999, WC_NICE_FLOOR) == 500);
    assert_true(wc_nice(-1, 0) == 0 && wc_nice(NAN, 0) == 0);
    /* the buffer */
    wc_buf b = {0};
    for (int i = 0; i < 1000; i++) wc_buf_printf(&b, "%d,", i);
    assert_int_equal(b.n, strlen(b.s));
    assert_non_null(strstr(b.s, ",999,"));
    char *s = wc_buf_take(&b);
    assert_null(b.s);
    assert_int_equal(strncmp(s, "0,1,2,", 6), 0);
    free(s);
    s = wc_buf_take(&b); /* empty: "", not NULL */
    assert_string_equal(s, "");
    free(s);
    /* mkdir -p */
    char deep[512];
    snprintf(deep, sizeof deep, "%s/x/y/z", tu_tmppath("mkdirs"));
    assert_int_equal(wc_mkdirs(deep), WC_OK);
    assert_true(wc_path_is_dir(deep));
    assert_int_equal(wc_mkdirs(deep), WC_OK);
    /* the clock is monotonic */
    double t0 = wc_now(), t1 = wc_now();
    assert_true(t1 >= t0);
}

/* wc_parse_int / wc_parse_double: the CLI's and batch's number parser. The whole text or nothing,
 * bounds inclusive, *out untouched on refusal. */
static void t_parse_numbers(void **state) {
    (void)state;
    int i = 7;
    assert_int_equal(wc_parse_int("42", 0, 100, &i), WC_OK);
    assert_int_equal(i, 42);
    assert_int_equal(wc_parse_int("-3", -3, 3, &i), WC_OK);
    assert_int_equal(i, -3);
    assert_int_equal(wc_parse_int("100", 0, 100, &i), WC_OK); /* hi included */
    i = 7;
    const char *bad_int[] = {"", "x", "4x", "4 ", " ", "-", "1.5", "101", "-4", "99999999999999999999"};
    for (size_t k = 0; k < sizeof bad_int / sizeof bad_int[0]; k++) {
        int lo = k == 9 ? -2147483647 : k == 8 ? -3 : 0;
        assert_int_equal(wc_parse_int(bad_int[k], lo, 100, &i), WC_EARG);
        assert_int_equal(i, 7);
    }
    assert_int_equal(wc_parse_int(NULL, 0, 1, &i), WC_EARG);
    double d = 7;
    assert_int_equal(wc_parse_double("2.5e-3", &d), WC_OK);
    assert_true(d == 2.5e-3);
    assert_int_equal(wc_parse_double("-0.5", &d), WC_OK);
    assert_true(d == -0.5);
    d = 7;
    const char *bad_dbl[] = {"", "x", "1e", "2.5mm", "nan", "inf", "1e999", "1 "};
    for (size_t k = 0; k < sizeof bad_dbl / sizeof bad_dbl[0]; k++) {
        assert_int_equal(wc_parse_double(bad_dbl[k], &d), WC_EARG);
        assert_true(d == 7);
    }
}

/* wc_json_doc: a JSON text in memory; the text once whole, NULL after misuse. */
static void t_json_doc(void **state) {
    (void)state;
    wc_json_doc d;
    wc_json *j = wc_json_doc_open(&d);
    wc_json_obj(j);
    wc_json_kstr(j, "name", "a \"b\"");
    wc_json_knum(j, "x", 0.25);
    wc_json_obj_end(j);
    char *s = wc_json_doc_take(&d);
    assert_non_null(s);
    assert_string_equal(s, "{\"name\":\"a \\\"b\\\"\",\"x\":0.25}");
    free(s);
    j = wc_json_doc_open(&d);
    wc_json_obj(j); /* left open: misuse */
    assert_null(wc_json_doc_take(&d));
    wc_json_doc_open(&d); /* nothing written: the empty text */
    s = wc_json_doc_take(&d);
    assert_non_null(s);
    assert_string_equal(s, "");
    free(s);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(t_error_format), cmocka_unit_test(t_json_writer),   cmocka_unit_test(t_json_numbers),
        cmocka_unit_test(t_json_errors),  cmocka_unit_test(t_json_embed),    cmocka_unit_test(t_txn_commit_abort),
        cmocka_unit_test(t_txn_failed_commit), cmocka_unit_test(t_txn_special), cmocka_unit_test(t_csv),
        cmocka_unit_test(t_paths_nice_buf), cmocka_unit_test(t_parse_numbers), cmocka_unit_test(t_json_doc),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
