#!/usr/bin/env python3
"""Encode N meshes (default 10,000) in a Python loop (ledvae.read_mesh + Model.encode, one mesh a call)
against `ledvae encode` of the same files in one process: seconds per mesh (median of RUNS runs each),
the resident memory of the Python process after every tenth of the loop (flat: no growth per call),
and whether the codes agree. Usage (repository root, after ./setup.sh build):

    PYTHONPATH=build/python python3 scripts/python_encode_benchmark.py [WORK_DIR] [N] [RUNS]
"""
import csv
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import ledvae

root = Path(__file__).resolve().parents[1]
binary = os.environ.get("LEDVAE_BINARY", str(root / "build" / "cli" / "ledvae"))
work = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("/tmp/ledvae_python_bench")
count = int(sys.argv[2]) if len(sys.argv) > 2 else 10000
runs = int(sys.argv[3]) if len(sys.argv) > 3 else 3
shared = Path(os.environ.get("LEDVAE_SHARED_DIR", root.parent / "shared"))


def cli(*args):
    subprocess.run([binary, "--quiet", *map(str, args)], check=True, stdout=subprocess.DEVNULL)


def rss_mib():
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


work.mkdir(parents=True, exist_ok=True)
template = shared / "data" / "templates" / "head_flame5023.ply"
palette = shared / "data" / "templates" / "head_flame5023.regions.csv"
meshes = work / "meshes"
if not (work / "model" / "model.json").exists():
    cli("synth", "--template", template, "--palette", palette, "--subjects", 60, "--seed", 7, "--out", work / "pop", "--force")
    cli("prepare", "--template", template, "--palette", palette, "--data", work / "pop" / "meshes", "--mm-per-unit", 4000,
        "--out", work / "model", "--force")
    cli("train", "--model", work / "model", "--arch", "pca", "--threads", 2)
if len(list(meshes.glob("*.ply"))) != count:
    cli("generate", "--model", work / "model", "--random", count, "--seed", 11, "--truncation", 0.8, "--out", meshes, "--force")
files = sorted(meshes.glob("*.ply"))

cli_seconds = []
for _ in range(runs):
    start = time.perf_counter()
    cli("encode", "--model", work / "model", "--scans", meshes, "--out", work / "codes.csv", "--threads", 2)
    cli_seconds.append(time.perf_counter() - start)

model = ledvae.Model(str(work / "model"), threads=2)
python_seconds, memory = [], []
for run in range(runs):
    codes = np.ones((len(files), model.latent_size))  # touched now, so that filling it does not count as growth
    start = time.perf_counter()
    for i, f in enumerate(files):
        V, _ = ledvae.read_mesh(str(f))
        codes[i] = model.encode(V)
        if run == 0 and (i + 1) % (len(files) // 10) == 0:
            memory.append(round(rss_mib(), 1))
    python_seconds.append(time.perf_counter() - start)

with open(work / "codes.csv", newline="") as f:
    expected = np.array([[float(r[c]) for c in model.latent_names] for r in csv.DictReader(f)])
cli_per_mesh = statistics.median(cli_seconds) / len(files)
python_per_mesh = statistics.median(python_seconds) / len(files)
print(json.dumps({
    "meshes": len(files), "vertices": int(model.mean_shape.shape[0]), "runs": runs,
    "cli_ms_per_mesh": round(1000 * cli_per_mesh, 4), "python_ms_per_mesh": round(1000 * python_per_mesh, 4),
    "python_over_cli": round(python_per_mesh / cli_per_mesh, 3),
    "python_rss_mib_each_tenth": memory,
    "codes_max_abs_difference": float(np.abs(codes - expected).max()),
}, indent=1))
