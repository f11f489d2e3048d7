/* test_misuse.c: the assert tier (src/common/bhl_assert.h).  With the tier on (no NDEBUG, or
 * BHL_ASSERTS: the sanitizer build), a call that breaks an entry point's contract -- NULL
 * where an object belongs, an index past its table, a table the parser cannot follow -- ends
 * the process with SIGABRT and one line "bhl: misuse: FILE:LINE: FUNCTION: CONDITION" on
 * stderr, in each room that states them (physics, hydraulics, render, app).  With it off
 * (release) the test reports itself skipped (77): the checks are compiled out. */
#include "check.h"

#include "app/opts.h"
#include "bhl/hydraulics.h"
#include "bhl/kin.h"
#include "bhl/mech.h"
#include "bhl/mesh.h"
#include "bhl/render.h"
#include "common/bhl_assert.h"

#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

typedef void (*misuse_fn)(void);

static void kin_dof_null(void)
{
    bhl_kin_dof(NULL);
}
static void kin_pin_bad_joint(void)
{
    static bhl_model m;
    bhl_pose p[BHL_MAX_BODIES] = {{0}};
    double xy[2];
    m.mech.n_joints = 2;
    bhl_kin_pin(&m, p, 5, 0, xy);
}
static void mech_step_null(void)
{
    bhl_mech_input in;
    memset(&in, 0, sizeof in);
    bhl_mech_step(NULL, &in);
}
static void relief_null_out(void)
{
    static bhl_model m;
    bhl_relief_operating_point(&m, NULL);
}
static void orifice_null_law(void)
{
    bhl_fluid f;
    memset(&f, 0, sizeof f);
    bhl_orifice_flow(NULL, &f, 1e-6, 1e5);
}
static void renderer_draw_null(void)
{
    bhl_pose p[BHL_MAX_BODIES] = {{0}};
    bhl_renderer_draw(NULL, p, NULL);
}
static void png_write_null_path(void)
{
    uint8_t px[4] = {0};
    bhl_frame f = {px, 1, 1, 4, 4, 0};
    char err[64];
    bhl_png_write(NULL, &f, NULL, err, sizeof err);
}
static void mesh_load_null(void)
{
    char err[64];
    bhl_mesh_load(NULL, NULL, NULL, err, sizeof err);
}
static void parse_bad_table(void)
{
    /* an option without a destination */
    const app_opt opts[] = {APP_OPT("--x", APP_NUM, NULL, "X", "a number", .lo = 0, .hi = 1)};
    const app_cli cli = {.verb = "try", APP_OPTS(opts)};
    char *argv[] = {"try", NULL};
    int code;
    app_parse(&cli, 1, argv, &code);
}

static const struct {
    const char *name;
    misuse_fn fn;
    const char *func, *cond; /* what the message must name */
} CASES[] = {
    {"kin_dof(NULL)", kin_dof_null, "bhl_kin_dof", "m"},
    {"kin_pin, joint 5 of 2", kin_pin_bad_joint, "bhl_kin_pin",
     "joint >= 0 && joint < m->mech.n_joints && (side == 0 || side == 1)"},
    {"mech_step(NULL)", mech_step_null, "bhl_mech_step", "mc && in"},
    {"relief_operating_point(m, NULL)", relief_null_out, "bhl_relief_operating_point", "m && rp"},
    {"orifice_flow(NULL law)", orifice_null_law, "bhl_orifice_flow", "o && f"},
    {"renderer_draw(NULL)", renderer_draw_null, "bhl_renderer_draw", "r && poses"},
    {"png_write(NULL path)", png_write_null_path, "bhl_png_write", "path && f"},
    {"mesh_load(NULL)", mesh_load_null, "bhl_mesh_load", "path"},
    {"app_parse, no destination", parse_bad_table, "app_parse",
     "c && c->verb && argv && exit_code && table_ok(c)"},
};

/* run fn in a child: 1 when it aborted with the one line naming func and cond */
static int dies_saying(misuse_fn fn, const char *func, const char *cond)
{
    int fds[2];
    if (pipe(fds)) return 0;
    pid_t pid = fork();
    if (pid < 0) return 0;
    if (pid == 0) {
        dup2(fds[1], STDERR_FILENO);
        close(fds[0]);
        signal(SIGABRT, SIG_DFL);
        fn();
        _exit(0); /* not stopped: the test fails */
    }
    close(fds[1]);
    char buf[1024];
    size_t n = 0;
    ssize_t k;
    while (n < sizeof buf - 1 && (k = read(fds[0], buf + n, sizeof buf - 1 - n)) > 0)
        n += (size_t)k;
    buf[n] = '\0';
    close(fds[0]);
    int st = 0;
    waitpid(pid, &st, 0);
    /* the sanitizers may add their own report after an abort: the first line is ours */
    char want[512];
    snprintf(want, sizeof want, ": %s: %s\n", func, cond);
    int ok = WIFSIGNALED(st) && WTERMSIG(st) == SIGABRT && strncmp(buf, "bhl: misuse: ", 13) == 0;
    char *nl = strchr(buf, '\n');
    if (ok && nl) {
        nl[1] = '\0';
        size_t lw = strlen(want), lb = strlen(buf);
        ok = lb >= lw && strcmp(buf + lb - lw, want) == 0;
    } else {
        ok = 0;
    }
    if (!ok)
        fprintf(stderr, "  status %d (signal %d), stderr: %s\n", st,
                WIFSIGNALED(st) ? WTERMSIG(st) : 0, buf);
    return ok;
}

int main(void)
{
    if (!BHL_ASSERTS_ON) {
        fprintf(stderr,
                "the assert tier is compiled out in this build (NDEBUG without BHL_ASSERTS)\n");
        return 77;
    }
    for (size_t i = 0; i < sizeof CASES / sizeof CASES[0]; i++) {
        int ok = dies_saying(CASES[i].fn, CASES[i].func, CASES[i].cond);
        if (!ok) fprintf(stderr, "  case %s\n", CASES[i].name);
        CHECK(ok);
    }
    return CHECK_DONE();
}
