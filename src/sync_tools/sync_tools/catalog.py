"""The scenarios of a directory, one line each: name, file, mode, number of agents, description.

    python -m sync_tools.catalog [DIR]        (default: the repository's scenarios/)

Each file is read as plain YAML and not resolved: listing needs no plant model, URDF or check, and
a scenario that would not validate is still listed. The description shown is the first sentence of
the description's first line, cut to DESCRIPTION_WIDTH characters. A file that is not a YAML
mapping is listed with the reason.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import yaml

SCENARIOS = Path(__file__).resolve().parents[3] / "scenarios"
# What scenario.validate takes when `mode` is absent.
DEFAULT_MODE = "lockstep"
DESCRIPTION_WIDTH = 100
# A sentence ends at . ! or ? followed by a space and a capital or an opening parenthesis, so
# "Ch.3" or "Exp.2" inside a sentence do not end it.
SENTENCE_END = re.compile(r"(?<=[.!?])\s+(?=[A-Z(])")


def summary(description) -> str:
    """The first sentence of the first line of `description`, at most DESCRIPTION_WIDTH characters."""
    text = str(description or "").strip()
    first = SENTENCE_END.split(text.splitlines()[0] if text else "", maxsplit=1)[0]
    if len(first) <= DESCRIPTION_WIDTH:
        return first
    return first[: DESCRIPTION_WIDTH - 1].rsplit(" ", 1)[0] + "…"


def entry(path: Path) -> tuple[str, str, str, str, str]:
    """(name, file, mode, agents, description) of one scenario file, as shown."""
    try:
        raw = yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
        return ("?", path.name, "-", "-", f"not readable: {str(err).splitlines()[0]}")
    if not isinstance(raw, dict):
        return ("?", path.name, "-", "-", "not a scenario: not a YAML mapping")
    agents = raw.get("agents")
    count = f"{len(agents)} agents" if isinstance(agents, list) else "? agents"
    return (
        str(raw.get("name", path.stem)),
        path.name,
        str(raw.get("mode", DEFAULT_MODE)),
        count,
        summary(raw.get("description")),
    )


def scenario_lines(directory: str | Path = SCENARIOS) -> list[str]:
    """One aligned line per *.yaml file of `directory`, sorted by file name."""
    rows = [entry(p) for p in sorted(Path(directory).glob("*.yaml"))]
    widths = [max((len(row[c]) for row in rows), default=0) for c in range(4)]
    return [" ".join(cell.ljust(w) for cell, w in zip(row[:4], widths)) + "  " + row[4] for row in rows]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m sync_tools.catalog", description="The scenarios of a directory, one line each."
    )
    parser.add_argument(
        "directory",
        nargs="?",
        type=Path,
        default=SCENARIOS,
        help=f"where the *.yaml scenarios are (default {SCENARIOS})",
    )
    directory = parser.parse_args(argv).directory
    if not directory.is_dir():
        print(f"catalog: error: {directory}: not a directory", file=sys.stderr)
        return 1
    lines = scenario_lines(directory)
    if not lines:
        print(f"catalog: error: {directory}: no *.yaml scenario in it", file=sys.stderr)
        return 1
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
