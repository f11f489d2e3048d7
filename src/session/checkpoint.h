/* checkpoint.h: a state file written but not yet in place (a run puts it in place in the same
 * moment as its output directory: an interrupted run leaves the previous one too) */
#ifndef BHL_SIM_CHECKPOINT_H
#define BHL_SIM_CHECKPOINT_H

#include "bhl/checkpoint.h"
#include "bhl/sim.h"
#include "common/util.h"

/* the state written to path's temporary in f (bhl_afile_commit puts it in place, over a state
 * file of ours only); BHL_OK, BHL_EINVAL (path is not bhlsim's to replace), BHL_EIO,
 * BHL_ENOMEM */
int bhl_sim_save_afile(const bhl_sim *s, const char *path, bhl_afile *f, char *err, size_t errlen);

#endif
