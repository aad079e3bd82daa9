#!/usr/bin/env python3
"""Renders a machrt scene file with Mitsuba 3 (PyPI `mitsuba`, scalar_rgb) as an independent
check of the host reference renderer: the same OBJ/MTL, camera, image size and max depth, with
Mitsuba's defaults overridden to match DESIGN.md section 8 (box pixel filter, RGB, face
normals, two-sided Lambertian materials, area lights on the counter-clockwise side, no Russian
roulette). Writes a linear EXR.

    pip install mitsuba
    python3 kernels/mitsuba/render_mitsuba.py kernels/scenes/cornell-box/cornell-box.toml \
        --res 64x64 --spp 4096 -o kernels/scenes/cornell-box/mitsuba-64x64.exr

`--scale S --shift X,Y,Z` maps every position (vertices, lights, camera) by x -> S x + shift,
as machrt's scale test does, with the camera's clip planes fitted to the mapped scene (near a
millionth of its size, far ten times past its farthest corner), so a scene far from unit size
is not clipped away by Mitsuba's defaults (0.01 and 10,000). It prints the per-channel means.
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


def split_obj(path, tmp, lights, place):
    """One OBJ file per material, triangles only, absolute indices (Mitsuba has no MTL), each
    position mapped by `place`; the scene file's [[light]] polygons as one more part each.
    Returns the parts and the mapped positions' bounds."""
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
                f.write("v %r %r %r\n" % tuple(place([float(x) for x in verts[old]])))
            for a, b, c in tris:
                f.write(f"f {remap[a]} {remap[b]} {remap[c]}\n")
        files[name] = p
    for i, light in enumerate(lights):
        v = [place(x) for x in light["vertices"]]
        name = f"(light {i + 1})"
        p = os.path.join(tmp, f"light{i}.obj")
        with open(p, "w") as f:
            for x in v:
                f.write("v %r %r %r\n" % tuple(x))
            f.write("f 1 2 3\n" + ("f 1 3 4\n" if len(v) == 4 else ""))
        files[name] = p
        mtl[name] = {"Kd": [0.0] * 3, "Ke": light["radiance"]}
    pts = [place([float(x) for x in v]) for v in verts]
    pts += [place(x) for light in lights for x in light["vertices"]]
    lo = [min(q[i] for q in pts) for i in range(3)]
    hi = [max(q[i] for q in pts) for i in range(3)]
    return files, mtl, (lo, hi)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene")
    ap.add_argument("--res", default=None, help="WxH, overriding the scene file")
    ap.add_argument("--spp", type=int, default=1024)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--scale", type=float, default=1.0, help="map positions by x -> scale x + shift")
    ap.add_argument("--shift", default="0,0,0", help="X,Y,Z")
    ap.add_argument("-o", required=True)
    a = ap.parse_args()
    scene = tomllib.load(open(a.scene, "rb"))
    for key in ("materials", "object"):
        if key in scene:
            sys.exit(f"{a.scene}: `{key}` is not supported by this script yet")
    shift = [float(x) for x in a.shift.split(",")]
    if len(shift) != 3:
        sys.exit("--shift takes X,Y,Z")

    def place(v):
        return [float(v[i]) * a.scale + shift[i] for i in range(3)]

    w, h = scene["image"]["width"], scene["image"]["height"]
    if a.res:
        w, h = (int(x) for x in a.res.split("x"))
    cam = scene["camera"]
    tmp = tempfile.mkdtemp()
    lights = scene.get("light", [])
    files, mtl, (lo, hi) = split_obj(os.path.join(os.path.dirname(a.scene), scene["obj"]), tmp, lights, place)
    eye, target = place(cam["position"]), place(cam["look_at"])
    size = max(max(hi[i], eye[i]) - min(lo[i], eye[i]) for i in range(3))
    far = max(sum((c[i] - eye[i]) ** 2 for i in range(3)) ** 0.5 for c in ((x, y, z) for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])))
    d = {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": scene["image"]["max_depth"], "rr_depth": 1000},
        "sensor": {
            "type": "perspective",
            "fov": cam["fov"],
            "fov_axis": "x",
            "near_clip": size * 1e-6,
            "far_clip": far * 10.0,
            "to_world": mi.ScalarTransform4f().look_at(origin=eye, target=target, up=cam["up"]),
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
    px = [0.0, 0.0, 0.0]
    flat = [float(x) for x in mi.TensorXf(img).array] if hasattr(mi, "TensorXf") else []
    for k, x in enumerate(flat):
        px[k % 3] += x
    means = " ".join(f"{x / (w * h):.5f}" for x in px)
    print(f"wrote {a.o} ({w}x{h}, {a.spp} spp, mitsuba {mi.__version__}); means {means}")


if __name__ == "__main__":
    main()
