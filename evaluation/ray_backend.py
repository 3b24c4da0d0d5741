"""Episodes on Ray actors (``--backend ray``; :func:`run_ray`), the cluster counterpart of the local
:mod:`~astarlab.evaluation.pool`.

Ray is imported only here and only when :func:`run_ray` runs, so a local evaluation never loads it.

* **Where.** ``address`` (``--ray-address``) connects to a running cluster (``ray start --head`` /
  ``ray up`` / KubeRay); without it a local Ray instance is started for the run (and shut down after).
  Every node needs the same astarlab installed (the image or the venv the nodes were started from).
* **Actors.** One :class:`EpisodeRunner` actor per cluster CPU (``num_cpus=1``; at most one per
  episode), each a long-lived process that, like a local pool worker, uses one BLAS / torch thread
  (:func:`~astarlab.evaluation.pool.worker_init`) and compiles / loads the kernels and warms up each
  agent and scenario once (:func:`~astarlab.evaluation.runner.warm_up`, a no-op after the first time).
  The driver keeps :data:`DEPTH` episode calls queued on every actor (so an actor starts its next
  episode the moment one ends, without waiting for the driver) and blocks in ``ray.wait(...,
  num_returns=1)`` -- no polling sleeps. Each result goes to ``on_result`` the moment it arrives (the
  run journal), so an interrupted cluster run keeps what finished and ``--resume`` works as for a
  local run.
* **Files.** The bytes of the files a task names travel with it (:func:`collect_files`): a
  ``ros:<map.yaml>`` scenario (the YAML and its image) and an agent's ``path=`` / ``vecnormalize=``
  file or folder (a model zip with the ``vecnormalize.pkl`` / ``policy_config.json`` beside it, or a
  whole checkpoint folder). They are put once into Ray's object store; an actor fetches them once and
  writes them into ``<tmp>/astarlab-ray/<content hash>/`` (:func:`materialise`) and runs the task with
  its paths rewritten there (:func:`rewrite_task`); the row's ``scenario`` keeps the driver's name.
  Nothing is needed on the other nodes' disks and no ``runtime_env`` working dir is uploaded.
* **Faults.** An actor whose process (or node) dies costs only the episode it was running: that one
  is retried once on a fresh actor (like the local pool's one retry on a fresh worker), then it is an
  ``error`` row ``WorkerDied: ...``; the episodes that had finished on it were already handed over, and
  those queued behind the running one go back to the queue untried (calls on an actor run in order,
  so they had not started). The actors are created with ``max_restarts=0`` and ``max_task_retries=0``:
  the driver does the retrying, so it knows which episode had its retry. With ``timeout`` an episode
  running longer than ``timeout`` (twice that if its actor warms up its agent and scenario first, as
  the local pool gives the warm-up its own ``timeout``) has its actor killed and replaced and is an
  ``error`` row ``Timeout: ...``. An interrupt kills every actor and propagates. (An actor that cannot
  be placed, its cluster's CPUs busy with other work, waits; its queued episodes' timeout clocks run.)
* **Reuse.** The actors are killed at the end of :func:`run_ray`, freeing their CPUs; inside
  :func:`keep_actors` (on a connection the caller made) they stay, warm, for the next run.
* **Placement.** :data:`LAST_PLACEMENT` maps each finished task's ``order`` to ``(node id, pid)`` of
  the actor that ran it (kept out of the rows, which stay identical to a local run's); a summary
  line goes to stderr.
* **Results and videos** come back through Ray's object store: the row and trajectory, and a
  ``--video`` episode's mp4 as bytes (written on the worker's node into a temp file, then by the driver
  where a local run puts it).
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import importlib.util
import os
import sys
import tempfile
import time
from collections import Counter, deque
from pathlib import Path

import yaml

from .common import EvaluationError

BACKENDS = ("local", "ray")
RAY_MISSING = "--backend ray needs Ray, which is not installed: pip install 'astarlab[ray]' (ray[default])"
#: Agent parameters that name a file or folder on the driver (shipped to the workers).
PATH_PARAMS = ("path", "vecnormalize")
#: Files looked for next to a model zip (shipped with it).
MODEL_SIBLINGS = ("vecnormalize.pkl", "policy_config.json")
#: Calls in flight per actor: the one running and the next, already waiting on the actor.
DEPTH = 2
#: order -> (node id, worker pid) of the last :func:`run_ray`.
LAST_PLACEMENT: dict[int, tuple[str, int]] = {}
_MATERIALISED: dict[str, dict[str, str]] = {}
_KEPT: dict = {"on": False, "actors": []}  # keep_actors()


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


# =============================================================================================== actors
class EpisodeRunner:
    """The Ray actor (one per CPU, ``num_cpus=1``): a long-lived worker process that runs episodes one
    after the other, keeping what the local pool's workers keep -- compiled / loaded kernels and the
    warmed agents (:func:`~astarlab.evaluation.runner.warm_up`, once per process and agent and
    scenario) and the shipped files written once (:func:`materialise`)."""

    def __init__(self, fn):
        from .pool import worker_init

        worker_init()
        self.fn = fn

    def run(self, task, key: str, items_ref: list):
        """Run one episode: files in place, ``fn(task)`` (the runner's ``run_task``: warm-up, then the
        episode), the row's scenario named as on the driver; returns ``(result, node id, pid, mp4
        bytes or None)``. ``items_ref`` is ``[]`` or ``[ObjectRef]`` (a list, so Ray does not fetch
        the bundle for every call: it is fetched once per process and key)."""
        import ray

        local = task
        if items_ref:
            items = {} if key in _MATERIALISED else ray.get(items_ref[0])
            local = rewrite_task(task, materialise(key, items))
        video, data = getattr(task, "video", None), None
        if video:  # written on this node, sent back as bytes
            tmp = Path(tempfile.mkdtemp(prefix="astarlab-ray-video-")) / Path(video).name
            local = dataclasses.replace(local, video=str(tmp))
        order, row, traj = self.fn(local)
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


def _failure(exc: BaseException) -> str:
    """The error row message of an episode whose actor call raised (not a dead actor)."""
    cause = getattr(exc, "cause", None) or exc
    return f"{type(cause).__name__}: {(str(cause).strip().splitlines() or [''])[0]}"


def _died(exc: BaseException) -> str:
    first = (str(exc).strip().splitlines() or [""])[0]
    return f"WorkerDied: the Ray worker died twice running this episode ({type(exc).__name__}: {first})"


class _Slot:
    """One actor as the driver sees it: its calls in flight (run in order: the first one is running,
    since ``started``) and the (agent, scenario) pairs it has warmed up."""

    def __init__(self, handle):
        self.handle, self.calls, self.started, self.warm = handle, {}, time.monotonic(), set()

    def head(self):
        return next(iter(self.calls.values()))


class _Driver:
    """Feeds the actors (at most :data:`DEPTH` calls each, so the next episode waits on the actor, not
    on the driver), hands results over as they arrive, retries the episode of a dead actor once, ends
    timeouts (see :func:`run_ray`)."""

    def __init__(self, ray, actor_cls, fn, args, timeout, on_result, on_error):
        self.ray, self.actor_cls, self.fn, self.args, self.timeout = ray, actor_cls, fn, args, timeout
        self.on_result, self.on_error = on_result, on_error
        self.slots: list[_Slot] = []
        self.owner: dict = {}  # ref -> its slot
        self.pending: deque = deque()
        self.tries: Counter = Counter()

    def _new_slot(self) -> _Slot:
        return _Slot(self.actor_cls.remote(self.fn))

    def _fill(self) -> None:
        for slot in self.slots:
            while self.pending and len(slot.calls) < DEPTH:
                task = self.pending.popleft()
                if not slot.calls:
                    slot.started = time.monotonic()
                ref = slot.handle.run.remote(task, *self.args)
                slot.calls[ref] = task
                self.owner[ref] = slot

    def _pop(self, ref):
        """Take ``ref`` off its slot; the slot's next call starts now if ``ref`` was the running one."""
        slot = self.owner.pop(ref)
        task = slot.calls.pop(ref)
        slot.started = time.monotonic()
        return slot, task

    def _replace(self, slot: _Slot, running: str | None) -> None:
        """Kill ``slot``'s actor; its running episode is retried once (``running``: the error row's message
        if it already had its retry) or, for a timeout (``running`` None), gone; the episodes queued
        behind it go back to the front of the queue untried. A fresh actor takes its place."""
        calls = list(slot.calls.values())
        for ref in slot.calls:
            self.owner.pop(ref, None)
        slot.calls.clear()
        self.ray.kill(slot.handle, no_restart=True)
        first, rest = (calls[0], calls[1:]) if calls else (None, [])
        self.pending.extendleft(reversed(rest))
        if first is not None and running is not None:
            self.tries[first.order] += 1
            if self.tries[first.order] < 2:
                self.pending.appendleft(first)
            else:
                self.on_error(first, running)
        self.slots[self.slots.index(slot)] = self._new_slot()

    def _finish(self, ref) -> None:
        slot = self.owner.get(ref)
        if slot is None:  # a call of an actor already replaced
            return
        try:
            result, node, pid, video = self.ray.get(ref)
        except self.ray.exceptions.RayActorError as exc:  # the actor's process died
            self._replace(slot, _died(exc))
            return
        except Exception as exc:  # noqa: BLE001 -- an exception in the harness itself
            _slot, task = self._pop(ref)
            self.on_error(task, _failure(exc))
            return
        _slot, task = self._pop(ref)
        slot.warm.add((task.spec.name, task.scenario))
        if video is not None:
            Path(task.video).write_bytes(video)
        LAST_PLACEMENT[task.order] = (node, pid)
        self.on_result(task, result)

    def _limit(self, slot: _Slot) -> float:
        """Seconds the running call of ``slot`` may take: ``timeout``, twice if it warms up first."""
        task = slot.head()
        return self.timeout * (1 if (task.spec.name, task.scenario) in slot.warm else 2)

    def _check_timeouts(self) -> None:
        now = time.monotonic()
        for slot in list(self.slots):
            if slot.calls and now - slot.started > self._limit(slot):
                task = slot.head()
                self._replace(slot, None)
                self.on_error(task, f"Timeout: timeout after {self.timeout:g} s (the Ray actor was killed)")

    def _wait_s(self) -> float | None:
        """Until the nearest deadline (None: no timeout, wait for a result)."""
        if not self.timeout:
            return None
        now = time.monotonic()
        left = [slot.started + self._limit(slot) - now for slot in self.slots if slot.calls]
        return max(0.0, min(left)) + 0.01 if left else None

    def run(self, tasks, actors: list) -> list:
        """Run ``tasks`` on ``actors`` (handles; topped up to the cluster's CPUs); returns the actors."""
        self.pending.extend(tasks)
        cpus = max(1, int(self.ray.cluster_resources().get("CPU", 1)))
        self.slots = [_Slot(a) for a in actors[:cpus]]
        for extra in actors[cpus:]:
            self.ray.kill(extra, no_restart=True)
        self.slots += [self._new_slot() for _ in range(min(cpus, len(tasks)) - len(self.slots))]
        while self.pending or self.owner:
            self._fill()
            ready, _ = self.ray.wait(list(self.owner), num_returns=1, timeout=self._wait_s())
            for ref in ready:
                self._finish(ref)
            if self.timeout:
                self._check_timeouts()
        return [slot.handle for slot in self.slots]

    def kill_all(self) -> None:
        for slot in self.slots:
            self.ray.kill(slot.handle, no_restart=True)


@contextlib.contextmanager
def keep_actors():
    """Inside ``with keep_actors():`` the actors of one :func:`run_ray` (on a Ray connection the caller
    made, ``ray.init`` before) stay alive for the next one, warm; they hold their CPUs meanwhile. On
    exit they are killed. (The benchmark uses this to time episodes without the actors' start-up.)"""
    _KEPT["on"] = True
    try:
        yield
    finally:
        _KEPT["on"] = False
        actors, _KEPT["actors"] = _KEPT.get("actors", []), []
        if actors:
            import ray

            if ray.is_initialized():
                for actor in actors:
                    ray.kill(actor, no_restart=True)


def run_ray(tasks, fn, address: str | None, timeout: float | None, on_result, on_error,
            num_cpus: int | None = None) -> None:  # fmt: skip
    """Run ``fn(task)`` for every task on Ray actors (see the module doc); ``on_result(task, result)``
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
    actor_cls = ray.remote(num_cpus=1, max_restarts=0, max_task_retries=0)(EpisodeRunner)
    args = (bundle_key(items), [ray.put(items)] if items else [])
    driver = _Driver(ray, actor_cls, fn, args, timeout, on_result, on_error)
    kept = _KEPT.get("actors", []) if _KEPT.get("on") and not started else []
    _KEPT["actors"] = []
    try:
        actors = driver.run(tasks, kept)
        if _KEPT.get("on") and not started:
            _KEPT["actors"] = actors
        else:
            driver.kill_all()
    except BaseException:
        driver.kill_all()  # an interrupt: every episode in flight ends now
        raise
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
