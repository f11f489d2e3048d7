/* opts.c: a verb's command line from its table (opts.h): parsing, range checks, --help */
#include "app/opts.h"

#include "common/bhl_assert.h"

#include <arpa/inet.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* the help's width, columns */
#define HELP_WIDTH 92
/* the column the options' descriptions start in (a longer option starts its own line) */
#define HELP_COLUMN 22

static FILE *err_of(const app_cli *c)
{
    return c->err ? c->err : stderr;
}

static int is_help(const char *a)
{
    return strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0;
}

/* an argument that names an option: "-x..." ("-" alone is a file name) */
static int is_option(const char *a)
{
    return a[0] == '-' && a[1] != '\0';
}

static const app_opt *find(const app_cli *c, const char *name)
{
    for (int i = 0; i < c->n_opts; i++)
        if (strcmp(c->opts[i].name, name) == 0) return &c->opts[i];
    return NULL;
}

/* ---------------------------------------------------------------- values */

/* a finite number, the whole text: 0, or -1 */
static int number(const char *s, double *v)
{
    char *end;
    errno = 0;
    *v = strtod(s, &end);
    return end == s || *end || errno || !isfinite(*v) ? -1 : 0;
}

/* the k-th name of choices "a|b|c" (k from 0) into out; 0, or -1 past the last */
static int choice_name(const char *choices, int k, char *out, size_t n)
{
    const char *p = choices;
    for (int j = 0; j < k; j++) {
        p = strchr(p, '|');
        if (!p) return -1;
        p++;
    }
    snprintf(out, n, "%.*s", (int)strcspn(p, "|"), p);
    return 0;
}

/* the index of s among choices, or -1 */
static int choice_index(const char *choices, const char *s)
{
    char name[64];
    for (int k = 0; choice_name(choices, k, name, sizeof name) == 0; k++)
        if (strcmp(name, s) == 0) return k;
    return -1;
}

/* "a, b or c" of "a|b|c" */
static void choice_list(const char *choices, char *out, size_t n)
{
    char name[64];
    int count = 0;
    while (choice_name(choices, count, name, sizeof name) == 0) count++;
    size_t used = 0;
    out[0] = '\0';
    for (int k = 0; k < count && used < n; k++) {
        choice_name(choices, k, name, sizeof name);
        const char *sep = k == 0 ? "" : k == count - 1 ? " or " : ", ";
        used += (size_t)snprintf(out + used, n - used, "%s%s", sep, name);
    }
}

/* HOST:PORT, HOST numeric (IPv4, or [IPv6]) */
static int hostport(const app_cli *c, const app_opt *o, const char *s, app_hostport *hp)
{
    FILE *e = err_of(c);
    const char *colon = strrchr(s, ':');
    if (!colon || colon == s) {
        fprintf(e,
                "bhlsim %s: %s: must be HOST:PORT with a numeric host (e.g. 127.0.0.1:7770; is "
                "\"%s\")\n",
                c->verb, o->name, s);
        return -1;
    }
    const char *h = s;
    size_t hl = (size_t)(colon - s);
    if (h[0] == '[' && hl >= 2 && h[hl - 1] == ']') h++, hl -= 2;
    if (hl + 1 > sizeof hp->host) {
        fprintf(e, "bhlsim %s: %s: host too long\n", c->verb, o->name);
        return -1;
    }
    double p;
    if (number(colon + 1, &p) || p != floor(p) || p < 1 || p > 65535) {
        fprintf(e, "bhlsim %s: %s: port must be 1..65535 (is \"%s\")\n", c->verb, o->name,
                colon + 1);
        return -1;
    }
    memcpy(hp->host, h, hl);
    hp->host[hl] = '\0';
    hp->port = (int)p;
    return 0;
}

/* the value s of option o into its destination: 0, or -1 with the one line printed */
static int take(const app_cli *c, const app_opt *o, const char *s)
{
    FILE *e = err_of(c);
    double v;
    unsigned char addr[16];
    switch (o->kind) {
    case APP_INT:
        if (number(s, &v) || v != floor(v) || v < o->lo || v > o->hi) {
            fprintf(e, "bhlsim %s: %s: must be a whole number in [%g, %g] (is \"%s\")\n", c->verb,
                    o->name, o->lo, o->hi, s);
            return -1;
        }
        *(int *)o->dst = (int)v;
        return 0;
    case APP_NUM:
        if (number(s, &v) || v < o->lo || v > o->hi) {
            fprintf(e, "bhlsim %s: %s: must be a number in [%g, %g] (is \"%s\")\n", c->verb,
                    o->name, o->lo, o->hi, s);
            return -1;
        }
        *(double *)o->dst = o->scale != 0 ? v * o->scale : v;
        return 0;
    case APP_CHOICE: {
        int k = choice_index(o->choices, s);
        if (k < 0) {
            char list[256];
            choice_list(o->choices, list, sizeof list);
            fprintf(e, "bhlsim %s: %s: must be %s (is \"%s\")\n", c->verb, o->name, list, s);
            return -1;
        }
        *(int *)o->dst = k;
        return 0;
    }
    case APP_ADDR:
        if (inet_pton(AF_INET, s, addr) != 1 && inet_pton(AF_INET6, s, addr) != 1) {
            fprintf(e, "bhlsim %s: %s: must be a numeric IPv4 or IPv6 address (is \"%s\")\n",
                    c->verb, o->name, s);
            return -1;
        }
        *(const char **)o->dst = s;
        return 0;
    case APP_HOSTPORT:
        return hostport(c, o, s, o->dst);
    case APP_STR:
    case APP_PATH:
        *(const char **)o->dst = s;
        return 0;
    case APP_FLAG:
    case APP_FLAG_OFF:
        break;
    }
    return -1;
}

/* ---------------------------------------------------------------- parsing */

/* the table is one the parser can follow: every option named "-...", with a destination, a
 * value name when it takes a value, a range for numbers, choices for a choice, a positional
 * argument only with its noun (the assert tier: a wrong table is the verb's bug) */
static int table_ok(const app_cli *c)
{
    if (c->n_opts < 0 || (c->n_opts > 0 && !c->opts) || (c->arg && !c->noun)) return 0;
    for (int k = 0; k < c->n_opts; k++) {
        const app_opt *o = &c->opts[k];
        int flag = o->kind == APP_FLAG || o->kind == APP_FLAG_OFF;
        if (!o->name || o->name[0] != '-' || !o->dst || (!flag && !o->meta)) return 0;
        if ((o->kind == APP_INT || o->kind == APP_NUM) && !(o->lo <= o->hi)) return 0;
        if (o->kind == APP_CHOICE && !o->choices) return 0;
        if (o->then && !o->then_meta) return 0;
    }
    return 1;
}

/* option o at argv[*i]: its value(s) taken, *i on the last one; 0, or -1 with the line printed */
static int option(const app_cli *c, const app_opt *o, int argc, char **argv, int *i)
{
    if (o->kind == APP_FLAG || o->kind == APP_FLAG_OFF) {
        *(int *)o->dst = o->kind == APP_FLAG;
        return 0;
    }
    int need = o->then ? 2 : 1;
    if (*i + need >= argc) {
        if (o->then)
            fprintf(err_of(c), "bhlsim %s: %s needs two values (%s %s)\n", c->verb, o->name,
                    o->meta, o->then_meta);
        else
            fprintf(err_of(c), "bhlsim %s: %s needs a value (%s)\n", c->verb, o->name, o->meta);
        return -1;
    }
    if (take(c, o, argv[++*i])) return -1;
    if (o->then) *o->then = argv[++*i];
    return 0;
}

int app_parse(const app_cli *c, int argc, char **argv, int *exit_code)
{
    BHL_ASSERT(c && c->verb && argv && exit_code && table_ok(c));
    FILE *e = err_of(c);
    *exit_code = 2;
    /* --help anywhere: the help (the defaults as the table's destinations hold them now) */
    for (int i = 1; i < argc; i++)
        if (is_help(argv[i])) {
            app_help(c, c->out ? c->out : stdout);
            *exit_code = 0;
            return 0;
        }
    unsigned char seen[c->n_opts + 1];
    memset(seen, 0, sizeof seen);
    int have_arg = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const app_opt *o = is_option(a) ? find(c, a) : NULL;
        if (o) {
            if (option(c, o, argc, argv, &i)) return 0;
            seen[o - c->opts] = 1;
        } else if (is_option(a)) {
            fprintf(e, "bhlsim %s: unknown option \"%s\" (bhlsim %s --help)\n", c->verb, a,
                    c->verb);
            return 0;
        } else if (!c->arg) {
            fprintf(e, "bhlsim %s: unknown argument \"%s\" (bhlsim %s --help)\n", c->verb, a,
                    c->verb);
            return 0;
        } else if (have_arg) {
            fprintf(e, "bhlsim %s: one %s at a time (also got \"%s\")\n", c->verb, c->noun, a);
            return 0;
        } else {
            *c->arg = a;
            have_arg = 1;
        }
    }
    /* what the verb cannot run without: the help says what it needs */
    int missing = c->arg && c->arg_required && !have_arg;
    for (int k = 0; k < c->n_opts; k++)
        if ((c->opts[k].flags & APP_REQUIRED) && !seen[k]) missing = 1;
    if (missing) {
        app_help(c, e);
        return 0;
    }
    *exit_code = 0;
    return 1;
}

/* ---------------------------------------------------------------- help */

/* text from column *col on, words wrapped at HELP_WIDTH, continued at column indent; '\n'
 * breaks the line */
static void wrap(FILE *f, const char *text, int *col, int indent)
{
    const char *p = text;
    while (*p) {
        if (*p == '\n') {
            fprintf(f, "\n%*s", indent, "");
            *col = indent;
            p++;
            continue;
        }
        size_t word = strcspn(p, " \n");
        int at_start = *col <= indent;
        if (!at_start && *col + 1 + (int)word > HELP_WIDTH) {
            fprintf(f, "\n%*s", indent, "");
            *col = indent;
            at_start = 1;
        }
        if (!at_start) {
            fputc(' ', f);
            (*col)++;
        }
        fwrite(p, 1, word, f);
        *col += (int)word;
        p += word;
        while (*p == ' ') p++;
    }
}

/* "--name META [META2]" of an option */
static void signature(const app_opt *o, char *out, size_t n)
{
    if (o->then)
        snprintf(out, n, "%s %s %s", o->name, o->meta, o->then_meta);
    else if (o->meta)
        snprintf(out, n, "%s %s", o->name, o->meta);
    else
        snprintf(out, n, "%s", o->name);
}

/* what the table adds to an option's help: " [range, default]" */
static void extras(const app_opt *o, char *out, size_t n)
{
    char range[300] = "", def[300] = "";
    if (o->kind == APP_INT || o->kind == APP_NUM)
        snprintf(range, sizeof range, "%g .. %g", o->lo, o->hi);
    else if (o->kind == APP_CHOICE)
        choice_list(o->choices, range, sizeof range);
    if (o->flags & APP_DEFAULT) {
        const char *s;
        switch (o->kind) {
        case APP_INT:
            snprintf(def, sizeof def, "default %d", *(const int *)o->dst);
            break;
        case APP_NUM:
            snprintf(def, sizeof def, "default %g",
                     *(const double *)o->dst / (o->scale != 0 ? o->scale : 1));
            break;
        case APP_CHOICE: {
            char name[64];
            if (choice_name(o->choices, *(const int *)o->dst, name, sizeof name) == 0)
                snprintf(def, sizeof def, "default %s", name);
            break;
        }
        case APP_STR:
        case APP_PATH:
        case APP_ADDR:
            s = *(const char *const *)o->dst;
            if (s) snprintf(def, sizeof def, "default %s", s);
            break;
        default:
            break;
        }
    }
    if (range[0] && def[0])
        snprintf(out, n, " [%s, %s]", range, def);
    else if (range[0] || def[0])
        snprintf(out, n, " [%s]", range[0] ? range : def);
    else
        out[0] = '\0';
}

static void usage_line(const app_cli *c, FILE *f)
{
    char lead[128], item[300];
    snprintf(lead, sizeof lead, "usage: bhlsim %s", c->verb);
    int indent = (int)strlen(lead) + 1, col = 0;
    fputs(lead, f);
    col = indent - 1;
    if (c->args) {
        fprintf(f, " %s", c->args);
        col += 1 + (int)strlen(c->args);
    }
    for (int k = 0; k < c->n_opts; k++) {
        const app_opt *o = &c->opts[k];
        if (o->flags & APP_UNLISTED) continue;
        char sig[200];
        signature(o, sig, sizeof sig);
        snprintf(item, sizeof item, (o->flags & APP_REQUIRED) ? "%s" : "[%s]", sig);
        int len = (int)strlen(item);
        if (col + 1 + len > HELP_WIDTH) {
            fprintf(f, "\n%*s", indent - 1, "");
            col = indent - 1;
        }
        fprintf(f, " %s", item);
        col += 1 + len;
    }
    fputc('\n', f);
}

void app_help(const app_cli *c, FILE *f)
{
    usage_line(c, f);
    if (c->about) fprintf(f, "\n%s", c->about);
    fputc('\n', f);
    for (int k = 0; k <= c->n_opts; k++) {
        /* every option of the table, then the help itself */
        app_opt help = APP_OPT("-h, --help", APP_FLAG, NULL, NULL, "this text");
        const app_opt *o = k < c->n_opts ? &c->opts[k] : &help;
        char sig[200], more[700], text[1200];
        signature(o, sig, sizeof sig);
        extras(o, more, sizeof more);
        snprintf(text, sizeof text, "%s%s", o->help ? o->help : "", more);
        int col = fprintf(f, "  %s", sig);
        if (col + 2 > HELP_COLUMN) {
            fprintf(f, "\n%*s", HELP_COLUMN, "");
        } else {
            fprintf(f, "%*s", HELP_COLUMN - col, "");
        }
        col = HELP_COLUMN;
        wrap(f, text, &col, HELP_COLUMN);
        fputc('\n', f);
    }
    if (c->notes) fprintf(f, "\n%s", c->notes);
}
