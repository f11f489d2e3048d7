/* cmd_serve.c: bhlsim serve, the real-time back end of a training simulator */
#include "app/app.h"

#include "bhl/sim.h"
#include "common/util.h"
#include "net/auth.h"
#include "session/recording.h"
#include "net/server.h"
#include "session/session.h"

#include <arpa/inet.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void help(FILE *f)
{
    fputs("usage: bhlsim serve [--machine M] [--bind ADDR] [--port P] [--state-hz HZ]\n"
          "                    [--record FILE] [--out DIR] [--payload KG] [--step S]\n"
          "                    [--rt-priority N] [--spin-us US] [--watchdog S] [--duration S]\n"
          "                    [--checkpoint FILE] [--key FILE] [--quiet]\n"
          "\n"
          "Runs the machine in real time (one step per --step of wall time, paced to the\n"
          "monotonic clock) and serves one client over UDP: input datagrams (levers, throttle,\n"
          "buttons) in, state datagrams out (docs/protocol.md).  SIGINT or SIGTERM stops it\n"
          "cleanly: the recording is closed and --out DIR gets the session's timeseries.csv,\n"
          "summary.json (operator metrics) and server.json (jitter, overruns, drop counters).\n"
          "\n"
          "  --machine M      machine description (default: the bundled HMK 102B)\n"
          "  --bind ADDR      numeric address to listen on (default 127.0.0.1: loopback only;\n"
          "                   any other address needs --key)\n"
          "  --port P         UDP port (default 7770)\n"
          "  --state-hz HZ    state datagrams per second to the session holder (default 60)\n"
          "  --record FILE    record every applied input for `bhlsim replay` (a new file, or a\n"
          "                   recording bhlsim wrote; kept as FILE.tmp-PID until it closes)\n"
          "  --out DIR        write the session's outputs there when it ends (a new, empty or\n"
          "                   bhlsim output directory: anything else is refused at the start)\n"
          "  --payload KG     mass in the bucket (default 0)\n"
          "  --step S         machine step, s (default 0.001)\n"
          "  --rt-priority N  SCHED_FIFO priority 1..99 (needs root or CAP_SYS_NICE)\n"
          "  --spin-us US     busy-wait the last US microseconds before each step instead of\n"
          "                   sleeping (lower wake-up jitter for a core; default 0)\n"
          "  --watchdog S     levers to neutral after this long without valid input (0.25)\n"
          "  --duration S     stop after this much wall time (default: until SIGINT/SIGTERM)\n"
          "  --checkpoint F   a state saved by `bhlsim run --checkpoint-at T F` (same machine,\n"
          "                   step and payload): the reset-to-checkpoint button restores it\n"
          "  --key FILE       pre-shared key (`bhlsim keygen FILE`): every datagram is\n"
          "                   authenticated and replays are refused; without it the server\n"
          "                   listens on loopback only, for local development\n"
          "  --quiet          no session log or statistics on stderr\n"
          "\n"
          "exit codes: 0 stopped cleanly (SIGINT, SIGTERM, SIGHUP, --duration), 2 bad input (or\n"
          "an output bhlsim may not replace), 3 simulation failure, 4 I/O error\n",
          f);
}

/* the session behind the server's machine interface */
static int s_step(void *ctx, const bhl_controls *u)
{
    return bhl_session_step(ctx, u);
}
static int s_reset(void *ctx)
{
    return bhl_session_reset(ctx);
}
static int s_restore(void *ctx)
{
    return bhl_session_restore(ctx);
}
static const bhl_sim_output *s_out(void *ctx)
{
    return bhl_sim_out(bhl_session_sim(ctx));
}
static const char *s_error(void *ctx)
{
    return bhl_session_error(ctx);
}

/* the server's log lines, with the program's prefix */
static void log_stderr(void *ctx, const char *line)
{
    (void)ctx;
    fprintf(stderr, "bhlsim serve: %s\n", line);
}

/* the arguments against each other and the files they name: 0, or exit 2 with the one line
 * naming the option (a bad --bind is a bad argument, not an I/O error found later) */
static int check_args(const bhl_server_opts *o, double step, const char *out_dir)
{
    unsigned char addr[16];
    if (o->bind_addr && inet_pton(AF_INET, o->bind_addr, addr) != 1 &&
        inet_pton(AF_INET6, o->bind_addr, addr) != 1) {
        fprintf(stderr, "bhlsim serve: --bind: must be a numeric IPv4 or IPv6 address (is \"%s\")\n",
                o->bind_addr);
        return APP_USAGE;
    }
    if (o->state_rate_hz > 1.0 / step * (1 + 1e-9)) {
        fprintf(stderr, "bhlsim serve: --state-hz: %g is more than one state a step (at most %g "
                "with --step %g)\n", o->state_rate_hz, 1.0 / step, step);
        return APP_USAGE;
    }
    int code = out_dir ? app_check_out_dir("serve", "--out", out_dir) : 0;
    if (!code && o->record_path)
        code = app_check_out_file("serve", "--record", o->record_path, bhl_recorder_check);
    return code;
}

int cmd_serve(int argc, char **argv)
{
    const char *machine = NULL, *out_dir = NULL, *checkpoint = NULL, *key_file = NULL;
    uint8_t key[BHL_NET_KEY_SIZE];
    bhl_server_opts o = bhl_server_default_opts();
    double payload = 0, step = 1e-3, v;
    int quiet = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (app_is(a, "--help") || app_is(a, "-h")) {
            help(stdout);
            return APP_OK;
        } else if (app_is(a, "--machine")) {
            if (app_need_value("serve", argc, argv, &i)) return APP_USAGE;
            machine = argv[i];
        } else if (app_is(a, "--bind")) {
            if (app_need_value("serve", argc, argv, &i)) return APP_USAGE;
            o.bind_addr = argv[i];
        } else if (app_is(a, "--port")) {
            if (app_number("serve", a, i + 1 < argc ? argv[++i] : NULL, 0, 65535, &v))
                return APP_USAGE;
            o.port = (int)v;
        } else if (app_is(a, "--state-hz")) {
            if (app_number("serve", a, i + 1 < argc ? argv[++i] : NULL, 1, 1000, &o.state_rate_hz))
                return APP_USAGE;
        } else if (app_is(a, "--record")) {
            if (app_need_value("serve", argc, argv, &i)) return APP_USAGE;
            o.record_path = argv[i];
        } else if (app_is(a, "--out")) {
            if (app_need_value("serve", argc, argv, &i)) return APP_USAGE;
            out_dir = argv[i];
        } else if (app_is(a, "--checkpoint")) {
            if (app_need_value("serve", argc, argv, &i)) return APP_USAGE;
            checkpoint = argv[i];
        } else if (app_is(a, "--key")) {
            if (app_need_value("serve", argc, argv, &i)) return APP_USAGE;
            key_file = argv[i];
        } else if (app_is(a, "--payload")) {
            if (app_number("serve", a, i + 1 < argc ? argv[++i] : NULL, 0, 20000, &payload))
                return APP_USAGE;
        } else if (app_is(a, "--step")) {
            if (app_number("serve", a, i + 1 < argc ? argv[++i] : NULL, 1e-4, 0.01, &step))
                return APP_USAGE;
        } else if (app_is(a, "--rt-priority")) {
            if (app_number("serve", a, i + 1 < argc ? argv[++i] : NULL, 0, 99, &v))
                return APP_USAGE;
            o.rt_priority = (int)v;
        } else if (app_is(a, "--spin-us")) {
            if (app_number("serve", a, i + 1 < argc ? argv[++i] : NULL, 0, 900, &v))
                return APP_USAGE;
            o.spin_s = v * 1e-6;
        } else if (app_is(a, "--watchdog")) {
            if (app_number("serve", a, i + 1 < argc ? argv[++i] : NULL, 0.01, 60, &o.watchdog_s))
                return APP_USAGE;
            /* the session is held at least as long as the watchdog waits (no option of its
             * own: a longer watchdog keeps the holder too) */
            if (o.holder_timeout_s < o.watchdog_s) o.holder_timeout_s = o.watchdog_s;
        } else if (app_is(a, "--duration")) {
            if (app_number("serve", a, i + 1 < argc ? argv[++i] : NULL, 0, 1e7, &o.duration_s))
                return APP_USAGE;
        } else if (app_is(a, "--quiet")) {
            quiet = 1;
        } else {
            fprintf(stderr, "bhlsim serve: unknown argument \"%s\" (bhlsim serve --help)\n", a);
            return APP_USAGE;
        }
    }
    int code = check_args(&o, step, out_dir);
    if (code) return code;
    o.log = !quiet;
    o.log_fn = log_stderr;
    /* beyond this host only with a key; the key file before anything else is loaded */
    if (!key_file && bhl_net_addr_is_loopback(o.bind_addr) == 0) {
        fprintf(stderr,
                "bhlsim serve: --bind %s is not a loopback address: serving beyond this host "
                "needs --key FILE (bhlsim keygen FILE makes one)\n",
                o.bind_addr);
        return APP_USAGE;
    }
    if (key_file) {
        if (app_load_key("serve", key_file, key, &code)) return code;
        o.key = key;
    }
    char err[1024];
    if (!machine) machine = app_default_machine();
    bhl_model *m = bhl_model_load(machine, err, sizeof err);
    if (!m) {
        fprintf(stderr, "%s\n", err);
        return APP_USAGE;
    }
    bhl_sim_init init = bhl_sim_default_init(m);
    init.payload_kg = payload;
    init.step = step;
    bhl_session *ses =
        bhl_session_create(m, &init, "session", out_dir, "serve", 100.0, err, sizeof err);
    if (!ses) {
        fprintf(stderr, "bhlsim serve: %s\n", err);
        bhl_model_free(m);
        return bhl_session_create_status() == BHL_EINVAL ? APP_USAGE : APP_IO;
    }
    bhl_machine mc = {0};
    mc.ctx = ses;
    mc.step = s_step;
    mc.reset = s_reset;
    mc.out = s_out;
    mc.error = s_error;
    mc.step_s = step;
    mc.n_bodies = m->mech.n_bodies;
    mc.n_pins = m->mech.n_joints;
    if (checkpoint) {
        if (bhl_session_load_checkpoint(ses, checkpoint, &mc.restore_crc, err, sizeof err) != 0) {
            fprintf(stderr, "%s\n", err);
            bhl_session_destroy(ses);
            bhl_model_free(m);
            return APP_USAGE;
        }
        mc.restore = s_restore;
    }
    bhl_server *srv = bhl_server_create(m, &mc, &init, NULL, &o, err, sizeof err);
    if (!srv) {
        fprintf(stderr, "bhlsim serve: %s\n", err);
        bhl_session_destroy(ses);
        bhl_model_free(m);
        return APP_IO;
    }
    app_catch_signals();
    if (!quiet)
        fprintf(stderr, "bhlsim serve: %s on udp %s:%d, %g ms steps, states at %g Hz%s%s\n",
                m->name, o.bind_addr, bhl_server_port(srv), step * 1e3, o.state_rate_hz,
                o.record_path ? ", recording to " : "", o.record_path ? o.record_path : "");
    int rc = bhl_server_run(srv, &app_stop);
    int exit_code = app_exit_code(rc);
    if (rc != BHL_OK && rc != BHL_EINTR)
        fprintf(stderr, "bhlsim serve: %s\n", bhl_server_error(srv));
    if (rc == BHL_EINTR) exit_code = APP_OK; /* a requested stop is a clean end */
    /* the recording first (its END record), then the statistics and the outputs */
    if (bhl_server_close_recording(srv) != BHL_OK) {
        fprintf(stderr, "bhlsim serve: %s\n", bhl_server_error(srv));
        exit_code = APP_IO;
    }
    const bhl_server_stats *st = bhl_server_stats_get(srv);
    unsigned long long dropped = 0;
    for (int k = 1; k < BHL_DROP_COUNT; k++) dropped += st->input.drops[k];
    if (!quiet) {
        double n = st->ticks > 0 ? (double)st->ticks : 1;
        fprintf(stderr,
                "bhlsim serve: %llu steps, %llu overruns (%.3f %%), jitter p99 %.3f ms, state "
                "latency median %.3f ms; %llu datagrams, %llu dropped\n",
                (unsigned long long)st->ticks, (unsigned long long)st->overruns,
                100.0 * (double)st->overruns / n, bhl_hist_quantile(&st->jitter, 0.99) * 1e3,
                bhl_hist_quantile(&st->apply_latency, 0.5) * 1e3,
                (unsigned long long)st->datagrams, dropped);
    }
    if (out_dir) {
        char path[BHL_PATH_MAX + 64];
        snprintf(path, sizeof path, "%s/server.json", bhl_session_dir(ses));
        if (bhl_server_write_summary(srv, path, err, sizeof err) != BHL_OK) {
            fprintf(stderr, "bhlsim serve: %s\n", err);
            exit_code = APP_IO;
        }
    }
    bhl_server_destroy(srv);
    if (out_dir) {
        bhl_run_result res;
        int frc = bhl_session_finish(ses, 1, &res, err, sizeof err);
        if (frc != BHL_OK) {
            fprintf(stderr, "bhlsim serve: %s\n", err);
            exit_code = app_exit_code(frc);
        } else if (!quiet) {
            fprintf(stderr, "bhlsim serve: session outputs in %s/\n", out_dir);
        }
    }
    bhl_session_destroy(ses);
    bhl_model_free(m);
    return exit_code;
}
