/* model_drive.c: the "drivetrain" block of a machine description (optional: a machine without
 * it has no drivetrain): torque converter, powershuttle, axles, brakes (see
 * docs/machine-format.md, "the drivetrain block").
 *
 *   "drivetrain": {
 *     "converter": {"speed_ratio": [..], "capacity_factor_rad_s_per_sqrt_Nm": [..],
 *                   "torque_ratio": [..], "impeller_inertia_kg_m2": [..],
 *                   "turbine_inertia_kg_m2": [..]},
 *     "gearbox":   {"forward_ratios": [..], "reverse_ratios": [..], "efficiency": [..]},
 *     "front_axle": {"driven": [..], "ratio": [..], "efficiency": [..],
 *                    "service_brake_kNm": [..]},
 *     "rear_axle":  {...},
 *     "parking_brake_kNm": [..],
 *     "windup_stiffness_kNm_per_rad": [..], "windup_damping_Nm_s_per_rad": [..]
 *   }
 */
#include "sim/model_load.h"

#include <math.h>

/* largest capacity factor a table may hold, (rad/s)/sqrt(N m): beyond it a converter absorbs
 * less than 1 N m at 10 000 rpm, which is no converter */
#define MAX_CAPACITY 1000.0
/* largest torque ratio (multi-stage converters reach 5) and overall gear ratio, - */
#define MAX_TORQUE_RATIO 10.0
#define MAX_RATIO        1000.0

static void load_converter(bhl_jobj *parent, const char *key, const bhl_model *m, bhl_converter *c)
{
    bhl_jobj o;
    if (bhl_jobj_object(parent, key, &o)) return;
    int nr = 0, nk = 0, nt = 0;
    bhl_jobj_pvec(&o, "speed_ratio", 1.0, BHL_RANGE(0, 1), 2, BHL_MAX_CURVE, c->speed_ratio, &nr);
    bhl_jobj_pvec(&o, "capacity_factor_rad_s_per_sqrt_Nm", 1.0, BHL_POSITIVE(MAX_CAPACITY), 2,
                  BHL_MAX_CURVE, c->capacity, &nk);
    bhl_jobj_pvec(&o, "torque_ratio", 1.0, BHL_POSITIVE(MAX_TORQUE_RATIO), 2, BHL_MAX_CURVE,
                  c->torque_ratio, &nt);
    if (!bhl_jreader_failed(o.r) && nk != nr)
        bhl_jobj_fail(&o, "capacity_factor_rad_s_per_sqrt_Nm",
                      "must have as many entries as speed_ratio (%d, has %d)", nr, nk);
    if (!bhl_jreader_failed(o.r) && nt != nr)
        bhl_jobj_fail(&o, "torque_ratio", "must have as many entries as speed_ratio (%d, has %d)",
                      nr, nt);
    if (!bhl_jreader_failed(o.r) && c->speed_ratio[0] != 0.0)
        bhl_jobj_fail(&o, "speed_ratio", "must start at 0 (stall; is %g)", c->speed_ratio[0]);
    for (int i = 1; i < nr && !bhl_jreader_failed(o.r); i++)
        if (!(c->speed_ratio[i] > c->speed_ratio[i - 1]))
            bhl_jobj_fail(&o, "speed_ratio", "must be strictly increasing (entry %d)", i);
    /* the torque falls to zero between the last point and R = 1 (no torque without slip) */
    if (!bhl_jreader_failed(o.r) && !(c->speed_ratio[nr - 1] < 1.0))
        bhl_jobj_fail(&o, "speed_ratio",
                      "must end below 1 (the impeller torque falls to zero from the last point "
                      "to R = 1)");
    c->n = nr;
    bhl_jobj_pnum(&o, "impeller_inertia_kg_m2", 1.0, BHL_POSITIVE(100), &c->impeller_inertia);
    bhl_jobj_pnum(&o, "turbine_inertia_kg_m2", 1.0, BHL_POSITIVE(100), &c->turbine_inertia);
    /* both parts are inside the engine's fitted inertia (in neutral the turbine runs with the
     * impeller): in gear the turbine leaves it for the wheels' side */
    if (!bhl_jreader_failed(o.r) &&
        !(c->impeller_inertia + c->turbine_inertia < m->hyd.engine.inertia))
        bhl_jobj_fail(&o, "turbine_inertia_kg_m2",
                      "impeller and turbine together must be less than "
                      "hydraulics.engine.inertia_kg_m2 (%g), which includes them",
                      m->hyd.engine.inertia);
    bhl_jobj_end(&o);
}

static void load_gearbox(bhl_jobj *parent, const char *key, bhl_drivetrain *d)
{
    bhl_jobj o;
    if (bhl_jobj_object(parent, key, &o)) return;
    int nf = 0, nr = 0;
    bhl_jobj_pvec(&o, "forward_ratios", 1.0, BHL_POSITIVE(MAX_RATIO), 1, BHL_MAX_GEARS, d->forward,
                  &nf);
    bhl_jobj_pvec(&o, "reverse_ratios", 1.0, BHL_POSITIVE(MAX_RATIO), 1, BHL_MAX_GEARS, d->reverse,
                  &nr);
    if (!bhl_jreader_failed(o.r) && nr != nf)
        bhl_jobj_fail(&o, "reverse_ratios",
                      "must have one per forward gear (%d, has %d): the shuttle reverses each", nf,
                      nr);
    for (int i = 1; i < nf && !bhl_jreader_failed(o.r); i++)
        if (!(d->forward[i] < d->forward[i - 1]))
            bhl_jobj_fail(&o, "forward_ratios", "must fall from gear to gear (entry %d)", i);
    d->n_gears = nf;
    bhl_jobj_pnum(&o, "efficiency", 1.0, BHL_RANGE(0.5, 1), &d->gear_efficiency);
    bhl_jobj_end(&o);
}

static void load_axle(bhl_jobj *parent, const char *key, bhl_drive_axle_def *a)
{
    bhl_jobj o;
    if (bhl_jobj_object(parent, key, &o)) return;
    bhl_jobj_pbool(&o, "driven", &a->driven);
    bhl_jobj_pnum(&o, "ratio", 1.0, BHL_POSITIVE(MAX_RATIO), &a->ratio);
    bhl_jobj_pnum(&o, "efficiency", 1.0, BHL_RANGE(0.5, 1), &a->efficiency);
    bhl_jobj_pnum(&o, "service_brake_kNm", 1e3, BHL_NONNEG(1000), &a->service_brake);
    bhl_jobj_end(&o);
}

void bhl_model_load_drivetrain(bhl_jobj *o, bhl_model *m)
{
    bhl_drivetrain *d = &m->drive;
    d->present = 1;
    load_converter(o, "converter", m, &d->conv);
    load_gearbox(o, "gearbox", d);
    load_axle(o, "front_axle", &d->axle[BHL_AXLE_FRONT]);
    load_axle(o, "rear_axle", &d->axle[BHL_AXLE_REAR]);
    if (!bhl_jreader_failed(o->r) && !d->axle[0].driven && !d->axle[1].driven)
        bhl_jobj_fail(o, "rear_axle", "driven: at least one axle must be driven");
    bhl_jobj_pnum(o, "parking_brake_kNm", 1e3, BHL_NONNEG(1000), &d->parking_brake);
    bhl_jobj_pnum(o, "windup_stiffness_kNm_per_rad", 1e3, BHL_POSITIVE(1e6), &d->windup_stiffness);
    bhl_jobj_pnum(o, "windup_damping_Nm_s_per_rad", 1.0, BHL_NONNEG(1e7), &d->windup_damping);
    bhl_jobj_end(o);
}
