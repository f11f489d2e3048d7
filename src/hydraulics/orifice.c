/* orifice.c: orifices, spool passages, relief and check valves (thesis §2.3, §2.5) */
#include "bhl/hydraulics.h"
#include "common/bhl_assert.h"

#include <math.h>

double bhl_orifice_pcrit(const bhl_orifice_law *o, const bhl_fluid *f, double area)
{
    BHL_ASSERT(o && f);
    /* eq. 2.17: hydraulic diameter D_H = sqrt(4A/pi); Re = q D_H / (A nu) reaches Re_cr on the
     * turbulent law at dp_cr = rho/2 (Re_cr nu / (C_D D_H))^2 */
    double dh = sqrt(4.0 * area / M_PI);
    double w = o->re_crit * f->viscosity / (o->cd * dh);
    return 0.5 * f->density * w * w;
}

double bhl_orifice_flow(const bhl_orifice_law *o, const bhl_fluid *f, double area, double dp)
{
    BHL_ASSERT(o && f);
    /* smooth law through dp = 0: laminar (2.16) for |dp| << p_cr, turbulent (2.15) beyond */
    double pcr = bhl_orifice_pcrit(o, f, area);
    return o->cd * area * sqrt(2.0 / f->density) * dp / sqrt(sqrt(dp * dp + pcr * pcr));
}

double bhl_orifice_flow_sharp(const bhl_orifice_law *o, const bhl_fluid *f, double area, double dp)
{
    BHL_ASSERT(o && f);
    double dh = sqrt(4.0 * area / M_PI);
    /* eq. 2.15, turbulent branch, and its Reynolds number (2.13) */
    double qt = o->cd * area * sqrt(2.0 * fabs(dp) / f->density);
    double re = qt * dh / (area * f->viscosity);
    if (re >= o->re_crit) return dp >= 0 ? qt : -qt;
    /* eq. 2.16, laminar branch: C_DL = (C_D / sqrt(Re_cr))^2 */
    double cdl = o->cd * o->cd / o->re_crit;
    return 2.0 * cdl * area * dh / (f->viscosity * f->density) * dp;
}

/* eq. 2.18: area linear in the opening h up to its full value */
static double linear_area(double h, double h_max, double a_max)
{
    if (h <= 0) return 0.0;
    if (h >= h_max) return a_max;
    return a_max * h / h_max;
}

double bhl_passage_area(const bhl_passage *p, double x)
{
    BHL_ASSERT(p);
    /* opening h = x0 + or * x; the land's area and its notches' (each linear, eq. 2.18) */
    double a = p->a_leak + linear_area(p->x0 + p->dir * x, p->h_max, p->a_max);
    if (p->n_amax > 0) a += linear_area(p->n_x0 + p->dir * x, p->n_hmax, p->n_amax);
    return a;
}

double bhl_series_area(double a1, double a2)
{
    /* same flow through both: dp1 + dp2 = dp, each ~ q^2 / a^2 (turbulent) */
    return a1 * a2 / sqrt(a1 * a1 + a2 * a2);
}

double bhl_pvalve_area(const bhl_pvalve *v, double dp)
{
    BHL_ASSERT(v);
    /* eq. 2.29-2.31: closed below cracking, linear in dp up to fully open */
    if (dp <= v->p_crack) return v->a_leak;
    if (dp >= v->p_max) return v->a_max;
    return v->a_leak + (v->a_max - v->a_leak) * (dp - v->p_crack) / (v->p_max - v->p_crack);
}

double bhl_pvalve_flow(const bhl_pvalve *v, const bhl_orifice_law *o, const bhl_fluid *f, double dp)
{
    BHL_ASSERT(v && o && f);
    /* eq. 2.26-2.28: the orifice law at the pressure-set area */
    return bhl_orifice_flow(o, f, bhl_pvalve_area(v, dp), dp);
}
