/* stats.c: fixed-bin histograms (see stats.h) */
#include "net/stats.h"

#include <string.h>

void bhl_hist_init(bhl_hist *h, double width)
{
    memset(h, 0, sizeof *h);
    h->width = width;
}

void bhl_hist_add(bhl_hist *h, double x)
{
    if (!(x >= 0)) x = 0; /* negative or NaN: a clock quirk, counted as 0 */
    if (h->n == 0 || x < h->min) h->min = x;
    if (h->n == 0 || x > h->max) h->max = x;
    h->n++;
    h->sum += x;
    double k = x / h->width;
    if (k >= BHL_HIST_BINS)
        h->over++;
    else
        h->bin[(int)k]++;
}

double bhl_hist_quantile(const bhl_hist *h, double p)
{
    if (h->n == 0) return 0;
    if (p <= 0) return h->min;
    /* the rank of the quantile, 1-based */
    double want = p * (double)h->n;
    uint64_t rank = (uint64_t)want;
    if ((double)rank < want) rank++;
    if (rank < 1) rank = 1;
    uint64_t seen = 0;
    for (int i = 0; i < BHL_HIST_BINS; i++) {
        seen += h->bin[i];
        if (seen >= rank) {
            double edge = (i + 1) * h->width;
            return edge < h->max ? edge : h->max;
        }
    }
    return h->max;
}

double bhl_hist_mean(const bhl_hist *h)
{
    return h->n ? h->sum / (double)h->n : 0;
}

void bhl_hist_json(const bhl_hist *h, FILE *f)
{
    fprintf(f,
            "{\"n\": %llu, \"mean_ms\": %.4f, \"p50_ms\": %.4f, \"p99_ms\": %.4f, "
            "\"p999_ms\": %.4f, \"max_ms\": %.4f, \"over_range\": %llu}",
            (unsigned long long)h->n, 1e3 * bhl_hist_mean(h), 1e3 * bhl_hist_quantile(h, 0.5),
            1e3 * bhl_hist_quantile(h, 0.99), 1e3 * bhl_hist_quantile(h, 0.999), 1e3 * h->max,
            (unsigned long long)h->over);
}
