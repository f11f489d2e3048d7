#!/usr/bin/env python3
"""Known-bad (and one good) datagrams of protocol version 1, built from the layout in
docs/protocol.md independently of the C encoder.  Each file name says the verdict the
decoder must give: input-<reason>-<what>.bin.  Run from this directory to regenerate."""
import math, struct, zlib

def input_dgram(magic=b"BHLI", version=1, length=56, client=0x1234ABCD, seq=7,
                time_us=123456789, lift=0.5, bucket=-0.25, throttle=1.0, buttons=0,
                crc=None, size=None):
    b = magic + struct.pack("<HHIIQdddI", version, length, client, seq, time_us, lift,
                            bucket, throttle, buttons)
    b += struct.pack("<I", zlib.crc32(b) if crc is None else crc)
    return b if size is None else (b + bytes(max(0, size - len(b))))[:size]

def write(name, data):
    with open(name, "wb") as f:
        f.write(data)

write("../../net/input-ok.bin", input_dgram())
write("input-size-empty.bin", b"")
write("input-size-short.bin", input_dgram()[:7])
write("input-size-55.bin", input_dgram()[:55])
write("input-size-57.bin", input_dgram() + b"\0")
bad_len = input_dgram(length=60)
write("input-size-lengthfield.bin", bad_len)
write("input-magic-state.bin", input_dgram(magic=b"BHLS"))
write("input-magic-text.bin", b"GET / HTTP/1.1\r\n\r\n" + bytes(38))
write("input-version-2.bin", input_dgram(version=2))
write("input-version-0.bin", input_dgram(version=0))
good = bytearray(input_dgram())
good[30] ^= 0x01
write("input-crc-bitflip.bin", bytes(good))
write("input-crc-zero.bin", input_dgram(crc=0))
write("input-nonfinite-nan-lift.bin", input_dgram(lift=math.nan))
write("input-nonfinite-inf-throttle.bin", input_dgram(throttle=math.inf))
write("input-nonfinite-ninf-bucket.bin", input_dgram(bucket=-math.inf))
write("input-range-lift.bin", input_dgram(lift=1.0000001))
write("input-range-throttle-negative.bin", input_dgram(throttle=-1e-300))
write("input-range-buttons.bin", input_dgram(buttons=1 << 3))
write("input-range-client0.bin", input_dgram(client=0))
