/* cli_table.c — table-driven command-line parsing and help (see cli_table_priv.h). */
#define _POSIX_C_SOURCE 200809L
#include "app/cli_table_priv.h"
#include "base/base.h"

#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

int cli_usage_error(const char *cmd, const char *fmt, ...) {
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    for (char *p = msg; *p; p++)
        if (*p == '\n' || *p == '\r') *p = ' ';
    fprintf(stderr, "wormcrawl %s: %s (see 'wormcrawl %s --help')\n", cmd, msg, cmd);
    return CLI_EXIT_USAGE;
}

/* ---- matching ------------------------------------------------------------------------------ */

/* Does arg spell option name? 1 with *inline_val set for "--name=V" / "-xV", NULL otherwise. */
static int match_name(const char *arg, const char *name, const char **inline_val, int takes_value) {
    if (!name) return 0;
    size_t n = strlen(name);
    *inline_val = NULL;
    if (strcmp(arg, name) == 0) return 1;
    if (!takes_value) return 0;
    if (n > 2 && name[1] == '-' && strncmp(arg, name, n) == 0 && arg[n] == '=') {
        *inline_val = arg + n + 1;
        return 1;
    }
    /* a short option with its value attached, as getopt allows: -j2, -oout.csv */
    if (n == 2 && name[1] != '-' && arg[0] == '-' && arg[1] == name[1] && arg[2]) {
        *inline_val = arg + 2;
        return 1;
    }
    return 0;
}

/* "a|b|c" -> index of v, or -1. */
static int choice_index(const char *choices, const char *v, int nocase) {
    int k = 0;
    for (const char *p = choices; *p; k++) {
        const char *e = strchr(p, '|');
        size_t len = e ? (size_t)(e - p) : strlen(p);
        if (strlen(v) == len && (nocase ? strncasecmp(p, v, len) : strncmp(p, v, len)) == 0) return k;
        if (!e) break;
        p = e + 1;
    }
    return -1;
}

/* "'a', 'b' or 'c'" */
static void choice_text(const char *choices, char *b, size_t n) {
    size_t off = 0;
    int count = 1;
    for (const char *p = choices; *p; p++) count += *p == '|';
    int k = 0;
    for (const char *p = choices; k < count; k++) {
        const char *e = strchr(p, '|');
        int len = e ? (int)(e - p) : (int)strlen(p);
        const char *sep = k == 0 ? "" : k == count - 1 ? " or " : ", ";
        if (off < n) off += (size_t)snprintf(b + off, n - off, "%s'%.*s'", sep, len, p);
        if (e) p = e + 1;
    }
}

static void range_text(const cli_opt *o, char *b, size_t n) {
    if (o->type == CLI_INT) {
        if (o->hi >= INT_MAX) snprintf(b, n, "an integer >= %g", o->lo);
        else snprintf(b, n, "an integer %g..%g", o->lo, o->hi);
        return;
    }
    int lo_open = (o->flags & CLI_LO_OPEN) != 0, hi_open = (o->flags & CLI_HI_OPEN) != 0;
    if (isinf(o->lo) && isinf(o->hi)) snprintf(b, n, "a number");
    else if (isinf(o->hi)) snprintf(b, n, "a number %s %g", lo_open ? ">" : ">=", o->lo);
    else if (isinf(o->lo)) snprintf(b, n, "a number %s %g", hi_open ? "<" : "<=", o->hi);
    else snprintf(b, n, "a number in %c%g, %g%c", lo_open ? '(' : '[', o->lo, o->hi, hi_open ? ')' : ']');
}

/* Store value v of row o (spelt `as`) into opts; 0, or a usage error already printed. */
static int store(const cli_cmd *c, const cli_opt *o, const char *as, const char *v, void *opts) {
    char *field = (char *)opts + o->off;
    char want[160];
    if (o->expect) snprintf(want, sizeof want, "%s", o->expect);
    else if (o->type == CLI_CHOICE) choice_text(o->choices, want, sizeof want);
    else range_text(o, want, sizeof want);
    switch (o->type) {
    case CLI_FLAG:
        *(int *)field = (o->flags & CLI_SET_ZERO) ? 0 : 1;
        return 0;
    case CLI_STR:
        if ((o->flags & CLI_NONEMPTY) && !*v)
            return cli_usage_error(c->name, "%s: empty %s", as, o->expect ? o->expect : "value");
        if ((o->flags & CLI_NOT_DASH) && strcmp(v, "-") == 0)
            return cli_usage_error(c->name, "%s: expected a %s, got '-'", as, o->expect ? o->expect : "file name");
        *(const char **)field = v;
        return 0;
    case CLI_INT: {
        int x;
        if (wc_parse_int(v, (int)fmax(o->lo, INT_MIN), (int)fmin(o->hi, INT_MAX), &x) != 0)
            return cli_usage_error(c->name, "%s: expected %s, got '%s'", as, want, v);
        *(int *)field = x;
        return 0;
    }
    case CLI_DOUBLE: {
        double x;
        int ok = wc_parse_double(v, &x) == 0;
        if (ok) ok = (o->flags & CLI_LO_OPEN) ? x > o->lo : x >= o->lo;
        if (ok) ok = (o->flags & CLI_HI_OPEN) ? x < o->hi : x <= o->hi;
        if (!ok) return cli_usage_error(c->name, "%s: expected %s, got '%s'", as, want, v);
        *(double *)field = x;
        return 0;
    }
    case CLI_CHOICE: {
        int k = choice_index(o->choices, v, (o->flags & CLI_NOCASE) != 0);
        if (k < 0) return cli_usage_error(c->name, "%s: expected %s, got '%s'", as, want, v);
        *(int *)field = o->values ? o->values[k] : k;
        return 0;
    }
    case CLI_SIZE: {
        int wh[2];
        const char *x = strpbrk(v, "xX");
        char a[32];
        int ok = x && (size_t)(x - v) < sizeof a;
        if (ok) {
            memcpy(a, v, (size_t)(x - v));
            a[x - v] = 0;
            ok = wc_parse_int(a, (int)o->lo, (int)o->hi, &wh[0]) == 0 &&
                 wc_parse_int(x + 1, (int)o->lo, (int)o->hi, &wh[1]) == 0;
        }
        if (!ok) {
            if (!o->expect) snprintf(want, sizeof want, "WxH with %g..%g pixels each", o->lo, o->hi);
            return cli_usage_error(c->name, "%s: expected %s, got '%s'", as, want, v);
        }
        memcpy(field, wh, sizeof wh);
        return 0;
    }
    case CLI_LIST: {
        cli_list *l = (cli_list *)field;
        if (l->n >= CLI_LIST_MAX) return cli_usage_error(c->name, "%s: more than %d given", as, CLI_LIST_MAX);
        l->item[l->n].opt = o;
        l->item[l->n].value = v;
        l->n++;
        return 0;
    }
    case CLI_CALL: {
        char msg[512] = "";
        if (o->fn(field, v, msg, sizeof msg) != 0)
            return cli_usage_error(c->name, "%s: %s", as, msg[0] ? msg : "bad value");
        return 0;
    }
    }
    return 0;
}

static int is_help(const char *a) { return strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0; }

int cli_parse(const cli_cmd *c, int argc, char **argv, void *opts, cli_args *a) {
    memset(a, 0, sizeof *a);
    a->pos = malloc(sizeof(char *) * (size_t)(argc > 0 ? argc : 1));
    if (!a->pos) {
        fprintf(stderr, "wormcrawl %s: out of memory\n", c->name);
        return CLI_EXIT_RUNTIME;
    }
    int only_pos = 0, status = -1;
    for (int i = 1; i < argc && status < 0; i++) {
        const char *arg = argv[i];
        if (only_pos || arg[0] != '-' || arg[1] == 0) {
            a->pos[a->npos++] = argv[i];
            continue;
        }
        if (strcmp(arg, "--") == 0) {
            only_pos = 1;
            continue;
        }
        if (is_help(arg)) {
            cli_help(c, stdout);
            status = CLI_EXIT_OK;
            break;
        }
        int k = 0;
        const char *iv = NULL, *as = NULL;
        for (; k < c->nopts; k++) {
            const cli_opt *o = &c->opts[k];
            int tv = o->type != CLI_FLAG;
            if (match_name(arg, o->name, &iv, tv)) as = o->name;
            else if (match_name(arg, o->alias, &iv, tv)) as = o->alias;
            if (as) break;
        }
        if (!as) {
            status = cli_usage_error(c->name, "unknown option '%s'", arg);
            break;
        }
        const cli_opt *o = &c->opts[k];
        const char *v = iv;
        if (o->type != CLI_FLAG && !v) {
            if (i + 1 >= argc) {
                status = cli_usage_error(c->name, "%s: missing value", as);
                break;
            }
            v = argv[++i];
        }
        if (k < (int)(sizeof a->given / sizeof a->given[0])) a->given[k] = as;
        if (o->type == CLI_FLAG && (o->flags & CLI_ALONE)) a->alone = 1;
        if (store(c, o, as, v, opts) != 0) status = CLI_EXIT_USAGE;
    }
    if (status < 0 && !a->alone) {
        if (a->npos < c->min_pos) status = cli_usage_error(c->name, "%s", c->too_few ? c->too_few : "missing arguments");
        else if (c->max_pos >= 0 && a->npos > c->max_pos) {
            char msg[512];
            snprintf(msg, sizeof msg, c->too_many ? c->too_many : "unexpected argument '%s'", a->pos[c->max_pos]);
            status = cli_usage_error(c->name, "%s", msg);
        }
    }
    if (status >= 0) cli_args_free(a);
    return status;
}

void cli_args_free(cli_args *a) {
    free(a->pos);
    a->pos = NULL;
    a->npos = 0;
}

const char *cli_given(const cli_cmd *c, const cli_args *a, const char *name) {
    for (int k = 0; k < c->nopts && k < (int)(sizeof a->given / sizeof a->given[0]); k++) {
        const cli_opt *o = &c->opts[k];
        if ((o->name && strcmp(o->name, name) == 0) || (o->alias && strcmp(o->alias, name) == 0)) return a->given[k];
    }
    return NULL;
}

/* ---- help ------------------------------------------------------------------------------------ */

#define HELP_COL 24 /* the option text starts in this column */

static void help_row(FILE *f, const char *left, const char *text) {
    int n = fprintf(f, "  %s", left);
    if (n + 1 > HELP_COL - 1) {
        fputc('\n', f);
        n = 0;
    }
    for (const char *p = text;;) {
        fprintf(f, "%*s", HELP_COL - n, "");
        const char *e = strchr(p, '\n');
        fprintf(f, "%.*s\n", e ? (int)(e - p) : (int)strlen(p), p);
        if (!e) break;
        p = e + 1;
        n = 0;
    }
}

void cli_help(const cli_cmd *c, FILE *f) {
    fprintf(f, "%s\n", c->usage);
    if (c->about) fprintf(f, "\n%s", c->about);
    fputs("\noptions:\n", f);
    for (int k = 0; k < c->nopts; k++) {
        const cli_opt *o = &c->opts[k];
        if (o->flags & CLI_HIDDEN) continue;
        char left[128];
        if (o->show) snprintf(left, sizeof left, "%s", o->show);
        else if (o->alias) snprintf(left, sizeof left, "%s, %s%s%s", o->alias, o->name, o->meta ? " " : "", o->meta ? o->meta : "");
        else snprintf(left, sizeof left, "%s%s%s", o->name, o->meta ? " " : "", o->meta ? o->meta : "");
        help_row(f, left, o->help ? o->help : "");
    }
    help_row(f, "-h, --help", "show this help");
    if (c->epilog) fprintf(f, "\n%s", c->epilog);
}
