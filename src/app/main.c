/* main.c: bhlsim, the command line: dispatch to a verb */
#include "app/app.h"

#include "bhl/bhl.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

volatile sig_atomic_t app_stop = 0;

static void on_signal(int sig)
{
    (void)sig;
    app_stop = 1;
}

void app_handle(int sig, void (*fn)(int))
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = fn;
    sigemptyset(&sa.sa_mask);
    sigaction(sig, &sa, NULL);
}

void app_catch_signals(void)
{
    app_handle(SIGINT, on_signal);
    app_handle(SIGTERM, on_signal);
    /* a SIGHUP ignored by whoever started us (nohup) stays ignored */
    struct sigaction old;
    if (sigaction(SIGHUP, NULL, &old) == 0 && old.sa_handler != SIG_IGN)
        app_handle(SIGHUP, on_signal);
}

int app_stderr_tty(void)
{
    return isatty(STDERR_FILENO);
}

int app_exit_code(int status)
{
    switch (status) {
    case BHL_OK:
        return APP_OK;
    case BHL_EINVAL:
    case BHL_EVERSION:
        return APP_USAGE;
    case BHL_ESOLVER:
    case BHL_ENONFINITE:
        return APP_SIM;
    case BHL_EINTR:
        return APP_INTR;
    default:
        return APP_IO;
    }
}

static const struct verb {
    const char *name;
    int (*fn)(int, char **);
    const char *what;
} verbs[] = {
    {"run", cmd_run, "simulate a scenario: timeseries.csv, summary.json, plots"},
    {"check", cmd_check, "validate a machine description; mass properties, DOF, static loads"},
    {"render", cmd_render, "simulate (or re-render a run) to PNG frames and video.mp4"},
    {"serve", cmd_serve, "real-time back end for a training simulator (UDP)"},
    {"replay", cmd_replay, "reproduce a recorded session offline, bit-exactly"},
    {"drive", cmd_drive, "play a scenario's inputs against a running server"},
    {"joystick", cmd_joystick, "drive a running server from a joystick or the keyboard"},
    {"keygen", cmd_keygen, "make a pre-shared key file for serve, drive and joystick"},
};

static void usage(FILE *f)
{
    fprintf(f, "bhlsim %s: simulator back end for the loader of a backhoe-loader\n\n",
            BHL_VERSION_STRING);
    fprintf(f, "usage: bhlsim VERB [options]   (bhlsim VERB --help for each)\n\n");
    for (size_t i = 0; i < sizeof verbs / sizeof verbs[0]; i++)
        fprintf(f, "  %-9s %s\n", verbs[i].name, verbs[i].what);
    fprintf(f, "\nexit codes: 0 success, 2 bad input (also an output that is not bhlsim's to\n"
               "            replace), 3 simulation failure, 4 I/O error, 130 interrupted\n"
               "            (SIGINT, SIGTERM or SIGHUP)\n"
               "\nbhlsim replaces or removes only what it wrote: an output directory only when\n"
               "it is absent, empty or a complete bhlsim output (its .bhlsim-output marker\n"
               "lists every file), never ., .., /, the home or working directory or a link;\n"
               "a file it writes only over a file of its own format (docs/hardening.md).\n");
}

int main(int argc, char **argv)
{
    /* from the first moment: a signal while a file loads ends the verb at its next look (exit
     * 130), never half-way through a write */
    app_catch_signals();
    if (argc < 2 || !strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") ||
        !strcmp(argv[1], "help")) {
        usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? APP_USAGE : APP_OK;
    }
    if (!strcmp(argv[1], "--version")) {
        printf("bhlsim %s\n", BHL_VERSION_STRING);
        return APP_OK;
    }
    for (size_t i = 0; i < sizeof verbs / sizeof verbs[0]; i++)
        if (!strcmp(argv[1], verbs[i].name)) return verbs[i].fn(argc - 1, argv + 1);
    fprintf(stderr, "bhlsim: unknown verb \"%s\" (bhlsim --help lists them)\n", argv[1]);
    return APP_USAGE;
}
