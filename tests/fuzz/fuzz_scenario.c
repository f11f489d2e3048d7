/* fuzz_scenario: the scenario file loader (bhl_scenario_load).  The bytes are written to
 * scenario.json in a scratch directory that also holds a valid inputs.csv, so a scenario may
 * name a recorded-input file next to it; the machine path is only resolved, not loaded.
 * Properties: a refusal is one line naming the file (or the CSV it names); an accepted
 * scenario has finite, ordered inputs and passes or fails the machine check with a message. */
#include "fuzz.h"

#include "bhl/scenario.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static const char CSV[] = "t_s,throttle,lift_spool_mm,bucket_spool_mm\n"
                          "0,0,0,0\n"
                          "1.5,0.5,4,-2\n"
                          "3,1,8.7,0\n";

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    char path[1024];
    fuzz_write("inputs.csv", CSV, sizeof CSV - 1, path, sizeof path);
    fuzz_machine();
    return 0;
}

static void check_series(const bhl_series *s, double lim)
{
    FUZZ_CHECK(s->n >= 1 && s->n <= BHL_SCENARIO_MAX_POINTS);
    for (int i = 0; i < s->n; i++) {
        FUZZ_CHECK(isfinite(s->t[i]) && isfinite(s->v[i]) && fabs(s->v[i]) <= lim);
        FUZZ_CHECK(i == 0 || s->t[i] >= s->t[i - 1]);
    }
    double probe[4] = {-1, 0, s->t[s->n / 2], 1e9};
    for (int k = 0; k < 4; k++) FUZZ_CHECK(isfinite(bhl_series_eval(s, probe[k])));
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[1024], err[2048];
    fuzz_write("scenario.json", data, size, path, sizeof path);
    bhl_scenario *s = bhl_scenario_load(path, err, sizeof err);
    if (!s) {
        FUZZ_CHECK(err[0] != '\0' && strchr(err, '\n') == NULL);
        return 0;
    }
    FUZZ_CHECK(s->duration > 0 && s->step > 0 && s->sample_hz > 0);
    check_series(&s->throttle, 1.0);
    check_series(&s->spool_lift, 0.1);
    check_series(&s->spool_bucket, 0.1);
    if (bhl_scenario_check_machine(s, fuzz_machine(), err, sizeof err) != 0)
        FUZZ_CHECK(err[0] != '\0' && strchr(err, '\n') == NULL);
    bhl_scenario_free(s);
    return 0;
}
