#!/usr/bin/env python3
"""A face-only, open-border template cut from a segmented template (the kind of template a face model has).

    scripts/face_template.py TEMPLATE.ply OUT.ply SCALE [REGION,REGION,...]

TEMPLATE.ply is a released segmented template (binary PLY: float x, y, z and uchar red, green, blue, alpha per
vertex, as ../shared/data/templates has them) with TEMPLATE.regions.csv (name,red,green,blue) and optionally
TEMPLATE.landmarks.csv (name,vertex) beside it. Kept: the faces whose three vertices lie in the named regions
(default the face: forehead, eyes, nose, cheekbones, mouth, cheeks, chin), then the largest connected piece
(FLAME's eyeballs are separate pieces), coordinates times SCALE (6000 makes the FLAME-topology head an adult's
in millimetres). Writes OUT.ply, OUT.regions.csv (the kept regions) and OUT.landmarks.csv (the landmarks
on kept vertices, renumbered). Standard library only.
"""
import collections
import os
import struct
import sys

FACE = "forehead,eyes,nose,cheekbones,mouth,cheeks,chin"
VERTEX = struct.Struct("<fffBBBB")


def read_template(path):
    with open(path, "rb") as f:
        header = []
        while True:
            line = f.readline().decode("ascii").strip()
            header.append(line)
            if line == "end_header":
                break
        if "format binary_little_endian 1.0" not in header:
            sys.exit("%s: expected a binary little-endian PLY" % path)
        count = lambda element: int(next(h for h in header if h.startswith("element " + element)).split()[2])
        vertices = [VERTEX.unpack(f.read(VERTEX.size)) for _ in range(count("vertex"))]
        faces = []
        for _ in range(count("face")):
            k = f.read(1)[0]
            faces.append(struct.unpack("<%di" % k, f.read(4 * k)))
    return vertices, faces


def main():
    if len(sys.argv) not in (4, 5):
        sys.exit("usage: scripts/face_template.py TEMPLATE.ply OUT.ply SCALE [REGION,REGION,...]")
    source, out, scale = sys.argv[1], sys.argv[2], float(sys.argv[3])
    kept_regions = (sys.argv[4] if len(sys.argv) == 5 else FACE).split(",")
    stem, out_stem = os.path.splitext(source)[0], os.path.splitext(out)[0]
    palette = {}
    with open(stem + ".regions.csv") as f:
        for line in f.read().split()[1:]:
            name, r, g, b = line.split(",")
            palette[(int(r), int(g), int(b))] = name
    vertices, faces = read_template(source)
    inside = [palette.get(v[3:6]) in kept_regions for v in vertices]
    faces = [t for t in faces if all(inside[i] for i in t)]
    parent = list(range(len(vertices)))

    def root(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for t in faces:
        for i in t[1:]:
            parent[root(i)] = root(t[0])
    sizes = collections.Counter(root(i) for t in faces for i in t)
    if not sizes:
        sys.exit("%s: no face lies in the regions %s" % (source, ",".join(kept_regions)))
    largest = sizes.most_common(1)[0][0]
    faces = [t for t in faces if root(t[0]) == largest]
    used = sorted({i for t in faces for i in t})
    new_index = {v: i for i, v in enumerate(used)}
    with open(out + ".partial", "wb") as f:
        f.write(("ply\nformat binary_little_endian 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
                 "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n"
                 "element face %d\nproperty list uchar int vertex_indices\nend_header\n" % (len(used), len(faces))).encode())
        for v in used:
            x = vertices[v]
            f.write(VERTEX.pack(x[0] * scale, x[1] * scale, x[2] * scale, *x[3:]))
        for t in faces:
            f.write(struct.pack("<B3i", 3, *(new_index[i] for i in t)))
    os.replace(out + ".partial", out)
    present = {vertices[v][3:6] for v in used}
    with open(out_stem + ".regions.csv", "w") as f:
        f.write("name,red,green,blue\n")
        for colour, name in palette.items():
            if colour in present:
                f.write("%s,%d,%d,%d\n" % ((name,) + colour))
    landmarks = 0
    if os.path.isfile(stem + ".landmarks.csv"):
        with open(stem + ".landmarks.csv") as source_landmarks, open(out_stem + ".landmarks.csv", "w") as f:
            f.write("name,vertex\n")
            for line in source_landmarks.read().split()[1:]:
                name, vertex = line.split(",")
                if int(vertex) in new_index:
                    f.write("%s,%d\n" % (name, new_index[int(vertex)]))
                    landmarks += 1
    print("%s: %d vertices, %d faces, %d landmarks" % (out, len(used), len(faces), landmarks))


if __name__ == "__main__":
    main()
