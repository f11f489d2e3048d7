/* test_sweep_spec.c: sweep files and the cases they make: grid counts and order, ranges, the
 * Latin hypercube's stratification (one sample in each of N strata on every axis), determinism
 * from the seed, and the case texts (the key changed, everything else as the base, a machine
 * pair keeping its shape with the sweep's provenance, an input curve scaled in its values). */
#include "bhl/bhl.h"
#include "check.h"
#include "common/json.h"
#include "sweep/sweep.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static char dir[256];

/* the sweep file in a temporary directory, its "short_lift.json" the test scenario's path */
static const char *write_sweep(const char *name, const char *text)
{
    static char path[512];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "w");
    const char *at;
    while ((at = strstr(text, "short_lift.json"))) {
        fwrite(text, 1, (size_t)(at - text), f);
        fputs(BHL_SOURCE_DIR "/tests/sweep/data/short_lift.json", f);
        text = at + strlen("short_lift.json");
    }
    fputs(text, f);
    fclose(f);
    return path;
}

static bhl_sweep *load(const char *name, const char *text, char *err)
{
    return bhl_sweep_load(write_sweep(name, text), err, BHL_ERRLEN);
}

/* the value of a key path in a text */
static double num_in(const char *text, const char *path, char *prov, size_t pn)
{
    char err[BHL_ERRLEN];
    bhl_jreader *r = bhl_jreader_parse("t", text, strlen(text), err, sizeof err);
    bhl_jinfo k;
    double v = NAN;
    if (r && !bhl_jreader_lookup(r, path, &k) && k.kind == BHL_JNUMBER) v = k.num;
    if (prov && r) {
        char pp[300];
        snprintf(pp, sizeof pp, "%s", path);
        /* a pair: its second element */
        bhl_jinfo whole;
        prov[0] = '\0';
        if (!bhl_jreader_lookup(r, pp, &whole) && whole.pair) {
            /* walk to find the provenance: print and search is simplest */
            size_t n;
            char *t = bhl_jreader_print(r, &n);
            const char *key = strrchr(path, '.') ? strrchr(path, '.') + 1 : path;
            char needle[128];
            snprintf(needle, sizeof needle, "\"%s\":", key);
            const char *at = t ? strstr(t, needle) : NULL;
            const char *q = at ? strchr(at + strlen(needle), '"') : NULL;
            if (q) snprintf(prov, pn, "%.*s", (int)strcspn(q + 1, "\""), q + 1);
            free(t);
        }
    }
    bhl_jreader_close(r);
    return v;
}

static void test_grid(void)
{
    char err[BHL_ERRLEN];
    bhl_sweep *s =
        load("grid.json",
             "{\"name\": \"g\", \"scenario\": \"short_lift.json\", \"axes\": ["
             "{\"key\": \"hydraulics.valve.main_relief.crack_bar\", \"values\": [200, 215, 225]},"
             "{\"key\": \"payload_kg\", \"range\": {\"start\": 0, \"stop\": 1000, \"step\": 250}},"
             "{\"key\": \"initial.lift_extension_mm\", \"name\": \"lift0\", "
             "\"range\": {\"start\": 400, \"stop\": 450, \"count\": 3}}]}",
             err);
    CHECK(s != NULL);
    if (!s) {
        fprintf(stderr, "%s\n", err);
        return;
    }
    CHECK(s->n_cases == 3 * 5 * 3);
    CHECK(s->axes[0].file == BHL_SWEEP_MACHINE && s->axes[1].file == BHL_SWEEP_SCENARIO);
    CHECK(!strcmp(s->axes[0].name, "crack_bar") && !strcmp(s->axes[2].name, "lift0"));
    CHECK_NEAR(s->axes[2].num[1], 425, 0);
    /* the first axis varies slowest: case = i0 * 15 + i1 * 3 + i2 */
    int seen[3][5][3];
    memset(seen, 0, sizeof seen);
    for (long i = 0; i < s->n_cases; i++) {
        bhl_sweep_value v[3];
        for (int a = 0; a < 3; a++) bhl_sweep_value_of(s, i, a, &v[a]);
        int i0 = v[0].num == 200 ? 0 : v[0].num == 215 ? 1 : 2;
        int i1 = (int)(v[1].num / 250), i2 = (int)((v[2].num - 400) / 25);
        CHECK(i == i0 * 15 + i1 * 3 + i2);
        seen[i0][i1][i2]++;
    }
    int once = 1;
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 5; b++)
            for (int c = 0; c < 3; c++) once &= seen[a][b][c] == 1;
    CHECK(once); /* every combination exactly once */
    /* the case's texts: the swept keys changed, the pair's shape kept, provenance the sweep's */
    char *sc, *ma;
    size_t sn, mn;
    CHECK(bhl_sweep_case_texts(s, 1 * 15 + 2 * 3 + 1, &sc, &sn, &ma, &mn, err, sizeof err) == 0);
    char prov[200];
    CHECK_NEAR(num_in(ma, "hydraulics.valve.main_relief.crack_bar", prov, sizeof prov), 215, 0);
    CHECK(!strcmp(prov, "E: set by bhlsim sweep g, axis crack_bar"));
    CHECK_NEAR(num_in(ma, "hydraulics.valve.main_relief.max_open_bar", NULL, 0), 230, 0);
    CHECK_NEAR(num_in(sc, "payload_kg", NULL, 0), 500, 0);
    CHECK_NEAR(num_in(sc, "initial.lift_extension_mm", NULL, 0), 425, 0);
    CHECK(strstr(sc, "\"machine\":\t\"machine.json\"") != NULL);
    /* the same case twice gives the same bytes */
    char *sc2, *ma2;
    CHECK(bhl_sweep_case_texts(s, 1 * 15 + 2 * 3 + 1, &sc2, &sn, &ma2, &mn, err, sizeof err) == 0);
    CHECK(!strcmp(sc, sc2) && !strcmp(ma, ma2));
    free(sc);
    free(ma);
    free(sc2);
    free(ma2);
    char params[256];
    bhl_sweep_params_json(s, 1 * 15 + 2 * 3 + 1, params, sizeof params);
    CHECK(!strcmp(params, "{\"crack_bar\": 215, \"payload_kg\": 500, \"lift0\": 425}"));
    bhl_sweep_free(s);
}

static void test_scale_curve(void)
{
    char err[BHL_ERRLEN];
    bhl_sweep *s =
        load("scale.json",
             "{\"name\": \"c\", \"scenario\": \"short_lift.json\", \"axes\": ["
             "{\"key\": \"inputs.lift_spool_mm\", \"op\": \"scale\", \"values\": [0.5, 1]},"
             "{\"key\": \"hydraulics.engine.torque_curve.torque_Nm\", \"op\": \"scale\", "
             "\"values\": [0.9]}]}",
             err);
    CHECK(s != NULL);
    if (!s) {
        fprintf(stderr, "%s\n", err);
        return;
    }
    char *sc, *ma;
    size_t sn, mn;
    CHECK(bhl_sweep_case_texts(s, 0, &sc, &sn, &ma, &mn, err, sizeof err) == 0);
    /* values halved, times kept */
    CHECK_NEAR(num_in(sc, "inputs.lift_spool_mm[2][1]", NULL, 0), 8.73 * 0.5, 1e-12);
    CHECK_NEAR(num_in(sc, "inputs.lift_spool_mm[2][0]", NULL, 0), 0.3, 0);
    CHECK_NEAR(num_in(ma, "hydraulics.engine.torque_curve.torque_Nm[3]", NULL, 0), 390 * 0.9, 1e-9);
    free(sc);
    free(ma);
    bhl_sweep_free(s);
}

/* Latin hypercube: on every axis each of the N strata [k/N, (k+1)/N) holds one sample */
static void test_lhs(void)
{
    char err[BHL_ERRLEN];
    const char *text =
        "{\"name\": \"l\", \"scenario\": \"short_lift.json\", \"combine\": "
        "\"latin_hypercube\", \"samples\": 40, \"seed\": %d, \"axes\": ["
        "{\"key\": \"payload_kg\", \"random\": {\"min\": 0, \"max\": 1000}},"
        "{\"key\": \"hydraulics.valve.main_relief.crack_bar\", \"random\": {\"min\": 200, \"max\": "
        "228}},"
        "{\"key\": \"initial.lift_extension_mm\", \"values\": [400, 420, 440, 460]}]}";
    char buf[1024];
    snprintf(buf, sizeof buf, text, 7);
    bhl_sweep *s = load("lhs.json", buf, err);
    CHECK(s != NULL);
    if (!s) {
        fprintf(stderr, "%s\n", err);
        return;
    }
    CHECK(s->n_cases == 40);
    int strata_ok = 1, in_range = 1, list_even = 1;
    for (int a = 0; a < 2; a++) {
        int hits[40] = {0};
        for (long i = 0; i < 40; i++) {
            bhl_sweep_value v;
            bhl_sweep_value_of(s, i, a, &v);
            double u = (v.num - s->axes[a].lo) / (s->axes[a].hi - s->axes[a].lo);
            if (!(u >= 0 && u < 1)) in_range = 0;
            int k = (int)(u * 40);
            if (k >= 0 && k < 40) hits[k]++;
        }
        for (int k = 0; k < 40; k++) strata_ok &= hits[k] == 1;
    }
    /* a listed axis in a hypercube: each value in N / count of the cases */
    int count[4] = {0};
    for (long i = 0; i < 40; i++) {
        bhl_sweep_value v;
        bhl_sweep_value_of(s, i, 2, &v);
        count[(int)((v.num - 400) / 20)]++;
    }
    for (int k = 0; k < 4; k++) list_even &= count[k] == 10;
    CHECK(strata_ok);
    CHECK(in_range);
    CHECK(list_even);
    /* deterministic from the seed: the same seed, the same samples; another, others */
    bhl_sweep *same = load("lhs2.json", buf, err);
    snprintf(buf, sizeof buf, text, 8);
    bhl_sweep *other = load("lhs3.json", buf, err);
    CHECK(same && other);
    int equal = 1, differ = 0;
    for (long i = 0; same && other && i < 40; i++) {
        bhl_sweep_value a, b, c;
        bhl_sweep_value_of(s, i, 0, &a);
        bhl_sweep_value_of(same, i, 0, &b);
        bhl_sweep_value_of(other, i, 0, &c);
        equal &= a.num == b.num;
        differ |= a.num != c.num;
    }
    CHECK(equal);
    CHECK(differ);
    CHECK(same && !strcmp(s->identity, same->identity));
    CHECK(other && strcmp(s->identity, other->identity) != 0);
    bhl_sweep_free(same);
    bhl_sweep_free(other);
    bhl_sweep_free(s);
    /* a random axis in a grid: count samples, one per stratum, increasing */
    s = load("rgrid.json",
             "{\"name\": \"r\", \"scenario\": \"short_lift.json\", \"axes\": ["
             "{\"key\": \"payload_kg\", \"random\": {\"min\": 0, \"max\": 100, \"count\": 10}}]}",
             err);
    CHECK(s && s->n_cases == 10);
    int strat = 1;
    for (int k = 0; s && k < 10; k++)
        strat &= s->axes[0].num[k] >= 10 * k && s->axes[0].num[k] < 10 * (k + 1);
    CHECK(strat);
    bhl_sweep_free(s);
}

static void test_numbers(void)
{
    char b[40];
    bhl_sweep_num_text(200, b, sizeof b);
    CHECK(!strcmp(b, "200"));
    bhl_sweep_num_text(0.1 + 0.2, b, sizeof b);
    CHECK(strtod(b, NULL) == 0.1 + 0.2);
    bhl_sweep_num_text(7.339, b, sizeof b);
    CHECK(!strcmp(b, "7.339"));
    bhl_sweep_num_text(1e-7, b, sizeof b);
    CHECK(!strcmp(b, "1e-07"));
}

int main(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    snprintf(dir, sizeof dir, "/tmp/bhl-sweep-spec-%ld", (long)getpid());
    mkdir(dir, 0700);
    test_numbers();
    test_grid();
    test_scale_curve();
    test_lhs();
    const char *names[] = {"grid.json", "scale.json", "lhs.json",
                           "lhs2.json", "lhs3.json",  "rgrid.json"};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        char p[512];
        snprintf(p, sizeof p, "%s/%s", dir, names[i]);
        unlink(p);
    }
    rmdir(dir);
    printf("test_sweep_spec: %d checks, %d failed\n", check_count, check_failures);
    return check_failures ? 1 : 0;
}
