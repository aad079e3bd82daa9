#!/usr/bin/env python3
"""Renders a machrt scene file with Mitsuba 3 (PyPI `mitsuba`, scalar_rgb) as an independent
check of the host reference renderer: the same OBJ/MTL, camera, image size and max depth, with
Mitsuba's defaults overridden to match DESIGN.md section 8 (box pixel filter, RGB, face
normals, two-sided Lambertian materials, area lights on the counter-clockwise side, no Russian
roulette). Writes a linear EXR.

    pip install mitsuba
    python3 kernels/mitsuba/render_mitsuba.py kernels/scenes/cornell-box/cornell-box.toml \
        --res 64x64 --spp 4096 -o kernels/scenes/cornell-box/mitsuba-64x64.exr
"""
import argparse
import os
import sys
import tempfile
import tomllib

import mitsuba as mi

mi.set_variant("scalar_rgb")


def read_mtl(path):
    mats, cur = {}, None
    for line in open(path, encoding="utf-8", errors="replace"):
        t = line.split("#")[0].split()
        if not t:
            continue
        if t[0] == "newmtl":
            cur = t[1]
            mats[cur] = {"Kd": [0.0] * 3, "Ke": [0.0] * 3}
        elif cur and t[0] in ("Kd", "Ke"):
            v = [float(x) for x in t[1:4]]
            mats[cur][t[0]] = v * 3 if len(v) == 1 else v
    return mats


def split_obj(path, tmp):
    """One OBJ file per material, triangles only, absolute indices (Mitsuba has no MTL)."""
    verts, groups, mtl, current = [], {}, {}, "(default)"
    base = os.path.dirname(path)
    for line in open(path, encoding="utf-8", errors="replace"):
        t = line.split("#")[0].split()
        if not t:
            continue
        if t[0] == "v":
            verts.append(t[1:4])
        elif t[0] == "mtllib":
            mtl.update(read_mtl(os.path.join(base, t[1])))
        elif t[0] == "usemtl":
            current = t[1]
        elif t[0] == "f":
            idx = []
            for tok in t[1:]:
                i = int(tok.split("/")[0])
                idx.append(i - 1 if i > 0 else len(verts) + i)
            for k in range(1, len(idx) - 1):  # fan triangulation, as tobj does
                groups.setdefault(current, []).append((idx[0], idx[k], idx[k + 1]))
    files = {}
    for name, tris in groups.items():
        used = sorted({i for tri in tris for i in tri})
        remap = {old: new + 1 for new, old in enumerate(used)}
        p = os.path.join(tmp, f"part{len(files)}.obj")
        with open(p, "w") as f:
            for old in used:
                f.write("v %s %s %s\n" % tuple(verts[old]))
            for a, b, c in tris:
                f.write(f"f {remap[a]} {remap[b]} {remap[c]}\n")
        files[name] = p
    return files, mtl


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene")
    ap.add_argument("--res", default=None, help="WxH, overriding the scene file")
    ap.add_argument("--spp", type=int, default=1024)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("-o", required=True)
    a = ap.parse_args()
    scene = tomllib.load(open(a.scene, "rb"))
    for key in ("light", "materials", "bvh", "treelets"):
        if key in scene and key not in ("bvh", "treelets"):
            sys.exit(f"{a.scene}: `{key}` is not supported by this script yet")
    w, h = scene["image"]["width"], scene["image"]["height"]
    if a.res:
        w, h = (int(x) for x in a.res.split("x"))
    cam = scene["camera"]
    tmp = tempfile.mkdtemp()
    files, mtl = split_obj(os.path.join(os.path.dirname(a.scene), scene["obj"]), tmp)
    d = {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": scene["image"]["max_depth"], "rr_depth": 1000},
        "sensor": {
            "type": "perspective",
            "fov": cam["fov"],
            "fov_axis": "x",
            "to_world": mi.ScalarTransform4f().look_at(origin=cam["position"], target=cam["look_at"], up=cam["up"]),
            "sampler": {"type": "independent", "sample_count": a.spp, "seed": a.seed},
            "film": {
                "type": "hdrfilm",
                "width": w,
                "height": h,
                "rfilter": {"type": "box"},
                "pixel_format": "rgb",
                "component_format": "float32",
            },
        },
    }
    for i, (name, path) in enumerate(files.items()):
        m = mtl.get(name, {"Kd": [0.8] * 3, "Ke": [0.0] * 3})
        shape = {
            "type": "obj",
            "filename": path,
            "face_normals": True,
            "bsdf": {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": m["Kd"]}}},
        }
        if any(v > 0 for v in m["Ke"]):
            shape["emitter"] = {"type": "area", "radiance": {"type": "rgb", "value": m["Ke"]}}
        d[f"shape{i}"] = shape
    img = mi.render(mi.load_dict(d))
    mi.util.write_bitmap(a.o, img)
    print(f"wrote {a.o} ({w}x{h}, {a.spp} spp, mitsuba {mi.__version__})")


if __name__ == "__main__":
    main()
