/* test_wcon_malformed.c — every malformed WCON gives a one-line error naming the file and the
 * place, with the right code; truncated and mutated files never crash (run under ASan). */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"
#include "io/io.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define U "\"units\":{\"t\":\"s\",\"x\":\"mm\",\"y\":\"mm\"}"
#define REC(body) "{" U ",\"data\":[{\"id\":\"1\"," body "}]}"

typedef struct {
    const char *json;
    int rc;
    const char *want1, *want2; /* substrings of the message (NULL = none) */
} bad_case;

static const bad_case cases[] = {
    {"", WC_EFORMAT, "file is empty", NULL},
    {" \n\t ", WC_EFORMAT, "file is empty", NULL},
    {"[1,2]", WC_EFORMAT, "top level is an array, not a JSON object", NULL},
    {"\"wcon\"", WC_EFORMAT, "top level is a string", NULL},
    {"{" U "}", WC_EFORMAT, "no \"data\"", NULL},
    {"{\"data\":[]}", WC_EFORMAT, "no \"units\"", NULL},
    {REC("\"t\":[0,1],\"x\":[[1],[2],[3]],\"y\":[[1],[2],[3]]"), WC_EFORMAT,
     "data[0] (id \"1\"): x has 3 frames but t has 2", NULL},
    {"{" U ",\"data\":[{\"id\":\"1\",\"t\":[0],\"x\":[1],\"y\":[1]},{\"id\":\"2\",\"t\":[0,1],\"x\":[1],\"y\":[1]}]}",
     WC_EFORMAT, "data[1] (id \"2\"): x has 1 frames but t has 2", NULL},
    {REC("\"t\":[0],\"x\":[[\"a\"]],\"y\":[[1]]"), WC_EFORMAT, "x[0][0]: expected a number or null, found a string",
     "data[0] (id \"1\")"},
    {REC("\"t\":[\"0\"],\"x\":[[1]],\"y\":[[1]]"), WC_EFORMAT, "t[0]: expected a number, found a string", NULL},
    {REC("\"t\":[0, null],\"x\":[1,2],\"y\":[1,2]"), WC_EFORMAT, "t[1] is null", NULL},
    {REC("\"t\":[0],\"x\":true,\"y\":[1]"), WC_EFORMAT, "x: expected an array", "found a boolean"},
    {REC("\"t\":[0],\"ox\":[\"1\"],\"oy\":[0],\"x\":[1],\"y\":[1]"), WC_EFORMAT, "ox[0]: expected a number", NULL},
    {"{\"units\":{\"x\":\"mm\",\"y\":\"mm\"},\"data\":[{\"id\":\"1\",\"t\":[0],\"x\":[1],\"y\":[1]}]}", WC_EFORMAT,
     "units: no unit for \"t\"", NULL},
    {"{\"units\":{\"t\":\"s\",\"y\":\"mm\"},\"data\":[{\"id\":\"1\",\"t\":[0],\"x\":[1],\"y\":[1]}]}", WC_EFORMAT,
     "units: no unit for \"x\"", NULL},
    {"{\"units\":{\"t\":\"fortnight\",\"x\":\"mm\",\"y\":\"mm\"},\"data\":[]}", WC_EFORMAT,
     "units.t: unknown unit 'fortnight'", NULL},
    {"{\"units\":{\"t\":\"s\",\"x\":\"s\",\"y\":\"mm\"},\"data\":[]}", WC_EFORMAT, "units.x: \"s\" is not a length",
     NULL},
    {"{\"units\":{\"t\":\"mm\",\"x\":\"mm\",\"y\":\"mm\"},\"data\":[]}", WC_EFORMAT, "units.t: \"mm\" is not a time",
     NULL},
    {"{\"units\":{\"t\":\"s\",\"x\":\"C\",\"y\":\"mm\"},\"data\":[]}", WC_EFORMAT, "units.x: \"C\" is not a length",
     NULL},
    {"{\"units\":{\"t\":\"msecond\",\"x\":\"mm\",\"y\":\"mm\"},\"data\":[]}", WC_EFORMAT, "units.t:",
     "mixes an abbreviated and a full name"},
    {"{\"units\":{\"t\":1,\"x\":\"mm\",\"y\":\"mm\"},\"data\":[]}", WC_EFORMAT, "units.t: expected a string", NULL},
    {"{\"units\":[],\"data\":[]}", WC_EFORMAT, "units: expected an object", NULL},
    {"{\"units\":{\"t\":\"s\",\"x\":\"mm\",\"y\":\"mm\"},\"data\":[{\"id\":\"1\",\"t\":[0],\"ox\":[1],\"oy\":[1],"
     "\"x\":[1],\"y\":[1]}]}",
     WC_EFORMAT, "units: no unit for \"ox\"", NULL},
    {REC("\"t\":[0,0],\"x\":[1,2],\"y\":[1,2]"), WC_EFORMAT, "t[1] = 0 does not increase from t[0] = 0", NULL},
    {REC("\"t\":[2,1],\"x\":[1,2],\"y\":[1,2]"), WC_EFORMAT, "t[1] = 1 does not increase", NULL},
    {REC("\"t\":[0],\"x\":[[1e999]],\"y\":[[1]]"), WC_EVALUE, "x: number 1e999 is out of range", NULL},
    {REC("\"t\":[-1e400],\"x\":[[1]],\"y\":[[1]]"), WC_EVALUE, "number -1e400 is out of range", NULL},
    {REC("\"t\":[0],\"x\":[[]],\"y\":[[]]"), WC_EVALUE, "hold no points", NULL},
    {REC("\"t\":[0,1],\"x\":[[],[]],\"y\":[[],[]]"), WC_EVALUE, "hold no points", NULL},
    {REC("\"t\":[],\"x\":[],\"y\":[]"), WC_EFORMAT, "t is empty", NULL},
    {REC("\"t\":[0],\"x\":[[1,2]],\"y\":[[1,2,3]]"), WC_EFORMAT, "x has 2 points but y has 3 at t[0]", NULL},
    {REC("\"t\":[0],\"x\":[[1,2]]"), WC_EFORMAT, "x without y", NULL},
    {REC("\"t\":[0],\"x\":[1],\"y\":[1],\"ox\":[1]"), WC_EFORMAT, "ox without oy", NULL},
    {REC("\"t\":[0],\"x\":[1],\"y\":[1],\"cy\":[1]"), WC_EFORMAT, "cy without cx", NULL},
    {REC("\"t\":[0],\"x\":[1],\"y\":[1],\"px\":[[1,2]],\"py\":[[1]]"), WC_EFORMAT,
     "px has 2 points but py has 1 at t[0]", NULL},
    {REC("\"t\":[0,1],\"x\":[1,2],\"y\":[1,2],\"ox\":[1],\"oy\":[1]"), WC_EFORMAT, "ox has 1 values but t has 2",
     NULL},
    {REC("\"t\":[0,1],\"x\":[1,2],\"y\":[1,2],\"head\":[\"L\"]"), WC_EFORMAT, "head has 1 values but t has 2", NULL},
    {REC("\"t\":[0],\"x\":[1],\"y\":[1],\"head\":\"up\""), WC_EFORMAT, "head \"up\" is not \"L\", \"R\" or \"?\"",
     NULL},
    {REC("\"t\":[0],\"x\":[1],\"y\":[1],\"ventral\":[\"sideways\"]"), WC_EFORMAT, "ventral[0] \"sideways\"", NULL},
    {REC("\"t\":[0],\"x\":[1],\"x\":[2],\"y\":[1]"), WC_EFORMAT, "duplicate key \"x\"", NULL},
    {REC("\"t\":[0],\"x\":[[[1]]],\"y\":[[[1]]]"), WC_EFORMAT, "x[0][0]: arrays nested too deeply", NULL},
    {REC("\"t\":[0],\"x\":null,\"y\":[1]"), WC_EFORMAT, "x: expected", "found null"},
    {REC("\"t\":1,\"x\":[[1],[2]],\"y\":[[1],[2]]"), WC_EFORMAT, "x has 2 frames but t has 1", NULL},
    {REC("\"t\":[0,1],\"x\":5,\"y\":5"), WC_EFORMAT, "x is a single number but t has 2 times", NULL},
    {"{" U ",\"data\":[{\"t\":[0],\"x\":[1],\"y\":[1]}]}", WC_EFORMAT, "data[0]: no \"id\"", NULL},
    {"{" U ",\"data\":[{\"id\":\"1\",\"x\":[1],\"y\":[1]}]}", WC_EFORMAT, "data[0] (id \"1\"): no \"t\"", NULL},
    {"{" U ",\"data\":[{\"id\":\"1\",\"t\":[0]}]}", WC_EFORMAT, "no \"x\" and \"y\"", NULL},
    {"{" U ",\"data\":[{\"id\":[1],\"t\":[0],\"x\":[1],\"y\":[1]}]}", WC_EFORMAT, "id: expected a string", NULL},
    {"{" U ",\"data\":[{\"id\":\"0123456789012345678901234567890123456789012345678901234567890123456789\","
     "\"t\":[0],\"x\":[1],\"y\":[1]}]}",
     WC_EFORMAT, "id is longer than 63 bytes", NULL},
    {"{" U ",\"data\":[1]}", WC_EFORMAT, "data[0]: expected a record object, found a number", NULL},
    {"{" U ",\"data\":\"none\"}", WC_EFORMAT, "data: expected a record or an array of records", NULL},
    {"{" U ",\"metadata\":[1],\"data\":[]}", WC_EFORMAT, "metadata: expected an object", NULL},
    {"{" U ",\"files\":{\"current\":\"a\",\"next\":[3]},\"data\":[]}", WC_EFORMAT,
     "files.next[0]: expected a file name, found a number", NULL},
    {REC("\"t\":[0],\"walk\":[{\"px\":[1,1,0.1],\"n\":3,\"4\":\"M*\"}]"), WC_EFORMAT, "walk[0].4 is not base64",
     NULL},
    {REC("\"t\":[0],\"walk\":[{\"px\":[1,1,0.1],\"n\":30,\"4\":\"Mg\"}]"), WC_EFORMAT,
     "walk[0] declares 30 steps but holds 4", NULL},
    {REC("\"t\":[0],\"walk\":[{\"px\":[1,1],\"n\":3,\"4\":\"Mg\"}]"), WC_EFORMAT, "walk[0] needs \"px\"", NULL},
    {REC("\"t\":[0,1],\"walk\":[{\"px\":[1,1,1],\"n\":0}]"), WC_EFORMAT, "walk has 1 entries but t has 2", NULL},
    /* JSON syntax: byte offset and line */
    {"{\"units\":{", WC_EFORMAT, "line 1, byte 10: JSON parse error: premature EOF (file truncated?)", NULL},
    {"{\n\"units\":{\"t\":\"s\"},\n\"data\": {,}}", WC_EFORMAT, "line 3, byte 31: JSON parse error", NULL}, /* the comma */
    {"{" U ",\"data\":[]} x", WC_EFORMAT, "JSON", "trailing garbage"},
    {"{" U ",\"data\":[]}{}", WC_EFORMAT, "JSON", "trailing garbage"},
    {"{\"units\":{\"t\":\"s\xff\"},\"data\":[]}", WC_EFORMAT, "JSON", "UTF8"},
    {"{\"units\":{'t':\"s\"}}", WC_EFORMAT, "JSON", NULL},
    {"{" U ",\"data\":[NaN]}", WC_EFORMAT, "JSON", NULL},
    {"{" U ",\"data\":[{\"id\":\"1\",\"t\":[0],\"x\":[Infinity],\"y\":[1]}]}", WC_EFORMAT, "JSON", NULL},
};

static void t_cases(void **st) {
    (void)st;
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        const bad_case *c = &cases[i];
        io_recording r;
        char err[512] = "";
        int rc = io_read_wcon_buffer("bad.wcon", c->json, strlen(c->json), NULL, &r, err, sizeof err);
        int ok = rc == c->rc && strncmp(err, "bad.wcon: ", 10) == 0 && strchr(err, '\n') == NULL &&
                 (!c->want1 || strstr(err, c->want1)) && (!c->want2 || strstr(err, c->want2));
        if (!ok) print_message("case %zu: %s\n  rc %d (want %d), err: %s\n", i, c->json, rc, c->rc, err);
        assert_true(ok);
        assert_int_equal(r.nworms, 0); /* rec stays empty on failure */
        assert_null(r.worms);
        io_recording_free(&r);
    }
}

/* A valid document with most features; every strict prefix must fail cleanly. */
static const char *FULL =
    "{\"metadata\":{\"strain\":\"N2\",\"who\":[\"a\",\"b\"],\"lab\":{\"name\":\"x\"}},\n"
    " \"units\":{\"t\":\"s\",\"x\":\"mm\",\"y\":\"mm\",\"ox\":\"mm\",\"oy\":\"mm\",\"cx\":\"mm\",\"cy\":\"mm\","
    "\"px\":\"mm\",\"py\":\"mm\"},\n"
    " \"files\":{\"current\":\"full.wcon\",\"next\":null},\n"
    " \"data\":[{\"id\":\"1\",\"t\":[0,0.5],\"x\":[[1,2,3],[1.5,null,3.5]],\"y\":[[0,0,0],[0.1,0.2,0.3]],\n"
    "   \"ox\":[1,2],\"oy\":0,\"cx\":[2,2.5],\"cy\":[0,0.1],\"head\":[\"R\",\"L\"],\"ventral\":\"CW\",\n"
    "   \"px\":[[1,2,3,2],[1,2,3,2]],\"py\":[[0,1,0,-1],[0,1,0,-1]],\"ptail\":2,\n"
    "   \"walk\":[{\"px\":[1,1,0.1],\"n\":[3,1],\"4\":\"Mg\"},null],\"@XJ\":{\"z\":[1,2]}},\n"
    "  {\"id\":\"2\",\"t\":1e-1,\"x\":[5,6],\"y\":[7,8]}],\n"
    " \"@top\":[true,false,null,{\"k\":\"v\"}]}\n";

static void t_full_reads(void **st) {
    (void)st;
    io_recording r;
    char err[512];
    int rc = io_read_wcon_buffer("full.wcon", FULL, strlen(FULL), NULL, &r, err, sizeof err);
    if (rc) print_message("%s\n", err);
    assert_int_equal(rc, WC_OK);
    assert_int_equal(r.nworms, 2);
    assert_int_equal(r.worms[0].npts, 3);
    assert_int_equal(r.worms[1].npts, 2); /* "t" bare: x [5,6] is one frame of two points */
    /* frame 0 reversed (head R), + ox 1 mm: x = [3,2,1]+1 mm */
    assert_true(r.worms[0].x[0] == 4000 && r.worms[0].x[2] == 2000);
    io_recording_free(&r);
}

static void t_truncated_buffers(void **st) {
    (void)st;
    size_t n = strlen(FULL);
    size_t last = n;
    while (last > 0 && (FULL[last - 1] == '\n' || FULL[last - 1] == ' ')) last--;
    for (size_t k = 0; k < last; k++) {
        io_recording r;
        char err[512] = "";
        int rc = io_read_wcon_buffer("cut.wcon", FULL, k, NULL, &r, err, sizeof err);
        if (rc == WC_OK || strncmp(err, "cut.wcon: ", 10) != 0 || strchr(err, '\n'))
            print_message("prefix %zu: rc %d: %s\n", k, rc, err);
        assert_int_not_equal(rc, WC_OK);
        assert_int_equal(strncmp(err, "cut.wcon: ", 10), 0);
        assert_null(strchr(err, '\n'));
        if (k > 0) { /* the error is at the end of the text, and says so */
            char want[64];
            snprintf(want, sizeof want, "byte %zu: JSON", k);
            if (!strstr(err, want) || !strstr(err, "(file truncated?)")) print_message("prefix %zu: %s\n", k, err);
            assert_non_null(strstr(err, want));
            assert_non_null(strstr(err, "(file truncated?)"));
        }
        io_recording_free(&r);
    }
}

static void t_truncated_files(void **st) {
    (void)st;
    /* truncated copies on disk: the error names the path, the line and the byte offset */
    size_t n = strlen(FULL);
    size_t cuts[] = {0, 1, 57, n / 2, n - 3};
    for (size_t i = 0; i < sizeof cuts / sizeof cuts[0]; i++) {
        char name[64];
        snprintf(name, sizeof name, "trunc%zu.wcon", i);
        char path[4096];
        snprintf(path, sizeof path, "%s", tu_tmppath(name));
        assert_int_equal(tu_write_file(path, FULL, cuts[i]), 0);
        io_recording r;
        char err[1024] = "";
        int rc = io_read_wcon(path, NULL, &r, err, sizeof err);
        assert_int_equal(rc, WC_EFORMAT);
        assert_int_equal(strncmp(err, path, strlen(path)), 0);
        if (cuts[i] == 0) {
            assert_non_null(strstr(err, "file is empty"));
        } else {
            char want[64];
            size_t lines = 1;
            for (size_t j = 0; j < cuts[i]; j++) lines += FULL[j] == '\n';
            snprintf(want, sizeof want, "line %zu, byte %zu:", lines, cuts[i]);
            if (!strstr(err, want)) print_message("%s (want '%s')\n", err, want);
            assert_non_null(strstr(err, want));
        }
        remove(path);
    }
    io_recording r;
    char err[512];
    assert_int_equal(io_read_wcon("/nonexistent/dir/x.wcon", NULL, &r, err, sizeof err), WC_EOPEN);
    assert_non_null(strstr(err, "/nonexistent/dir/x.wcon: cannot open"));
}

static void t_large_chunked_syntax_error(void **st) {
    (void)st;
    /* a syntax error beyond the first 64 KiB piece still reports the right line and byte */
    size_t n = 200000;
    char *b = malloc(n + 64);
    size_t k = (size_t)snprintf(b, n, "{" U ",\"data\":[{\"id\":\"1\",\"t\":[0],\"x\":[[");
    size_t lines = 1;
    while (k < 150000) {
        k += (size_t)snprintf(b + k, n - k, "1.25,\n");
        lines++;
    }
    size_t at = k;
    k += (size_t)snprintf(b + k, n - k, "1.2.5]],\"y\":[[1]]}]}");
    io_recording r;
    char err[512], want[64];
    assert_int_equal(io_read_wcon_buffer("big.wcon", b, k, NULL, &r, err, sizeof err), WC_EFORMAT);
    snprintf(want, sizeof want, "line %zu, byte %zu", lines, at + 4); /* 1-based: the second '.' */
    if (!strstr(err, want)) print_message("%s (want '%s')\n", err, want);
    assert_non_null(strstr(err, want));
    free(b);
}

/* A unit nested 50,000 parentheses deep once overflowed the stack of the recursive parser; powers of
 * powers overflowed its integer exponents. Both are one-line errors now, and real nesting works. */
static void t_units_nesting(void **st) {
    (void)st;
    const size_t depth = 50000;
    size_t cap = 2 * depth + 256;
    char *b = malloc(cap);
    size_t k = (size_t)snprintf(b, cap, "{\"units\":{\"t\":\"s\",\"x\":\"");
    for (size_t i = 0; i < depth; i++) b[k++] = '(';
    b[k++] = 'm';
    for (size_t i = 0; i < depth; i++) b[k++] = ')';
    k += (size_t)snprintf(b + k, cap - k, "\",\"y\":\"mm\"},\"data\":[]}");
    io_recording r;
    char err[512] = "";
    assert_int_equal(io_read_wcon_buffer("deep.wcon", b, k, NULL, &r, err, sizeof err), WC_EFORMAT);
    if (!strstr(err, "units.x") || !strstr(err, "nested too deeply")) print_message("%s\n", err);
    assert_non_null(strstr(err, "deep.wcon: units.x"));
    assert_non_null(strstr(err, "nested too deeply"));
    assert_true(strlen(err) < 300);
    free(b);
    static const struct { const char *unit; const char *want; } c[] = {
        {"((((((((((((m^64)^64)^64)^64)^64)^64)^64)^64)^64)^64)^64)^64)", "exponent out of range"},
        {"((1.234567890123456789e300)^64)*m", "factor out of range"},
    };
    for (size_t i = 0; i < sizeof c / sizeof c[0]; i++) {
        char doc[512];
        int n = snprintf(doc, sizeof doc, "{\"units\":{\"t\":\"s\",\"x\":\"%s\",\"y\":\"mm\"},\"data\":[]}", c[i].unit);
        assert_int_equal(io_read_wcon_buffer("pow.wcon", doc, (size_t)n, NULL, &r, err, sizeof err), WC_EFORMAT);
        if (!strstr(err, c[i].want)) print_message("%s: %s\n", c[i].unit, err);
        assert_non_null(strstr(err, c[i].want));
    }
    /* 30 levels are fine: (((...(mm)...))) is millimetres */
    const char *ok = "{\"units\":{\"t\":\"s\",\"x\":\"((((((((((((((((((((((((((((((mm))))))))))))))))))))))))))))))\","
                     "\"y\":\"mm\"},\"data\":[{\"id\":\"1\",\"t\":[0],\"x\":[[1,2]],\"y\":[[0,0]]}]}";
    int rc = io_read_wcon_buffer("ok.wcon", ok, strlen(ok), NULL, &r, err, sizeof err);
    if (rc) print_message("%s\n", err);
    assert_int_equal(rc, WC_OK);
    assert_true(r.worms[0].x[1] == 2000.0);
    io_recording_free(&r);
}

static void t_mutations(void **st) {
    (void)st;
    /* deterministic byte mutations of FULL: any result, but a clean one (ASan watches) */
    static const char alphabet[] = "{}[]\",:0123456789.-eE nulltruefalse@xy\\";
    unsigned long long s = 0x9E3779B97F4A7C15ULL;
    size_t n = strlen(FULL);
    char *b = malloc(n + 1);
    int failures = 0;
    for (int it = 0; it < 3000; it++) {
        memcpy(b, FULL, n + 1);
        int edits = 1 + it % 3;
        for (int e = 0; e < edits; e++) {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            b[s % n] = alphabet[(s >> 32) % (sizeof alphabet - 1)];
        }
        io_recording r;
        char err[512] = "";
        int rc = io_read_wcon_buffer("mut.wcon", b, n, NULL, &r, err, sizeof err);
        if (rc != WC_OK) {
            failures++;
            assert_int_equal(strncmp(err, "mut.wcon: ", 10), 0);
            assert_null(strchr(err, '\n'));
            assert_int_equal(r.nworms, 0);
        } else {
            for (int i = 0; i < r.nworms; i++) assert_true(r.worms[i].nframes > 0 && r.worms[i].npts > 0);
        }
        io_recording_free(&r);
    }
    free(b);
    assert_true(failures > 1000); /* most mutations break the JSON or the structure */
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(t_cases),           cmocka_unit_test(t_full_reads),
        cmocka_unit_test(t_truncated_buffers), cmocka_unit_test(t_truncated_files),
        cmocka_unit_test(t_large_chunked_syntax_error), cmocka_unit_test(t_mutations),
        cmocka_unit_test(t_units_nesting),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
