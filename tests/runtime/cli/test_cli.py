"""The `rotorgen` command: every subcommand has --help; the package imports as installed."""

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from rotorgen.runtime.cli.main import build_parser, main

ROOT = Path(__file__).resolve().parents[3]


def subcommands():
    parser = build_parser()
    action = next(a for a in parser._actions if a.dest == "command")
    return sorted(action.choices)


@pytest.mark.parametrize("command", subcommands())
def test_every_subcommand_has_help(command, capsys):
    with pytest.raises(SystemExit) as exit_:
        main([command, "--help"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    assert f"usage: rotorgen {command}" in out
    # written for a person: no docstring markup (Sphinx roles, double backquotes) in the help
    for markup in (":func:", ":mod:", ":class:", ":meth:", ":data:", "``"):
        assert markup not in out, (command, markup)


def test_help_names_the_subcommands(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    assert "derive" in out and "verify" in out


@pytest.mark.parametrize("command", ["transient", "sweep"])
def test_scheme_choices_are_the_integrators_schemes(command):
    """The transient commands offer exactly runtime/transient/schemes.py's SCHEMES."""
    from rotorgen.runtime.transient.schemes import SCHEMES

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices[command]
    scheme = next(a for a in sub._actions if a.dest == "scheme")
    assert sorted(scheme.choices) == sorted(SCHEMES)


def test_help_does_not_import_sympy():
    code = "import sys\nfrom rotorgen.runtime.cli.main import build_parser\nbuild_parser()\nprint('sympy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"


def test_derivation_commands_do_not_import_the_runtime():
    """`rotorgen derive` and `verify` build only their parsers: none of NumPy, SciPy, CasADi (1.3 s of CPU of a cold
    derive, benchmarks/RESULTS.md) is imported for them."""
    code = ("import sys\nfrom rotorgen.runtime.cli.main import DERIVATION_COMMANDS, build_parser\n"
            "parser = build_parser(derivation_only=True)\n"
            "print(sorted(next(a for a in parser._actions if a.dest == 'command').choices) == sorted(DERIVATION_COMMANDS),"
            " [m for m in ('numpy', 'scipy', 'casadi') if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "True []"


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
        "import rotorgen.generated.timoshenko_shaft as t, rotorgen.runtime.cli.main, rotorgen.derive.emit as e\n"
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

    from rotorgen.runtime.transient.integrate import run

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices["transient"]
    option = next(a for a in sub._actions if a.dest == "newton_rtol")
    assert option.default == inspect.signature(run).parameters["rtol"].default
    assert sub.parse_args(["--newton-rtol", "1e-5"]).newton_rtol == 1e-5


def test_every_number_option_is_checked_by_a_validator():
    """No option of a command of this package parses a number with bare int or float (which accept 0, -3, nan, inf
    and 1e300 for counts, steps and speeds); verify's options are derive's own."""
    parser = build_parser()
    for name, sub in next(a for a in parser._actions if a.dest == "command").choices.items():
        if name == "verify":
            continue
        bare = [a.option_strings for a in sub._actions if a.type in (int, float)]
        assert bare == [], name


@pytest.mark.parametrize("text, expected", [
    ("1000:2000:3", [1000.0, 1500.0, 2000.0]),  # evenly spaced: steps of (2000 - 1000)/2
    ("3000", [3000.0]), ("3000:3000:1", [3000.0]), ("500, 1e3", [500.0, 1000.0]),
])
def test_speeds_rpm_reads_a_grid_or_a_list(text, expected):
    from rotorgen.runtime.cli import options

    assert options.speeds_rpm(text).tolist() == expected


@pytest.mark.parametrize("check, text", [
    ("positive_int", "0"), ("positive_int", "2.0"), ("positive_int", "9" * 5000), ("positive_float", "nan"),
    ("positive_float", "-inf"), ("speed_rpm", "1e300"), ("speed_rpm", "-1"), ("hht_alpha", "-0.34"), ("fraction", "1"),
    ("spread_percent", "100"), ("newton_rtol", "1"), ("orders", "1,"), ("nodes", "1,-1"), ("speeds_rpm", "2:1:2"),
    ("speeds_rpm", "1:2:3:4"), ("speeds_rpm", "5,5"),
])
def test_validators_refuse_by_value(check, text):
    import argparse

    from rotorgen.runtime.cli import options

    with pytest.raises(argparse.ArgumentTypeError, match="invalid value"):
        getattr(options, check)(text)


@pytest.mark.parametrize("check, text, value", [
    ("positive_int", " 7 ", 7), ("positive_float", "1e-4", 1e-4), ("speed_rpm", "0", 0.0), ("hht_alpha", "-0.3", -0.3),
    ("fraction", "0", 0.0), ("spread_percent", "99.5", 99.5), ("orders", "1, 2.5", (1.0, 2.5)), ("nodes", "0,4", (0, 4)),
])
def test_validators_accept_the_allowed_range(check, text, value):
    from rotorgen.runtime.cli import options

    assert getattr(options, check)(text) == value


def test_a_negative_scientific_value_is_refused_as_a_value(capsys):
    """argparse alone would take -1e-4 for an option and say "expected one argument"."""
    with pytest.raises(SystemExit) as exit_:
        main(["transient", "--step", "-1e-4"])
    assert exit_.value.code == 2
    assert "argument --step: invalid value '-1e-4'" in capsys.readouterr().err


def _failing(monkeypatch, exc):
    from rotorgen.runtime.cli import linear

    def fail(args):
        raise exc

    monkeypatch.setattr(linear, "modal_command", fail)


@pytest.mark.parametrize("exc, status, text", [
    (ZeroDivisionError("float division by zero"), 3, "rotorgen modal: internal error: ZeroDivisionError: float division by "
     "zero. This is a bug: please report it with the command and the --debug output."),
    (KeyboardInterrupt(), 130, "rotorgen modal: interrupted (Ctrl-C); only the files finished before it were written"),
    (MemoryError("Unable to allocate 8 GiB"), 1, "rotorgen modal: failed: out of memory: Unable to allocate 8 GiB"),
    (FileNotFoundError(2, "No such file or directory", "out/x.nc"), 2, "rotorgen modal: error: out/x.nc: No such file or directory"),
])
def test_every_exception_is_one_line_and_an_exit_status(monkeypatch, capsys, exc, status, text):
    _failing(monkeypatch, exc)
    assert main(["modal"]) == status
    out, err = capsys.readouterr()
    assert err.strip() == text and "Traceback" not in out + err


@pytest.mark.parametrize("error, status, what", [
    ("ModelError", 2, "error"), ("OptionError", 2, "error"), ("SweepError", 2, "error"), ("ShootingError", 2, "error"),
    ("PlotError", 2, "error"), ("ConvergenceError", 1, "failed"), ("EquilibriumError", 1, "failed"),
    ("ContinuationError", 1, "failed"), ("IntegrationError", 1, "failed"), ("ShootingConvergenceError", 1, "failed"),
    ("SingularSystemError", 1, "failed"),
])
def test_project_errors_are_input_or_numerical(monkeypatch, capsys, error, status, what):
    from rotorgen.runtime import errors

    _failing(monkeypatch, getattr(errors, error)("at t = 0.5 s: the reason"))
    assert main(["modal"]) == status
    assert capsys.readouterr().err == f"rotorgen modal: {what}: at t = 0.5 s: the reason\n"


def test_debug_shows_the_traceback_and_keeps_the_exit_status(monkeypatch, capsys):
    _failing(monkeypatch, ZeroDivisionError("float division by zero"))
    assert main(["--debug", "modal"]) == 3
    err = capsys.readouterr().err
    assert err.startswith("Traceback") and "ZeroDivisionError" in err and err.strip().endswith("--debug output.")


def test_warnings_are_one_line_naming_the_command(monkeypatch, capsys):
    import warnings

    from rotorgen.runtime.cli import linear
    from rotorgen.runtime.errors import PlausibilityWarning

    def warn(args):
        warnings.warn("E = 210000 is outside the plausible range", PlausibilityWarning)
        return 0

    monkeypatch.setattr(linear, "modal_command", warn)
    assert main(["modal"]) == 0
    assert capsys.readouterr().err == "rotorgen modal: warning: E = 210000 is outside the plausible range\n"


def test_help_lists_the_exit_statuses_and_debug(capsys):
    from rotorgen.runtime.cli.main import EXIT_STATUSES

    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    assert sorted(EXIT_STATUSES) == [0, 1, 2, 3, 130]
    for code in EXIT_STATUSES:
        assert f"\n  {code:<4d} " in out
    assert "--debug" in out


def test_a_singular_unbalance_solve_is_an_unbounded_response_naming_the_speed(monkeypatch, capsys, tmp_path):
    """The dynamic stiffness singular at a speed of the grid (exactly on an undamped critical speed): there is no
    steady state there, and the summary says the response is unbounded at that speed (exit 0, no number printed
    for it); singular at every speed (a free rigid-body mode) is a numerical failure (exit 1, no traceback)."""
    import scipy.linalg

    from rotorgen.runtime.linear import unbalance

    calls, solve_for_real = [], scipy.linalg.solve

    def solve(a, b):
        calls.append(1)
        if len(calls) == 3:
            raise scipy.linalg.LinAlgError("singular matrix")
        return solve_for_real(a, b)

    monkeypatch.setattr(unbalance.scipy.linalg, "solve", solve)
    status = main(["unbalance", "--speeds-rpm", "1000:2000:11", "--no-plots", "--out", str(tmp_path / "one")])
    out = capsys.readouterr().out
    assert status == 0 and "singular (unbounded) at 1,200 rpm" in out

    def singular(a, b):
        raise scipy.linalg.LinAlgError("singular matrix")

    monkeypatch.setattr(unbalance.scipy.linalg, "solve", singular)
    status = main(["unbalance", "--speeds-rpm", "1000:2000:11", "--no-plots", "--out", str(tmp_path / "all")])
    err = capsys.readouterr().err
    assert status == 1 and "Traceback" not in err
    assert "rotorgen unbalance: failed: unbalance response: the dynamic stiffness is singular at every speed" in err


def test_unbalance_with_modal_damping_and_an_operating_range(tmp_path, capsys):
    """`--modal-damping 0.02 --operating-speeds-rpm 3000:9000` on the bundled turbocharger (undamped as given): the
    peaks are finite, each with an amplification factor about 1/(2ζ) = 25 (API 684's half-power method; a peak of
    one lightly damped mode) and its separation margin by API 684's definition from the range given; the file
    records the damping; "0.02,0.05" is a ratio per mode."""
    import json

    from rotorgen.runtime.present.results import read_dataset

    out = tmp_path / "out"
    assert main(["unbalance", "--speeds-rpm", "500:12000:40", "--modal-damping", "0.02", "--operating-speeds-rpm",
                 "3000:9000", "--no-plots", "--json", "--out", str(out)]) == 0
    peaks = json.loads(capsys.readouterr().out)["unbalance"]["peaks"]
    assert peaks and not any(p["unbounded"] for p in peaks)
    for p in peaks:
        n_c = p["speed_rpm"]
        margin = 100 * (3000 - n_c) / 3000 if n_c < 3000 else 100 * (n_c - 9000) / 9000 if n_c > 9000 else 0.0
        assert p["separation_margin_percent"] == pytest.approx(margin, rel=1e-12)
        assert 0.7 < p["amplification_factor"] * 2 * 0.02 < 1.3
    ds = read_dataset(out / "unbalance.nc")
    assert ds.attrs["damping"].endswith("modal damping zeta 0.02 on every mode") and ds.sizes["peak"] == len(peaks)
    assert main(["unbalance", "--speeds-rpm", "500:12000:10", "--modal-damping", "0.02,0.05", "--no-plots",
                 "--out", str(tmp_path / "two")]) == 0
    assert "zeta 0.02, 0.05 on the lowest 2 modes" in capsys.readouterr().out
