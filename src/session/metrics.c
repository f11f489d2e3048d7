/* metrics.c: operator metrics (see metrics.h) */
#include "session/metrics.h"

#include "bhl/hydraulics.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

bhl_metrics_opts bhl_metrics_default_opts(void)
{
    bhl_metrics_opts o;
    o.cycle_low = 0.25;     /* a quarter of the stroke: the bucket at digging height */
    o.cycle_high = 0.75;    /* three quarters: at loading (truck-side) height */
    o.impact_speed = 0.02;  /* 2 cm/s: slower arrivals are deliberate placements */
    o.impact_window = 0.25; /* the thesis' pin-load spike lasts well under this */
    return o;
}

void bhl_metrics_config_from_model(bhl_metrics_config *c, const bhl_model *m, double h, int n_pins)
{
    memset(c, 0, sizeof *c);
    c->opts = bhl_metrics_default_opts();
    c->h = h;
    c->lift_stroke = m->hyd.lift.stroke;
    c->bucket_stroke = m->hyd.bucket.stroke;
    c->bsfc = m->hyd.engine.bsfc;
    c->fuel_density = m->hyd.engine.fuel_density;
    c->pump_efficiency = m->hyd.pump.eff_total_nom;
    c->n_pins = n_pins < 0 ? 0 : n_pins > BHL_MAX_JOINTS ? BHL_MAX_JOINTS : n_pins;
    for (int i = 0; i < c->n_pins && i < m->mech.n_joints; i++) {
        memcpy(c->pin_name[i], m->mech.joints[i].name, BHL_NAME_LEN);
        c->pin_skip[i] = m->mech.joints[i].type != BHL_REVOLUTE;
    }
    /* eq. 5.1: the largest static force a cylinder applies */
    c->cyl_design_force[0] = m->mech.design_pressure * m->hyd.lift.area_head;
    c->cyl_design_force[1] = m->mech.design_pressure * m->hyd.bucket.area_head;
}

void bhl_metrics_config_design(bhl_metrics_config *c, const bhl_statics *s)
{
    for (int i = 0; i < c->n_pins; i++) c->design_force[i] = hypot(s->pin[i][0], s->pin[i][1]);
}

int bhl_metrics_design_case(const bhl_model *m, double bucket_ext, double payload_kg,
                            bhl_statics *s, char *err, size_t errlen)
{
    if (m->mech.n_bodies == 0) {
        snprintf(err, errlen, "no mechanism: no static design loads");
        return -1;
    }
    bhl_pose poses[BHL_MAX_BODIES];
    if (!(m->mech.design_pressure > 0)) {
        snprintf(err, errlen, "no design pressure: no static design loads");
        return -1;
    }
    if (bhl_kin_solve(m, m->hyd.lift.stroke, bucket_ext, NULL, poses, err, errlen) != 0) return -1;
    return bhl_kin_statics_design(m, poses, payload_kg,
                                  m->mech.design_pressure * m->hyd.lift.area_head, s, err,
                                  errlen) == 0
               ? 0
               : -1;
}

void bhl_metrics_init(bhl_metrics *mt, const bhl_metrics_config *c)
{
    memset(mt, 0, sizeof *mt);
    mt->c = *c;
}

/* close an impact window: the cylinder's axial peak against its design force; the pin with
 * the largest peak load (slider joints are not pins: their transverse load has no design
 * value worth a ratio) */
static void close_window(bhl_metrics *mt, int k)
{
    bhl_metrics_impact im = mt->window[k];
    im.axial = mt->window_axial[k];
    im.design = mt->c.cyl_design_force[k];
    im.ratio = im.design > 0 ? fabs(im.axial) / im.design : 0;
    double best = 0;
    im.pin = -1;
    for (int j = 0; j < mt->c.n_pins; j++) {
        double peak = mt->window_peak[k][j];
        if (mt->c.pin_skip[j] || !(peak > best)) continue;
        best = peak;
        im.pin = j;
    }
    if (im.pin >= 0) {
        im.peak = mt->window_peak[k][im.pin];
        double d = mt->c.design_force[im.pin];
        im.pin_ratio = d > 0 ? im.peak / d : 0;
    }
    if (mt->impacts < BHL_METRICS_MAX_IMPACTS) mt->impact[mt->impacts] = im;
    mt->impacts++;
    if (im.ratio > 1) mt->overloads++;
    if (im.ratio > mt->worst_ratio) mt->worst_ratio = im.ratio;
    if (im.peak > mt->worst_peak) mt->worst_peak = im.peak;
    mt->window_open[k] = 0;
}

/* the arm's band: low, between, high */
static void update_cycles(bhl_metrics *mt, double x)
{
    const bhl_metrics_opts *o = &mt->c.opts;
    double low = o->cycle_low * mt->c.lift_stroke, high = o->cycle_high * mt->c.lift_stroke;
    int is_low = x <= low, is_high = x >= high;
    switch (mt->band) {
    case 0: /* unknown: wait for the low band */
        if (is_low) {
            mt->band = 1;
            mt->low_entered = mt->time;
        }
        break;
    case 1: /* low: leaving it starts a cycle */
        if (!is_low) {
            mt->band = is_high ? 3 : 2;
            mt->band_since = mt->time;
        }
        break;
    case 2: /* rising: high completes the raise, low again is a partial lift */
        if (is_high) {
            mt->band = 3;
        } else if (is_low) {
            mt->partial_lifts++;
            mt->band = 1;
            mt->low_entered = mt->time;
        }
        break;
    case 3: /* been high: back in the low band completes the cycle */
        if (is_low) {
            bhl_metrics_cycle cy = {mt->band_since, mt->time - mt->band_since,
                                    mt->band_since - mt->low_entered};
            if (mt->cycles < BHL_METRICS_MAX_CYCLES) mt->cycle[mt->cycles] = cy;
            if (mt->cycles == 0 || cy.duration < mt->cycle_min) mt->cycle_min = cy.duration;
            if (mt->cycles == 0 || cy.duration > mt->cycle_max) mt->cycle_max = cy.duration;
            mt->cycles++;
            mt->cycle_sum += cy.duration;
            mt->cycle_last = cy.duration;
            mt->band = 1;
            mt->low_entered = mt->time;
        }
        break;
    }
}

/* growth of a cumulative counter since the last step.  It restarts from 0 only when the machine
 * is reset (bhl_metrics_note_reset zeroes `before`); a step may lower it a little (a relief
 * flow that reverses for an instant): counting the whole counter again then, as a "restart",
 * once made the dump cycle's relief energy 3.4 times its value */
static double delta(double now, double before)
{
    return now - before;
}

void bhl_metrics_update(bhl_metrics *mt, const bhl_sim_output *o, unsigned extra_warnings)
{
    double h = mt->c.h;
    mt->steps++;
    mt->time = (double)mt->steps * h;
    unsigned w = o->warnings | extra_warnings;
    const bhl_circuit_output *hy = o->hyd;
    const bhl_mech_output *me = o->mech;
    /* relief energy and fuel from the circuit's cumulative quadratures */
    if (hy) {
        double re = hy->energy_relief, ee = hy->energy_engine;
        if (mt->have_prev) {
            mt->relief_energy += delta(re, mt->prev_relief_energy);
            mt->engine_work += delta(ee, mt->prev_engine_energy);
        } else {
            /* the first step: whatever accumulated since the machine's start counts */
            mt->relief_energy += re;
            mt->engine_work += ee;
        }
        mt->prev_relief_energy = re;
        mt->prev_engine_energy = ee;
    }
    /* relief time: the steps that end with the relief open past cracking */
    int relief_open = (w & BHL_WARN_RELIEF) != 0;
    if (relief_open) mt->relief_time += h;
    if (relief_open && !mt->relief_was_open) mt->relief_events++;
    mt->relief_was_open = relief_open;
    if (w & BHL_WARN_WATCHDOG) mt->watchdog_time += h;
    if (w & BHL_WARN_CAVITATION) mt->cavitation_time += h;
    if (w & BHL_WARN_END_STOP) mt->end_stop_time += h;
    if (!me) {
        mt->have_prev = 1;
        return;
    }
    update_cycles(mt, me->x_lift);
    /* impacts: a stop contact starting at speed opens a window of peak pin loads */
    double x[2] = {me->x_lift, me->x_bucket};
    double stroke[2] = {mt->c.lift_stroke, mt->c.bucket_stroke};
    for (int k = 0; k < 2; k++) {
        int contact = (me->stop_contact >> k) & 1, was = (mt->prev_contact >> k) & 1;
        if (mt->window_open[k] && mt->time > mt->window_end[k]) close_window(mt, k);
        if (contact && !was && mt->have_prev && fabs(mt->prev_v[k]) >= mt->c.opts.impact_speed) {
            if (mt->window_open[k]) close_window(mt, k);
            bhl_metrics_impact im;
            memset(&im, 0, sizeof im);
            im.time = mt->time;
            im.cylinder = k;
            im.end = x[k] > 0.5 * stroke[k];
            im.speed = fabs(mt->prev_v[k]);
            im.pin = -1;
            mt->window[k] = im;
            mt->window_open[k] = 1;
            mt->window_end[k] = mt->time + mt->c.opts.impact_window;
            for (int j = 0; j < BHL_MAX_JOINTS; j++) mt->window_peak[k][j] = 0;
            mt->window_axial[k] = 0;
        }
        /* the loads' peaks within each step (sub-step values: they converge with the step;
         * the step's mean for a machine that has no sub-steps) */
        if (mt->window_open[k]) {
            for (int j = 0; j < mt->c.n_pins; j++) {
                double f = fmax(hypot(me->pin_peak[j][0], me->pin_peak[j][1]),
                                hypot(me->pin[j][0], me->pin[j][1]));
                if (f > mt->window_peak[k][j]) mt->window_peak[k][j] = f;
            }
            if (fabs(me->axial_peak[k]) > fabs(mt->window_axial[k]))
                mt->window_axial[k] = me->axial_peak[k];
        }
    }
    mt->prev_contact = me->stop_contact;
    mt->prev_v[0] = me->v_lift;
    mt->prev_v[1] = me->v_bucket;
    mt->have_prev = 1;
}

void bhl_metrics_note_reset(bhl_metrics *mt)
{
    /* the cycle in progress is abandoned; the next low band starts afresh */
    mt->band = 0;
    for (int k = 0; k < 2; k++)
        if (mt->window_open[k]) close_window(mt, k);
    mt->prev_relief_energy = mt->prev_engine_energy = 0;
    mt->prev_contact = 0;
    mt->prev_v[0] = mt->prev_v[1] = 0;
    mt->relief_was_open = 0;
}

void bhl_metrics_finish(bhl_metrics *mt)
{
    for (int k = 0; k < 2; k++)
        if (mt->window_open[k]) close_window(mt, k);
}

double bhl_metrics_fuel_kg(const bhl_metrics *mt)
{
    return mt->engine_work * mt->c.bsfc;
}

double bhl_metrics_fuel_litres(const bhl_metrics *mt)
{
    return mt->c.fuel_density > 0 ? 1e3 * bhl_metrics_fuel_kg(mt) / mt->c.fuel_density : 0;
}

double bhl_metrics_relief_fuel_litres(const bhl_metrics *mt)
{
    if (!(mt->c.fuel_density > 0) || !(mt->c.pump_efficiency > 0)) return 0;
    return 1e3 * mt->relief_energy / mt->c.pump_efficiency * mt->c.bsfc / mt->c.fuel_density;
}

double bhl_metrics_mean_cycle(const bhl_metrics *mt)
{
    return mt->cycles ? mt->cycle_sum / (double)mt->cycles : 0;
}

/* a pin's name for the summary */
static void pin_name(const bhl_metrics *mt, int j, char *buf, size_t n)
{
    if (j >= 0 && j < mt->c.n_pins && mt->c.pin_name[j][0])
        snprintf(buf, n, "%.*s", BHL_NAME_LEN, mt->c.pin_name[j]);
    else
        snprintf(buf, n, "pin_%d", j);
}

void bhl_metrics_json(const bhl_metrics *mt, FILE *f, int indent)
{
    int in = indent + 2;
    fprintf(f, "{\n");
    fprintf(f, "%*s\"session_time_s\": %.3f,\n", in, "", mt->time);
    fprintf(f,
            "%*s\"cycles\": {\"count\": %llu, \"partial_lifts\": %llu, \"mean_s\": %.3f, "
            "\"min_s\": %.3f, \"max_s\": %.3f, \"last_s\": %.3f, \"list\": [",
            in, "", (unsigned long long)mt->cycles, (unsigned long long)mt->partial_lifts,
            bhl_metrics_mean_cycle(mt), mt->cycle_min, mt->cycle_max, mt->cycle_last);
    uint64_t nc = mt->cycles < BHL_METRICS_MAX_CYCLES ? mt->cycles : BHL_METRICS_MAX_CYCLES;
    for (uint64_t i = 0; i < nc; i++)
        fprintf(f, "%s{\"start_s\": %.3f, \"duration_s\": %.3f, \"dwell_s\": %.3f}", i ? ", " : "",
                mt->cycle[i].start, mt->cycle[i].duration, mt->cycle[i].dwell);
    fprintf(f, "]},\n");
    fprintf(f,
            "%*s\"main_relief\": {\"events\": %llu, \"time_s\": %.3f, \"energy_kJ\": %.3f, "
            "\"fuel_l\": %.4f},\n",
            in, "", (unsigned long long)mt->relief_events, mt->relief_time,
            1e-3 * mt->relief_energy, bhl_metrics_relief_fuel_litres(mt));
    fprintf(f, "%*s\"fuel\": {\"engine_work_kJ\": %.3f, \"mass_kg\": %.4f, \"volume_l\": %.4f},\n",
            in, "", 1e-3 * mt->engine_work, bhl_metrics_fuel_kg(mt), bhl_metrics_fuel_litres(mt));
    fprintf(f,
            "%*s\"impacts\": {\"count\": %llu, \"overloads\": %llu, \"worst_ratio\": %.3f, "
            "\"worst_peak_kN\": %.3f, \"list\": [",
            in, "", (unsigned long long)mt->impacts, (unsigned long long)mt->overloads,
            mt->worst_ratio, 1e-3 * mt->worst_peak);
    uint64_t ni = mt->impacts < BHL_METRICS_MAX_IMPACTS ? mt->impacts : BHL_METRICS_MAX_IMPACTS;
    for (uint64_t i = 0; i < ni; i++) {
        const bhl_metrics_impact *im = &mt->impact[i];
        char name[BHL_NAME_LEN + 8];
        pin_name(mt, im->pin, name, sizeof name);
        fprintf(f,
                "%s{\"time_s\": %.3f, \"cylinder\": \"%s\", \"end\": \"%s\", \"speed_m_per_s\": "
                "%.3f, \"axial_kN\": %.3f, \"design_kN\": %.3f, \"ratio\": %.3f, \"pin\": \"%s\", "
                "\"peak_kN\": %.3f, \"pin_ratio\": %.3f}",
                i ? ", " : "", im->time, im->cylinder ? "bucket" : "lift",
                im->end ? "extended" : "retracted", im->speed, 1e-3 * im->axial,
                1e-3 * im->design, im->ratio, name, 1e-3 * im->peak, im->pin_ratio);
    }
    fprintf(f, "]},\n");
    fprintf(f, "%*s\"watchdog_time_s\": %.3f,\n", in, "", mt->watchdog_time);
    fprintf(f, "%*s\"end_stop_time_s\": %.3f,\n", in, "", mt->end_stop_time);
    fprintf(f, "%*s\"cavitation_time_s\": %.3f\n", in, "", mt->cavitation_time);
    fprintf(f, "%*s}", indent, "");
}
