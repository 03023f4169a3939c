"""Deadline accounting of a realtime loop: how old the data is that each step uses.

At every step the user, the sim for the agents' commands or an agent for its neighbours'
signals, says how many steps old each source's newest data is. Up to `nominal` it is on time:
0 for the sim's commands, 1 for a neighbour's signal, which is computed in the same period as the
agent's own. Beyond `nominal` it is late; beyond `limit`, the largest delay the start check found
the loop stable for, it is missed. The counts are kept for the whole run; the percentiles over
the last `window` steps say how the loop is doing now, and a `Histogram` gives the whole run's.
"""

from __future__ import annotations

import numpy as np


class Histogram:
    """Counts of values in bins of `width` from 0: a whole run's percentiles in constant memory.

    Parameters
    ----------
    width : float
        The bins' width, in the values' unit.
    bins : int
        The number of bins; the last takes everything beyond.
    """

    def __init__(self, width: float, bins: int):
        self.width = width
        self.counts = np.zeros(bins, dtype=np.int64)

    def add(self, value: float) -> None:
        """Count one value.

        Parameters
        ----------
        value : float
            The value, >= 0.
        """
        self.counts[min(int(value / self.width), self.counts.size - 1)] += 1

    def add_counts(self, values: np.ndarray) -> None:
        """Count integer values, for bins of width 1.

        Parameters
        ----------
        values : numpy.ndarray
            Integers; a negative one counts as 0, since a neighbour's data can be newer than the
            agent's own step after the agent was frozen.
        """
        self.counts += np.bincount(np.clip(values, 0, self.counts.size - 1), minlength=self.counts.size)

    @property
    def total(self) -> int:
        """The number of values counted."""
        return int(self.counts.sum())

    def percentile(self, q: float) -> float:
        """The lower edge of the bin that holds the q-th percentile.

        Parameters
        ----------
        q : float
            The percentile, 0..100.

        Returns
        -------
        float
            Exact for integers in bins of 1, within one width below otherwise; 0 for no values.
        """
        total = self.total
        if total == 0:
            return 0.0
        j = int(np.searchsorted(np.cumsum(self.counts), q / 100.0 * total))
        return float(min(j, self.counts.size - 1) * self.width)


class AgeStats:
    """Ages of n sources' data over a run: late and missed counts, p50 and p99 over a window.

    Parameters
    ----------
    sources : list of str
        The sources' names.
    window : int
        The steps the percentiles are taken over.
    limit : int or None
        The largest delay the start check found stable (steps); an age beyond it is missed.
        None, or less than nominal + 1, counts as nominal + 1.
    nominal : int
        The age of data on time (steps).
    """

    def __init__(self, sources: list[str], window: int, limit: int | None, nominal: int = 0):
        self.sources = list(sources)
        self.nominal = nominal
        self.limit = nominal + 1 if limit is None else max(nominal + 1, limit)
        self._ages = np.zeros((window, len(sources)), dtype=np.int64)
        self.steps = 0
        self.late = np.zeros(len(sources), dtype=np.int64)
        self.missed = np.zeros(len(sources), dtype=np.int64)
        self.worst = np.zeros(len(sources), dtype=np.int64)
        self.run = Histogram(1, 1024)  # every source's ages over the whole run (steps)

    def observe(self, ages) -> None:
        """Account one step.

        Parameters
        ----------
        ages : sequence of int
            Each source's data age (steps); 0 for a source not to be judged.
        """
        row = self._ages[self.steps % self._ages.shape[0]]
        row[:] = ages
        self.late += row > self.nominal
        self.missed += row > self.limit
        np.maximum(self.worst, row, out=self.worst)
        self.run.add_counts(row)
        self.steps += 1

    def percentiles(self) -> tuple[np.ndarray, np.ndarray]:
        """Each source's p50 and p99 age over the window.

        Returns
        -------
        tuple of numpy.ndarray
            p50, p99 per source (steps); zeros before the first step.
        """
        seen = self._ages[: min(self.steps, self._ages.shape[0])]
        if seen.size == 0:
            zero = np.zeros(len(self.sources))
            return zero, zero
        return np.percentile(seen, 50, axis=0), np.percentile(seen, 99, axis=0)

    def run_summary(self) -> dict:
        """The whole run, every source together.

        Returns
        -------
        dict
            late_fraction and missed_fraction of the data, age_p50_steps and age_p99_steps.
        """
        seen = max(1, self.steps * len(self.sources))
        return {
            "late_fraction": float(self.late.sum()) / seen,
            "missed_fraction": float(self.missed.sum()) / seen,
            "age_p50_steps": self.run.percentile(50),
            "age_p99_steps": self.run.percentile(99),
        }

    def summary(self, dt_s: float) -> list[dict]:
        """Each source's accounting.

        Parameters
        ----------
        dt_s : float
            The control period (s), to give ages in ms.

        Returns
        -------
        list of dict
            Per source: source, steps, late, missed, worst_steps, and age_p50_ms, age_p99_ms over
            the window.
        """
        p50, p99 = self.percentiles()
        return [
            {
                "source": name,
                "steps": self.steps,
                "late": int(self.late[j]),
                "missed": int(self.missed[j]),
                "worst_steps": int(self.worst[j]),
                "age_p50_ms": float(p50[j]) * dt_s * 1e3,
                "age_p99_ms": float(p99[j]) * dt_s * 1e3,
            }
            for j, name in enumerate(self.sources)
        ]


class Jitter:
    """How far a periodic loop's periods are from the nominal one: p50, p99, worst and overruns.

    An overrun is a period longer than 1.5 nominal ones: a tick missed its deadline, and the loop's
    time falls behind the wall clock.

    Parameters
    ----------
    period_s : float
        The nominal period (s).
    window : int
        The periods the percentiles are taken over.
    """

    def __init__(self, period_s: float, window: int):
        self.period_s = period_s
        self._dev = np.zeros(window)
        self.count = 0
        self.overruns = 0
        self.worst = 0.0
        self.run = Histogram(1e-5, 100_000)  # deviations over the whole run, 10 us bins up to 1 s
        self._last: float | None = None

    def tick(self, now_s: float) -> None:
        """Account one tick; the first only sets the start.

        Parameters
        ----------
        now_s : float
            The tick's time (s).
        """
        if self._last is not None:
            interval = now_s - self._last
            dev = abs(interval - self.period_s)
            self._dev[self.count % self._dev.size] = dev
            self.worst = max(self.worst, dev)
            self.run.add(dev)
            self.overruns += interval > 1.5 * self.period_s
            self.count += 1
        self._last = now_s

    def percentiles(self) -> tuple[float, float]:
        """The p50 and p99 deviation from the nominal period over the window.

        Returns
        -------
        tuple of float
            p50, p99 of |period - period_s| (s); zeros before the second tick.
        """
        seen = self._dev[: min(self.count, self._dev.size)]
        if seen.size == 0:
            return 0.0, 0.0
        return float(np.percentile(seen, 50)), float(np.percentile(seen, 99))
