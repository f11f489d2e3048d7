/* slurm.c: the Slurm executor (the only place sbatch and squeue are run).
 *
 * A submission writes DIR/slurm/job-K.cases (one line per array task: the case indices it
 * runs) and DIR/slurm/job-K.sh (`bhlsim sweep --task DIR job-K.cases --task-index
 * $SLURM_ARRAY_TASK_ID`), submits it as `sbatch --array=0-(T-1)[%THROTTLE]` and appends the job id
 * to DIR/slurm/jobs. A task runs its cases one after the other through the same runner as the local
 * pool (the cases' locks make a case run once even when jobs overlap); it never touches the
 * database: whoever collects (bhlsim sweep, --status) reads the cases' files. */
#include "sweep/sweep.h"

#include "bhl/bhl.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

extern char **environ;

/* Slurm's default MaxArraySize is 1001: at most 1000 tasks unless told otherwise */
#define DEFAULT_MAX_TASKS 1000

static int on_path(const char *prog)
{
    const char *p = getenv("PATH");
    if (!p || !*p) p = "/usr/bin:/bin";
    char path[BHL_PATH_MAX];
    while (*p) {
        const char *e = strchr(p, ':');
        size_t len = e ? (size_t)(e - p) : strlen(p);
        snprintf(path, sizeof path, "%.*s/%s", (int)len, p, prog);
        if (access(path, X_OK) == 0) return 1;
        p += len + (e ? 1 : 0);
    }
    return 0;
}

int bhl_slurm_available(void)
{
    return on_path("sbatch") && on_path("squeue");
}

/* run argv (from PATH), its stdout and stderr into out; the exit status, or -1 */
static int capture(char *const argv[], char *out, size_t n)
{
    int fd[2];
    if (pipe(fd) != 0) return -1;
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, fd[1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&fa, fd[1], STDERR_FILENO);
    posix_spawn_file_actions_addclose(&fa, fd[0]);
    posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    pid_t pid;
    int e = posix_spawnp(&pid, argv[0], &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    close(fd[1]);
    if (e != 0) {
        close(fd[0]);
        snprintf(out, n, "cannot run %s: %s", argv[0], strerror(e));
        return -1;
    }
    size_t k = 0;
    for (;;) {
        ssize_t got = read(fd[0], out + k, k + 1 < n ? n - 1 - k : 0);
        if (got < 0 && errno == EINTR) continue;
        if (got <= 0) {
            /* drain what does not fit */
            char sink[256];
            if (got == 0 && k + 1 >= n && read(fd[0], sink, sizeof sink) > 0) continue;
            break;
        }
        k += (size_t)got;
    }
    out[k] = '\0';
    close(fd[0]);
    int st;
    while (waitpid(pid, &st, 0) < 0)
        if (errno != EINTR) return -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* s quoted for sh: 'it'\''s' */
static void sh_quote(char *buf, size_t n, const char *s)
{
    size_t k = 0;
    if (n < 3) return;
    buf[k++] = '\'';
    for (; *s && k + 5 < n; s++) {
        if (*s == '\'') {
            memcpy(buf + k, "'\\''", 4);
            k += 4;
        } else {
            buf[k++] = *s;
        }
    }
    buf[k++] = '\'';
    buf[k] = '\0';
}

static int write_text(const char *path, const char *text, size_t len, int mode)
{
    bhl_afile a;
    if (bhl_afile_open(&a, path) != 0) return -1;
    if (fwrite(text, 1, len, a.f) != len) {
        bhl_afile_abort(&a);
        return -1;
    }
    if (fchmod(fileno(a.f), (mode_t)mode) != 0) {
        bhl_afile_abort(&a);
        return -1;
    }
    return bhl_afile_commit(&a);
}

/* the number of jobs submitted for DIR so far (lines of slurm/jobs) */
static int jobs_so_far(const char *sdir)
{
    char p[BHL_PATH_MAX + 32], line[256];
    snprintf(p, sizeof p, "%s/jobs", sdir);
    FILE *f = fopen(p, "r");
    int n = 0;
    if (!f) return 0;
    while (fgets(line, sizeof line, f)) n++;
    fclose(f);
    return n;
}

int bhl_slurm_submit(const bhl_sweep *s, const char *dir, const long *pending, long n,
                     const bhl_slurm_opts *o, char *job, size_t jobn, long *tasks, char *err,
                     size_t errlen)
{
    char adir[PATH_MAX], sdir[PATH_MAX + 16], p[PATH_MAX + 64];
    if (!realpath(dir, adir)) return snprintf(err, errlen, "%s: %s", dir, strerror(errno)), BHL_EIO;
    snprintf(sdir, sizeof sdir, "%s/slurm", adir);
    if (mkdir(sdir, 0777) != 0 && errno != EEXIST)
        return snprintf(err, errlen, "%s: cannot create: %s", sdir, strerror(errno)), BHL_EIO;
    int k = jobs_so_far(sdir) + 1;
    long per =
        o->cases_per_task > 0 ? o->cases_per_task : (n + DEFAULT_MAX_TASKS - 1) / DEFAULT_MAX_TASKS;
    if (per < 1) per = 1;
    long t = (n + per - 1) / per;
    /* the case list: task j runs cases [j*per, (j+1)*per) of the pending ones */
    size_t cap = (size_t)n * 12 + (size_t)t + 16, len = 0;
    char *list = malloc(cap);
    if (!list) return snprintf(err, errlen, "out of memory"), BHL_ENOMEM;
    for (long j = 0; j < t; j++) {
        for (long c = j * per; c < n && c < (j + 1) * per; c++)
            len += (size_t)snprintf(list + len, cap - len, "%s%ld", c > j * per ? " " : "",
                                    pending[c]);
        list[len++] = '\n';
    }
    snprintf(p, sizeof p, "%s/job-%d.cases", sdir, k);
    int rc = write_text(p, list, len, 0644);
    free(list);
    if (rc) return snprintf(err, errlen, "%s: cannot write: %s", p, strerror(errno)), BHL_EIO;
    /* the batch script */
    char qb[PATH_MAX * 2], qd[PATH_MAX * 2], qc[PATH_MAX * 2], qr[256] = "", script[PATH_MAX * 8];
    sh_quote(qb, sizeof qb, o->bhlsim);
    sh_quote(qd, sizeof qd, adir);
    sh_quote(qc, sizeof qc, p);
    if (o->render) sh_quote(qr, sizeof qr, o->render);
    int sl = snprintf(script, sizeof script,
                      "#!/bin/sh\n"
                      "# bhlsim sweep %s, job %d: %ld cases in %ld tasks of at most %ld "
                      "(written by bhlsim sweep)\n"
                      "exec %s sweep --task %s %s --task-index \"$SLURM_ARRAY_TASK_ID\"%s%s%s\n",
                      s->name, k, n, t, per, qb, qd, qc, o->case_plots ? " --case-plots" : "",
                      o->render ? " --render-cases " : "", qr);
    snprintf(p, sizeof p, "%s/job-%d.sh", sdir, k);
    if (write_text(p, script, (size_t)sl, 0755))
        return snprintf(err, errlen, "%s: cannot write: %s", p, strerror(errno)), BHL_EIO;
    /* sbatch */
    char array[64], name[96], output[PATH_MAX + 64], part[128], out[4096];
    if (o->throttle > 0)
        snprintf(array, sizeof array, "--array=0-%ld%%%ld", t - 1, o->throttle);
    else
        snprintf(array, sizeof array, "--array=0-%ld", t - 1);
    snprintf(name, sizeof name, "--job-name=bhlsim-%s", s->name);
    snprintf(output, sizeof output, "--output=%s/job-%d-%%a.log", sdir, k);
    char chdir_opt[PATH_MAX + 16];
    snprintf(chdir_opt, sizeof chdir_opt, "--chdir=%s", adir);
    char *argv[10];
    int a = 0;
    argv[a++] = (char *)"sbatch";
    argv[a++] = (char *)"--parsable";
    argv[a++] = array;
    argv[a++] = name;
    argv[a++] = output;
    argv[a++] = chdir_opt;
    if (o->partition) {
        snprintf(part, sizeof part, "--partition=%s", o->partition);
        argv[a++] = part;
    }
    argv[a++] = p;
    argv[a] = NULL;
    int st = capture(argv, out, sizeof out);
    out[strcspn(out, "\n")] = '\0';
    char *semi = strchr(out, ';'); /* "ID;cluster" */
    if (semi) *semi = '\0';
    int numeric = out[0] != '\0';
    for (const char *c = out; *c; c++)
        if (*c < '0' || *c > '9') numeric = 0;
    if (st != 0 || !numeric) {
        snprintf(err, errlen, "sbatch failed: %s", out[0] ? out : "no job id");
        return BHL_EIO;
    }
    snprintf(job, jobn, "%s", out);
    *tasks = t;
    /* the job, remembered for --status and the next submission */
    char line[256];
    int ll = snprintf(line, sizeof line, "%d %s %ld %ld %ld\n", k, out, t, n, per);
    snprintf(p, sizeof p, "%s/jobs", sdir);
    int fd = open(p, O_WRONLY | O_CREAT | O_APPEND | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (fd < 0 || write(fd, line, (size_t)ll) != ll) {
        if (fd >= 0) close(fd);
        snprintf(err, errlen, "%s: cannot write (job %s was submitted): %s", p, out,
                 strerror(errno));
        return BHL_EIO;
    }
    close(fd);
    return BHL_OK;
}

int bhl_slurm_live_jobs(const char *dir, char *ids, size_t n)
{
    ids[0] = '\0';
    char p[BHL_PATH_MAX + 32], line[256];
    snprintf(p, sizeof p, "%s/slurm/jobs", dir);
    FILE *f = fopen(p, "r");
    if (!f) return 0;
    if (!on_path("squeue")) {
        fclose(f);
        return -1;
    }
    int live = 0;
    while (fgets(line, sizeof line, f)) {
        int k;
        char id[64];
        if (sscanf(line, "%d %63s", &k, id) != 2) continue;
        char jopt[80], out[4096];
        snprintf(jopt, sizeof jopt, "--jobs=%s", id);
        char *argv[] = {(char *)"squeue", (char *)"--noheader", jopt, (char *)"--format=%i", NULL};
        int st = capture(argv, out, sizeof out);
        if (st == 0 && out[strspn(out, " \n")]) {
            size_t l = strlen(ids);
            snprintf(ids + l, n - l, "%s%s", l ? " " : "", id);
            live++;
        }
    }
    fclose(f);
    return live;
}

int bhl_slurm_task(const bhl_sweep *s, const char *cases_file, long task, bhl_sweep_exec *x,
                   char *err, size_t errlen)
{
    FILE *f = fopen(cases_file, "r");
    if (!f) return snprintf(err, errlen, "%s: %s", cases_file, strerror(errno)), BHL_EINVAL;
    /* line `task` (lines are at most a few MB: K cases of ~8 digits) */
    size_t cap = 0;
    char *line = NULL;
    ssize_t got = -1;
    for (long j = 0; j <= task; j++) {
        got = getline(&line, &cap, f);
        if (got < 0) break;
    }
    fclose(f);
    if (got < 0) {
        free(line);
        return snprintf(err, errlen, "%s: has no task %ld", cases_file, task), BHL_EINVAL;
    }
    long n = 0, *list = malloc(((size_t)got / 2 + 2) * sizeof *list);
    if (!list) {
        free(line);
        return snprintf(err, errlen, "out of memory"), BHL_ENOMEM;
    }
    char *p = line;
    for (;;) {
        char *end;
        long i = strtol(p, &end, 10);
        if (end == p) break;
        list[n++] = i;
        p = end;
    }
    free(line);
    for (long j = 0; j < n; j++)
        if (list[j] < 0 || list[j] >= s->n_cases) {
            snprintf(err, errlen, "%s: task %ld: case %ld is not in the sweep", cases_file, task,
                     list[j]);
            free(list);
            return BHL_EINVAL;
        }
    int rc = bhl_sweep_run_cases(s, x, list, n, 0, err, errlen);
    free(list);
    return rc;
}
