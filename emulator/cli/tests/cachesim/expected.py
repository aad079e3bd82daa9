#!/usr/bin/env python3
"""Expected cache counts for the recorded kernel traces, from pycachesim (PyPI `pycachesim`).

The test `emulator/cli/tests/cachesim.rs` writes each level's line-access trace to
target/test-scratch/cachesim/{l1,l2}.trace ("L <address>" or "S <address>" per line, one
64-byte line each) with the geometry in geometry.json. This script runs each trace through a
single pycachesim cache of that geometry and policy (LRU; the L1 write-through without write
allocation, the L2 write-back with write allocation, over a main memory that counts what the L2
writes back) and writes the counts, with a hash of the trace, to expected.json beside it.

    python3 emulator/cli/tests/cachesim/expected.py target/test-scratch/cachesim
"""
import json
import pathlib
import sys

from cachesim import Cache, MainMemory


def fnv1a64(data: bytes) -> int:
    h = 0xCBF29CE484222325
    for b in data:
        h ^= b
        h = (h * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


def run(trace: bytes, geometry: dict, write_back: bool) -> dict:
    mem = MainMemory()
    c = Cache(
        "c",
        geometry["sets"],
        geometry["ways"],
        geometry["line_bytes"],
        "LRU",
        write_back=write_back,
        write_allocate=write_back,
    )
    mem.load_to(c)
    mem.store_from(c)
    n = 0
    for line in trace.decode().splitlines():
        kind, addr = line.split()
        n += 1
        if kind == "L":
            c.load(int(addr, 16), length=1)
        else:
            c.store(int(addr, 16), length=1)
    if write_back:
        # Dirty lines left at the end are not written back: the simulator keeps them too.
        pass
    s = c.stats()
    return {
        "accesses": n,
        "LOAD": s["LOAD_count"],
        "STORE": s["STORE_count"],
        "HIT": s["HIT_count"],
        "MISS": s["MISS_count"],
        "EVICT": s["EVICT_count"],
    }


def main() -> None:
    folder = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "target/test-scratch/cachesim")
    geometry = json.loads((folder / "geometry.json").read_text())
    out = {}
    for level, write_back in (("l1", False), ("l2", True)):
        trace = (folder / f"{level}.trace").read_bytes()
        counts = run(trace, geometry[level], write_back)
        counts["trace_fnv1a64"] = f"{fnv1a64(trace):016x}"
        out[level] = counts
    out["geometry"] = geometry
    target = pathlib.Path(__file__).with_name("expected.json")
    target.write_text(json.dumps(out, indent=2, sort_keys=True) + "\n")
    print(f"wrote {target}: {json.dumps(out)}")


if __name__ == "__main__":
    main()
