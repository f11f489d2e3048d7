/* engine.c: diesel engine torque and its governor (thesis §2.1) */
#include "bhl/hydraulics.h"
#include "common/bhl_assert.h"

#include <math.h>

double bhl_engine_full_torque(const bhl_engine *e, double speed)
{
    BHL_ASSERT(e);
    /* lookup table, linear interpolation inside and extrapolation outside (§2.1) */
    int n = e->n_curve, i = 1;
    while (i < n - 1 && speed > e->curve_speed[i]) i++;
    double s0 = e->curve_speed[i - 1], s1 = e->curve_speed[i];
    double t0 = e->curve_torque[i - 1], t1 = e->curve_torque[i];
    return t0 + (t1 - t0) * (speed - s0) / (s1 - s0);
}

double bhl_engine_droop(const bhl_engine *e)
{
    BHL_ASSERT(e);
    /* the curve's last segment is the governor's run-out at full throttle (torque to zero at
     * high idle, §2.1): its slope is the governor's droop, N m per rad/s */
    int n = e->n_curve;
    return (e->curve_torque[n - 2] - e->curve_torque[n - 1]) /
           (e->curve_speed[n - 1] - e->curve_speed[n - 2]);
}

double bhl_engine_set_speed(const bhl_engine *e, double throttle)
{
    BHL_ASSERT(e);
    /* the throttle lever sets the governed (no-load) speed, low idle to high idle */
    double hi = e->curve_speed[e->n_curve - 1];
    if (!(throttle > 0)) return e->low_idle;
    if (throttle >= 1) return hi;
    return e->low_idle + throttle * (hi - e->low_idle);
}

double bhl_engine_torque(const bhl_engine *e, double speed, double throttle)
{
    BHL_ASSERT(e);
    if (!(throttle > 0)) throttle = 0;
    if (throttle > 1) throttle = 1;
    /* eq. 2.1 as the thesis wrote it: torque linear in the throttle */
    if (e->governor == BHL_GOV_THROTTLE_SCALING) return throttle * bhl_engine_full_torque(e, speed);
    /* all-speed governor: the droop line through the set speed, limited by the full-load
     * curve (which at full throttle is the curve itself, run-out included) and, with the fuel
     * cut, by the engine's own friction */
    double t = bhl_engine_full_torque(e, speed);
    if (throttle < 1) {
        double droop = bhl_engine_droop(e) * (bhl_engine_set_speed(e, throttle) - speed);
        if (droop < t) t = droop;
    }
    return t > -e->motoring_torque ? t : -e->motoring_torque;
}
