/* model_render.c: the "render" block of a machine description (placeholder until it lands) */
#include "sim/model_load.h"

void bhl_model_load_render(bhl_jobj *o, bhl_model *m)
{
    m->render.present = 1;
    bhl_jobj_fail(o, NULL, "not supported yet");
}
