/* metrics.h: operator metrics for trainee feedback, a pure accumulator fed once per machine
 * step (docs/training.md).  Allocation-free, deterministic for a given sequence of outputs.
 *
 *  - work cycles: the lift cylinder from the low band up to the high band and back down; a
 *    cycle's time runs from leaving the low band to re-entering it (raise, dump, lower), its
 *    dwell is the time spent in the low band before it (digging, filling);
 *  - main relief: time open and energy dissipated (from the circuit's cumulative quadratures),
 *    the times it opened, and the fuel that energy cost;
 *  - end-stop impacts: a cylinder reaching an end stop at speed; its peak axial force in the
 *    following window against its design force (system pressure x head area, thesis eq. 5.1;
 *    Table 5.1: the impact loads the pins 1.7-1.9 times their static design loads), and the
 *    most loaded pin (revolute joints only) with its peak and its static design load;
 *  - fuel: engine shaft work times the brake-specific fuel consumption of the machine file;
 *  - time without operator input (watchdog), paused time is not counted (no steps).
 */
#ifndef BHL_NET_METRICS_H
#define BHL_NET_METRICS_H

#include "bhl/kin.h"
#include "bhl/sim.h"

#include <stdint.h>
#include <stdio.h>

#define BHL_METRICS_MAX_CYCLES  64 /* cycles kept individually (all are counted) */
#define BHL_METRICS_MAX_IMPACTS 64 /* impacts kept individually (all are counted) */

/* scoring policy (not machine parameters): bhl_metrics_default_opts */
typedef struct bhl_metrics_opts {
    double cycle_low;     /* lift extension below this fraction of the stroke is "low", - */
    double cycle_high;    /* above this fraction it is "high", - */
    double impact_speed;  /* least approach speed of an end-stop contact counted, m/s */
    double impact_window; /* peak pin loads are taken over this long after contact, s */
} bhl_metrics_opts;

bhl_metrics_opts bhl_metrics_default_opts(void);

/* what the metrics need to know about the machine */
typedef struct bhl_metrics_config {
    bhl_metrics_opts opts;
    double h;               /* machine step, s */
    double lift_stroke;     /* m */
    double bucket_stroke;   /* m */
    double bsfc;            /* kg/J */
    double fuel_density;    /* kg/m^3 */
    double pump_efficiency; /* total efficiency at the nominal point, - (relief fuel share) */
    int n_pins;             /* joints monitored (<= BHL_MAX_JOINTS) */
    double design_force[BHL_MAX_JOINTS];         /* static design load per pin, N; 0: none */
    int pin_skip[BHL_MAX_JOINTS]; /* 1: not a pin (a cylinder's slider): never the impact's pin */
    double cyl_design_force[2];   /* lift, bucket: system pressure x head area, N; 0: none */
    char pin_name[BHL_MAX_JOINTS][BHL_NAME_LEN]; /* for the summary; "" -> "pin_<i>" */
} bhl_metrics_config;

/* from a model: strokes, fuel, pin names, which joints are pins, the cylinders' design forces
 * (mechanism.payload.design_pressure_bar x head area); no pin design loads yet */
void bhl_metrics_config_from_model(bhl_metrics_config *c, const bhl_model *m, double h, int n_pins);
/* design loads from a statics solution (thesis eq. 5.1-5.3: bhl_kin_statics_design with the
 * lift cylinder fully extended at system pressure): |pin| per joint */
void bhl_metrics_config_design(bhl_metrics_config *c, const bhl_statics *s);
/* that design case for a model: lift cylinder fully extended, its force the system pressure
 * (mechanism.payload.design_pressure_bar) x head area, bucket cylinder at bucket_ext, payload;
 * 0, or -1 with the reason (no mechanism, out of reach) */
int bhl_metrics_design_case(const bhl_model *m, double bucket_ext, double payload_kg,
                            bhl_statics *s, char *err, size_t errlen);

typedef struct bhl_metrics_cycle {
    double start;    /* left the low band, s of session time */
    double duration; /* until back in the low band, s */
    double dwell;    /* in the low band before it, s */
} bhl_metrics_cycle;

typedef struct bhl_metrics_impact {
    double time;  /* contact, s of session time */
    int cylinder; /* 0 lift, 1 bucket */
    int end;      /* 0 retracted stop, 1 extended stop */
    double speed; /* approach speed, m/s */
    double axial; /* the cylinder's axial force of largest magnitude in the window (sub-step
                   * values), + pushes the rod out, N */
    double design; /* the cylinder's design force, N (0: none) */
    double ratio; /* |axial| / design (0: no design force) */
    int pin;      /* the pin (revolute joint) with the largest peak load in the window, -1 none */
    double peak;  /* its peak load in the window (sub-step values), N */
    double pin_ratio; /* its peak / its static design load (0: none) */
} bhl_metrics_impact;

typedef struct bhl_metrics {
    bhl_metrics_config c;
    uint64_t steps;
    double time; /* session time: machine steps x h, s */
    /* cycles */
    int band;           /* 0 unknown, 1 low, 2 between (rising), 3 high reached */
    double band_since;  /* time the arm left the low band, or entered it */
    double low_entered; /* time the arm last entered the low band */
    uint64_t cycles, partial_lifts;
    double cycle_sum, cycle_min, cycle_max, cycle_last;
    bhl_metrics_cycle cycle[BHL_METRICS_MAX_CYCLES];
    /* relief */
    double relief_time, relief_energy;
    uint64_t relief_events;
    int relief_was_open;
    /* fuel */
    double engine_work;
    /* impacts */
    uint64_t impacts, overloads; /* overloads: impacts with ratio > 1 */
    double worst_ratio, worst_peak; /* largest impact ratio; largest pin peak of any impact, N */
    bhl_metrics_impact impact[BHL_METRICS_MAX_IMPACTS];
    int window_open[2]; /* per cylinder: an impact window is running */
    double window_end[2];
    bhl_metrics_impact window[2];
    double window_peak[2][BHL_MAX_JOINTS];
    double window_axial[2]; /* the cylinder's axial force of largest magnitude, N */
    /* other */
    double watchdog_time, cavitation_time, end_stop_time;
    /* previous step */
    int have_prev;
    double prev_relief_energy, prev_engine_energy;
    double prev_v[2];
    int prev_contact;
} bhl_metrics;

void bhl_metrics_init(bhl_metrics *mt, const bhl_metrics_config *c);
/* after a machine step; extra_warnings: the server's BHL_WARN_* (watchdog) */
void bhl_metrics_update(bhl_metrics *mt, const bhl_sim_output *o, unsigned extra_warnings);
/* the machine was reset: the arm jumps, cumulative counters restart; no cycle is completed */
void bhl_metrics_note_reset(bhl_metrics *mt);
/* finish open impact windows (at the end of a session) */
void bhl_metrics_finish(bhl_metrics *mt);

double bhl_metrics_fuel_kg(const bhl_metrics *mt);
double bhl_metrics_fuel_litres(const bhl_metrics *mt);
/* fuel the relief losses cost: relief energy / pump efficiency x bsfc, l (an estimate) */
double bhl_metrics_relief_fuel_litres(const bhl_metrics *mt);
double bhl_metrics_mean_cycle(const bhl_metrics *mt);

/* the summary as one JSON object (for summary.json), indented by `indent` spaces */
void bhl_metrics_json(const bhl_metrics *mt, FILE *f, int indent);

#endif
