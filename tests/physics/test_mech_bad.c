/* test_mech_bad: bad "mechanism" blocks are rejected with their exact one-line messages
 * (cases in tests/data/bad/mech_cases.tsv, each one edit of the bundled machine file) */
#include "bhl/bhl.h"
#include "bhl/model.h"
#include "check.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define GOOD  BHL_SOURCE_DIR "/assets/machines/hmk102b.json"
#define CASES BHL_SOURCE_DIR "/tests/data/bad/mech_cases.tsv"

static char *slurp(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *b = malloc((size_t)n + 1);
    if (b && fread(b, 1, (size_t)n, f) != (size_t)n) n = 0;
    if (b) b[n] = '\0';
    fclose(f);
    return b;
}

/* "\n" -> newline, in place */
static void unescape(char *s)
{
    char *w = s;
    for (char *r = s; *r; r++) {
        if (r[0] == '\\' && r[1] == 'n') {
            *w++ = '\n';
            r++;
        } else
            *w++ = *r;
    }
    *w = '\0';
}

/* every occurrence of {FILE} in tpl replaced by file */
static void expand(const char *tpl, const char *file, char *out, size_t n)
{
    out[0] = '\0';
    const char *p = tpl;
    size_t k = 0;
    while (*p && k + 1 < n) {
        if (strncmp(p, "{FILE}", 6) == 0) {
            k += (size_t)snprintf(out + k, n - k, "%s", file);
            p += 6;
        } else
            out[k++] = *p++, out[k] = '\0';
    }
}

int main(void)
{
    char err[BHL_ERRLEN];
    /* the good file loads */
    bhl_model *m = bhl_model_load(GOOD, err, sizeof err);
    CHECK(m != NULL);
    if (!m) fprintf(stderr, "%s\n", err);
    bhl_model_free(m);

    char *good = slurp(GOOD), *cases = slurp(CASES);
    CHECK(good && cases);
    if (!good || !cases) return CHECK_DONE();
    char dir[] = "/tmp/bhl_mech_bad_XXXXXX";
    CHECK(mkdtemp(dir) != NULL);
    int n_cases = 0;
    for (char *line = strtok(cases, "\n"); line; line = strtok(NULL, "\n")) {
        if (line[0] == '#' || !line[0]) continue;
        char *f[4] = {line, NULL, NULL, NULL};
        for (int i = 1; i < 4; i++) {
            char *t = f[i - 1] ? strchr(f[i - 1], '\t') : NULL;
            if (t) *t = '\0', f[i] = t + 1;
        }
        CHECK(f[3] != NULL);
        if (!f[3]) continue;
        unescape(f[1]);
        unescape(f[2]);
        /* one edit of the good file */
        char *at = strstr(good, f[1]);
        CHECK(at != NULL);
        if (!at) {
            fprintf(stderr, "case %s: text to replace not found\n", f[0]);
            continue;
        }
        char path[256];
        snprintf(path, sizeof path, "%s/%s.json", dir, f[0]);
        FILE *o = fopen(path, "wb");
        fwrite(good, 1, (size_t)(at - good), o);
        fputs(f[2], o);
        fputs(at + strlen(f[1]), o);
        fclose(o);
        char want[BHL_ERRLEN];
        expand(f[3], path, want, sizeof want);
        bhl_model *b = bhl_model_load(path, err, sizeof err);
        CHECK(b == NULL);
        bhl_model_free(b);
        CHECK_STREQ(err, want);
        remove(path);
        n_cases++;
    }
    CHECK(n_cases >= 10);
    rmdir(dir);
    free(good);
    free(cases);
    return CHECK_DONE();
}
