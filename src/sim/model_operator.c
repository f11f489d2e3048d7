/* model_operator.c: the "operator" block of a machine description (placeholder until it lands) */
#include "sim/model_load.h"

void bhl_model_load_operator(bhl_jobj *o, bhl_model *m)
{
    m->op.present = 1;
    bhl_jobj_fail(o, NULL, "not supported yet");
}
