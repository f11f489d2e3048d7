/* test_drive_lift.c: driving and lifting at once on the co-simulation (issue 12, point 2).
 * Until the chassis is on tyres the machine stands on a roller dyno: the wheels are held at a
 * travel speed (5 km/h in 2nd gear through a 0.65 m rolling radius, the research's 16.9-28
 * rear tyre) and the converter loads the engine that drives the pump.  The thesis' 1000 kg case
 * study (scenarios/case_study_1000kg.json), with the drive engaged at 2.5 s (full throttle,
 * before the spool opens at 3 s), against the same run without it:
 *   - the engine shaft obeys Newton's law with both loads: (J - J_turbine) dw/dt = T_E - T_P - T_i,
 *     T_E from the engine's curve and T_i from the converter's tables by hand at the run's
 *     speeds, dw/dt by finite differences of the run's speed;
 *   - the engine, the pump's flow and the lift speed all drop, the lift speed in proportion to
 *     the pump's delivery (same arm position, the centre lands closed);
 *   - a run that never calls bhl_sim_set_drive is the run without a drivetrain, bit for bit. */
#include "bhl/scenario.h"
#include "bhl/sim.h"
#include "bhl/units.h"
#include "check.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define SRC      BHL_SOURCE_DIR
#define RADIUS   0.65 /* rolling radius of the dyno's wheels, m (research §A3) */
#define T_ENGAGE 2.5  /* s */

/* the engine's full-throttle curve by hand (linear, extrapolated) */
static double hand_engine(const bhl_engine *e, double w)
{
    int n = e->n_curve, i = 1;
    while (i < n - 1 && w > e->curve_speed[i]) i++;
    return e->curve_torque[i - 1] + (e->curve_torque[i] - e->curve_torque[i - 1]) *
                                        (w - e->curve_speed[i - 1]) /
                                        (e->curve_speed[i] - e->curve_speed[i - 1]);
}

/* the converter's impeller torque by hand at R in [0, 1] */
static double hand_impeller(const bhl_converter *c, double wi, double r)
{
    int n = c->n;
    double k = c->capacity[n - 1];
    if (r <= 0) k = c->capacity[0];
    for (int i = 1; i < n; i++)
        if (r > 0 && r <= c->speed_ratio[i]) {
            k = c->capacity[i - 1] + (c->capacity[i] - c->capacity[i - 1]) *
                                         (r - c->speed_ratio[i - 1]) /
                                         (c->speed_ratio[i] - c->speed_ratio[i - 1]);
            break;
        }
    double t = wi * wi / (k * k), rl = c->speed_ratio[n - 1];
    return r > rl ? t * (1 - r) / (1 - rl) : t;
}

typedef struct obs {
    double t_mid, v_mid, q_mid, w_mid; /* at half the stroke */
    double w_min;                      /* lowest engine speed during the lift */
    double worst_newton;               /* worst shaft-balance residual, N m */
    double end_of_stroke;              /* s */
    unsigned long crc;                 /* of the engine speed's bits, for the bit-for-bit check */
} obs;

static int run(const bhl_model *m, const bhl_scenario *sc, int drive, int call_set, obs *ob)
{
    char err[1024];
    bhl_sim_init in = bhl_sim_default_init(m);
    in.payload_kg = sc->payload_kg;
    in.lift_ext = sc->lift_ext;
    in.bucket_ext = sc->bucket_ext;
    bhl_sim *s = bhl_sim_create(m, &in, err, sizeof err);
    CHECK(s != NULL);
    if (!s) {
        fprintf(stderr, "%s\n", err);
        return -1;
    }
    memset(ob, 0, sizeof *ob);
    ob->w_min = 1e9;
    ob->end_of_stroke = -1;
    const double h = in.step;
    const bhl_sim_output *o = bhl_sim_out(s);
    const bhl_drivetrain *d = &m->drive;
    double stroke = m->hyd.lift.stroke, w_prev = o->hyd->engine_speed;
    double w_wheel = 5.0 / 3.6 / RADIUS;
    long n = lround(sc->duration / h);
    bhl_controls u = bhl_scenario_controls(sc, 0);
    bhl_sim_set_controls(s, &u);
    for (long k = 1; k <= n; k++) {
        double t = (double)k * h;
        if (call_set) {
            /* neutral before the engagement (or throughout, without drive) */
            bhl_drive_control dc = {drive && t > T_ENGAGE ? 1 : 0, 2, 0.0, 0};
            CHECK(bhl_sim_set_drive(s, &dc, 0.0, w_wheel) == BHL_OK);
        }
        u = bhl_scenario_controls(sc, t);
        double x0 = o->mech->x_lift;
        if (bhl_sim_step(s, &u) != BHL_OK) {
            fprintf(stderr, "%s\n", bhl_sim_error(s));
            CHECK(0);
            bhl_sim_destroy(s);
            return -1;
        }
        const bhl_circuit_output *hy = o->hyd;
        double w = hy->engine_speed;
        for (size_t b = 0; b < sizeof w; b++)
            ob->crc = ob->crc * 131 + ((const unsigned char *)&w)[b];
        double x = o->mech->x_lift;
        if (x0 < 0.5 * stroke && x >= 0.5 * stroke) {
            ob->t_mid = t;
            ob->v_mid = o->mech->v_lift;
            ob->q_mid = hy->pump_flow;
            ob->w_mid = w;
        }
        if (ob->end_of_stroke < 0 && x >= stroke - 1e-3) ob->end_of_stroke = t;
        /* during the lift (the spool open, before the end of the stroke): the shaft's balance,
         * every 10 ms, away from the engagement and the spool's ramp start */
        if (t > 3.5 && ob->end_of_stroke < 0) {
            if (w < ob->w_min) ob->w_min = w;
            if (k % 10 == 0 && w > m->hyd.engine.low_idle + 1.0) {
                double ti = drive ? hand_impeller(&d->conv, w, hy->turbine_speed / w) : 0.0;
                double j = m->hyd.engine.inertia - (drive ? d->conv.turbine_inertia : 0.0);
                double res =
                    hand_engine(&m->hyd.engine, w) - hy->pump_torque - ti - j * (w - w_prev) / h;
                if (fabs(res) > ob->worst_newton) ob->worst_newton = fabs(res);
            }
        }
        w_prev = w;
    }
    bhl_sim_destroy(s);
    return 0;
}

int main(void)
{
    char err[1024];
    bhl_model *m = bhl_model_load(SRC "/assets/machines/hmk102b.json", err, sizeof err);
    bhl_scenario *sc = bhl_scenario_load(SRC "/scenarios/case_study_1000kg.json", err, sizeof err);
    if (!m || !sc) {
        fprintf(stderr, "%s\n", err);
        return 1;
    }
    obs a, b, c;
    double rpm = BHL_RPM_PER_RADS;
    if (run(m, sc, 0, 0, &a) == 0 && run(m, sc, 1, 1, &b) == 0 && run(m, sc, 0, 1, &c) == 0) {
        printf("lifting 1000 kg:          half stroke at %.3f s: engine %.1f rpm, pump %.1f l/min, "
               "lift %.1f mm/s; lowest %.1f rpm; end of stroke %.3f s; shaft balance within "
               "%.2f N m\n",
               a.t_mid, a.w_mid * rpm, a.q_mid * 6e4, a.v_mid * 1e3, a.w_min * rpm, a.end_of_stroke,
               a.worst_newton);
        printf("and driving 5 km/h, 2nd: half stroke at %.3f s: engine %.1f rpm, pump %.1f l/min, "
               "lift %.1f mm/s; lowest %.1f rpm; end of stroke %.3f s; shaft balance within "
               "%.2f N m\n",
               b.t_mid, b.w_mid * rpm, b.q_mid * 6e4, b.v_mid * 1e3, b.w_min * rpm, b.end_of_stroke,
               b.worst_newton);
        double rq = b.q_mid / a.q_mid, rv = b.v_mid / a.v_mid;
        printf("ratios driving / not: pump flow %.4f, lift speed %.4f\n", rq, rv);
        /* Newton's law for the engine shaft with both loads, from the tables by hand (the
         * finite-difference acceleration's error at 1 ms included) */
        CHECK(a.worst_newton < 2.0);
        CHECK(b.worst_newton < 2.0);
        /* the engine lugs, the pump's flow and the lift speed follow it */
        CHECK(b.w_mid < a.w_mid - 300 * BHL_RADS_PER_RPM);
        CHECK(rq < 0.8);
        CHECK_NEAR(rv, rq, 0.03);
        CHECK(b.end_of_stroke > a.end_of_stroke + 0.5);
        /* neutral throughout is no drivetrain at all, bit for bit */
        CHECK(c.crc == a.crc);
    }
    bhl_scenario_free(sc);
    bhl_model_free(m);
    return CHECK_DONE();
}
