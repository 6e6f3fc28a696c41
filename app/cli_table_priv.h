/* cli_table_priv.h — declarative command lines: one table per subcommand drives parsing, `--help`,
 * validation and which options take a value, as scenes/scene.c's key table does for scene keys.
 *
 * A command is a cli_cmd: its usage line, description, positional arguments and a table of
 * cli_opt rows, each naming an option, its value type, where the value goes in the command's
 * options struct (an offset), its accepted range or choices and its help text. cli_parse()
 * walks argv once:
 *   - long options as "--name VALUE" or "--name=VALUE", short ones as "-x VALUE" or "-xVALUE";
 *   - "--" ends the options, "-" is a positional argument;
 *   - "-h"/"--help" prints the generated help on stdout (exit 0);
 *   - a bad value, a missing value, an unknown option or the wrong number of positional
 *     arguments prints one line "wormcrawl CMD: NAME: what is wrong (see 'wormcrawl CMD
 *     --help')" on stderr and returns exit status 2.
 * Adding an option is adding a row: nothing else knows which options take values.
 */
#ifndef WC_APP_CLI_TABLE_H
#define WC_APP_CLI_TABLE_H

#include <stddef.h>
#include <stdio.h>

#define CLI_EXIT_OK 0
#define CLI_EXIT_RUNTIME 1
#define CLI_EXIT_USAGE 2

typedef enum {
    CLI_FLAG,   /* no value: the int field is set to 1 (0 with CLI_SET_ZERO) */
    CLI_STR,    /* const char * field, the value as given */
    CLI_INT,    /* int field in [lo, hi] */
    CLI_DOUBLE, /* finite double field in lo..hi (bounds closed unless CLI_LO_OPEN/CLI_HI_OPEN) */
    CLI_CHOICE, /* int field: the index of the value among `choices` ("a|b|c"), or values[index] */
    CLI_SIZE,   /* int[2] field: "WxH" with both in [lo, hi] */
    CLI_LIST,   /* cli_list field: (row, value) appended in command-line order (repeatable
                   options whose order matters, e.g. run's --set and --ratio) */
    CLI_CALL    /* fn(field, value, msg, msglen) parses the value into the field at `off` (which may
                   be the whole options struct, off = 0); non-zero = usage error (msg) */
} cli_type;

enum {
    CLI_NONEMPTY = 1 << 0, /* CLI_STR: "" is refused ("NAME: empty EXPECT") */
    CLI_NOT_DASH = 1 << 1, /* CLI_STR: "-" (stdout) is refused */
    CLI_LO_OPEN = 1 << 2,  /* CLI_DOUBLE: value > lo (else >= lo) */
    CLI_HI_OPEN = 1 << 3,  /* CLI_DOUBLE: value < hi (else <= hi) */
    CLI_NOCASE = 1 << 4,   /* CLI_CHOICE: case-insensitive */
    CLI_HIDDEN = 1 << 5,   /* not listed in --help (its text is shown by another row) */
    CLI_ALONE = 1 << 6,    /* CLI_FLAG: when given, the positional arguments are not required
                              (e.g. run --keys) */
    CLI_SET_ZERO = 1 << 7  /* CLI_FLAG: sets the field to 0 (e.g. --lab-frame beside --body-frame) */
};

typedef struct cli_opt cli_opt;
typedef int (*cli_fn)(void *field, const char *value, char *msg, size_t msglen);

struct cli_opt {
    const char *name;    /* "--output" (or a short "-j" when there is no long form) */
    const char *alias;   /* "-o", or NULL */
    const char *meta;    /* value placeholder in --help ("DIR"); NULL for flags */
    cli_type type;
    size_t off;          /* offset of the field in the command's options struct */
    double lo, hi;       /* range (CLI_INT, CLI_DOUBLE, CLI_SIZE) */
    unsigned flags;      /* CLI_* bits */
    const char *choices; /* CLI_CHOICE: "a|b|c" */
    const int *values;   /* CLI_CHOICE: field value per choice (NULL = the index) */
    const char *expect;  /* what the value must be, for messages ("an integer >= 2", or for
                            CLI_NONEMPTY the noun: "file name"); NULL = said by the type */
    cli_fn fn;           /* CLI_CALL */
    const char *help;    /* --help text; a '\n' continues it on the next line, indented */
    const char *show;    /* the left column of --help instead of "alias, name META" */
};

#define CLI_LIST_MAX 256
/* The repeatable options of a CLI_LIST field, in command-line order. */
typedef struct cli_list {
    int n;
    struct {
        const cli_opt *opt; /* which row (compare opt->name, or use opt->lo as a tag) */
        const char *value;
    } item[CLI_LIST_MAX];
} cli_list;

typedef struct cli_cmd {
    const char *name;        /* subcommand, for messages */
    const char *usage;       /* the "usage: ..." line(s), without the final newline */
    const char *about;       /* what it does (paragraphs), or NULL */
    const cli_opt *opts;     /* the table */
    int nopts;
    const char *epilog;      /* after the option list (exit status, ...), or NULL */
    int min_pos, max_pos;    /* positional arguments accepted (max_pos < 0: any number) */
    const char *too_few;     /* message when fewer than min_pos */
    const char *too_many;    /* message when more than max_pos ("%s" = the first extra one) */
} cli_cmd;

#define CLI_NOPTS(t) ((int)(sizeof(t) / sizeof((t)[0])))

/* The parsed command line. */
typedef struct cli_args {
    int npos;
    char **pos;              /* positional arguments (pointers into argv), in order */
    int alone;               /* a CLI_ALONE flag was given */
    const char *given[96];   /* per table row: how the user spelt it (NULL = not given) */
} cli_args;

/* Parse argv[1..argc-1] (argv[0] is the subcommand) into opts (defaults already filled in) and
 * a. Returns -1 to go on, else the exit status to return at once (0 after --help, 2 after a
 * usage error, which is already printed). a->pos is malloc'd: cli_args_free. */
int cli_parse(const cli_cmd *c, int argc, char **argv, void *opts, cli_args *a);
void cli_args_free(cli_args *a);
/* Was option `name` (its long or short name) given? Returns the spelling used, or NULL. */
const char *cli_given(const cli_cmd *c, const cli_args *a, const char *name);
/* Print the command's help: usage, about, the options from the table, the epilog. */
void cli_help(const cli_cmd *c, FILE *f);

/* Print "wormcrawl CMD: <message> (see 'wormcrawl CMD --help')" on stderr as one line and
 * return CLI_EXIT_USAGE. */
int cli_usage_error(const char *cmd, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* Numbers in option values: wc_parse_int / wc_parse_double (base/base.h). */

/* Row builders: CLI_OPT(kind-specific) rows read better with designated initialisers, e.g.
 *   {"--frames", NULL, "N", CLI_INT, offsetof(opts, frames), 2, INT_MAX, .help = "..."} */
#define CLI_AT(type, member) offsetof(type, member)

#endif
