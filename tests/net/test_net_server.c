/* test_net_server: the UDP server on loopback with the fake machine.
 *  - 100 000 random and mutated datagrams through the live socket leave it running, with
 *    drop counters equal, reason by reason, to a reference state machine fed the same bytes;
 *  - a second client cannot hijack a live session, hears BUSY (a control datagram, no
 *    machine state), and takes over after the holder timed out; the watchdog neutralises a
 *    silent holder and releases on input;
 *  - a recorded session replays bit-exactly into a fresh machine (every state hash matches);
 *  - the paced loop keeps its step rate, sends states, stops on the flag, writes a summary. */
#include "check.h"
#include "common/json.h"
#include "hostile.h"
#include "net/fake.h"
#include "session/recording.h"
#include "net/server.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static bhl_model *model;
static char dir[256];

static void sleep_s(double s)
{
    struct timespec ts = {(time_t)s, (long)((s - (double)(time_t)s) * 1e9)};
    nanosleep(&ts, NULL);
}

/* a server on a free loopback port with a fresh fake machine */
typedef struct rig {
    bhl_fake *fake;
    bhl_machine mc;
    bhl_server *srv;
    bhl_client *a, *b;
} rig;

static int rig_open(rig *r, bhl_server_opts *o)
{
    char err[BHL_ERRLEN];
    memset(r, 0, sizeof *r);
    bhl_sim_init init = bhl_fake_default_init(model);
    r->fake = bhl_fake_create(model, &init, NULL, err, sizeof err);
    if (!r->fake) {
        fprintf(stderr, "%s\n", err);
        return -1;
    }
    bhl_fake_machine(r->fake, &r->mc);
    o->port = 0;
    r->srv = bhl_server_create(model, &r->mc, &init, NULL, o, err, sizeof err);
    if (!r->srv) {
        fprintf(stderr, "%s\n", err);
        return -1;
    }
    r->a = bhl_client_open("127.0.0.1", bhl_server_port(r->srv), err, sizeof err);
    r->b = bhl_client_open("127.0.0.1", bhl_server_port(r->srv), err, sizeof err);
    return r->a && r->b ? 0 : -1;
}

/* a client's handshake with the manually stepped server: hello, a step, the challenge */
static int handshake(rig *r, bhl_client *c)
{
    for (int i = 0; i < 10; i++) {
        bhl_client_send(c, 0, 0, 0, 0);
        bhl_server_step_once(r->srv);
        bhl_state_msg m;
        bhl_client_recv(c, &m, 0.02);
        bhl_client_status cs;
        bhl_client_status_get(c, &cs);
        if (cs.challenge) return 0;
        sleep_s(0.02); /* answers are at most at the state rate */
    }
    return -1;
}

static void rig_close(rig *r)
{
    bhl_client_close(r->a);
    bhl_client_close(r->b);
    bhl_server_destroy(r->srv);
    bhl_fake_destroy(r->fake);
}

/* 100 000 hostile datagrams through the live socket */
static void test_flood(void)
{
    bhl_server_opts o = bhl_server_default_opts();
    o.watchdog_s = 30; /* the reference machine runs on no clock: keep time out of it */
    o.holder_timeout_s = 60;
    o.max_datagrams_per_step = 256;
    rig r;
    if (rig_open(&r, &o) != 0) {
        CHECK(0);
        return;
    }
    /* the client's handshake; the reference knows the challenge it gave */
    CHECK(handshake(&r, r.a) == 0);
    bhl_client_status cs;
    bhl_client_status_get(r.a, &cs);
    uint64_t challenge = cs.challenge;
    CHECK(challenge == bhl_server_core(r.srv)->challenge);
    bhl_core_counters base = bhl_server_core(r.srv)->n;
    uint64_t base_datagrams = bhl_server_stats_get(r.srv)->datagrams;
    bhl_core ref;
    bhl_core_opts co = {(int64_t)30e9, (int64_t)60e9, {0}, {0}};
    bhl_core_init(&ref, &co, &model->op, 0);
    ref.challenge = challenge;
    static const uint8_t nokey[32] = {0};
    bhl_peer peer = {4, 1, {127, 0, 0, 1}};
    uint32_t id = bhl_client_id(r.a), last_ok = 0;
    const int N = 100000;
    for (int i = 0; i < N; i++) {
        uint8_t b[256];
        uint32_t seq = (uint32_t)(i + 1);
        if (next_u64() % 16 == 0) seq -= (uint32_t)(next_u64() % 3);
        size_t n = make_hostile_input(b, sizeof b, id, seq, challenge, nokey);
        if (bhl_core_receive(&ref, b, n, &peer, 0) == BHL_DROP_NONE) last_ok = ref.last_seq;
        CHECK(bhl_client_send_raw(r.a, b, n) == BHL_OK);
        if (i % 64 == 63) {
            CHECK(bhl_server_step_once(r.srv) == BHL_OK);
            /* read the states, or the client's full socket would drop the newest */
            bhl_state_msg m;
            while (bhl_client_recv(r.a, &m, 0) == 1) {
            }
        }
    }
    /* a periodic state is due after a state period */
    bhl_state_msg old_state;
    while (bhl_client_recv(r.a, &old_state, 0) == 1) {
    }
    sleep_s(0.02);
    CHECK(bhl_server_step_once(r.srv) == BHL_OK);
    const bhl_server_stats *st = bhl_server_stats_get(r.srv);
    const bhl_core *core = bhl_server_core(r.srv);
    CHECK(st->kernel_drops == 0);
    CHECK(st->datagrams - base_datagrams == (uint64_t)N &&
          core->n.received - base.received == (uint64_t)N);
    uint64_t base_dropped = 0;
    for (int k = 0; k < BHL_DROP_COUNT; k++) {
        uint64_t got = core->n.drops[k] - base.drops[k];
        if (k) base_dropped += base.drops[k];
        if (got != ref.n.drops[k])
            fprintf(stderr, "%s: server %llu, reference %llu\n", bhl_drop_name(k),
                    (unsigned long long)got, (unsigned long long)ref.n.drops[k]);
        CHECK(got == ref.n.drops[k]);
    }
    CHECK(ref.n.drops[BHL_DROP_AUTH] > 0 && ref.n.drops[BHL_DROP_REPEATED] > 0);
    /* still serving: the holder's last good input is the one applied and echoed */
    bhl_state_msg s, m;
    memset(&s, 0, sizeof s);
    /* the newest state for the holder */
    while (bhl_client_recv(r.a, &m, 0.05) == 1)
        if (m.session & BHL_SESSION_HOLDER) s = m;
    if (s.input_seq != last_ok)
        fprintf(stderr, "echoed %u, last accepted %u, session %u, holder id %08x, client %08x\n",
                s.input_seq, last_ok, s.session, bhl_server_core(r.srv)->holder_id, id);
    CHECK(s.input_seq == last_ok && (s.session & BHL_SESSION_HOLDER));
    CHECK(s.drops == (uint32_t)(N - ref.n.drops[BHL_DROP_NONE] + base_dropped));
    CHECK(bhl_server_step_once(r.srv) == BHL_OK);
    rig_close(&r);
}

/* step the server for `dur` seconds (a step a millisecond); the newest state for c */
static int pump(rig *r, bhl_client *c, bhl_state_msg *s, double dur)
{
    int got = 0;
    double t0 = bhl_now();
    while (bhl_now() - t0 < dur) {
        CHECK(bhl_server_step_once(r->srv) == BHL_OK);
        bhl_state_msg m;
        while (bhl_client_recv(c, &m, 0) == 1) {
            *s = m;
            got = 1;
        }
        sleep_s(0.001);
    }
    return got;
}

/* session ownership and the watchdog, on the live socket and the wall clock */
static void test_session_watchdog(void)
{
    bhl_server_opts o = bhl_server_default_opts();
    o.watchdog_s = 0.1;
    o.holder_timeout_s = 0.3;
    rig r;
    if (rig_open(&r, &o) != 0) {
        CHECK(0);
        return;
    }
    bhl_state_msg s;
    bhl_client_status cs;
    /* A holds the session (after its hello, seq 1): its levers are applied */
    CHECK(handshake(&r, r.a) == 0);
    CHECK(bhl_client_send(r.a, 1.0, 0, 1, 0) == BHL_OK);
    CHECK(pump(&r, r.a, &s, 0.03) == 1);
    CHECK((s.session & BHL_SESSION_HOLDER) && s.input_seq == 2);
    CHECK_NEAR(s.spool_lift, model->op.lift.spool_full, 0);
    CHECK(s.lever_lift == 1.0 && !(s.warnings & BHL_WARN_WATCHDOG));
    /* B tries to take it while A is live: refused, told BUSY (no state), A's levers still
     * applied */
    for (int i = 0; i < 10; i++) {
        CHECK(bhl_client_send(r.a, 1.0, 0, 1, 0) == BHL_OK);
        CHECK(bhl_client_send(r.b, -1.0, 0, 0, BHL_BTN_RESET) == BHL_OK);
        CHECK(bhl_server_step_once(r.srv) == BHL_OK);
        bhl_client_recv(r.b, &s, 0);
        sleep_s(0.01);
    }
    CHECK(pump(&r, r.b, &s, 0.03) == 0);
    bhl_client_status_get(r.b, &cs);
    CHECK(cs.busy && !cs.holder && cs.controls > 0 && cs.challenge != 0);
    CHECK(bhl_server_stats_get(r.srv)->busy_replies > 0);
    CHECK(pump(&r, r.a, &s, 0.03) == 1);
    CHECK((s.session & BHL_SESSION_HOLDER) && s.lever_lift == 1.0 && s.input_seq == 12);
    CHECK(bhl_server_core(r.srv)->n.resets == 0);
    /* A falls silent: the watchdog neutralises (B's datagrams do not count) */
    double t0 = bhl_now();
    while (bhl_now() - t0 < 0.15) {
        bhl_client_send(r.b, -1.0, 0, 0, 0);
        CHECK(bhl_server_step_once(r.srv) == BHL_OK);
        sleep_s(0.005);
    }
    CHECK(pump(&r, r.a, &s, 0.03) == 1);
    CHECK((s.warnings & BHL_WARN_WATCHDOG) && s.spool_lift == 0 && s.lever_lift == 0);
    CHECK(s.session & BHL_SESSION_HOLDER);
    /* A comes back before the holder timeout: released, still the holder */
    CHECK(bhl_client_send(r.a, 0.5, 0, 1, 0) == BHL_OK);
    CHECK(pump(&r, r.a, &s, 0.03) == 1);
    CHECK(!(s.warnings & BHL_WARN_WATCHDOG) && s.lever_lift == 0.5);
    /* A silent past the holder timeout: B takes over */
    t0 = bhl_now();
    int took = 0;
    while (bhl_now() - t0 < 1.0 && !took) {
        bhl_client_send(r.b, -1.0, 0, 0, 0);
        if (pump(&r, r.b, &s, 0.005) && (s.session & BHL_SESSION_HOLDER)) took = 1;
    }
    CHECK(took);
    CHECK(bhl_now() - t0 >= 0.3 - 0.05);
    CHECK(s.lever_lift == -1.0 && s.client_id == bhl_client_id(r.b));
    CHECK(bhl_server_core(r.srv)->n.takeovers == 1);
    /* now A's session is gone (its datagrams name nothing: refused unanswered); its client
     * says hello again and hears BUSY */
    while (bhl_client_recv(r.a, &s, 0) == 1) { /* the states it was sent while it held it */
    }
    uint64_t auth0 = bhl_server_core(r.srv)->n.drops[BHL_DROP_AUTH];
    bhl_client_send(r.a, 1.0, 0, 1, 0);
    CHECK(pump(&r, r.a, &s, 0.03) == 0);
    CHECK(bhl_server_core(r.srv)->n.drops[BHL_DROP_AUTH] == auth0 + 1);
    t0 = bhl_now();
    do {
        bhl_client_send(r.a, 1.0, 0, 1, 0);
        bhl_client_send(r.b, -1.0, 0, 0, 0); /* B holds on */
        pump(&r, r.a, &s, 0.01);
        while (bhl_client_recv(r.b, &s, 0) == 1) {
        }
        bhl_client_status_get(r.a, &cs);
    } while (!cs.busy && bhl_now() - t0 < 1.5);
    if (!cs.busy)
        fprintf(stderr, "A: challenge %llx controls %lu busy %d holder %d auth drops %lu stale %lu\n",
                (unsigned long long)cs.challenge, cs.controls, cs.busy, cs.holder,
                cs.drops[BHL_DROP_AUTH], cs.drops[BHL_DROP_STALE]);
    CHECK(cs.busy && !cs.holder);
    CHECK(bhl_now() - t0 >= BHL_CLIENT_REHELLO_S - 0.05);
    rig_close(&r);
}

/* a recorded session replays bit-exactly into a fresh fake machine */
static void test_record_replay(void)
{
    char rec[512], err[BHL_ERRLEN];
    snprintf(rec, sizeof rec, "%s/session.rec", dir);
    bhl_server_opts o = bhl_server_default_opts();
    o.record_path = rec;
    o.record_hash_interval = 100;
    o.watchdog_s = 0.05;
    rig r;
    if (rig_open(&r, &o) != 0) {
        CHECK(0);
        return;
    }
    /* a scripted session: raise to the stop (relief), curl, reset, pause, lower */
    CHECK(handshake(&r, r.a) == 0);
    int steps = 0;
    for (int i = 0; i < 4000; i++) {
        double lift = i < 1500 ? 1.0 : i < 2500 ? -0.6 : 0.3 * sin(i * 0.01);
        double bucket = i < 1000 ? 0 : 0.8 * cos(i * 0.003);
        uint32_t buttons = (i >= 2000 && i < 2010) ? BHL_BTN_RESET : 0;
        if (i >= 3000 && i < 3200) buttons |= BHL_BTN_PAUSE;
        int silent = i >= 3500 && i < 3700; /* 0.1 s of wall time: the watchdog engages */
        if (i % 3 == 0 && !silent)
            bhl_client_send(r.a, lift, bucket, i < 200 ? i / 200.0 : 1.0, buttons);
        CHECK(bhl_server_step_once(r.srv) == BHL_OK);
        if (silent) sleep_s(0.0005);
        steps++;
    }
    const bhl_server_stats *st = bhl_server_stats_get(r.srv);
    uint64_t machine_steps = st->machine_steps;
    CHECK(machine_steps > 3000 && machine_steps < (uint64_t)steps);
    CHECK(bhl_server_core(r.srv)->n.resets == 1);
    uint32_t live_hash = bhl_rec_state_hash(r.mc.out(r.mc.ctx), r.mc.n_bodies, r.mc.n_pins);
    CHECK(bhl_server_close_recording(r.srv) == BHL_OK);
    rig_close(&r);
    /* replay into a fresh machine */
    bhl_replay *p = bhl_replay_open(rec, NULL, err, sizeof err);
    CHECK(p != NULL);
    if (!p) {
        fprintf(stderr, "%s\n", err);
        return;
    }
    CHECK(bhl_replay_check_model(p, model, err, sizeof err) == BHL_OK);
    CHECK(bhl_replay_steps(p) == machine_steps);
    const bhl_rec_header *h = bhl_replay_header(p);
    bhl_fake *f = bhl_fake_create(model, &h->init, NULL, err, sizeof err);
    bhl_machine mc;
    bhl_fake_machine(f, &mc);
    bhl_replay_step rs;
    int rc, checks = 0, mismatches = 0, resets = 0;
    while ((rc = bhl_replay_next(p, &rs)) >= 0) {
        if (rs.check) {
            checks++;
            if (bhl_rec_state_hash(mc.out(mc.ctx), h->n_bodies, h->n_pins) != rs.hash) mismatches++;
        }
        if (rc == 0) break;
        if (rs.reset) {
            resets++;
            mc.reset(mc.ctx);
        }
        mc.step(mc.ctx, &rs.u);
    }
    CHECK(mismatches == 0);
    CHECK(checks >= (int)(machine_steps / 100));
    CHECK(resets == 1);
    CHECK(bhl_rec_state_hash(mc.out(mc.ctx), h->n_bodies, h->n_pins) == live_hash);
    /* the recording carries the watchdog's neutral controls */
    int watchdog_records = 0;
    for (size_t i = 0; i < bhl_replay_count(p); i++)
        watchdog_records += (bhl_replay_event(p, i)->flags & BHL_REC_F_WATCHDOG) != 0;
    CHECK(watchdog_records > 0);
    bhl_fake_destroy(f);
    bhl_replay_close(p);
}

/* a client sending at 100 Hz while the paced loop runs */
typedef struct feeder {
    int port;
    volatile int stop;
    int states;
    double first_t, last_t;
} feeder;

static void *feed(void *arg)
{
    feeder *fd = arg;
    char err[BHL_ERRLEN];
    bhl_client *c = bhl_client_open("127.0.0.1", fd->port, err, sizeof err);
    if (!c) return NULL;
    bhl_state_msg s;
    while (!fd->stop) {
        bhl_client_send(c, 0.5, 0.2, 1, 0);
        double t0 = bhl_now();
        while (bhl_now() - t0 < 0.01)
            if (bhl_client_recv(c, &s, 0.002) == 1) {
                if (!fd->states) fd->first_t = s.t;
                fd->last_t = s.t;
                fd->states++;
            }
    }
    bhl_client_close(c);
    return NULL;
}

typedef struct runner {
    bhl_server *srv;
    volatile sig_atomic_t stop;
    int rc;
} runner;

static void *run(void *arg)
{
    runner *rn = arg;
    rn->rc = bhl_server_run(rn->srv, &rn->stop);
    return NULL;
}

/* the paced loop: step rate, states, the stop flag, the summary */
static void test_paced(void)
{
    bhl_server_opts o = bhl_server_default_opts();
    o.duration_s = 0.6;
    o.out_dir = dir;
    rig r;
    if (rig_open(&r, &o) != 0) {
        CHECK(0);
        return;
    }
    feeder fd = {bhl_server_port(r.srv), 0, 0, 0, 0};
    pthread_t th;
    pthread_create(&th, NULL, feed, &fd);
    double t0 = bhl_now();
    int rc = bhl_server_run(r.srv, NULL);
    double wall = bhl_now() - t0;
    fd.stop = 1;
    pthread_join(th, NULL);
    CHECK(rc == BHL_OK);
    CHECK_RANGE(wall, 0.58, 0.9);
    const bhl_server_stats *st = bhl_server_stats_get(r.srv);
    /* 1 kHz for 0.6 s, allowing for a busy shared machine */
    CHECK_RANGE((double)st->ticks, 500, 601);
    CHECK(st->jitter.n == st->ticks && st->latency.n > 0);
    CHECK(fd.states >= 30);
    CHECK_RANGE(fd.last_t - fd.first_t, 0.3, 0.61);
    /* the summary parses */
    char err[BHL_ERRLEN], path[512];
    CHECK(bhl_server_write_summary(r.srv, NULL, err, sizeof err) == BHL_OK);
    snprintf(path, sizeof path, "%s/server.json", dir);
    bhl_jreader *j = bhl_jreader_open(path, 1 << 20, err, sizeof err);
    CHECK(j != NULL);
    if (!j) fprintf(stderr, "%s\n", err);
    bhl_jreader_close(j);
    fprintf(stderr, "paced: %llu ticks, overruns %llu, jitter p99 %.3f ms, latency p50 %.3f ms\n",
            (unsigned long long)st->ticks, (unsigned long long)st->overruns,
            1e3 * bhl_hist_quantile(&st->jitter, 0.99), 1e3 * bhl_hist_quantile(&st->latency, 0.5));
    /* the stop flag ends an unlimited run promptly */
    bhl_server_destroy(r.srv);
    o.duration_s = 0;
    o.out_dir = NULL;
    r.srv = bhl_server_create(model, &r.mc, NULL, NULL, &o, err, sizeof err);
    runner rn = {r.srv, 0, -1};
    pthread_create(&th, NULL, run, &rn);
    sleep_s(0.1);
    t0 = bhl_now();
    rn.stop = 1;
    pthread_join(th, NULL);
    CHECK(rn.rc == BHL_EINTR);
    CHECK(bhl_now() - t0 < 0.1);
    rig_close(&r);
}

/* bad options and addresses give one-line messages */
static void test_bad_options(void)
{
    char err[BHL_ERRLEN];
    bhl_sim_init init = bhl_fake_default_init(model);
    bhl_fake *f = bhl_fake_create(model, &init, NULL, err, sizeof err);
    bhl_machine mc;
    bhl_fake_machine(f, &mc);
    bhl_server_opts o = bhl_server_default_opts();
    o.port = 0;
    o.bind_addr = "localhost";
    CHECK(bhl_server_create(model, &mc, NULL, NULL, &o, err, sizeof err) == NULL);
    CHECK(strstr(err, "bind address \"localhost\": not a numeric") == err);
    o.bind_addr = "127.0.0.1";
    o.watchdog_s = 2;
    CHECK(bhl_server_create(model, &mc, NULL, NULL, &o, err, sizeof err) == NULL);
    CHECK_STREQ(err, "server: watchdog must be > 0 and the holder timeout >= the watchdog");
    o = bhl_server_default_opts();
    o.port = 0;
    o.record_path = "/nonexistent-dir/x.rec";
    CHECK(bhl_server_create(model, &mc, &init, NULL, &o, err, sizeof err) == NULL);
    CHECK(strstr(err, "/nonexistent-dir/x.rec: cannot create") == err);
    /* beyond loopback only with a key (and then it binds) */
    o = bhl_server_default_opts();
    o.port = 0;
    o.bind_addr = "0.0.0.0";
    CHECK(bhl_server_create(model, &mc, NULL, NULL, &o, err, sizeof err) == NULL);
    CHECK_STREQ(err, "server: a bind address beyond this host needs a key (anyone who reaches it "
                     "could drive the machine)");
    o.bind_addr = "::";
    CHECK(bhl_server_create(model, &mc, NULL, NULL, &o, err, sizeof err) == NULL);
    uint8_t key[32] = {1};
    o.key = key;
    o.bind_addr = "0.0.0.0";
    bhl_server *k = bhl_server_create(model, &mc, NULL, NULL, &o, err, sizeof err);
    CHECK(k != NULL);
    bhl_server_destroy(k);
    CHECK(bhl_net_addr_is_loopback("127.0.0.1") == 1 && bhl_net_addr_is_loopback("127.255.0.9") == 1);
    CHECK(bhl_net_addr_is_loopback("::1") == 1 && bhl_net_addr_is_loopback("::ffff:127.0.0.2") == 1);
    CHECK(bhl_net_addr_is_loopback("128.0.0.1") == 0 && bhl_net_addr_is_loopback("::") == 0);
    CHECK(bhl_net_addr_is_loopback("10.0.0.1") == 0 && bhl_net_addr_is_loopback("::ffff:10.0.0.1") == 0);
    CHECK(bhl_net_addr_is_loopback("localhost") == -1);
    /* IPv6 loopback works too */
    o = bhl_server_default_opts();
    o.port = 0;
    o.bind_addr = "::1";
    bhl_server *s = bhl_server_create(model, &mc, NULL, NULL, &o, err, sizeof err);
    if (s) {
        bhl_client *c = bhl_client_open("::1", bhl_server_port(s), err, sizeof err);
        bhl_state_msg st;
        bhl_client_send(c, 0.1, 0, 0, 0); /* hello */
        bhl_server_step_once(s);
        CHECK(bhl_client_recv(c, &st, 0.2) == 0);
        bhl_client_send(c, 0.1, 0, 0, 0);
        bhl_server_step_once(s);
        CHECK(bhl_client_recv(c, &st, 1.0) == 1 && st.input_seq == 2);
        bhl_client_close(c);
        bhl_server_destroy(s);
    } else {
        fprintf(stderr, "no IPv6 loopback here: %s\n", err);
    }
    bhl_fake_destroy(f);
}

int main(void)
{
    char err[BHL_ERRLEN];
    model = bhl_model_load(BHL_SOURCE_DIR "/assets/machines/hmk102b.json", err, sizeof err);
    if (!model) {
        fprintf(stderr, "%s\n", err);
        return 1;
    }
    snprintf(dir, sizeof dir, "/tmp/bhl_test_server_%d", (int)getpid());
    bhl_mkdirs(dir);
    test_flood();
    test_session_watchdog();
    test_record_replay();
    test_paced();
    test_bad_options();
    bhl_rmtree(dir);
    bhl_model_free(model);
    return CHECK_DONE();
}
