/* session.h: a machine driven step by step from outside (the real-time server, a replay),
 * writing the same outputs as a run: DIR/timeseries.csv at a fixed sample rate, summary.json
 * and the plots at the end, the directory built under a temporary name and swapped into place
 * when the session finishes.  Resets continue the CSV on the session's clock. */
#ifndef BHL_SIM_SESSION_H
#define BHL_SIM_SESSION_H

#include "bhl/run.h"

#include <stdint.h>

typedef struct bhl_session bhl_session;

/* out_dir NULL: no outputs (the machine alone) */
bhl_session *bhl_session_create(const bhl_model *m, const bhl_sim_init *init, const char *name,
                                const char *out_dir, double sample_hz, char *err,
                                size_t errlen);
/* BHL_OK, a simulation failure (bhl_session_error), BHL_EIO (the CSV) */
int bhl_session_step(bhl_session *s, const bhl_controls *u);
int bhl_session_reset(bhl_session *s);
bhl_sim *bhl_session_sim(bhl_session *s);
/* read a checkpoint file once (checked against the machine, step and payload) and keep its
 * state; *crc receives the CRC-32 of its state vector.  0 or -1 with the message */
int bhl_session_load_checkpoint(bhl_session *s, const char *path, uint32_t *crc, char *err,
                                size_t errlen);
/* jump to the kept checkpoint state (allocates nothing); outputs continue on the session clock */
int bhl_session_restore(bhl_session *s);
const char *bhl_session_error(const bhl_session *s);
/* the temporary directory the outputs are written to ("" without outputs) */
const char *bhl_session_dir(const bhl_session *s);
/* write the summary (and plots when asked) and move the directory into place */
int bhl_session_finish(bhl_session *s, int plots, bhl_run_result *res, char *err, size_t errlen);
/* frees everything; an unfinished session's temporary directory is removed */
void bhl_session_destroy(bhl_session *s);

#endif
