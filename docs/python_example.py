# %% [markdown]
# # ledvae from Python: register two real scans, encode them, plot their per-region codes
# The real captures of ../shared/data/scans (a face with 68 annotated landmarks, in mm; MeshMonk's demo
# face) registered into a PCA model of a synthetic FLAME-template population (4000 mm per model unit),
# encoded into the exact local eigenprojections and plotted region by region, with a render of each
# registered face coloured by its distance to the scan. Run from the repository root after
# `./setup.sh build`:
#
#     PYTHONPATH=build/python xvfb-run -a python3 docs/python_example.py [WORK_DIR]
#
# It writes codes.svg and <scan>.png into WORK_DIR (default /tmp/ledvae_python_example).

# %%
import os
import subprocess
import sys
import zlib
import struct
from pathlib import Path

import numpy as np

import ledvae

here = Path(__file__).resolve().parent if "__file__" in globals() else Path.cwd()  # a notebook runs where it is opened
repository = here.parent if here.name == "docs" else here
shared = Path(os.environ.get("LEDVAE_SHARED_DIR", repository.parent / "shared"))
script_argument = sys.argv[1] if "__file__" in globals() and len(sys.argv) > 1 else None
work = Path(script_argument or "/tmp/ledvae_python_example")
binary = os.environ.get("LEDVAE_BINARY", str(repository / "build" / "cli" / "ledvae"))
templates, scans = shared / "data" / "templates", shared / "data" / "scans"
if not (scans / "james.obj").exists():
    sys.exit(f"the real scans are not here: {scans} (set LEDVAE_SHARED_DIR)")
work.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## A model to register into (the command line makes it once: 60 synthetic faces, a PCA model)

# %%
def ledvae_cli(*args):
    subprocess.run([binary, "--quiet", *map(str, args)], check=True, stdout=subprocess.DEVNULL)

flame = templates / "head_flame5023.ply"
if not (work / "model" / "model.json").exists() or not ledvae.Model(str(work / "model")).trained:
    ledvae_cli("synth", "--template", flame, "--palette", templates / "head_flame5023.regions.csv", "--include-contours",
               "--subjects", 60, "--seed", 7, "--amplitude", 0.032, "--region-correlation", 0.5, "--smooth", 20,
               "--out", work / "pop", "--force")
    ledvae_cli("prepare", "--template", flame, "--palette", templates / "head_flame5023.regions.csv", "--include-contours",
               "--data", work / "pop" / "meshes", "--mm-per-unit", 4000,
               "--template-landmarks", templates / "head_flame5023.landmarks.csv", "--out", work / "model", "--force")
    ledvae_cli("train", "--model", work / "model", "--arch", "pca", "--threads", 2)
model = ledvae.Model(str(work / "model"), threads=2)
print(f"model: {len(model.regions)} regions x {model.kappa} latents, unit {model.unit} ({model.mm_per_unit} mm per unit)")

# %% [markdown]
# ## Register and encode
# The scans are in mm (`scan_mm_per_unit=1`); their size is fitted (`scale="fit"`) and the pose and the
# prior are fitted on the face regions only (hair, ears and collars are not in the synthetic population).

# %%
face = ["forehead", "eyes", "nose", "cheekbones", "mouth", "cheeks", "chin"]
codes, fits = {}, {}
for name, file in [("james", scans / "james.obj"), ("meshmonk", scans / "meshmonk_demoface_10k.obj")]:
    V, F = ledvae.read_mesh(str(file))
    fit = model.register(V, F, name=name, scan_mm_per_unit=1, scale="fit", fit_regions=face)
    fits[name] = fit
    codes[name] = model.encode(fit["vertices"])
    row = fit["row"]
    print(f"{name}: {row['scan_vertices']} scan vertices, surface distance median {row['distance_median']:.3f} {fit['unit']}, "
          f"support {100 * row['support_share']:.0f} %{'; ' + row['warnings'] if row['warnings'] else ''}")
    unreliable = [g["region"] for g in fit["regions"] if not g["reliable"]]
    if unreliable:
        print(f"  regions it cannot vouch for: {', '.join(unreliable)}")

# %% [markdown]
# ## Per-region codes: the length of each region's code (in the population's standard deviations)

# %%
def bar_chart_svg(values_by_scan, regions, path):
    width, row, left = 720, 22, 110
    height = 40 + row * len(regions)
    colours = ["#1f77b4", "#d62728"]
    top = max(max(v) for v in values_by_scan.values())
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" font-family="sans-serif" font-size="12">']
    for r, region in enumerate(regions):
        y = 30 + r * row
        parts.append(f'<text x="{left - 6}" y="{y + 12}" text-anchor="end">{region}</text>')
        for s, (name, values) in enumerate(values_by_scan.items()):
            w = (width - left - 20) * values[r] / top
            parts.append(f'<rect x="{left}" y="{y + s * 9}" width="{w:.1f}" height="8" fill="{colours[s % 2]}"/>')
    for s, name in enumerate(values_by_scan):
        parts.append(f'<text x="{left + 150 * s}" y="16" fill="{colours[s % 2]}">{name}</text>')
    parts.append("</svg>")
    Path(path).write_text("\n".join(parts))

lengths = {name: [float(np.linalg.norm(c[r * model.kappa:(r + 1) * model.kappa])) for r in range(len(model.regions))]
           for name, c in codes.items()}
bar_chart_svg(lengths, model.regions, work / "codes.svg")
for r, region in enumerate(model.regions):
    print(f"{region:>12}: " + "  ".join(f"{name} {lengths[name][r]:5.2f}" for name in lengths))

# %% [markdown]
# ## The registered faces, coloured by their distance to the scan (needs a display: xvfb-run)

# %%
def write_png(image, path):
    raw = b"".join(b"\x00" + image[y].tobytes() for y in range(image.shape[0]))
    chunk = lambda tag, data: struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)
    header = struct.pack(">IIBBBBB", image.shape[1], image.shape[0], 8, 2, 0, 0, 0)
    Path(path).write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))

if os.environ.get("DISPLAY"):
    for name, fit in fits.items():
        distance = np.where(fit["supported"], fit["fit_distance"], np.nan)
        image = ledvae.render(fit["vertices"], fit["faces"], field=distance, max=2.0, camera="front",
                              title=f"distance ({fit['unit']})", width=600, height=600)
        write_png(image, work / f"{name}.png")
print(f"wrote {work / 'codes.svg'}" + (" and the renders" if os.environ.get("DISPLAY") else ""))
