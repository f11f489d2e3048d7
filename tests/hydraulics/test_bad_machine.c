/* test_bad_machine.c: malformed machine descriptions are rejected with their exact message.
 * The cases live in tests/data/bad/machine_cases.tsv (each edits the bundled machine file
 * once); a few whole files (empty, not an object, truncated, a NUL byte) are checked here. */
#include "bhl/model.h"
#include "check.h"
#include "common/cases.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define SRC    BHL_SOURCE_DIR
#define GOOD   SRC "/assets/machines/hmk102b.json"
#define OUTDIR "bad-machine"

static int load(const char *path, char *err, size_t errlen)
{
    bhl_model *m = bhl_model_load(path, err, errlen);
    bhl_model_free(m);
    return m ? 0 : -1;
}

int main(void)
{
    char err[512];
    mkdir(OUTDIR, 0777);
    /* the good file itself loads */
    CHECK(load(GOOD, err, sizeof err) == 0);
    int n = cases_run(GOOD, SRC "/tests/data/bad/machine_cases.tsv", OUTDIR "/", load);
    CHECK(n >= 15);

    /* whole files */
    cases_expect("empty", SRC "/tests/data/bad/machine_empty.json",
                 SRC "/tests/data/bad/machine_empty.json: empty file", load);
    cases_expect("array", SRC "/tests/data/bad/machine_array.json",
                 SRC "/tests/data/bad/machine_array.json: the top level must be a JSON object",
                 load);
    cases_expect("missing", OUTDIR "/no-such-file.json",
                 OUTDIR "/no-such-file.json: cannot open: No such file or directory", load);
    size_t good_len = 0;
    char *good = cases_slurp(GOOD, &good_len);
    CHECK(good != NULL);
    if (!good) return CHECK_DONE();
    /* truncated in the middle: invalid JSON on the line where the text stops (cJSON points at
     * the start of the value it could not finish) */
    size_t cut = good_len / 2;
    cases_write(OUTDIR "/truncated.json", good, cut);
    int ln, col;
    cases_position(good, cut, &ln, &col);
    char exp[512];
    snprintf(exp, sizeof exp, OUTDIR "/truncated.json: line %d, column ", ln);
    CHECK(load(OUTDIR "/truncated.json", err, sizeof err) != 0);
    CHECK(strncmp(err, exp, strlen(exp)) == 0);
    CHECK(strstr(err, ": invalid JSON") != NULL);
    /* a NUL byte: not a text file */
    good[10] = '\0';
    cases_write(OUTDIR "/nul.json", good, good_len);
    cases_expect("nul", OUTDIR "/nul.json",
                 OUTDIR "/nul.json: not a text file (contains a NUL byte)", load);
    free(good);
    return CHECK_DONE();
}
