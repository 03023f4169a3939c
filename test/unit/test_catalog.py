"""The scenario listing: every shipped scenario with its name, file, mode, agents and description."""

import subprocess
import sys

import yaml

from support import SCENARIOS
from sync_tools.catalog import DESCRIPTION_WIDTH, scenario_lines, summary


def test_every_shipped_scenario_is_listed_with_its_fields():
    files = sorted(SCENARIOS.glob("*.yaml"))
    lines = scenario_lines(SCENARIOS)
    assert len(lines) == len(files) > 0
    for path, line in zip(files, lines):
        raw = yaml.safe_load(path.read_text())
        name, file, mode, count, unit, *description = line.split()
        assert (name, file, mode, unit) == (raw["name"], path.name, raw.get("mode", "lockstep"), "agents")
        assert int(count) == len(raw["agents"])
        assert " ".join(description) == " ".join(summary(raw["description"]).split())
    # aligned: the description starts in the same column on every line
    starts = {line.index(summary(yaml.safe_load(p.read_text())["description"])) for p, line in zip(files, lines)}
    assert len(starts) == 1


def test_the_description_is_its_first_sentence_within_the_width():
    assert (
        summary("Book Ch.3 Exp.1 (Figs 3.3-3.4). Three axes of a PCB drilling machine move.\n")
        == "Book Ch.3 Exp.1 (Figs 3.3-3.4)."
    )
    assert summary("First line, no full stop\nsecond line") == "First line, no full stop"
    assert summary(None) == ""
    long = summary("word " * 100)
    assert len(long) <= DESCRIPTION_WIDTH and long.endswith("…") and not long.endswith(" …")


def test_a_file_that_is_not_a_scenario_is_listed_with_the_reason(tmp_path):
    (tmp_path / "a_list.yaml").write_text("- 1\n- 2\n")
    (tmp_path / "broken.yaml").write_text("name: [unclosed\n")
    (tmp_path / "minimal.yaml").write_text("agents: [{kind: axis}]\n")
    lines = scenario_lines(tmp_path)
    assert "not a scenario: not a YAML mapping" in lines[0] and "a_list.yaml" in lines[0]
    assert "broken.yaml" in lines[1] and "not readable:" in lines[1]
    assert lines[2].split() == ["minimal", "minimal.yaml", "lockstep", "1", "agents"]


def test_the_module_prints_the_listing_and_refuses_a_missing_directory(tmp_path):
    def run(*args):
        return subprocess.run(
            [sys.executable, "-m", "sync_tools.catalog", *map(str, args)], capture_output=True, text=True, timeout=60
        )

    done = run()
    assert done.returncode == 0 and done.stdout.splitlines() == scenario_lines(SCENARIOS)
    missing = run(tmp_path / "nope")
    assert missing.returncode == 1 and missing.stderr.strip().splitlines() == [
        f"catalog: error: {tmp_path / 'nope'}: not a directory"
    ]
    empty = run(tmp_path)
    assert empty.returncode == 1 and "no *.yaml scenario" in empty.stderr
