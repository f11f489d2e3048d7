/* steady.c: steady operating points of the circuit from its algebraic laws */
#include "bhl/hydraulics.h"
#include "common/bhl_assert.h"

#include <math.h>

/* engine speed at which full-throttle torque equals the load, on the governor's falling branch
 * (the engine runs there whenever it is not lugging below its peak) */
static double governed_speed(const bhl_engine *e, double load)
{
    int n = e->n_curve, peak = 0;
    for (int i = 1; i < n; i++)
        if (e->curve_torque[i] > e->curve_torque[peak]) peak = i;
    double lo = e->curve_speed[peak], hi = e->curve_speed[n - 1] * 1.2;
    if (bhl_engine_full_torque(e, lo) <= load) return lo; /* lugged: it would stall instead */
    for (int i = 0; i < 200; i++) {
        double mid = 0.5 * (lo + hi);
        if (bhl_engine_full_torque(e, mid) > load)
            lo = mid;
        else
            hi = mid;
    }
    return 0.5 * (lo + hi);
}

/* pump delivery minus relief flow at a given valve-inlet pressure */
static double residual(const bhl_model *m, double p_in, bhl_relief_point *rp)
{
    const bhl_hydraulics *h = &m->hyd;
    double pt = h->tank_pressure;
    double q = bhl_pvalve_flow(&h->main_relief, &h->orifice, &h->fluid, p_in - pt);
    /* the same flow through the pump hose (both halves) raises the pump pressure */
    double p_pump = p_in + bhl_tube_dp(&h->pump_line, &h->fluid, h->pump_line.length, q);
    double torque = bhl_pump_torque(&h->pump, p_pump - pt);
    double w = governed_speed(&h->engine, torque);
    rp->p_inlet = p_in;
    rp->p_pump = p_pump;
    rp->speed = w;
    rp->torque = torque;
    rp->flow = q;
    return bhl_pump_flow(&h->pump, w, p_pump - pt) - q;
}

int bhl_relief_operating_point(const bhl_model *m, bhl_relief_point *rp)
{
    BHL_ASSERT(m && rp);
    /* the residual falls with pressure: bisection between cracking and twice the full-open
     * pressure */
    const bhl_pvalve *v = &m->hyd.main_relief;
    double pt = m->hyd.tank_pressure;
    double lo = pt + v->p_crack, hi = pt + 2.0 * v->p_max;
    if (residual(m, lo, rp) <= 0 || residual(m, hi, rp) >= 0) return BHL_EINVAL;
    for (int i = 0; i < 200 && hi - lo > 1e-6; i++) {
        double mid = 0.5 * (lo + hi);
        if (residual(m, mid, rp) > 0)
            lo = mid;
        else
            hi = mid;
    }
    residual(m, 0.5 * (lo + hi), rp);
    return BHL_OK;
}
