/* test_determinism.c: the same scenario twice gives byte-identical timeseries.csv and the
 * same summary numbers (everything but the wall-clock fields) */
#include "bhl/run.h"
#include "check.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SRC BHL_SOURCE_DIR

static char *slurp(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long len = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *b = malloc((size_t)len + 1);
    *n = fread(b, 1, (size_t)len, f);
    b[*n] = '\0';
    fclose(f);
    return b;
}

/* the summary without the lines that measure wall time */
static void strip_wall(char *s)
{
    const char *keys[] = {"\"realtime_factor\"", "\"wall_time_s\"", "\"solver\""};
    for (size_t k = 0; k < 3; k++) {
        char *p = strstr(s, keys[k]);
        if (!p) continue;
        char *e = strchr(p, '\n');
        if (e) memmove(p, e, strlen(e) + 1);
    }
}

int main(void)
{
    char err[1024], dump[4096];
    bhl_scenario *sc = bhl_scenario_load(SRC "/scenarios/case_study_1000kg.json", err, sizeof err);
    CHECK(sc != NULL);
    if (!sc) return CHECK_DONE();
    bhl_model *m = bhl_model_load(sc->machine_path, err, sizeof err);
    CHECK(m != NULL);
    if (!m) return CHECK_DONE();
    const char *dirs[2] = {"determinism-a", "determinism-b"};
    for (int i = 0; i < 2; i++) {
        bhl_run_opts o = bhl_run_default_opts();
        o.out_dir = dirs[i];
        o.plots = 0;
        bhl_run_result r;
        CHECK(bhl_run(sc, m, &o, &r, err, sizeof err, dump, sizeof dump) == BHL_OK);
    }
    size_t na, nb;
    char *a = slurp("determinism-a/timeseries.csv", &na);
    char *b = slurp("determinism-b/timeseries.csv", &nb);
    CHECK(a && b && na > 100000);
    CHECK(na == nb && memcmp(a, b, na) == 0);
    free(a);
    free(b);
    a = slurp("determinism-a/summary.json", &na);
    b = slurp("determinism-b/summary.json", &nb);
    CHECK(a && b);
    if (a && b) {
        strip_wall(a);
        strip_wall(b);
        CHECK_STREQ(a, b);
    }
    free(a);
    free(b);
    bhl_model_free(m);
    bhl_scenario_free(sc);
    return CHECK_DONE();
}
