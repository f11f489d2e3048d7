/* app.h: shared pieces of the bhlsim command line (one file per verb: cmd_*.c) */
#ifndef BHL_APP_APP_H
#define BHL_APP_APP_H

#include <signal.h>
#include <stddef.h>

/* exit codes of every verb */
enum {
    APP_OK = 0,
    APP_USAGE = 2,  /* bad input: arguments, files (one line FILE: key.path: reason) */
    APP_SIM = 3,    /* simulation failure (time, cause, state dump) */
    APP_IO = 4,     /* input/output error, missing facility */
    APP_INTR = 130, /* interrupted by SIGINT, SIGTERM or SIGHUP (all three: 130) */
};

/* a bhl_status as an exit code */
int app_exit_code(int status);

/* set by SIGINT, SIGTERM or SIGHUP; main() catches them before any verb runs (a verb stops at
 * the next point it looks, its output as it was: exit 130) */
extern volatile sig_atomic_t app_stop;
void app_catch_signals(void);
/* sig handled by fn (or SIG_DFL, SIG_IGN), no other signal blocked meanwhile, no flags
 * (async-signal-safe: handlers may call it) */
void app_handle(int sig, void (*fn)(int));
/* 1 when a stop was asked for; prints "bhlsim VERB: interrupted; nothing written" then */
int app_interrupted(const char *verb);

/* may DIR, given as option OPT, be written (bhl_out_check)?  0, or the exit code with the one
 * line "bhlsim VERB: OPT DIR: reason" printed (2: not bhlsim's to replace, 4: cannot read) */
int app_check_out_dir(const char *verb, const char *opt, const char *dir);
/* the same for a file argument, with its format's check (bhl_sim_save_check, ...) */
int app_check_out_file(const char *verb, const char *opt, const char *path,
                       int (*check)(const char *path, char *err, size_t errlen));

/* the frames and video of the run in DIR (its timeseries.csv) written into DIR itself (a
 * directory bhlsim is building: replay --render); an exit code, messages printed */
int app_render_into(const char *dir, int quiet);

/* stderr is a terminal (progress lines make sense) */
int app_stderr_tty(void);

/* the bundled machine description (bhlsim serve's default) */
const char *app_default_machine(void);
/* --key FILE of serve, drive, joystick: 0 with the key read, or -1 with the one-line message
 * printed (the exit code in *code: 2 bad file, 4 I/O) */
int app_load_key(const char *verb, const char *path, unsigned char key[32], int *code);

/* a scenario and the machine it names: 0 with both set, or -1 with the loader's one-line
 * message printed and nothing left allocated */
struct bhl_scenario;
struct bhl_model;
int app_load_scenario(const char *path, struct bhl_scenario **sc, struct bhl_model **m);

/* the verbs */
int cmd_run(int argc, char **argv);
int cmd_check(int argc, char **argv);
int cmd_render(int argc, char **argv);
int cmd_serve(int argc, char **argv);
int cmd_replay(int argc, char **argv);
int cmd_drive(int argc, char **argv);
int cmd_joystick(int argc, char **argv);
int cmd_keygen(int argc, char **argv);

#endif
