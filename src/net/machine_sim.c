/* machine_sim.c: bhl_sim behind the server's machine interface.  Kept in its own file so that
 * programs that never call it (tests with the fake machine) do not need bhl_sim linked. */
#include "net/server.h"

static int sim_step(void *ctx, const bhl_controls *u)
{
    return bhl_sim_step(ctx, u);
}

static int sim_reset(void *ctx)
{
    return bhl_sim_reset(ctx);
}

static const bhl_sim_output *sim_out(void *ctx)
{
    return bhl_sim_out(ctx);
}

static const char *sim_error(void *ctx)
{
    return bhl_sim_error(ctx);
}

void bhl_machine_wrap_sim(bhl_machine *mc, bhl_sim *s, const bhl_model *m, double step_s)
{
    mc->ctx = s;
    mc->step = sim_step;
    mc->reset = sim_reset;
    mc->out = sim_out;
    mc->error = sim_error;
    mc->restore = NULL;
    mc->restore_crc = 0;
    mc->step_s = step_s;
    mc->n_bodies = m->mech.n_bodies;
    mc->n_pins = m->mech.n_joints;
}
