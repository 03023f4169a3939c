"""Every option of every command-line tool has help text, and every option that takes a number is
declared by a Field (`sync_tools.options.add_option`): its type is the field's parser, never a
hand-written one, so its range, default and help come from one declaration. A bad number is one
error line naming the option and the range, nan and inf included.
"""

import argparse
from pathlib import Path

import pytest

from sync_bench import analysis as bench_analysis
from sync_bench import bags, bench, floor, plants
from sync_control.core.fields import REQUIRED, Field
from sync_control.core.topology import AGENT_INDEX
from sync_tools import catalog, container, launch, report, synctl
from sync_tools.analysis import cli as analysis_cli
from sync_tools.bag import cli as bag_cli
from sync_tools.bag import recorder, replay
from sync_tools.options import add_option


class _Built(Exception):
    """Raised by parse_args to hand back the parser a tool's main built."""


def _parser_of(run, monkeypatch) -> argparse.ArgumentParser:
    def capture(self, args=None, namespace=None):
        raise _Built(self)

    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", capture)
    with pytest.raises(_Built) as built:
        run()
    return built.value.args[0]


TOOLS = {
    "synctl": lambda: synctl.build_parser().parse_args([]),
    "launch": lambda: launch.main([]),
    "report": lambda: report.main([]),
    "bag": lambda: bag_cli.main([]),
    "recorder": lambda: recorder._parse_args([]),
    "replay": lambda: replay._parse_args([]),
    "catalog": lambda: catalog.main([]),
    "container": lambda: container.main([]),
    "analyze": lambda: analysis_cli.parser().parse_args([]),
    "analyze bench": lambda: bench_analysis.parser().parse_args([]),
    "bench": lambda: bench.parse_args([]),
    "floor": lambda: floor.parse_args([]),
    "bench bags": lambda: bags.main([]),
    "bench plants": lambda: plants.main([]),
}


def _actions(parser: argparse.ArgumentParser, path: str):
    """(where, action) of every argument of `parser` and of its subcommands."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            yield from ((f"{path} {choice.dest}", choice) for choice in action._choices_actions)
            for name, sub in action.choices.items():
                yield from _actions(sub, f"{path} {name}")
        elif not isinstance(action, argparse._HelpAction):
            yield f"{path} {'/'.join(action.option_strings) or action.dest}", action


def _declared(kind) -> bool:
    return kind is None or kind is Path or getattr(kind, "__qualname__", "") == "Field.parse.<locals>.parse"


@pytest.mark.parametrize("tool", TOOLS)
def test_every_option_has_help_and_every_number_is_a_declared_field(tool, monkeypatch):
    found = list(_actions(_parser_of(TOOLS[tool], monkeypatch), tool))
    assert found
    for where, action in found:
        assert action.help, f"{where}: no help text"
        assert _declared(action.type), f"{where}: type {action.type!r} is not a Field's parser (add_option)"


@pytest.mark.parametrize(
    "text, message",
    [
        ("0", "argument --rate: 0.0 outside the allowed range (0, 10] Hz"),
        ("11", "argument --rate: 11.0 outside the allowed range (0, 10] Hz"),
        ("nan", "argument --rate: expected a finite number in (0, 10] Hz, got 'nan'"),
        ("inf", "argument --rate: expected a finite number in (0, 10] Hz, got 'inf'"),
        ("fast", "argument --rate: expected a finite number in (0, 10] Hz, got 'fast'"),
    ],
)
def test_a_bad_number_is_one_error_line_naming_the_option_and_the_range(text, message, capsys):
    parser = argparse.ArgumentParser(prog="tool")
    add_option(parser, Field("how often", "number", "Hz", 0, 10, open_low=True, default=1.0), "--rate")
    assert parser.parse_args([]).rate == 1.0 and parser.parse_args(["--rate", "2.5"]).rate == 2.5
    with pytest.raises(SystemExit) as exit_:
        parser.parse_args(["--rate", text])
    assert exit_.value.code == 2
    errors = capsys.readouterr().err.strip().splitlines()
    assert errors[-1] == f"tool: error: {message}", errors
    assert "how often (Hz, (0, 10]), default 1" in parser.format_help()


def test_an_integer_option_may_allow_a_value_outside_its_range_and_be_required(capsys):
    parser = argparse.ArgumentParser(prog="tool")
    add_option(
        parser, Field("split past this size; 0: never", "integer", "bytes", 1024, 10**6, default=0), "--size", also=(0,)
    )
    add_option(parser, Field("agents", "integer", "", 2, default=REQUIRED), "--n")
    assert parser.parse_args(["--n", "3"]).size == 0
    assert parser.parse_args(["--n", "3", "--size", "0"]).size == 0
    assert parser.parse_args(["--n", "3", "--size", "2048"]).size == 2048
    for argv, message in (
        (
            ["--n", "3", "--size", "5"],
            "argument --size: 5 outside the allowed range [1024, 1000000] bytes; also allowed: 0",
        ),
        (
            ["--n", "3", "--size", "1.5"],
            "argument --size: expected an integer in [1024, 1000000] bytes or 0, got '1.5'",
        ),
        ([], "the following arguments are required: --n"),
    ):
        with pytest.raises(SystemExit):
            parser.parse_args(argv)
        assert capsys.readouterr().err.strip().splitlines()[-1] == f"tool: error: {message}"


def test_an_agent_index_has_the_range_the_agent_node_declares(capsys):
    """synctl's agent argument and the launcher's limit on n take AGENT_INDEX, the range of the
    agent node's read-only `index` parameter: an index the node would refuse is refused before."""
    top = AGENT_INDEX.high
    assert synctl.build_parser().parse_args(["abandon", str(top)]).agent == top
    with pytest.raises(SystemExit):
        synctl.build_parser().parse_args(["abandon", str(top + 1)])
    assert f"{top + 1} outside the allowed range [1, {top}]" in capsys.readouterr().err
    assert launch.MAX_AGENTS == top
