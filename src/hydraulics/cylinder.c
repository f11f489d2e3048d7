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

/* linear between (s0, a0) and (s1, a1) */
static double lerp(double s, double s0, double a0, double s1, double a1)
{
    return a0 + (a1 - a0) * (s - s0) / (s1 - s0);
}

double bhl_cushion_area(const bhl_cushion *c, double s)
{
    /* the port before the spear enters; the chamfer closes the main exit; then the spear's
     * taper (or grooves) meters the flow down to the end area (each piece linear, as the
     * thesis' passages, eq. 2.18) */
    if (s <= 0) return c->port_area;
    if (s < c->entry_length) return lerp(s, 0.0, c->port_area, c->entry_length, c->entry_area);
    if (s < c->length) return lerp(s, c->entry_length, c->entry_area, c->length, c->end_area);
    return c->end_area;
}

/* orifice law (bhl_orifice_flow) at an area a that may vary with dp at rate da (dA/d dp), and
 * its slope dq/d dp.  The transition pressure p_cr ~ 1/A (eq. 2.17) varies with it. */
static double orifice_slope(const bhl_orifice_law *o, const bhl_fluid *f, double a, double da,
                            double dp, double *slope)
{
    double pcr = bhl_orifice_pcrit(o, f, a);
    double dpcr = -pcr / a * da;
    double k = o->cd * sqrt(2.0 / f->density);
    double u = dp * dp + pcr * pcr;
    double r = 1.0 / sqrt(sqrt(u)); /* u^(-1/4) */
    double du = 2.0 * dp + 2.0 * pcr * dpcr;
    *slope = k * ((da * dp + a) * r - 0.25 * a * dp * r / u * du);
    return k * a * dp * r;
}

/* the orifice law inverted: the pressure difference that drives q through area a.  Raised to
 * the fourth power q = k a dp (dp^2 + p_cr^2)^(-1/4) is a quadratic in dp^2:
 * dp^4 - c dp^2 - c p_cr^2 = 0 with c = (q / (k a))^4 */
static double orifice_inverse(const bhl_orifice_law *o, const bhl_fluid *f, double a, double q)
{
    double pcr = bhl_orifice_pcrit(o, f, a);
    double w = q / (o->cd * a * sqrt(2.0 / f->density));
    double c = w * w * w * w;
    double dp = sqrt(0.5 * (c + sqrt(c * c + 4.0 * c * pcr * pcr)));
    return q >= 0 ? dp : -dp;
}

/* the cushion's pressure difference (port side minus chamber) at flow q into the chamber, and
 * its slope d dp/dq: the spear's orifice (area ac) and the end-cap check beside it act as one
 * orifice of their summed area (parallel orifices at one difference); the check's area is its
 * law's (eq. 2.29-2.31), shut (its leak) for flow out of the chamber */
static double cushion_dp(const bhl_cushion *c, const bhl_orifice_law *o, const bhl_fluid *f,
                         double ac, double q, double *slope)
{
    const bhl_pvalve *v = &c->check;
    double s, d = orifice_inverse(o, f, ac + v->a_leak, q);
    if (q <= 0 || d <= v->p_crack) {
        orifice_slope(o, f, ac + v->a_leak, 0.0, d, &s);
        *slope = 1.0 / s;
        return d;
    }
    double dopen = orifice_inverse(o, f, ac + v->a_max, q);
    if (dopen >= v->p_max) {
        orifice_slope(o, f, ac + v->a_max, 0.0, dopen, &s);
        *slope = 1.0 / s;
        return dopen;
    }
    /* opening: q = law(ac + a(d), d) with a(d) linear, increasing in d; Newton in d kept
     * between cracking (or the fully open solution) and fully open (or the shut one) */
    double lo = fmax(v->p_crack, dopen), hi = fmin(v->p_max, d);
    double da = (v->a_max - v->a_leak) / (v->p_max - v->p_crack);
    d = 0.5 * (lo + hi);
    for (int i = 0; i < 60; i++) {
        double g = orifice_slope(o, f, bhl_pvalve_area(v, d) + ac, da, d, &s) - q;
        if (g > 0) hi = d;
        else lo = d;
        double next = d - g / s;
        if (!(next >= lo && next <= hi)) next = 0.5 * (lo + hi);
        double step = next - d;
        d = next;
        if (fabs(step) <= 1e-13 * d || g == 0) break;
    }
    orifice_slope(o, f, bhl_pvalve_area(v, d) + ac, da, d, &s);
    *slope = 1.0 / s;
    return d;
}

double bhl_cushion_flow(const bhl_cushion *c, const bhl_line *l, double length,
                        const bhl_orifice_law *o, const bhl_fluid *f, double s, double dp)
{
    /* outside the cushion the oil passes the port freely (its loss, like every fitting's, is
     * the hose's: equivalent_length_mm); inside, the spear's orifice adds the difference between
     * the area A(s) and the port's, as an orifice A_c in series with it: 1/A_c^2 = 1/A^2 -
     * 1/A_port^2 (turbulent series law), unbounded at the entry, so the flow is continuous there,
     * and within 0.5 % of A itself once the main exit has closed */
    double a = bhl_cushion_area(c, s);
    if (!(s > 0) || !(a < c->port_area)) return bhl_tube_flow(l, f, length, dp);
    if (dp == 0) return 0.0;
    double ac = 1.0 / sqrt(1.0 / (a * a) - 1.0 / (c->port_area * c->port_area));
    /* the one flow q for which the tube's drop and the cushion's add up to dp:
     * h(q) = dp_tube(q) + dp_c(q) - dp rises with q, from -dp at 0 to at least 0 at the flow
     * the cushion alone would pass (with its check fully open) -- Newton in that bracket, from
     * the series of the two as quadratic resistances (both drops are smooth in q) */
    double qb = bhl_orifice_flow(o, f, ac + (dp > 0 ? c->check.a_max : c->check.a_leak), dp);
    double st, sc;
    double rt = fabs(bhl_tube_dp_slope(l, f, length, qb, &st));
    double q = qb * sqrt(fabs(dp) / (fabs(dp) + rt));
    double lo = 0.0, hi = qb; /* h(lo) has the sign of -dp, h(hi) that of dp (or 0) */
    for (int i = 0; i < 60; i++) {
        double h = bhl_tube_dp_slope(l, f, length, q, &st) + cushion_dp(c, o, f, ac, q, &sc) - dp;
        if (h == 0) break;
        if ((h > 0) == (dp > 0)) hi = q;
        else lo = q;
        double next = q - h / (st + sc);
        if (!(next >= fmin(lo, hi) && next <= fmax(lo, hi))) next = 0.5 * (lo + hi);
        double step = next - q;
        q = next;
        if (fabs(step) <= 1e-13 * fabs(q)) break;
    }
    return q;
}
