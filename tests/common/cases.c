/* cases.c: table-driven bad-input tests (see cases.h) */
#include "common/cases.h"

#include "check_extern.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

char *cases_slurp(const char *path, size_t *len)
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

void cases_write(const char *path, const char *data, size_t n)
{
    FILE *f = fopen(path, "wb");
    if (!f) return;
    fwrite(data, 1, n, f);
    fclose(f);
}

void cases_position(const char *text, size_t off, int *line, int *col)
{
    *line = 1, *col = 1;
    for (size_t i = 0; i < off; i++) {
        if (text[i] == '\n')
            (*line)++, *col = 1;
        else
            (*col)++;
    }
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

/* the expected message with {FILE}, {LINE}, {COL} filled in */
static void expand(const char *tmpl, const char *file, int line, int col, char *out, size_t n)
{
    size_t k = 0;
    for (const char *p = tmpl; *p && k + 1 < n;) {
        char num[32];
        const char *sub = NULL;
        size_t skip = 0;
        if (!strncmp(p, "{FILE}", 6))
            sub = file, skip = 6;
        else if (!strncmp(p, "{LINE}", 6))
            snprintf(num, sizeof num, "%d", line), sub = num, skip = 6;
        else if (!strncmp(p, "{COL}", 5))
            snprintf(num, sizeof num, "%d", col), sub = num, skip = 5;
        if (sub) {
            k += (size_t)snprintf(out + k, n - k, "%s", sub);
            p += skip;
        } else {
            out[k++] = *p++;
        }
    }
    out[k < n ? k : n - 1] = '\0';
}

void cases_expect(const char *name, const char *path, const char *expected, cases_load_fn load)
{
    char err[1024] = "";
    int rc = load(path, err, sizeof err);
    check_count++;
    if (rc == 0) {
        check_failures++;
        fprintf(stderr, "case %s: loaded, expected: %s\n", name, expected);
        return;
    }
    check_count++;
    if (strcmp(err, expected) != 0) {
        check_failures++;
        fprintf(stderr, "case %s:\n  got:      %s\n  expected: %s\n", name, err, expected);
    }
}

int cases_run(const char *good_path, const char *table, const char *prefix, cases_load_fn load)
{
    size_t good_len = 0;
    char *good = cases_slurp(good_path, &good_len);
    char *cases = cases_slurp(table, NULL);
    if (!good || !cases) {
        fprintf(stderr, "cannot read %s or %s\n", good_path, table);
        check_failures++;
        free(good);
        free(cases);
        return 0;
    }
    int n_cases = 0;
    char *save = NULL;
    for (char *line = strtok_r(cases, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
        if (line[0] == '#' || !line[0]) continue;
        char *name = line, *find = strchr(name, '\t');
        char *repl = find ? strchr(find + 1, '\t') : NULL;
        char *expected = repl ? strchr(repl + 1, '\t') : NULL;
        check_count++;
        if (!expected) {
            check_failures++;
            fprintf(stderr, "%s: malformed line: %s\n", table, line);
            continue;
        }
        *find++ = *repl++ = *expected++ = '\0';
        unescape(find);
        unescape(repl);
        char *at = strstr(good, find);
        if (!at) {
            check_failures++;
            fprintf(stderr, "case %s: the text to edit is not in %s\n", name, good_path);
            continue;
        }
        size_t pre = (size_t)(at - good), flen = strlen(find), rlen = strlen(repl);
        size_t n = good_len - flen + rlen;
        char *bad = malloc(n + 1);
        memcpy(bad, good, pre);
        memcpy(bad + pre, repl, rlen);
        memcpy(bad + pre + rlen, at + flen, good_len - pre - flen);
        bad[n] = '\0';
        size_t d = 0;
        while (d < flen && d < rlen && find[d] == repl[d]) d++;
        int ln, col;
        cases_position(bad, pre + d, &ln, &col);
        char path[512], exp[1024];
        snprintf(path, sizeof path, "%s%s.json", prefix, name);
        cases_write(path, bad, n);
        expand(expected, path, ln, col, exp, sizeof exp);
        cases_expect(name, path, exp, load);
        free(bad);
        n_cases++;
    }
    free(cases);
    free(good);
    return n_cases;
}
