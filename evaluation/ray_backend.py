"""Episodes as Ray tasks (``--backend ray``; :func:`run_ray`), the cluster counterpart of the local
:mod:`~astarlab.evaluation.pool`.

Ray is imported only here and only when :func:`run_ray` runs, so a local evaluation never loads it.

* **Where.** ``address`` (``--ray-address``) connects to a running cluster (``ray start --head`` /
  ``ray up`` / KubeRay); without it a local Ray instance is started for the run (and shut down after).
  Every node needs the same astarlab installed (the image or the venv the nodes were started from).
* **Tasks.** One Ray task per episode (1 CPU each). A Ray worker process is reused from task to task,
  so it compiles / loads numba's kernels once (:func:`~astarlab.evaluation.runner.warm_up` runs inside
  each task and is a no-op after the first), with one BLAS / torch thread
  (:func:`~astarlab.evaluation.pool.worker_init`). At most twice the cluster's CPUs are in flight; each
  result goes to ``on_result`` the moment it arrives (the run journal), so an interrupted cluster run
  keeps what finished and ``--resume`` works as for a local run.
* **Files.** The bytes of the files a task names travel with it (:func:`collect_files`): a
  ``ros:<map.yaml>`` scenario (the YAML and its image) and an agent's ``path=`` / ``vecnormalize=``
  file or folder (a model zip with the ``vecnormalize.pkl`` / ``policy_config.json`` beside it, or a
  whole checkpoint folder). They are put once into Ray's object store; a worker writes them into
  ``<tmp>/astarlab-ray/<content hash>/`` (:func:`materialise`, once per process) and runs the task with
  its paths rewritten there (:func:`rewrite_task`); the row's ``scenario`` keeps the driver's name.
  Nothing is needed on the other nodes' disks and no ``runtime_env`` working dir is uploaded.
* **Faults.** A worker (or node) that dies mid-episode costs only that episode: Ray retries the task
  once (``max_retries=1``, like the local pool's one retry on a fresh worker), then it is an ``error``
  row ``WorkerDied: ...``. With ``timeout`` a task is cancelled (force) once it has held a CPU for more
  than twice ``timeout`` (its warm-up and then its episode, each ``timeout`` as in the local pool) and
  is an ``error`` row ``Timeout: ...``. An interrupt cancels every task in flight and propagates.
* **Placement.** :data:`LAST_PLACEMENT` maps each finished task's ``order`` to ``(node id, pid)`` of
  the worker that ran it (kept out of the rows, which stay identical to a local run's); a summary
  line goes to stderr.
* **Results and videos** come back through Ray's object store: the row and trajectory, and a
  ``--video`` episode's mp4 as bytes (written on the worker's node into a temp file, then by the driver
  where a local run puts it).
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib.util
import os
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import yaml

from .common import EvaluationError

BACKENDS = ("local", "ray")
RAY_MISSING = "--backend ray needs Ray, which is not installed: pip install 'astarlab[ray]' (ray[default])"
#: Agent parameters that name a file or folder on the driver (shipped to the workers).
PATH_PARAMS = ("path", "vecnormalize")
#: Files looked for next to a model zip (shipped with it).
MODEL_SIBLINGS = ("vecnormalize.pkl", "policy_config.json")
#: Seconds between the driver's checks for finished tasks and timeouts.
POLL_S = 0.2
#: order -> (node id, worker pid) of the last :func:`run_ray`.
LAST_PLACEMENT: dict[int, tuple[str, int]] = {}
_MATERIALISED: dict[str, dict[str, str]] = {}


def ray_available() -> bool:
    """Whether Ray can be imported (without importing it)."""
    return importlib.util.find_spec("ray") is not None


def check_backend(backend, ray_address=None) -> None:
    """Raise :class:`EvaluationError` for an unknown backend, an address without Ray, or Ray missing."""
    if backend not in BACKENDS:
        raise EvaluationError(f"backend must be one of {list(BACKENDS)}, got {backend!r}")
    if ray_address is not None and backend != "ray":
        raise EvaluationError(f"ray_address ({ray_address!r}) needs backend 'ray', got backend {backend!r}")
    if ray_address is not None and (not isinstance(ray_address, str) or not ray_address.strip()):
        raise EvaluationError(
            f"ray_address must be a non-empty string such as '127.0.0.1:6379', got {ray_address!r}"
        )
    if backend == "ray" and not ray_available():
        raise EvaluationError(RAY_MISSING)


# ================================================================================================ files
def _map_files(yaml_path: Path) -> dict[str, bytes]:
    """A ROS map's YAML (its ``image`` made relative) and image, keyed by their names in the bundle."""
    meta = yaml.safe_load(yaml_path.read_text())
    if not isinstance(meta, dict) or "image" not in meta:
        return {yaml_path.name: yaml_path.read_bytes()}
    image = Path(str(meta["image"])).expanduser()
    image = image if image.is_absolute() else yaml_path.parent / image
    meta["image"] = image.name
    return {yaml_path.name: yaml.safe_dump(meta).encode(), image.name: image.read_bytes()}


def _path_files(path: Path) -> tuple[dict[str, bytes], str]:
    """The files to ship for an agent's path parameter, and the path's name inside the bundle item."""
    if path.is_dir():
        files = {str(p.relative_to(path)): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}
        return files, "."
    files = {path.name: path.read_bytes()}
    nested = [path.parent / path.stem / MODEL_SIBLINGS[0], path.parent / "AStarLab-v0" / MODEL_SIBLINGS[0]]
    for sib in [path.parent / n for n in MODEL_SIBLINGS] + nested:
        if sib.is_file() and sib != path:
            files[str(sib.relative_to(path.parent))] = sib.read_bytes()
    return files, path.name


def collect_files(tasks) -> dict[str, tuple[dict[str, bytes], str]]:
    """The driver-side files ``tasks`` name: ``{original string: (files {relative name: bytes}, name of
    the original inside them)}`` for each ``ros:`` map and each agent ``path=``/``vecnormalize=`` string
    that is an existing file or folder. Unreadable files are left out (the episode then reports them)."""
    items: dict[str, tuple[dict[str, bytes], str]] = {}
    for task in tasks:
        if task.scenario.startswith("ros:") and task.scenario not in items:
            try:
                yaml_path = Path(task.scenario[4:]).expanduser()
                items[task.scenario] = (_map_files(yaml_path), yaml_path.name)
            except (OSError, yaml.YAMLError):
                pass
        for key, value in task.spec.params:
            if key in PATH_PARAMS and isinstance(value, (str, os.PathLike)) and str(value) not in items:
                path = Path(value).expanduser()
                if path.exists():
                    try:
                        items[str(value)] = _path_files(path)
                    except OSError:
                        pass
    return items


def bundle_key(items: dict) -> str:
    """A content hash of :func:`collect_files`' result (the folder name the workers write it to)."""
    h = hashlib.sha256()
    for original in sorted(items):
        files, inner = items[original]
        h.update(f"{original}\0{inner}\0".encode())
        for name in sorted(files):
            h.update(name.encode() + b"\0" + hashlib.sha256(files[name]).digest())
    return h.hexdigest()[:20]


def materialise(key: str, items: dict, root=None) -> dict[str, str]:
    """Write ``items`` (:func:`collect_files`) under ``<root>/<key>/`` (``root`` defaults to
    ``<tmp>/astarlab-ray``), once per process and key; returns ``{original string: local path}``."""
    if key in _MATERIALISED and root is None:
        return _MATERIALISED[key]
    base = Path(root if root is not None else Path(tempfile.gettempdir()) / "astarlab-ray") / key
    mapping = {}
    for i, original in enumerate(sorted(items)):
        files, inner = items[original]
        item_dir = base / str(i)
        for name, data in files.items():
            target = item_dir / name
            target.parent.mkdir(parents=True, exist_ok=True)
            tmp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
            tmp.write_bytes(data)
            os.replace(tmp, target)  # atomic: two workers on one node may write the same file
        local = str((item_dir / inner).resolve())
        mapping[original] = "ros:" + local if original.startswith("ros:") else local
    if root is None:
        _MATERIALISED[key] = mapping
    return mapping


def rewrite_task(task, mapping: dict[str, str]):
    """``task`` with its ``ros:`` scenario and agent path parameters pointing into ``mapping``."""
    params = tuple(
        (k, mapping.get(str(v), v) if k in PATH_PARAMS and isinstance(v, (str, os.PathLike)) else v)
        for k, v in task.spec.params
    )
    spec = dataclasses.replace(task.spec, params=params)
    return dataclasses.replace(task, spec=spec, scenario=mapping.get(task.scenario, task.scenario))


# ================================================================================================ tasks
def remote_episode(task, fn, key: str, items: dict):
    """The body of one Ray task: files in place, the episode run by ``fn`` (the runner's ``run_task``),
    the row's scenario named as on the driver; returns ``(result, node id, pid)``."""
    import ray

    from .pool import worker_init

    worker_init()
    local = rewrite_task(task, materialise(key, items)) if items else task
    video, data = getattr(task, "video", None), None
    if video:  # written on this node, sent back as bytes
        tmp = Path(tempfile.mkdtemp(prefix="astarlab-ray-video-")) / Path(video).name
        local = dataclasses.replace(local, video=str(tmp))
    order, row, traj = fn(local)
    row["scenario"] = task.scenario
    if video and tmp.is_file():
        data = tmp.read_bytes()
        tmp.unlink()
    if video:
        tmp.parent.rmdir()
    return (order, row, traj), ray.get_runtime_context().get_node_id(), os.getpid(), data


def _connect(ray, address: str | None, num_cpus: int | None) -> bool:
    """Connect to ``address`` or start a local instance; False if Ray was already initialised."""
    if ray.is_initialized():
        return False
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    env = {"env_vars": {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}}
    try:
        if address:
            ray.init(address=address, runtime_env=env, log_to_driver=False)
        else:
            ray.init(num_cpus=num_cpus, include_dashboard=False, runtime_env=env, log_to_driver=False)
    except Exception as exc:  # noqa: BLE001 -- ConnectionError, RuntimeError, ValueError, ...
        where = f"the Ray cluster at {address!r}" if address else "a local Ray instance"
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        raise EvaluationError(f"--backend ray: cannot connect to {where}: {first}") from None
    return True


def _failure(ray, exc: BaseException, timeout) -> str:
    if isinstance(exc, ray.exceptions.TaskCancelledError):
        return f"Timeout: timeout after {timeout:g} s (the Ray task was cancelled)"
    if isinstance(exc, ray.exceptions.RayTaskError):
        cause = exc.cause if exc.cause is not None else exc
        return f"{type(cause).__name__}: {(str(cause).strip().splitlines() or [''])[0]}"
    first = (str(exc).strip().splitlines() or [""])[0]
    return f"WorkerDied: the Ray worker died twice running this episode ({type(exc).__name__}: {first})"


class _Driver:
    """Submits tasks (at most ``limit`` in flight), hands results over as they arrive, ends timeouts."""

    def __init__(self, ray, remote, args, timeout, on_result, on_error):
        self.ray, self.remote, self.args, self.timeout = ray, remote, args, timeout
        self.on_result, self.on_error = on_result, on_error
        self.cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))
        self.inflight: dict = {}  # ref -> [task, time it got a CPU or None]
        self.cancelled: set = set()

    def _start_clocks(self) -> None:
        now = time.monotonic()
        for entry in list(self.inflight.values())[: self.cpus]:
            entry[1] = now if entry[1] is None else entry[1]

    def _finish(self, ref) -> None:
        task, _ = self.inflight.pop(ref)
        try:
            result, node, pid, video = self.ray.get(ref)
        except Exception as exc:  # noqa: BLE001 -- a Ray error: crashed worker, cancelled, ...
            self.on_error(task, _failure(self.ray, exc, self.timeout))
            return
        if video is not None:
            Path(task.video).write_bytes(video)
        LAST_PLACEMENT[task.order] = (node, pid)
        self.on_result(task, result)

    def _check_timeouts(self) -> None:
        if not self.timeout:
            return
        now = time.monotonic()
        for ref, (_task, t0) in list(self.inflight.items()):
            if t0 is not None and now - t0 > 2 * self.timeout and ref not in self.cancelled:
                self.cancelled.add(ref)
                self.ray.cancel(ref, force=True)

    def run(self, tasks) -> None:
        pending = list(reversed(tasks))
        try:
            while pending or self.inflight:
                while pending and len(self.inflight) < 2 * self.cpus:
                    task = pending.pop()
                    self.inflight[self.remote.remote(task, *self.args)] = [task, None]
                self._start_clocks()
                ready, _ = self.ray.wait(list(self.inflight), num_returns=1, timeout=POLL_S)
                for ref in ready:
                    self._finish(ref)
                self._check_timeouts()
        except BaseException:
            for ref in self.inflight:
                self.ray.cancel(ref, force=True)
            raise


def run_ray(tasks, fn, address: str | None, timeout: float | None, on_result, on_error,
            num_cpus: int | None = None) -> None:  # fmt: skip
    """Run ``fn(task)`` for every task as a Ray task (see the module doc); ``on_result(task, result)``
    gets each result as it arrives, ``on_error(task, message)`` each task Ray could not finish.
    ``address`` None starts a local Ray instance with ``num_cpus`` CPUs (None: all)."""
    tasks = list(tasks)
    if not tasks:
        return
    if not ray_available():
        raise EvaluationError(RAY_MISSING)
    import ray

    LAST_PLACEMENT.clear()
    items = collect_files(tasks)
    started = _connect(ray, address, num_cpus)
    try:
        remote = ray.remote(remote_episode).options(num_cpus=1, max_retries=1, retry_exceptions=False)
        args = (fn, bundle_key(items), ray.put(items))
        _Driver(ray, remote, args, timeout, on_result, on_error).run(tasks)
    finally:
        if started:
            ray.shutdown()
        _report_placement()


def _report_placement() -> None:
    nodes = Counter(node for node, _pid in LAST_PLACEMENT.values())
    if nodes:
        parts = ", ".join(f"{node[:12]}: {n}" for node, n in sorted(nodes.items()))
        print(f"astarlab-evaluate: ray: {sum(nodes.values())} episode(s) on {len(nodes)} node(s) ({parts})",
              file=sys.stderr)  # fmt: skip
