/* opts.h: the command line of a verb as one table.
 *
 * Each verb describes what it accepts once: its positional argument and a table of options
 * (name, kind of value, range, where the value goes, help text).  The parser, the range checks
 * and the --help text are all made from that table, so a verb's help cannot disagree with what
 * it accepts.  Every refusal is one line naming the option, and exit 2:
 *   bhlsim run: --step: must be a number in [1e-05, 0.01] (is "abc")
 */
#ifndef BHL_APP_OPTS_H
#define BHL_APP_OPTS_H

#include <stdio.h>

/* what an option's value is, and where it goes (dst) */
typedef enum app_opt_kind {
    APP_FLAG,     /* no value: *(int *)dst = 1 */
    APP_FLAG_OFF, /* no value: *(int *)dst = 0 (--no-plots) */
    APP_INT,      /* a whole number in [lo, hi]: int */
    APP_NUM,      /* a finite number in [lo, hi], stored times scale: double */
    APP_STR,      /* any text: const char * */
    APP_PATH,     /* a file or directory (its user checks it: common/out.c): const char * */
    APP_CHOICE,   /* one of the names in choices ("none|msaa|ssaa"): its index, int */
    APP_ADDR,     /* a numeric IPv4 or IPv6 address: const char * */
    APP_HOSTPORT, /* HOST:PORT, a numeric host (an IPv6 one in brackets): app_hostport */
} app_opt_kind;

/* flags of an option */
enum {
    APP_REQUIRED = 1u, /* the verb cannot run without it (shown without brackets) */
    APP_DEFAULT = 2u,  /* the help shows the value dst holds before parsing as the default */
    APP_UNLISTED = 4u, /* not in the usage line's brackets (it is in the verb's args text) */
};

typedef struct app_hostport {
    char host[256];
    int port;
} app_hostport;

typedef struct app_opt {
    const char *name; /* "--out" */
    app_opt_kind kind;
    void *dst;
    const char *meta;      /* the value in the help ("DIR"); NULL for a flag */
    const char *help;      /* what it is for; the range, the choices and the default are added */
    double lo, hi;         /* APP_INT, APP_NUM: the accepted range, as typed */
    double scale;          /* APP_NUM: the value stored is the typed one times this (0: 1) */
    const char *choices;   /* APP_CHOICE: "a|b|c" */
    const char **then;     /* a second value, a path, right after the first (--checkpoint-at T
                            * FILE); NULL: none */
    const char *then_meta; /* its name in the help ("FILE") */
    unsigned flags;        /* APP_REQUIRED, APP_DEFAULT, APP_UNLISTED */
} app_opt;

typedef struct app_cli {
    const char *verb;  /* "run" */
    const char *args;  /* the positional part of the usage line ("SCENARIO"); NULL: none */
    const char *noun;  /* what one positional argument is ("scenario") */
    const char **arg;  /* where the positional argument goes; NULL: the verb takes none */
    int arg_required;  /* 1: the help on stderr (exit 2) without it */
    const char *about; /* what the verb does: lines of at most 92 columns, after the usage */
    const char *notes; /* after the options (exit codes) */
    const app_opt *opts;
    int n_opts;
    FILE *out, *err; /* the help (--help), the messages; NULL: stdout, stderr */
} app_cli;

/* take argv[1..argc-1] as the table says.  1: every argument taken, the verb runs; 0: the verb
 * returns *exit_code at once (0 after --help or -h anywhere printed the help on out; 2 after
 * one line on err naming the option, or the help on err when a required argument is missing) */
int app_parse(const app_cli *c, int argc, char **argv, int *exit_code);

/* the help the table makes: usage line, about, one entry per option (with its range, choices
 * and default), notes */
void app_help(const app_cli *c, FILE *f);

/* one entry of a table: name, kind, destination, value name, help, then any of the other
 * fields by name (.lo = 1, .hi = 2, .flags = APP_DEFAULT) */
#define APP_OPT(name_, kind_, dst_, meta_, help_, ...)                                             \
    {                                                                                              \
        .name = (name_), .kind = (kind_), .dst = (dst_), .meta = (meta_), .help = (help_),         \
        __VA_ARGS__                                                                                \
    }

/* a table and the number of its entries, in an app_cli initializer */
#define APP_OPTS(table) .opts = (table), .n_opts = (int)(sizeof(table) / sizeof((table)[0]))

#endif
