/* test_opts.c: the table-driven option parser (src/app/opts.c): every kind of value, the
 * ranges at and beyond their ends, the one-line refusals, --help made from the same table
 * (every option, its range and default, whatever was parsed before), and, through the
 * bhlsim binary, that the help's ranges of the options that mirror a scenario key are the
 * scenario format's (bhl_scenario_load accepts their ends and refuses beyond). */
#include "check.h"

#include "app/opts.h"
#include "bhl/scenario.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* ---------------------------------------------------------------- a verb of every kind */

typedef struct vals {
    const char *arg, *path, *str, *addr, *then;
    int flag, on, n, mode;
    double x, us;
    app_hostport hp;
} vals;

static vals v;
static FILE *out_f, *err_f;
static char out_text[16384], err_text[4096];

static void vals_default(void)
{
    memset(&v, 0, sizeof v);
    v.on = 1;
    v.n = 7;
    v.x = 0.5;
    v.us = 2e-6;
    v.addr = "127.0.0.1";
}

static const app_opt OPTS[] = {
    APP_OPT("--flag", APP_FLAG, &v.flag, NULL, "a flag"),
    APP_OPT("--no-on", APP_FLAG_OFF, &v.on, NULL, "switch it off"),
    APP_OPT("--n", APP_INT, &v.n, "N", "a whole number", .lo = -3, .hi = 99, .flags = APP_DEFAULT),
    APP_OPT("--x", APP_NUM, &v.x, "X", "a number", .lo = 1e-5, .hi = 0.75, .flags = APP_DEFAULT),
    APP_OPT("--us", APP_NUM, &v.us, "US", "microseconds, kept in seconds", .lo = 0, .hi = 900,
            .scale = 1e-6, .flags = APP_DEFAULT),
    APP_OPT("--path", APP_PATH, &v.path, "FILE", "a file"),
    APP_OPT("--str", APP_STR, &v.str, "TEXT", "some text"),
    APP_OPT("--mode", APP_CHOICE, &v.mode, "MODE", "a mode", .choices = "none|msaa|ssaa",
            .flags = APP_DEFAULT),
    APP_OPT("--addr", APP_ADDR, &v.addr, "ADDR", "an address", .flags = APP_DEFAULT),
    APP_OPT("--to", APP_HOSTPORT, &v.hp, "HOST:PORT", "a server"),
    APP_OPT("--at", APP_NUM, &v.x, "T", "a time and a file", .lo = 0, .hi = 86400, .then = &v.then,
            .then_meta = "FILE"),
};

/* parse a NULL-terminated list after the verb; the return of app_parse, the code in *code */
static int parse_with(const app_cli *c, int *code, ...)
{
    char *argv[32];
    int argc = 0;
    argv[argc++] = (char *)c->verb;
    va_list ap;
    va_start(ap, code);
    for (char *a; (a = va_arg(ap, char *)) && argc < 31;) argv[argc++] = a;
    va_end(ap);
    argv[argc] = NULL;
    rewind(out_f);
    rewind(err_f);
    if (ftruncate(fileno(out_f), 0) || ftruncate(fileno(err_f), 0)) return -1;
    int rc = app_parse(c, argc, argv, code);
    fflush(out_f);
    fflush(err_f);
    rewind(out_f);
    rewind(err_f);
    size_t n = fread(out_text, 1, sizeof out_text - 1, out_f);
    out_text[n] = '\0';
    n = fread(err_text, 1, sizeof err_text - 1, err_f);
    err_text[n] = '\0';
    return rc;
}

static app_cli test_cli(void)
{
    app_cli c = {.verb = "try",
                 .args = "ARG",
                 .noun = "thing",
                 .arg = &v.arg,
                 .arg_required = 1,
                 .about = "About it.\n",
                 .notes = "Notes.\n",
                 APP_OPTS(OPTS)};
    c.out = out_f;
    c.err = err_f;
    return c;
}

#define PARSE(...) parse_with(&cli, &code, __VA_ARGS__, (char *)NULL)

/* refused with exactly this one line and exit 2 */
#define REFUSED(line, ...)                                                                         \
    do {                                                                                           \
        vals_default();                                                                            \
        CHECK(PARSE(__VA_ARGS__) == 0);                                                            \
        CHECK(code == 2);                                                                          \
        CHECK_STREQ(err_text, line "\n");                                                          \
    } while (0)

static void test_values(void)
{
    app_cli cli = test_cli();
    int code;
    vals_default();
    CHECK(PARSE("a.json") == 1 && code == 0);
    CHECK_STREQ(v.arg, "a.json");
    CHECK(v.flag == 0 && v.on == 1 && v.n == 7 && v.x == 0.5 && v.mode == 0);
    vals_default();
    CHECK(PARSE("--flag", "--no-on", "--n", "-3", "a.json", "--x", "0.75", "--us", "250", "--path",
                "-", "--str", "", "--mode", "ssaa", "--addr", "::1", "--to",
                "[fe80::1]:7770") == 1);
    CHECK(code == 0);
    CHECK(v.flag == 1 && v.on == 0 && v.n == -3 && v.x == 0.75 && v.mode == 2);
    CHECK(v.us == 250 * 1e-6);
    CHECK_STREQ(v.path, "-");
    CHECK_STREQ(v.str, "");
    CHECK_STREQ(v.addr, "::1");
    CHECK_STREQ(v.hp.host, "fe80::1");
    CHECK(v.hp.port == 7770);
    /* the last of a repeated option counts; a value may begin with '-' */
    vals_default();
    CHECK(PARSE("a", "--n", "5", "--n", "99", "--path", "--flag") == 1);
    CHECK(v.n == 99 && v.flag == 0);
    CHECK_STREQ(v.path, "--flag");
    /* a second value */
    vals_default();
    CHECK(PARSE("a", "--at", "86400", "ck.bhl") == 1);
    CHECK(v.x == 86400);
    CHECK_STREQ(v.then, "ck.bhl");
    vals_default();
    CHECK(PARSE("a", "--to", "10.0.0.2:1") == 1);
    CHECK_STREQ(v.hp.host, "10.0.0.2");
    CHECK(v.hp.port == 1);
}

static void test_refusals(void)
{
    app_cli cli = test_cli();
    int code;
    /* ranges: the ends are in, beyond them is out, as are non-numbers */
    REFUSED("bhlsim try: --x: must be a number in [1e-05, 0.75] (is \"abc\")", "--x", "abc");
    REFUSED("bhlsim try: --x: must be a number in [1e-05, 0.75] (is \"0.7500001\")", "--x",
            "0.7500001");
    REFUSED("bhlsim try: --x: must be a number in [1e-05, 0.75] (is \"9e-6\")", "--x", "9e-6");
    REFUSED("bhlsim try: --x: must be a number in [1e-05, 0.75] (is \"nan\")", "--x", "nan");
    REFUSED("bhlsim try: --x: must be a number in [1e-05, 0.75] (is \"inf\")", "--x", "inf");
    REFUSED("bhlsim try: --x: must be a number in [1e-05, 0.75] (is \"0.5s\")", "--x", "0.5s");
    REFUSED("bhlsim try: --x: must be a number in [1e-05, 0.75] (is \"\")", "--x", "");
    REFUSED("bhlsim try: --n: must be a whole number in [-3, 99] (is \"1.5\")", "--n", "1.5");
    REFUSED("bhlsim try: --n: must be a whole number in [-3, 99] (is \"100\")", "--n", "100");
    REFUSED("bhlsim try: --n: must be a whole number in [-3, 99] (is \"-4\")", "--n", "-4");
    REFUSED("bhlsim try: --n: must be a whole number in [-3, 99] (is \"1e300\")", "--n", "1e300");
    REFUSED("bhlsim try: --us: must be a number in [0, 900] (is \"901\")", "--us", "901");
    REFUSED("bhlsim try: --mode: must be none, msaa or ssaa (is \"MSAA\")", "--mode", "MSAA");
    REFUSED("bhlsim try: --addr: must be a numeric IPv4 or IPv6 address (is \"localhost\")",
            "--addr", "localhost");
    REFUSED("bhlsim try: --to: must be HOST:PORT with a numeric host (e.g. 127.0.0.1:7770; is "
            "\"7770\")",
            "--to", "7770");
    REFUSED("bhlsim try: --to: port must be 1..65535 (is \"0\")", "--to", "127.0.0.1:0");
    REFUSED("bhlsim try: --to: port must be 1..65535 (is \"65536\")", "--to", "127.0.0.1:65536");
    REFUSED("bhlsim try: --to: port must be 1..65535 (is \"1.5\")", "--to", "127.0.0.1:1.5");
    /* missing values, unknown options, a second argument */
    REFUSED("bhlsim try: --x needs a value (X)", "a", "--x");
    REFUSED("bhlsim try: --at needs two values (T FILE)", "a", "--at", "5");
    REFUSED("bhlsim try: unknown option \"--bogus\" (bhlsim try --help)", "a", "--bogus");
    REFUSED("bhlsim try: unknown option \"-x\" (bhlsim try --help)", "-x");
    REFUSED("bhlsim try: one thing at a time (also got \"b\")", "a", "b");
    /* the first refusal stops the parse: nothing after it is taken */
    vals_default();
    CHECK(PARSE("--n", "200", "--flag") == 0);
    CHECK(v.flag == 0);
}

static void test_required(void)
{
    int code;
    /* without the positional argument: the help on the error stream, exit 2 */
    app_cli cli = test_cli();
    vals_default();
    CHECK(PARSE("--flag") == 0);
    CHECK(code == 2);
    CHECK(strstr(err_text, "usage: bhlsim try ARG") == err_text);
    CHECK(out_text[0] == '\0');
    /* a required option; a verb without positional arguments */
    app_opt req[] = {
        APP_OPT("--to", APP_HOSTPORT, &v.hp, "HOST:PORT", "a server", .flags = APP_REQUIRED),
        APP_OPT("--q", APP_FLAG, &v.flag, NULL, "quiet"),
    };
    app_cli c2 = {.verb = "net", APP_OPTS(req)};
    c2.out = out_f;
    c2.err = err_f;
    CHECK(parse_with(&c2, &code, "--q", (char *)NULL) == 0 && code == 2);
    CHECK(strstr(err_text, "usage: bhlsim net --to HOST:PORT [--q]\n") == err_text);
    CHECK(parse_with(&c2, &code, "--to", "127.0.0.1:9", (char *)NULL) == 1 && code == 0);
    CHECK(parse_with(&c2, &code, "--to", "127.0.0.1:9", "x", (char *)NULL) == 0 && code == 2);
    CHECK_STREQ(err_text, "bhlsim net: unknown argument \"x\" (bhlsim net --help)\n");
}

/* "[lo .. hi" for an option of the help text: 0 with the two numbers, or -1 */
static int help_range(const char *help, const char *opt, double *lo, double *hi)
{
    char key[64];
    snprintf(key, sizeof key, "\n  %s ", opt);
    const char *p = strstr(help, key);
    if (!p) return -1;
    const char *end = strstr(p + 1, "\n  -");
    const char *r = strstr(p, " [");
    while (r && (!end || r < end)) {
        if (sscanf(r, " [%lf .. %lf", lo, hi) == 2) return 0;
        r = strstr(r + 1, " [");
    }
    return -1;
}

static void test_help(void)
{
    app_cli cli = test_cli();
    int code;
    /* --help anywhere, even after values: the defaults are the table's, not the values */
    vals_default();
    CHECK(PARSE("a", "--n", "42", "--help", "--bogus") == 0);
    CHECK(code == 0);
    CHECK(err_text[0] == '\0');
    CHECK(v.n == 7);
    CHECK(strstr(out_text, "usage: bhlsim try ARG [--flag] [--no-on] [--n N]") == out_text);
    CHECK(strstr(out_text, "\nAbout it.\n") != NULL);
    CHECK(strstr(out_text, "\nNotes.\n") != NULL);
    CHECK(strstr(out_text, "[--at T FILE]") != NULL);
    CHECK(strstr(out_text, "a whole number [-3 .. 99, default 7]") != NULL);
    CHECK(strstr(out_text, "microseconds, kept in seconds [0 .. 900, default 2]") != NULL);
    CHECK(strstr(out_text, "a mode [none, msaa or ssaa, default none]") != NULL);
    CHECK(strstr(out_text, "an address [default 127.0.0.1]") != NULL);
    CHECK(strstr(out_text, "\n  -h, --help ") != NULL);
    /* every option of the table is in it; every range in it is the one the parser keeps */
    for (int k = 0; k < cli.n_opts; k++) {
        const app_opt *o = &cli.opts[k];
        char key[64];
        snprintf(key, sizeof key, "\n  %s", o->name);
        CHECK(strstr(out_text, key) != NULL);
        if (o->kind != APP_NUM && o->kind != APP_INT) continue;
        double lo, hi;
        CHECK(help_range(out_text, o->name, &lo, &hi) == 0);
        CHECK(lo == o->lo && hi == o->hi);
    }
    /* no line longer than the help's width */
    for (const char *p = out_text; *p;) {
        size_t len = strcspn(p, "\n");
        CHECK(len <= 92);
        p += len + (p[len] == '\n');
    }
    /* -h too */
    vals_default();
    CHECK(PARSE("-h") == 0 && code == 0);
    CHECK(strstr(out_text, "usage: bhlsim try") == out_text);
}

/* ---------------------------------------------------------------- the verbs' tables */

static char help_buf[65536];

/* BHLSIM VERB --help into help_buf: 0, or -1 */
static int verb_help(const char *bhlsim, const char *verb)
{
    char cmd[4200];
    snprintf(cmd, sizeof cmd, "'%s' %s --help", bhlsim, verb);
    FILE *p = popen(cmd, "r");
    if (!p) return -1;
    size_t n = fread(help_buf, 1, sizeof help_buf - 1, p);
    help_buf[n] = '\0';
    return pclose(p) == 0 ? 0 : -1;
}

/* the verification scenario with `from` replaced by `to`, loaded: 1 accepted, 0 refused */
static int scenario_accepts(const char *from, const char *to)
{
    char src[4096], dst[4096];
    snprintf(src, sizeof src, "%s/scenarios/verification.json", BHL_SOURCE_DIR);
    snprintf(dst, sizeof dst, "%s/scenarios/.test-opts-%ld.json", BHL_SOURCE_DIR, (long)getpid());
    FILE *f = fopen(src, "rb");
    if (!f) return -1;
    static char text[1 << 16];
    size_t n = fread(text, 1, sizeof text - 1, f);
    fclose(f);
    text[n] = '\0';
    char *at = strstr(text, from);
    if (!at) return -1;
    FILE *o = fopen(dst, "wb");
    if (!o) return -1;
    fwrite(text, 1, (size_t)(at - text), o);
    fputs(to, o);
    fputs(at + strlen(from), o);
    fclose(o);
    char err[BHL_ERRLEN];
    bhl_scenario *s = bhl_scenario_load(dst, err, sizeof err);
    remove(dst);
    bhl_scenario_free(s);
    return s != NULL;
}

/* a key of the scenario format takes the CLI option's range: its ends in, beyond out */
static void same_range(const char *bhlsim, const char *verb, const char *opt, const char *from,
                       const char *key_fmt, int check_lo, int whole)
{
    double lo, hi;
    CHECK(verb_help(bhlsim, verb) == 0);
    if (help_range(help_buf, opt, &lo, &hi) != 0) {
        CHECK(!"the help gives no range");
        fprintf(stderr, "  (bhlsim %s %s)\n", verb, opt);
        return;
    }
    double step = whole ? 1 : hi * 1e-6;
    double ins[2] = {lo, hi}, outs[2] = {lo - (whole ? 1 : lo * 1e-3 + 1e-12), hi + step};
    for (int k = 0; k < 2; k++) {
        if (k == 0 && !check_lo) continue;
        char to[128];
        snprintf(to, sizeof to, key_fmt, ins[k]);
        int in = scenario_accepts(from, to);
        snprintf(to, sizeof to, key_fmt, outs[k]);
        int out = scenario_accepts(from, to);
        if (in != 1 || out != 0)
            fprintf(stderr, "  bhlsim %s %s (%g .. %g): the scenario's %s: %g %s, %g %s\n", verb,
                    opt, lo, hi, from, ins[k], in ? "accepted" : "refused", outs[k],
                    out ? "accepted" : "refused");
        CHECK(in == 1);
        CHECK(out == 0);
    }
}

static void test_verb_ranges(const char *bhlsim)
{
    same_range(bhlsim, "render", "--width", "\"width\": 1280", "\"width\": %.0f", 1, 1);
    same_range(bhlsim, "render", "--height", "\"height\": 720", "\"height\": %.0f", 1, 1);
    same_range(bhlsim, "render", "--fps", "\"fps\": 30", "\"fps\": %.17g", 1, 0);
    same_range(bhlsim, "run", "--step", "\"step_s\": 0.001", "\"step_s\": %.17g", 1, 0);
    same_range(bhlsim, "serve", "--payload", "\"payload_kg\": 0", "\"payload_kg\": %.17g", 1, 0);
    /* the longest scenario, the latest checkpoint time and the longest drive */
    same_range(bhlsim, "run", "--checkpoint-at", "\"duration_s\": 10,", "\"duration_s\": %.17g,", 0,
               0);
    same_range(bhlsim, "drive", "--duration", "\"duration_s\": 10,", "\"duration_s\": %.17g,", 0,
               0);
    /* every verb's help is made by the parser: its usage line and its -h entry */
    const char *verbs[] = {"run",    "check", "render",   "serve",
                           "replay", "drive", "joystick", "keygen"};
    for (size_t i = 0; i < sizeof verbs / sizeof verbs[0]; i++) {
        CHECK(verb_help(bhlsim, verbs[i]) == 0);
        char want[64];
        snprintf(want, sizeof want, "usage: bhlsim %s", verbs[i]);
        CHECK(strstr(help_buf, want) == help_buf);
        CHECK(strstr(help_buf, "\n  -h, --help ") != NULL);
    }
}

int main(int argc, char **argv)
{
    out_f = tmpfile();
    err_f = tmpfile();
    if (!out_f || !err_f) return 1;
    test_values();
    test_refusals();
    test_required();
    test_help();
    if (argc > 1) test_verb_ranges(argv[1]);
    fclose(out_f);
    fclose(err_f);
    return CHECK_DONE();
}
