"""A throw-away multi-node Ray cluster on this machine that listens on loopback only
(:func:`local_cluster`), for tests and benchmarks: ``ray start --head`` plus ``nodes - 1`` ``ray start
--address`` nodes, each with ``cpus_per_node`` CPUs, all told ``--node-ip-address=127.0.0.1``, no
dashboard, no log monitor, every port given on 127.0.0.1.

* **Why a network namespace.** On Linux Ray turns ``--node-ip-address=127.0.0.1`` into the machine's
  outward address (``ray.util`` ``resolve_ip_for_localhost``: "make sure localhost isn't resolved to
  the loopback ip"), and then its gRPC servers (GCS, raylets, workers, the dashboard agent) listen on
  ``*`` / ``0.0.0.0`` and its agents on that address -- whatever ports and hosts are passed. Only a
  single-node instance can be kept on 127.0.0.1 (``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0``, which makes
  ``ray start --address`` refuse to add a node). So ``isolate=True`` starts the cluster inside a fresh
  network namespace that has nothing but ``lo`` (``unshare --net``, or ``unshare --user
  --map-root-user --net`` without root; :func:`namespace_prefix`): there Ray finds no outward address,
  uses 127.0.0.1 and binds every server to it. A driver must then run in the same namespace
  (:meth:`Cluster.command`), and :func:`wildcard_listeners` checks that nothing in it listens
  elsewhere. Where namespaces are not permitted, ``isolate=True`` falls back to the plain cluster and
  :attr:`Cluster.isolated` is False (its servers then listen on every interface).
* **Authentication.** The cluster has a token of its own (a random one in ``<temp_dir>/auth_token``,
  given to every ``ray start`` as ``RAY_AUTH_TOKEN_PATH``): Ray 2.61 turned token authentication on by
  default and its ``ray start`` refuses to start without one. :meth:`Cluster.command` passes the same
  variable to the driver it runs; Rays before 2.61 ignore it.
* **Stopping.** Exactly this cluster's processes are killed -- those whose command line names its temp
  dir or its address, their children, and the namespace's holder process -- never ``ray stop``, which
  would stop every Ray on the machine. :func:`local_cluster` does it on exit, also when the body raised.

Ray (and psutil, which ``ray[default]`` brings) are imported only when these functions run.
"""

from __future__ import annotations

import contextlib
import functools
import json
import os
import secrets
import shutil
import socket
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

#: The ``ray start`` port options every node gets a free loopback port for.
NODE_PORT_OPTIONS = (
    "--node-manager-port",
    "--object-manager-port",
    "--runtime-env-agent-port",
    "--dashboard-agent-grpc-port",
    "--dashboard-agent-listen-port",
    "--metrics-export-port",
)
LOOPBACK = {"127.0.0.1", "::1", "::ffff:127.0.0.1"}
#: Ray's variable naming the token file of token authentication (the default of ``ray start`` from
#: Ray 2.61 on, which refuses to start a cluster without a token; older Rays ignore it).
TOKEN_ENV = "RAY_AUTH_TOKEN_PATH"
TOKEN_FILE = "auth_token"
#: Ways to get a loopback-only network namespace, tried in order (root; then an unprivileged user).
UNSHARE = (("unshare", "--net"), ("unshare", "--user", "--map-root-user", "--net"))
_LO_UP = "ip link set lo up"
_LISTENERS = """
import json, psutil
out = []
for c in psutil.net_connections(kind="tcp"):
    if c.status == psutil.CONN_LISTEN:
        try:
            name = psutil.Process(c.pid).name() if c.pid else "?"
        except psutil.Error:
            name = "?"
        out.append([c.laddr.ip, c.laddr.port, c.pid or 0, name])
print(json.dumps(out))
"""


@dataclass(frozen=True)
class Cluster:
    """A running local cluster: ``address`` (``127.0.0.1:<port>``, the ``ray_address``), ``temp_dir``,
    ``nodes``; ``enter`` is the command prefix that runs a process in its network namespace (``()``
    when not ``isolated``), ``holder`` the pid keeping that namespace alive (0: none)."""

    address: str
    temp_dir: str
    nodes: int
    enter: tuple = ()
    holder: int = 0

    @property
    def isolated(self) -> bool:
        return bool(self.enter)

    @property
    def token_path(self) -> str:
        """The file with the cluster's authentication token (see :func:`start_local_cluster`)."""
        return os.path.join(self.temp_dir, TOKEN_FILE)

    def command(self, argv) -> list[str]:
        """``argv`` run inside the cluster's network namespace (as is when not isolated), with
        ``RAY_AUTH_TOKEN_PATH`` naming the cluster's token, so a driver it starts can connect."""
        return [*self.enter, "env", f"{TOKEN_ENV}={self.token_path}", *map(str, argv)]


@functools.lru_cache(maxsize=1)
def namespace_prefix() -> tuple[tuple[str, ...] | None, str]:
    """``(unshare command, "")`` for the first of :data:`UNSHARE` this machine permits (with ``lo`` up in
    it), or ``(None, reason)``."""
    if shutil.which("unshare") is None or shutil.which("ip") is None:
        return None, "no 'unshare' or 'ip' command (util-linux, iproute2) for a loopback-only namespace"
    reasons = []
    for prefix in UNSHARE:
        try:
            res = subprocess.run([*prefix, "sh", "-c", _LO_UP], capture_output=True, text=True, timeout=30)
        except (OSError, subprocess.SubprocessError) as exc:
            reasons.append(f"{' '.join(prefix)}: {exc}")
            continue
        if res.returncode == 0:
            return prefix, ""
        reasons.append(f"{' '.join(prefix)}: {(res.stderr.strip().splitlines() or ['failed'])[-1]}")
    return None, "network namespaces are not permitted here (" + "; ".join(reasons) + ")"


def _holder() -> tuple[tuple, int]:
    """A process holding a fresh loopback-only namespace; returns (nsenter prefix, its pid) or ((), 0)."""
    prefix, _reason = namespace_prefix()
    if prefix is None:
        return (), 0
    proc = subprocess.Popen([*prefix, "sh", "-c", f"{_LO_UP} && exec sleep 86400"],
                            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL)  # fmt: skip
    enter = ["nsenter", "-t", str(proc.pid), "-n"]
    if "--user" in prefix:
        enter[4:4] = ["-U", "--preserve-credentials"]
    for _ in range(100):  # until `ip link set lo up` has run (lo is down in a new namespace)
        res = subprocess.run([*enter, "cat", "/sys/class/net/lo/operstate"], capture_output=True, text=True)
        if res.returncode == 0 and res.stdout.strip() in ("unknown", "up"):
            return tuple(enter), proc.pid
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(0.05)
    proc.kill()
    return (), 0


def free_ports(n: int) -> list[int]:
    """``n`` distinct TCP ports free on 127.0.0.1 right now (all held open until all are chosen; in a
    namespace of its own a cluster needs only that they differ from each other)."""
    socks = [socket.socket() for _ in range(n)]
    try:
        for s in socks:
            s.bind(("127.0.0.1", 0))
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


def _write_token(cluster: Cluster) -> None:
    """A fresh random token (as ``ray get-auth-token --generate`` makes: 32 random bytes in hex) in the
    cluster's temp dir, readable by this user only."""
    fd = os.open(cluster.token_path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "w") as f:
        f.write(secrets.token_hex(32))


def _ray_start(cluster: Cluster, args: list[str], timeout: float) -> None:
    ray = Path(sys.executable).with_name("ray")
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0", TOKEN_ENV: cluster.token_path}
    enter = cluster.enter
    res = subprocess.run([*enter, str(ray), "start", *args], capture_output=True, text=True, env=env,
                         timeout=timeout)  # fmt: skip
    if res.returncode:
        raise RuntimeError(f"ray start {' '.join(args)} failed:\n{(res.stdout + res.stderr)[-3000:]}")


def _node_args(ports: list[int], cpus: int) -> list[str]:
    return [*(f"{opt}={port}" for opt, port in zip(NODE_PORT_OPTIONS, ports, strict=True)),
            f"--num-cpus={cpus}", "--node-ip-address=127.0.0.1", "--disable-usage-stats",
            "--include-log-monitor=false"]  # fmt: skip


def start_local_cluster(nodes: int = 2, cpus_per_node: int = 1, *, isolate: bool = True,
                        timeout: float = 240.0) -> Cluster:  # fmt: skip
    """Start the cluster (see the module doc); the caller must :func:`stop_cluster` it."""
    if nodes < 1 or cpus_per_node < 1:
        raise ValueError(f"nodes and cpus_per_node must be >= 1, got {nodes} and {cpus_per_node}")
    temp_dir = tempfile.mkdtemp(prefix="rc", dir="/tmp")  # short: unix socket paths are limited to 107
    enter, holder = _holder() if isolate else ((), 0)
    k = len(NODE_PORT_OPTIONS)
    port, client_port, *ports = free_ports(2 + k * nodes)
    cluster = Cluster(f"127.0.0.1:{port}", temp_dir, nodes, enter, holder)
    try:
        _write_token(cluster)
        head = ["--head", f"--port={port}", f"--temp-dir={temp_dir}", "--include-dashboard=false",
                f"--ray-client-server-port={client_port}"]  # fmt: skip
        _ray_start(cluster, head + _node_args(ports[:k], cpus_per_node), timeout)
        for i in range(1, nodes):
            node = _node_args(ports[i * k : (i + 1) * k], cpus_per_node)
            _ray_start(cluster, [f"--address={cluster.address}", *node], timeout)
    except BaseException:
        stop_cluster(cluster)
        raise
    return cluster


def cluster_processes(cluster: Cluster) -> set:
    """The live processes (psutil) of ``cluster``: those naming its temp dir or address, their children,
    and the namespace holder with its children (all but this process)."""
    import psutil

    marks = (cluster.temp_dir, f"--address={cluster.address}", f"--gcs-address={cluster.address}")
    roots = [p for p in psutil.process_iter(["cmdline"]) if p.pid != os.getpid()
             and any(m in a for a in (p.info["cmdline"] or []) for m in marks)]  # fmt: skip
    if cluster.holder:  # an address is only this cluster's inside its namespace
        ns = _netns(cluster.holder)
        roots = [p for p in roots if _netns(p.pid) == ns]
        with contextlib.suppress(psutil.NoSuchProcess):
            roots.append(psutil.Process(cluster.holder))
    procs = set(roots)
    for p in roots:
        with contextlib.suppress(psutil.NoSuchProcess):
            procs.update(p.children(recursive=True))
    procs.discard(psutil.Process())
    return procs


def _netns(pid: int) -> str | None:
    try:
        return os.readlink(f"/proc/{pid}/ns/net")
    except OSError:
        return None


def listeners(cluster: Cluster) -> list[tuple[str, int, int, str]]:
    """``(address, port, pid, process name)`` of the TCP sockets listening in the cluster's namespace
    (isolated: every one there, from inside it), else of the cluster's processes."""
    if cluster.isolated:
        cmd = cluster.command([sys.executable, "-c", _LISTENERS])
        res = subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=True)
        return sorted(tuple(x) for x in json.loads(res.stdout))
    import psutil

    out = []
    for p in cluster_processes(cluster):
        with contextlib.suppress(psutil.NoSuchProcess, psutil.AccessDenied):
            name = p.name()
            out += [(c.laddr.ip, c.laddr.port, p.pid, name) for c in p.net_connections(kind="tcp")
                    if c.status == psutil.CONN_LISTEN]  # fmt: skip
    return sorted(out)


def wildcard_listeners(cluster: Cluster) -> list[tuple[str, int, int, str]]:
    """The :func:`listeners` not on a loopback address (``0.0.0.0``, ``::``, or a real interface's)."""
    return [item for item in listeners(cluster) if item[0] not in LOOPBACK]


def stop_cluster(cluster: Cluster) -> None:
    """Kill exactly the cluster's processes (:func:`cluster_processes`) and remove its temp dir."""
    import psutil

    procs = cluster_processes(cluster)
    for p in procs:
        with contextlib.suppress(psutil.NoSuchProcess):
            p.kill()
    psutil.wait_procs(list(procs), timeout=15)
    shutil.rmtree(cluster.temp_dir, ignore_errors=True)


@contextlib.contextmanager
def local_cluster(nodes: int = 2, cpus_per_node: int = 1, *, isolate: bool = True, timeout: float = 240.0):
    """``with local_cluster() as cluster:`` -- :func:`start_local_cluster`, stopped on exit (always)."""
    cluster = start_local_cluster(nodes, cpus_per_node, isolate=isolate, timeout=timeout)
    try:
        yield cluster
    finally:
        stop_cluster(cluster)


def loopback_only(argv) -> tuple[list[str] | None, str]:
    """``(command, "")`` running ``argv`` in a fresh network namespace that has only ``lo`` (up), so a
    local Ray it starts (``run_ray`` / ``train.py --backend ray`` without an address) can bind nothing
    but 127.0.0.1; ``(None, reason)`` where namespaces are not permitted. The namespace ends with the
    command's last process."""
    prefix, reason = namespace_prefix()
    if prefix is None:
        return None, reason
    return [*prefix, "sh", "-c", f'{_LO_UP} && exec "$@"', "sh", *map(str, argv)], ""
