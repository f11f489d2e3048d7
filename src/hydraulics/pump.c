/* pump.c: fixed-displacement gear pump with laminar leakage (thesis §2.2) */
#include "bhl/hydraulics.h"
#include "common/bhl_assert.h"

double bhl_pump_leak_coefficient(const bhl_pump *p, const bhl_fluid *f)
{
    BHL_ASSERT(p && f);
    /* eq. 2.6: k_HP = D w_nom (1 - eta_V) nu_nom rho / p_nom;  eq. 2.5: k_leak = k_HP / (nu rho) */
    double k_hp = p->displacement * p->speed_nom * (1.0 - p->eff_vol_nom) * p->viscosity_nom *
                  f->density / p->pressure_nom;
    return k_hp / (f->viscosity * f->density);
}

double bhl_pump_flow(const bhl_pump *p, double speed, double dp)
{
    BHL_ASSERT(p);
    /* eq. 2.3: q = D w - k_leak dp */
    return p->displacement * speed - p->k_leak * dp;
}

double bhl_pump_torque(const bhl_pump *p, double dp)
{
    BHL_ASSERT(p);
    /* eq. 2.4: T = D dp / eta_mech, with eta_mech = eta_total / eta_V (2.8) */
    return p->displacement * dp / p->eff_mech;
}
