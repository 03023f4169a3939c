"""Bifurcation sweeps: many points, batched, on a local process pool or a Dask cluster, resumable.

A sweep varies one parameter of a case over start, start + step, ..., stop. Its points are cut into
chunks of `chunk_size` consecutive values; a chunk is the unit of work and is integrated as one
batch (`integrate.strobe`). Every chunk's result depends only on the plan and its index, so the
local pool, a Dask cluster and a rerun give the same numbers bit for bit. A finished chunk is a
file, `chunks/NNNN.npz` written atomically, that a rerun after Ctrl-C keeps.

The initial-condition policy is recorded. `fresh` starts every point from the case's initial
state, so the points are independent and batch. `continuation` starts each point from the previous
point's final state, a path-following diagram that can show hysteresis; it is sequential, so the
plan is one chunk and runs one point after another.

Result directory, `analyze.sh sweep --out`:
  manifest.json   the plan (case, parameter, values, policy, chunking, integration), versions, timing
  chunks/NNNN.npz one chunk's arrays;  chunks/NNNN.json its regimes and evidence
  sweep.npz       all points merged: values, section, lyapunov, lyapunov_trace, final
  regimes.json    per value: regime and evidence (a period-n point's Floquet multipliers too); and
                  the regime intervals along the parameter, a periodic one's leading multipliers at its ends
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import signal
import subprocess
import sys
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from sync_control.core.fields import REQUIRED, Field

from .config import as_plain, check_case, with_value
from .floquet import add_to_evidence
from .integrate import strobe
from .regimes import classify
from .systems import build_system

POLICIES = ("fresh", "continuation")
MAX_POINTS = 100000
# The sweep's range and chunking, as `analyze.sh sweep` takes them (the parameter's unit is its own).
RANGE_FIELDS = {
    "start": Field("the parameter's first value", "number", default=REQUIRED),
    "stop": Field("the parameter's last value, above start", "number", default=REQUIRED),
    "step": Field(
        "the step from value to value, a divisor of stop - start", "number", "", 0, open_low=True, default=REQUIRED
    ),
}
CHUNK = Field("points per chunk, if not one chunk per worker", "integer", "", 1, MAX_POINTS)
WORKERS = Field("local processes", "integer", "", 1, 256, default=2)


def sweep_values(start, stop, step) -> np.ndarray:
    """The sweep's values start, start + step, ..., stop.

    Parameters
    ----------
    start, stop, step : float
        The range; step must divide stop - start into whole steps.

    Returns
    -------
    numpy.ndarray
        The values, the last exactly `stop`.

    Raises
    ------
    ValueError
        An empty or inverted range, a bad step, or more than MAX_POINTS values.
    """
    for name, value in (("start", start), ("stop", stop), ("step", step)):
        RANGE_FIELDS[name].check(value, f"--{name}")
    if stop <= start:
        raise ValueError(
            f"--stop: the range [{start!r}, {stop!r}] is {'empty' if stop == start else 'inverted'}; need stop > start"
        )
    count = (stop - start) / step
    whole = round(count)
    if abs(count - whole) > 1e-9 * max(1.0, count):
        raise ValueError(f"--step: {step!r} does not divide [{start!r}, {stop!r}] into whole steps ({count:.6g})")
    if whole + 1 > MAX_POINTS:
        raise ValueError(f"--step: {whole + 1} points, more than {MAX_POINTS}")
    values = start + step * np.arange(whole + 1)
    values[-1] = stop
    return values


@dataclass(frozen=True)
class SweepPlan:
    """Everything a sweep's numbers depend on; its hash, `digest`, names the result.

    case: the case as `config.as_plain` gives it. parameter: the swept dotted path. values: its
    values. policy: "fresh" or "continuation". chunk_size: points per chunk. tangent: whether the
    largest Lyapunov exponent is integrated too.
    """

    case: dict
    parameter: str
    values: tuple[float, ...]
    policy: str = "fresh"
    chunk_size: int = 52
    tangent: bool = True

    def __post_init__(self):
        if self.policy not in POLICIES:
            raise ValueError(f"--policy: {self.policy!r} is not one of {', '.join(POLICIES)}")
        object.__setattr__(self, "chunk_size", CHUNK.check(self.chunk_size, "--chunk"))
        case = check_case(self.case)
        with_value(case, self.parameter, self.values[0])  # the parameter exists and the ends are in range
        with_value(case, self.parameter, self.values[-1])

    def to_json(self) -> str:
        """The plan as JSON text, keys sorted."""
        return json.dumps(asdict(self), sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> SweepPlan:
        """The plan of `to_json`'s text."""
        raw = json.loads(text)
        raw["values"] = tuple(raw["values"])
        return cls(**raw)

    @property
    def digest(self) -> str:
        """The first 16 hex digits of the SHA-256 of `to_json`."""
        return hashlib.sha256(self.to_json().encode()).hexdigest()[:16]

    @property
    def chunks(self) -> list[tuple[int, int]]:
        """(first, end) value indices of each chunk; continuation is one chunk."""
        n = len(self.values)
        size = n if self.policy == "continuation" else self.chunk_size
        return [(a, min(a + size, n)) for a in range(0, n, size)]


def versions() -> dict:
    """The versions a sweep's numbers depend on, recorded in the manifest and by each chunk.

    Returns
    -------
    dict
        python, numpy, pinocchio, scipy, machine, and the git commit or "unknown".
    """
    import pinocchio
    import scipy

    root = Path(__file__).resolve().parents[4]
    try:
        commit = (
            subprocess.run(
                ["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10
            ).stdout.strip()
            or "unknown"
        )
    except (OSError, subprocess.SubprocessError):
        commit = "unknown"
    return {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "pinocchio": pinocchio.__version__,
        "scipy": scipy.__version__,
        "machine": platform.machine(),
        "commit": commit,
    }


def run_chunk(plan_json: str, index: int, progress=None) -> dict:
    """Integrate chunk `index` of the plan: its section points, exponents and regimes.

    Parameters
    ----------
    plan_json : str
        The plan (`SweepPlan.to_json`).
    index : int
        The chunk, 0-based.
    progress : queue, optional
        On the local pool only: receives (index, fraction done) once per period.

    Returns
    -------
    dict
        Picklable: index, points, regimes, seconds, versions, final; lyapunov and lyapunov_trace with
        a tangent; events and event_counts for an event section.
    """
    plan = SweepPlan.from_json(plan_json)
    case = check_case(plan.case)
    first, end = plan.chunks[index]
    cases = [with_value(case, plan.parameter, v) for v in plan.values[first:end]]
    integration, section = case["integration"], case["section"]
    event = None
    if section["kind"] == "event":
        event = (case["initial"]["q"].size + section["joint"] - 1, 1 if section["direction"] == "up" else -1)
    samples = integration["samples_per_period"]
    total = integration["transient_periods"] + integration["sampled_periods"]
    args = dict(
        tangent=plan.tangent,
        event=event,
        max_events=4 * integration["sampled_periods"] if event else 0,
        samples=samples,
    )
    if progress is not None:
        steps = [0]
        count = len(cases) if plan.policy == "continuation" else 1

        def report(done: int) -> None:
            steps[0] += 1
            progress.put((index, steps[0] / (total * count)))

        args["progress"] = report
    started = time.perf_counter()
    if plan.policy == "fresh":
        system = build_system(cases)
        runs = [
            strobe(
                system,
                system.initial_state(),
                integration["steps_per_period"],
                integration["transient_periods"],
                integration["sampled_periods"],
                **args,
            )
        ]
        period = system.period
    else:
        runs, x0, period = [], None, []
        for one in cases:
            system = build_system([one])
            run = strobe(
                system,
                system.initial_state() if x0 is None else x0,
                integration["steps_per_period"],
                integration["transient_periods"],
                integration["sampled_periods"],
                **args,
            )
            x0 = system.restarted(run.points[:, -1], total * system.period)
            runs.append(run)
            period.append(system.period[0])
        period = np.array(period)
    points = np.concatenate([r.points for r in runs])
    lyapunov = np.concatenate([r.lyapunov for r in runs]) if plan.tangent else None
    n_angles = case["initial"]["q"].size
    regimes = []
    for j in range(len(points)):
        run = runs[0] if plan.policy == "fresh" else runs[j]
        row = j if plan.policy == "fresh" else 0
        section_points = points[j]
        if event:
            count = min(int(run.event_counts[row]), run.events.shape[1])
            section_points = run.events[row, :count]
            if count < 2:
                regimes.append(
                    {
                        "regime": "no-section",
                        "period": None,
                        "events": count,
                        "lyapunov_per_s": None if lyapunov is None else float(lyapunov[j]),
                    }
                )
                continue
        series = run.series[row, :, 0] if samples else None
        regimes.append(
            classify(
                section_points[:, : 2 * n_angles],
                None if lyapunov is None else lyapunov[j],
                float(period[j]),
                n_angles,
                series,
                samples,
            )
        )
    if not event:
        add_to_evidence(cases, regimes, points[:, -1], total * period, integration["steps_per_period"])
    seconds = time.perf_counter() - started
    out = {
        "index": index,
        "points": points,
        "regimes": regimes,
        "seconds": seconds,
        "versions": versions(),
        "final": points[:, -1],
    }
    if plan.tangent:
        out["lyapunov"] = lyapunov
        out["lyapunov_trace"] = np.concatenate([r.lyapunov_trace for r in runs])
    if event:
        out["events"] = np.concatenate([r.events for r in runs])
        out["event_counts"] = np.concatenate([r.event_counts for r in runs])
    return out


class Progress:
    """A progress bar with an ETA on stderr, from each chunk's fraction done.

    Fractions come per period on the local pool, per chunk on a cluster. A terminal gets one line
    redrawn, a log a line every 5 %.
    """

    def __init__(self, sizes: dict[int, int], finished: set[int], stream=sys.stderr):
        self.sizes, self.stream = sizes, stream
        self.total = sum(sizes.values())
        self.fraction = {i: (1.0 if i in finished else 0.0) for i in sizes}
        self.resumed = self.done()
        self.start = time.monotonic()
        self.tty = stream.isatty()
        self.shown = -1

    def done(self) -> float:
        """Points done, fractions of chunks counted."""
        return sum(self.sizes[i] * f for i, f in self.fraction.items())

    def update(self, index: int, fraction: float = 1.0) -> None:
        """Note chunk `index`'s fraction done and redraw the bar."""
        self.fraction[index] = max(self.fraction[index], fraction)
        done = self.done()
        percent = int(100 * done / self.total)
        if not self.tty and percent // 5 == self.shown // 5 and done < self.total:
            return
        self.shown = percent
        elapsed = time.monotonic() - self.start
        fresh = done - self.resumed
        eta = elapsed / fresh * (self.total - done) if fresh > 0 else float("nan")
        width = 30
        filled = int(width * done / self.total)
        line = (
            f"sweep [{'#' * filled}{'.' * (width - filled)}] {done:.0f}/{self.total} points, "
            f"{elapsed:.0f} s, ETA {eta:.0f} s"
        )
        self.stream.write(("\r" + line) if self.tty else line + "\n")
        if self.tty and done >= self.total:
            self.stream.write("\n")
        self.stream.flush()


def _save_chunk(folder: Path, result: dict) -> None:
    """Write one chunk's arrays and regimes atomically, by a rename, so a stopped sweep keeps it whole."""
    folder.mkdir(parents=True, exist_ok=True)
    stem = folder / f"{result['index']:04d}"
    arrays = {k: v for k, v in result.items() if isinstance(v, np.ndarray)}
    tmp = stem.with_suffix(".tmp.npz")
    np.savez(tmp, **arrays)
    os.replace(tmp, stem.with_suffix(".npz"))
    meta = {
        "index": result["index"],
        "regimes": result["regimes"],
        "seconds": result["seconds"],
        "versions": result["versions"],
    }
    tmp = stem.with_suffix(".tmp.json")
    tmp.write_text(json.dumps(meta, indent=1))
    os.replace(tmp, stem.with_suffix(".json"))


def _load_chunk(folder: Path, index: int) -> dict | None:
    """A finished chunk's result as `_save_chunk` wrote it, None if it is not whole."""
    stem = folder / f"{index:04d}"
    try:
        meta = json.loads(stem.with_suffix(".json").read_text())
        with np.load(stem.with_suffix(".npz")) as data:
            meta.update({k: data[k] for k in data.files})
        return meta
    except (OSError, ValueError, KeyError):
        return None


def _connect(address: str, timeout_s: float):
    """A Dask client of the scheduler at `address`; one clear error if it cannot be reached."""
    from distributed import Client

    try:
        return Client(address, timeout=f"{timeout_s}s")
    except (OSError, TimeoutError, ValueError) as err:
        raise ConnectionError(
            f"--scheduler: no Dask scheduler answered at {address!r} within {timeout_s:g} s "
            f"({type(err).__name__}: {err}); start one with `dask scheduler` and workers with "
            f"`dask worker {address}`, or run without --scheduler for the local pool"
        ) from None


def run_sweep(
    plan: SweepPlan,
    out: Path,
    workers: int = 2,
    scheduler: str | None = None,
    connect_timeout_s: float = 10.0,
    progress: bool = True,
) -> dict:
    """Run or resume a sweep into `out`.

    The finished chunks of an earlier run of the same plan are kept; a directory holding another
    plan is refused. KeyboardInterrupt stops the workers and keeps what finished.

    Parameters
    ----------
    plan : SweepPlan
        The sweep.
    out : Path
        The result directory (module docstring).
    workers : int
        Local processes, without a scheduler.
    scheduler : str, optional
        A Dask scheduler's address; the chunks then run on its cluster.
    connect_timeout_s : float
        How long to wait for the scheduler (s).
    progress : bool
        Whether to show a progress bar on stderr.

    Returns
    -------
    dict
        The merged result (`merge`).

    Raises
    ------
    ValueError
        `out` holds another plan's sweep.
    ConnectionError
        No scheduler answered at `scheduler`.
    """
    out = Path(out)
    manifest_path = out / "manifest.json"
    if manifest_path.exists():
        old = json.loads(manifest_path.read_text())
        if old.get("digest") != plan.digest:
            raise ValueError(
                f"--out: {out} holds another sweep (plan {old.get('digest')}, this one {plan.digest}); "
                "choose another directory"
            )
    out.mkdir(parents=True, exist_ok=True)
    chunk_dir = out / "chunks"
    manifest = {
        "digest": plan.digest,
        "plan": json.loads(plan.to_json()),
        "points": len(plan.values),
        "chunks": len(plan.chunks),
        "executor": scheduler or f"local process pool ({workers})",
        "versions": versions(),
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    manifest_path.write_text(json.dumps(manifest, indent=1))
    results = {i: r for i in range(len(plan.chunks)) if (r := _load_chunk(chunk_dir, i)) is not None}
    todo = [i for i in range(len(plan.chunks)) if i not in results]
    sizes = {i: plan.chunks[i][1] - plan.chunks[i][0] for i in range(len(plan.chunks))}
    bar = Progress(sizes, set(results)) if progress else None
    started = time.monotonic()
    if todo:
        text = plan.to_json()
        if scheduler:
            _run_on_cluster(text, todo, scheduler, connect_timeout_s, chunk_dir, results, bar)
        else:
            _run_locally(text, todo, workers, chunk_dir, results, bar)
    merged = merge(plan, [results[i] for i in range(len(plan.chunks))])
    manifest.update(
        {
            "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            "wall_s": time.monotonic() - started,
            "chunk_seconds": [results[i]["seconds"] for i in range(len(plan.chunks))],
            "worker_versions": sorted(
                {json.dumps(results[i]["versions"], sort_keys=True) for i in range(len(plan.chunks))}
            ),
        }
    )
    manifest_path.write_text(json.dumps(manifest, indent=1))
    np.savez(out / "sweep.npz", **{k: v for k, v in merged.items() if isinstance(v, np.ndarray)})
    (out / "regimes.json").write_text(
        json.dumps(
            {"parameter": plan.parameter, "points": merged["regimes"], "intervals": merged["intervals"]}, indent=1
        )
    )
    return merged


def _run_locally(text, todo, workers, chunk_dir, results, bar) -> None:
    """Run the chunks `todo` on a local process pool, saving each as it finishes."""
    workers = WORKERS.check(workers, "--workers")
    # spawn, not fork: a forked child of a process with threads (Dask, rclpy) can hang. The workers
    # ignore SIGINT (a terminal's Ctrl-C reaches the whole group): the parent stops them.
    context = get_context("spawn")
    pool = ProcessPoolExecutor(
        max_workers=min(workers, len(todo)),
        mp_context=context,
        initializer=signal.signal,
        initargs=(signal.SIGINT, signal.SIG_IGN),
    )
    manager = context.Manager() if bar else None
    queue = manager.Queue() if manager else None
    pending = {pool.submit(run_chunk, text, i, queue) for i in todo}
    try:
        while pending:
            done, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
            while queue is not None and not queue.empty():
                bar.update(*queue.get())
            for future in done:
                result = future.result()
                _save_chunk(chunk_dir, result)
                results[result["index"]] = result
                if bar:
                    bar.update(result["index"])
    except KeyboardInterrupt:
        processes = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            process.terminate()
        raise
    finally:
        if manager:
            manager.shutdown()
    pool.shutdown()


def _run_on_cluster(text, todo, scheduler, timeout_s, chunk_dir, results, bar) -> None:
    """Run the chunks `todo` on the Dask cluster of `scheduler`, saving each as it finishes."""
    from distributed import as_completed

    client = _connect(scheduler, timeout_s)
    futures = client.map(run_chunk, [text] * len(todo), todo, pure=False)
    try:
        for future in as_completed(futures):
            result = future.result()
            _save_chunk(chunk_dir, result)
            results[result["index"]] = result
            if bar:
                bar.update(result["index"])
    except KeyboardInterrupt:
        client.cancel(futures)
        raise
    finally:
        client.close()


def merge(plan: SweepPlan, chunks: list[dict]) -> dict:
    """The chunks' arrays concatenated in value order, the regimes and their intervals.

    Parameters
    ----------
    plan : SweepPlan
        The sweep.
    chunks : list of dict
        Every chunk's result (`run_chunk`), in chunk order.

    Returns
    -------
    dict
        values; points, final and, as computed, lyapunov, lyapunov_trace, events and event_counts;
        regimes, each with its value; intervals (`intervals`), a periodic one with the leading
        Floquet multiplier's modulus and type at both ends.
    """
    out = {"values": np.array(plan.values)}
    for key in ("points", "lyapunov", "lyapunov_trace", "final", "events", "event_counts"):
        if key in chunks[0]:
            out[key] = np.concatenate([c[key] for c in chunks])
    out["regimes"] = [dict(r, value=float(v)) for v, r in zip(plan.values, (r for c in chunks for r in c["regimes"]))]
    out["intervals"] = intervals(plan.values, [r["regime"] for r in out["regimes"]])
    by_value = {r["value"]: r for r in out["regimes"]}
    for run in out["intervals"]:
        ends = (by_value[run["from"]], by_value[run["to"]])
        if all("leading_modulus" in end for end in ends):
            # How the periodic orbit stands at both ends of its interval: a modulus near 1 names
            # the bifurcation that ends it (floquet: negative a flip, positive a fold, complex a torus).
            run["leading_modulus"] = [end["leading_modulus"] for end in ends]
            run["leading_type"] = [end["leading_type"] for end in ends]
    return out


def intervals(values, regimes) -> list[dict]:
    """Runs of equal regime along the parameter.

    Parameters
    ----------
    values : sequence of float
        The parameter's values, in order.
    regimes : sequence of str
        The regime of each value.

    Returns
    -------
    list of dict
        {regime, from, to, points} of each run.
    """
    runs = []
    for v, r in zip(values, regimes):
        if runs and runs[-1]["regime"] == r:
            runs[-1]["to"], runs[-1]["points"] = float(v), runs[-1]["points"] + 1
        else:
            runs.append({"regime": r, "from": float(v), "to": float(v), "points": 1})
    return runs


def plan_for(case: dict, parameter: str, start: float, stop: float, step: float, **options) -> SweepPlan:
    """A sweep plan from a case and a range.

    Parameters
    ----------
    case : dict
        The case as read from YAML; it is checked (`config.check_case`).
    parameter : str
        The swept dotted path (`config.parameter_names`).
    start, stop, step : float
        The range (`sweep_values`).
    **options
        policy, chunk_size and tangent of `SweepPlan`.

    Returns
    -------
    SweepPlan
        The plan.

    Raises
    ------
    ValueError
        A bad field, parameter or range.
    """
    values = sweep_values(start, stop, step)
    return SweepPlan(
        case=as_plain(check_case(case)), parameter=parameter, values=tuple(float(v) for v in values), **options
    )
