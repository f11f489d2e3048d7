/* fault_walk.c: the numeric fault families.  Every numeric leaf of a file (the machine
 * description, a scenario, a recorded-input CSV) is set in turn to one kind of bad value and
 * `bhlsim run` is started on it:
 *
 *   nan       NaN       (not a JSON literal: a parse error at the token's line and column)
 *   inf       1e999     (+Inf once parsed)
 *   ninf      -1e999    (-Inf)
 *   zero      0
 *   negative  -v (v > 0), -1 (v = 0), 2v (v < 0)
 *   huge      1e300
 *
 * and the answer is checked:
 *   - never a signal, never a hang (60 s per case);
 *   - exit 2: exactly one line on stderr, "FILE: KEY...: reason" naming the mutated file and
 *     the mutated key (nan: "FILE: line L, column C: invalid JSON" at the token; inf, ninf,
 *     huge: the mutated key itself, since every range is finite).  zero and negative may also
 *     be refused by a check that relates the key to others: the message must then name a key
 *     path that exists in the file;
 *   - exit 0 (the value is legitimately in range): the run completed, nothing on stderr;
 *   - exit 3: "bhlsim run: simulation failed: ..." and the state dump;
 *   - nothing lost: a refused or failed run leaves no output directory and no temporary;
 *   - the walk itself: no kind but nan may produce "invalid JSON" (it found real numbers).
 * Leaves of the machine's "shape" blocks are tools/meshgen's inputs, which the library does
 * not read: they must be accepted (`bhlsim check`, exit 0), except nan.
 *
 * usage: fault_walk FAMILY KIND BHLSIM SOURCE_DIR WORK_DIR
 *        FAMILY: machine | scenario | csv
 */
#include <dirent.h>
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#define CASE_TIMEOUT_S 60
#define MAX_LEAVES     4096
#define MAX_PATHS      8192

typedef struct leaf {
    size_t off, len; /* the number's bytes in the file */
    char path[256];  /* full path as the reader names it: a.b[0][1] */
    char key[256];   /* the deepest object key: a.b */
    int line, col;   /* 1-based position of the token */
    int shape;       /* inside a "shape" block (tools/meshgen input, not read by bhlsim) */
} leaf;

static leaf leaves[MAX_LEAVES];
static int n_leaves;
static char *paths[MAX_PATHS]; /* every object and key path of the file */
static int n_paths;

/* ---------------------------------------------------------------- files */

static char *slurp(const char *path, size_t *len)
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

static int spit(const char *path, const char *data, size_t n)
{
    FILE *f = fopen(path, "wb");
    if (!f) return -1;
    size_t w = fwrite(data, 1, n, f);
    return fclose(f) == 0 && w == n ? 0 : -1;
}

static int copy_file(const char *from, const char *to)
{
    size_t n;
    char *b = slurp(from, &n);
    int rc = b ? spit(to, b, n) : -1;
    free(b);
    return rc;
}

static void rmtree(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d) {
        unlink(dir);
        return;
    }
    struct dirent *e;
    while ((e = readdir(d))) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
        char p[1200];
        snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
        struct stat st;
        if (lstat(p, &st) == 0 && S_ISDIR(st.st_mode))
            rmtree(p);
        else
            unlink(p);
    }
    closedir(d);
    rmdir(dir);
}

/* a name in dir starting with prefix (a temporary left behind); "" when none */
static int find_prefixed(const char *dir, const char *prefix, char *found, size_t n)
{
    DIR *d = opendir(dir);
    if (!d) return 0;
    struct dirent *e;
    int hit = 0;
    while ((e = readdir(d)))
        if (!strncmp(e->d_name, prefix, strlen(prefix))) {
            snprintf(found, n, "%s", e->d_name);
            hit = 1;
            break;
        }
    closedir(d);
    return hit;
}

/* mkdir -p */
static int mkdirs(const char *dir)
{
    char p[1200];
    snprintf(p, sizeof p, "%s", dir);
    for (char *q = p + 1; *q; q++)
        if (*q == '/') {
            *q = '\0';
            mkdir(p, 0755);
            *q = '/';
        }
    return mkdir(p, 0755) == 0 || errno == EEXIST ? 0 : -1;
}

/* ---------------------------------------------------------------- the JSON walk */

static const char *T;
static size_t N, P;

static void add_path(const char *p)
{
    for (int i = 0; i < n_paths; i++)
        if (!strcmp(paths[i], p)) return;
    if (n_paths < MAX_PATHS) paths[n_paths++] = strdup(p);
}

static int known_path(const char *p)
{
    for (int i = 0; i < n_paths; i++)
        if (!strcmp(paths[i], p)) return 1;
    return 0;
}

static void ws(void)
{
    while (P < N && (T[P] == ' ' || T[P] == '\n' || T[P] == '\r' || T[P] == '\t')) P++;
}

static void position(size_t off, int *line, int *col)
{
    *line = 1, *col = 1;
    for (size_t i = 0; i < off; i++) {
        if (T[i] == '\n')
            (*line)++, *col = 1;
        else
            (*col)++;
    }
}

/* a string token at P; its contents into out (escapes kept as is) */
static int string(char *out, size_t n)
{
    if (T[P] != '"') return -1;
    size_t k = 0;
    for (P++; P < N && T[P] != '"'; P++) {
        if (T[P] == '\\') {
            if (k + 1 < n) out[k++] = T[P];
            P++;
        }
        if (k + 1 < n) out[k++] = T[P];
    }
    if (out) out[k < n ? k : n - 1] = '\0';
    if (P >= N) return -1;
    P++;
    return 0;
}

static int value(const char *path, const char *key, int shape);

static int object(const char *path, int shape)
{
    P++; /* { */
    ws();
    if (T[P] == '}') return P++, 0;
    for (;;) {
        char name[128], sub[256];
        ws();
        if (string(name, sizeof name)) return -1;
        ws();
        if (T[P++] != ':') return -1;
        ws();
        snprintf(sub, sizeof sub, "%s%s%s", path, path[0] ? "." : "", name);
        add_path(sub);
        if (value(sub, sub, shape || !strcmp(name, "shape"))) return -1;
        ws();
        if (T[P] == ',') {
            P++;
            continue;
        }
        if (T[P] == '}') return P++, 0;
        return -1;
    }
}

static int array(const char *path, const char *key, int shape)
{
    P++; /* [ */
    ws();
    if (T[P] == ']') return P++, 0;
    for (int i = 0;; i++) {
        char sub[256];
        snprintf(sub, sizeof sub, "%s[%d]", path, i);
        ws();
        if (value(sub, key, shape)) return -1;
        ws();
        if (T[P] == ',') {
            P++;
            continue;
        }
        if (T[P] == ']') return P++, 0;
        return -1;
    }
}

static int value(const char *path, const char *key, int shape)
{
    ws();
    if (P >= N) return -1;
    char c = T[P];
    if (c == '{') return object(path, shape);
    if (c == '[') return array(path, key, shape);
    if (c == '"') return string(NULL, 0);
    if (c == '-' || (c >= '0' && c <= '9')) {
        size_t s = P;
        while (P < N && strchr("+-0123456789.eE", T[P])) P++;
        if (n_leaves >= MAX_LEAVES) return -1;
        leaf *l = &leaves[n_leaves++];
        l->off = s;
        l->len = P - s;
        snprintf(l->path, sizeof l->path, "%s", path);
        snprintf(l->key, sizeof l->key, "%s", key);
        position(s, &l->line, &l->col);
        l->shape = shape;
        return 0;
    }
    static const char *lit[] = {"true", "false", "null"};
    for (int i = 0; i < 3; i++)
        if (!strncmp(T + P, lit[i], strlen(lit[i]))) return P += strlen(lit[i]), 0;
    return -1;
}

/* ---------------------------------------------------------------- the CSV walk */

static const char *csv_column[4] = {"t_s", "throttle", "lift_spool_mm", "bucket_spool_mm"};

static int walk_csv(void)
{
    int line = 1;
    size_t p = 0;
    while (p < N && T[p] != '\n') p++; /* the header */
    while (p < N) {
        p++, line++;
        if (p >= N) break;
        for (int k = 0; k < 4; k++) {
            size_t s = p;
            while (p < N && T[p] != ',' && T[p] != '\n') p++;
            if (n_leaves >= MAX_LEAVES) return -1;
            leaf *l = &leaves[n_leaves++];
            l->off = s;
            l->len = p - s;
            snprintf(l->path, sizeof l->path, "line %d %s", line, csv_column[k]);
            snprintf(l->key, sizeof l->key, "%d", line);
            l->line = line;
            l->col = (int)k;
            l->shape = 0;
            if (k < 3) p++;
        }
    }
    return 0;
}

/* ---------------------------------------------------------------- running bhlsim */

static volatile pid_t child;
static volatile sig_atomic_t timed_out;

static void on_alarm(int sig)
{
    (void)sig;
    timed_out = 1;
    if (child > 0) kill(child, SIGKILL);
}

/* run argv with stderr to err_path; the exit code, or -signal, or -1000 on a timeout */
static int run(char *const argv[], const char *err_path)
{
    timed_out = 0;
    fflush(stdout);
    fflush(stderr);
    pid_t pid = fork();
    if (pid < 0) return -2000;
    if (pid == 0) {
        FILE *e = freopen(err_path, "w", stderr);
        FILE *o = freopen("/dev/null", "w", stdout);
        (void)e, (void)o;
        execv(argv[0], argv);
        _exit(127);
    }
    child = pid;
    alarm(CASE_TIMEOUT_S);
    int st = 0;
    while (waitpid(pid, &st, 0) < 0 && errno == EINTR) {
    }
    alarm(0);
    child = 0;
    if (timed_out) return -1000;
    if (WIFSIGNALED(st)) return -WTERMSIG(st);
    return WEXITSTATUS(st);
}

/* ---------------------------------------------------------------- the verdicts */

static int count_lines(const char *s)
{
    int n = 0;
    for (; *s; s++) n += *s == '\n';
    return n;
}

/* does msg name `key` of `file` directly: "FILE: KEY:" or "FILE: KEY[" */
static int names_key(const char *msg, const char *file, const char *key)
{
    size_t fl = strlen(file), kl = strlen(key);
    if (strncmp(msg, file, fl) || strncmp(msg + fl, ": ", 2)) return 0;
    const char *k = msg + fl + 2;
    return !strncmp(k, key, kl) && (k[kl] == ':' || k[kl] == '[');
}

/* does msg name some key path of the file: "FILE: PATH: reason" (PATH[i]... allowed) */
static int names_related(const char *msg, const char *file, char *named, size_t n)
{
    size_t fl = strlen(file);
    if (strncmp(msg, file, fl) || strncmp(msg + fl, ": ", 2)) return 0;
    const char *k = msg + fl + 2, *colon = strstr(k, ": ");
    if (!colon) return 0;
    size_t len = (size_t)(colon - k);
    const char *br = memchr(k, '[', len);
    if (br) len = (size_t)(br - k);
    snprintf(named, n, "%.*s", (int)len, k);
    return known_path(named);
}

static const char *kinds[] = {"nan", "inf", "ninf", "zero", "negative", "huge"};

static void mutation(const char *kind, const char *orig, size_t len, int csv, char *out, size_t n)
{
    if (!strcmp(kind, "nan"))
        snprintf(out, n, "NaN");
    else if (!strcmp(kind, "inf"))
        snprintf(out, n, "1e999");
    else if (!strcmp(kind, "ninf"))
        snprintf(out, n, "-1e999");
    else if (!strcmp(kind, "zero"))
        snprintf(out, n, "0");
    else if (!strcmp(kind, "huge"))
        snprintf(out, n, "1e300");
    else {
        char num[64];
        snprintf(num, sizeof num, "%.*s", (int)len, orig);
        double v = strtod(num, NULL);
        if (v > 0)
            snprintf(out, n, "-%s", num);
        else if (v == 0)
            snprintf(out, n, "-1");
        else
            snprintf(out, n, "%.17g", 2 * v);
    }
    (void)csv;
}

/* what the walk needs to know, shared by the workers */
typedef struct ctx {
    int fam; /* 0 machine, 1 scenario, 2 csv */
    const char *family, *kind, *bhlsim;
    const char *text; /* the good file */
    size_t len;
} ctx;

/* the files of one worker's directory */
typedef struct wfiles {
    char dir[1100], target[1200], scenario[1200], out[1200], errf[1200];
} wfiles;

enum { C_DIRECT, C_RELATED, C_OK, C_SIM, C_SHAPE, C_COUNT };

/* one case: mutate leaf i, run bhlsim, judge; the verdict line into line, the category */
static int run_case(const ctx *c, const wfiles *w, int i, char *line, size_t ln, int *cat)
{
    const leaf *l = &leaves[i];
    const char *kind = c->kind;
    char repl[64], orig[64];
    mutation(kind, c->text + l->off, l->len, c->fam == 2, repl, sizeof repl);
    snprintf(orig, sizeof orig, "%.*s", (int)l->len, c->text + l->off);
    size_t rl = strlen(repl), n = c->len - l->len + rl;
    char *bad = malloc(n + 1);
    memcpy(bad, c->text, l->off);
    memcpy(bad + l->off, repl, rl);
    memcpy(bad + l->off + rl, c->text + l->off + l->len, c->len - l->off - l->len);
    int wrote = spit(w->target, bad, n);
    free(bad);
    if (wrote) {
        snprintf(line, ln, "FAIL %s/%s %s: cannot write %s", c->family, kind, l->path, w->target);
        return 1;
    }
    char *run_argv[] = {(char *)c->bhlsim, "run",        (char *)w->scenario, "--out",
                        (char *)w->out,    "--no-plots", "--quiet",           NULL};
    char *check_argv[] = {(char *)c->bhlsim, "check", (char *)w->target, NULL};
    int use_check = c->fam == 0 && l->shape;
    int rc = run(use_check ? check_argv : run_argv, w->errf);
    char *msg = slurp(w->errf, NULL);
    if (!msg) msg = strdup("");
    char mline[600];
    snprintf(mline, sizeof mline, "%.*s", (int)strcspn(msg, "\n"), msg);
    char verdict[900] = "", problem[900] = "", named[256];
    int strict = !strcmp(kind, "nan") || !strcmp(kind, "inf") || !strcmp(kind, "ninf") ||
                 !strcmp(kind, "huge");
    *cat = C_DIRECT;
    if (rc == -1000) {
        snprintf(problem, sizeof problem, "no answer within %d s (hung)", CASE_TIMEOUT_S);
    } else if (rc < 0) {
        snprintf(problem, sizeof problem, "killed by signal %d: %s", -rc, mline);
    } else if (use_check) {
        /* meshgen's inputs: accepted, except a NaN that breaks the JSON */
        int want = !strcmp(kind, "nan") ? 2 : 0;
        *cat = C_SHAPE;
        if (rc != want)
            snprintf(problem, sizeof problem, "exit %d (want %d): %s", rc, want, mline);
        else
            snprintf(verdict, sizeof verdict, "not read by bhlsim (tools/meshgen input): exit %d",
                     rc);
    } else if (rc == 2) {
        char exp[1500];
        if (count_lines(msg) != 1) {
            snprintf(problem, sizeof problem, "exit 2 with %d lines on stderr: %s",
                     count_lines(msg), msg);
        } else if (!strcmp(kind, "nan") && c->fam < 2) {
            snprintf(exp, sizeof exp, "%s: line %d, column %d: invalid JSON", w->target, l->line,
                     l->col);
            if (strcmp(mline, exp))
                snprintf(problem, sizeof problem, "got \"%s\", want \"%s\"", mline, exp);
        } else if (strstr(mline, "invalid JSON")) {
            snprintf(problem, sizeof problem, "the mutation broke the JSON: %s", mline);
        } else if (c->fam == 2) {
            /* CSV: "FILE:LINE: reason", or a check against the machine naming the file */
            char pre[1300];
            snprintf(pre, sizeof pre, "%s:%d: ", w->target, l->line);
            if (strncmp(mline, pre, strlen(pre))) {
                snprintf(pre, sizeof pre, "%s: ", w->target);
                if (strict || strncmp(mline, pre, strlen(pre)))
                    snprintf(problem, sizeof problem, "does not name %s:%d: %s", w->target, l->line,
                             mline);
                else
                    *cat = C_RELATED;
            }
        } else if (names_key(mline, w->target, l->key)) {
            *cat = C_DIRECT;
        } else if (!strict && names_related(mline, w->target, named, sizeof named)) {
            *cat = C_RELATED;
            snprintf(verdict, sizeof verdict, "refused by a check naming %s", named);
        } else {
            snprintf(problem, sizeof problem, "does not name %s: %s: %s", w->target, l->key, mline);
        }
        if (!verdict[0]) snprintf(verdict, sizeof verdict, "refused");
    } else if (rc == 0) {
        *cat = C_OK;
        if (msg[0])
            snprintf(problem, sizeof problem, "exit 0 but stderr: %s", mline);
        else
            snprintf(verdict, sizeof verdict, "accepted, ran");
    } else if (rc == 3) {
        *cat = C_SIM;
        if (strncmp(msg, "bhlsim run: simulation failed: ", 31) ||
            !strstr(msg, "\nstate at the failure:\n"))
            snprintf(problem, sizeof problem, "exit 3 without the failure and dump: %s", msg);
        else
            snprintf(verdict, sizeof verdict, "accepted, clean simulation failure: %s", mline);
    } else {
        snprintf(problem, sizeof problem, "exit %d: %s", rc, mline);
    }
    /* nothing lost: no output directory after a refusal or failure, no temporary */
    struct stat st;
    char left[256];
    if (!use_check && rc != 0 && stat(w->out, &st) == 0 && !problem[0])
        snprintf(problem, sizeof problem, "exit %d left an output directory", rc);
    if (find_prefixed(w->dir, "out.", left, sizeof left) && !problem[0])
        snprintf(problem, sizeof problem, "left a temporary %s/%s", w->dir, left);
    rmtree(w->out);
    free(msg);
    if (problem[0]) {
        snprintf(line, ln, "FAIL %s/%s %s (%s -> %s): %s", c->family, kind, l->path, orig, repl,
                 problem);
        return 1;
    }
    snprintf(line, ln, "ok   %s/%s %s (%s -> %s): %s%s%s", c->family, kind, l->path, orig, repl,
             verdict, rc == 2 ? ": " : "", rc == 2 ? mline : "");
    return 0;
}

/* a worker's directory with the good machine and the scenario that runs the target */
static int setup_worker(const char *src, int fam, const char *dir, wfiles *w)
{
    char machine[1200], tmpl[1200] = "";
    snprintf(w->dir, sizeof w->dir, "%s", dir);
    if (mkdir(dir, 0755) != 0) return -1;
    snprintf(machine, sizeof machine, "%s/assets/machines/hmk102b.json", src);
    snprintf(w->out, sizeof w->out, "%s/out", dir);
    snprintf(w->errf, sizeof w->errf, "%s/stderr", dir);
    if (fam == 0) {
        snprintf(w->target, sizeof w->target, "%s/m.json", dir);
        snprintf(w->scenario, sizeof w->scenario, "%s/run.json", dir);
        snprintf(tmpl, sizeof tmpl, "%s/tests/fault/data/machine_run.json", src);
    } else {
        char m2[1200];
        snprintf(m2, sizeof m2, "%s/machine.json", dir);
        if (copy_file(machine, m2)) return -1;
        snprintf(w->scenario, sizeof w->scenario, "%s/s.json", dir);
        if (fam == 1) {
            snprintf(w->target, sizeof w->target, "%s", w->scenario);
        } else {
            snprintf(w->target, sizeof w->target, "%s/inputs.csv", dir);
            snprintf(tmpl, sizeof tmpl, "%s/tests/fault/data/scenario_csv.json", src);
        }
    }
    return tmpl[0] ? copy_file(tmpl, w->scenario) : 0;
}

int main(int argc, char **argv)
{
    if (argc != 6) {
        fprintf(stderr, "usage: fault_walk machine|scenario|csv KIND BHLSIM SOURCE_DIR WORK_DIR\n");
        return 2;
    }
    ctx c = {0};
    c.family = argv[1], c.kind = argv[2], c.bhlsim = argv[3];
    const char *src = argv[4], *work = argv[5];
    int known_kind = 0;
    for (size_t i = 0; i < sizeof kinds / sizeof kinds[0]; i++)
        known_kind |= !strcmp(c.kind, kinds[i]);
    c.fam = !strcmp(c.family, "machine")    ? 0
            : !strcmp(c.family, "scenario") ? 1
            : !strcmp(c.family, "csv")      ? 2
                                            : -1;
    if (!known_kind || c.fam < 0) {
        fprintf(stderr, "fault_walk: unknown family or kind: %s %s\n", c.family, c.kind);
        return 2;
    }
    signal(SIGALRM, on_alarm);
    /* workers: FAULT_JOBS, else the processors online */
    long jobs = sysconf(_SC_NPROCESSORS_ONLN);
    if (getenv("FAULT_JOBS")) jobs = atol(getenv("FAULT_JOBS"));
    if (jobs < 1) jobs = 1;
    if (jobs > 8) jobs = 8;

    /* the good file and its numeric leaves */
    char good[1200];
    if (c.fam == 0)
        snprintf(good, sizeof good, "%s/assets/machines/hmk102b.json", src);
    else if (c.fam == 1)
        snprintf(good, sizeof good, "%s/tests/fault/data/scenario.json", src);
    else
        snprintf(good, sizeof good, "%s/tests/fault/data/inputs.csv", src);
    char *text = slurp(good, &c.len);
    if (!text) {
        fprintf(stderr, "fault_walk: cannot read %s\n", good);
        return 1;
    }
    c.text = text;
    T = text, N = c.len, P = 0;
    if ((c.fam == 2 ? walk_csv() : value("", "", 0)) != 0 || n_leaves == 0) {
        fprintf(stderr, "fault_walk: cannot walk %s (at byte %zu)\n", good, P);
        return 1;
    }

    rmtree(work);
    if (mkdirs(work) != 0) {
        fprintf(stderr, "fault_walk: cannot create %s: %s\n", work, strerror(errno));
        return 1;
    }
    wfiles *w = calloc((size_t)jobs, sizeof *w);
    for (long j = 0; j < jobs; j++) {
        char d[1100];
        snprintf(d, sizeof d, "%s/w%ld", work, j);
        if (setup_worker(src, c.fam, d, &w[j])) {
            fprintf(stderr, "fault_walk: cannot set up %s\n", d);
            return 1;
        }
    }
    /* the unmutated file runs cleanly (else every verdict would be meaningless) */
    spit(w[0].target, text, c.len);
    char *good_argv[] = {(char *)c.bhlsim, "run",        w[0].scenario, "--out",
                         w[0].out,         "--no-plots", "--quiet",     NULL};
    int rc0 = run(good_argv, w[0].errf);
    if (rc0 != 0) {
        char *e = slurp(w[0].errf, NULL);
        fprintf(stderr, "FAIL: the unmutated %s does not run (exit %d): %s\n", good, rc0,
                e ? e : "");
        return 1;
    }
    rmtree(w[0].out);

    /* the cases, split over the workers: each writes "INDEX CATEGORY FAILED LINE" lines */
    printf("%s/%s: %d numeric leaves of %s, %ld workers\n", c.family, c.kind, n_leaves, good, jobs);
    fflush(stdout);
    pid_t *pids = calloc((size_t)jobs, sizeof *pids);
    for (long j = 0; j < jobs; j++) {
        pids[j] = fork();
        if (pids[j] < 0) {
            fprintf(stderr, "fault_walk: fork: %s\n", strerror(errno));
            return 1;
        }
        if (pids[j] == 0) {
            char logp[1200];
            snprintf(logp, sizeof logp, "%s/log", w[j].dir);
            FILE *log = fopen(logp, "w");
            if (!log) _exit(1);
            for (int i = (int)j; i < n_leaves; i += (int)jobs) {
                char line[2000];
                int cat = 0, bad = run_case(&c, &w[j], i, line, sizeof line, &cat);
                fprintf(log, "%d %d %d %s\n", i, cat, bad, line);
                fflush(log);
            }
            fclose(log);
            _exit(0);
        }
    }
    int workers_ok = 1;
    for (long j = 0; j < jobs; j++) {
        int st;
        while (waitpid(pids[j], &st, 0) < 0 && errno == EINTR) {
        }
        workers_ok &= WIFEXITED(st) && WEXITSTATUS(st) == 0;
    }
    /* the verdicts in file order */
    char **lines = calloc((size_t)n_leaves, sizeof *lines);
    int count[C_COUNT] = {0}, failed = 0, seen = 0;
    for (long j = 0; j < jobs; j++) {
        char logp[1200];
        snprintf(logp, sizeof logp, "%s/log", w[j].dir);
        FILE *log = fopen(logp, "r");
        char buf[2100];
        while (log && fgets(buf, sizeof buf, log)) {
            int i, cat, bad, off = 0;
            if (sscanf(buf, "%d %d %d %n", &i, &cat, &bad, &off) != 3 || i < 0 || i >= n_leaves)
                continue;
            buf[strcspn(buf, "\n")] = '\0';
            lines[i] = strdup(buf + off);
            seen++;
            failed += bad;
            if (!bad && cat >= 0 && cat < C_COUNT) count[cat]++;
        }
        if (log) fclose(log);
    }
    for (int i = 0; i < n_leaves; i++)
        printf("%s\n", lines[i] ? lines[i] : "FAIL (no verdict: the worker died)");
    if (!workers_ok || seen != n_leaves) failed += n_leaves - seen + !workers_ok;
    printf("%s/%s: %d cases, %d failed; %d refused naming the key, %d refused by a check naming "
           "a related key, %d accepted and ran, %d accepted with a clean simulation failure, %d "
           "not read by bhlsim (meshgen inputs)\n",
           c.family, c.kind, n_leaves, failed, count[C_DIRECT], count[C_RELATED], count[C_OK],
           count[C_SIM], count[C_SHAPE]);
    if (!failed) rmtree(work);
    for (int i = 0; i < n_leaves; i++) free(lines[i]);
    free(lines);
    free(pids);
    free(w);
    free(text);
    return failed ? 1 : 0;
}
