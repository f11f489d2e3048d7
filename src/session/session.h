/* session.h: a machine driven step by step from outside (the real-time server, a replay),
 * writing the same outputs as a run: DIR/timeseries.csv at a fixed sample rate, summary.json
 * and the plots at the end, the directory built under a temporary name and swapped into place
 * when the session finishes.  Resets continue the CSV on the session's clock. */
#ifndef BHL_SIM_SESSION_H
#define BHL_SIM_SESSION_H

#include "bhl/run.h"

#include <signal.h>
#include <stdint.h>

typedef struct bhl_session bhl_session;

/* out_dir NULL: no outputs (the machine alone); verb names what writes it (its marker).  An
 * out_dir that is not bhlsim's to replace is refused here (src/common/out.h), with the reason
 * in err: bhl_session_create_status() says whether that was a refusal (BHL_EINVAL) */
bhl_session *bhl_session_create(const bhl_model *m, const bhl_sim_init *init, const char *name,
                                const char *out_dir, const char *verb, double sample_hz,
                                char *err, size_t errlen);
/* why the last bhl_session_create on this thread failed: BHL_EINVAL (refused, or a bad
 * argument), BHL_EIO, BHL_ENOMEM, ... */
int bhl_session_create_status(void);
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
/* write the summary (and plots when asked) into the temporary directory; BHL_EINTR when *stop
 * was set while the plots were drawn */
int bhl_session_write(bhl_session *s, int plots, volatile sig_atomic_t *stop,
                      bhl_run_result *res, char *err, size_t errlen);
/* move the written directory into place (bhl_out_commit: BHL_EINTR when *stop is set first) */
int bhl_session_commit(bhl_session *s, volatile sig_atomic_t *stop, char *err, size_t errlen);
/* both, with no stop: the session's end is its stop */
int bhl_session_finish(bhl_session *s, int plots, bhl_run_result *res, char *err, size_t errlen);
/* frees everything; an unfinished session's temporary directory is removed */
void bhl_session_destroy(bhl_session *s);

#endif
