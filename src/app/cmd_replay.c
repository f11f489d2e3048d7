/* cmd_replay.c: bhlsim replay FILE, a recorded session reproduced offline */
#include "app/app.h"

#include "bhl/sim.h"
#include "session/recording.h"
#include "session/session.h"

#include <stdint.h>
#include <stdio.h>
#include <string.h>

static void help(FILE *f)
{
    fputs("usage: bhlsim replay FILE [--machine M] [--out DIR] [--checkpoint F] [--render]\n"
          "                     [--salvage] [--quiet]\n"
          "\n"
          "Reproduces a session recorded by `bhlsim serve --record FILE` offline: the machine\n"
          "starts from the recorded initial condition and takes every recorded control at the\n"
          "step it was applied.  The physics runs again (it is not a playback of positions), and\n"
          "the state hashes in the recording prove it bit-exact; DIR/timeseries.csv is then\n"
          "byte-identical to the one the live session wrote.\n"
          "\n"
          "  --machine M   the machine description the session ran (checked against the\n"
          "                recording's SHA-256; default: the bundled HMK 102B)\n"
          "  --out DIR     outputs (default out/replay): timeseries.csv, summary.json, plots;\n"
          "                replaced only when empty or a complete bhlsim output\n"
          "  --checkpoint F  the state file the session's reset-to-checkpoint button used\n"
          "  --render      also render DIR/frames and DIR/video.mp4 (bhlsim render --from DIR)\n"
          "  --salvage     replay the intact part of a recording that did not close cleanly\n"
          "  --quiet       nothing on stderr but errors\n"
          "\n"
          "exit codes: 0 replayed (bit-exact), 2 bad input (or an output bhlsim may not\n"
          "            replace), 3 diverged or simulation failure, 4 I/O error, 130 interrupted\n",
          f);
}

int cmd_replay(int argc, char **argv)
{
    const char *file = NULL, *machine = NULL, *out_dir = "out/replay", *checkpoint = NULL;
    int render = 0, quiet = 0;
    bhl_replay_opts ro = bhl_replay_default_opts();
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (app_is(a, "--help") || app_is(a, "-h")) {
            help(stdout);
            return APP_OK;
        } else if (app_is(a, "--machine")) {
            if (app_need_value("replay", argc, argv, &i)) return APP_USAGE;
            machine = argv[i];
        } else if (app_is(a, "--out")) {
            if (app_need_value("replay", argc, argv, &i)) return APP_USAGE;
            out_dir = argv[i];
        } else if (app_is(a, "--checkpoint")) {
            if (app_need_value("replay", argc, argv, &i)) return APP_USAGE;
            checkpoint = argv[i];
        } else if (app_is(a, "--render")) {
            render = 1;
        } else if (app_is(a, "--salvage")) {
            ro.salvage = 1;
        } else if (app_is(a, "--quiet")) {
            quiet = 1;
        } else if (a[0] == '-') {
            fprintf(stderr, "bhlsim replay: unknown option \"%s\" (bhlsim replay --help)\n", a);
            return APP_USAGE;
        } else if (!file) {
            file = a;
        } else {
            fprintf(stderr, "bhlsim replay: one recording at a time\n");
            return APP_USAGE;
        }
    }
    if (!file) {
        help(stderr);
        return APP_USAGE;
    }
    /* the output is bhlsim's to replace, or refused before anything is read */
    int code = app_check_out_dir("replay", "--out", out_dir);
    if (code) return code;
    char err[1024];
    bhl_replay *p = bhl_replay_open(file, &ro, err, sizeof err);
    if (!p) {
        fprintf(stderr, "%s\n", err);
        return APP_USAGE;
    }
    if (!machine) machine = app_default_machine();
    bhl_model *m = bhl_model_load(machine, err, sizeof err);
    if (!m || bhl_replay_check_model(p, m, err, sizeof err) != 0) {
        fprintf(stderr, "%s\n", err);
        bhl_model_free(m);
        bhl_replay_close(p);
        return APP_USAGE;
    }
    /* the note is "" for a complete recording: nothing to say then */
    if (!quiet && bhl_replay_salvage_note(p)[0])
        fprintf(stderr, "%s\n", bhl_replay_salvage_note(p));
    const bhl_rec_header *hdr = bhl_replay_header(p);
    bhl_session *ses = bhl_session_create(m, &hdr->init, "session", out_dir, "replay", 100.0,
                                          err, sizeof err);
    if (!ses) {
        fprintf(stderr, "bhlsim replay: %s\n", err);
        bhl_model_free(m);
        bhl_replay_close(p);
        return bhl_session_create_status() == BHL_EINVAL ? APP_USAGE : APP_IO;
    }
    bhl_sim *sim = bhl_session_sim(ses);
    uint32_t ck_crc = 0;
    if (checkpoint && bhl_session_load_checkpoint(ses, checkpoint, &ck_crc, err, sizeof err) != 0) {
        fprintf(stderr, "%s\n", err);
        bhl_session_destroy(ses);
        bhl_model_free(m);
        bhl_replay_close(p);
        return APP_USAGE;
    }
    bhl_replay_step st;
    int rc;
    unsigned long checks = 0;
    while ((rc = bhl_replay_next(p, &st)) >= 0) {
        if (app_stop) {
            fprintf(stderr, "bhlsim replay: interrupted at step %llu; nothing written\n",
                    (unsigned long long)st.step);
            code = APP_INTR;
            break;
        }
        if (st.check) {
            checks++;
            if (bhl_rec_state_hash(bhl_sim_out(sim), hdr->n_bodies, hdr->n_pins) != st.hash) {
                fprintf(stderr, "bhlsim replay: %s: diverged from the recording at step %llu\n",
                        file, (unsigned long long)st.step);
                code = APP_SIM;
                break;
            }
        }
        if (rc == 0) break;
        int e = st.reset ? bhl_session_reset(ses) : BHL_OK;
        if (e == BHL_OK && st.restore) {
            if (!checkpoint || st.restore_crc != ck_crc) {
                fprintf(stderr,
                        "bhlsim replay: %s: the session restored a checkpoint at step %llu; give "
                        "the same state file with --checkpoint FILE%s\n",
                        file, (unsigned long long)st.step, checkpoint ? " (this one differs)" : "");
                code = APP_USAGE;
                break;
            }
            e = bhl_session_restore(ses);
        }
        if (e == BHL_OK) e = bhl_session_step(ses, &st.u);
        if (e != BHL_OK) {
            fprintf(stderr, "bhlsim replay: %s\n", bhl_session_error(ses));
            if (*bhl_sim_dump(sim)) fprintf(stderr, "state at the failure:\n%s", bhl_sim_dump(sim));
            code = app_exit_code(e);
            break;
        }
    }
    /* the summary and plots, the frames and video with --render, all in the temporary
     * directory; then it goes into place as a whole (an interrupt at any point: as it was) */
    unsigned long long steps = (unsigned long long)bhl_sim_out(sim)->step;
    if (code == APP_OK) {
        bhl_run_result res;
        int e = bhl_session_write(ses, 1, &app_stop, &res, err, sizeof err);
        int said = 0;
        if (e == BHL_OK && render) {
            /* (it says where it was interrupted) */
            code = app_render_into(bhl_session_dir(ses), quiet);
            if (code != APP_OK) e = -1, said = 1;
        }
        if (e == BHL_OK) e = bhl_session_commit(ses, &app_stop, err, sizeof err);
        if (app_stop && e != BHL_OK) {
            if (!said)
                fprintf(stderr, "bhlsim replay: interrupted while writing the outputs; nothing "
                        "written\n");
            code = APP_INTR;
        } else if (e > 0) {
            fprintf(stderr, "bhlsim replay: %s\n", err);
            code = app_exit_code(e);
        } else if (e == BHL_OK && !quiet) {
            fprintf(stderr, "bhlsim replay: %llu steps, %lu state hashes matched -> %s/\n", steps,
                    checks, out_dir);
        }
    }
    bhl_session_destroy(ses);
    bhl_replay_close(p);
    bhl_model_free(m);
    return code;
}
