/* run.c: a scenario from start to finish: simulation, timeseries, summary, plots, and the
 * output directory swapped into place only on success */
#include "bhl/run.h"

#include "bhl/kin.h"
#include "common/util.h"
#include "net/metrics.h"
#include "sim/outputs.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

bhl_run_opts bhl_run_default_opts(void)
{
    bhl_run_opts o;
    memset(&o, 0, sizeof o);
    o.plots = 1;
    o.keep_going_without_gnuplot = 1;
    o.checkpoint_at = -1;
    return o;
}

/* move tmp into place as dir; a previous dir is replaced only once tmp is complete */
static int swap_into_place(const char *tmp, const char *dir, char *err, size_t errlen)
{
    struct stat st;
    char old[1100];
    snprintf(old, sizeof old, "%s.old-%ld", dir, (long)getpid());
    if (bhl_check_out_dir(dir, err, errlen) != 0) return -1;
    int had = stat(dir, &st) == 0;
    if (had && rename(dir, old) != 0) {
        snprintf(err, errlen, "%s: cannot move the previous output aside: %s", dir, strerror(errno));
        return -1;
    }
    if (rename(tmp, dir) != 0) {
        int e = errno;
        if (had) rename(old, dir);
        snprintf(err, errlen, "%s: cannot move the new output into place: %s", dir, strerror(e));
        return -1;
    }
    if (had) bhl_rmtree(old);
    return 0;
}

/* progress line on stderr, at most every 0.2 s of wall time */
typedef struct progress {
    int on;
    double t_start, t_last;
} progress;

static void progress_update(progress *p, double t, double duration, int done)
{
    if (!p->on) return;
    double now = bhl_now(), wall = now - p->t_start;
    if (!done && (wall < 1.0 || now - p->t_last < 0.2)) return;
    p->t_last = now;
    double rtf = wall > 0 ? t / wall : 0;
    double left = rtf > 0 ? (duration - t) / rtf : 0;
    fprintf(stderr, "\r  t = %7.2f / %.2f s  %5.1f %%  %6.1fx real time  %5.1f s left ", t,
            duration, 100.0 * t / duration, rtf, left);
    if (done) fputc('\n', stderr);
}

int bhl_run(const bhl_scenario *sc, const bhl_model *m, const bhl_run_opts *opts_in,
            bhl_run_result *res, char *err, size_t errlen, char *dump, size_t dumplen)
{
    bhl_run_opts opts = opts_in ? *opts_in : bhl_run_default_opts();
    memset(res, 0, sizeof *res);
    if (dump && dumplen) dump[0] = '\0';
    if (opts.out_dir)
        snprintf(res->out_dir, sizeof res->out_dir, "%s", opts.out_dir);
    else
        snprintf(res->out_dir, sizeof res->out_dir, "out/%s", sc->name);
    if (bhl_scenario_check_machine(sc, m, err, errlen)) return BHL_EINVAL;
    /* a file where the output directory goes is never replaced (say so before simulating) */
    if (bhl_check_out_dir(res->out_dir, err, errlen) != 0) return BHL_EIO;

    /* the simulation */
    bhl_sim_init init = bhl_sim_default_init(m);
    init.lift_ext = sc->lift_ext;
    init.bucket_ext = sc->bucket_ext;
    init.payload_kg = sc->payload_kg;
    init.step = opts.step > 0 ? opts.step : sc->step;
    init.engine_speed = sc->engine_speed;
    if (sc->has_solver) init.solver = sc->solver;
    if (sc->contact_substeps >= 0) init.mech.contact_substeps = sc->contact_substeps;
    bhl_sim *sim = bhl_sim_create(m, &init, err, errlen);
    if (!sim) {
        /* the scenario's initial condition on this machine: name the file */
        char why[512];
        snprintf(why, sizeof why, "%s", err);
        snprintf(err, errlen, "%s: initial: %s", sc->path, why);
        return BHL_EINVAL;
    }
    double h = init.step;
    long n_steps = lround(sc->duration / h), k0 = 0;
    bhl_controls u0 = bhl_scenario_controls(sc, 0.0);
    bhl_sim_set_controls(sim, &u0);
    res->checkpoint_time = -1;
    /* a resumed run starts where its state was saved */
    if (opts.resume_path) {
        int rc = bhl_sim_restore(sim, opts.resume_path, err, errlen);
        if (rc != BHL_OK) {
            bhl_sim_destroy(sim);
            return rc == BHL_EIO ? BHL_EIO : BHL_EINVAL;
        }
        k0 = (long)bhl_sim_out(sim)->step;
        if (k0 >= n_steps) {
            snprintf(err, errlen, "%s: saved at t = %.3f s, at or after the scenario's end (%g s)",
                     opts.resume_path, k0 * h, sc->duration);
            bhl_sim_destroy(sim);
            return BHL_EINVAL;
        }
    }
    res->start_time = k0 * h;
    if (opts.fault_kind) bhl_sim_inject_fault(sim, opts.fault_kind, opts.fault_step);
    /* the checkpoint: on the integrator's restart grid, where a resumed run repeats this one */
    long k_ck = -1;
    if (opts.checkpoint_at >= 0 && opts.checkpoint_path) {
        double grid = bhl_sim_restart_interval(sim);
        double tc = grid > 0 ? ceil(opts.checkpoint_at / grid - 1e-9) * grid : opts.checkpoint_at;
        k_ck = lround(tc / h);
        if (k_ck <= k0 || k_ck > n_steps) {
            snprintf(err, errlen, "%s: --checkpoint-at %g: must fall inside the run (%g .. %g s)",
                     sc->path, opts.checkpoint_at, k0 * h, sc->duration);
            bhl_sim_destroy(sim);
            return BHL_EINVAL;
        }
    }

    /* the temporary output directory */
    char tmp[1100];
    snprintf(tmp, sizeof tmp, "%s.tmp-%ld", res->out_dir, (long)getpid());
    bhl_rmtree(tmp);
    if (bhl_mkdirs(tmp) != 0) {
        snprintf(err, errlen, "%s: cannot create the output directory: %s", res->out_dir,
                 strerror(errno));
        bhl_sim_destroy(sim);
        return BHL_EIO;
    }
    int rc = BHL_OK;
    bhl_outputs *out = bhl_outputs_create(m, sc, sim, tmp, err, errlen);
    if (!out) {
        rc = BHL_EIO;
        goto done;
    }
    if (opts.hooks && opts.hooks->start) {
        rc = opts.hooks->start(opts.hooks->user, tmp, sim);
        if (rc) goto done;
    }
    if (opts.hooks && opts.hooks->step) {
        rc = opts.hooks->step(opts.hooks->user, sim);
        if (rc) goto done;
    }

    progress pr = {opts.progress, bhl_now(), 0};
    double wall0 = bhl_now();
    for (long k = k0; k < n_steps; k++) {
        if (opts.stop && *opts.stop) {
            snprintf(err, errlen, "interrupted at t = %.3f s (step %ld of %ld); nothing written",
                     k * h, k, n_steps);
            rc = BHL_EINTR;
            break;
        }
        bhl_controls u = bhl_scenario_controls(sc, (double)(k + 1) * h);
        rc = bhl_sim_step(sim, &u);
        if (rc != BHL_OK) {
            snprintf(err, errlen, "simulation failed: %s", bhl_sim_error(sim));
            if (dump) snprintf(dump, dumplen, "%s", bhl_sim_dump(sim));
            break;
        }
        if (bhl_outputs_step(out) != 0) {
            snprintf(err, errlen, "%s/timeseries.csv: write failed: %s", res->out_dir,
                     strerror(errno));
            rc = BHL_EIO;
            break;
        }
        if (opts.hooks && opts.hooks->step) {
            rc = opts.hooks->step(opts.hooks->user, sim);
            if (rc) break;
        }
        if (k + 1 == k_ck) {
            rc = bhl_sim_save(sim, opts.checkpoint_path, err, errlen);
            if (rc != BHL_OK) break;
            res->checkpoint_time = bhl_sim_out(sim)->t;
        }
        progress_update(&pr, bhl_sim_out(sim)->t, sc->duration, 0);
    }
    res->wall_time = bhl_now() - wall0;
    if (rc != BHL_OK) {
        if (pr.on && pr.t_last > 0) fputc('\n', stderr);
        goto done;
    }
    progress_update(&pr, sc->duration, sc->duration, pr.t_last > 0);
    res->realtime_factor = res->wall_time > 0 ? (sc->duration - k0 * h) / res->wall_time : 0;
    rc = bhl_outputs_finish(out, res, opts.plots, err, errlen);
    if (rc) goto done;
    if (opts.hooks && opts.hooks->finish) {
        rc = opts.hooks->finish(opts.hooks->user, tmp, sim);
        if (rc) goto done;
    }
    if (swap_into_place(tmp, res->out_dir, err, errlen) != 0) rc = BHL_EIO;

done:
    bhl_outputs_destroy(out);
    if (rc != BHL_OK) bhl_rmtree(tmp);
    bhl_sim_destroy(sim);
    return rc;
}
