/* peer_rss.h: the peak resident set of this process image, for the peer benchmarks */
#ifndef PEER_RSS_H
#define PEER_RSS_H

/* MB: VmHWM of /proc/self/status (getrusage's ru_maxrss survives exec, so a child spawned from
 * a large parent would report the parent's); ru_maxrss only when /proc is not there */
double peer_peak_rss_mb(void);

#endif
