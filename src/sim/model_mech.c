/* model_mech.c: the "mechanism" block of a machine description (placeholder until the
 * linkage lands) */
#include "sim/model_load.h"

void bhl_model_load_mechanism(bhl_jobj *o, bhl_model *m)
{
    (void)m;
    bhl_jobj_fail(o, NULL, "not supported yet");
}
