/* fuzz_net_input: the input datagram decoder (bhl_net_decode_input), the server's first
 * contact with bytes from the network.  Each input is decoded as received, then again with
 * its CRC-32 recomputed (so the checks behind the CRC are reached as often as the frame
 * checks before it).
 * Properties: an accepted datagram has finite levers in range, no reserved button bits and a
 * client id, and re-encodes to exactly the bytes received; a refusal leaves the output alone. */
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
    bhl_input_msg m, untouched;
    memset(&m, 0xA5, sizeof m);
    memcpy(&untouched, &m, sizeof m);
    int rc = bhl_net_decode_input(buf, len, &m);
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
    FUZZ_CHECK(bhl_net_encode_input(&m, again) == BHL_NET_INPUT_SIZE);
    FUZZ_CHECK(memcmp(again, buf, BHL_NET_INPUT_SIZE) == 0);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    decode(size ? data : NULL, size);
    if (size < 8 || size > 4096) return 0;
    uint8_t buf[4096];
    memcpy(buf, data, size);
    bhl_put_u32(buf + size - 4, bhl_crc32(0, buf, size - 4));
    decode(buf, size);
    return 0;
}
