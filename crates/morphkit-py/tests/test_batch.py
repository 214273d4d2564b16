"""Batch jobs: the Dask example on a LocalCluster with 2 worker processes over 50 jobs (5 of
them bad), against the bindings' own warp, the CLI's `morphkit batch`, and a re-run."""

import importlib.util
import json
import os

import numpy as np
import pytest

import morphkit
from conftest import ROOT, write_txt

SCRIPT = ROOT / "examples" / "python" / "batch_warp_dask.py"

METHODS = ["affine", "tps", "mls-affine", "mls-similarity", "mls-rigid"]


def load_script():
    """The example script as a module (its tasks are `morphkit.run_job`: the workers need
    morphkit, not the script)."""
    import sys

    spec = importlib.util.spec_from_file_location("batch_warp_dask", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["batch_warp_dask"] = mod
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture
def manifest(tmp_path):
    """50 jobs on 3 small images; lines 8, 17, 26, 35, 44 are bad in 5 different ways.
    Returns (path, {line: (image, src, dst, output name, method)}, {line: message part})."""
    rng = np.random.default_rng(0)
    data = tmp_path / "data"
    data.mkdir()
    for k in range(3):
        morphkit.write_image(data / f"img{k}.png", rng.integers(0, 256, (48, 64, 3), dtype=np.uint8))
    good, bad, lines = {}, {}, []
    for i in range(50):
        line = i + 1
        src = rng.uniform(8, 40, (5, 2))
        dst = src + rng.normal(0, 2, src.shape)
        write_txt(data / f"s{i}.txt", src)
        write_txt(data / f"d{i}.txt", dst)
        job = {"image": f"img{i % 3}.png", "from": f"s{i}.txt", "to": f"d{i}.txt", "output": f"out{i}.png"}
        if i % 5:
            job["method"] = METHODS[i % 5]
        text = json.dumps(job)
        if line == 8:
            job["image"] = "missing.png"
            text = json.dumps(job)
            bad[line] = "missing.png"
        elif line == 17:
            write_txt(data / f"d{i}.txt", dst[:4])
            bad[line] = "5 source points but 4 destination points"
        elif line == 26:
            text = '{"image": "img0.png", "from": '
            bad[line] = "not JSON"
        elif line == 35:
            job["method"] = "bogus"
            text = json.dumps(job)
            bad[line] = 'method "bogus"'
        elif line == 44:
            (data / f"d{i}.txt").write_text("1 2\nthree 4\n")
            bad[line] = f"d{i}.txt"
        else:
            good[line] = (data / job["image"], src, dst, job["output"], job.get("method", "affine"))
        lines.append(text)
    path = data / "jobs.jsonl"
    path.write_text("\n".join(lines) + "\n")
    return path, good, bad


def check_outputs(out_dir, good):
    for line, (image, src, dst, name, method) in good.items():
        want = morphkit.warp(morphkit.read_image(image), src, dst, method=method)
        got = morphkit.read_image(out_dir / name)
        assert np.array_equal(got, want), f"line {line}"


def check_failures(failures, bad, manifest):
    assert [line for line, _ in failures] == sorted(bad), failures
    for line, message in failures:
        assert message.startswith(f"{manifest} line {line}: "), message
        assert bad[line] in message, (line, message)


def test_dask_batch_on_two_worker_processes(manifest, tmp_path):
    from dask.distributed import Client, LocalCluster

    path, good, bad = manifest
    script = load_script()
    out = tmp_path / "dask_out"
    out.mkdir()
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        first = script.run_batch(str(path), client, str(out))
        assert (first.done, first.skipped, len(first.failures)) == (45, 0, 5)
        check_failures(first.failures, bad, path)
        check_outputs(out, good)
        assert not [p for p in os.listdir(out) if p.endswith(".tmp")]
        stamps = {p: os.stat(out / p).st_mtime_ns for p in os.listdir(out)}
        # Idempotent: a re-run skips every output written and reports the same failures.
        again = script.run_batch(str(path), client, str(out))
        assert (again.done, again.skipped) == (0, 45) and again.failures == first.failures
        assert stamps == {p: os.stat(out / p).st_mtime_ns for p in os.listdir(out)}
        # After losing some outputs, only those are redone.
        for name in ["out0.png", "out1.png", "out2.png"]:
            os.remove(out / name)
        third = script.run_batch(str(path), client, str(out))
        assert (third.done, third.skipped) == (3, 42)
    check_outputs(out, good)


def test_the_cli_batch_gives_the_same_outputs_and_report(manifest, tmp_path, cli):
    path, good, bad = manifest
    out = tmp_path / "cli_out"
    p = cli("batch", path, "--output-dir", out, check=False)
    assert p.returncode == 2, p.stderr
    assert p.stdout.strip().splitlines()[-1] == "45 written, 0 skipped (output exists), 5 failed"
    errors = [l[len("error: "):] for l in p.stderr.splitlines() if l.startswith("error: ")]
    assert errors[-1] == "5 of 50 jobs failed (listed above)"
    failures = [(int(m.split(" line ")[1].split(":")[0]), m) for m in errors[:-1]]
    check_failures(failures, bad, path)
    check_outputs(out, good)
    # The Dask script's report is the same, line for line.
    script_out = tmp_path / "script_out"
    import subprocess
    import sys

    s = subprocess.run(
        [sys.executable, str(SCRIPT), str(path), "--workers", "2", "--output-dir", str(script_out)],
        capture_output=True, text=True,
    )
    assert s.returncode == 2, s.stderr
    assert s.stdout.strip().splitlines()[-1] == p.stdout.strip().splitlines()[-1]
    assert [l for l in s.stderr.splitlines() if l.startswith("error: ")] == [
        l for l in p.stderr.splitlines() if l.startswith("error: ")
    ]
    for name in os.listdir(out):
        assert (out / name).read_bytes() == (script_out / name).read_bytes(), name
    again = cli("batch", path, "--output-dir", out, check=False)
    assert again.stdout.strip().splitlines()[-1] == "0 written, 45 skipped (output exists), 5 failed"


def test_a_csv_manifest_holds_the_same_jobs(manifest, tmp_path):
    path, good, bad = manifest
    jsonl = morphkit.read_manifest(path)
    rows = ["output,image,from,to,method"]
    for line in path.read_text().splitlines():
        try:
            job = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(job, dict) and set(job) <= {"image", "from", "to", "output", "method"}:
            rows.append(",".join([job["output"], job["image"], job["from"], job["to"], job.get("method", "")]))
    csv = path.with_suffix(".csv")
    csv.write_text("\n".join(rows) + "\n")
    jobs = [j for j in morphkit.read_manifest(csv) if "error" not in j]
    want = [j for j in jsonl if "error" not in j]
    assert len(jobs) == len(want) >= 45
    for a, b in zip(jobs, want):
        assert {k: v for k, v in a.items() if k != "line"} == {k: v for k, v in b.items() if k != "line"}
    assert [j for j in morphkit.read_manifest(csv) if "error" in j][0]["error"].startswith(f"{csv} line ")
    done = morphkit.run_job(jobs[0], str(csv))
    assert done == "done" and morphkit.run_job(jobs[0], str(csv)) == "skipped"
