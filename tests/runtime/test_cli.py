"""The `rotorgen` command: every subcommand has --help; the package imports as installed."""

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from rotorgen.runtime.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[2]


def subcommands():
    parser = build_parser()
    action = next(a for a in parser._actions if a.dest == "command")
    return sorted(action.choices)


@pytest.mark.parametrize("command", subcommands())
def test_every_subcommand_has_help(command, capsys):
    with pytest.raises(SystemExit) as exit_:
        main([command, "--help"])
    assert exit_.value.code == 0
    assert f"usage: rotorgen {command}" in capsys.readouterr().out


def test_help_names_the_subcommands(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    assert "derive" in out and "verify" in out


@pytest.mark.parametrize("command", ["transient", "sweep"])
def test_scheme_choices_are_the_integrators_schemes(command):
    """The CLI lists the schemes by hand (it imports the integrator lazily, to start light): they must stay
    runtime/integrate.py's SCHEMES."""
    from rotorgen.runtime.integrate import SCHEMES

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices[command]
    scheme = next(a for a in sub._actions if a.dest == "scheme")
    assert sorted(scheme.choices) == sorted(SCHEMES)


def test_help_does_not_import_sympy():
    code = "import sys\nfrom rotorgen.runtime.cli import build_parser\nbuild_parser()\nprint('sympy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"


def test_built_wheel_maps_the_three_folders_into_one_namespace(tmp_path):
    """A wheel holds rotorgen/derive, rotorgen/generated, rotorgen/runtime, and imports from there."""
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(ROOT)],
        check=True, capture_output=True,
    )
    (wheel,) = tmp_path.glob("rotorgen-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    for sub in ("derive", "generated", "runtime"):
        assert f"rotorgen/{sub}/__init__.py" in names
    assert "rotorgen/generated/timoshenko_shaft.py" in names
    assert "rotorgen/derive/backend_template.py" in names
    target = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(target)
    code = (
        "import rotorgen.generated.timoshenko_shaft as t, rotorgen.runtime.cli, rotorgen.derive.emit as e\n"
        "print(t.__file__); print(e.__file__)"
    )
    out = subprocess.run(
        [sys.executable, "-I", "-c", f"import sys; sys.path.insert(0, {str(target)!r}); " + code.replace("\n", "; ")],
        capture_output=True, text=True,
    )
    assert out.returncode == 0, out.stderr
    assert all(line.startswith(str(target)) for line in out.stdout.split())


def test_transient_newton_tolerance_defaults_to_runs():
    """``rotorgen transient --newton-rtol`` is integrate.run's ``rtol``: the same default."""
    import inspect

    from rotorgen.runtime.integrate import run

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices["transient"]
    option = next(a for a in sub._actions if a.dest == "newton_rtol")
    assert option.default == inspect.signature(run).parameters["rtol"].default
    assert sub.parse_args(["--newton-rtol", "1e-5"]).newton_rtol == 1e-5


def test_progress_estimates_the_time_left_from_the_rate_after_the_first_block(capsys):
    """The first block also compiles: the time left comes from the rate since the first report (here 1 s
    simulated per wall second after a 10 s first block, so the 7.5 s still to simulate take 7.5 s), not from
    10 s for the first 5 % (which would say 36 s)."""
    from rotorgen.runtime.commands import _Progress

    clock = iter([0.0, 10.0, 12.0])
    progress = _Progress("transient")
    progress.clock = lambda: next(clock)
    progress.start = progress.clock()
    progress(0.5, 10.0)
    progress(2.5, 10.0)
    first, second = capsys.readouterr().err.strip().splitlines()
    assert first == "transient: t = 0.5 of 10 s (5 %), 10.0 s elapsed"
    assert second == "transient: t = 2.5 of 10 s (25 %), 12.0 s elapsed, about 7.5 s left"
