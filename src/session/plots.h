/* plots.h: the thesis' figures of a run (Figs. 4.12-4.16, 5.3-5.14) drawn from its
 * timeseries.csv with gnuplot (through src/common/plot.c) into DIR/plots/ */
#ifndef BHL_SIM_PLOTS_H
#define BHL_SIM_PLOTS_H

#include "bhl/model.h"
#include "bhl/scenario.h"

#include <signal.h>
#include <stddef.h>

/* BHL_OK; BHL_EUNAVAIL when gnuplot is missing; BHL_EIO; BHL_EINTR when *stop was set (a
 * signal) while they were drawn */
int bhl_plots_write(const bhl_model *m, const bhl_scenario *sc, const char *dir,
                    volatile sig_atomic_t *stop, char *err, size_t errlen);

#endif
