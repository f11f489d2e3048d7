/* fuzz_net_state: the state datagram decoder (bhl_net_decode_state), what a client reads from
 * the network.  Each input is decoded as received, then with its CRC-32 recomputed.
 * Properties: an accepted datagram has counts within the protocol's limits, finite values,
 * and re-encodes to exactly the bytes received; a refusal leaves the output alone. */
#include "fuzz.h"

#include "bhl/net.h"
#include "common/util.h"
#include "net/wire.h"

#include <math.h>
#include <string.h>

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    return 0;
}

static void decode(const uint8_t *buf, size_t len)
{
    static bhl_state_msg m, untouched;
    memset(&m, 0xA5, sizeof m);
    memcpy(&untouched, &m, sizeof m);
    int rc = bhl_net_decode_state(buf, len, &m);
    FUZZ_CHECK(rc >= BHL_DROP_NONE && rc < BHL_DROP_COUNT);
    if (rc != BHL_DROP_NONE) {
        FUZZ_CHECK(memcmp(&m, &untouched, sizeof m) == 0);
        return;
    }
    FUZZ_CHECK(m.n_bodies >= 0 && m.n_bodies <= BHL_NET_MAX_BODIES);
    FUZZ_CHECK(m.n_pins >= 0 && m.n_pins <= BHL_NET_MAX_PINS);
    FUZZ_CHECK(m.n_nodes >= 0 && m.n_nodes <= BHL_NET_MAX_NODES);
    FUZZ_CHECK(m.n_cylinders == BHL_NET_CYLINDERS);
    FUZZ_CHECK(len == bhl_net_state_size(m.n_bodies, m.n_pins, m.n_nodes));
    FUZZ_CHECK(len <= BHL_NET_STATE_MAX && isfinite(m.t) && isfinite(m.engine_speed));
    for (int i = 0; i < m.n_nodes; i++) FUZZ_CHECK(isfinite(m.p[i]));
    static uint8_t again[BHL_NET_STATE_MAX];
    FUZZ_CHECK(bhl_net_encode_state(&m, again, sizeof again) == len);
    FUZZ_CHECK(memcmp(again, buf, len) == 0);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    decode(size ? data : NULL, size);
    if (size < 8 || size > 4096) return 0;
    static uint8_t buf[4096];
    memcpy(buf, data, size);
    bhl_put_u32(buf + size - 4, bhl_crc32(0, buf, size - 4));
    decode(buf, size);
    return 0;
}
