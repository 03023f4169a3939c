"""The ROS domain a run takes: checked before anything starts, never shared with another graph.

Fast DDS gives every participant of domain d the UDP ports 7400 + 250 d to 7400 + 250 d + 249, so
d is in 0..232, and the participants of this host's network namespace are found by their
well-known ports in /proc/net/udp{,6} (`_is_participant`). A domain is refused when a graph is live
on it: a process of another launch, which holds the domain's lock for its run, or any process
running one of the graph's nodes or a replay. `auto` takes the lowest free domain from AUTO_FIRST
on with no participant at all.

Discovery is this host only by default, ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST. A multi-host run
says so by explicit peers in ROS_STATIC_PEERS, reached by unicast, or by `--discovery subnet`; the
environment's own range is kept when it has one.
"""

from __future__ import annotations

import fcntl
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

from sync_control.core.fields import Field

MAX_DOMAIN = 232
DOMAIN = Field("the ROS domain to run on", "integer", "", 0, MAX_DOMAIN)
"""A domain id (ROS_DOMAIN_ID, --domain): one of Fast DDS's port range."""
PORT_BASE, DOMAIN_GAIN = 7400, 250
AUTO_FIRST = 1
DISCOVERY_RANGES = ("localhost", "subnet")
GRAPH_MODULES = (
    b"sync_sim.nodes.sim",
    b"sync_control.nodes.agent",
    b"sync_control.nodes.planner",
    b"sync_tools.bag.replay",
)


class DomainError(ValueError):
    """A domain that cannot be used; the message says why and what to do."""


def parse_domain(text: str, source: str) -> int:
    """A domain id from `text`, of ROS_DOMAIN_ID or --domain; DomainError naming `source` if not one."""
    try:
        return DOMAIN.read_text(text, source)
    except ValueError as err:
        raise DomainError(f"{err}; choose one, or --domain auto for a free one") from None


def _ports(domain: int) -> range:
    start = PORT_BASE + DOMAIN_GAIN * domain
    return range(start, start + DOMAIN_GAIN)


def _udp_ports(ports: range) -> dict[int, int]:
    """Socket inode -> port, for the UDP sockets of this network namespace bound in `ports`."""
    found = {}
    for table in ("/proc/net/udp", "/proc/net/udp6"):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            port = int(fields[1].rsplit(":", 1)[1], 16)
            if port in ports:
                found[int(fields[9])] = port
    return found


def _is_participant(ports: set[int], domain: int) -> bool:
    """Whether `ports` hold RTPS's well-known ports of a participant of `domain`.

    These are the multicast discovery port 7400 + 250 d, bound where multicast is on, or a
    participant id p's unicast pair 7410 + 250 d + 2p and 7411 + 250 d + 2p. A pair, so that an
    ephemeral sending socket that falls in the range is not taken for a participant.
    """
    base = PORT_BASE + DOMAIN_GAIN * domain
    return base in ports or any(port + 1 in ports for port in ports if port >= base + 10 and (port - base) % 2 == 0)


def participants(domain: int) -> dict[int, bytes]:
    """The DDS participants of `domain` on this host: {pid: NUL-separated command line}."""
    sockets = _udp_ports(_ports(domain))
    found = {}
    if not sockets:
        return found
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit() or int(proc.name) == os.getpid():
            continue
        try:
            ports = set()
            for fd in (proc / "fd").iterdir():
                link = os.readlink(fd)
                if link.startswith("socket:["):
                    port = sockets.get(int(link[8:-1]))
                    if port is not None:
                        ports.add(port)
            if ports and _is_participant(ports, domain):
                found[int(proc.name)] = (proc / "cmdline").read_bytes()
        except OSError:
            continue
    return found


def live_graph(domain: int) -> list[str]:
    """The graph processes live on `domain` (one line each: pid and what it runs), empty if none."""
    lines = []
    for pid, cmdline in sorted(participants(domain).items()):
        module = next((m for m in GRAPH_MODULES if m in cmdline), None)
        if module is not None:
            params = next((a for a in cmdline.split(b"\0") if a.endswith(b"params.yaml")), b"")
            run = f" of {Path(params.decode()).parent}" if params else ""
            lines.append(f"pid {pid} {module.decode()}{run}")
    return lines


@dataclass
class DomainLock:
    """The launcher's hold on its domain for the run: a host-wide lock file, released on exit."""

    domain: int
    path: Path
    fd: int

    def release(self) -> None:
        """Release the lock."""
        os.close(self.fd)


def _lock_dir() -> Path:
    path = Path(os.environ.get("XDG_RUNTIME_DIR") or tempfile.gettempdir()) / "sync_control-domains"
    path.mkdir(mode=0o755, exist_ok=True)
    return path


def _try_lock(domain: int, label: str) -> DomainLock | None:
    path = _lock_dir() / f"{domain}.lock"
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        return None
    os.ftruncate(fd, 0)
    os.write(fd, f"pid {os.getpid()} {label}\n".encode())
    return DomainLock(domain, path, fd)


def claim(requested: str, label: str) -> DomainLock:
    """Take the domain `requested`, "auto" or an id, for a run described by `label`.

    Raises DomainError, saying what is live there and how to choose another, if a graph is live on it.
    """
    if requested == "auto":
        for domain in range(AUTO_FIRST, MAX_DOMAIN + 1):
            if participants(domain):
                continue
            lock = _try_lock(domain, label)
            if lock is not None:
                return lock
        raise DomainError(f"--domain auto: every domain {AUTO_FIRST}..{MAX_DOMAIN} has participants on this host")
    domain = parse_domain(requested, "ROS_DOMAIN_ID")
    lock = _try_lock(domain, label)
    if lock is None:
        holder = (_lock_dir() / f"{domain}.lock").read_text().strip()
        raise DomainError(
            f"ROS_DOMAIN_ID={domain}: another launch runs on it ({holder}); choose another "
            "ROS_DOMAIN_ID, or --domain auto for a free one"
        )
    live = live_graph(domain)
    if live:
        lock.release()
        raise DomainError(
            f"ROS_DOMAIN_ID={domain}: a graph is live on it ({'; '.join(live)}); its messages would "
            "mix with this run's: choose another ROS_DOMAIN_ID, or --domain auto for a free one"
        )
    return lock


def discovery_env(environ: dict, discovery: str | None) -> dict:
    """The environment variables that set the discovery range of the run's nodes.

    The range is `discovery` if given, else the environment's own ROS_AUTOMATIC_DISCOVERY_RANGE
    (nothing to set), else this host only. Peers in ROS_STATIC_PEERS are reached by unicast in any
    range, so a multi-host run with explicit peers needs no multicast.
    """
    if discovery is not None:
        return {"ROS_AUTOMATIC_DISCOVERY_RANGE": discovery.upper()}
    if "ROS_AUTOMATIC_DISCOVERY_RANGE" in environ:
        return {}
    return {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
