/* cmd_sweep.c: bhlsim sweep SWEEP.json: many variants of a scenario (src/sweep, docs/sweeps.md) */
#include "app/app.h"

#include "bhl/bhl.h"
#include "bhl/model.h"
#include "bhl/scenario.h"
#include "common/util.h"
#include "sweep/sweep.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

static void help(FILE *f)
{
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    fprintf(
        f,
        "usage: bhlsim sweep SWEEP.json [--out DIR] [--jobs N] [--yes] [--quiet]\n"
        "                    [--slurm [--partition P] [--cases-per-task K] [--throttle T]\n"
        "                     [--wait]] [--render | --render-cases LIST] [--case-plots]\n"
        "       bhlsim sweep --status DIR\n"
        "\n"
        "Runs every case of the sweep (a base scenario and machine, and axes: any key of\n"
        "either, a payload, a scaling of an input curve; as lists, ranges or Latin-hypercube\n"
        "samples; a grid or a sampled combination; docs/sweeps.md) through bhlsim run, each\n"
        "in DIR/cases/NNNNNN/ with its scenario.json and machine.json, and collects them into\n"
        "DIR/sweep.db (SQLite: cases, results, pins, the pin-load envelope) and DIR/results/\n"
        "(CSV exports, the sweep file's plots).  DIR defaults to out/NAME.  Running the same\n"
        "command again continues: a finished case is never run again, one that was killed or\n"
        "interrupted is; a case that fails (exit 2, 3, 4) is recorded with its message.\n"
        "\n"
        "  --out DIR          the sweep's directory (a new one, or this sweep's own)\n"
        "  --jobs N           worker processes (default: the cores, here %d)\n"
        "  --yes              run more than 100000 cases\n"
        "  --quiet            no progress or summary on stderr\n"
        "  --slurm            submit the pending cases as a Slurm job array (sbatch) and return\n"
        "  --partition P      the partition to submit to\n"
        "  --cases-per-task K cases one array task runs one after the other (default: as many\n"
        "                     as keep the array at 1000 tasks or fewer)\n"
        "  --throttle T       at most T array tasks at once (sbatch --array=...%%T)\n"
        "  --wait             wait for the job, collecting as cases finish\n"
        "  --render           render every case (bhlsim render: frames and video.mp4)\n"
        "  --render-cases L   render only these cases (0,4,10-12)\n"
        "  --case-plots       write each case's plots (slow: gnuplot per case)\n"
        "  --status DIR       what has finished, collected into the database; the envelope\n"
        "\n"
        "exit codes: 0 every case done (failed cases are results: see the cases table),\n"
        "2 bad sweep file or arguments (nothing started), 3 some cases did not finish (run\n"
        "again), 4 I/O error, 130 interrupted (finished cases kept)\n",
        (int)cores);
}

typedef struct sweep_args {
    const char *file, *out, *status;
    const char *task_dir, *task_file;
    long task;
    long jobs;
    int yes, quiet, slurm, wait, case_plots;
    const char *render;
    const char *partition;
    long cases_per_task, throttle;
} sweep_args;

static int need_long(const char *opt, const char *v, long lo, long hi, long *out)
{
    double d;
    if (app_number("sweep", opt, v, (double)lo, (double)hi, &d)) return -1;
    if (d != floor(d)) {
        fprintf(stderr, "bhlsim sweep: %s: must be a whole number (is \"%s\")\n", opt, v);
        return -1;
    }
    *out = (long)d;
    return 0;
}

/* the command line (kept in one place: it moves onto the option table of issue 11); 0, 1 for
 * --help, or -1 with the message printed */
static int parse_args(int argc, char **argv, sweep_args *a)
{
    memset(a, 0, sizeof *a);
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    a->jobs = cores > 0 ? cores : 1;
    for (int i = 1; i < argc; i++) {
        const char *o = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        int takes = 1;
        if (app_is(o, "--help") || app_is(o, "-h"))
            return 1;
        else if (app_is(o, "--out") && v)
            a->out = v;
        else if (app_is(o, "--status") && v)
            a->status = v;
        else if (app_is(o, "--jobs")) {
            if (need_long(o, v, 1, 256, &a->jobs)) return -1;
        } else if (app_is(o, "--partition") && v)
            a->partition = v;
        else if (app_is(o, "--cases-per-task")) {
            if (need_long(o, v, 1, 1000000, &a->cases_per_task)) return -1;
        } else if (app_is(o, "--throttle")) {
            if (need_long(o, v, 1, 1000000, &a->throttle)) return -1;
        } else if (app_is(o, "--render-cases") && v)
            a->render = v;
        else if (app_is(o, "--task") && i + 3 < argc) {
            a->task_dir = argv[i + 1];
            a->task_file = argv[i + 2];
            if (need_long(o, argv[i + 3], 0, 100000000, &a->task)) return -1;
            i += 2;
        } else {
            takes = 0;
            if (app_is(o, "--yes"))
                a->yes = 1;
            else if (app_is(o, "--quiet"))
                a->quiet = 1;
            else if (app_is(o, "--slurm"))
                a->slurm = 1;
            else if (app_is(o, "--wait"))
                a->wait = 1;
            else if (app_is(o, "--case-plots"))
                a->case_plots = 1;
            else if (app_is(o, "--render"))
                a->render = "all";
            else if (o[0] == '-' &&
                     (app_is(o, "--out") || app_is(o, "--status") || app_is(o, "--partition") ||
                      app_is(o, "--render-cases") || app_is(o, "--task"))) {
                fprintf(stderr, "bhlsim sweep: %s needs a value\n", o);
                return -1;
            } else if (o[0] == '-') {
                fprintf(stderr, "bhlsim sweep: unknown option \"%s\" (bhlsim sweep --help)\n", o);
                return -1;
            } else if (!a->file)
                a->file = o;
            else {
                fprintf(stderr, "bhlsim sweep: one sweep at a time (also got \"%s\")\n", o);
                return -1;
            }
        }
        i += takes;
    }
    if (!a->file && !a->status && !a->task_dir) {
        help(stderr);
        return -1;
    }
    if (a->status && (a->file || a->slurm)) {
        fprintf(stderr, "bhlsim sweep: --status DIR takes no sweep file and no --slurm\n");
        return -1;
    }
    if (!a->slurm && (a->partition || a->cases_per_task || a->throttle || a->wait)) {
        fprintf(stderr, "bhlsim sweep: --partition, --cases-per-task, --throttle and --wait go "
                        "with --slurm\n");
        return -1;
    }
    return 0;
}

/* ---------------------------------------------------------------- checking before running */

/* a loader's message about a probe file: what follows the file name */
static const char *after_file(const char *msg, const char *tmp)
{
    if (strncmp(msg, tmp, strlen(tmp)) != 0) return msg;
    const char *c = strstr(msg, ": ");
    return c ? c + 2 : msg;
}

/* the bases load as they are, and each axis' values load one by one: a value the loaders
 * refuse is refused here, with the axis and the loader's reason, before anything starts */
static int check_cases(const bhl_sweep *s)
{
    char err[BHL_ERRLEN];
    bhl_scenario *sc = bhl_scenario_load(s->scenario_path, err, sizeof err);
    bhl_model *m = sc ? bhl_model_load(s->machine_path, err, sizeof err) : NULL;
    bhl_model_free(m);
    bhl_scenario_free(sc);
    if (!m) {
        fprintf(stderr, "%s\n", err);
        return -1;
    }
    const char *td = getenv("TMPDIR");
    char tmp[BHL_PATH_MAX];
    snprintf(tmp, sizeof tmp, "%s/bhlsim-sweep-check-XXXXXX", td && *td ? td : "/tmp");
    if (!mkdtemp(tmp)) {
        fprintf(stderr, "bhlsim sweep: %s: %s\n", tmp, strerror(errno));
        return -1;
    }
    char sp[BHL_PATH_MAX + 64], mp[BHL_PATH_MAX + 64], p[BHL_PATH_MAX + 64];
    snprintf(p, sizeof p, "%s/base", tmp);
    int rc = mkdir(p, 0700);
    snprintf(p, sizeof p, "%s/cases", tmp);
    rc |= mkdir(p, 0700);
    snprintf(p, sizeof p, "%s/cases/probe", tmp);
    rc |= mkdir(p, 0700);
    if (!rc && s->inputs_csv[0]) {
        char abs[PATH_MAX];
        snprintf(p, sizeof p, "%s/base/inputs.csv", tmp);
        rc = realpath(s->inputs_csv, abs) ? symlink(abs, p) : -1;
    }
    snprintf(sp, sizeof sp, "%s/cases/probe/scenario.json", tmp);
    snprintf(mp, sizeof mp, "%s/cases/probe/machine.json", tmp);
    static const char *const kinds[] = {"values", "range", "random"};
    for (int a = 0; a < s->n_axes && !rc; a++) {
        bhl_sweep_value vals[64];
        int n = bhl_sweep_probe_values(s, a, vals, 64);
        for (int k = 0; k < n && !rc; k++) {
            char *st, *mt;
            size_t sn, mn;
            if (bhl_sweep_probe_texts(s, a, &vals[k], &st, &sn, &mt, &mn, err, sizeof err)) {
                fprintf(stderr, "%s\n", err);
                rc = -1;
                break;
            }
            FILE *f1 = fopen(sp, "w"), *f2 = fopen(mp, "w");
            int wrote = f1 && f2 && fwrite(st, 1, sn, f1) == sn && fwrite(mt, 1, mn, f2) == mn;
            if (f1) fclose(f1);
            if (f2) fclose(f2);
            free(st);
            free(mt);
            if (!wrote) {
                fprintf(stderr, "bhlsim sweep: %s: cannot write\n", tmp);
                rc = -1;
                break;
            }
            sc = bhl_scenario_load(sp, err, sizeof err);
            m = sc ? bhl_model_load(mp, err, sizeof err) : NULL;
            if (m && bhl_scenario_check_machine(sc, m, err, sizeof err) != 0) {
                bhl_model_free(m);
                m = NULL;
            }
            if (!m) {
                char v[200];
                bhl_sweep_value_text(&vals[k], v, sizeof v);
                fprintf(stderr, "%s: axes[%d].%s: %s = %s: %s\n", s->file, a,
                        kinds[s->axes[a].kind], s->axes[a].name, v, after_file(err, tmp));
                rc = 1;
            }
            bhl_model_free(m);
            bhl_scenario_free(sc);
        }
    }
    bhl_rmtree(tmp);
    return rc ? -1 : 0;
}

/* ---------------------------------------------------------------- collecting */

typedef struct collector {
    bhl_store *db;
    double last_flush;
    int failed;
    char err[BHL_ERRLEN];
} collector;

static void on_done(void *user, long i, const bhl_case_record *rec)
{
    collector *c = user;
    if (c->failed) return;
    if (bhl_store_put(c->db, i, rec, c->err, sizeof c->err)) {
        c->failed = 1;
        return;
    }
    /* a transaction a second: each case's rows go in whole, a crash loses at most that much
     * (and the next collection puts it back from the case's files) */
    if (bhl_now() - c->last_flush > 1.0) {
        if (bhl_store_flush(c->db, c->err, sizeof c->err)) c->failed = 1;
        c->last_flush = bhl_now();
    }
}

/* every case's state from its files into the database; counts and the pending cases */
static int collect(const bhl_sweep *s, const char *dir, collector *c, long counts[4], long *pending,
                   long *n_pending)
{
    unsigned char *done = calloc((size_t)s->n_cases, 1);
    if (!done) return -1;
    memset(counts, 0, 4 * sizeof *counts);
    *n_pending = 0;
    int rc = bhl_store_done(c->db, done, c->err, sizeof c->err);
    for (long i = 0; i < s->n_cases && !rc; i++) {
        bhl_case_record rec;
        int st = bhl_sweep_case_state(dir, i, &rec);
        counts[st]++;
        if ((st == BHL_CASE_OK || st == BHL_CASE_FAILED) && !done[i])
            rc = bhl_store_put(c->db, i, &rec, c->err, sizeof c->err);
        if (st == BHL_CASE_PENDING || st == BHL_CASE_RUNNING) pending[(*n_pending)++] = i;
    }
    if (!rc) rc = bhl_store_flush(c->db, c->err, sizeof c->err);
    free(done);
    return rc;
}

/* exports, plots and the summary on stderr */
static int report(const bhl_sweep *s, const char *dir, collector *c, const long counts[4],
                  int quiet)
{
    if (bhl_store_export(c->db, dir, c->err, sizeof c->err)) return -1;
    if (counts[BHL_CASE_PENDING] + counts[BHL_CASE_RUNNING] == 0 && counts[BHL_CASE_OK] > 0 &&
        bhl_sweep_plots(s, c->db, dir, &app_stop, c->err, sizeof c->err))
        fprintf(stderr, "bhlsim sweep: plots: %s\n", c->err);
    if (quiet) return 0;
    long n = s->n_cases;
    fprintf(stderr,
            "sweep %s (%s): %ld cases: %ld done (%ld ok, %ld failed), %ld running, %ld "
            "pending\n",
            s->name, dir, n, counts[BHL_CASE_OK] + counts[BHL_CASE_FAILED], counts[BHL_CASE_OK],
            counts[BHL_CASE_FAILED], counts[BHL_CASE_RUNNING], counts[BHL_CASE_PENDING]);
    fprintf(stderr, "  database %s/sweep.db, CSV in %s/results/\n", dir, dir);
    if (counts[BHL_CASE_OK] > 0) {
        fprintf(stderr, "  pin-load envelope (largest peak over the cases):\n");
        bhl_store_print_envelope(c->db, stderr, c->err, sizeof c->err);
    }
    return 0;
}

/* ---------------------------------------------------------------- the verb */

static int run_sweep(const sweep_args *a, const bhl_sweep *s, const char *dir, const char *exe)
{
    collector c;
    memset(&c, 0, sizeof c);
    c.db = bhl_store_open(s, dir, 0, c.err, sizeof c.err);
    if (!c.db) {
        fprintf(stderr, "bhlsim sweep: %s\n", c.err);
        return APP_IO;
    }
    long counts[4], n_pending = 0;
    long *pending = malloc((size_t)s->n_cases * sizeof *pending);
    int code = APP_OK;
    if (!pending || collect(s, dir, &c, counts, pending, &n_pending)) {
        fprintf(stderr, "bhlsim sweep: %s\n", pending ? c.err : "out of memory");
        code = APP_IO;
        goto done;
    }
    long before = counts[BHL_CASE_OK] + counts[BHL_CASE_FAILED];
    if (a->slurm) {
        char live[512];
        int nl = bhl_slurm_live_jobs(dir, live, sizeof live);
        if (nl > 0) {
            fprintf(stderr,
                    "bhlsim sweep: %s: job %s is still queued or running (bhlsim sweep "
                    "--status %s; scancel %s stops it)\n",
                    dir, live, dir, live);
            code = APP_USAGE;
            goto done;
        }
        if (n_pending > 0) {
            bhl_slurm_opts so = {a->partition, a->cases_per_task, a->throttle,
                                 exe,          a->case_plots,     a->render};
            char job[64], err[BHL_ERRLEN + 256];
            long tasks = 0;
            int rc = bhl_slurm_submit(s, dir, pending, n_pending, &so, job, sizeof job, &tasks, err,
                                      sizeof err);
            if (rc != BHL_OK) {
                fprintf(stderr, "bhlsim sweep: %s\n", err);
                code = app_exit_code(rc);
                goto done;
            }
            fprintf(stderr,
                    "bhlsim sweep: submitted job %s: %ld cases in %ld array tasks "
                    "(bhlsim sweep --status %s)\n",
                    job, n_pending, tasks, dir);
            if (!a->wait) goto done;
            /* follow it: collect as cases finish, until the job is gone */
            double t0 = bhl_now();
            while (!app_stop) {
                struct timespec ts = {1, 0};
                nanosleep(&ts, NULL);
                int still = bhl_slurm_live_jobs(dir, live, sizeof live);
                if (collect(s, dir, &c, counts, pending, &n_pending)) break;
                if (!a->quiet) {
                    long d = counts[BHL_CASE_OK] + counts[BHL_CASE_FAILED];
                    double rate = (double)(d - before) / (bhl_now() - t0);
                    fprintf(stderr,
                            "%sjob %s: %ld/%ld done (%ld failed), %ld running, %.2f "
                            "cases/s%s",
                            app_stderr_tty() ? "\r" : "", job, d, s->n_cases,
                            counts[BHL_CASE_FAILED], counts[BHL_CASE_RUNNING], rate,
                            app_stderr_tty() ? "   " : "\n");
                }
                if (still <= 0) break;
            }
            if (!a->quiet && app_stderr_tty()) fputc('\n', stderr);
        }
    } else if (n_pending > 0) {
        bhl_sweep_exec x;
        memset(&x, 0, sizeof x);
        x.bhlsim = exe;
        x.dir = dir;
        x.jobs = (int)a->jobs;
        x.quiet = a->quiet;
        x.progress_tty = app_stderr_tty();
        x.case_plots = a->case_plots;
        x.render = a->render;
        x.stop = &app_stop;
        x.done = on_done;
        x.user = &c;
        x.total = s->n_cases;
        x.done_before = before;
        c.last_flush = bhl_now();
        char err[BHL_ERRLEN] = "";
        int rc = bhl_sweep_run_cases(s, &x, pending, n_pending, 1, err, sizeof err);
        if (bhl_store_flush(c.db, c.err, sizeof c.err) || c.failed) {
            fprintf(stderr, "bhlsim sweep: %s\n", c.err);
            code = APP_IO;
            goto done;
        }
        if (rc == BHL_EINTR) {
            fprintf(stderr,
                    "bhlsim sweep: interrupted: %ld cases finished, the rest run the next "
                    "time\n",
                    before + x.ran);
            code = APP_INTR;
            goto done;
        }
        if (rc != BHL_OK) {
            fprintf(stderr, "bhlsim sweep: %s\n", err);
            code = app_exit_code(rc);
            goto done;
        }
        if (collect(s, dir, &c, counts, pending, &n_pending)) {
            fprintf(stderr, "bhlsim sweep: %s\n", c.err);
            code = APP_IO;
            goto done;
        }
    }
    if (report(s, dir, &c, counts, a->quiet)) {
        fprintf(stderr, "bhlsim sweep: %s\n", c.err);
        code = APP_IO;
    } else if (!a->slurm || a->wait) {
        long left = counts[BHL_CASE_PENDING] + counts[BHL_CASE_RUNNING];
        if (left > 0) {
            fprintf(stderr,
                    "bhlsim sweep: %ld cases did not finish (killed or crashed: run the "
                    "same command again)\n",
                    left);
            code = app_stop ? APP_INTR : APP_SIM;
        }
    }
done:
    free(pending);
    bhl_store_close(c.db);
    return code;
}

/* --status DIR: what has finished, into the database */
static int status(const char *dir)
{
    char err[BHL_ERRLEN + 256];
    bhl_sweep *s = bhl_sweep_load_dir(dir, err, sizeof err);
    if (!s) {
        fprintf(stderr, "bhlsim sweep: --status %s\n", err);
        return APP_USAGE;
    }
    collector c;
    memset(&c, 0, sizeof c);
    long counts[4], n = 0, *pending = malloc((size_t)s->n_cases * sizeof *pending);
    int code = APP_OK;
    c.db = pending ? bhl_store_open(s, dir, 0, c.err, sizeof c.err) : NULL;
    if (!c.db || collect(s, dir, &c, counts, pending, &n) || report(s, dir, &c, counts, 0)) {
        fprintf(stderr, "bhlsim sweep: %s\n", c.err[0] ? c.err : "out of memory");
        code = APP_IO;
    } else {
        char live[512];
        int nl = bhl_slurm_live_jobs(dir, live, sizeof live);
        if (nl > 0) fprintf(stderr, "  slurm: job %s queued or running\n", live);
    }
    bhl_store_close(c.db);
    free(pending);
    bhl_sweep_free(s);
    return code;
}

/* --task DIR FILE T: one array task of a Slurm job */
static int task(const sweep_args *a, const char *exe)
{
    char err[BHL_ERRLEN + 256] = "";
    bhl_sweep *s = bhl_sweep_load_dir(a->task_dir, err, sizeof err);
    if (!s) {
        fprintf(stderr, "bhlsim sweep: --task %s\n", err);
        return APP_USAGE;
    }
    bhl_sweep_exec x;
    memset(&x, 0, sizeof x);
    x.bhlsim = exe;
    x.dir = a->task_dir;
    x.jobs = 1;
    x.quiet = 1;
    x.case_plots = a->case_plots;
    x.render = a->render;
    x.stop = &app_stop;
    int rc = bhl_slurm_task(s, a->task_file, a->task, &x, err, sizeof err);
    if (rc != BHL_OK)
        fprintf(stderr, "bhlsim sweep: task %ld: %s\n", a->task, err);
    else
        fprintf(stderr,
                "bhlsim sweep: task %ld: %ld cases run (%ld failed), %ld done before, "
                "%ld killed\n",
                a->task, x.ran, x.failed, x.skipped, x.crashed);
    bhl_sweep_free(s);
    return app_exit_code(rc);
}

int cmd_sweep(int argc, char **argv)
{
    sweep_args a;
    int pr = parse_args(argc, argv, &a);
    if (pr == 1) {
        help(stdout);
        return APP_OK;
    }
    if (pr) return APP_USAGE;
    /* the runs are this binary itself */
    char exe[PATH_MAX];
    if (!realpath("/proc/self/exe", exe)) {
        fprintf(stderr, "bhlsim sweep: cannot find the bhlsim binary: %s\n", strerror(errno));
        return APP_IO;
    }
    if (a.status) return status(a.status);
    if (a.task_dir) return task(&a, exe);
    char err[BHL_ERRLEN + 256];
    bhl_sweep *s = bhl_sweep_load(a.file, err, sizeof err);
    if (!s) {
        fprintf(stderr, "%s\n", err);
        return APP_USAGE;
    }
    int code = APP_OK;
    char out[BHL_PATH_MAX];
    if (a.out)
        snprintf(out, sizeof out, "%s", a.out);
    else
        snprintf(out, sizeof out, "out/%s", s->name);
    if (s->n_cases > BHL_SWEEP_CONFIRM_CASES && !a.yes) {
        fprintf(stderr, "%s: %ld cases (more than %ld): pass --yes to run them\n", a.file,
                s->n_cases, BHL_SWEEP_CONFIRM_CASES);
        code = APP_USAGE;
    } else if (a.render && bhl_sweep_render_check(a.render, s->n_cases)) {
        fprintf(stderr,
                "bhlsim sweep: --render-cases: \"%s\" is not a list of cases in [0, %ld] "
                "(0,4,10-12)\n",
                a.render, s->n_cases - 1);
        code = APP_USAGE;
    } else if (a.slurm && !bhl_slurm_available()) {
        fprintf(stderr, "bhlsim sweep: --slurm: sbatch and squeue are not on PATH\n");
        code = APP_IO;
    } else if (check_cases(s)) {
        code = APP_USAGE;
    }
    int created = 0;
    if (!code && !app_interrupted("sweep")) {
        int rc = bhl_sweep_dir_open(s, out, &app_stop, &created, err, sizeof err);
        if (rc != BHL_OK) {
            fprintf(stderr, "bhlsim sweep: --out %s\n", err);
            code = app_exit_code(rc);
        } else {
            code = run_sweep(&a, s, out, exe);
        }
    } else if (!code) {
        code = APP_INTR;
    }
    bhl_sweep_free(s);
    return code;
}
