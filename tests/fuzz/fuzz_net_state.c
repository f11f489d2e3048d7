/* fuzz_net_state: the state datagram decoder (bhl_net_decode_state), what a client reads from
 * the network, with a session's s2c key under the tests' pre-shared key (client 0x1234abcd,
 * challenge 0x0807060504030201).  Each input is decoded as received, then with its tag
 * recomputed.
 * Properties: an accepted datagram has counts within the protocol's limits, finite values,
 * and re-encodes to exactly the bytes received; a refusal leaves the output alone. */
#include "fuzz.h"

#include "bhl/net.h"
#include "common/util.h"
#include "common/wire.h"

#include <math.h>
#include <string.h>

static uint8_t key[BHL_NET_KEY_SIZE];

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    uint8_t psk[BHL_NET_KEY_SIZE];
    for (int i = 0; i < BHL_NET_KEY_SIZE; i++) psk[i] = (uint8_t)i;
    bhl_net_derive_key(psk, BHL_NET_S2C, 0x1234abcd, 0x0807060504030201ull, key);
    return 0;
}

static void decode(const uint8_t *buf, size_t len)
{
    static bhl_state_msg m, untouched;
    memset(&m, 0xA5, sizeof m);
    memcpy(&untouched, &m, sizeof m);
    int rc = bhl_net_decode_state(buf, len, key, &m);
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
    FUZZ_CHECK(bhl_net_encode_state(&m, key, again, sizeof again) == len);
    FUZZ_CHECK(memcmp(again, buf, len) == 0);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    decode(size ? data : NULL, size);
    if (size < BHL_NET_TAG_SIZE + 8 || size > 4096) return 0;
    static uint8_t buf[4096];
    memcpy(buf, data, size);
    bhl_hmac k;
    bhl_hmac_init(&k, key, sizeof key);
    bhl_hmac_tag(&k, buf, size - BHL_NET_TAG_SIZE, NULL, 0, buf + size - BHL_NET_TAG_SIZE,
                 BHL_NET_TAG_SIZE);
    decode(buf, size);
    return 0;
}
