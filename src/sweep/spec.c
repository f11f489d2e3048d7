/* spec.c: the sweep file: its bases, axes and combinations, and the cases they make */
#include "sweep/sweep.h"

#include "bhl/bhl.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* the scenario loader's limits (src/sim/scenario.c): the same file must load there */
#define SCENARIO_MAX_BYTES  ((size_t)64 << 20)
#define SCENARIO_MAX_VALUES ((size_t)3004096)
/* values of a listed axis checked one by one before anything runs */
#define PROBE_MAX 64

/* ---------------------------------------------------------------- numbers */

void bhl_sweep_num_text(double v, char *buf, size_t n)
{
    for (int p = 1; p <= 17; p++) {
        snprintf(buf, n, "%.*g", p, v);
        if (strtod(buf, NULL) != v) continue;
        /* 200, not 2e+02: whole digits before the point are written out */
        double a = fabs(v);
        if (strchr(buf, 'e') && a >= 1 && a < 1e16) {
            int e = (int)floor(log10(a)) + 1;
            snprintf(buf, n, "%.*g", e > p ? e : p, v);
        }
        return;
    }
}

/* a generated value rounded to 12 significant digits: 0.1 * 3 is 0.3 */
static double tidy(double v)
{
    char buf[40];
    snprintf(buf, sizeof buf, "%.12g", v);
    return strtod(buf, NULL);
}

/* splitmix64: the one random stream of a sweep (deterministic from its seed) */
static uint64_t mix64(uint64_t z)
{
    z += 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

/* a uniform number in [0, 1) for (seed, stream, index) */
static double unit(uint64_t seed, uint64_t stream, uint64_t i)
{
    uint64_t z = mix64(mix64(seed ^ mix64(stream + 0x5851f42d4c957f2dull)) ^ i);
    return (double)(z >> 11) * 0x1.0p-53;
}

/* ---------------------------------------------------------------- reading the file */

static int fail(char *err, size_t errlen, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static int fail(char *err, size_t errlen, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, errlen, fmt, ap);
    va_end(ap);
    return -1;
}

static const char *kind_name(const bhl_jinfo *k)
{
    switch (k->kind) {
    case BHL_JNUMBER:
        return "a number";
    case BHL_JSTRING:
        return "a string";
    case BHL_JBOOL:
        return "a boolean";
    case BHL_JNULL:
        return "null";
    case BHL_JOBJECT:
        return "an object";
    case BHL_JARRAY:
        return k->curve ? "an input curve" : k->numbers ? "a list of numbers" : "an array";
    default:
        return "missing";
    }
}

/* a name of letters, digits and '_' not starting with a digit (a column of the database) */
static int plain_name(const char *s)
{
    if (!s[0] || (s[0] >= '0' && s[0] <= '9')) return 0;
    for (const char *p = s; *p; p++)
        if (!((*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || (*p >= '0' && *p <= '9') ||
              *p == '_'))
            return 0;
    return 1;
}

/* the columns of the cases table an axis may not be called */
static int reserved_name(const char *s)
{
    static const char *const fixed[] = {"case_index",     "dir",
                                        "params",         "status",
                                        "exit_code",      "message",
                                        "wall_s",         "scenario_sha256",
                                        "machine_sha256", "verb",
                                        "run_wall_s",     "realtime_factor",
                                        "circuit_wall_s", "mechanism_wall_s"};
    for (size_t i = 0; i < BHL_ARRAY_LEN(fixed); i++)
        if (!strcmp(s, fixed[i])) return 1;
    return 0;
}

/* file name rules of a scenario's name: letters, digits, '.', '_', '-', not starting with '.' */
static int file_name(const char *s)
{
    if (!s[0] || s[0] == '.') return 0;
    for (const char *p = s; *p; p++)
        if (!((*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || (*p >= '0' && *p <= '9') ||
              *p == '_' || *p == '-' || *p == '.'))
            return 0;
    return 1;
}

/* the values of a "values" list, typed like the key they set */
static int read_list(bhl_sweep *s, bhl_jobj *ax, bhl_sweep_axis *a, const char *at, char *err,
                     size_t errlen)
{
    bhl_jobj vals;
    if (bhl_jobj_array(ax, "values", &vals)) return -1;
    int n = bhl_jobj_size(&vals);
    if (n == 0)
        return fail(err, errlen, "%s: %s.values: empty (an axis needs at least one value)", s->file,
                    at);
    if (n > BHL_SWEEP_MAX_VALUES)
        return fail(err, errlen, "%s: %s.values: %d values (limit %d)", s->file, at, n,
                    BHL_SWEEP_MAX_VALUES);
    a->n = n;
    a->kind = BHL_SWEEP_LIST;
    if (a->type == BHL_SWEEP_STR)
        a->str = calloc((size_t)n, sizeof *a->str);
    else
        a->num = calloc((size_t)n, sizeof *a->num);
    if (!a->str && !a->num) return fail(err, errlen, "%s: out of memory", s->file);
    static const char *const want[] = {"a number", "a string", "true or false"};
    for (int j = 0; j < n; j++) {
        char path[256];
        snprintf(path, sizeof path, "%s.values[%d]", at, j);
        bhl_jinfo v;
        bhl_jreader_lookup(s->sweep, path, &v);
        int ok = (a->type == BHL_SWEEP_NUM && v.kind == BHL_JNUMBER) ||
                 (a->type == BHL_SWEEP_STR && v.kind == BHL_JSTRING) ||
                 (a->type == BHL_SWEEP_BOOL && v.kind == BHL_JBOOL);
        if (!ok)
            return fail(err, errlen, "%s: %s: must be %s, like %s (is %s)", s->file, path,
                        want[a->type], a->key, kind_name(&v));
        if (a->type == BHL_SWEEP_STR) {
            a->str[j] = strdup(v.str);
            if (!a->str[j]) return fail(err, errlen, "%s: out of memory", s->file);
        } else {
            if (a->type == BHL_SWEEP_NUM && !isfinite(v.num))
                return fail(err, errlen, "%s: %s: must be a finite number", s->file, path);
            a->num[j] = v.num;
        }
    }
    return 0;
}

/* "range": {"start", "stop", "step"} or {"start", "stop", "count"}: stop included */
static int read_range(bhl_sweep *s, bhl_jobj *ax, bhl_sweep_axis *a, const char *at, char *err,
                      size_t errlen)
{
    bhl_jobj r;
    if (bhl_jobj_object(ax, "range", &r)) return -1;
    double start = 0, stop = 0, step = 0;
    long count = 0;
    bhl_jobj_num(&r, "start", BHL_RANGE(-INFINITY, INFINITY), &start);
    bhl_jobj_num(&r, "stop", BHL_RANGE(-INFINITY, INFINITY), &stop);
    int has_step = bhl_jobj_has(&r, "step"), has_count = bhl_jobj_has(&r, "count");
    if (has_step == has_count && !bhl_jreader_failed(r.r))
        bhl_jobj_fail(&r, NULL, "needs exactly one of \"step\" and \"count\"");
    bhl_jobj_num_opt(&r, "step", BHL_RANGE(-INFINITY, INFINITY), &step);
    bhl_jobj_int_opt(&r, "count", 1, BHL_SWEEP_MAX_VALUES, &count);
    if (bhl_jobj_end(&r)) return -1;
    if (has_step) {
        if (step == 0) return fail(err, errlen, "%s: %s.range.step: must not be 0", s->file, at);
        double k = (stop - start) / step;
        if (k < -1e-9)
            return fail(err, errlen, "%s: %s.range: gives no values (from %g to %g in steps of %g)",
                        s->file, at, start, stop, step);
        if (k + 1 > BHL_SWEEP_MAX_VALUES)
            return fail(err, errlen, "%s: %s.range: %.0f values (limit %d)", s->file, at,
                        floor(k + 1e-9) + 1, BHL_SWEEP_MAX_VALUES);
        count = (long)floor(k + 1e-9) + 1;
    }
    a->kind = BHL_SWEEP_RANGE;
    a->n = (int)count;
    a->num = calloc((size_t)count, sizeof *a->num);
    if (!a->num) return fail(err, errlen, "%s: out of memory", s->file);
    for (long j = 0; j < count; j++)
        a->num[j] = has_step     ? tidy(start + (double)j * step)
                    : count == 1 ? start
                                 : tidy(start + (stop - start) * (double)j / (double)(count - 1));
    return 0;
}

/* "random": {"min", "max"[, "count"]}: uniform samples, stratified (Latin hypercube) */
static int read_random(bhl_sweep *s, bhl_jobj *ax, bhl_sweep_axis *a, int axis, const char *at,
                       char *err, size_t errlen)
{
    bhl_jobj r;
    if (bhl_jobj_object(ax, "random", &r)) return -1;
    long count = 0;
    bhl_jobj_num(&r, "min", BHL_RANGE(-INFINITY, INFINITY), &a->lo);
    bhl_jobj_num(&r, "max", BHL_RANGE(-INFINITY, INFINITY), &a->hi);
    if (!s->sampled)
        bhl_jobj_int(&r, "count", 1, BHL_SWEEP_MAX_VALUES, &count);
    else if (bhl_jobj_has(&r, "count") && !bhl_jreader_failed(r.r))
        bhl_jobj_fail(&r, "count",
                      "not used with \"combine\": \"latin_hypercube\" (\"samples\" "
                      "gives the number of cases)");
    if (bhl_jobj_end(&r)) return -1;
    if (!(a->hi > a->lo))
        return fail(err, errlen, "%s: %s.random: max must be > min (%g, %g)", s->file, at, a->lo,
                    a->hi);
    a->kind = BHL_SWEEP_RANDOM;
    if (s->sampled) return 0;
    /* in a grid: count samples, one in each of count equal strata, in increasing order */
    a->n = (int)count;
    a->num = calloc((size_t)count, sizeof *a->num);
    if (!a->num) return fail(err, errlen, "%s: out of memory", s->file);
    for (long k = 0; k < count; k++)
        a->num[k] = a->lo + ((double)k + unit(s->seed, (uint64_t)axis, (uint64_t)k)) /
                                (double)count * (a->hi - a->lo);
    return 0;
}

/* which file an axis' key is in, and what is there */
static int locate_key(bhl_sweep *s, bhl_jobj *ax, bhl_sweep_axis *a, const char *at,
                      bhl_jinfo *target, char *err, size_t errlen)
{
    char file[16] = "";
    bhl_jobj_str_opt(ax, "file", file, sizeof file);
    if (bhl_jreader_failed(ax->r)) return -1;
    if (file[0] && strcmp(file, "scenario") && strcmp(file, "machine"))
        return fail(err, errlen, "%s: %s.file: must be \"scenario\" or \"machine\" (is \"%s\")",
                    s->file, at, file);
    bhl_jinfo in_s, in_m;
    if (bhl_jreader_lookup(s->scenario, a->key, &in_s) ||
        bhl_jreader_lookup(s->machine, a->key, &in_m))
        return fail(err, errlen,
                    "%s: %s.key: \"%s\" is not a key path (keys joined by '.', [i] "
                    "for an element)",
                    s->file, at, a->key);
    int ins = in_s.kind != BHL_JMISSING && strcmp(file, "machine");
    int inm = in_m.kind != BHL_JMISSING && strcmp(file, "scenario");
    if (ins && inm)
        return fail(err, errlen,
                    "%s: %s.key: \"%s\" is in both the scenario and the machine "
                    "(say which: \"file\": \"scenario\" or \"machine\")",
                    s->file, at, a->key);
    if (!ins && !inm) {
        if (!strcmp(file, "scenario") || (!file[0] && strchr(in_s.missing, '.')))
            return fail(err, errlen, "%s: %s.key: the scenario (%s) has no %s", s->file, at,
                        s->scenario_path, in_s.missing);
        if (!strcmp(file, "machine") || strchr(in_m.missing, '.') || strchr(in_m.missing, '['))
            return fail(err, errlen, "%s: %s.key: the machine (%s) has no %s", s->file, at,
                        s->machine_path, in_m.missing);
        return fail(err, errlen,
                    "%s: %s.key: \"%s\" is a key of neither the scenario (%s) nor "
                    "the machine (%s)",
                    s->file, at, a->key, s->scenario_path, s->machine_path);
    }
    a->file = ins ? BHL_SWEEP_SCENARIO : BHL_SWEEP_MACHINE;
    *target = ins ? in_s : in_m;
    if (a->file == BHL_SWEEP_SCENARIO &&
        (!strcmp(a->key, "machine") || !strcmp(a->key, "inputs_csv") || !strcmp(a->key, "name")))
        return fail(err, errlen,
                    "%s: %s.key: \"%s\" cannot be swept (each case's %s is set by "
                    "the sweep)",
                    s->file, at, a->key, a->key);
    if (a->file == BHL_SWEEP_MACHINE && !strcmp(a->key, "mechanism.mesh_dir"))
        return fail(err, errlen, "%s: %s.key: \"%s\" cannot be swept", s->file, at, a->key);
    return 0;
}

/* one element of "axes" */
static int read_axis(bhl_sweep *s, bhl_jobj *axes, int i, char *err, size_t errlen)
{
    bhl_sweep_axis *a = &s->axes[i];
    char at[32];
    snprintf(at, sizeof at, "axes[%d]", i);
    bhl_jobj ax;
    if (bhl_jobj_elem_object(axes, i, &ax) || bhl_jobj_str(&ax, "key", a->key, sizeof a->key))
        goto reader;
    bhl_jinfo target;
    memset(&target, 0, sizeof target);
    if (locate_key(s, &ax, a, at, &target, err, errlen)) return -1;
    /* the column name: given, or the key's last component */
    const char *last = strrchr(a->key, '.');
    snprintf(a->name, sizeof a->name, "%s", last ? last + 1 : a->key);
    a->name[strcspn(a->name, "[")] = '\0';
    if (bhl_jobj_str_opt(&ax, "name", a->name, sizeof a->name)) goto reader;
    if (!plain_name(a->name))
        return fail(err, errlen,
                    "%s: %s.name: \"%s\" must be letters, digits and '_', not "
                    "starting with a digit (a column of the database)",
                    s->file, at, a->name);
    if (reserved_name(a->name))
        return fail(err, errlen,
                    "%s: %s.name: \"%s\" is a column of the cases table already: "
                    "give the axis a \"name\"",
                    s->file, at, a->name);
    for (int k = 0; k < i; k++)
        if (!strcmp(s->axes[k].name, a->name))
            return fail(err, errlen,
                        "%s: %s.name: \"%s\" is the name of axes[%d] too: give one "
                        "of them a \"name\"",
                        s->file, at, a->name, k);
    char op[16] = "set";
    if (bhl_jobj_str_opt(&ax, "op", op, sizeof op)) goto reader;
    if (!strcmp(op, "set"))
        a->op = BHL_SWEEP_SET;
    else if (!strcmp(op, "scale"))
        a->op = BHL_SWEEP_SCALE;
    else
        return fail(err, errlen, "%s: %s.op: must be \"set\" or \"scale\" (is \"%s\")", s->file, at,
                    op);
    /* what the key holds decides what the axis may do with it */
    if (a->op == BHL_SWEEP_SET) {
        if (target.kind == BHL_JNUMBER)
            a->type = BHL_SWEEP_NUM;
        else if (target.kind == BHL_JSTRING)
            a->type = BHL_SWEEP_STR;
        else if (target.kind == BHL_JBOOL)
            a->type = BHL_SWEEP_BOOL;
        else if (target.curve || target.numbers)
            return fail(err, errlen,
                        "%s: %s.key: %s is %s: an axis can scale it (\"op\": "
                        "\"scale\"), not set it",
                        s->file, at, a->key, kind_name(&target));
        else
            return fail(err, errlen,
                        "%s: %s.key: %s is %s; an axis sets a number, a string or "
                        "a boolean",
                        s->file, at, a->key, kind_name(&target));
    } else {
        if (target.kind != BHL_JNUMBER && !target.numbers && !target.curve)
            return fail(err, errlen,
                        "%s: %s.op: \"scale\" needs a number, a list of numbers or "
                        "an input curve (%s is %s)",
                        s->file, at, a->key, kind_name(&target));
        a->type = BHL_SWEEP_NUM;
    }
    /* exactly one way of giving the values */
    int nv = bhl_jobj_has(&ax, "values") + bhl_jobj_has(&ax, "range") + bhl_jobj_has(&ax, "random");
    if (nv != 1)
        return fail(err, errlen,
                    "%s: %s: needs exactly one of \"values\", \"range\" and "
                    "\"random\"",
                    s->file, at);
    if (a->type != BHL_SWEEP_NUM && !bhl_jobj_has(&ax, "values"))
        return fail(err, errlen, "%s: %s: %s is %s: list its values (\"values\")", s->file, at,
                    a->key, kind_name(&target));
    int rc = bhl_jobj_has(&ax, "values")  ? read_list(s, &ax, a, at, err, errlen)
             : bhl_jobj_has(&ax, "range") ? read_range(s, &ax, a, at, err, errlen)
                                          : read_random(s, &ax, a, i, at, err, errlen);
    if (rc) return bhl_jreader_failed(ax.r) ? fail(err, errlen, "%s", bhl_jreader_error(ax.r)) : -1;
    if (bhl_jobj_end(&ax)) goto reader;
    return 0;
reader:
    return fail(err, errlen, "%s", bhl_jreader_error(axes->r));
}

static int read_plot(bhl_sweep *s, bhl_jobj *plots, int i, char *err, size_t errlen)
{
    bhl_sweep_plot *p = &s->plots[i];
    bhl_jobj o;
    char name[64] = "";
    if (bhl_jobj_elem_object(plots, i, &o)) goto reader;
    bhl_jobj_str(&o, "result", p->result, sizeof p->result);
    bhl_jobj_str(&o, "x", p->x, sizeof p->x);
    bhl_jobj_str_opt(&o, "lines", p->lines, sizeof p->lines);
    bhl_jobj_str_opt(&o, "y", p->y, sizeof p->y);
    bhl_jobj_str_opt(&o, "name", name, sizeof name);
    if (bhl_jobj_end(&o)) goto reader;
    if (!name[0]) snprintf(name, sizeof name, "plot%d", i + 1);
    if (!file_name(name))
        return fail(err, errlen,
                    "%s: plots[%d].name: must be a file name (letters, digits, '.', "
                    "'_', '-')",
                    s->file, i);
    snprintf(p->file, sizeof p->file, "%s.png", name);
    char why[400];
    if (bhl_sweep_plot_check(s, p, why, sizeof why))
        return fail(err, errlen, "%s: plots[%d]: %s", s->file, i, why);
    return 0;
reader:
    return fail(err, errlen, "%s", bhl_jreader_error(plots->r));
}

int bhl_sweep_plot_check(const bhl_sweep *s, const bhl_sweep_plot *p, char *err, size_t errlen)
{
    const char *names[3] = {p->x, p->lines, p->y};
    static const char *const what[3] = {"x", "lines", "y"};
    for (int k = 0; k < 3; k++) {
        if (!names[k][0]) continue;
        int found = -1;
        for (int a = 0; a < s->n_axes; a++)
            if (!strcmp(s->axes[a].name, names[k])) found = a;
        if (found < 0)
            return fail(err, errlen, "%s: \"%s\" is not an axis of the sweep", what[k], names[k]);
        if (s->axes[found].type == BHL_SWEEP_STR)
            return fail(err, errlen, "%s: \"%s\" has strings for values; a plot needs numbers",
                        what[k], names[k]);
    }
    if (p->lines[0] && p->y[0])
        return fail(err, errlen, "\"lines\" and \"y\" (a heat map) do not go together");
    if (!p->result[0]) return fail(err, errlen, "result: empty");
    return 0;
}

/* the bases' paths into the case's directory: machine.json beside it, the recorded inputs
 * copied into base/, the meshes where they are */
static int normalise(bhl_sweep *s, char *err, size_t errlen)
{
    bhl_jinfo k;
    if (bhl_jreader_set_string(s->scenario, "machine", "machine.json", NULL))
        return fail(err, errlen, "%s: machine: must be a string", s->scenario_path);
    bhl_jreader_lookup(s->scenario, "inputs_csv", &k);
    if (k.kind == BHL_JSTRING) {
        if (bhl_path_relative_to(s->scenario_path, k.str, s->inputs_csv, sizeof s->inputs_csv))
            return fail(err, errlen, "%s: inputs_csv: path too long", s->scenario_path);
        bhl_jreader_set_string(s->scenario, "inputs_csv", "inputs.csv", NULL);
    }
    bhl_jreader_lookup(s->machine, "mechanism.mesh_dir", &k);
    if (k.kind == BHL_JSTRING && k.str[0] != '/') {
        char rel[BHL_PATH_MAX], abs[PATH_MAX];
        if (bhl_path_relative_to(s->machine_path, k.str, rel, sizeof rel))
            return fail(err, errlen, "%s: mechanism.mesh_dir: path too long", s->machine_path);
        if (!realpath(rel, abs)) snprintf(abs, sizeof abs, "%s", rel);
        bhl_jreader_set_string(s->machine, "mechanism.mesh_dir", abs, NULL);
    }
    return 0;
}

/* the SHA-256 of everything that decides the cases: the sweep's axes and combination, the two
 * bases as normalised, the recorded inputs' bytes */
static int identity(bhl_sweep *s, char *err, size_t errlen)
{
    bhl_jreader *c = bhl_jreader_copy(s->sweep);
    if (!c) return fail(err, errlen, "%s: out of memory", s->file);
    bhl_jreader_remove(c, "description");
    bhl_jreader_remove(c, "plots");
    bhl_jreader_remove(c, "scenario");
    bhl_jreader_remove(c, "machine");
    size_t n[3];
    char *t[3] = {bhl_jreader_print(c, &n[0]), bhl_jreader_print(s->scenario, &n[1]),
                  bhl_jreader_print(s->machine, &n[2])};
    bhl_jreader_close(c);
    char csv[65] = "none";
    if (s->inputs_csv[0] && bhl_sha256_file(s->inputs_csv, csv))
        snprintf(csv, sizeof csv, "unreadable");
    int rc = 0;
    size_t total = 64 + n[0] + n[1] + n[2] + 80;
    char *all = t[0] && t[1] && t[2] ? malloc(total) : NULL;
    if (!all) {
        rc = fail(err, errlen, "%s: out of memory", s->file);
    } else {
        size_t k = (size_t)snprintf(all, total, "bhlsim sweep 1\n");
        for (int j = 0; j < 3; j++) {
            memcpy(all + k, t[j], n[j]);
            k += n[j];
        }
        k += (size_t)snprintf(all + k, total - k, "inputs %s\n", csv);
        bhl_sha256_hex(all, k, s->identity);
    }
    free(all);
    for (int j = 0; j < 3; j++) free(t[j]);
    return rc;
}

/* the Latin hypercube: for every axis a random permutation of the strata */
static int make_perms(bhl_sweep *s, char *err, size_t errlen)
{
    size_t n = (size_t)s->n_cases;
    s->perm = malloc(n * (size_t)s->n_axes * sizeof *s->perm);
    if (!s->perm) return fail(err, errlen, "%s: out of memory (%ld samples)", s->file, s->n_cases);
    for (int a = 0; a < s->n_axes; a++) {
        unsigned *p = s->perm + (size_t)a * n;
        for (size_t i = 0; i < n; i++) p[i] = (unsigned)i;
        /* Fisher-Yates from the sweep's stream */
        for (size_t i = n - 1; i > 0; i--) {
            size_t j = (size_t)(unit(s->seed, 1000 + (uint64_t)a, i) * (double)(i + 1));
            if (j > i) j = i;
            unsigned t = p[i];
            p[i] = p[j];
            p[j] = t;
        }
    }
    return 0;
}

/* the top level of the file */
static int read_top(bhl_sweep *s, bhl_jobj *root, char *scen, char *mach, char *combine, long *seed,
                    char *err, size_t errlen)
{
    char desc[2048];
    if (!bhl_jobj_str(root, "name", s->name, sizeof s->name) && !file_name(s->name))
        bhl_jobj_fail(root, "name",
                      "must be a file name: letters, digits, '.', '_', '-', not "
                      "starting with '.'");
    bhl_jobj_str_opt(root, "description", desc, sizeof desc);
    bhl_jobj_str(root, "scenario", scen, BHL_PATH_MAX);
    bhl_jobj_str_opt(root, "machine", mach, BHL_PATH_MAX);
    bhl_jobj_str_opt(root, "combine", combine, 32);
    bhl_jobj_int_opt(root, "samples", 1, BHL_SWEEP_MAX_SAMPLES, &s->samples);
    bhl_jobj_int_opt(root, "seed", 0, 9007199254740991L, seed);
    bhl_jobj_skip(root, "axes");
    bhl_jobj_skip(root, "plots");
    if (bhl_jobj_end(root)) return fail(err, errlen, "%s", bhl_jreader_error(root->r));
    if (strcmp(combine, "grid") && strcmp(combine, "latin_hypercube"))
        return fail(err, errlen, "%s: combine: must be \"grid\" or \"latin_hypercube\" (is \"%s\")",
                    s->file, combine);
    s->sampled = !strcmp(combine, "latin_hypercube");
    if (s->sampled && s->samples == 0)
        return fail(err, errlen,
                    "%s: samples: missing (\"latin_hypercube\" needs the number of "
                    "cases)",
                    s->file);
    if (!s->sampled && s->samples)
        return fail(err, errlen, "%s: samples: only with \"combine\": \"latin_hypercube\"",
                    s->file);
    return 0;
}

/* the two bases, opened */
static int open_bases(bhl_sweep *s, const char *scen, const char *mach, char *err, size_t errlen)
{
    if (bhl_path_relative_to(s->file, scen, s->scenario_path, sizeof s->scenario_path))
        return fail(err, errlen, "%s: scenario: path too long", s->file);
    char why[BHL_PATH_MAX + 512];
    s->scenario = bhl_jreader_open_limits(s->scenario_path, SCENARIO_MAX_BYTES, SCENARIO_MAX_VALUES,
                                          why, sizeof why);
    if (!s->scenario) return fail(err, errlen, "%s: scenario: %s", s->file, why);
    bhl_jobj sroot;
    if (bhl_jreader_root(s->scenario, &sroot))
        return fail(err, errlen, "%s", bhl_jreader_error(s->scenario));
    if (mach[0]) {
        if (bhl_path_relative_to(s->file, mach, s->machine_path, sizeof s->machine_path))
            return fail(err, errlen, "%s: machine: path too long", s->file);
    } else {
        bhl_jinfo k;
        bhl_jreader_lookup(s->scenario, "machine", &k);
        if (k.kind != BHL_JSTRING)
            return fail(err, errlen, "%s: machine: missing (required string)", s->scenario_path);
        if (bhl_path_relative_to(s->scenario_path, k.str, s->machine_path, sizeof s->machine_path))
            return fail(err, errlen, "%s: machine: path too long", s->scenario_path);
    }
    s->machine = bhl_jreader_open(s->machine_path, BHL_JSON_MAX_BYTES, why, sizeof why);
    if (!s->machine) return fail(err, errlen, "%s: machine: %s", s->file, why);
    bhl_jobj mroot;
    if (bhl_jreader_root(s->machine, &mroot))
        return fail(err, errlen, "%s", bhl_jreader_error(s->machine));
    return 0;
}

/* cases of a grid: the product of the axes' counts, refused past the limit */
static int count_grid(bhl_sweep *s, char *err, size_t errlen)
{
    double total = 1;
    for (int a = 0; a < s->n_axes; a++) total *= (double)s->axes[a].n;
    if (total > (double)BHL_SWEEP_MAX_CASES) {
        char dims[256] = "";
        for (int a = 0; a < s->n_axes; a++)
            snprintf(dims + strlen(dims), sizeof dims - strlen(dims), "%s%d", a ? " x " : "",
                     s->axes[a].n);
        return fail(err, errlen,
                    "%s: axes: %.0f cases (%s): more than bhlsim sweeps at once "
                    "(%ld)",
                    s->file, total, dims, BHL_SWEEP_MAX_CASES);
    }
    s->n_cases = (long)total;
    return 0;
}

bhl_sweep *bhl_sweep_load(const char *file, char *err, size_t errlen)
{
    if (err && errlen) err[0] = '\0';
    bhl_sweep *s = calloc(1, sizeof *s);
    if (!s) {
        fail(err, errlen, "%s: out of memory", file);
        return NULL;
    }
    if (strlen(file) >= sizeof s->file) {
        fail(err, errlen, "%.64s...: path too long", file);
        goto bad;
    }
    snprintf(s->file, sizeof s->file, "%s", file);
    s->sweep = bhl_jreader_open(file, BHL_SWEEP_FILE_MAX_BYTES, err, errlen);
    if (!s->sweep) goto bad;
    bhl_jobj root, axes, plots;
    char scen[BHL_PATH_MAX] = "", mach[BHL_PATH_MAX] = "", combine[32] = "grid";
    long seed = 1;
    if (bhl_jreader_root(s->sweep, &root)) {
        fail(err, errlen, "%s", bhl_jreader_error(s->sweep));
        goto bad;
    }
    if (read_top(s, &root, scen, mach, combine, &seed, err, errlen)) goto bad;
    s->seed = (unsigned long long)seed;
    if (open_bases(s, scen, mach, err, errlen) || normalise(s, err, errlen)) goto bad;
    /* the axes */
    if (!bhl_jobj_has(&root, "axes")) {
        fail(err, errlen, "%s: axes: missing (required array)", file);
        goto bad;
    }
    if (bhl_jobj_array(&root, "axes", &axes)) {
        fail(err, errlen, "%s", bhl_jreader_error(s->sweep));
        goto bad;
    }
    s->n_axes = bhl_jobj_size(&axes);
    if (s->n_axes < 1 || s->n_axes > BHL_SWEEP_MAX_AXES) {
        fail(err, errlen, "%s: axes: must have 1 to %d axes (has %d)", file, BHL_SWEEP_MAX_AXES,
             s->n_axes);
        if (s->n_axes > BHL_SWEEP_MAX_AXES) s->n_axes = 0;
        goto bad;
    }
    int n_axes = s->n_axes;
    s->n_axes = 0;
    for (int i = 0; i < n_axes; i++) {
        s->n_axes = i + 1; /* what was allocated is freed on failure */
        if (read_axis(s, &axes, i, err, errlen)) goto bad;
    }
    if (s->sampled) {
        s->n_cases = s->samples;
        if (make_perms(s, err, errlen)) goto bad;
    } else if (count_grid(s, err, errlen)) {
        goto bad;
    }
    /* the plots */
    if (bhl_jobj_has(&root, "plots")) {
        if (bhl_jobj_array(&root, "plots", &plots)) {
            fail(err, errlen, "%s", bhl_jreader_error(s->sweep));
            goto bad;
        }
        s->n_plots = bhl_jobj_size(&plots);
        if (s->n_plots > BHL_SWEEP_MAX_PLOTS) {
            fail(err, errlen, "%s: plots: at most %d (has %d)", file, BHL_SWEEP_MAX_PLOTS,
                 s->n_plots);
            goto bad;
        }
        for (int i = 0; i < s->n_plots; i++)
            if (read_plot(s, &plots, i, err, errlen)) goto bad;
    }
    /* the sweep as its directory keeps it: the bases in base/ */
    if (bhl_jreader_set_string(s->sweep, "scenario", "base/scenario.json", NULL) ||
        (bhl_jobj_has(&root, "machine")
             ? bhl_jreader_set_string(s->sweep, "machine", "base/machine.json", NULL)
             : 0)) {
        fail(err, errlen, "%s: out of memory", file);
        goto bad;
    }
    if (identity(s, err, errlen)) goto bad;
    return s;
bad:
    bhl_sweep_free(s);
    return NULL;
}

void bhl_sweep_free(bhl_sweep *s)
{
    if (!s) return;
    for (int a = 0; a < s->n_axes; a++) {
        free(s->axes[a].num);
        if (s->axes[a].str)
            for (int j = 0; j < s->axes[a].n; j++) free(s->axes[a].str[j]);
        free(s->axes[a].str);
    }
    free(s->perm);
    bhl_jreader_close(s->sweep);
    bhl_jreader_close(s->scenario);
    bhl_jreader_close(s->machine);
    free(s);
}

/* ---------------------------------------------------------------- cases */

void bhl_sweep_value_of(const bhl_sweep *s, long i, int a, bhl_sweep_value *v)
{
    const bhl_sweep_axis *x = &s->axes[a];
    memset(v, 0, sizeof *v);
    v->type = x->type;
    v->u = -1;
    long k;
    if (s->sampled) {
        double u = ((double)s->perm[(size_t)a * (size_t)s->n_cases + (size_t)i] +
                    unit(s->seed, (uint64_t)a, (uint64_t)i)) /
                   (double)s->n_cases;
        v->u = u;
        if (x->kind == BHL_SWEEP_RANDOM) {
            v->num = x->lo + u * (x->hi - x->lo);
            return;
        }
        k = (long)(u * (double)x->n);
        if (k >= x->n) k = x->n - 1;
    } else {
        /* the first axis varies slowest */
        long rest = i;
        for (int b = s->n_axes - 1; b > a; b--) rest /= s->axes[b].n;
        k = rest % x->n;
    }
    if (x->type == BHL_SWEEP_STR)
        v->str = x->str[k];
    else
        v->num = x->num[k];
}

void bhl_sweep_value_text(const bhl_sweep_value *v, char *buf, size_t n)
{
    if (v->type == BHL_SWEEP_STR)
        snprintf(buf, n, "%s", v->str);
    else if (v->type == BHL_SWEEP_BOOL)
        snprintf(buf, n, "%s", v->num ? "true" : "false");
    else
        bhl_sweep_num_text(v->num, buf, n);
}

void bhl_sweep_json_string(char *buf, size_t n, const char *s)
{
    size_t k = strlen(buf);
    if (k + 2 >= n) return;
    buf[k++] = '"';
    for (; *s && k + 8 < n; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\') {
            buf[k++] = '\\';
            buf[k++] = (char)c;
        } else if (c < 0x20) {
            k += (size_t)snprintf(buf + k, n - k, "\\u%04x", c);
        } else {
            buf[k++] = (char)c;
        }
    }
    buf[k++] = '"';
    buf[k] = '\0';
}

void bhl_sweep_params_json(const bhl_sweep *s, long i, char *buf, size_t n)
{
    snprintf(buf, n, "{");
    for (int a = 0; a < s->n_axes; a++) {
        bhl_sweep_value v;
        bhl_sweep_value_of(s, i, a, &v);
        size_t k = strlen(buf);
        snprintf(buf + k, n - k, "%s\"%s\": ", a ? ", " : "", s->axes[a].name);
        if (v.type == BHL_SWEEP_STR) {
            bhl_sweep_json_string(buf, n, v.str);
        } else {
            char t[40];
            bhl_sweep_value_text(&v, t, sizeof t);
            k = strlen(buf);
            snprintf(buf + k, n - k, "%s", t);
        }
    }
    size_t k = strlen(buf);
    snprintf(buf + k, n - k, "}");
}

/* one axis' value applied to a copy of its base */
static int apply(const bhl_sweep *s, int a, const bhl_sweep_value *v, bhl_jreader *doc)
{
    const bhl_sweep_axis *x = &s->axes[a];
    char prov[200];
    snprintf(prov, sizeof prov, "E: set by bhlsim sweep %s, axis %s", s->name, x->name);
    const char *p = x->file == BHL_SWEEP_MACHINE ? prov : NULL;
    if (x->op == BHL_SWEEP_SCALE) return bhl_jreader_scale(doc, x->key, v->num, p);
    if (x->type == BHL_SWEEP_STR) return bhl_jreader_set_string(doc, x->key, v->str, p);
    if (x->type == BHL_SWEEP_BOOL) return bhl_jreader_set_bool(doc, x->key, v->num != 0, p);
    return bhl_jreader_set_number(doc, x->key, v->num, p);
}

/* the texts of the bases with the given values (NULL: axis a alone set to *one) */
static int texts(const bhl_sweep *s, long i, int only, const bhl_sweep_value *one, char **scen,
                 size_t *slen, char **mach, size_t *mlen, char *err, size_t errlen)
{
    *scen = *mach = NULL;
    bhl_jreader *sc = bhl_jreader_copy(s->scenario), *ma = bhl_jreader_copy(s->machine);
    int rc = sc && ma ? 0 : fail(err, errlen, "%s: out of memory", s->file);
    /* the recorded inputs: the copy in the sweep's base/, two levels up from the case */
    if (!rc && s->inputs_csv[0])
        rc = bhl_jreader_set_string(sc, "inputs_csv", "../../base/inputs.csv", NULL);
    for (int a = 0; a < s->n_axes && !rc; a++) {
        bhl_sweep_value v;
        if (one && a != only) continue;
        if (one)
            v = *one;
        else
            bhl_sweep_value_of(s, i, a, &v);
        if (apply(s, a, &v, s->axes[a].file == BHL_SWEEP_MACHINE ? ma : sc))
            rc = fail(err, errlen, "%s: axes[%d]: cannot set %s", s->file, a, s->axes[a].key);
    }
    if (!rc) {
        *scen = bhl_jreader_print(sc, slen);
        *mach = bhl_jreader_print(ma, mlen);
        if (!*scen || !*mach) rc = fail(err, errlen, "%s: out of memory", s->file);
    }
    bhl_jreader_close(sc);
    bhl_jreader_close(ma);
    if (rc) {
        free(*scen);
        free(*mach);
        *scen = *mach = NULL;
    }
    return rc;
}

int bhl_sweep_case_texts(const bhl_sweep *s, long i, char **scenario, size_t *slen, char **machine,
                         size_t *mlen, char *err, size_t errlen)
{
    return texts(s, i, -1, NULL, scenario, slen, machine, mlen, err, errlen);
}

int bhl_sweep_probe_texts(const bhl_sweep *s, int a, const bhl_sweep_value *v, char **scenario,
                          size_t *slen, char **machine, size_t *mlen, char *err, size_t errlen)
{
    return texts(s, 0, a, v, scenario, slen, machine, mlen, err, errlen);
}

int bhl_sweep_probe_values(const bhl_sweep *s, int a, bhl_sweep_value *out, int max)
{
    const bhl_sweep_axis *x = &s->axes[a];
    int n = 0;
    if (x->kind == BHL_SWEEP_RANDOM && s->sampled) {
        out[n++] = (bhl_sweep_value){BHL_SWEEP_NUM, x->lo, NULL, -1};
        out[n++] = (bhl_sweep_value){BHL_SWEEP_NUM, x->hi, NULL, -1};
        return n;
    }
    /* every listed value up to the limit (then spread over the list), a range's ends */
    int want = x->kind == BHL_SWEEP_LIST ? x->n : (x->n > 1 ? 2 : 1);
    if (want > max) want = max;
    if (want > PROBE_MAX) want = PROBE_MAX;
    for (int k = 0; k < want; k++) {
        int j = want == 1 ? 0
                : x->kind == BHL_SWEEP_LIST && want == x->n
                    ? k
                    : (int)((long)k * (x->n - 1) / (want - 1));
        bhl_sweep_value v = {x->type, 0, NULL, -1};
        if (x->type == BHL_SWEEP_STR)
            v.str = x->str[j];
        else
            v.num = x->num[j];
        out[n++] = v;
    }
    return n;
}

/* a case's directory inside the sweep directory (a name only: dir.c, exec.c and store.c
 * all use it, and it uses nothing of them) */
void bhl_sweep_case_dir(long i, char *buf, size_t n)
{
    snprintf(buf, n, "cases/%06ld", i);
}
