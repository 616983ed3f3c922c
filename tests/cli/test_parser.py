"""The ``vsadmit`` parser: one ``add_*_parser`` per subcommand, each wiring its handler, and the number types
whose errors are one line."""

import argparse
import math

import pytest

from drake_vsadmit import cli
from drake_vsadmit.cli import commands
from drake_vsadmit.cli.arguments import COUNT, NATURAL, POSITIVE, Parser

NAMES = ["run", "replay", "compare", "paper", "diagram", "sweep", "sweep-plot", "studies", "cell", "control"]


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    (action,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return dict(action.choices)


def test_every_subcommand_has_its_handler_beside_its_parser():
    subs = _subparsers(cli.build_parser())
    assert list(subs) == NAMES
    for add_parser, (name, sub) in zip(cli.SUBCOMMANDS, subs.items(), strict=True):
        func = sub.get_default("func")
        assert func.__name__ == "cmd_" + name.replace("-", "_")
        assert add_parser.__name__ == f"add_{name.replace('-', '_')}_parser"
        assert func.__module__ == add_parser.__module__, name
        assert "--debug" in sub._option_string_actions, name  # every level takes --debug


def test_a_new_subcommand_is_one_function(monkeypatch, capsys):
    def cmd_hello(args: argparse.Namespace) -> int:
        print(f"hello {args.name}")
        return 0

    def add_hello_parser(sub, common) -> None:
        hello = sub.add_parser("hello", parents=[common], help="say hello")
        hello.add_argument("name")
        hello.set_defaults(func=cmd_hello)

    monkeypatch.setattr(commands, "SUBCOMMANDS", (*commands.SUBCOMMANDS, add_hello_parser))
    assert cli.main(["hello", "world"]) == 0
    assert capsys.readouterr().out == "hello world\n"


@pytest.mark.parametrize(
    ("kind", "good", "bad"),
    [
        (POSITIVE, {"1e-9": 1e-9, "20": 20.0}, ["0", "-1", "nan", "inf", "x"]),
        (COUNT, {"1": 1, "12": 12}, ["0", "1.5", "-2", "x"]),
        (NATURAL, {"0": 0, "7": 7}, ["-1", "0.5", "x"]),
    ],
)
def test_number_types(kind, good, bad):
    for text, value in good.items():
        assert kind(text) == value and math.isfinite(kind(text))
    for text in bad:
        with pytest.raises(argparse.ArgumentTypeError, match=f"^{text!r}; allowed: {kind.__name__}$"):
            kind(text)


def test_parser_errors_are_one_line_with_exit_code_2(capsys):
    parser = Parser(prog="p")
    parser.add_argument("--n", type=COUNT)
    with pytest.raises(SystemExit) as info:
        parser.parse_args(["--n", "0"])
    assert info.value.code == 2
    assert capsys.readouterr().err == "p: argument --n: '0'; allowed: an integer >= 1\n"


@pytest.mark.parametrize(
    "argv",
    [["run", "--out", ""], ["run", "--case", " "], ["replay", ""], ["replay", "x", "--html", ""],
     ["compare", "--case", "1", "--out", ""], ["paper", "--out", ""], ["paper", "--report", ""], ["sweep", ""],
     ["sweep", "s.yaml", "--out", ""], ["sweep-plot", ""], ["studies", "--out", ""], ["studies", "--doc", ""],
     ["diagram", "--out", ""], ["cell", "--out", ""], ["control", "--case", ""]],  # fmt: skip
)
def test_an_empty_path_is_refused_not_read_as_the_current_folder(argv, capsys):
    """Path("") is ".": `--out "$OUT"` with OUT unset wrote a run into the default folder, a paper into the
    current one."""
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].endswith("allowed: a non-empty path"), err
