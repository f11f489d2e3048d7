/* test_drivetrain.c: the drivetrain (engine -> torque converter -> powershuttle -> axles,
 * brakes) coupled to the circuit's engine, on a test-only rigid 1-D vehicle, against physics
 * computed here by hand from the machine's tables (this file's own interpolation and root
 * finding, not the library's):
 *   - the converter law at chosen points (K, TR, the taper to R = 1, overrun, ratios, brakes);
 *   - the stall speed, where the engine curve meets (omega / K(0))^2 (+ the open-centre pump);
 *   - the top speed in each gear: engine curve = converter + pump, turbine torque through the
 *     ratios = road load;
 *   - the maximum rimpull at stall (converter-limited) and the wheel spin it gives against a
 *     traction limit (traction-limited);
 *   - the engine's droop when driving and lifting at once (the lift cylinder held at its end:
 *     all the pump's flow over the relief): engine torque = converter + pump at that speed;
 *   - braking distance from 30 km/h against energy and friction, ISO 3450's limit (recalled,
 *     research §A8), and the parking brake holding 20 %.
 */
#include "bhl/hydraulics.h"
#include "bhl/units.h"
#include "check.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

/* ---------------------------------------------------------------- the test vehicle
 * A rigid 1-D machine on its wheels without tyre slip (except where a traction limit is asked
 * for): the chassis branch owns the real one.  Its numbers are this test's fixture, from the
 * issue-12 research (/work/notes/research-chassis-material.md):
 *   mass 8800 kg (§A1 E default), rolling radius 0.65 m (16.9-28 rear tyre, §A3), rolling
 *   resistance 0.02 (hard surface, Carvill via §A4), adhesion 0.7 on the rear axle carrying
 *   57 % of the weight (§A5, §A7's rimpull reasoning). */
#define G_ACC 9.80665
typedef struct vehicle {
    double mass;   /* kg */
    double radius; /* m */
    double rr;     /* rolling resistance coefficient, - */
    double mu;     /* adhesion, - */
    double rear;   /* rear axle's share of the weight, - */
} vehicle;

static const vehicle VEH = {8800.0, 0.65, 0.02, 0.7, 0.57};

static bhl_model *load(void)
{
    char err[512];
    bhl_model *m = bhl_model_load(BHL_SOURCE_DIR "/assets/machines/hmk102b.json", err, sizeof err);
    if (!m) {
        fprintf(stderr, "%s\n", err);
        exit(1);
    }
    return m;
}

/* ---------------------------------------------------------------- by hand */

/* linear interpolation in a table, held beyond it (the converter's convention) */
static double interp_held(const double *x, const double *y, int n, double v)
{
    if (v <= x[0]) return y[0];
    if (v >= x[n - 1]) return y[n - 1];
    for (int i = 1; i < n; i++)
        if (v <= x[i]) return y[i - 1] + (y[i] - y[i - 1]) * (v - x[i - 1]) / (x[i] - x[i - 1]);
    return y[n - 1];
}

/* the engine's full-throttle curve, extrapolated beyond its ends (thesis §2.1) */
static double hand_engine(const bhl_engine *e, double w)
{
    int n = e->n_curve, i = 1;
    while (i < n - 1 && w > e->curve_speed[i]) i++;
    return e->curve_torque[i - 1] + (e->curve_torque[i] - e->curve_torque[i - 1]) *
                                        (w - e->curve_speed[i - 1]) /
                                        (e->curve_speed[i] - e->curve_speed[i - 1]);
}

/* impeller and turbine torque at R in [0, 1] */
static double hand_impeller(const bhl_converter *c, double wi, double r)
{
    double k = interp_held(c->speed_ratio, c->capacity, c->n, r);
    double t = wi * wi / (k * k);
    double rl = c->speed_ratio[c->n - 1];
    return r > rl ? t * (1 - r) / (1 - rl) : t;
}
static double hand_turbine(const bhl_converter *c, double wi, double r)
{
    return interp_held(c->speed_ratio, c->torque_ratio, c->n, r) * hand_impeller(c, wi, r);
}

/* bisection of f on [a, b] (f(a), f(b) of opposite signs) */
typedef double (*fn1)(double x, const void *ctx);
static double bisect(fn1 f, const void *ctx, double a, double b)
{
    double fa = f(a, ctx);
    for (int i = 0; i < 200; i++) {
        double mid = 0.5 * (a + b), fm = f(mid, ctx);
        if ((fm < 0) == (fa < 0)) {
            a = mid;
            fa = fm;
        } else {
            b = mid;
        }
    }
    return 0.5 * (a + b);
}

/* an operating point: the engine at w (full throttle) turning the pump (t_pump) and the
 * converter at R; the turbine's torque through the ratio g (turbine / wheel) and efficiency eta
 * balances the wheel load t_wheel */
typedef struct op_ctx {
    const bhl_model *m;
    double t_pump, t_wheel, g, eta;
    double w;      /* the engine speed being tried (inner solve) */
    double w_turb; /* a turbine speed imposed (the dyno case) */
} op_ctx;

static double road_residual(double r, const void *p)
{
    const op_ctx *c = p;
    return hand_turbine(&c->m->drive.conv, c->w, r) * c->g * c->eta - c->t_wheel;
}
static double engine_residual(double w, const void *p)
{
    op_ctx c = *(const op_ctx *)p;
    c.w = w;
    double r = bisect(road_residual, &c, 0.0, 1.0);
    return hand_engine(&c.m->hyd.engine, w) - c.t_pump - hand_impeller(&c.m->drive.conv, w, r);
}
/* the engine speed and speed ratio that carry t_wheel */
static void hand_point(const op_ctx *c, double *w, double *r)
{
    const bhl_engine *e = &c->m->hyd.engine;
    *w = bisect(engine_residual, c, e->low_idle, e->curve_speed[e->n_curve - 1]);
    op_ctx d = *c;
    d.w = *w;
    *r = bisect(road_residual, &d, 0.0, 1.0);
}
/* the stall: R = 0 */
static double stall_residual(double w, const void *p)
{
    const op_ctx *c = p;
    return hand_engine(&c->m->hyd.engine, w) - c->t_pump - hand_impeller(&c->m->drive.conv, w, 0);
}
/* the dyno: the turbine held at w_turb */
static double dyno_residual(double w, const void *p)
{
    const op_ctx *c = p;
    return hand_engine(&c->m->hyd.engine, w) - c->t_pump -
           hand_impeller(&c->m->drive.conv, w, c->w_turb / w);
}

/* ---------------------------------------------------------------- the coupled run */

typedef struct run {
    const bhl_model *m;
    bhl_circuit *c;
    int dir, gear;
    double pedal;
    int parking;
    double slope;       /* road gradient (rise / run), - */
    int hold_lift;      /* the lift cylinder at its end stop, spool full raise */
    int wall;           /* the vehicle pushes a wall: v = 0, the wheels may spin */
    int held;           /* the wheels held still (a stall test against a locked output) */
    double v;           /* vehicle speed, m/s */
    double w_wheel;     /* wheel speed, rad/s (= v / r without slip) */
    double x;           /* travel, m */
    double t;           /* s */
    double axle[2];     /* the last axle torques, N m */
    bhl_drive_state ds; /* the drivetrain's own (4WD wind-up) */
} run;

static int run_init(run *s, const bhl_model *m, double engine_rpm)
{
    char err[512];
    bhl_circuit_init init = {0};
    init.engine_speed = engine_rpm * BHL_RADS_PER_RPM;
    init.x_lift = 0.047;
    s->m = m;
    s->c = bhl_circuit_create(m, &init, NULL, err, sizeof err);
    if (!s->c) fprintf(stderr, "%s\n", err);
    return s->c != NULL;
}

/* one 1 ms exchange: the wheels' speed sets the turbine's; the circuit advances with the
 * converter loading the engine; the turbine's torque through the gears moves the vehicle */
static int run_step(run *s)
{
    const double h = 1e-3;
    const bhl_drivetrain *d = &s->m->drive;
    const vehicle *V = &VEH;
    bhl_circuit_input u = {0};
    u.throttle = 1.0;
    u.x_lift = 0.047;
    if (s->hold_lift) {
        u.x_lift = s->m->hyd.lift.stroke;
        u.spool_lift = s->m->hyd.spool_stroke;
    }
    /* the drivetrain's exchange around the circuit's advance, as the sim step does it */
    bhl_drive_control dc = {s->dir, s->gear, s->pedal, s->parking};
    if (bhl_drive_begin(d, s->c, &dc, s->w_wheel, s->w_wheel) != BHL_OK) return -1;
    int rc = bhl_circuit_advance(s->c, &u, &u, h);
    if (rc != BHL_OK) {
        fprintf(stderr, "%s\n", bhl_circuit_error(s->c));
        return rc;
    }
    bhl_drive_output dout;
    bhl_drive_end(d, s->c, &s->ds, &dc, s->w_wheel, s->w_wheel, h, &dout);
    s->axle[0] = dout.axle_torque[0];
    s->axle[1] = dout.axle_torque[1];
    int engaged = dout.engaged;
    double t_drive = s->axle[0] + s->axle[1];
    const double *cap = dout.brake_capacity;
    double weight = V->mass * G_ACC;
    double cth = 1.0 / sqrt(1 + s->slope * s->slope), sth = s->slope * cth;
    double f_grade = -weight * sth;
    double f_rr = V->rr * weight * cth;
    /* the brakes act on the rear wheels through the tyres: at most the rear's adhesion */
    double f_brake = fmin((cap[0] + cap[1]) / V->radius, V->mu * V->rear * weight * cth);
    /* the turbine moves with the wheels in gear: its inertia through the ratio */
    double g = bhl_drive_ratio(d, s->dir, s->gear, BHL_AXLE_REAR);
    double j_turb = engaged ? d->conv.turbine_inertia * g * g : 0.0;
    if (s->held) {
        s->t += h;
        return BHL_OK;
    }
    if (s->wall) {
        /* against a wall: the wheels spin against the rear's adhesion (Coulomb) */
        double t_trac = V->mu * V->rear * weight * V->radius;
        double j = j_turb > 0 ? j_turb : 1.0;
        double net = t_drive - (s->w_wheel > 0 ? t_trac : fmin(t_drive, t_trac));
        s->w_wheel += h * net / j;
        if (s->w_wheel < 0) s->w_wheel = 0;
        s->t += h;
        return BHL_OK;
    }
    double m_eq = V->mass + j_turb / (V->radius * V->radius);
    double f_out = t_drive / V->radius + f_grade; /* the forces that are not friction */
    if (s->v == 0 && fabs(f_out) <= f_brake + f_rr) {
        /* held by friction (brakes and rolling resistance) */
    } else {
        double dirv = s->v != 0 ? (s->v > 0 ? 1 : -1) : (f_out > 0 ? 1 : -1);
        double v1 = s->v + h * (f_out - dirv * (f_brake + f_rr)) / m_eq;
        /* friction stops the vehicle, never reverses it */
        if (s->v != 0 && (v1 > 0) != (s->v > 0)) v1 = 0;
        s->x += 0.5 * (s->v + v1) * h;
        s->v = v1;
    }
    s->w_wheel = s->v / V->radius;
    s->t += h;
    return BHL_OK;
}

static int run_for(run *s, double duration)
{
    int n = (int)lround(duration / 1e-3);
    for (int k = 0; k < n; k++) {
        int rc = run_step(s);
        if (rc != BHL_OK) return rc;
    }
    return BHL_OK;
}

/* ---------------------------------------------------------------- the tests */

/* the law at chosen points against its definition */
static void test_law(const bhl_model *m)
{
    const bhl_drivetrain *d = &m->drive;
    const bhl_converter *c = &d->conv;
    CHECK(d->present);
    double ti, tt, w = 200.0;
    /* stall: T_i = (w / K(0))^2, T_t = TR(0) T_i */
    bhl_converter_torques(c, w, 0.0, &ti, &tt);
    CHECK_REL(ti, w * w / (c->capacity[0] * c->capacity[0]), 1e-12);
    CHECK_REL(tt, c->torque_ratio[0] * ti, 1e-12);
    /* between grid points: K linear (R = 0.65 halfway 0.6 .. 0.7) */
    double k65 = 0.5 * (c->capacity[3] + c->capacity[4]);
    bhl_converter_torques(c, w, 0.65 * w, &ti, &tt);
    CHECK_REL(ti, w * w / (k65 * k65), 1e-12);
    /* no torque without slip, continuous through R = 1, reversed beyond (overrun) */
    bhl_converter_torques(c, w, w, &ti, &tt);
    CHECK(ti == 0 && tt == 0);
    double t_lo, t_hi, x;
    bhl_converter_torques(c, w, 0.999 * w, &t_lo, &x);
    bhl_converter_torques(c, w, 1.001 * w, &t_hi, &x);
    CHECK(t_lo > 0 && t_hi < 0);
    CHECK_REL(-t_hi, t_lo, 1e-9);
    CHECK_REL(x, t_hi, 1e-12); /* overrun: a coupling, TR = 1 */
    /* half-way through the taper: half the last point's torque */
    double rl = c->speed_ratio[c->n - 1], kl = c->capacity[c->n - 1];
    bhl_converter_torques(c, w, 0.5 * (1 + rl) * w, &ti, &tt);
    CHECK_REL(ti, 0.5 * w * w / (kl * kl), 1e-9);
    /* ratios: reverse negative, neutral zero, the rear's through gear 1 */
    CHECK_REL(bhl_drive_ratio(d, 1, 1, BHL_AXLE_REAR), d->forward[0] * d->axle[1].ratio, 1e-15);
    CHECK_REL(bhl_drive_ratio(d, -1, 2, BHL_AXLE_REAR), -d->reverse[1] * d->axle[1].ratio, 1e-15);
    CHECK(bhl_drive_ratio(d, 0, 1, BHL_AXLE_REAR) == 0);
    CHECK(bhl_drive_ratio(d, 1, 0, BHL_AXLE_REAR) == 0);
    CHECK(bhl_drive_ratio(d, 1, d->n_gears + 1, BHL_AXLE_REAR) == 0);
    /* the axle torque: driving loses eta, overrun gains 1 / eta */
    double ax[2], eta = d->gear_efficiency * d->axle[1].efficiency,
                  g1 = d->forward[0] * d->axle[1].ratio;
    bhl_drive_axle_torques(d, 1, 1, 100.0, 150.0, 0.0, 1.0, ax);
    CHECK_REL(ax[1], 100.0 * g1 * eta, 1e-12);
    CHECK(ax[0] == 0);
    bhl_drive_axle_torques(d, 1, 1, -100.0, 150.0, 0.0, 1.0, ax);
    CHECK_REL(ax[1], -100.0 * g1 / eta, 1e-12);
    bhl_drive_axle_torques(d, -1, 1, 100.0, 150.0, 0.0, 1.0, ax);
    CHECK_REL(ax[1], -100.0 * g1 * eta, 1e-12);
    /* brakes: pedal x capacity, parking on the rear, the pedal saturated */
    double cap[2];
    bhl_drive_brake_capacity(d, 0.5, 0, cap);
    CHECK_REL(cap[1], 0.5 * d->axle[1].service_brake, 1e-15);
    CHECK(cap[0] == 0.5 * d->axle[0].service_brake);
    bhl_drive_brake_capacity(d, 2.0, 1, cap);
    CHECK_REL(cap[1], d->axle[1].service_brake + d->parking_brake, 1e-15);
    bhl_drive_brake_capacity(d, NAN, 0, cap);
    CHECK(cap[1] == 0);
    /* 4WD wind-up: no torque with the wheels at the same ground speed and no twist; the
     * spring and damper otherwise; nothing with one axle driven */
    bhl_drivetrain d4 = *d;
    d4.axle[0].driven = 1;
    double wr = 10.0, wf = wr * d4.axle[1].ratio / d4.axle[0].ratio;
    CHECK_NEAR(bhl_drive_windup_torque(&d4, 0.0, wf, wr), 0.0, 1e-9);
    CHECK_REL(bhl_drive_windup_torque(&d4, 0.01, wf, wr), 0.01 * d4.windup_stiffness, 1e-9);
    CHECK_REL(bhl_drive_windup_rate(&d4, wf - 1.0, wr), 1.0, 1e-9);
    CHECK(bhl_drive_windup_torque(d, 0.01, wf, wr) == 0);
    /* the turbine's inertia at the wheels: J_t g^2 in gear, nothing in neutral */
    CHECK_REL(bhl_drive_turbine_inertia_at_wheels(d, 1, 1, BHL_AXLE_REAR),
              d->conv.turbine_inertia * g1 * g1, 1e-12);
    CHECK(bhl_drive_turbine_inertia_at_wheels(d, 0, 1, BHL_AXLE_REAR) == 0);
}

/* the stall: the wheels held still in 1st gear (the rear brakes alone could not: the
 * converter's rimpull exceeds the rear tyres' adhesion, see below), full throttle, valve in
 * neutral */
static double test_stall(const bhl_model *m)
{
    run s = {0};
    CHECK(run_init(&s, m, 870.0));
    s.dir = 1;
    s.gear = 1;
    s.held = 1;
    CHECK(run_for(&s, 6.0) == BHL_OK);
    const bhl_circuit_output *o = bhl_circuit_out(s.c);
    double rpm = 30.0 / M_PI;
    /* by hand: the engine curve meets the converter's (w / K(0))^2, with and without the
     * open-centre pump's torque */
    op_ctx c = {.m = m, .t_pump = o->pump_torque};
    double w_hand = bisect(stall_residual, &c, m->hyd.engine.low_idle, 2300 * BHL_RADS_PER_RPM);
    op_ctx c0 = {.m = m, .t_pump = 0};
    double w_pure = bisect(stall_residual, &c0, m->hyd.engine.low_idle, 2300 * BHL_RADS_PER_RPM);
    double ti = hand_impeller(&m->drive.conv, o->engine_speed, 0);
    /* the library's stall point (pump unloaded) is the converter-alone one by hand */
    double w_lib, t_lib;
    CHECK(bhl_drive_stall_point(m, &w_lib, &t_lib) == BHL_OK);
    CHECK_NEAR(w_lib * rpm, w_pure * rpm, 1e-6);
    CHECK_REL(t_lib, hand_impeller(&m->drive.conv, w_pure, 0), 1e-9);
    printf("stall: engine %.2f rpm (by hand %.2f rpm with the pump's %.2f N m; %.2f rpm "
           "converter alone); impeller %.2f N m (by hand %.2f), turbine %.2f N m\n",
           o->engine_speed * rpm, w_hand * rpm, o->pump_torque, w_pure * rpm, o->impeller_torque,
           ti, o->turbine_torque);
    CHECK_NEAR(o->engine_speed * rpm, w_hand * rpm, 1.0);
    CHECK_REL(o->impeller_torque, ti, 1e-3);
    CHECK_REL(o->turbine_torque, m->drive.conv.torque_ratio[0] * ti, 1e-3);
    /* the rimpull the converter can give at stall (1st gear): by hand */
    const bhl_drivetrain *d = &m->drive;
    double g1 = d->forward[0] * d->axle[1].ratio, eta = d->gear_efficiency * d->axle[1].efficiency;
    double rim_hand = d->conv.torque_ratio[0] * ti * g1 * eta / VEH.radius;
    double rim = (s.axle[0] + s.axle[1]) / VEH.radius;
    double traction = VEH.mu * VEH.rear * VEH.mass * G_ACC;
    printf("rimpull at stall, 1st gear: %.2f kN (by hand %.2f kN); rear-axle traction limit "
           "%.2f kN: %s-limited\n",
           rim / 1e3, rim_hand / 1e3, traction / 1e3, rim > traction ? "traction" : "converter");
    CHECK_REL(rim, rim_hand, 2e-3);
    bhl_circuit_destroy(s.c);
    return rim;
}

/* traction-limited: against a wall the converter spins the wheels up until its torque through
 * the gears falls to what the tyres can carry */
static void test_traction_limited(const bhl_model *m)
{
    run s = {0};
    CHECK(run_init(&s, m, 1900.0));
    s.dir = 1;
    s.gear = 1;
    s.wall = 1;
    CHECK(run_for(&s, 8.0) == BHL_OK);
    const bhl_circuit_output *o = bhl_circuit_out(s.c);
    const bhl_drivetrain *d = &m->drive;
    double g1 = d->forward[0] * d->axle[1].ratio, eta = d->gear_efficiency * d->axle[1].efficiency;
    double t_trac = VEH.mu * VEH.rear * VEH.mass * G_ACC * VEH.radius;
    op_ctx c = {.m = m, .t_pump = o->pump_torque, .t_wheel = t_trac, .g = g1, .eta = eta};
    double w, r;
    hand_point(&c, &w, &r);
    double ww_hand = r * w / g1;
    double rpm = 30.0 / M_PI;
    printf("wheel spin against a wall, 1st gear: wheels %.4f rad/s (by hand %.4f), engine "
           "%.2f rpm (by hand %.2f), R %.4f (by hand %.4f), axle %.0f N m = traction %.0f N m\n",
           s.w_wheel, ww_hand, o->engine_speed * rpm, w * rpm, o->turbine_speed / o->engine_speed,
           r, s.axle[1], t_trac);
    CHECK(s.w_wheel > 0);
    CHECK_REL(s.w_wheel, ww_hand, 5e-3);
    CHECK_NEAR(o->engine_speed * rpm, w * rpm, 1.0);
    CHECK_REL(s.axle[1], t_trac, 2e-3);
    bhl_circuit_destroy(s.c);
}

/* top speed in each gear on the level: engine curve = converter + pump; turbine torque
 * through the ratios = rolling resistance */
static void test_top_speeds(const bhl_model *m)
{
    const bhl_drivetrain *d = &m->drive;
    double rpm = 30.0 / M_PI, kmh = 3.6;
    double t_road = VEH.rr * VEH.mass * G_ACC * VEH.radius;
    double w_hi = m->hyd.engine.curve_speed[m->hyd.engine.n_curve - 1];
    for (int gear = 1; gear <= d->n_gears; gear++) {
        double g = d->forward[gear - 1] * d->axle[1].ratio;
        double eta = d->gear_efficiency * d->axle[1].efficiency;
        /* start near the speed without slip at high idle and let it settle */
        run s = {0};
        CHECK(run_init(&s, m, 2200.0));
        s.dir = 1;
        s.gear = gear;
        s.v = 0.9 * w_hi / g * VEH.radius;
        s.w_wheel = s.v / VEH.radius;
        CHECK(run_for(&s, 40.0) == BHL_OK);
        double v0 = s.v;
        CHECK(run_for(&s, 1.0) == BHL_OK);
        const bhl_circuit_output *o = bhl_circuit_out(s.c);
        op_ctx c = {.m = m, .t_pump = o->pump_torque, .t_wheel = t_road, .g = g, .eta = eta};
        double w, r;
        hand_point(&c, &w, &r);
        double v_hand = r * w / g * VEH.radius;
        double v_lock = 2200 * BHL_RADS_PER_RPM / g * VEH.radius;
        printf("top speed, gear %d: %.3f km/h (by hand %.3f; engine %.1f rpm, by hand %.1f; "
               "R %.4f); without slip at 2200 rpm %.2f km/h; still changing %.2g km/h/s\n",
               gear, s.v * kmh, v_hand * kmh, o->engine_speed * rpm, w * rpm, r, v_lock * kmh,
               (s.v - v0) * kmh);
        CHECK_REL(s.v, v_hand, 2e-3);
        CHECK_NEAR(o->engine_speed * rpm, w * rpm, 1.0);
        bhl_circuit_destroy(s.c);
    }
}

/* driving and lifting at once: the turbine held at a travel speed (a dyno: the machine at
 * 5 km/h in 2nd on a grade that holds it there), the lift cylinder held at its end with the
 * lever full (the pump's flow over the relief): the engine droops to where its curve meets the
 * converter's and the pump's torques */
static void test_droop(const bhl_model *m)
{
    const bhl_drivetrain *d = &m->drive;
    double rpm = 30.0 / M_PI;
    double w_wheel = 5.0 / 3.6 / VEH.radius;
    double w_turb = d->forward[1] * d->axle[1].ratio * w_wheel;
    double speed[3], flow[3], tp[3], ti[3];
    for (int k = 0; k < 3; k++) {
        /* 0: drive only, 1: lift only, 2: both */
        run s = {0};
        CHECK(run_init(&s, m, 2200.0));
        s.dir = k == 1 ? 0 : 1;
        s.gear = 2;
        s.hold_lift = k >= 1;
        bhl_circuit_input u = {0};
        u.throttle = 1.0;
        u.x_lift = k >= 1 ? m->hyd.lift.stroke : 0.047;
        u.spool_lift = k >= 1 ? m->hyd.spool_stroke : 0.0;
        for (int i = 0; i < 8000; i++) {
            CHECK(bhl_circuit_set_drive(s.c, k != 1, w_turb, w_turb) == BHL_OK);
            if (bhl_circuit_advance(s.c, &u, &u, 1e-3) != BHL_OK) {
                CHECK(0);
                break;
            }
        }
        const bhl_circuit_output *o = bhl_circuit_out(s.c);
        speed[k] = o->engine_speed;
        flow[k] = o->pump_flow;
        tp[k] = o->pump_torque;
        ti[k] = o->impeller_torque;
        /* the balance at that speed, by hand: the engine's curve against the pump's torque and
         * the converter's from the tables at R = w_turb / w */
        double t_conv =
            k != 1 ? hand_impeller(&d->conv, o->engine_speed, w_turb / o->engine_speed) : 0;
        double t_eng = hand_engine(&m->hyd.engine, o->engine_speed);
        op_ctx c = {.m = m, .t_pump = o->pump_torque, .w_turb = k != 1 ? w_turb : 0};
        double w_hand =
            k != 1 ? bisect(dyno_residual, &c, m->hyd.engine.low_idle, 2300 * BHL_RADS_PER_RPM)
                   : o->engine_speed;
        printf("%s: engine %.2f rpm (by hand %.2f), engine %.2f N m = pump %.2f + converter "
               "%.2f N m (residual %.3f), pump flow %.1f l/min\n",
               k == 0   ? "driving (2nd, 5 km/h)"
               : k == 1 ? "lifting into the relief"
                        : "both",
               o->engine_speed * rpm, w_hand * rpm, t_eng, o->pump_torque, t_conv,
               t_eng - o->pump_torque - t_conv, o->pump_flow * 60000);
        CHECK_NEAR(t_eng - o->pump_torque - t_conv, 0.0, 0.5);
        CHECK_NEAR(o->engine_speed * rpm, w_hand * rpm, 1.0);
        if (k != 1) CHECK_REL(o->impeller_torque, t_conv, 1e-3);
        bhl_circuit_destroy(s.c);
    }
    /* together the engine droops below either alone, and the pump's flow with it */
    CHECK(speed[2] < speed[0] - 10 * BHL_RADS_PER_RPM);
    CHECK(speed[2] < speed[1] - 10 * BHL_RADS_PER_RPM);
    CHECK(flow[2] < flow[1]);
    (void)tp;
    (void)ti;
}

/* braking from 30 km/h in neutral, full pedal: distance against the kinetic energy and the
 * friction forces (brakes at most the rear's adhesion, rolling resistance); ISO 3450's service
 * brake limit for machines up to 32 t (recalled, research §A8) */
static void test_braking(const bhl_model *m)
{
    run s = {0};
    CHECK(run_init(&s, m, 870.0));
    double v0 = 30.0 / 3.6;
    s.v = v0;
    s.w_wheel = v0 / VEH.radius;
    s.pedal = 1.0;
    double t_stop = -1;
    for (int k = 0; k < 10000 && t_stop < 0; k++) {
        CHECK(run_step(&s) == BHL_OK);
        if (s.v == 0) t_stop = s.t;
    }
    double cap[2];
    bhl_drive_brake_capacity(&m->drive, 1.0, 0, cap);
    double weight = VEH.mass * G_ACC;
    double f = fmin((cap[0] + cap[1]) / VEH.radius, VEH.mu * VEH.rear * weight) + VEH.rr * weight;
    double s_hand = 0.5 * VEH.mass * v0 * v0 / f; /* kinetic energy = friction work */
    double v_kmh = 30.0;
    double s_iso = 0.15 * v_kmh + v_kmh * v_kmh / 130.0;
    /* the limit counts from the brake control's actuation: its 0.15 v term is the time the
     * system takes to respond (here none: full capacity at once), v^2/130 the braking itself
     * (a mean 5.0 m/s^2) */
    printf("braking from 30 km/h: %.3f m in %.3f s (energy / friction: %.3f m, mean %.2f m/s^2); "
           "ISO 3450 limit %.2f m = 0.15 v response allowance %.2f m + %.2f m braking at 5.0 "
           "m/s^2: a response time up to %.2f s would still pass\n",
           s.x, t_stop, s_hand, f / VEH.mass, s_iso, 0.15 * v_kmh, s_iso - 0.15 * v_kmh,
           (s_iso - s.x) / v0);
    CHECK(t_stop > 0);
    CHECK_REL(s.x, s_hand, 2e-3);
    CHECK(s.x < s_iso);
    bhl_circuit_destroy(s.c);

    /* the parking brake holds the machine on 20 % (ISO 3450, recalled), in neutral */
    run p = {0};
    CHECK(run_init(&p, m, 870.0));
    p.parking = 1;
    p.slope = 0.2;
    CHECK(run_for(&p, 2.0) == BHL_OK);
    printf("parking brake on 20 %%: moved %.6f m (capacity %.1f kN m, slope needs %.1f kN m)\n",
           p.x, m->drive.parking_brake / 1e3, weight * 0.2 / sqrt(1.04) * VEH.radius / 1e3);
    CHECK(p.x == 0);
    bhl_circuit_destroy(p.c);
    /* and without it the machine rolls away */
    run q = {0};
    CHECK(run_init(&q, m, 870.0));
    q.slope = 0.2;
    CHECK(run_for(&q, 2.0) == BHL_OK);
    CHECK(q.x < -1.0);
    bhl_circuit_destroy(q.c);
}

int main(void)
{
    bhl_model *m = load();
    test_law(m);
    test_stall(m);
    test_traction_limited(m);
    test_top_speeds(m);
    test_droop(m);
    test_braking(m);
    bhl_model_free(m);
    return CHECK_DONE();
}
