# The Python module against the command line on the same inputs: a PCA model of a small synthetic
# population on the phantom template (trained in a second), its meshes, and camera-like raw scans of one.
import csv
import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import ledvae

BINARY = os.environ.get("LEDVAE_BINARY", "ledvae")


def run(*args, expect=0):
    r = subprocess.run([BINARY, "--quiet", *map(str, args)], capture_output=True, text=True)
    assert r.returncode == expect, r.stdout + r.stderr
    return r


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="session")
def work(tmp_path_factory):
    d = tmp_path_factory.mktemp("ledvae")
    run("phantom", "--vertices", 1300, "--out", d / "ph")
    template, palette = d / "ph" / "phantom.ply", d / "ph" / "palette.csv"
    run("synth", "--template", template, "--palette", palette, "--subjects", 24, "--seed", 3, "--factors-per-region", 2,
        "--out", d / "pop")
    run("prepare", "--template", template, "--palette", palette, "--kappa", 3, "--eigen-k", 3, "--mm-per-unit", 100,
        "--data", d / "pop" / "meshes", "--out", d / "model")
    run("train", "--model", d / "model", "--arch", "pca", "--threads", 2)
    (d / "scans").mkdir()
    run("simulate-scan", "--mesh", d / "pop" / "meshes" / "subject_00000.ply", "--out", d / "scans" / "raw.ply",
        "--vertices", 2500, "--rotate", "20,-10,5", "--translate", "0.3,0,0.1", "--noise", 0.002, "--crop", 0.05)
    run("encode", "--model", d / "model", "--scans", d / "pop" / "meshes", "--out", d / "codes.csv")
    return d


@pytest.fixture(scope="session")
def model(work):
    return ledvae.Model(str(work / "model"), threads=2)


def meshes_of(work):
    return sorted((work / "pop" / "meshes").glob("*.ply"))


def codes_of(rows, columns):
    return np.array([[float(r[c]) for c in columns] for r in rows])


def test_the_model_describes_itself_as_the_codes_csv_does(work, model):
    header = read_csv(work / "codes.csv")[0].keys()
    assert [c for c in header if c in model.latent_names] == model.latent_names
    assert model.latent_size == len(model.regions) * model.kappa
    assert model.unit == "mm" and model.mm_per_unit == 100
    assert model.trained
    V, F = ledvae.read_mesh(str(work / "model" / "template.ply"))
    assert model.faces.shape == F.shape and (model.faces == F).all()
    assert model.mean_shape.shape == V.shape and model.mean_shape.dtype == np.float64


def test_encode_equals_the_command_line(work, model):
    rows = read_csv(work / "codes.csv")
    expected = codes_of(rows, model.latent_names)
    files = meshes_of(work)
    assert [r["subject"] for r in rows] == [f.stem for f in files]
    one_by_one = np.array([model.encode(ledvae.read_mesh(str(f))[0]) for f in files])
    stacked = model.encode(np.stack([ledvae.read_mesh(str(f))[0] for f in files]))
    # The CSV holds 9 significant digits.
    np.testing.assert_allclose(one_by_one, expected, rtol=1e-8, atol=1e-8)
    np.testing.assert_array_equal(stacked, one_by_one)


def test_mu_codes_equal_the_command_line(work, model):
    run("encode", "--model", work / "model", "--codes", "mu", "--scans", work / "pop" / "meshes", "--out", work / "mu.csv")
    expected = codes_of(read_csv(work / "mu.csv"), model.latent_names)
    got = model.encode(np.stack([ledvae.read_mesh(str(f))[0] for f in meshes_of(work)]), codes="mu")
    np.testing.assert_allclose(got, expected, rtol=1e-8, atol=1e-8)


def test_decode_and_generate_equal_the_command_line(work, model):
    run("generate", "--model", work / "model", "--codes", work / "codes.csv", "--out", work / "decoded")
    codes = codes_of(read_csv(work / "codes.csv"), model.latent_names)
    decoded = model.decode(codes)
    assert decoded.shape == (len(codes), model.mean_shape.shape[0], 3)
    for i, f in enumerate(meshes_of(work)):
        written = ledvae.read_mesh(str(work / "decoded" / f.name))[0]  # float32 in the PLY
        np.testing.assert_allclose(decoded[i], written, rtol=1e-6, atol=1e-6)
    np.testing.assert_array_equal(model.decode(codes[0]), decoded[0])
    run("generate", "--model", work / "model", "--random", 3, "--seed", 5, "--truncation", 0.7, "--out", work / "random")
    generated = model.generate(3, seed=5, truncation=0.7)
    for i in range(3):
        written = ledvae.read_mesh(str(work / "random" / f"random_{i:05d}.ply"))[0]
        np.testing.assert_allclose(generated[i], written, rtol=1e-6, atol=1e-6)
    np.testing.assert_array_equal(model.decode(model.random_codes(3, seed=5, truncation=0.7)), generated)


def test_register_equals_the_command_line(work, model):
    run("register", "--model", work / "model", "--scans", work / "scans", "--out", work / "reg", "--threads", 2)
    V, F = ledvae.read_mesh(str(work / "scans" / "raw.ply"))
    r = model.register(V, F, name="raw", threads=2)
    written = ledvae.read_mesh(str(work / "reg" / "raw.ply"))[0]  # float32
    np.testing.assert_allclose(r["vertices"], written, rtol=1e-6, atol=1e-6)
    assert r["faces"].shape == model.faces.shape
    row = read_csv(work / "reg" / "registration.csv")[0]
    for key in ["scale", "rigid_residual", "pose_inlier_share", "distance_mean", "distance_median", "distance_p95", "support_share"]:
        column = next(c for c in row if c == key or c.startswith(key + "_"))
        assert abs(r["row"][key] - float(row[column])) <= 0.5e-4 + 1e-12, key  # the CSV's four or six decimals
    assert r["row"]["scan_vertices"] == int(row["scan_vertices"])
    regions = read_csv(work / "reg" / "regions.csv")
    assert [g["region"] for g in r["regions"]] == [g["region"] for g in regions]
    for mine, theirs in zip(r["regions"], regions):
        assert mine["reliable"] == (theirs["reliable"] == "1")
        assert abs(mine["support_share"] - float(theirs["support_share"])) <= 0.5e-4
    assert r["supported"].dtype == np.bool_ and r["supported"].shape == (len(written),)
    assert r.vertices is r["vertices"] and "row" in r and set(r.as_dict()) == set(r.keys())
    with pytest.raises(AttributeError):
        r.no_such_part
    assert r["fit_distance"].shape == (len(written),) and r["unit"] == "mm"
    # The same options give the same registration again (the registrar is kept between calls).
    np.testing.assert_array_equal(model.register(V, F, name="raw", threads=2)["vertices"], r["vertices"])


def write_groups(work):
    path = work / "groups.csv"
    with open(path, "w") as f:
        f.write("subject,group,age\n")
        for i, mesh in enumerate(meshes_of(work)):
            f.write(f"{mesh.stem},{'a' if i % 2 else 'b'},{20 + (i * 7) % 13}\n")
    return path


def study_summary(folder):
    summary = json.loads((folder / "summary.json").read_text())
    for key in ["command_line", "created", "seconds", "ledvae_version", "host"]:
        summary.get("header", {}).pop(key, None)
        summary.pop(key, None)
    return summary


def without_provenance(summary):
    summary = dict(summary)
    for key in ["results", "folder", "z"]:
        summary.pop(key, None)
    for key in ["command_line", "created", "seconds", "ledvae_version", "host"]:
        summary.pop(key, None)
        if isinstance(summary.get("header"), dict):
            summary["header"] = {k: v for k, v in summary["header"].items() if k != key}
    return summary


def test_compare_equals_the_command_line(work):
    groups = write_groups(work)
    run("study", "compare", "--codes", work / "codes.csv", "--subjects", groups, "--group", "group", "--covariates", "age",
        "--permutations", 199, "--out", work / "cmp_cli")
    got = ledvae.compare(codes=work / "codes.csv", subjects=groups, group="group", covariates=["age"], permutations=199,
                         out=work / "cmp_py")
    expected = study_summary(work / "cmp_cli")
    mine = json.loads(json.dumps(without_provenance(got)))
    for key in ["regions", "significant_at_q_0.05", "levels", "test", "permutations", "covariates", "p_values"]:
        assert mine[key] == expected[key], key
    cli_rows = read_csv(work / "cmp_cli" / "results.csv")
    assert [r["region"] for r in got["results"]] == [r["region"] for r in cli_rows]
    assert got["folder"] == str(work / "cmp_py")


def test_profile_equals_the_command_line(work):
    scan = meshes_of(work)[3]
    run("study", "profile", "--model", work / "model", "--reference", work / "codes.csv", "--scan", scan, "--out", work / "prof_cli")
    got = ledvae.profile(model=work / "model", reference=work / "codes.csv", scan=scan, out=work / "prof_py")
    expected = study_summary(work / "prof_cli")
    mine = json.loads(json.dumps(without_provenance(got)))
    assert mine["regions"] == expected["regions"]
    assert mine["omnibus"] == expected["omnibus"]
    assert set(got["z"]) == {r["region"] for r in expected["regions"]}


def cli_error(*args, code):
    r = run(*args, expect=code)
    line = r.stderr.strip().splitlines()[-1]
    return line.split(": error: ", 1)[1] if ": error: " in line else line.split(": ", 1)[1]


def test_bad_input_raises_the_message_the_command_prints(work, model):
    broken = work / "broken_codes.csv"
    broken.write_text("subject,nothing\nx,1\n")
    groups = write_groups(work)
    message = cli_error("study", "compare", "--codes", broken, "--subjects", groups, "--group", "group", "--out", work / "c1", code=3)
    with pytest.raises(ledvae.BadInput) as caught:
        ledvae.compare(codes=broken, subjects=groups, group="group", out=work / "c2")
    assert str(caught.value) == message and caught.value.exit_code == 3
    usage = cli_error("study", "compare", "--codes", work / "codes.csv", "--subjects", groups, "--group", "group",
                      "--permutations", "many", "--out", work / "c3", code=2)
    with pytest.raises(ledvae.UsageError) as caught:
        ledvae.compare(codes=work / "codes.csv", subjects=groups, group="group", permutations="many", out=work / "c4")
    assert str(caught.value) == usage and caught.value.exit_code == 2
    usage = cli_error("register", "--model", work / "model", "--scans", work / "scans", "--out", work / "r2", "--features", "maybe", code=2)
    V, F = ledvae.read_mesh(str(work / "scans" / "raw.ply"))
    with pytest.raises(ledvae.UsageError) as caught:
        model.register(V, F, features="maybe")
    assert str(caught.value) == usage
    with pytest.raises(ledvae.UsageError, match="unrecognised option '--colour'"):
        model.register(V, F, colour=True)
    with pytest.raises(ledvae.BadInput, match="missing.ply"):
        ledvae.read_mesh(str(work / "missing.ply"))
    assert issubclass(ledvae.BadInput, ledvae.Error) and issubclass(ledvae.Error, RuntimeError)


def test_wrong_dtypes_shapes_and_layouts_raise_or_convert_never_crash(work, model):
    V = ledvae.read_mesh(str(meshes_of(work)[0]))[0]
    reference = model.encode(V)
    np.testing.assert_array_equal(model.encode(np.asfortranarray(V)), reference)      # not C-contiguous
    np.testing.assert_array_equal(model.encode(np.ascontiguousarray(V.T).T), reference)
    doubled = np.repeat(V, 2, axis=0)[::2]                                            # a strided view
    assert not doubled.flags["C_CONTIGUOUS"] or doubled.base is not None
    np.testing.assert_array_equal(model.encode(doubled), reference)
    np.testing.assert_allclose(model.encode(V.astype(np.float32)), model.encode(V.astype(np.float32).astype(np.float64)))
    for bad in [V[:, :2], V[:-1], V.reshape(-1), np.array([["a", "b", "c"]] * len(V)), "not an array", None, [[1, 2, 3]]]:
        with pytest.raises(ledvae.Error):
            model.encode(bad)
    with pytest.raises(ledvae.BadInput, match="vertices"):
        model.encode(V[:-1] if False else np.zeros((len(V) + 1, 3)))
    with pytest.raises(ledvae.UsageError, match="shape"):
        model.decode(np.zeros((2, model.latent_size + 1)))
    with pytest.raises(ledvae.UsageError, match="non-finite"):
        model.decode(np.full(model.latent_size, np.nan))
    scan, faces = ledvae.read_mesh(str(work / "scans" / "raw.ply"))
    bad_faces = faces.copy()
    bad_faces[7, 1] = len(scan) + 5
    with pytest.raises(ledvae.BadInput, match="face 7 refers to vertex"):
        model.register(scan, bad_faces)
    with pytest.raises(ledvae.BadInput, match="times the size"):
        model.register(scan * 1000, faces)
    with pytest.raises(ledvae.UsageError, match="for files on the command line"):
        model.encode(V, skip_bad=True)


@pytest.mark.skipif(not os.environ.get("DISPLAY"), reason="rendering needs an X display (xvfb-run)")
def test_render_returns_the_image(work, model):
    image = ledvae.render(model.mean_shape, model.faces, width=320, height=240)
    assert image.shape == (240, 320, 3) and image.dtype == np.uint8
    corner, centre = image[2, 2], image[120, 160]
    assert (image[0:5, 0:5] == corner).all()               # background
    assert (centre != corner).any()                        # the mesh in the middle
    field = model.mean_shape[:, 1] - model.mean_shape[:, 1].min()
    coloured = ledvae.render(model.mean_shape, model.faces, field=field, width=320, height=240, title="height")
    assert np.abs(coloured.astype(int) - image.astype(int)).sum() > 0
    with pytest.raises(ledvae.UsageError, match="field"):
        ledvae.render(model.mean_shape, model.faces, field=field[:-1])
