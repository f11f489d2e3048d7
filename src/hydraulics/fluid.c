/* fluid.c: hydraulic oil with entrained air (thesis §2.7) */
#include "bhl/hydraulics.h"

#include <math.h>

double bhl_fluid_bulk_modulus(const bhl_fluid *f, double p)
{
    /* the law is evaluated no lower than the cavitation floor */
    if (p < f->p_min) p = f->p_min;
    double pabs = f->p_atm + p;
    /* eq. 2.37: E = E_l (1 + a (pa/(pa+p))^(1/n)) / (1 + a pa^(1/n) E_l / (n (pa+p)^((n+1)/n)))
     * with pa^(1/n) / (pa+p)^((n+1)/n) = (pa/(pa+p))^(1/n) / (pa+p) */
    double s = pow(f->p_atm / pabs, 1.0 / f->gas_exponent);
    double a = f->air_fraction;
    return f->bulk_modulus * (1.0 + a * s) /
           (1.0 + a * s * f->bulk_modulus / (f->gas_exponent * pabs));
}
