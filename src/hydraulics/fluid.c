/* fluid.c: hydraulic oil with entrained air (thesis §2.7), valid down to vapour pressure */
#include "bhl/hydraulics.h"
#include "common/bhl_assert.h"

#include <math.h>

/* eq. 2.37 comes from the mixture volume per unit of liquid, V = 1 - (P - p_a)/E_l + α s,
 * s = (p_a/P)^(1/n) (the air's polytropic law), as E = E_l (1 + α s)/(1 + α s E_l/(n P)).
 * Here the air sits at its partial pressure P = p_abs - p_v beside the oil's vapour (α is
 * its volume fraction at atmospheric pressure, p_a - p_v of air): as p_abs -> p_v the air
 * expands without bound and E -> n P -> 0, so no volume drawn from a chamber can take its
 * pressure below vapour pressure.  With p_v = 0 this is eq. 2.37 as the thesis wrote it.
 *
 * Written in w = 1/(α s) = (P/(p_a - p_v))^(1/n)/α, E/P = (1 + w)/(P w/E_l + 1/n), which stays
 * finite (-> n) as P -> 0, where s itself overflows. */
double bhl_fluid_modulus_per_pressure(const bhl_fluid *f, double pg)
{
    BHL_ASSERT(f);
    if (!(pg > 0)) return f->gas_exponent;
    double w = pow(pg / (f->p_atm - f->p_vapour), 1.0 / f->gas_exponent) / f->air_fraction;
    return (1.0 + w) / (pg * w / f->bulk_modulus + 1.0 / f->gas_exponent);
}

double bhl_fluid_bulk_modulus(const bhl_fluid *f, double p)
{
    BHL_ASSERT(f);
    double pg = f->p_atm + p - f->p_vapour;
    if (!(pg > 0)) return 0.0;
    return pg * bhl_fluid_modulus_per_pressure(f, pg);
}
