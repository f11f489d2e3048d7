/* fuzz_net_input: the input datagram decoder (bhl_net_decode_input), the server's first
 * contact with bytes from the network, with the key of the session the bytes name (client id
 * and challenge) under the tests' pre-shared key (0, 1, ..., 31: tests/data/bad/net/make.py).
 * Each input is decoded as received, then again with its tag recomputed (so the checks behind
 * the tag are reached as often as the frame checks before it).
 * Properties: an accepted datagram has finite levers in range, no reserved button bits and a
 * client id, and re-encodes to exactly the bytes received; a refusal leaves the output alone;
 * the frame's verdict (bhl_net_input_session) never contradicts the decoder's. */
#include "fuzz.h"

#include "bhl/net.h"
#include "common/util.h"
#include "common/wire.h"

#include <math.h>
#include <string.h>

static uint8_t psk[BHL_NET_KEY_SIZE];

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    for (int i = 0; i < BHL_NET_KEY_SIZE; i++) psk[i] = (uint8_t)i;
    return 0;
}

/* the c2s key of the session the bytes name (any key when the frame is refused) */
static int key_of(const uint8_t *buf, size_t len, uint8_t key[BHL_NET_KEY_SIZE])
{
    uint32_t id = 0, seq = 0;
    uint64_t ch = 0;
    int rc = bhl_net_input_session(buf, len, &id, &seq, &ch);
    bhl_net_derive_key(psk, BHL_NET_C2S, id, ch, key);
    return rc;
}

static void decode(const uint8_t *buf, size_t len)
{
    bhl_input_msg m, untouched;
    memset(&m, 0xA5, sizeof m);
    memcpy(&untouched, &m, sizeof m);
    uint8_t key[BHL_NET_KEY_SIZE];
    int frame = key_of(buf, len, key);
    int rc = bhl_net_decode_input(buf, len, key, &m);
    FUZZ_CHECK(frame == BHL_DROP_NONE ? rc != BHL_DROP_SIZE && rc != BHL_DROP_MAGIC &&
                                            rc != BHL_DROP_VERSION
                                      : rc == frame);
    FUZZ_CHECK(rc >= BHL_DROP_NONE && rc < BHL_DROP_COUNT);
    FUZZ_CHECK(rc != BHL_DROP_STALE && rc != BHL_DROP_REPEATED && rc != BHL_DROP_BUSY);
    if (rc != BHL_DROP_NONE) {
        FUZZ_CHECK(memcmp(&m, &untouched, sizeof m) == 0);
        return;
    }
    FUZZ_CHECK(len == BHL_NET_INPUT_SIZE);
    FUZZ_CHECK(m.lift >= -1 && m.lift <= 1 && m.bucket >= -1 && m.bucket <= 1);
    FUZZ_CHECK(m.throttle >= 0 && m.throttle <= 1);
    FUZZ_CHECK((m.buttons & ~(uint32_t)BHL_BTN_MASK) == 0 && m.client_id != 0);
    uint8_t again[BHL_NET_INPUT_SIZE];
    FUZZ_CHECK(bhl_net_encode_input(&m, key, again) == BHL_NET_INPUT_SIZE);
    FUZZ_CHECK(memcmp(again, buf, BHL_NET_INPUT_SIZE) == 0);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    decode(size ? data : NULL, size);
    if (size < BHL_NET_TAG_SIZE + 8 || size > 4096) return 0;
    uint8_t buf[4096], key[BHL_NET_KEY_SIZE];
    memcpy(buf, data, size);
    key_of(buf, size, key);
    bhl_hmac k;
    bhl_hmac_init(&k, key, sizeof key);
    bhl_hmac_tag(&k, buf, size - BHL_NET_TAG_SIZE, NULL, 0, buf + size - BHL_NET_TAG_SIZE,
                 BHL_NET_TAG_SIZE);
    decode(buf, size);
    return 0;
}
