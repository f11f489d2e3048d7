/* test_net_sim: the server drives the real co-simulation (bhl_sim through
 * bhl_machine_wrap_sim): a live session with lever motion to the end stops, a reset and a
 * pause is recorded, then replayed into a fresh bhl_sim: every state hash matches, so the
 * replay is bit-exact.  The state datagram carries the machine's counts and decodes. */
#include "check.h"
#include "session/recording.h"
#include "net/server.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* the client's handshake with a server stepped by hand: hello, a step, the challenge */
static int handshake(bhl_server *s, bhl_client *c)
{
    for (int i = 0; i < 10; i++) {
        bhl_state_msg st;
        bhl_client_status cs;
        bhl_client_send(c, 0, 0, 0, 0);
        bhl_server_step_once(s);
        bhl_client_recv(c, &st, 0.02);
        bhl_client_status_get(c, &cs);
        if (cs.challenge) return 0;
        usleep(20000); /* answers are at most at the state rate */
    }
    return -1;
}

int main(void)
{
    char err[BHL_ERRLEN], rec[256];
    bhl_model *m = bhl_model_load(BHL_SOURCE_DIR "/assets/machines/hmk102b.json", err, sizeof err);
    if (!m) {
        fprintf(stderr, "%s\n", err);
        return 1;
    }
    snprintf(rec, sizeof rec, "/tmp/bhl_test_net_sim_%d.rec", (int)getpid());
    bhl_sim_init init = bhl_sim_default_init(m);
    bhl_sim *sim = bhl_sim_create(m, &init, err, sizeof err);
    if (!sim) {
        fprintf(stderr, "%s\n", err);
        return 1;
    }
    bhl_machine mc;
    bhl_machine_wrap_sim(&mc, sim, m, init.step);
    CHECK(mc.n_bodies == m->mech.n_bodies && mc.n_pins == m->mech.n_joints);
    bhl_server_opts o = bhl_server_default_opts();
    o.port = 0;
    o.record_path = rec;
    o.record_hash_interval = 50;
    bhl_server *s = bhl_server_create(m, &mc, &init, NULL, &o, err, sizeof err);
    bhl_client *c = s ? bhl_client_open("127.0.0.1", bhl_server_port(s), err, sizeof err) : NULL;
    if (!s || !c) {
        fprintf(stderr, "%s\n", err);
        return 1;
    }
    /* the static design loads of the thesis' design case were found */
    const bhl_metrics *mt = bhl_server_metrics(s);
    int designs = 0;
    for (int j = 0; j < mt->c.n_pins; j++) designs += mt->c.design_force[j] > 0;
    CHECK(designs > 0);
    /* 1.5 s of machine time: throttle up, lift and curl, a reset, a pause */
    CHECK(handshake(s, c) == 0);
    for (int i = 0; i < 1500; i++) {
        double lift = i < 700 ? 1.0 : -0.5, bucket = i < 400 ? 0 : 0.6;
        uint32_t buttons = (i >= 900 && i < 903) ? BHL_BTN_RESET : 0;
        if (i >= 1100 && i < 1150) buttons |= BHL_BTN_PAUSE;
        if (i % 4 == 0) bhl_client_send(c, lift, bucket, i < 300 ? i / 300.0 : 1.0, buttons);
        int rc = bhl_server_step_once(s);
        CHECK(rc == BHL_OK);
        if (rc != BHL_OK) {
            fprintf(stderr, "%s\n", bhl_server_error(s));
            break;
        }
    }
    const bhl_server_stats *st = bhl_server_stats_get(s);
    uint64_t steps = st->machine_steps;
    CHECK(steps > 1300 && steps < 1500);
    CHECK(bhl_server_core(s)->n.resets == 1);
    /* a state from the real machine */
    bhl_state_msg msg;
    int got = 0;
    while (bhl_client_recv(c, &msg, 0.05) == 1) got = 1;
    CHECK(got);
    CHECK(msg.n_bodies == m->mech.n_bodies && msg.n_pins == m->mech.n_joints);
    CHECK(msg.n_nodes == BHL_N_COUNT && msg.engine_speed > m->hyd.engine.low_idle);
    uint32_t live = bhl_rec_state_hash(bhl_sim_out(sim), mc.n_bodies, mc.n_pins);
    CHECK(bhl_server_close_recording(s) == BHL_OK);
    bhl_client_close(c);
    bhl_server_destroy(s);
    bhl_sim_destroy(sim);
    /* replay into a fresh co-simulation */
    bhl_replay *p = bhl_replay_open(rec, NULL, err, sizeof err);
    CHECK(p != NULL);
    if (!p) {
        fprintf(stderr, "%s\n", err);
        return CHECK_DONE();
    }
    CHECK(bhl_replay_check_model(p, m, err, sizeof err) == BHL_OK);
    const bhl_rec_header *h = bhl_replay_header(p);
    bhl_sim *again = bhl_sim_create(m, &h->init, err, sizeof err);
    CHECK(again != NULL);
    bhl_replay_step rs;
    int rc, checks = 0, mismatches = 0;
    uint64_t first_bad = 0;
    while (again && (rc = bhl_replay_next(p, &rs)) >= 0) {
        if (rs.check) {
            checks++;
            if (bhl_rec_state_hash(bhl_sim_out(again), h->n_bodies, h->n_pins) != rs.hash &&
                !mismatches++)
                first_bad = rs.step;
        }
        if (rc == 0) break;
        if (rs.reset) CHECK(bhl_sim_reset(again) == BHL_OK);
        CHECK(bhl_sim_step(again, &rs.u) == BHL_OK);
    }
    if (mismatches)
        fprintf(stderr, "replay diverged at step %llu\n", (unsigned long long)first_bad);
    CHECK(mismatches == 0);
    CHECK(checks >= (int)(steps / 50));
    CHECK(again && bhl_rec_state_hash(bhl_sim_out(again), h->n_bodies, h->n_pins) == live);
    bhl_sim_destroy(again);
    bhl_replay_close(p);
    remove(rec);
    bhl_model_free(m);
    return CHECK_DONE();
}
