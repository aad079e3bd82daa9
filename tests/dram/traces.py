#!/usr/bin/env python3
"""Request traces for comparing machrt's DRAM model with other DRAM simulators.

Writes, in DRAMsim3's trace format (`0xADDRESS READ|WRITE CYCLE`, cycles in DRAM clocks),
128-byte requests (one GDDR5 x32 burst on a 128-bit channel):
  seq_half.trace      consecutive addresses, one read every 8 cycles (half the peak rate)
  seq_66.trace        the same every 6 cycles (two thirds of the peak)
  seq_80.trace        the same every 5 cycles (80% of the peak)
  seq_full.trace      the same every 4 cycles (the peak rate)
  random.trace        uniformly random lines in 256 MB, one read every 20 cycles (seed 1)
  conflict.trace      two rows of one bank in turn, one read every 100 cycles
  mixed.trace         random lines, one in three a write, one every 20 cycles (seed 2)

    python3 tests/dram/traces.py OUTDIR [REQUESTS]
"""
import pathlib
import random
import sys

LINE = 128
ROW = 16384  # one bank's row across the channel: DRAMsim3 GDDR5 counts 1024 columns x 4 B x 4 devices
BANKS = 16


def write(path, reqs):
    with open(path, "w") as f:
        for addr, op, cycle in reqs:
            f.write(f"0x{addr:08X} {op} {cycle}\n")


def main():
    out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "target/dram-traces")
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 20000
    out.mkdir(parents=True, exist_ok=True)
    write(out / "seq_half.trace", [(i * LINE, "READ", 8 * i) for i in range(n)])
    write(out / "seq_66.trace", [(i * LINE, "READ", 6 * i) for i in range(n)])
    write(out / "seq_80.trace", [(i * LINE, "READ", 5 * i) for i in range(n)])
    write(out / "seq_full.trace", [(i * LINE, "READ", 4 * i) for i in range(n)])
    rng = random.Random(1)
    write(out / "random.trace", [(rng.randrange(0, 256 << 20, LINE), "READ", 20 * i) for i in range(n)])
    # Row r of bank 0 starts at r * ROW * BANKS (row above bank above column in both mappings).
    write(out / "conflict.trace", [((i % 2) * ROW * BANKS + (i // 2 % 16) * LINE, "READ", 100 * i) for i in range(n)])
    rng = random.Random(2)
    write(
        out / "mixed.trace",
        [(rng.randrange(0, 256 << 20, LINE), "WRITE" if rng.random() < 1 / 3 else "READ", 20 * i) for i in range(n)],
    )
    print(f"wrote 7 traces of {n} requests to {out}")


if __name__ == "__main__":
    main()
