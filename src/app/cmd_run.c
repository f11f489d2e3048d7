/* cmd_run.c: bhlsim run SCENARIO */
#include "app/app.h"

#include "bhl/checkpoint.h"
#include "bhl/run.h"
#include "bhl/scenario.h"
#include "bhl/sim.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void help(FILE *f)
{
    fputs("usage: bhlsim run SCENARIO [--out DIR] [--step S] [--no-plots] [--quiet]\n"
          "                    [--checkpoint-at T FILE] [--resume FILE]\n"
          "\n"
          "Simulates the scenario (machine, initial position, operator inputs) and writes\n"
          "  DIR/timeseries.csv  every signal at the scenario's sample rate (units in the header)\n"
          "  DIR/summary.json    end of stroke, peaks, pin loads vs static design loads, metrics\n"
          "  DIR/plots/*.png     the thesis' figures (needs gnuplot)\n"
          "With the chassis on its tyres (scenario \"chassis\": \"tyres\", docs/scenario-format.md)\n"
          "both also carry the chassis: pose, travel, axle loads, slip, wheel lift-offs.\n"
          "DIR defaults to out/NAME (NAME from the scenario).  The directory is written under a\n"
          "temporary name and swapped into place only when the run succeeded; an existing DIR\n"
          "is replaced only when it is empty or a complete bhlsim output (its .bhlsim-output\n"
          "marker lists every file in it), never ., .., the home directory or a link.\n"
          "\n"
          "  --out DIR     output directory\n"
          "  --step S      exchange step in seconds (overrides the scenario's step_s)\n"
          "  --no-plots    skip the plots\n"
          "  --quiet       no progress or summary on stderr\n"
          "  --checkpoint-at T FILE   save the whole state at the first time >= T on the\n"
          "                solver's restart grid (every 0.1 s) to FILE (a new file, or one\n"
          "                bhlsim saved: never a link, a device or a FIFO); T in [0, 86400]\n"
          "  --resume FILE start from a saved state: the run continues exactly as the\n"
          "                uninterrupted one would (timeseries.csv starts at its time)\n"
          "\n"
          "exit codes: 0 success, 2 bad input (or an output bhlsim may not replace), 3 simulation\n"
          "failure, 4 I/O error, 130 interrupted (SIGINT, SIGTERM, SIGHUP: the previous output as\n"
          "it was)\n",
          f);
}

int cmd_run(int argc, char **argv)
{
    const char *scenario = NULL;
    bhl_run_opts opts = bhl_run_default_opts();
    int quiet = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (app_is(a, "--help") || app_is(a, "-h")) {
            help(stdout);
            return APP_OK;
        } else if (app_is(a, "--out")) {
            if (++i >= argc) {
                fprintf(stderr, "bhlsim run: --out needs a directory\n");
                return APP_USAGE;
            }
            opts.out_dir = argv[i];
        } else if (app_is(a, "--step")) {
            if (app_number("run", "--step", i + 1 < argc ? argv[++i] : NULL, 1e-5, 0.01,
                           &opts.step))
                return APP_USAGE;
        } else if (app_is(a, "--checkpoint-at")) {
            if (app_number("run", "--checkpoint-at", i + 1 < argc ? argv[++i] : NULL, 0,
                           BHL_SCENARIO_MAX_DURATION, &opts.checkpoint_at))
                return APP_USAGE;
            if (++i >= argc) {
                fprintf(stderr, "bhlsim run: --checkpoint-at T needs a FILE\n");
                return APP_USAGE;
            }
            opts.checkpoint_path = argv[i];
        } else if (app_is(a, "--resume")) {
            if (++i >= argc) {
                fprintf(stderr, "bhlsim run: --resume needs a FILE\n");
                return APP_USAGE;
            }
            opts.resume_path = argv[i];
        } else if (app_is(a, "--no-plots")) {
            opts.plots = 0;
        } else if (app_is(a, "--quiet")) {
            quiet = 1;
        } else if (a[0] == '-') {
            fprintf(stderr, "bhlsim run: unknown option \"%s\" (bhlsim run --help)\n", a);
            return APP_USAGE;
        } else if (!scenario) {
            scenario = a;
        } else {
            fprintf(stderr, "bhlsim run: one scenario at a time (also got \"%s\")\n", a);
            return APP_USAGE;
        }
    }
    if (!scenario) {
        help(stderr);
        return APP_USAGE;
    }
    /* what this run would write: bhlsim's to replace, or refused before anything is loaded */
    int code = opts.out_dir ? app_check_out_dir("run", "--out", opts.out_dir) : 0;
    if (!code && opts.checkpoint_path)
        code = app_check_out_file("run", "--checkpoint-at", opts.checkpoint_path,
                                  bhl_sim_save_check);
    if (code) return code;
    char err[1024];
    bhl_scenario *sc;
    bhl_model *m;
    if (app_load_scenario(scenario, &sc, &m)) return APP_USAGE;
    opts.stop = &app_stop;
    /* fault injection for the tests: BHL_FAULT=solver@STEP or nonfinite@STEP */
    const char *fault = getenv("BHL_FAULT");
    if (fault) {
        unsigned long at = 0;
        if (sscanf(fault, "solver@%lu", &at) == 1) opts.fault_kind = BHL_FAULT_SOLVER;
        else if (sscanf(fault, "nonfinite@%lu", &at) == 1) opts.fault_kind = BHL_FAULT_NONFINITE;
        opts.fault_step = at;
    }
    opts.progress = !quiet && app_stderr_tty();
    bhl_run_result res;
    static char dump[4096];
    int rc = app_stop ? BHL_EINTR : bhl_run(sc, m, &opts, &res, err, sizeof err, dump, sizeof dump);
    if (rc == BHL_EINTR && !strstr(err, "interrupted"))
        snprintf(err, sizeof err, "interrupted while loading; nothing written");
    if (rc == BHL_EINVAL || rc == BHL_EVERSION) {
        /* bad input: the one line FILE: key.path: reason, as the loaders print it */
        fprintf(stderr, "%s\n", err);
    } else if (rc != BHL_OK) {
        fprintf(stderr, "bhlsim run: %s\n", err);
        if (dump[0]) fprintf(stderr, "state at the failure:\n%s", dump);
    } else if (!quiet) {
        fprintf(stderr, "%s: %.1f s simulated in %.2f s (%.1fx real time) -> %s/\n", sc->name,
                sc->duration, res.wall_time, res.realtime_factor, res.out_dir);
        if (res.end_of_stroke >= 0)
            fprintf(stderr, "  lift starts %.2f s, end of stroke %.2f s, max head flow %.1f l/min\n",
                    res.lift_start, res.end_of_stroke, res.max_lift_head_flow * 60000);
        fprintf(stderr, "  final pump pressure %.1f bar, engine torque %.1f N m\n",
                res.final_pump_pressure / 1e5, res.final_engine_torque);
        if (res.checkpoint_time >= 0)
            fprintf(stderr, "  state saved at t = %.3f s to %s\n", res.checkpoint_time,
                    opts.checkpoint_path);
    }
    bhl_model_free(m);
    bhl_scenario_free(sc);
    return app_exit_code(rc);
}
