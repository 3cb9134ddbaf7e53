"""Fault injection on the cache (issue #20): every damage heals, nothing crashes.

Each case damages a real cache the toy pipeline wrote (or kills a writer, or races two),
then checks that ``cache verify`` sees the damage, that the next run replaces the entry by
the recomputed one with one warning, and that the cache verifies clean afterwards.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from propcover.core.cache import Cache
from propcover.core.dag import build_pipeline
from propcover.core.runner import Runner
from toy_cli import TOY_ARGS, cli

HERE = Path(__file__).parent
SPEC = {"nodes": {
    "source": {"family": "toy_source"},
    "square": {"family": "toy_square", "inputs": {"vector": "source.vector"}},
    "total": {"family": "toy_sum", "inputs": {"vector": "square.vector"}},
}}
CFG = {"toy_source": {"plugin": "random", "n": 20_000}, "toy_square": {"plugin": "square"},
       "toy_sum": {"plugin": "sum"}}


def run(root: Path):
    return Runner(build_pipeline(SPEC, CFG), Cache(root)).run()


def outputs(res) -> dict:
    return {n: r.outputs for n, r in res.nodes.items()}


def error_lines(stderr: str) -> list[str]:
    return [ln for ln in stderr.splitlines() if ln.startswith("error:")]


# ------------------------------------------------------------------ damaged entries
def _manifest(d: Path) -> dict:
    return json.loads((d / "manifest.json").read_text())


def _flip(p: Path) -> None:
    data = bytearray(p.read_bytes())
    data[len(data) // 2] ^= 0xFF
    p.write_bytes(bytes(data))


DAMAGE = {
    "missing manifest": lambda d: (d / "manifest.json").unlink(),
    "manifest names another key": lambda d: (d / "manifest.json").write_text(
        json.dumps({**_manifest(d), "key": "0" * 64})),
    "manifest not JSON": lambda d: (d / "manifest.json").write_text("{not json"),
    "manifest without outputs": lambda d: (d / "manifest.json").write_text(
        json.dumps({k: v for k, v in _manifest(d).items() if k != "outputs"})),
    "missing port file": lambda d: (d / "vector.npz").unlink(),
    "altered port file": lambda d: _flip(d / "vector.npz"),
    "truncated port file": lambda d: (d / "vector.npz").write_bytes((d / "vector.npz").read_bytes()[:100]),
    "altered port metadata": lambda d: (d / "vector.json").write_text(
        (d / "vector.json").read_text().replace('"square"', '"cube"')),
    "empty entry folder": lambda d: [f.unlink() for f in d.iterdir()],
}
EXPECT = {
    "missing manifest": "entry folder without manifest.json",
    "manifest names another key": "the manifest names key '000",
    "manifest not JSON": "the manifest is not valid JSON",
    "manifest without outputs": "no well-formed 'outputs' table",
    "missing port file": "vector: No such file or directory",
    "altered port file": "file hash does not match the manifest",
    "truncated port file": "file hash does not match the manifest",
    "altered port metadata": "file hash does not match the manifest",
    "empty entry folder": "entry folder without manifest.json",
}


@pytest.mark.parametrize("kind", list(DAMAGE))
def test_a_damaged_entry_is_detected_and_replaced_by_the_recomputed_one(tmp_path, kind):
    first = run(tmp_path / "cache")
    cache = Cache(tmp_path / "cache")
    key = first.nodes["square"].key
    DAMAGE[kind](cache.entry_dir(key))
    bad = cache.verify()
    assert [k for k, _ in bad] == [key] and EXPECT[kind] in bad[0][1], bad
    res = run(tmp_path / "cache")  # no exception: healed
    sq = res.nodes["square"]
    assert not sq.hit and sq.reason == "corrupt"
    warns = [m for m in sq.messages if m.startswith("warning:")]
    assert len(warns) == 1 and "node 'square' is damaged and is recomputed" in warns[0] and EXPECT[kind] in warns[0]
    assert outputs(res) == outputs(first)
    assert res.nodes["total"].hit  # the recomputed output is the same, so downstream stays cached
    assert cache.verify() == [] and cache.leftovers() == []
    assert run(tmp_path / "cache").nodes["square"].hit


def test_an_entry_whose_bytes_verify_but_do_not_decode_is_damaged_too(tmp_path):
    """Consistent files and manifest, but a layout the artifact type does not have (e.g. an
    entry written by another version of a plugin whose code digest missed the change)."""
    import hashlib

    import numpy as np

    from propcover.core.artifacts import _digest_parts
    from propcover.core.hashing import canonical_json

    first = run(tmp_path / "cache")
    cache = Cache(tmp_path / "cache")
    key = first.nodes["square"].key
    d = cache.entry_dir(key)
    meta = json.loads((d / "vector.json").read_text())
    meta["layout"]["colour"], meta["values"]["colour"] = "json", "red"
    js = canonical_json(meta).encode()
    (d / "vector.json").write_bytes(js)
    with np.load(d / "vector.npz", allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    m = _manifest(d)
    m["outputs"]["vector"]["digest"] = _digest_parts(arrays, meta)
    m["outputs"]["vector"]["files"]["vector.json"] = hashlib.sha256(js).hexdigest()
    (d / "manifest.json").write_text(canonical_json(m))
    assert cache.verify() == []  # the bytes agree with the manifest ...
    assert "cannot be decoded" in cache.check(key, decode=True)  # ... but it is no Vector
    v = cli("cache", "verify", "--root", str(cache.root), cwd=tmp_path)  # imports the toy plugins
    assert v.returncode == 1 and "cannot be decoded" in v.stdout, v.stdout + v.stderr
    res = run(tmp_path / "cache")
    assert res.nodes["square"].reason == "corrupt" and outputs(res) == outputs(first)
    assert cache.check(key, decode=True) is None


def test_missing_manifest_on_the_command_line_warns_once_and_heals(toy_cli, tmp_path):
    """The issue's first row: every later run failed with OSError [Errno 39] and a traceback."""
    assert toy_cli(run_dir="r1").returncode == 0
    key = json.loads((tmp_path / "r1" / "run.json").read_text())["nodes"]["square"]["key"]
    (Cache(tmp_path / "cache").entry_dir(key) / "manifest.json").unlink()
    v = cli("cache", "verify", "--root", str(tmp_path / "cache"), cwd=tmp_path)
    assert v.returncode == 1 and f"damaged {key[:12]}: " in v.stdout and "without manifest.json" in v.stdout
    p = toy_cli(run_dir="r2")
    assert p.returncode == 0, p.stderr
    assert "Traceback" not in p.stderr and "Errno" not in p.stderr
    warns = [ln for ln in p.stderr.splitlines() if "warning" in ln.lower()]
    assert len(warns) == 1 and warns[0].startswith("warning: cache entry of node 'square' is damaged"), p.stderr
    doc = json.loads((tmp_path / "r2" / "run.json").read_text())
    assert doc["status"] == "ok" and doc["nodes"]["square"]["reason"] == "corrupt"
    v = cli("cache", "verify", "--root", str(tmp_path / "cache"), cwd=tmp_path)
    assert v.returncode == 0 and "0 damaged" in v.stdout


# --------------------------------------------------------------- killed and racing writers
KILLED_WRITER = textwrap.dedent('''
    import sys, time
    sys.path.insert(0, sys.argv[3])
    import toy_plugins  # noqa: F401
    import propcover.core.cache as cache_mod
    from propcover.core.cache import Cache
    from propcover.core.dag import build_pipeline
    from propcover.core.runner import Runner

    SPEC, CFG = {spec!r}, {cfg!r}
    real_save = cache_mod.save

    def save_then_hang(value, folder, stem):  # one port file written, then the writer "hangs"
        entry = real_save(value, folder, stem)
        if "square" in str(value.note):
            open(sys.argv[2], "w").close()
            time.sleep(600)
        return entry

    cache_mod.save = save_then_hang
    Runner(build_pipeline(SPEC, CFG), Cache(sys.argv[1])).run()
''')


def test_kill_9_during_a_node_write_leaves_no_entry_and_the_next_run_heals(tmp_path):
    script = tmp_path / "writer.py"
    script.write_text(KILLED_WRITER.replace("{spec!r}", repr(SPEC)).replace("{cfg!r}", repr(CFG)))
    mark = tmp_path / "writing"
    root = tmp_path / "cache"
    proc = subprocess.Popen([sys.executable, str(script), str(root), str(mark), str(HERE)],
                            env={**os.environ, "PYTHONPATH": str(HERE)})
    try:
        deadline = time.time() + 120
        while not mark.exists() and time.time() < deadline and proc.poll() is None:
            time.sleep(0.1)
        assert mark.exists(), "the writer never reached the square node's write"
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    cache = Cache(root)
    assert len(cache.keys()) == 1  # the source entry only: the half-written square entry is invisible
    assert cache.verify() == []
    leftovers = cache.leftovers()
    assert len(leftovers) == 1 and (leftovers[0] / "vector.npz").exists()  # the killed writer's folder
    res = run(root)
    assert res.nodes["source"].hit and not res.nodes["square"].hit and res.nodes["square"].reason == "missing"
    assert outputs(res) == outputs(run(tmp_path / "clean"))
    assert cache.verify() == [] and cache.leftovers() == []  # the next writer of the key removed it
    assert not leftovers[0].exists()


RACING_WRITER = textwrap.dedent('''
    import json, sys, time
    from pathlib import Path
    sys.path.insert(0, sys.argv[3])
    import numpy as np
    import propcover.core.cache as cache_mod
    from toy_plugins import Vector

    real_save = cache_mod.save

    def slow_save(value, folder, stem):  # widen the window in which the two writers overlap
        time.sleep(0.5)
        return real_save(value, folder, stem)

    cache_mod.save = slow_save
    go = Path(sys.argv[2])
    while not go.exists():
        time.sleep(0.01)
    m = cache_mod.Cache(sys.argv[1]).put("ab" * 32, {"doc": 1}, "node", {"vector": Vector(np.arange(1000.0), "v")}, 0.0)
    print(json.dumps({"created": m["created"], "digest": m["outputs"]["vector"]["digest"]}))
''')


def test_two_processes_writing_one_key_leave_one_good_entry(tmp_path):
    script = tmp_path / "racer.py"
    script.write_text(RACING_WRITER)
    go = tmp_path / "go"
    root = tmp_path / "cache"
    env = {**os.environ, "PYTHONPATH": str(HERE)}
    procs = [subprocess.Popen([sys.executable, str(script), str(root), str(go), str(HERE)], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    time.sleep(1.0)
    go.touch()
    results = [p.communicate(timeout=120) for p in procs]
    for p, (out, err) in zip(procs, results):
        assert p.returncode == 0, err
    docs = [json.loads(out) for out, _ in results]
    assert docs[0] == docs[1]  # the second writer waited, then kept the first one's entry
    cache = Cache(root)
    assert cache.keys() == ["ab" * 32] and cache.verify() == [] and cache.leftovers() == []
    assert not any((root / "tmp").iterdir())


def test_leftover_tmp_folders_are_found_and_removed_by_gc(tmp_path):
    run(tmp_path / "cache")
    cache = Cache(tmp_path / "cache")
    dead = cache.root / "tmp" / f"{'cd' * 32}.99999.0badf00d"  # a writer killed mid-write
    dead.mkdir(parents=True)
    (dead / "vector.npz").write_bytes(b"partial")
    trash = cache.root / "tmp" / f"trash.{'ef' * 32}.0badf00d"  # a deletion killed mid-way
    trash.mkdir()
    assert sorted(cache.leftovers()) == sorted([dead, trash])
    v = cli("cache", "verify", "--root", str(cache.root), cwd=tmp_path)
    assert v.returncode == 0 and "2 leftover folder(s)" in v.stdout
    busy = Cache(cache.root)
    with busy.computing("cd" * 32):  # a live writer holds the key's lock: its folder is not garbage
        assert cache.leftovers() == [trash]
    res = cache.gc(older_than_s=1e9)
    assert res.removed == [] and res.leftovers == 2 and not dead.exists() and not trash.exists()
    assert len(cache.keys()) == 3


# ----------------------------------------------------------------------- gc and ls
def test_gc_under_a_running_pipeline_keeps_what_it_uses(tmp_path):
    marks = tmp_path / "marks"
    marks.mkdir()
    args = ("run", *TOY_ARGS, f"cache.root={tmp_path / 'cache'}", f"hydra.run.dir={tmp_path / 'r'}",
            "executor.kind=serial", "toy_square.chunk_work_s=0.4", f"toy_square.mark_dir={marks}")
    env = {**os.environ, "PYTHONPATH": f"{HERE}{os.pathsep}{os.environ.get('PYTHONPATH', '')}",
           "PROPCOVER_PLUGIN_MODULES": "toy_plugins"}
    env.pop("PROPCOVER_CACHE", None)
    proc = subprocess.Popen([str(Path(sys.executable).parent / "propcover"), *args], cwd=tmp_path, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while not any(marks.iterdir()) and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    assert any(marks.iterdir()), "the square node never started"
    gc = cli("cache", "gc", "--root", str(tmp_path / "cache"), "--max-size", "1", cwd=tmp_path)
    assert gc.returncode == 0 and "removed 0 entries" in gc.stdout and "kept 1 in use" in gc.stdout, gc.stdout
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    doc = json.loads((tmp_path / "r" / "run.json").read_text())
    assert doc["status"] == "ok"
    cache = Cache(tmp_path / "cache")
    assert len(cache.keys()) == 4 and cache.verify() == []  # 3 nodes and the files toy_sum exported
    assert len(cache.gc(max_bytes=1).removed) == 4  # nothing in use any more


def test_ls_verify_gc_skip_foreign_folders_with_a_warning(toy_cli, tmp_path):
    assert toy_cli().returncode == 0
    objs = tmp_path / "cache" / "objects"
    key = next(p for p in objs.glob("*/*")).name
    foreign = [objs / "ab" / "abunrelated", objs / "ab" / "zz", objs / "zz", objs / "cd" / ("ab" + key[2:])]
    for p in foreign:
        p.mkdir(parents=True)
    (objs / "README").write_text("not an entry")
    (objs / "ab" / "abunrelated" / "precious.txt").write_text("keep me")
    foreign.append(objs / "README")
    root = str(tmp_path / "cache")
    for args in (("ls",), ("verify",), ("gc", "--max-size", "1"), ("ls",)):
        p = cli("cache", *args, "--root", root, cwd=tmp_path)
        assert p.returncode == 0 and "Traceback" not in p.stderr, p.stderr
        warned = [ln for ln in p.stderr.splitlines() if ln.startswith("warning: skipping ")]
        assert len(warned) == len(foreign) and all(any(str(f) in w for w in warned) for f in foreign), p.stderr
    assert "0 entries" in p.stdout  # the last ls: gc removed the three entries, nothing else
    assert all(f.exists() for f in foreign) and (objs / "ab" / "abunrelated" / "precious.txt").exists()


def test_ls_prints_human_sizes(toy_cli, tmp_path):
    assert toy_cli().returncode == 0
    p = cli("cache", "ls", "--root", str(tmp_path / "cache"), cwd=tmp_path)
    lines = p.stdout.splitlines()
    assert any(ln.split()[-4:-2] == ["1.5", "MB"] for ln in lines[1:-1]), p.stdout  # 200 000 float64
    assert lines[-1].startswith("4 entries, 3.1 MB in ")  # 3 nodes and toy_sum's exported total.txt


@pytest.mark.parametrize("args", [("--max-size", "-5"), ("--max-size=-5G",), ("--older-than=-1d",),
                                  ("--older-than", "0"), ("--older-than", "0s"), ("--max-size", "0"),
                                  ("--max-size", "nan"), ("--older-than", "inf"), ("--max-size", "5X")])
def test_gc_refuses_bad_limits_and_removes_nothing(tmp_path, args):
    run(tmp_path / "cache")
    p = cli("cache", "gc", "--root", str(tmp_path / "cache"), *args, cwd=tmp_path)
    assert p.returncode == 2, p.stdout
    assert len(error_lines(p.stderr)) == 1 and p.stderr.count("\n") == 1 and "Traceback" not in p.stderr
    assert ("--max-size" if "max" in args[0] else "--older-than") in p.stderr
    assert len(Cache(tmp_path / "cache").keys()) == 3


def test_gc_api_refuses_non_positive_limits(tmp_path):
    cache = Cache(tmp_path / "cache")
    for kw in ({"max_bytes": 0}, {"max_bytes": -5}, {"older_than_s": 0.0}, {"older_than_s": float("nan")}):
        with pytest.raises(ValueError, match="must be a positive number"):
            cache.gc(**kw)
