/* engine.c: diesel engine torque (thesis §2.1) */
#include "bhl/hydraulics.h"

double bhl_engine_full_torque(const bhl_engine *e, double speed)
{
    /* lookup table, linear interpolation inside and extrapolation outside (§2.1) */
    int n = e->n_curve, i = 1;
    while (i < n - 1 && speed > e->curve_speed[i]) i++;
    double s0 = e->curve_speed[i - 1], s1 = e->curve_speed[i];
    double t0 = e->curve_torque[i - 1], t1 = e->curve_torque[i];
    return t0 + (t1 - t0) * (speed - s0) / (s1 - s0);
}

double bhl_engine_torque(const bhl_engine *e, double speed, double throttle)
{
    /* eq. 2.1: torque linear in the throttle, saturated to [0, 1] */
    if (!(throttle > 0)) throttle = 0;
    if (throttle > 1) throttle = 1;
    return throttle * bhl_engine_full_torque(e, speed);
}
