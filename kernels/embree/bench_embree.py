#!/usr/bin/env python3
"""Embree 4 (PyPI `embreex`) on the ray sets written by the `ray_bench` example, single
thread: rays per second side by side with machrt's host traversal, and how often the two
agree on the hit primitive.

    pip install embreex numpy
    cargo run --release -p machrt-examples --bin ray_bench -- kernels/scenes/bunny.toml
    python3 kernels/embree/bench_embree.py target/ray-bench/bunny.rays
"""
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
import numpy as np
from embreex import rtcore_scene as rtcs
from embreex.mesh_construction import TriangleMesh


def main(path):
    b = open(path, "rb").read()
    nt, nc, nb = np.frombuffer(b, "<u4", 3, 0)
    t_cam, t_bounce = np.frombuffer(b, "<f4", 2, 12)
    off = 20
    tris = np.frombuffer(b, "<f4", nt * 9, off).reshape(nt, 3, 3).astype(np.float32)
    off += nt * 36
    rays = np.frombuffer(b, "<f4", (nc + nb) * 6, off).reshape(-1, 6)
    off += (nc + nb) * 24
    ours = np.frombuffer(b, "<i4", nc + nb, off)
    scene = rtcs.EmbreeScene()
    TriangleMesh(scene, tris)
    for name, lo, hi, t_ours in (("camera", 0, nc, t_cam), ("bounce", nc, nc + nb, t_bounce)):
        o = np.ascontiguousarray(rays[lo:hi, :3])
        d = np.ascontiguousarray(rays[lo:hi, 3:])
        best = None
        for _ in range(3):
            t = time.perf_counter()
            prim = scene.run(o, d, output=0)
            dt = time.perf_counter() - t
            best = dt if best is None else min(best, dt)
        n = hi - lo
        agree = np.mean(np.asarray(prim) == ours[lo:hi]) * 100.0
        print(
            f"{name}: {n} rays; embree {n / best / 1e6:.2f} M rays/s, machrt {n / t_ours / 1e6:.2f} M rays/s, "
            f"embree/machrt speed {t_ours / best:.1f}x; same hit primitive for {agree:.2f}% of rays"
        )


if __name__ == "__main__":
    main(sys.argv[1])
