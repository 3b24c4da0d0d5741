"""A fault-tolerant process pool for episodes (:func:`run_pool`).

Each worker is a ``spawn`` process that runs one task at a time and sends its result back over a pipe.
The parent watches every worker, so

* a worker that dies (killed, segfault, ``os._exit``) costs only the task it was running: the task is
  retried once on a fresh worker, and if that worker dies too it is reported as an error
  (``WorkerDied: ...``); every other task is unaffected;
* a task running longer than ``timeout`` seconds (its warm-up, and then the task itself, each get
  that long) has its worker killed and replaced and is reported as
  an error ``Timeout: timeout after N s`` (hanging agents end);
* an interrupt in the parent (``KeyboardInterrupt``, or :class:`~astarlab.evaluation.common.Interrupted`
  from a SIGTERM handler) kills every worker at once and propagates; the results that had arrived were
  already handed to ``on_result``.

Workers ignore SIGINT (the parent decides), limit BLAS/torch threads to one, and call the ``warm``
hook (:func:`~astarlab.evaluation.runner.warm_up`) before each task, so nothing it times includes
JIT compilation.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import time
from collections import deque
from collections.abc import Callable
from multiprocessing.connection import wait

#: Seconds between the parent's checks for timeouts and dead workers.
POLL_S = 0.2
#: A worker's first message: started, imports done, ready for a task.
READY = "ready"
#: Sent when a task's warm-up is done and the task itself starts (its timeout restarts).
STARTED = "started"
#: Workers that may die before they are ready (a broken install) before the pool gives up.
MAX_START_FAILURES = 3


def worker_init() -> None:
    """Per-process setup: one BLAS / torch thread (two cores run two workers, not sixteen threads)."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    os.environ.setdefault("MKL_NUM_THREADS", "1")
    try:
        import torch  # optional (the RL extra) and heavy: only in workers, only if installed

        torch.set_num_threads(1)
    except ImportError:
        pass


def _worker_main(conn, fn: Callable, warm: Callable | None) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C and stops us
    worker_init()
    conn.send(READY)
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        try:
            if warm is not None:
                warm(task)
            conn.send(STARTED)
            result = fn(task)
        except Exception as exc:  # noqa: BLE001 -- fn catches episode errors; this is a harness bug
            result = exc
        conn.send(result)


class _Worker:
    def __init__(self, ctx, fn: Callable, warm: Callable | None):
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_worker_main, args=(child, fn, warm), daemon=True)
        self.proc.start()
        child.close()  # so the parent sees EOF when the worker dies
        self.ready = False
        self.task = None
        self.t0 = 0.0

    def kill(self) -> None:
        if self.proc.is_alive():
            self.proc.kill()
        self.proc.join(2.0)
        self.conn.close()


def _describe_death(w: _Worker) -> str:
    w.proc.join(1.0)
    code = w.proc.exitcode
    if code is not None and code < 0:
        try:
            how = f"killed by {signal.Signals(-code).name}"
        except ValueError:
            how = f"killed by signal {-code}"
    else:
        how = f"exit code {code}"
    return f"WorkerDied: the worker process died ({how}) twice running this episode"


class _Pool:
    def __init__(self, fn, warm, size, timeout, on_result, on_error):
        self.ctx = mp.get_context("spawn")
        self.fn, self.warm, self.timeout = fn, warm, timeout
        self.on_result, self.on_error = on_result, on_error
        self.workers = [_Worker(self.ctx, fn, warm) for _ in range(size)]
        self.pending: deque = deque()
        self.tries: dict[int, int] = {}
        self.start_failures = 0

    def _replace(self, w: _Worker) -> None:
        w.kill()
        self.workers[self.workers.index(w)] = _Worker(self.ctx, self.fn, self.warm)

    def _dispatch(self) -> None:
        for i in range(len(self.workers)):
            if self.workers[i].task is not None or not self.workers[i].ready or not self.pending:
                continue
            if not self.workers[i].proc.is_alive():  # died while idle (killed from outside)
                self._replace(self.workers[i])
            w, task = self.workers[i], self.pending.popleft()
            try:
                w.conn.send(task)
            except Exception as exc:  # noqa: BLE001 -- e.g. an unpicklable factory
                self.on_error(task, f"{type(exc).__name__}: cannot send the episode to a worker: {exc}")
                continue
            w.task, w.t0 = task, time.monotonic()

    def _died(self, w: _Worker) -> None:
        task = w.task
        self.tries[id(task)] = self.tries.get(id(task), 0) + 1
        message = _describe_death(w)
        self._replace(w)
        if self.tries[id(task)] < 2:
            self.pending.appendleft(task)  # once more, on a fresh worker
        else:
            self.on_error(task, message)

    def _collect(self, w: _Worker) -> None:
        try:
            result = w.conn.recv()
        except (EOFError, OSError):
            if w.task is not None:
                self._died(w)
            else:
                self._failed_start(w)
            return
        if not w.ready:
            w.ready = result == READY
            return
        if isinstance(result, str) and result == STARTED:
            w.t0 = time.monotonic()  # warm-up done: the episode's own time starts
            return
        task, w.task = w.task, None
        if isinstance(result, BaseException):
            self.on_error(task, f"{type(result).__name__}: {result}")
        else:
            self.on_result(task, result)

    def _failed_start(self, w: _Worker) -> None:
        self.start_failures += 1
        code = w.proc.exitcode
        self._replace(w)
        if self.start_failures >= MAX_START_FAILURES:
            raise RuntimeError(f"episode worker processes die on start-up (exit code {code})")

    def _check_timeouts(self) -> None:
        if not self.timeout:
            return
        now = time.monotonic()
        for w in list(self.workers):
            if w.task is not None and now - w.t0 > self.timeout:
                task = w.task
                self._replace(w)
                self.on_error(task, f"Timeout: timeout after {self.timeout:g} s (the worker was killed)")

    def run(self, tasks) -> None:
        self.pending.extend(tasks)
        while self.pending or any(w.task is not None for w in self.workers):
            self._dispatch()
            busy = {w.conn: w for w in self.workers if w.task is not None or not w.ready}
            for conn in wait(list(busy), timeout=POLL_S):
                self._collect(busy[conn])
            self._check_timeouts()

    def close(self) -> None:
        for w in self.workers:
            w.kill()


def run_pool(tasks, fn: Callable, workers: int, timeout: float | None, on_result: Callable,
             on_error: Callable, warm: Callable | None = None) -> None:  # fmt: skip
    """Run ``fn(task)`` for every task on ``workers`` spawn processes (see the module doc).

    ``on_result(task, result)`` gets each result, ``on_error(task, message)`` each task that failed
    in the pool (worker died twice, timeout, unpicklable). ``warm(task)`` (optional) runs in the worker
    before the task (compiling what it needs). ``timeout`` (seconds; None or 0: none) bounds the
    warm-up and, separately, the task's own wall time. Interrupts propagate after every worker has
    been killed.
    """
    tasks = list(tasks)
    if not tasks:
        return
    pool = _Pool(fn, warm, max(1, min(int(workers), len(tasks))), timeout, on_result, on_error)
    try:
        pool.run(tasks)
    finally:
        pool.close()
