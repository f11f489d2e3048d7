/* stats.h: fixed-size histograms for per-step timing (jitter, work time, latency): adding a
 * sample is O(1) and allocates nothing; percentiles are read from the bins. */
#ifndef BHL_NET_STATS_H
#define BHL_NET_STATS_H

#include <stdint.h>
#include <stdio.h>

#define BHL_HIST_BINS 8192

/* linear bins of a fixed width from 0; samples beyond the last bin are counted as overflow
 * (their exact maximum is kept) */
typedef struct bhl_hist {
    double width;  /* bin width, s */
    uint64_t n;    /* samples */
    uint64_t over; /* samples >= BHL_HIST_BINS * width */
    double sum, min, max;
    uint32_t bin[BHL_HIST_BINS];
} bhl_hist;

void bhl_hist_init(bhl_hist *h, double width);
void bhl_hist_add(bhl_hist *h, double x);
/* the p-quantile (0..1): the upper edge of the bin holding it, clipped to the max seen;
 * 0 when empty */
double bhl_hist_quantile(const bhl_hist *h, double p);
double bhl_hist_mean(const bhl_hist *h);
/* {"n": .., "mean_ms": .., "p50_ms": .., "p99_ms": .., "p999_ms": .., "max_ms": ..} */
void bhl_hist_json(const bhl_hist *h, FILE *f);

#endif
