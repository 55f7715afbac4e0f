#!/usr/bin/env python3
"""The ICT Face Model Light (USC ICT, MIT licence: github.com/ICT-VGL/ICT-FaceKit) as a PCA model folder.

    scripts/ict_pca_model.py FACEKIT_DIR OUT_DIR

FACEKIT_DIR is a checkout of ICT-FaceKit (its FaceXModel/ folder holds generic_neutral_mesh.obj and the 100
identity shape modes identity000.obj ... identity099.obj). The toolkit's own sampler draws an identity as
neutral + sum_k w_k (identity_k - neutral) with w_k ~ N(0, 1) (Scripts/ict_face_model.py), so the components
are those differences and every variance is 1. Kept: the face, head and neck and the two eyeballs (the
geometries #0, #1, #7, #8 of the FaceKit README); the mouth socket, teeth, gums, lacrimal fluid, eye blend and
occlusion meshes and eyelashes are left out. Quads are split along their first diagonal. Units: centimetres.

Writes OUT_DIR/mean.ply (ASCII), components.npy (100 x 3N, float64, interleaved xyz) and variances.npy, the
folder `ledvae transfer-pca --source-mm-per-unit 10` reads, and landmarks.csv (name,vertex: the README's
Multi-PIE 68 landmark vertices as ibug1 ... ibug68 on mean.ply, for `transfer-pca --source-landmarks`). Standard library only.
"""
import os
import struct
import sys

# The FaceKit README's Multi-PIE 68-point landmark vertices (0-based, the full model's numbering), in iBUG order.
MULTI_PIE_68 = [1225, 1888, 1052, 367, 1719, 1722, 2199, 1447, 966, 3661, 4390, 3927, 3924, 2608, 3272, 4088, 3443, 268,
                493, 1914, 2044, 1401, 3615, 4240, 4114, 2734, 2509, 978, 4527, 4942, 4857, 1140, 2075, 1147, 4269, 3360,
                1507, 1542, 1537, 1528, 1518, 1511, 3742, 3751, 3756, 3721, 3725, 3732, 5708, 5695, 2081, 0, 4275, 6200,
                6213, 6346, 6461, 5518, 5957, 5841, 5702, 5711, 5533, 6216, 6207, 6470, 5517, 5966]

# Half-open vertex ranges of the kept geometries (ICT-FaceKit README, "Face Model Topology").
KEPT_RANGES = [(0, 11248), (21451, 24591)]  # face + head and neck; eyeball left + right


def read_obj(path, with_faces):
    vertices, faces = [], []
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                x, y, z = line.split()[1:4]
                vertices.append((float(x), float(y), float(z)))
            elif with_faces and line.startswith("f "):
                faces.append([int(token.split("/")[0]) - 1 for token in line.split()[1:]])
    return vertices, faces


def write_npy(path, rows, shape):
    shape_text = "(%d,)" % shape[0] if len(shape) == 1 else "(%s)" % ", ".join(str(s) for s in shape)
    header = "{'descr': '<f8', 'fortran_order': False, 'shape': %s, }" % shape_text
    header += " " * ((64 - (10 + len(header) + 1) % 64) % 64) + "\n"
    tmp = path + ".partial"
    with open(tmp, "wb") as f:
        f.write(b"\x93NUMPY\x01\x00" + struct.pack("<H", len(header)) + header.encode("latin1"))
        for row in rows:
            f.write(struct.pack("<%dd" % len(row), *row))
    os.replace(tmp, path)


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: scripts/ict_pca_model.py FACEKIT_DIR OUT_DIR")
    model_dir = os.path.join(sys.argv[1], "FaceXModel")
    out = sys.argv[2]
    neutral_path = os.path.join(model_dir, "generic_neutral_mesh.obj")
    if not os.path.isfile(neutral_path):
        sys.exit("%s: not found (expected a checkout of github.com/ICT-VGL/ICT-FaceKit)" % neutral_path)
    identities = sorted(n for n in os.listdir(model_dir) if n.startswith("identity") and n.endswith(".obj"))
    if not identities:
        sys.exit("%s: no identity*.obj shape modes" % model_dir)
    neutral, polygons = read_obj(neutral_path, True)
    kept = lambda v: any(lo <= v < hi for lo, hi in KEPT_RANGES)
    triangles = []
    for p in polygons:
        if all(kept(v) for v in p):
            triangles.extend([p[0], p[k], p[k + 1]] for k in range(1, len(p) - 1))
    used = sorted({v for t in triangles for v in t})
    new_index = {v: i for i, v in enumerate(used)}
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "mean.ply.partial"), "w") as f:
        f.write("ply\nformat ascii 1.0\ncomment ICT Face Model Light neutral (MIT licence), centimetres\n")
        f.write("element vertex %d\nproperty double x\nproperty double y\nproperty double z\n" % len(used))
        f.write("element face %d\nproperty list uchar int vertex_indices\nend_header\n" % len(triangles))
        for v in used:
            f.write("%.9g %.9g %.9g\n" % neutral[v])
        for t in triangles:
            f.write("3 %d %d %d\n" % tuple(new_index[v] for v in t))
    os.replace(os.path.join(out, "mean.ply.partial"), os.path.join(out, "mean.ply"))
    with open(os.path.join(out, "landmarks.csv.partial"), "w") as f:
        f.write("name,vertex\n")
        for k, v in enumerate(MULTI_PIE_68):
            if v not in new_index:
                sys.exit("landmark ibug%d: vertex %d is not in the kept geometries" % (k + 1, v))
            f.write("ibug%d,%d\n" % (k + 1, new_index[v]))
    os.replace(os.path.join(out, "landmarks.csv.partial"), os.path.join(out, "landmarks.csv"))

    def components():
        for k, name in enumerate(identities):
            shape, _ = read_obj(os.path.join(model_dir, name), False)
            if len(shape) != len(neutral):
                sys.exit("%s: %d vertices, the neutral mesh has %d" % (name, len(shape), len(neutral)))
            row = []
            for v in used:
                row.extend(shape[v][c] - neutral[v][c] for c in range(3))
            print("\rreading the identity modes: %d / %d" % (k + 1, len(identities)), end="", file=sys.stderr)
            yield row
        print(file=sys.stderr)

    write_npy(os.path.join(out, "components.npy"), components(), (len(identities), 3 * len(used)))
    write_npy(os.path.join(out, "variances.npy"), [[1.0] * len(identities)], (len(identities),))
    print("%d vertices, %d triangles, %d components written to %s" % (len(used), len(triangles), len(identities), out))


if __name__ == "__main__":
    main()
