"""The bench's and the floor's arguments (refused before any run starts: one error line, exit 2),
and the bench's table arithmetic and formatting on fake results. Nothing here runs a graph or
measures time: benchmarks are not tests."""

import subprocess
import sys

import pytest

from sync_bench import bench, floor

OPTIONS = ("--n", "--layouts", "--steps-scale", "--json", "--no-realtime", "--no-micro", "--big-process")


def _refusal(parse, argv, capsys) -> str:
    """The one error line of a refused argument list (asserting exit code 2 and nothing on stdout)."""
    with pytest.raises(SystemExit) as exit_:
        parse(argv)
    assert exit_.value.code == 2
    out, err = capsys.readouterr()
    assert out == ""
    errors = [line for line in err.splitlines() if "error:" in line]
    assert len(errors) == 1, err
    return errors[0]


def test_help_lists_every_option_and_exits_0(tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "sync_bench.bench", "--help"], cwd=tmp_path, capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("usage: bench.sh")
    for option in OPTIONS:
        assert option in done.stdout
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "argv, named",
    [
        (["--n", "0"], "argument --n: 0 outside the allowed range [2, inf)"),
        (["--n", "3", "x"], "argument --n: expected an integer in [2, inf), got 'x'"),
        (["--n", "--5"], "argument --n: expected at least one argument"),
        (["--n", "-5"], "argument --n: -5 outside the allowed range [2, inf)"),
        (["--n"], "argument --n: expected at least one argument"),
        (["--layouts", "foo"], "argument --layouts: invalid choice: 'foo'"),
        (["--steps-scale", "0"], "argument --steps-scale: 0.0 outside the allowed range (0, inf)"),
        (["--steps-scale", "nan"], "argument --steps-scale: expected a finite number in (0, inf), got 'nan'"),
        (["--json", "/no/such/dir/bench.json"], "--json /no/such/dir/bench.json: no directory /no/such/dir"),
        (["--no-such-option"], "unrecognized arguments: --no-such-option"),
    ],
)
def test_bad_bench_arguments_are_one_error_line_and_exit_2(argv, named, capsys):
    assert named in _refusal(bench.parse_args, argv, capsys)


def test_defaults():
    args = bench.parse_args([])
    assert args.n == [3, 6, 20, 50]
    assert args.layouts == ["process", "grouped", "composed"]
    assert args.steps_scale == 1.0 and args.json is None
    assert not (args.no_realtime or args.no_micro or args.big_process)


@pytest.mark.parametrize(
    "argv, env, named",
    [
        (["--n", "3", "--steps", "10", "--layout", "composed"], {}, "ROS_DOMAIN_ID is not set"),
        (
            ["--n", "3", "--steps", "10", "--layout", "composed"],
            {"ROS_DOMAIN_ID": "233"},
            "ROS_DOMAIN_ID: 233 outside the allowed range [0, 232]",
        ),
        (
            ["--n", "3", "--steps", "10", "--layout", "composed"],
            {"ROS_DOMAIN_ID": "x"},
            "ROS_DOMAIN_ID: expected an integer in [0, 232], got 'x'",
        ),
        (["--n", "1", "--steps", "10", "--layout", "composed"], {"ROS_DOMAIN_ID": "5"}, "argument --n"),
        (["--n", "3", "--steps", "0", "--layout", "composed"], {"ROS_DOMAIN_ID": "5"}, "argument --steps"),
        (["--n", "3", "--steps", "10", "--layout", "foo"], {"ROS_DOMAIN_ID": "5"}, "argument --layout: invalid choice"),
        (["--n", "3", "--steps", "10"], {"ROS_DOMAIN_ID": "5"}, "the following arguments are required: --layout"),
        (
            ["--n", "3", "--steps", "10", "--layout", "process", "--dt-ms", "-1"],
            {"ROS_DOMAIN_ID": "5"},
            "argument --dt-ms",
        ),
    ],
)
def test_bad_floor_arguments_are_one_error_line_and_exit_2(argv, env, named, capsys, monkeypatch):
    monkeypatch.delenv("ROS_DOMAIN_ID", raising=False)
    for key, value in env.items():
        monkeypatch.setenv(key, value)
    assert named in _refusal(floor.parse_args, argv, capsys)


def test_ring_neighbours_are_the_two_beside_modulo_n():
    assert floor.ring_neighbours(1, 5) == [2, 5]
    assert floor.ring_neighbours(5, 5) == [1, 4]
    assert floor.ring_neighbours(1, 2) == [2]


def test_a_stamp_gives_back_its_step():
    dt_ns = 250_000
    assert [floor.step_of(floor.stamp(k, dt_ns), dt_ns) for k in (0, 1, 3999, 4000, 123_456_789)] == [
        0,
        1,
        3999,
        4000,
        123_456_789,
    ]


def test_percentiles_are_values_that_occurred():
    values = [float(v) for v in range(1, 101)]
    assert floor.percentile(values, 50) == 50.0
    assert floor.percentile(values, 99) == 99.0
    assert floor.percentile([7.0], 99) == 7.0


def _rows():
    """Fake measurements of one n: floors, the graph in three layouts (one missing figures), the reference."""
    measured = [
        bench.make_row(3, "floor process", 1000, {"steps_per_s": 800.0, "cpu_s": 3.0, "startup_s": 1.0}),
        bench.make_row(3, "floor composed", 1000, {"steps_per_s": 2000.0, "cpu_s": 0.6}),
        bench.make_row(3, "graph process", 1000, {"steps_per_s": 200.0, "cpu_s": 6.0, "check_s": 0.5}),
        bench.make_row(3, "graph grouped:2", 1000, {"steps_per_s": 400.0}),
        bench.make_row(3, "graph composed", 1000, bench.graph_figures({"timing": {"check_s": 0.4}})),
        bench.make_row(3, "reference", 1000, {"steps_per_s": 4000.0, "cpu_s": 0.25}),
    ]
    rows = []
    for row in measured:
        rows.append(bench.derived(row, rows))
    return rows


def test_ratios_compare_each_graph_row_with_its_floor():
    ratios = {row["what"]: row.get("ratio") for row in _rows()}
    assert ratios == {
        "floor process": None,
        "floor composed": None,
        "graph process": 0.25,
        "graph grouped:2": 0.5,
        "graph composed": None,
        "reference": None,
    }


def test_cpu_is_per_agent_step_in_microseconds():
    cpu = {row["what"]: row.get("cpu_us") for row in _rows()}
    assert cpu["floor process"] == pytest.approx(1000.0)
    assert cpu["graph process"] == pytest.approx(2000.0)
    assert cpu["graph grouped:2"] is None


def test_a_missing_figure_is_a_dash_and_a_note_follows_the_cells():
    composed = bench.format_row(_rows()[4])
    assert composed.split() == ["3", "graph", "composed", "1000"] + ["–"] * 8 + ["0.40"]
    skipped = bench.format_row(bench.make_row(50, "floor process", 150, note="skipped: n > 24 processes"))
    assert skipped.split()[:4] == ["50", "floor", "process", "150"]
    assert skipped.endswith("–  skipped: n > 24 processes")


def test_graph_figures_read_the_launchers_timing():
    timing = {
        "check_s": 1.5,
        "first_step_s": 4.0,
        "run_s": 10.0,
        "steps": 3000,
        "steps_per_s": 300.0,
        "step_ms_p50": 3.0,
        "step_ms_p99": 9.0,
        "cpu_s": 12.0,
        "sim_share": 0.2,
    }
    figures = bench.graph_figures({"timing": timing})
    assert figures["startup_s"] == 4.0 and figures["check_s"] == 1.5 and figures["steps"] == 3000
    assert bench.graph_figures({}) == {}


def test_realtime_rows_read_the_deadlines_wherever_the_outcome_puts_them(monkeypatch):
    deadlines = {
        "missed_fraction": 0.01,
        "late_fraction": 0.2,
        "age_p50_steps": 1,
        "age_p99_steps": 3,
        "jitter_p50_ms": 0.5,
        "jitter_p99_ms": 4.0,
        "overruns": 7,
    }
    for outcome in ({"timing": {"deadlines": deadlines}}, {"timing": {}, "deadlines": deadlines}):
        monkeypatch.setattr(bench, "run_graph", lambda raw, layout, overrides, outcome=outcome: outcome)
        row = bench.realtime_row(6, "process", 2000)
        assert row["missed_pct"] == pytest.approx(1.0) and row["late_pct"] == pytest.approx(20.0)
        assert row["overruns"] == 7
    monkeypatch.setattr(bench, "run_graph", lambda raw, layout, overrides: {})
    assert bench.format_row(bench.realtime_row(20, "composed", 2000), bench.REALTIME_COLUMNS).split()[3:] == ["–"] * 7


def test_step_counts_and_layouts(monkeypatch):
    assert [bench.steps_for(n, 1.0) for n in (3, 6, 20, 50)] == [2650, 1350, 400, 150]
    assert bench.steps_for(3, 0.5) == 1325
    assert bench.steps_for(1000, 0.01) == 10
    monkeypatch.setattr(bench.os, "cpu_count", lambda: 2)
    assert [bench.grouped_layout(n) for n in (3, 20, 50)] == ["grouped:2", "grouped:10", "grouped:25"]
    assert bench.process_skip(24, False) == "" and bench.process_skip(25, True) == ""
    assert bench.process_skip(25, False) == "skipped: n > 24 processes on this machine (--big-process: up to 50)"
    assert bench.process_skip(51, True) == "skipped: n > 50 processes on this machine"


def test_realtime_scenario_is_the_ring_at_200_hz():
    raw = bench.realtime_scenario(6, 2000)
    assert raw["mode"] == "realtime" and raw["dt"] == 0.005 and raw["duration"] == pytest.approx(10.0)
    assert len(raw["agents"]) == 6 and raw["plan"]["displacement"] == [6.28] * 6
    assert bench.validate(raw).steps == 2000


def test_repeated_runs_give_the_median_run_and_the_range():
    rates = iter([300.0, 100.0, 200.0])
    row = bench.measured(
        3, "floor process", 10, lambda: {"steps": 10, "steps_per_s": next(rates), "cpu_s": 1.0}, repeat=3
    )
    assert (row["steps_per_s"], row["range"]) == (200.0, "100-300")
    assert bench.parse_args(["--repeat", "3"]).repeat == 3
