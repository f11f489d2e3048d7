/* drive.c: a scenario's controls played against a server as lever positions (see drive.h) */
#include "net/drive.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

/* datagrams with RESET held, so one of them surely arrives */
#define RESET_PRESSES 3

bhl_drive_opts bhl_drive_default_opts(void)
{
    bhl_drive_opts o = {100.0, 2.0, 1};
    return o;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* receive states until `until` (monotonic s); returns -1 on a socket error */
static int collect(bhl_client *c, double until, bhl_drive_state_fn fn, void *ctx,
                   bhl_drive_result *res, int count_watchdog)
{
    for (;;) {
        double left = until - now_s();
        bhl_state_msg st;
        int r = bhl_client_recv(c, &st, left > 0 ? left : 0);
        if (r < 0) return -1;
        if (r == 0) return 0;
        res->states++;
        res->last = st;
        if (count_watchdog && (st.warnings & BHL_WARN_WATCHDOG)) res->watchdog++;
        if (fn) fn(ctx, &st);
    }
}

/* levers for the controls at time t; tracks what the levers cannot give */
static void levers_at(const bhl_operator_def *op, const bhl_series *thr, const bhl_series *sl,
                      const bhl_series *sb, double t, double lv[3], bhl_drive_result *res)
{
    bhl_controls u = {bhl_series_eval(thr, t), bhl_series_eval(sl, t), bhl_series_eval(sb, t)};
    if (!bhl_controls_to_levers(op, &u, &lv[0], &lv[1], &lv[2])) res->unreachable++;
    double e1 = fabs(bhl_lever_to_spool(&op->lift, lv[0]) - u.spool_lift);
    double e2 = fabs(bhl_lever_to_spool(&op->bucket, lv[1]) - u.spool_bucket);
    if (e1 > res->max_spool_error) res->max_spool_error = e1;
    if (e2 > res->max_spool_error) res->max_spool_error = e2;
}

int bhl_drive_run(bhl_client *c, const bhl_operator_def *op, const bhl_series *throttle,
                  const bhl_series *spool_lift, const bhl_series *spool_bucket, double duration,
                  const bhl_drive_opts *o, bhl_drive_state_fn fn, void *ctx,
                  volatile sig_atomic_t *stop, bhl_drive_result *res, char *err, size_t errlen)
{
    bhl_drive_opts def = bhl_drive_default_opts();
    if (!o) o = &def;
    memset(res, 0, sizeof *res);
    if (!(o->rate_hz > 0 && o->rate_hz <= 1000) || !(duration >= 0)) {
        snprintf(err, errlen, "drive: rate must be in (0, 1000] Hz and duration >= 0");
        return BHL_EINVAL;
    }
    double period = 1.0 / o->rate_hz;
    double lv[3];
    bhl_drive_result scratch;
    memset(&scratch, 0, sizeof scratch);
    levers_at(op, throttle, spool_lift, spool_bucket, 0, lv, &scratch);
    /* announce ourselves with the t = 0 levers until the server answers */
    double t0 = now_s(), next = t0;
    int holder = 0, busy = 0;
    while (!holder && now_s() - t0 < o->connect_timeout_s) {
        if (stop && *stop) return BHL_EINTR;
        if (bhl_client_send(c, lv[0], lv[1], lv[2], 0) != BHL_OK) {
            snprintf(err, errlen, "drive: cannot send to the server");
            return BHL_EIO;
        }
        res->sent++;
        next += period;
        bhl_state_msg st;
        while (bhl_client_recv(c, &st, fmax(0, next - now_s())) == 1) {
            res->states++;
            res->last = st;
            if (fn) fn(ctx, &st);
            holder |= (st.session & BHL_SESSION_HOLDER) != 0;
            busy |= (st.session & BHL_SESSION_BUSY) != 0;
        }
    }
    if (!holder) {
        if (busy)
            snprintf(err, errlen,
                     "drive: another client holds the session (retry after its "
                     "timeout)");
        else
            snprintf(err, errlen, "drive: no answer from the server within %g s",
                     o->connect_timeout_s);
        return BHL_EIO;
    }
    /* reset: the series' t = 0 is the initial pose */
    for (int i = 0; o->reset_first && i < RESET_PRESSES; i++) {
        bhl_client_send(c, lv[0], lv[1], lv[2], BHL_BTN_RESET);
        res->sent++;
        next += period;
        if (collect(c, next, fn, ctx, res, 0) < 0) goto io;
    }
    /* the series on the wall clock */
    t0 = now_s();
    next = t0;
    for (;;) {
        if (stop && *stop) return BHL_EINTR;
        double t = now_s() - t0;
        if (t > duration) break;
        levers_at(op, throttle, spool_lift, spool_bucket, t, lv, res);
        if (bhl_client_send(c, lv[0], lv[1], lv[2], 0) != BHL_OK) goto io;
        res->sent++;
        next += period;
        if (collect(c, next, fn, ctx, res, 1) < 0) goto io;
    }
    /* leave the machine at rest */
    bhl_client_send(c, 0, 0, 0, 0);
    res->sent++;
    return BHL_OK;
io:
    snprintf(err, errlen, "drive: socket error talking to the server");
    return BHL_EIO;
}
