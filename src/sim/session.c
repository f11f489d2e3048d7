/* session.c: a machine stepped from outside, with a run's outputs (see session.h) */
#include "sim/session.h"

#include "common/util.h"
#include "sim/outputs.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

struct bhl_session {
    const bhl_model *m;
    bhl_sim *sim;
    bhl_outputs *out;
    bhl_scenario sc;   /* what the outputs need to know: name, sample rate, payload, duration */
    char dir[1024], tmp[1100];
    char error[1024];
    int finished;
    double *ckpt; /* a kept checkpoint state, NULL: none */
};

bhl_session *bhl_session_create(const bhl_model *m, const bhl_sim_init *init, const char *name,
                                const char *out_dir, double sample_hz, char *err,
                                size_t errlen)
{
    bhl_session *s = calloc(1, sizeof *s);
    if (!s) {
        snprintf(err, errlen, "session: out of memory");
        return NULL;
    }
    s->m = m;
    s->sim = bhl_sim_create(m, init, err, errlen);
    if (!s->sim) {
        free(s);
        return NULL;
    }
    if (!out_dir) return s;
    if (!(sample_hz > 0) || sample_hz * init->step > 1.0 + 1e-9) {
        snprintf(err, errlen, "session: sample rate %g Hz must be > 0 and at most the step rate",
                 sample_hz);
        bhl_session_destroy(s);
        return NULL;
    }
    snprintf(s->sc.name, sizeof s->sc.name, "%s", name);
    s->sc.sample_hz = sample_hz;
    s->sc.payload_kg = init->payload_kg;
    s->sc.lift_ext = init->lift_ext;
    s->sc.bucket_ext = init->bucket_ext;
    s->sc.step = init->step;
    snprintf(s->dir, sizeof s->dir, "%s", out_dir);
    /* a file where the output directory goes is never replaced */
    if (bhl_check_out_dir(out_dir, err, errlen) != 0) {
        bhl_session_destroy(s);
        return NULL;
    }
    snprintf(s->tmp, sizeof s->tmp, "%s.tmp-%ld", out_dir, (long)getpid());
    bhl_rmtree(s->tmp);
    if (bhl_mkdirs(s->tmp) != 0) {
        snprintf(err, errlen, "%s: cannot create the output directory: %s", out_dir,
                 strerror(errno));
        s->tmp[0] = '\0';
        bhl_session_destroy(s);
        return NULL;
    }
    s->out = bhl_outputs_create(m, &s->sc, s->sim, s->tmp, err, errlen);
    if (!s->out) {
        bhl_session_destroy(s);
        return NULL;
    }
    return s;
}

int bhl_session_step(bhl_session *s, const bhl_controls *u)
{
    int rc = bhl_sim_step(s->sim, u);
    if (rc != BHL_OK) {
        snprintf(s->error, sizeof s->error, "%s", bhl_sim_error(s->sim));
        return rc;
    }
    if (s->out && bhl_outputs_step(s->out) != 0) {
        snprintf(s->error, sizeof s->error, "%s/timeseries.csv: write failed: %s", s->dir,
                 strerror(errno));
        return BHL_EIO;
    }
    return BHL_OK;
}

int bhl_session_reset(bhl_session *s)
{
    int rc = bhl_sim_reset(s->sim);
    if (rc != BHL_OK) {
        snprintf(s->error, sizeof s->error, "reset: %s", bhl_sim_error(s->sim));
        return rc;
    }
    if (s->out) bhl_outputs_rebase(s->out);
    return BHL_OK;
}

const char *bhl_session_dir(const bhl_session *s)
{
    return s->out ? s->tmp : "";
}

int bhl_session_load_checkpoint(bhl_session *s, const char *path, uint32_t *crc, char *err,
                                size_t errlen)
{
    /* restore it into the machine once to validate it and read it out, then reset */
    int n = bhl_sim_state_size(s->sim);
    free(s->ckpt);
    s->ckpt = malloc(sizeof(double) * (size_t)n);
    if (!s->ckpt) {
        snprintf(err, errlen, "%s: out of memory", path);
        return -1;
    }
    if (bhl_sim_restore(s->sim, path, err, errlen) != BHL_OK) {
        free(s->ckpt);
        s->ckpt = NULL;
        bhl_sim_reset(s->sim);
        return -1;
    }
    bhl_sim_get_state(s->sim, s->ckpt);
    *crc = bhl_crc32(0, s->ckpt, sizeof(double) * (size_t)n);
    return bhl_sim_reset(s->sim) == BHL_OK ? 0 : -1;
}

int bhl_session_restore(bhl_session *s)
{
    if (!s->ckpt) {
        snprintf(s->error, sizeof s->error, "no checkpoint loaded");
        return BHL_EINVAL;
    }
    int rc = bhl_sim_set_state(s->sim, s->ckpt);
    if (rc != BHL_OK) {
        snprintf(s->error, sizeof s->error, "restore: %s", bhl_sim_error(s->sim));
        return rc;
    }
    if (s->out) bhl_outputs_rebase(s->out);
    return BHL_OK;
}

bhl_sim *bhl_session_sim(bhl_session *s)
{
    return s->sim;
}

const char *bhl_session_error(const bhl_session *s)
{
    return s->error;
}

int bhl_session_finish(bhl_session *s, int plots, bhl_run_result *res, char *err, size_t errlen)
{
    memset(res, 0, sizeof *res);
    if (!s->out) return BHL_OK;
    s->sc.duration = fmax(bhl_outputs_time(s->out), s->sc.step);
    int rc = bhl_outputs_finish(s->out, res, plots, err, errlen);
    if (rc != BHL_OK) return rc;
    /* the previous directory is replaced only by a complete one */
    char old[1100];
    snprintf(old, sizeof old, "%s.old-%ld", s->dir, (long)getpid());
    if (bhl_check_out_dir(s->dir, err, errlen) != 0) return BHL_EIO;
    int had = access(s->dir, F_OK) == 0;
    if (had && rename(s->dir, old) != 0) {
        snprintf(err, errlen, "%s: cannot move the previous output aside: %s", s->dir,
                 strerror(errno));
        return BHL_EIO;
    }
    if (rename(s->tmp, s->dir) != 0) {
        snprintf(err, errlen, "%s: cannot move the output into place: %s", s->dir,
                 strerror(errno));
        if (had) rename(old, s->dir);
        return BHL_EIO;
    }
    if (had) bhl_rmtree(old);
    s->finished = 1;
    snprintf(res->out_dir, sizeof res->out_dir, "%s", s->dir);
    return BHL_OK;
}

void bhl_session_destroy(bhl_session *s)
{
    if (!s) return;
    bhl_outputs_destroy(s->out);
    if (!s->finished && s->tmp[0]) bhl_rmtree(s->tmp);
    bhl_sim_destroy(s->sim);
    free(s->ckpt);
    free(s);
}
