/* sweep.h: bhlsim sweep: many variants of one scenario, run on the cores of this machine or as a
 * Slurm job array, collected into one SQLite database (docs/sweeps.md).
 *
 *   spec.c    the sweep file: base scenario and machine, axes, combinations (grid, Latin
 *             hypercube), the cases' values and their scenario and machine texts
 *   dir.c     the sweep's output directory: created like every output, continued only when it
 *             holds this sweep and nothing bhlsim did not write; a case's state from its files
 *   exec.c    running cases: claimed by a lock, `bhlsim run` on the case's files, a record of
 *             how it ended; the local pool of worker processes and the Slurm task's loop
 *   slurm.c   sbatch, squeue (the only place they are run)
 *   store.c   the database (the only file that includes sqlite3.h): cases, results, pins,
 *             the envelope, CSV exports
 *   report.c  plots of results against one or two axes (through src/common/plot.c)
 *
 * The library never exits; it prints only progress (exec.c, when asked) and returns messages.
 */
#ifndef BHL_SWEEP_SWEEP_H
#define BHL_SWEEP_SWEEP_H

#include "common/json.h"
#include "common/util.h"

#include <signal.h>
#include <stddef.h>

#define BHL_SWEEP_MAX_AXES       16
#define BHL_SWEEP_MAX_VALUES     100000 /* values of one listed or ranged axis */
#define BHL_SWEEP_MAX_PLOTS      16
#define BHL_SWEEP_CONFIRM_CASES  100000L   /* more cases need --yes */
#define BHL_SWEEP_MAX_CASES      10000000L /* never more (the database, the directory) */
#define BHL_SWEEP_MAX_SAMPLES    2000000L  /* Latin hypercube samples */
#define BHL_SWEEP_FILE_MAX_BYTES (16u << 20)

enum { BHL_SWEEP_SCENARIO = 0, BHL_SWEEP_MACHINE = 1 };            /* which file an axis edits */
enum { BHL_SWEEP_SET = 0, BHL_SWEEP_SCALE = 1 };                   /* what it does there */
enum { BHL_SWEEP_NUM = 0, BHL_SWEEP_STR = 1, BHL_SWEEP_BOOL = 2 }; /* its values */
enum { BHL_SWEEP_LIST = 0, BHL_SWEEP_RANGE = 1, BHL_SWEEP_RANDOM = 2 }; /* how they are given */

typedef struct bhl_sweep_axis {
    char name[64]; /* the column in the database */
    char key[200]; /* key path in the file */
    int file, op, type, kind;
    int n;         /* values (list, range; random in a grid: its samples) */
    double *num;   /* n numbers (NUM, BOOL) */
    char **str;    /* n strings (STR) */
    double lo, hi; /* RANDOM: uniform on [lo, hi) */
} bhl_sweep_axis;

typedef struct bhl_sweep_plot {
    char result[200]; /* a results key (summary.json path): "end_of_stroke_s" */
    char x[64];       /* an axis */
    char lines[64];   /* optional: one line per value of this axis */
    char y[64];       /* optional: a heat map over x and y */
    char file[96];    /* results/NAME.png */
} bhl_sweep_plot;

typedef struct bhl_sweep {
    char file[BHL_PATH_MAX]; /* the sweep file as given */
    char name[64];
    char scenario_path[BHL_PATH_MAX]; /* the base scenario and machine, resolved */
    char machine_path[BHL_PATH_MAX];
    char inputs_csv[BHL_PATH_MAX];   /* the recorded inputs the scenario names ("": inline) */
    bhl_jreader *sweep;              /* the sweep file, normalised (base paths into DIR/base) */
    bhl_jreader *scenario, *machine; /* the bases, normalised (machine.json, inputs.csv, an
                                      * absolute mesh_dir) */
    int sampled;                     /* 0: grid, 1: Latin hypercube */
    long samples;
    unsigned long long seed;
    int n_axes;
    bhl_sweep_axis axes[BHL_SWEEP_MAX_AXES];
    long n_cases;
    unsigned *perm; /* sampled: n_axes permutations of n_cases strata */
    int n_plots;
    bhl_sweep_plot plots[BHL_SWEEP_MAX_PLOTS];
    char identity[65]; /* SHA-256 of what decides the cases */
} bhl_sweep;

/* one axis' value in one case */
typedef struct bhl_sweep_value {
    int type; /* BHL_SWEEP_NUM, _STR, _BOOL */
    double num;
    const char *str;
    double u; /* sampled: the unit coordinate in [0, 1) it came from; grid: -1 */
} bhl_sweep_value;

/* read and check a sweep file and its bases; NULL with "FILE: key.path: reason" */
bhl_sweep *bhl_sweep_load(const char *file, char *err, size_t errlen);
void bhl_sweep_free(bhl_sweep *s);

/* axis a's value in case i (0 <= i < n_cases) */
void bhl_sweep_value_of(const bhl_sweep *s, long i, int a, bhl_sweep_value *v);
/* the value as text: numbers in their shortest exact form */
void bhl_sweep_value_text(const bhl_sweep_value *v, char *buf, size_t n);
/* the case's parameters as a JSON object {"axis": value, ...} */
void bhl_sweep_params_json(const bhl_sweep *s, long i, char *buf, size_t n);

/* the scenario and machine texts of case i (malloc'ed); 0, or -1 with the message */
int bhl_sweep_case_texts(const bhl_sweep *s, long i, char **scenario, size_t *slen, char **machine,
                         size_t *mlen, char *err, size_t errlen);

/* checking before anything runs: the values of axis a worth loading alone (every listed value
 * up to a limit, a range's ends, a random axis' bounds): their count */
int bhl_sweep_probe_values(const bhl_sweep *s, int a, bhl_sweep_value *out, int max);
/* the base texts with only axis a set to v */
int bhl_sweep_probe_texts(const bhl_sweep *s, int a, const bhl_sweep_value *v, char **scenario,
                          size_t *slen, char **machine, size_t *mlen, char *err, size_t errlen);

/* s appended to buf as a JSON string (quoted, escaped) */
void bhl_sweep_json_string(char *buf, size_t n, const char *s);

/* the shortest "%.Ng" that reads back as v (N = 1..17) */
void bhl_sweep_num_text(double v, char *buf, size_t n);

/* ---- the directory (dir.c) ---- */

/* what the sweep writes into DIR (and its temporaries): 1 when rel (relative to DIR, of type
 * 'f' or 'd') is one of those */
int bhl_sweep_owns(const char *rel, char type, void *unused);

/* the directory of case i: cases/NNNNNN */
void bhl_sweep_case_dir(long i, char *buf, size_t n);

/* how a case stands, from its files */
enum { BHL_CASE_PENDING = 0, BHL_CASE_OK = 1, BHL_CASE_FAILED = 2, BHL_CASE_RUNNING = 3 };
/* a case's record (cases/N/result.json; a complete output without one: read from its
 * summary.json) */
typedef struct bhl_case_record {
    int state;
    int exit_code;
    char message[512];
    double wall_s; /* of the run (-1 unknown) */
    char scenario_sha[65], machine_sha[65];
    char verb[16]; /* run or render */
} bhl_case_record;
int bhl_sweep_case_state(const char *dir, long i, bhl_case_record *rec);

/* a new sweep directory: DIR created (bhl_out_begin / commit) with the normalised sweep, its
 * bases and an empty database; or continued when it holds this sweep.  BHL_OK, BHL_EINVAL
 * ("DIR: reason": not ours, another sweep), BHL_EIO */
int bhl_sweep_dir_open(const bhl_sweep *s, const char *dir, volatile sig_atomic_t *stop,
                       int *created, char *err, size_t errlen);
/* is DIR a sweep directory; its sweep read back from it (DIR/sweep.json); NULL with why */
bhl_sweep *bhl_sweep_load_dir(const char *dir, char *err, size_t errlen);

/* ---- running cases (exec.c) ---- */

typedef struct bhl_sweep_exec {
    const char *bhlsim;      /* the bhlsim binary (/proc/self/exe resolved) */
    const char *dir;         /* the sweep directory */
    int jobs;                /* worker processes */
    int quiet, progress_tty; /* progress: none, a line updated in place, or lines */
    int case_plots;          /* run each case with its plots */
    const char *render;      /* NULL: run every case; "all" or "0,3,10-12": render those */
    volatile sig_atomic_t *stop;
    /* called for every case that ended (OK or FAILED), in the process that ran it */
    void (*done)(void *user, long i, const bhl_case_record *rec);
    void *user;
    /* the progress text, for the program to show (the library never prints): a line, or with
     * progress_tty a "\r..." that updates the line in place; NULL: no progress */
    void (*say)(void *user, const char *text);
    long total, done_before; /* for the progress line: cases in all, done before this */
    /* what happened, for the caller's summary */
    long ran, ok, failed, crashed, skipped;
} bhl_sweep_exec;

/* run the listed cases (indices; NULL: all of them) that are not done and not claimed by
 * another process; with jobs > 1 in a pool of that many processes.  Cases claimed elsewhere
 * are waited for when wait_claimed is set.  BHL_OK, BHL_EINTR (stopped), BHL_EIO */
int bhl_sweep_run_cases(const bhl_sweep *s, bhl_sweep_exec *x, const long *cases, long n,
                        int wait_claimed, char *err, size_t errlen);

/* is case i of the render selection */
int bhl_sweep_render_selected(const char *sel, long i);
/* check a render selection ("all", "0,3,10-12"); 0 or -1 */
int bhl_sweep_render_check(const char *sel, long n_cases);

/* ---- Slurm (slurm.c) ---- */

typedef struct bhl_slurm_opts {
    const char *partition; /* NULL: the cluster's default */
    long cases_per_task;   /* 0: ceil(pending / 1000) */
    long throttle;         /* at most this many tasks at once (0: no limit) */
    const char *bhlsim;    /* the binary the tasks run (absolute) */
    int case_plots;
    const char *render;
} bhl_slurm_opts;

/* is sbatch on PATH */
int bhl_slurm_available(void);
/* submit the pending cases as one job array; its id in job (text) */
int bhl_slurm_submit(const bhl_sweep *s, const char *dir, const long *pending, long n,
                     const bhl_slurm_opts *o, char *job, size_t jobn, long *tasks, char *err,
                     size_t errlen);
/* the jobs submitted for DIR that are still queued or running (squeue): their count, and
 * their ids (space separated) in ids; -1 when squeue cannot be asked */
int bhl_slurm_live_jobs(const char *dir, char *ids, size_t n);
/* a task of the array: run its line of the job's case list */
int bhl_slurm_task(const bhl_sweep *s, const char *cases_file, long task, bhl_sweep_exec *x,
                   char *err, size_t errlen);

/* ---- the database (store.c) ---- */

typedef struct bhl_store bhl_store;

/* DIR/sweep.db opened (created with its schema and the cases when `create`) */
bhl_store *bhl_store_open(const bhl_sweep *s, const char *dir, int create, char *err,
                          size_t errlen);
void bhl_store_close(bhl_store *db);
/* one case's outcome into the database (inside the current batch: bhl_store_flush commits) */
int bhl_store_put(bhl_store *db, long i, const bhl_case_record *rec, char *err, size_t errlen);
/* commit what was put since the last flush; 0 or -1 */
int bhl_store_flush(bhl_store *db, char *err, size_t errlen);
/* cases the database holds as done (OK or FAILED): 1 per case in done[] (n_cases) */
int bhl_store_done(bhl_store *db, unsigned char *done, char *err, size_t errlen);
/* results/cases.csv, results.csv, pins.csv, envelope.csv (written atomically) */
int bhl_store_export(bhl_store *db, const char *dir, char *err, size_t errlen);
/* the envelope printed: for every pin the largest peak load, its case and its parameters */
int bhl_store_print_envelope(bhl_store *db, FILE *f, char *err, size_t errlen);
/* the points of a plot: (x, [y,] value) of every OK case that has the result, sorted by
 * (lines or y, x); malloc'ed arrays; 0 or -1 */
typedef struct bhl_store_points {
    long n;
    double *x, *y, *v; /* y: the lines axis or the map's y axis (NULL for neither) */
} bhl_store_points;
int bhl_store_points_get(bhl_store *db, const bhl_sweep *s, const bhl_sweep_plot *p,
                         bhl_store_points *pts, char *err, size_t errlen);
void bhl_store_points_free(bhl_store_points *pts);

/* ---- reports (report.c) ---- */

/* every plot of the sweep (results/NAME.png); 0 or -1 with the message */
int bhl_sweep_plots(const bhl_sweep *s, bhl_store *db, const char *dir, volatile sig_atomic_t *stop,
                    char *err, size_t errlen);
/* check a plot against the sweep's axes: 0 or -1 with the message */
int bhl_sweep_plot_check(const bhl_sweep *s, const bhl_sweep_plot *p, char *err, size_t errlen);

#endif
