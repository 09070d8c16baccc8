"""Plan many objects on a Ray cluster (``pip install .[ray]``).

:func:`plan_many` runs one Ray task per object and appends one line per object to a JSONL file:
the line ``quadgrasp plan ... --jsonl`` writes for the same mesh (both are built by the same Rust
code). Objects already in the file are skipped, so an interrupted batch is resumed by running it
again; an object that fails gets an error line and the others go on.
"""

from __future__ import annotations

import json
import os
import re
import sys
import time
from typing import Any, Dict, Iterable, List, Optional, Tuple, Union

from . import Object, _native, _count, _vec3, grasp_arrays

_OPTIONS = {
    "mu": 0.36,
    "top": 10,
    "com": None,
    "position": "exact",
    "contacts": "optimized",
    "backend": "auto",
    "inset": 0.05,
    "time_limit": 3.0,
    "approximate": "auto",
    "repair": False,
    "grasps": None,
    "grasp_distance": 0.02,
    "rank_by": None,
}


def _plan_task(key: str, path: Optional[str], obj: Optional[Object], options: Dict[str, Any], threads: int) -> str:
    # the core's rayon pool is sized on its first use in this worker: keep it to the task's CPUs
    os.environ.setdefault("RAYON_NUM_THREADS", str(threads))
    native = obj._native if obj is not None else None
    return _native.plan_record(key, path, native, **options)


def _items(paths_or_objects: Iterable[Union[str, "os.PathLike[str]", Object]]) -> List[Tuple[str, Optional[str], Optional[Object]]]:
    items: List[Tuple[str, Optional[str], Optional[Object]]] = []
    for x in paths_or_objects:
        if isinstance(x, Object):
            items.append((x.name, None, x))
        else:
            items.extend((k, k, None) for k in _native.expand_inputs([os.fspath(x)]))
    seen = set()
    unique = []
    for it in items:
        if it[0] in seen:
            if it[2] is not None:
                raise ValueError(f"two objects are named {it[0]!r}: the JSONL keys objects by name")
            continue  # a mesh named twice is planned once, as the CLI does
        seen.add(it[0])
        unique.append(it)
    return unique


def _done_keys(out: str) -> set:
    """Keys recorded in ``out``; a torn last line (the writer was killed mid-line) is cut off."""
    try:
        with open(out, "rb") as f:
            data = f.read()
    except FileNotFoundError:
        return set()
    if data and not data.endswith(b"\n"):
        keep = data.rfind(b"\n") + 1
        with open(out, "r+b") as f:
            f.truncate(keep)
        data = data[:keep]
    done = set()
    for line in data.splitlines():
        try:
            v = json.loads(line)
        except ValueError:
            continue
        if isinstance(v, dict) and isinstance(v.get("mesh"), str):
            done.add(v["mesh"])
    return done


class _Progress:
    def __init__(self, total: int, enabled: bool):
        self.total, self.done, self.failed = total, 0, 0
        self.enabled = enabled
        self.start = time.monotonic()
        self.tty = sys.stderr.isatty()

    def step(self, key: str, ok: bool) -> None:
        self.done += 1
        self.failed += not ok
        if not self.enabled:
            return
        rate = self.done / max(time.monotonic() - self.start, 1e-9)
        eta = (self.total - self.done) / rate if rate > 0 else float("inf")
        msg = f"[{self.done}/{self.total}] {self.failed} failed, {rate:.2f}/s, ETA {eta:.0f} s  {key}"
        print(("\r" + msg[:120].ljust(120)) if self.tty else msg, end="" if self.tty else "\n", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.enabled and self.tty:
            print(file=sys.stderr)


def _append(fd: int, line: str) -> None:
    data = (line + "\n").encode()
    while data:  # one write per line in practice; a short write is finished, never interleaved
        data = data[os.write(fd, data):]


def npz_name(key: str) -> str:
    """The file name ``plan_many(..., npz=DIR)`` gives the arrays of the object keyed ``key``."""
    return re.sub(r"[^A-Za-z0-9._-]", "_", key) + ".npz"


def _write_npz(folder: str, key: str, record: Dict[str, Any]) -> None:
    import numpy as np

    path = os.path.join(folder, npz_name(key))
    tmp = path + ".tmp.npz"
    np.savez_compressed(tmp, **grasp_arrays(record))
    os.replace(tmp, path)  # no torn file after a kill


def plan_many(
    paths_or_objects: Iterable[Union[str, "os.PathLike[str]", Object]],
    out: str = "results.jsonl",
    address: Optional[str] = None,
    *,
    num_cpus: int = 1,
    ordered: bool = True,
    progress: bool = True,
    shard: Optional[str] = None,
    init_kwargs: Optional[Dict[str, Any]] = None,
    npz: Optional[Union[str, "os.PathLike[str]"]] = None,
    **options: Any,
) -> Dict[str, int]:
    """Plans every object on Ray and appends one ``plan --jsonl`` line per object to ``out``.

    ``paths_or_objects``: mesh files, folders or glob patterns (expanded as the CLI does) and/or
    :class:`quadgrasp.Object` (keyed by ``name``). ``address``: the cluster (``"auto"`` inside one,
    ``"ray://head:10001"`` from outside); a local instance when ``None``. ``options``: those of
    :meth:`Object.plan` (``time_limit``, ``approximate`` included), and ``repair`` (a mesh file
    whose surface is not one closed solid is planned as it stands, as :func:`quadgrasp.load`'s). ``num_cpus``: CPUs per task. ``ordered``: lines in input order (as the
    CLI writes them) rather than as tasks finish. ``shard``: ``"I/N"``, as the CLI's ``--shard``.
    ``grasps=K`` (with ``grasp_distance``, ``rank_by``): K distinct grasps per object, as
    :meth:`Object.plan`. ``npz``: a folder; each planned object's grasps are also written there as
    :func:`quadgrasp.grasp_arrays` in ``<key>.npz`` (the key with every character but letters, digits,
    ``.``, ``-`` and ``_`` made ``_``).
    Returns the numbers of objects planned, failed (error lines) and skipped (already in ``out``).
    """
    try:
        import ray
    except ImportError as e:  # pragma: no cover - exercised only without ray
        raise ImportError("quadgrasp.ray needs Ray: pip install 'quadgrasp[ray]'") from e
    unknown = set(options) - set(_OPTIONS)
    if unknown:
        raise TypeError(f"unknown plan options: {', '.join(sorted(unknown))} (known: {', '.join(_OPTIONS)})")
    opts = {**_OPTIONS, **options}
    opts["mu"], opts["inset"] = float(opts["mu"]), float(opts["inset"])
    if opts["time_limit"] is not None:
        opts["time_limit"] = float(opts["time_limit"])
    opts["top"] = _count(opts["top"], "top")
    opts["com"] = _vec3(opts["com"], "com")
    opts["grasps"] = None if opts["grasps"] is None else _count(opts["grasps"], "grasps")
    opts["grasp_distance"] = float(opts["grasp_distance"])
    npz_dir = None if npz is None else os.fspath(npz)
    if npz_dir is not None:
        os.makedirs(npz_dir, exist_ok=True)
    _native.check_plan_options(opts["position"], opts["contacts"])
    threads = _count(num_cpus, "num_cpus") or 1

    items = _items(paths_or_objects)
    if shard is not None:
        items = [it for it in items if _native.shard_contains(it[0], shard)]
    out = os.fspath(out)
    done = _done_keys(out)
    todo = [it for it in items if it[0] not in done]
    skipped = len(items) - len(todo)

    if not ray.is_initialized():
        ray.init(address=address, **(init_kwargs or {}))
    task = ray.remote(num_cpus=threads, max_retries=1)(_plan_task)
    refs = [task.remote(key, path, obj, opts, threads) for key, path, obj in todo]
    index = {ref: i for i, ref in enumerate(refs)}
    results: Dict[int, str] = {}
    written = 0
    bar = _Progress(len(todo), progress)
    fd = os.open(out, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        pending = list(refs)
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            if pending:  # and whatever else has finished meanwhile, without waiting
                more, pending = ray.wait(pending, num_returns=len(pending), timeout=0)
                ready += more
            for ref in ready:
                i = index[ref]
                try:
                    line = ray.get(ref)
                except ray.exceptions.RayError as e:  # a crashed worker, a lost node: this object's error
                    line = _native.error_record(todo[i][0], f"ray task failed: {e}")
                results[i] = line
                record = json.loads(line)
                if npz_dir is not None and record.get("ok") is True:
                    _write_npz(npz_dir, todo[i][0], record)
                bar.step(todo[i][0], record.get("ok") is True)
            if not ordered:
                for i in sorted(results):
                    _append(fd, results.pop(i))
            while written in results:  # the finished prefix, in input order
                _append(fd, results.pop(written))
                written += 1
    finally:
        os.close(fd)
        bar.close()
    return {"planned": len(todo) - bar.failed, "failed": bar.failed, "skipped": skipped}
