/* fake.h: a stand-in machine for the server: deterministic, cheap, plausible but NOT physics.
 * Cylinders move at a speed proportional to spool travel and pump flow, the engine follows the
 * throttle with a lag, an end stop stops a cylinder dead (an impact load spike on the pins)
 * and opens the main relief while the spool pushes into it.  It fills the same outputs as
 * bhl_sim (every pressure, flow, pose and pin load) so the server, the protocol, recordings,
 * replays and metrics can be tested, benchmarked and developed against before the
 * co-simulation lands (bhlsim serve --fake for front-end makers). */
#ifndef BHL_NET_FAKE_H
#define BHL_NET_FAKE_H

#include "net/server.h"

typedef struct bhl_fake_opts {
    double work_s; /* busy-wait per step, standing in for the real machine's cost, s (0) */
    int n_bodies;  /* bodies and pins reported when the model has no mechanism (10, 14) */
    int n_pins;
} bhl_fake_opts;

bhl_fake_opts bhl_fake_default_opts(void);

typedef struct bhl_fake bhl_fake;

/* an initial condition for the fake: the model's initial extensions when it has a mechanism,
 * else a tenth of each stroke; 1 ms step */
bhl_sim_init bhl_fake_default_init(const bhl_model *m);

/* uses the model's hydraulics (strokes, areas, pump, engine, relief); NULL with a message */
bhl_fake *bhl_fake_create(const bhl_model *m, const bhl_sim_init *init, const bhl_fake_opts *o,
                          char *err, size_t errlen);
void bhl_fake_destroy(bhl_fake *f);
/* the fake behind the server's machine interface */
void bhl_fake_machine(bhl_fake *f, bhl_machine *mc);

#endif
