/* test_bad_machine.c: malformed machine descriptions are rejected with their exact message.
 * The cases live in tests/data/bad/machine_cases.tsv: each edits the bundled machine file once;
 * a few whole files (empty, not an object, truncated) are checked here too. */
#include "bhl/model.h"
#include "check.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define SRC BHL_SOURCE_DIR
#define GOOD SRC "/assets/machines/hmk102b.json"
#define OUTDIR "bad-machine"

static char *slurp(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *b = malloc((size_t)n + 1);
    if (b && fread(b, 1, (size_t)n, f) != (size_t)n) n = 0;
    fclose(f);
    if (b) b[n] = '\0';
    if (len) *len = (size_t)n;
    return b;
}

static void unescape(char *s)
{
    char *o = s;
    for (; *s; s++) {
        if (s[0] == '\\' && s[1] == 'n') {
            *o++ = '\n';
            s++;
        } else {
            *o++ = *s;
        }
    }
    *o = '\0';
}

/* expected message with {FILE}, {LINE}, {COL} filled in */
static void expand(const char *tmpl, const char *file, int line, int col, char *out, size_t n)
{
    size_t k = 0;
    for (const char *p = tmpl; *p && k + 1 < n;) {
        char num[32];
        const char *sub = NULL;
        size_t skip = 0;
        if (!strncmp(p, "{FILE}", 6)) sub = file, skip = 6;
        else if (!strncmp(p, "{LINE}", 6)) snprintf(num, sizeof num, "%d", line), sub = num, skip = 6;
        else if (!strncmp(p, "{COL}", 5)) snprintf(num, sizeof num, "%d", col), sub = num, skip = 5;
        if (sub) {
            k += (size_t)snprintf(out + k, n - k, "%s", sub);
            p += skip;
        } else {
            out[k++] = *p++;
        }
    }
    out[k < n ? k : n - 1] = '\0';
}

static void position(const char *text, size_t off, int *line, int *col)
{
    *line = 1, *col = 1;
    for (size_t i = 0; i < off; i++) {
        if (text[i] == '\n') (*line)++, *col = 1;
        else (*col)++;
    }
}

static void write_file(const char *path, const char *data, size_t n)
{
    FILE *f = fopen(path, "wb");
    if (!f) return;
    fwrite(data, 1, n, f);
    fclose(f);
}

/* load a file that must fail with exactly `expected` */
static void expect_error(const char *name, const char *path, const char *expected)
{
    char err[512] = "";
    bhl_model *m = bhl_model_load(path, err, sizeof err);
    CHECK(m == NULL);
    if (m) {
        fprintf(stderr, "case %s: loaded, expected: %s\n", name, expected);
        bhl_model_free(m);
        return;
    }
    if (strcmp(err, expected) != 0) fprintf(stderr, "case %s:\n", name);
    CHECK_STREQ(err, expected);
}

int main(void)
{
    size_t good_len = 0;
    char *good = slurp(GOOD, &good_len);
    CHECK(good != NULL);
    if (!good) return CHECK_DONE();
    mkdir(OUTDIR, 0777);
    /* the good file itself loads */
    char err[512];
    bhl_model *m = bhl_model_load(GOOD, err, sizeof err);
    if (!m) fprintf(stderr, "%s\n", err);
    CHECK(m != NULL);
    bhl_model_free(m);

    char *cases = slurp(SRC "/tests/data/bad/machine_cases.tsv", NULL);
    CHECK(cases != NULL);
    int n_cases = 0;
    for (char *line = cases ? strtok(cases, "\n") : NULL; line; line = strtok(NULL, "\n")) {
        if (line[0] == '#' || !line[0]) continue;
        char *name = line, *find = strchr(name, '\t');
        char *repl = find ? strchr(find + 1, '\t') : NULL;
        char *expected = repl ? strchr(repl + 1, '\t') : NULL;
        CHECK(expected != NULL);
        if (!expected) continue;
        *find++ = *repl++ = *expected++ = '\0';
        unescape(find);
        unescape(repl);
        char *at = strstr(good, find);
        if (!at) fprintf(stderr, "case %s: text to edit not found in the machine file\n", name);
        CHECK(at != NULL);
        if (!at) continue;
        /* the edited file */
        size_t pre = (size_t)(at - good), flen = strlen(find), rlen = strlen(repl);
        size_t n = good_len - flen + rlen;
        char *bad = malloc(n + 1);
        memcpy(bad, good, pre);
        memcpy(bad + pre, repl, rlen);
        memcpy(bad + pre + rlen, at + flen, good_len - pre - flen);
        bad[n] = '\0';
        /* the first character where the edit differs from the original */
        size_t d = 0;
        while (d < flen && d < rlen && find[d] == repl[d]) d++;
        int ln, col;
        position(bad, pre + d, &ln, &col);
        char path[256], exp[1024];
        snprintf(path, sizeof path, OUTDIR "/%s.json", name);
        write_file(path, bad, n);
        expand(expected, path, ln, col, exp, sizeof exp);
        expect_error(name, path, exp);
        free(bad);
        n_cases++;
    }
    CHECK(n_cases >= 15);

    /* whole files */
    expect_error("empty", SRC "/tests/data/bad/machine_empty.json",
                 SRC "/tests/data/bad/machine_empty.json: empty file");
    expect_error("array", SRC "/tests/data/bad/machine_array.json",
                 SRC "/tests/data/bad/machine_array.json: the top level must be a JSON object");
    expect_error("missing", OUTDIR "/no-such-file.json",
                 OUTDIR "/no-such-file.json: cannot open: No such file or directory");
    /* truncated in the middle: invalid JSON on the line where the text stops (cJSON points at
     * the start of the value it could not finish) */
    size_t cut = good_len / 2;
    write_file(OUTDIR "/truncated.json", good, cut);
    int ln, col;
    position(good, cut, &ln, &col);
    char exp[512];
    snprintf(exp, sizeof exp, OUTDIR "/truncated.json: line %d, column ", ln);
    m = bhl_model_load(OUTDIR "/truncated.json", err, sizeof err);
    CHECK(m == NULL);
    CHECK(strncmp(err, exp, strlen(exp)) == 0);
    CHECK(strstr(err, ": invalid JSON") != NULL);
    (void)col;
    /* a NUL byte: not a text file */
    char *nul = malloc(good_len);
    memcpy(nul, good, good_len);
    nul[10] = '\0';
    write_file(OUTDIR "/nul.json", nul, good_len);
    expect_error("nul", OUTDIR "/nul.json", OUTDIR "/nul.json: not a text file (contains a NUL byte)");
    free(nul);
    free(cases);
    free(good);
    return CHECK_DONE();
}
