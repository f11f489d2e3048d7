/* test_net_core: the server's input state machine on a synthetic clock: a second client
 * cannot hijack a live session and takes over only after the holder timed out; the watchdog
 * engages after silence and releases on input; of several inputs per step the newest is
 * applied; stale and repeated sequence numbers are dropped (with wrap-around); button edges
 * and levels behave as documented. */
#include "check.h"
#include "net/core.h"

#include <string.h>

#define MS 1000000LL

static bhl_operator_def op;
static const bhl_peer A = {4, 40001, {127, 0, 0, 1}};
static const bhl_peer B = {4, 40002, {127, 0, 0, 1}};
static const bhl_peer A6 = {6, 40001, {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1}};

static int send(bhl_core *c, const bhl_peer *from, uint32_t id, uint32_t seq, double lift,
                double throttle, uint32_t buttons, int64_t t)
{
    bhl_input_msg m = {id, seq, (uint64_t)t / 1000, lift, -lift, throttle, buttons};
    uint8_t b[BHL_NET_INPUT_SIZE];
    bhl_net_encode_input(&m, b);
    return bhl_core_receive(c, b, sizeof b, from, t);
}

static bhl_core_cmd tick(bhl_core *c, int64_t t)
{
    bhl_core_cmd cmd;
    bhl_core_tick(c, t, &cmd);
    return cmd;
}

static bhl_core make(int64_t watchdog_ms, int64_t holder_ms)
{
    bhl_core c;
    bhl_core_opts o = {watchdog_ms * MS, holder_ms * MS};
    bhl_core_init(&c, &o, &op, 0);
    return c;
}

/* one client holds the session; nobody else gets in until it has been silent long enough */
static void test_session(void)
{
    bhl_core c = make(250, 1000);
    CHECK(send(&c, &A, 1, 1, 0.5, 1, 0, 0) == BHL_DROP_NONE);
    bhl_core_cmd cmd = tick(&c, 1 * MS);
    CHECK(cmd.holder && cmd.new_input && cmd.seq == 1);
    CHECK_NEAR(cmd.u.spool_lift, bhl_lever_to_spool(&op.lift, 0.5), 0);
    /* another port, another id at A's address, A's port over IPv6: all refused */
    CHECK(send(&c, &B, 2, 100, -1, 0, BHL_BTN_RESET, 2 * MS) == BHL_DROP_BUSY);
    CHECK(send(&c, &A, 2, 100, -1, 0, 0, 2 * MS) == BHL_DROP_BUSY);
    CHECK(send(&c, &A6, 1, 100, -1, 0, 0, 2 * MS) == BHL_DROP_BUSY);
    cmd = tick(&c, 3 * MS);
    CHECK(!cmd.new_input && cmd.seq == 1 && !cmd.reset);
    CHECK_NEAR(cmd.lever[0], 0.5, 0);
    /* the holder keeps it alive; B keeps trying */
    int64_t t = 3 * MS;
    for (uint32_t s = 2; s < 50; s++, t += 100 * MS) {
        CHECK(send(&c, &A, 1, s, 0.25, 1, 0, t) == BHL_DROP_NONE);
        CHECK(send(&c, &B, 2, s, -1, 0, 0, t + 50 * MS) == BHL_DROP_BUSY);
        tick(&c, t + 60 * MS);
    }
    int64_t last = t - 100 * MS;
    /* A goes silent: B is refused until the holder timeout has passed, then takes over */
    CHECK(send(&c, &B, 2, 500, -1, 0, 0, last + 1000 * MS) == BHL_DROP_BUSY);
    CHECK(c.n.takeovers == 0);
    CHECK(send(&c, &B, 2, 501, -1, 0, 0, last + 1000 * MS + 1) == BHL_DROP_NONE);
    cmd = tick(&c, last + 1001 * MS);
    CHECK(cmd.holder && cmd.new_input && cmd.seq == 501);
    CHECK_NEAR(cmd.lever[0], -1, 0);
    CHECK(c.n.takeovers == 1 && c.n.sessions == 2);
    /* the old holder is now the outsider */
    CHECK(send(&c, &A, 1, 60, 0.25, 1, 0, last + 1002 * MS) == BHL_DROP_BUSY);
    CHECK(c.n.drops[BHL_DROP_BUSY] == 3 + 48 + 1 + 1);
}

/* the holder's session ends after the timeout even if nobody takes over; it may come back */
static void test_expiry(void)
{
    bhl_core c = make(250, 1000);
    send(&c, &A, 1, 1, 0.5, 1, 0, 0);
    CHECK(tick(&c, 1000 * MS).holder == 1);
    CHECK(tick(&c, 1000 * MS + 1).holder == 0);
    /* back with any sequence number: a new session, not a takeover */
    CHECK(send(&c, &A, 1, 1, 0.5, 1, 0, 2000 * MS) == BHL_DROP_NONE);
    CHECK(tick(&c, 2001 * MS).holder == 1);
    CHECK(c.n.sessions == 2 && c.n.takeovers == 0);
}

/* no valid input for the watchdog time -> neutral and idle, flagged; released by input */
static void test_watchdog(void)
{
    bhl_core c = make(250, 1000);
    /* before any client: neutral, flagged once the watchdog time has passed */
    bhl_core_cmd cmd = tick(&c, 100 * MS);
    CHECK(!cmd.watchdog && cmd.u.spool_lift == 0 && cmd.u.throttle == op.throttle_idle);
    cmd = tick(&c, 300 * MS);
    CHECK(cmd.watchdog && (cmd.warnings & BHL_WARN_WATCHDOG));
    int64_t t0 = 400 * MS;
    CHECK(send(&c, &A, 1, 1, 1.0, 1.0, 0, t0) == BHL_DROP_NONE);
    cmd = tick(&c, t0 + 1 * MS);
    CHECK(!cmd.watchdog && cmd.warnings == 0);
    CHECK_NEAR(cmd.u.spool_lift, op.lift.spool_full, 0);
    CHECK_NEAR(cmd.u.throttle, op.throttle_full, 0);
    /* silent: still applied at exactly the watchdog time, neutral just after */
    cmd = tick(&c, t0 + 250 * MS);
    CHECK(!cmd.watchdog && cmd.u.spool_lift == op.lift.spool_full);
    cmd = tick(&c, t0 + 250 * MS + 1);
    CHECK(cmd.watchdog && cmd.u.spool_lift == 0 && cmd.u.spool_bucket == 0);
    CHECK_NEAR(cmd.u.throttle, op.throttle_idle, 0);
    CHECK(cmd.lever[0] == 0 && cmd.lever[2] == 0);
    CHECK(c.n.watchdog_engaged == 2);
    /* invalid datagrams do not feed the watchdog */
    uint8_t junk[BHL_NET_INPUT_SIZE] = {'B', 'H', 'L', 'I', 1, 0, 56, 0};
    CHECK(bhl_core_receive(&c, junk, sizeof junk, &A, t0 + 300 * MS) == BHL_DROP_CRC);
    CHECK(send(&c, &A, 1, 1, 0.3, 1.0, 0, t0 + 300 * MS) == BHL_DROP_REPEATED);
    CHECK(tick(&c, t0 + 301 * MS).watchdog == 1);
    /* input resumes: released at the next step with the new levers */
    CHECK(send(&c, &A, 1, 2, -0.6, 0.5, 0, t0 + 400 * MS) == BHL_DROP_NONE);
    cmd = tick(&c, t0 + 401 * MS);
    CHECK(!cmd.watchdog && cmd.new_input);
    CHECK_NEAR(cmd.u.spool_lift, bhl_lever_to_spool(&op.lift, -0.6), 0);
    CHECK(c.n.watchdog_engaged == 2);
}

/* several inputs in one step: the newest is applied; stale, repeated and wrapped sequences */
static void test_selection(void)
{
    bhl_core c = make(250, 1000);
    for (uint32_t s = 10; s < 15; s++)
        CHECK(send(&c, &A, 7, s, 0.1 * (s - 9), 1, 0, 1 * MS) == BHL_DROP_NONE);
    bhl_core_cmd cmd = tick(&c, 2 * MS);
    CHECK(cmd.seq == 14 && cmd.new_input);
    CHECK_NEAR(cmd.lever[0], 0.5, 1e-15);
    CHECK(c.n.superseded == 4 && c.n.applied == 1);
    /* out of order: the older one is stale, the same one repeated */
    CHECK(send(&c, &A, 7, 20, 0.9, 1, 0, 3 * MS) == BHL_DROP_NONE);
    CHECK(send(&c, &A, 7, 18, -0.9, 1, 0, 3 * MS) == BHL_DROP_STALE);
    CHECK(send(&c, &A, 7, 20, -0.9, 1, 0, 3 * MS) == BHL_DROP_REPEATED);
    cmd = tick(&c, 4 * MS);
    CHECK(cmd.seq == 20);
    CHECK_NEAR(cmd.lever[0], 0.9, 1e-15);
    /* a step with nothing new keeps the last input */
    cmd = tick(&c, 5 * MS);
    CHECK(!cmd.new_input && cmd.seq == 20);
    /* wrap-around: 0xFFFFFFFF then 0 then 1 are newer each time; a jump back of 2^31 is not */
    bhl_core w = make(250, 1000);
    CHECK(send(&w, &A, 7, 0xFFFFFFFEu, 0, 1, 0, 1) == BHL_DROP_NONE);
    CHECK(send(&w, &A, 7, 0xFFFFFFFFu, 0, 1, 0, 2) == BHL_DROP_NONE);
    CHECK(send(&w, &A, 7, 0, 0, 1, 0, 3) == BHL_DROP_NONE);
    CHECK(send(&w, &A, 7, 1, 0, 1, 0, 4) == BHL_DROP_NONE);
    CHECK(send(&w, &A, 7, 0x80000001u, 0, 1, 0, 5) == BHL_DROP_STALE);
}

/* reset is an edge (seen even in a superseded datagram), pause a level */
static void test_buttons(void)
{
    bhl_core c = make(250, 1000);
    /* the first datagram is the baseline: holding reset at connect does nothing */
    send(&c, &A, 3, 1, 0, 0, BHL_BTN_RESET, 0);
    CHECK(tick(&c, 1 * MS).reset == 0);
    send(&c, &A, 3, 2, 0, 0, 0, 2 * MS);
    /* pressed and released within one step: one reset */
    send(&c, &A, 3, 3, 0, 0, BHL_BTN_RESET, 3 * MS);
    send(&c, &A, 3, 4, 0, 0, 0, 3 * MS);
    bhl_core_cmd cmd = tick(&c, 4 * MS);
    CHECK(cmd.reset == 1 && cmd.seq == 4);
    CHECK(tick(&c, 5 * MS).reset == 0);
    /* held over many datagrams: one reset */
    int resets = 0;
    for (uint32_t s = 5; s < 20; s++) {
        send(&c, &A, 3, s, 0, 0, BHL_BTN_RESET, (int64_t)(s + 1) * MS);
        resets += tick(&c, (int64_t)(s + 1) * MS + 1).reset;
    }
    CHECK(resets == 1 && c.n.resets == 2);
    /* pause: paused while set, flagged; it survives the watchdog */
    send(&c, &A, 3, 20, 0.5, 1, BHL_BTN_PAUSE, 30 * MS);
    cmd = tick(&c, 31 * MS);
    CHECK(cmd.paused && (cmd.warnings & BHL_WARN_PAUSED));
    cmd = tick(&c, 400 * MS);
    CHECK(cmd.paused && cmd.watchdog);
    send(&c, &A, 3, 21, 0.5, 1, 0, 410 * MS);
    cmd = tick(&c, 411 * MS);
    CHECK(!cmd.paused && !cmd.watchdog && cmd.warnings == 0);
    /* reset-to-checkpoint: reserved, passed on as a request */
    send(&c, &A, 3, 22, 0.5, 1, BHL_BTN_RESET_CHECKPOINT, 420 * MS);
    cmd = tick(&c, 421 * MS);
    CHECK(cmd.reset_checkpoint == 1 && cmd.reset == 0 && c.n.checkpoint_requests == 1);
}

int main(void)
{
    op.lift = (bhl_lever_def){0.05, 2, 1e-3, 8.73e-3};
    op.bucket = op.lift;
    op.throttle_idle = 0.2;
    op.throttle_full = 0.9;
    op.present = 1;
    test_session();
    test_expiry();
    test_watchdog();
    test_selection();
    test_buttons();
    return CHECK_DONE();
}
