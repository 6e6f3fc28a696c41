/* test_cli_table.c — the declarative command-line tables of app/ (app/cli_table.c, compiled
 * in): every value type with its range, "--name=V" and "-xV" spellings, "--" and "-", ordered
 * repeatable options, missing and bad values (exit 2, one line naming the option as typed),
 * generated --help; and through the binary, for every subcommand, that each option its --help
 * lists is one the parser knows, taking a value exactly when the help shows one. */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "app/cli_table_priv.h"

typedef struct topts {
    const char *out, *name;
    int n, flag, off, choice;
    double x;
    int size[2];
    cli_list list;
    int called;
} topts;

static int tcall(void *field, const char *v, char *msg, size_t n) {
    if (strcmp(v, "ok") != 0) {
        snprintf(msg, n, "expected 'ok', got '%s'", v);
        return -1;
    }
    (*(int *)field)++;
    return 0;
}

static const int k_vals[] = {10, 20, 30};
#define T(m) offsetof(topts, m)
static const cli_opt k_topts[] = {
    {"--output", "-o", "FILE", CLI_STR, T(out), .flags = CLI_NONEMPTY | CLI_NOT_DASH, .expect = "file name", .help = "out"},
    {"--name", NULL, "S", CLI_STR, T(name), .help = "a name,\nsecond line"},
    {"--count", "-n", "N", CLI_INT, T(n), 2, 10, .help = "count"},
    {"--flag", "-f", NULL, CLI_FLAG, T(flag), .help = "flag"},
    {"--no-flag", NULL, NULL, CLI_FLAG, T(flag), .flags = CLI_SET_ZERO, .help = "unflag"},
    {"--x", NULL, "X", CLI_DOUBLE, T(x), 0, 5, .flags = CLI_LO_OPEN, .help = "x"},
    {"--mode", NULL, "a|b|c", CLI_CHOICE, T(choice), .choices = "a|b|c", .values = k_vals, .flags = CLI_NOCASE, .help = "mode"},
    {"--size", NULL, "WxH", CLI_SIZE, T(size), 1, 100, .help = "size"},
    {"--set", NULL, "K=V", CLI_LIST, T(list), .help = "set"},
    {"--other", NULL, "V", CLI_LIST, T(list), .help = "other"},
    {"--call", NULL, "V", CLI_CALL, T(called), .fn = tcall, .help = "call"},
    {"--secret", NULL, NULL, CLI_FLAG, T(off), .flags = CLI_HIDDEN | CLI_ALONE},
};
#undef T
static const cli_cmd k_tcmd = {"test", "usage: wormcrawl test A [B]", "About it.\n", k_topts, CLI_NOPTS(k_topts),
                               "Exit status: 0.\n", 1, 2, "need A", "too many: '%s'"};

/* Parse the NULL-terminated words; stderr captured into *msg (caller frees). */
static int parse(topts *o, cli_args *a, char **msg, ...) {
    char *argv[64];
    int argc = 0;
    argv[argc++] = "test";
    va_list ap;
    va_start(ap, msg);
    for (char *w; (w = va_arg(ap, char *)) != NULL && argc < 63;) argv[argc++] = w;
    va_end(ap);
    argv[argc] = NULL;
    memset(o, 0, sizeof *o);
    const char *ep = tu_tmppath("cli_table_err.txt");
    fflush(stderr);
    FILE *saved = fopen("/dev/null", "w");
    int fd = dup(fileno(stderr));
    assert_non_null(freopen(ep, "w", stderr));
    int rc = cli_parse(&k_tcmd, argc, argv, o, a);
    fflush(stderr);
    dup2(fd, fileno(stderr));
    close(fd);
    fclose(saved);
    size_t n = 0;
    *msg = tu_read_file(ep, &n);
    return rc;
}

static void t_values(void **state) {
    (void)state;
    topts o;
    cli_args a;
    char *m = NULL;
    int rc = parse(&o, &a, &m, "in1", "-o", "x.csv", "--name=", "-n7", "--flag", "--x", "2.5", "--mode", "B",
                   "--size", "30x40", "in2", "--call=ok", NULL);
    assert_int_equal(rc, -1);
    assert_string_equal(m, "");
    assert_int_equal(a.npos, 2);
    assert_string_equal(a.pos[0], "in1");
    assert_string_equal(a.pos[1], "in2");
    assert_string_equal(o.out, "x.csv");
    assert_string_equal(o.name, ""); /* an empty value is allowed without CLI_NONEMPTY */
    assert_int_equal(o.n, 7);
    assert_int_equal(o.flag, 1);
    assert_true(o.x == 2.5);
    assert_int_equal(o.choice, 20);
    assert_int_equal(o.size[0], 30);
    assert_int_equal(o.size[1], 40);
    assert_int_equal(o.called, 1);
    assert_string_equal(cli_given(&k_tcmd, &a, "--count"), "-n");
    assert_string_equal(cli_given(&k_tcmd, &a, "-o"), "-o");
    assert_null(cli_given(&k_tcmd, &a, "--set"));
    cli_args_free(&a);
    free(m);

    /* the last of two flags on one field wins; "--" ends the options; "-" is an argument */
    rc = parse(&o, &a, &m, "--flag", "--no-flag", "--", "--x", NULL);
    assert_int_equal(rc, -1);
    assert_int_equal(o.flag, 0);
    assert_int_equal(a.npos, 1);
    assert_string_equal(a.pos[0], "--x");
    cli_args_free(&a);
    free(m);
    rc = parse(&o, &a, &m, "-", NULL);
    assert_int_equal(rc, -1);
    assert_string_equal(a.pos[0], "-");
    cli_args_free(&a);
    free(m);
}

static void t_list_order(void **state) {
    (void)state;
    topts o;
    cli_args a;
    char *m = NULL;
    int rc = parse(&o, &a, &m, "A", "--set", "a=1", "--other", "2", "--set=b=3", NULL);
    assert_int_equal(rc, -1);
    assert_int_equal(o.list.n, 3);
    assert_string_equal(o.list.item[0].opt->name, "--set");
    assert_string_equal(o.list.item[0].value, "a=1");
    assert_string_equal(o.list.item[1].opt->name, "--other");
    assert_string_equal(o.list.item[1].value, "2");
    assert_string_equal(o.list.item[2].value, "b=3");
    cli_args_free(&a);
    free(m);
}

typedef struct bad {
    const char *args[4];
    const char *msg; /* expected one-line message (without the "see --help" tail) */
} bad;

static void t_errors(void **state) {
    (void)state;
    static const bad cases[] = {
        {{"A", "--count", "11"}, "wormcrawl test: --count: expected an integer 2..10, got '11'"},
        {{"A", "-n", "x"}, "wormcrawl test: -n: expected an integer 2..10, got 'x'"},
        {{"A", "--x", "0"}, "wormcrawl test: --x: expected a number in (0, 5], got '0'"},
        {{"A", "--x=nan"}, "wormcrawl test: --x: expected a number in (0, 5], got 'nan'"},
        {{"A", "--mode", "d"}, "wormcrawl test: --mode: expected 'a', 'b' or 'c', got 'd'"},
        {{"A", "--size", "3x"}, "wormcrawl test: --size: expected WxH with 1..100 pixels each, got '3x'"},
        {{"A", "-o", ""}, "wormcrawl test: -o: empty file name"},
        {{"A", "--output=-"}, "wormcrawl test: --output: expected a file name, got '-'"},
        {{"A", "--call", "no"}, "wormcrawl test: --call: expected 'ok', got 'no'"},
        {{"A", "--count"}, "wormcrawl test: --count: missing value"},
        {{"A", "--flag=1"}, "wormcrawl test: unknown option '--flag=1'"},
        {{"A", "--bogus"}, "wormcrawl test: unknown option '--bogus'"},
        {{"--flag"}, "wormcrawl test: need A"},
        {{"A", "B", "C"}, "wormcrawl test: too many: 'C'"},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        topts o;
        cli_args a;
        char *m = NULL;
        const char *const *w = cases[k].args;
        int rc = parse(&o, &a, &m, w[0], w[1], w[2], w[3], NULL);
        assert_int_equal(rc, CLI_EXIT_USAGE);
        char want[512];
        snprintf(want, sizeof want, "%s (see 'wormcrawl test --help')\n", cases[k].msg);
        assert_string_equal(m, want);
        free(m);
    }
    /* a CLI_ALONE flag makes the positional arguments optional */
    topts o;
    cli_args a;
    char *m = NULL;
    assert_int_equal(parse(&o, &a, &m, "--secret", NULL), -1);
    assert_int_equal(a.alone, 1);
    cli_args_free(&a);
    free(m);
}

static void t_help(void **state) {
    (void)state;
    char *buf = NULL;
    size_t n = 0;
    FILE *f = open_memstream(&buf, &n);
    cli_help(&k_tcmd, f);
    fclose(f);
    const char *want =
        "usage: wormcrawl test A [B]\n"
        "\n"
        "About it.\n"
        "\n"
        "options:\n"
        "  -o, --output FILE     out\n"
        "  --name S              a name,\n"
        "                        second line\n"
        "  -n, --count N         count\n"
        "  -f, --flag            flag\n"
        "  --no-flag             unflag\n"
        "  --x X                 x\n"
        "  --mode a|b|c          mode\n"
        "  --size WxH            size\n"
        "  --set K=V             set\n"
        "  --other V             other\n"
        "  --call V              call\n"
        "  -h, --help            show this help\n"
        "\n"
        "Exit status: 0.\n";
    assert_string_equal(buf, want);
    free(buf);
}

/* Every option in each subcommand's --help is known to its parser, and takes a value exactly
 * when the help line shows one: "CMD OPT" at the end of the line says "missing value" for
 * those, and nothing about OPT for flags. */
static void t_binary_tables(void **state) {
    (void)state;
    static const char *cmds[] = {"predict", "info", "fit", "render", "run", "compare", "sweep", "merge"};
    int checked = 0;
    for (size_t c = 0; c < sizeof cmds / sizeof cmds[0]; c++) {
        char cmd[4400], *help = NULL;
        snprintf(cmd, sizeof cmd, "'%s' %s --help", tu_cli(), cmds[c]);
        assert_int_equal(tu_run(cmd, &help), 0);
        int in_opts = 0;
        for (char *line = strtok(help, "\n"); line; line = strtok(NULL, "\n")) {
            if (!strcmp(line, "options:")) in_opts = 1;
            if (!in_opts || strncmp(line, "  -", 3) != 0) continue;
            /* "  -o, --output DIR   text" or "  --flag   text" or "  --from S, --to S  text" */
            char names[4][64];
            int nn = 0, takes = 0;
            const char *p = line + 2;
            while (*p == '-' && nn < 4) {
                int len = (int)strcspn(p, " ,");
                snprintf(names[nn++], sizeof names[0], "%.*s", len, p);
                p += len;
                if (*p == ' ' && p[1] != ' ' && p[1] != '-' && p[1]) { /* a META */
                    takes = 1;
                    p += 1 + strcspn(p + 1, " ,");
                }
                if (*p == ',') p += 2;
                else break;
            }
            for (int k = 0; k < nn; k++) {
                if (!strcmp(names[k], "-h") || !strcmp(names[k], "--help")) continue;
                const char *ep = tu_tmppath("cli_table_bin.txt");
                int rc = tu_cli_run(ep, "%s %s", cmds[c], names[k]);
                char *err = tu_read_file(ep, NULL);
                assert_non_null(err);
                char unk[320], miss[320];
                snprintf(unk, sizeof unk, "unknown option '%s'", names[k]);
                snprintf(miss, sizeof miss, "%s: missing value", names[k]);
                if (strstr(err, unk)) fail_msg("%s %s: --help lists it but the parser does not know it", cmds[c], names[k]);
                if (takes && !strstr(err, miss))
                    fail_msg("%s %s: --help shows a value but no 'missing value' error: %s", cmds[c], names[k], err);
                if (!takes && strstr(err, miss)) fail_msg("%s %s: a flag in --help takes a value", cmds[c], names[k]);
                if (takes) assert_int_equal(rc, 2);
                free(err);
                checked++;
            }
        }
        free(help);
    }
    assert_true(checked > 60);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(t_values), cmocka_unit_test(t_list_order), cmocka_unit_test(t_errors),
        cmocka_unit_test(t_help),   cmocka_unit_test(t_binary_tables),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
