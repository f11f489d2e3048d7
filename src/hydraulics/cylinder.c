/* cylinder.c: friction (thesis eq. 3.1) and end stops (eq. 2.21) of a hydraulic cylinder */
#include "bhl/hydraulics.h"

#include <math.h>

/* Coulomb friction grows with the seal pressure; cavitating chambers add nothing */
static double coulomb(const bhl_cylinder *c, double pa, double pb)
{
    return c->f_preload + c->f_pressure * (fmax(pa, 0.0) + fmax(pb, 0.0));
}

double bhl_cyl_friction_coulomb(const bhl_cylinder *c, double v, double pa, double pb)
{
    /* eq. 3.1 without the viscous term: F_C (1 + (K_brk - 1) exp(-c_v |v|)) */
    return coulomb(c, pa, pb) * (1.0 + (c->k_breakaway - 1.0) * exp(-c->c_v * fabs(v)));
}

double bhl_cyl_friction(const bhl_cylinder *c, double v, double pa, double pb)
{
    /* |v| <= v_th: linear through zero with the slope that meets the law at v_th */
    if (fabs(v) <= c->v_threshold) {
        double k = bhl_cyl_friction_coulomb(c, c->v_threshold, pa, pb) / c->v_threshold +
                   c->f_viscous;
        return k * v;
    }
    /* eq. 3.1: (F_C (1 + (K_brk - 1) exp(-c_v |v|))) sign(v) + f_v v */
    double fc = bhl_cyl_friction_coulomb(c, v, pa, pb);
    return (v > 0 ? fc : -fc) + c->f_viscous * v;
}

double bhl_cyl_stop_force(const bhl_cylinder *c, double x, double v)
{
    /* eq. 2.21: spring-damper past either end of the stroke, zero in between (gap 0) */
    if (x > c->stroke) return -(c->stop_stiffness * (x - c->stroke) + c->stop_damping * v);
    if (x < 0) return c->stop_stiffness * (-x) - c->stop_damping * v;
    return 0.0;
}
