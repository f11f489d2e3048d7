/* model_operator.c: the "operator" block of a machine description: how the operator station's
 * levers map to spool displacements and throttle (see docs/training.md, "the operator block").
 *
 *   "operator": {
 *     "lift_lever":   {"dead_band": [..], "exponent": [..], "spool_at_edge_mm": [..],
 *                      "spool_at_full_mm": [..]},
 *     "bucket_lever": {...},
 *     "throttle_lever": {"throttle_at_idle": [..], "throttle_at_full": [..]}
 *   }
 */
#include "sim/model_load.h"

#include "bhl/units.h"

#include <math.h>

/* largest dead band a lever may have (half its travel would leave no working range), - */
#define MAX_DEAD_BAND 0.5
/* largest progression exponent (beyond it the first part of the range does nothing), - */
#define MAX_EXPONENT 5.0

/* one lever's curve; the spool limits are checked against the valve's spool stroke */
static void load_lever(bhl_jobj *parent, const char *key, const bhl_model *m, bhl_lever_def *l)
{
    bhl_jobj o;
    if (bhl_jobj_object(parent, key, &o)) return;
    bhl_range band = {0.0, MAX_DEAD_BAND, 0, 1};
    bhl_jobj_pnum(&o, "dead_band", 1.0, band, &l->dead_band);
    bhl_jobj_pnum(&o, "exponent", 1.0, BHL_RANGE(1.0, MAX_EXPONENT), &l->exponent);
    bhl_jobj_pnum(&o, "spool_at_edge_mm", BHL_M_PER_MM, BHL_NONNEG(100), &l->spool_edge);
    bhl_jobj_pnum(&o, "spool_at_full_mm", BHL_M_PER_MM, BHL_POSITIVE(100), &l->spool_full);
    if (!bhl_jreader_failed(o.r) && l->spool_edge >= l->spool_full)
        bhl_jobj_fail(&o, "spool_at_edge_mm", "must be smaller than spool_at_full_mm");
    /* the valve saturates the spool at its stroke: a lever beyond it would have a dead end */
    if (!bhl_jreader_failed(o.r) && m->hyd.spool_stroke > 0 &&
        l->spool_full > m->hyd.spool_stroke * (1.0 + 1e-12))
        bhl_jobj_fail(&o, "spool_at_full_mm",
                      "must not exceed hydraulics.valve.spool_stroke_mm (%g mm, is %g mm)",
                      m->hyd.spool_stroke / BHL_M_PER_MM, l->spool_full / BHL_M_PER_MM);
    bhl_jobj_end(&o);
}

/* the throttle lever: throttle at its two stops */
static void load_throttle(bhl_jobj *parent, const char *key, bhl_operator_def *op)
{
    bhl_jobj o;
    if (bhl_jobj_object(parent, key, &o)) return;
    bhl_jobj_pnum(&o, "throttle_at_idle", 1.0, BHL_RANGE(0, 1), &op->throttle_idle);
    bhl_jobj_pnum(&o, "throttle_at_full", 1.0, BHL_RANGE(0, 1), &op->throttle_full);
    if (!bhl_jreader_failed(o.r) && !(op->throttle_full > op->throttle_idle))
        bhl_jobj_fail(&o, "throttle_at_full", "must be greater than throttle_at_idle");
    bhl_jobj_end(&o);
}

void bhl_model_load_operator(bhl_jobj *o, bhl_model *m)
{
    m->op.present = 1;
    load_lever(o, "lift_lever", m, &m->op.lift);
    load_lever(o, "bucket_lever", m, &m->op.bucket);
    load_throttle(o, "throttle_lever", &m->op);
    bhl_jobj_end(o);
}
