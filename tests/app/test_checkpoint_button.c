/* test_checkpoint_button.c BHLSIM: the server's reset-to-checkpoint button restores a state
 * saved by `bhlsim run --checkpoint-at` (the same mechanism as --resume), the recording notes
 * it, and `bhlsim replay --checkpoint FILE` reproduces the session byte for byte (without the
 * file the replay refuses, naming the step). */
#include "bhl/net.h"
#include "bhl/run.h"
#include "check.h"
#include "common/cases.h"

#include <signal.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#define SRC BHL_SOURCE_DIR
extern char **environ;

static int run_cmd(char **argv)
{
    pid_t pid;
    if (posix_spawn(&pid, argv[0], NULL, NULL, argv, environ) != 0) return -1;
    int st;
    waitpid(pid, &st, 0);
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

static void sleep_s(double s)
{
    struct timespec ts = {(time_t)s, (long)((s - (long)s) * 1e9)};
    nanosleep(&ts, NULL);
}

int main(int argc, char **argv)
{
    if (argc < 2) return 2;
    char *bhlsim = argv[1];
    char err[1024], dump[4096];
    /* a state at t = 5 s of the verification run (the arm half way up) */
    bhl_scenario *sc = bhl_scenario_load(SRC "/scenarios/verification.json", err, sizeof err);
    bhl_model *m = sc ? bhl_model_load(sc->machine_path, err, sizeof err) : NULL;
    CHECK(sc && m);
    if (!sc || !m) return CHECK_DONE();
    bhl_run_opts o = bhl_run_default_opts();
    o.plots = 0;
    o.out_dir = "ckbtn-run";
    o.checkpoint_at = 5.0;
    o.checkpoint_path = "ckbtn.bhl";
    bhl_run_result r;
    CHECK(bhl_run(sc, m, &o, &r, err, sizeof err, dump, sizeof dump) == BHL_OK);

    /* the server, offering the checkpoint */
    int port = 30000 + getpid() % 20000;
    char ports[16];
    snprintf(ports, sizeof ports, "%d", port);
    char *sargv[] = {bhlsim,     "serve",     "--port", ports,        "--checkpoint", "ckbtn.bhl",
                     "--record", "ckbtn.rec", "--out",  "ckbtn-live", "--quiet",      NULL};
    pid_t spid;
    CHECK(posix_spawn(&spid, bhlsim, NULL, NULL, sargv, environ) == 0);
    sleep_s(0.4);
    bhl_client *c = bhl_client_open("127.0.0.1", port, err, sizeof err);
    CHECK(c != NULL);
    double t_before = -1, t_after = -1;
    bhl_state_msg st;
    for (int k = 0; c && k < 120; k++) {
        /* 0.6 s of throttle, then the button (held for a few datagrams), then more driving */
        uint32_t buttons = k >= 60 && k < 64 ? BHL_BTN_RESET_CHECKPOINT : 0;
        bhl_client_send(c, 0.5, 0, 1.0, buttons);
        if (bhl_client_recv(c, &st, 0.05) == 1) {
            if (k == 58) t_before = st.t;
            if (k == 70) t_after = st.t;
        }
        sleep_s(0.01);
    }
    printf("machine time before the button %.3f s, after it %.3f s\n", t_before, t_after);
    CHECK(t_before > 0 && t_before < 2.0);
    CHECK(t_after >= 5.0 && t_after < 5.5);
    bhl_client_close(c);
    kill(spid, SIGTERM);
    int wst;
    waitpid(spid, &wst, 0);
    CHECK(WIFEXITED(wst) && WEXITSTATUS(wst) == 0);

    /* the replay needs the same state file; then it is byte-identical */
    char *rargv[] = {bhlsim,         "replay",  "ckbtn.rec", "--checkpoint", "ckbtn.bhl", "--out",
                     "ckbtn-replay", "--quiet", NULL};
    CHECK(run_cmd(rargv) == 0);
    size_t na = 0, nb = 0;
    char *a = cases_slurp("ckbtn-live/timeseries.csv", &na);
    char *b = cases_slurp("ckbtn-replay/timeseries.csv", &nb);
    CHECK(a && b && na > 1000 && na == nb && memcmp(a, b, na) == 0);
    free(a);
    free(b);
    char *nargv[] = {bhlsim, "replay", "ckbtn.rec", "--out", "ckbtn-replay2", "--quiet", NULL};
    CHECK(run_cmd(nargv) == 2);
    bhl_model_free(m);
    bhl_scenario_free(sc);
    return CHECK_DONE();
}
