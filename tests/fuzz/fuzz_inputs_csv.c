/* fuzz_inputs_csv: the recorded-input CSV reader of scenario files (scenario.c).  The bytes
 * are written to inputs.csv next to a fixed valid scenario that names it.
 * Properties: a refusal is one line naming the CSV file; accepted rows are finite, in range,
 * in time order, and no more than the file's lines. */
#include "fuzz.h"

#include "bhl/scenario.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static const char SCENARIO[] =
    "{\"name\": \"fuzz\", \"machine\": \"machine.json\", \"duration_s\": 1,"
    " \"initial\": {\"lift_extension_mm\": 47, \"bucket_extension_mm\": 288},"
    " \"inputs_csv\": \"inputs.csv\"}\n";
static char scenario_path[1024];

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    fuzz_write("scenario.json", SCENARIO, sizeof SCENARIO - 1, scenario_path, sizeof scenario_path);
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[1024], err[2048];
    fuzz_write("inputs.csv", data, size, path, sizeof path);
    bhl_scenario *s = bhl_scenario_load(scenario_path, err, sizeof err);
    if (!s) {
        fuzz_check_message(err, path);
        return 0;
    }
    /* rows: at most one per line */
    size_t lines = 1;
    for (size_t i = 0; i < size; i++) lines += data[i] == '\n';
    const bhl_series *ser[3] = {&s->throttle, &s->spool_lift, &s->spool_bucket};
    int n = s->throttle.n;
    FUZZ_CHECK(n >= 1 && (size_t)n < lines);
    for (int k = 0; k < 3; k++) {
        FUZZ_CHECK(ser[k]->n == n);
        for (int i = 0; i < n; i++) {
            FUZZ_CHECK(ser[k]->t[i] == s->throttle.t[i] && isfinite(ser[k]->v[i]));
            FUZZ_CHECK(i == 0 || ser[k]->t[i] >= ser[k]->t[i - 1]);
        }
    }
    for (int i = 0; i < n; i++) {
        FUZZ_CHECK(s->throttle.v[i] >= 0 && s->throttle.v[i] <= 1);
        FUZZ_CHECK(fabs(s->spool_lift.v[i]) <= 0.1 && fabs(s->spool_bucket.v[i]) <= 0.1);
    }
    bhl_scenario_free(s);
    return 0;
}
