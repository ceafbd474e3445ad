"""The catalogue of bad inputs (issue 12): every one ends with the exit status of its kind, no traceback, and a
message that names what is wrong (the option, the model key, the file).

Each case runs ``rotorgen`` in this process (:func:`rotorgen.runtime.cli.main.main`; argparse's own refusals are its
``SystemExit``) on files written to a fresh folder, and fails before any heavy computation: model files go to
``modal`` with two modes, and a command's options are refused before its analysis starts.  The expected names are
the inputs themselves (the key or option the case changes, the file it writes), not text printed by the code.
"""

import json
import os
from dataclasses import dataclass, field

import pytest

from rotorgen.runtime.cli.main import main

# A small rotor with every kind of table: the control case below runs it to exit 0, so each case's failure is
# due to its one change.
BASE = """\
[rotor]
name = "catalogue"

[gravity]
g = 9.81
direction = "-v"

[materials.steel]
E = 2.1e11
rho = 7800
nu = 0.3

[[shaft]]
length = 0.3
outer_diameter = 0.02
inner_diameter = 0.0
elements = 4
kappa = "hutchinson"

[[disc]]
node = 2
mass = 2.0
J_d = 0.01
J_p = 0.02

[[unbalance]]
node = 2
me = 1e-4
phase_deg = 0

[[bearing]]
node = 0
type = "linear"
kvv = 1e7
kww = 1e7
cvv = 100
cww = 100

[[bearing]]
node = 4
type = "ball"
n_balls = 8
contact_stiffness = 1e10
clearance = 1e-5
inner_race_radius = 0.01
outer_race_radius = 0.015
linear_stiffness = 1e8

[[seal]]
node = 1
radius = 0.02
length = 0.02
clearance = 2e-4
pressure_drop = 1e5

[[rub]]
node = 3
clearance = 3e-4
contact_stiffness = 5e7
friction = 0.2
radius = 0.01

[[load]]
node = 3
force_v = -50.0
moment_y = 1.0

[damping]
alpha = 1.0
beta = 1e-5

[node_labels]
0 = "left bearing"
"""


FIFO = object()  # a file's content in Case.files: make a named pipe there instead (nothing ever writes to it)


@dataclass
class Case:
    """``argv`` of ``rotorgen`` ({dir} is the case's folder), ``files`` {name: text or bytes} written there first,
    the expected exit ``status`` and the ``names`` its message must contain."""

    id: str
    argv: list
    status: int
    names: tuple
    files: dict = field(default_factory=dict)


def changed(old, new, text=BASE):
    """``text`` (BASE) with the lines ``old`` replaced by ``new`` (lines, or empty to delete them)."""
    assert text.count(old + "\n") == 1, old
    return text.replace(old + "\n", new + "\n" if new else "")


def without(table, text=BASE):
    """``text`` (BASE) without the table that starts with the lines ``table`` (up to the next table)."""
    head, rest = text.split(table + "\n")
    return head + rest[rest.index("\n["):]


NO_BALL_BEARING = without('[[bearing]]\nnode = 4\ntype = "ball"')


MODAL = ["modal", "{dir}/model.toml", "--modes", "2", "--no-plots", "--out", "{dir}/out"]


def model_case(id, text, names, status=2):
    return Case(f"model-{id}", MODAL, status, ("model.toml", *names), {"model.toml": text})


def key_cases():
    """(id, old line, new line, names) of one changed key of BASE each."""
    positive = ("nan", "inf", "-inf", "-1", "0", '"abc"', "true", "[1, 2]")  # for a value that must be > 0
    for key, line, bad in (("E", "E = 2.1e11", positive), ("rho", "rho = 7800", positive), ("length", "length = 0.3", positive),
                           ("outer_diameter", "outer_diameter = 0.02", positive), ("mass", "mass = 2.0", positive),
                           ("contact_stiffness", "contact_stiffness = 1e10", positive), ("radius", "radius = 0.02", positive),
                           # a negative stiffness or pressure drop is allowed (warned about), zero too
                           ("kvv", "kvv = 1e7", ("nan", "inf", "-inf", '"1e7"', "false")),
                           ("pressure_drop", "pressure_drop = 1e5", ("nan", "inf", '"high"'))):
        for value in bad:
            yield f"{key}={value}", line, f"{key} = {value}", (key,)
    for key, line, value in (
        ("kappa", 'kappa = "hutchinson"', "inf"), ("kappa", 'kappa = "hutchinson"', "-1"),
        ("kappa", 'kappa = "hutchinson"', '"timoshenko"'),
        ("me", "me = 1e-4", "inf"), ("me", "me = 1e-4", "nan"),
        ("phase_deg", "phase_deg = 0", "inf"), ("phase_deg", "phase_deg = 0", '"north"'),
        ("g", "g = 9.81", "inf"), ("g", "g = 9.81", "nan"), ("direction", 'direction = "-v"', '"up"'),
        ("nu", "nu = 0.3", "-1"), ("nu", "nu = 0.3", "0.5"), ("nu", "nu = 0.3", "nan"),
        ("inner_diameter", "inner_diameter = 0.0", "0.03"), ("inner_diameter", "inner_diameter = 0.0", "-0.01"),
        ("elements", "elements = 4", "0"), ("elements", "elements = 4", "-2"),
        ("elements", "elements = 4", "1.5"), ("elements", "elements = 4", '"4"'),
        ("node", "node = 2\nmass = 2.0", "9\nmass = 2.0"), ("node", "node = 2\nmass = 2.0", "-1\nmass = 2.0"),
        ("node", "node = 2\nmass = 2.0", "1.5\nmass = 2.0"),
        ("J_p", "J_p = 0.02", "inf"), ("J_d", "J_d = 0.01", "-0.01"),
        ("type", 'type = "linear"', '"magnetic"'),
        ("cvv", "cvv = 100", "-inf"), ("n_balls", "n_balls = 8", "0"), ("n_balls", "n_balls = 8", "2.5"),
        ("clearance", "clearance = 1e-5", "-1e-5"), ("linear_stiffness", "linear_stiffness = 1e8", "nan"),
        ("outer_race_radius", "outer_race_radius = 0.015", "0.005"),
        ("clearance", "clearance = 2e-4", "0"), ("clearance", "clearance = 2e-4", "inf"),
        ("alpha", "alpha = 1.0", "-1"), ("beta", "beta = 1e-5", "nan"),
        ("E", "E = 2.1e11", "1e300"), ("length", "length = 0.3", "1e300"),
        ("me", "me = 1e-4", "1e300"),
        ("outer_diameter", "outer_diameter = 0.02", "1e-300"),
        ("friction", "friction = 0.2", "-0.1"), ("friction", "friction = 0.2", "nan"),
        ("clearance", "clearance = 3e-4", "-3e-4"),
        ("force_v", "force_v = -50.0", "inf"), ("force_v", "force_v = -50.0", '"down"'),
        ("moment_y", "moment_y = 1.0", "1e300"),
        ("node", "node = 3\nforce_v = -50.0", "11\nforce_v = -50.0"),
    ):
        yield f"{key}={value.splitlines()[0]}", line, f"{key} = {value}", (key,)


def model_cases():
    for id, old, new, names in key_cases():
        yield model_case(id, changed(old, new), names)
    yield model_case("unknown-key", changed("rho = 7800", "rho = 7800\nrhoo = 7800"), ("rhoo",))
    yield model_case("unknown-table", BASE + "\n[bearings]\nnode = 0\n", ("bearings",))
    yield model_case("missing-rho", changed("rho = 7800", ""), ("rho",))
    yield model_case("missing-length", changed("length = 0.3", ""), ("length",))
    yield model_case("unknown-material", changed("elements = 4", 'elements = 4\nmaterial = "steeel"'), ("steeel",))
    yield model_case("G-and-nu", changed("nu = 0.3", "nu = 0.3\nG = 8e10"), ("nu",))
    yield model_case("me-and-eccentricity", changed("me = 1e-4", "me = 1e-4\neccentricity = 1e-5"), ("eccentricity",))
    yield model_case("unbalance-not-at-a-disc", changed("node = 2\nme = 1e-4", "node = 3\nme = 1e-4"), ("unbalance",))
    yield model_case("bearing-node-outside", changed('node = 0\ntype = "linear"', 'node = 7\ntype = "linear"'), ("node",))
    yield model_case("support-without-a-bearing", changed("[damping]", "[[support]]\nnode = 2\nmass = 5.0\nk = 1e7\n\n[damping]"),
                     ("support", "node"))
    yield model_case("support-mass=0", changed("[damping]", "[[support]]\nnode = 0\nmass = 0.0\nk = 1e7\n\n[damping]"),
                     ("support", "mass"))
    yield model_case("point_mass-at-a-disc", changed("[damping]", "[[point_mass]]\nnode = 2\nmass = 1.0\n\n[damping]"),
                     ("point_mass", "disc"))
    yield model_case("closure", changed("pressure_drop = 1e5", 'pressure_drop = 1e5\nclosure = "other"'), ("closure",))
    yield model_case("max_deflection=0", changed("linear_stiffness = 1e8", "linear_stiffness = 1e8\nmax_deflection = 0"),
                     ("max_deflection",))
    yield model_case("node-label-outside", BASE + '9 = "nowhere"\n', ("9",))
    yield model_case("node-label-not-text", BASE + "1 = 5\n", ("node_labels",))
    yield model_case("name-not-text", changed('name = "catalogue"', "name = 5"), ("name",))
    yield model_case("shaft-not-a-table-list", "shaft = 5\n" + without("[[shaft]]"), ("shaft",))
    yield model_case("no-shaft", without("[[shaft]]"), ("shaft",))
    yield model_case("no-material", without("[materials.steel]"), ("steel",))
    yield model_case("toml-syntax", BASE.replace("E = 2.1e11", "E = = 2.1e11"), ("line",))
    yield model_case("toml-duplicate-key", changed("rho = 7800", "rho = 7800\nrho = 7900"), ("line",))
    yield model_case("empty-file", "", ("shaft",))
    yield model_case("two-bearings-one-node", BASE + '\n[[bearing]]\nnode = 0\ntype = "linear"\nkvv = 1e6\nkww = 1e6\n',
                     ("bearing", "node 0"))
    journal = 'type = "journal"\ndiameter = 0.02\nlength = 0.008\nclearance = {c}\nviscosity = 0.02'
    linear = 'type = "linear"\nkvv = 1e7\nkww = 1e7\ncvv = 100\ncww = 100'
    yield model_case("journal-clearance", changed(linear, journal.format(c="0.02")), ("clearance",))
    yield model_case("journal-diameter-and-radius", changed(linear, journal.format(c="4e-5") + "\nradius = 0.01"),
                     ("diameter", "radius"))
    ring = ('type = "floating_ring"\ninner_diameter = 0.02\ninner_length = 0.008\ninner_clearance = 2e-5\n'
            'outer_diameter = {d}\nouter_length = 0.01\nouter_clearance = 5e-5\nviscosity = 0.008\nring_mass = 0.01')
    yield model_case("floating-ring-inside-its-bore", changed(linear, ring.format(d="0.02")), ("outer_radius",))
    yield model_case("floating-ring-viscosities", changed(linear, ring.format(d="0.03") + "\ninner_viscosity = 0.01"),
                     ("viscosity", "inner_viscosity"))
    yield model_case("deep-nesting", BASE + "deep = " + "[" * 10000 + "]" * 10000 + "\n", ())
    yield Case("model-utf16", MODAL, 2, ("model.toml", "UTF-8"), {"model.toml": BASE.encode("utf-16")})
    yield Case("model-binary", MODAL, 2, ("model.toml", "UTF-8"), {"model.toml": bytes(range(256)) * 4})
    yield Case("model-missing", MODAL, 2, ("model.toml",))
    yield Case("model-is-a-fifo", MODAL, 2, ("model.toml", "FIFO"), {"model.toml": FIFO})  # refused, never opened
    yield Case("model-is-a-folder", ["modal", "{dir}", "--no-plots", "--out", "{dir}/out"], 2, ("{dir}",))
    yield Case("model-is-a-results-file", ["modal", "{dir}/modal_0rpm.nc", "--no-plots", "--out", "{dir}/out"], 2,
               ("modal_0rpm.nc",), {"modal_0rpm.nc": b"CDF\x01\x00\x00\x00\x00" + bytes(range(128, 256))})
    yield Case("model-is-a-summary", ["modal", "{dir}/summary.json", "--no-plots", "--out", "{dir}/out"], 2,
               ("summary.json",), {"summary.json": json.dumps({"model": "x", "files": []})})
    yield Case("element-python-file", MODAL, 2, ("model.toml", "element"),
               {"model.toml": changed("elements = 4", 'elements = 4\nelement = "evil.py"'),
                "evil.py": "raise SystemExit('the model file ran code')\n"})
    yield Case("element-missing-file", MODAL, 2, ("model.toml", "element", "nowhere.py"),
               {"model.toml": changed("elements = 4", 'elements = 4\nelement = "nowhere.py"')})


BUNDLED = ["--no-plots", "--out", "{dir}/out"]


def option_cases():
    """(command, argv after it, names) of bad options of every command, on the bundled turbocharger."""
    for command in ("modal", "campbell"):
        for value in ("0", "-3", "1.5", "x", "1e3"):
            yield command, ["--modes", value], ("--modes", value)
    yield "modal", ["--modes", "1000"], ("--modes", "1000")
    yield "campbell", ["--modes", "1000"], ("--modes", "1000")
    for command in ("modal", "static", "transient", "run"):
        for value in ("nan", "inf", "-inf", "1e300", "-100", "fast"):
            yield command, ["--speed-rpm", value], ("--speed-rpm", value)
    for command in ("campbell", "unbalance"):  # LOW:HIGH:N from rest, N >= 2, or an increasing list
        for value in ("500:100:3", "500:500:3", "0:nan:3", "-1:100:3", "0:100:1", "0:100:1000000000", "200,100", "100",
                      "0:100", "0:100:2:3"):
            yield command, ["--speeds-rpm", value], ("--speeds-rpm", value)
    for value in ("a", "1,,2", "0", "-1", "nan", "inf"):
        yield "campbell", ["--orders", value], ("--orders",)
    for value in ("2:1", "x:1:2", "1:nan:2", "-1:1:2", "1:1:2:3", "1:1:1e999"):
        yield "static", ["--load", value], ("--load", value)
    yield "static", ["--load", "99:1:2"], ("--load", "99")
    for value in ("x", "-1", "1;2"):
        yield "unbalance", ["--nodes", value], ("--nodes",)
    yield "unbalance", ["--nodes", "99"], ("--nodes", "99")
    for value in ("-0.1", "1.5", "x", "0.02,,0.05", "nan"):
        yield "unbalance", ["--modal-damping", value], ("--modal-damping",)
    for value in ("9000:3000", "3000", "0:9000", "a:b"):
        yield "unbalance", ["--operating-speeds-rpm", value], ("--operating-speeds-rpm",)
    for command in ("transient", "sweep", "bifurcation"):
        for value in ("0", "-1e-4", "nan", "inf"):
            yield command, ["--step", value], ("--step", value)
        yield command, ["--step", "1", "--t-end", "0.01"], ("--step", "--t-end")
        for value in ("0", "-1", "nan", "inf"):
            yield command, ["--t-end", value], ("--t-end", value)
        # 1e12 steps of q, q̇, q̈ of the turbocharger's 20 coordinates: 480 TB, more than any machine's memory
        yield command, ["--t-end", "1e6", "--step", "1e-6"], ("--t-end", "--step", "memory")
    for value in ("0", "-1", "2.5"):
        yield "transient", ["--output-every", value], ("--output-every", value)
    for command in ("transient", "sweep"):  # 0.25 s is 2.5 steps of 0.1 s
        yield command, ["--t-end", "0.25", "--step", "0.1"], ("--t-end", "--step", "0.25")
    yield "transient", ["--output-every", "1000", "--t-end", "0.01"], ("--output-every", "1000")
    for value in ("0.5", "-1", "nan"):
        yield "transient", ["--alpha", value], ("--alpha", value)
        yield "sweep", ["--alpha", value], ("--alpha", value)
    for value in ("0", "1", "-1e-8", "nan"):
        yield "transient", ["--newton-rtol", value], ("--newton-rtol", value)
    for value in ("0", "-500", "nan", "1e300"):
        yield "transient", ["--ramp-to-rpm", value], ("--ramp-to-rpm", value)
    yield "transient", ["--ramp-to-rpm", "2000", "--speed-rpm", "0"], ("--ramp-to-rpm", "--speed-rpm")
    yield "transient", ["--scheme", "euler"], ("--scheme", "euler")
    yield "transient", ["--start", "moving"], ("--start", "moving")
    for value in ("-1", "nan", "inf"):
        yield "run", ["--t-end", value], ("--t-end", value)
    yield "run", ["--t-end", "1e-5"], ("--t-end", "step")  # shorter than the transient's one step
    for value in ("0:0", "0:-1", "0:nan", "100:50", "-1:100", "30000", "0:100:3"):  # LOW:HIGH, 0 <= LOW < HIGH
        yield "run", ["--speeds-rpm", value], ("--speeds-rpm", value)
    for value in ("5000:1000:3", "1000:1000:3", "1000:2000", "1000:2000:0", "1000:2000:x", "0:1000:3", "1,1",
                  "1000,,2000", "nan", "-1000", "1000:inf:2", "1:2:1000000000"):
        yield "sweep", ["--speeds-rpm", value], ("--speeds-rpm", value)
    for option, values in (("--monte-carlo", ("-1", "x", "1000000000")), ("--seed", ("-1", "1.5")),
                           ("--unbalance-spread", ("-1", "100", "nan")), ("--clearance-spread", ("150", "inf")),
                           ("--workers", ("0", "-2", "x"))):
        for value in values:
            yield "sweep", [option, value], (option, value)
    yield "sweep", ["--speeds-rpm", "1000:2000:1000", "--monte-carlo", "1000"], ("--speeds-rpm", "--monte-carlo")
    for command, high_nan in (("continue", "10000:nan"), ("whirl", ":nan"), ("bifurcation", "1000:nan:3")):
        yield command, ["--node", "99"], ("--node", "99")
        yield command, ["--node", "-1"], ("--node", "-1")
        yield command, ["--speeds-rpm", high_nan], ("--speeds-rpm", high_nan)
    for command in ("continue", "whirl"):
        yield command, ["--max-points", "0"], ("--max-points", "0")
    yield "bifurcation", ["--speeds-rpm", "1000:2000:0"], ("--speeds-rpm", "1000:2000:0")
    for value in ("12000:12000", "0:20000", "12000", "1:2:3", ":20000"):  # START:END, two different speeds > 0
        yield "continue", ["--speeds-rpm", value], ("--speeds-rpm", value)
    for option in ("--steps-per-cycle", "--segments", "--harmonics", "--samples"):
        yield "continue", [option, "0"], (option, "0")
    for value in ("-0.05", "0", "nan"):
        yield "continue", ["--arc-step", value], ("--arc-step", value)
        yield "whirl", ["--arc-step", value], ("--arc-step", value)
    yield "continue", ["--step", "0.05"], ("--step",)  # a time step; the continuation's is --arc-step
    yield "whirl", ["--step", "60"], ("--step",)
    yield "continue", ["--harmonics", "8"], ("--harmonics", "--method")
    yield "continue", ["--condensed"], ("--condensed", "--method")
    yield "continue", ["--method", "hb", "--harmonics", "8", "--samples", "16"], ("--samples", "--harmonics")
    yield "continue", ["--dof", "theta"], ("--dof", "theta")
    for value in ("9000:5000", "9000:9000", "0:5000", "5000", "9000:"):  # [START]:END, START < END
        yield "whirl", ["--speeds-rpm", value], ("--speeds-rpm", value)
    for option, value in (("--harmonics", "0"), ("--amplitude", "0"), ("--amplitude", "nan"), ("--arc-step", "-60"),
                          ("--bearings", "magnetic")):
        yield "whirl", [option, value], (option, value)
    for value in ("9000:5000:3", "5000:5000:3", "0:1000:3", "2000,1000", "1000,1000"):
        yield "bifurcation", ["--speeds-rpm", value], ("--speeds-rpm", value)
    for value in ("0.5", "-1", "nan"):
        yield "bifurcation", ["--alpha", value], ("--alpha", value)
    yield "bifurcation", ["--scheme", "euler"], ("--scheme", "euler")
    for value in ("1", "-0.1", "nan"):
        yield "bifurcation", ["--skip", value], ("--skip", value)
    yield "bifurcation", ["--workers", "0"], ("--workers", "0")
    yield "bifurcation", ["--sampling", "fortnightly"], ("--sampling", "fortnightly")
    frf = ["--input", "2:v", "--output", "2:v", "--frequencies-hz", "1:10:3"]
    yield "frf", ["--input", "2:x", *frf[2:]], ("--input", "2:x")
    yield "frf", ["--input", "99:v", *frf[2:]], ("--input", "99")
    yield "frf", [*frf[:2], "--output", "2:v", "7:w", *frf[4:]], ("--output", "7")
    for value in ("10:1:3", "-1:10:3", "1:nan:3", "5,1", "1:10", "1:2e6:3"):
        yield "frf", [*frf[:5], value], ("--frequencies-hz", value)
    yield "frf", [*frf, "--synchronous", "--speed-rpm", "100"], ("--synchronous", "--speed-rpm")
    yield "frf", [*frf, "--kind", "compliance"], ("--kind", "compliance")
    yield "frf", [*frf, "--modal-damping", "2"], ("--modal-damping", "2")
    for value in ("0", "-1", "nan"):
        yield "stability", ["--speed-rpm", value, "--qa-n-m", "1e5"], ("--speed-rpm", value)
    yield "stability", ["--speed-rpm", "1e4"], ("--stage", "--qa-n-m")
    yield "stability", ["--speed-rpm", "1e4", "--qa-n-m", "-1"], ("--qa-n-m", "-1")
    for value in ("2:50:60", "2:50:60:0", "2:x:60:5", "-2:50:60:5"):
        yield "stability", ["--speed-rpm", "1e4", "--stage", value], ("--stage", value)
    yield "stability", ["--speed-rpm", "1e4", "--stage", "9:50:60:5"], ("--stage", "9")
    yield "stability", ["--speed-rpm", "1e4", "--stage", "2:50:60:5:1.2", "--machine", "turbine"], ("--stage", "--machine")
    yield "stability", ["--speed-rpm", "1e4", "--qa-n-m", "1e5", "--machine", "pump"], ("--machine", "pump")
    yield "stability", ["--speed-rpm", "1e4", "--qa-n-m", "1e5", "--nodes", "99"], ("--nodes", "99")
    for option, value in (("--multiples", "0.5"), ("--points", "2")):
        yield "stability", ["--speed-rpm", "1e4", "--qa-n-m", "1e5", option, value], (option, value)
    yield "derive", ["--energies", "{dir}/energies.py"], ("--energies", "--out")
    for value in ("0", "x"):
        yield "derive", ["--workers", value], ("--workers", value)


def command_cases():
    for command, argv, names in option_cases():
        tail = [] if command == "derive" else BUNDLED
        yield Case(f"{command} {' '.join(argv)}", [command, *argv, *tail], 2, names)
    yield Case("out-is-a-file", ["modal", "--no-plots", "--out", "{dir}/taken"], 2, ("--out", "taken"), {"taken": "a file"})
    yield Case("out-under-a-file", ["modal", "--no-plots", "--out", "{dir}/taken/sub"], 2, ("--out", "taken"), {"taken": "x"})
    yield Case("out-is-a-results-file", ["campbell", "--no-plots", "--out", "{dir}/campbell.nc"], 2, ("--out", "campbell.nc"),
               {"campbell.nc": b"CDF\x01"})
    yield Case("unbalance-of-a-balanced-rotor", ["unbalance", "{dir}/model.toml", "--no-plots", "--out", "{dir}/out"], 2,
               ("model.toml", "unbalance"), {"model.toml": without("[[unbalance]]")})
    yield Case("clearance-spread-without-ball-bearings",
               ["sweep", "{dir}/model.toml", "--monte-carlo", "2", "--workers", "1", "--no-plots", "--out", "{dir}/out"], 2,
               ("clearance",), {"model.toml": NO_BALL_BEARING})
    yield Case("bifurcation-ball-pass-without-ball-bearings",
               ["bifurcation", "{dir}/model.toml", "--sampling", "ball_pass", "--no-plots", "--out", "{dir}/out"], 2,
               ("ball",), {"model.toml": NO_BALL_BEARING})


VALUES = "L=0.1,rho=7800,D_o=0.05,E=2.1e11,G_shear=8.1e10,nu=0.3"


def verify_cases():
    def text(id, body, names, extra=()):
        return Case(f"verify-text-{id}", ["verify", "{dir}/m.txt", *extra], 2, ("m.txt", *names), {"m.txt": body})

    def numeric(id, name, body, names, extra=("--matrix", "M", "--values", VALUES)):
        return Case(f"verify-{id}", ["verify", f"{{dir}}/{name}", *extra], 2, (name, *names), {name: body})

    yield text("syntax", "M[1,1] = (rho*A\n", ("line 1",))
    yield text("unknown-symbol", "M[1,1] = rho*A*Q\n", ("Q",))
    yield text("index-zero", "M[0,1] = rho\n", ("line 1",))
    yield text("python-code", "M[1,1] = __import__('os')\n", ("line 1",))
    yield text("symmetric-disagrees", "M[1,2] = rho\nM[2,1] = A\nsymmetric M\n", ("symmetric",))
    yield text("bad-keyword", "sizes M 8\n", ("sizes",))
    yield text("10000-digit-literal", "M[1,1] = " + "9" * 10000 + "\n", ("line 1",))
    yield text("10000-parentheses", "M[1,1] = " + "(" * 10000 + "1" + ")" * 10000 + "\n", ("line 1",))
    yield text("power-tower", "M[1,1] = 9**9**9**9\n", ("line 1",))
    yield text("caret-tower", "M[1,1] = 10^10^10\n", ("line 1",))
    yield text("huge-exponent-literal", "M[1,1] = 1e999999999\n", ("line 1",))
    yield text("utf16", "M[1,1] = rho\n".encode("utf-16"), ())
    yield Case("verify-missing-file", ["verify", "{dir}/absent.txt"], 2, ("absent.txt",))
    yield Case("verify-unknown-format", ["verify", "{dir}/m.dat"], 2, ("m.dat",), {"m.dat": "1 2\n"})
    yield numeric("mtx-bad-header", "m.mtx", "%%MatrixMarket matrix nonsense\n1 1 1\n1 1 1.0\n", ())
    yield numeric("mtx-complex", "m.mtx", "%%MatrixMarket matrix coordinate complex general\n8 8 1\n1 1 1.0 2.0\n",
                  ())
    yield numeric("mtx-huge-header", "m.mtx", "%%MatrixMarket matrix coordinate real general\n100000000 100000000 1\n1 1 1.0\n",
                  ())
    yield numeric("mtx-without-matrix", "m.mtx", "%%MatrixMarket matrix coordinate real general\n8 8 1\n1 1 1.0\n",
                  ("--matrix",), extra=("--values", VALUES))
    yield Case("verify-mtx-wrong-size", ["verify", "{dir}/m.mtx", "--matrix", "M", "--values", VALUES], 2, ("M", "8"),
               {"m.mtx": "%%MatrixMarket matrix coordinate real general\n2 2 1\n1 1 1.0\n"})  # the shaft element is 8×8
    yield numeric("csv-text", "m.csv", "1, 2\nx, 4\n", ("line 2",))
    yield numeric("csv-ragged", "m.csv", "1, 2\n3\n", ("rows",))
    yield numeric("csv-nan", "m.csv", "\n".join([", ".join(["nan"] * 8)] * 8) + "\n", ())
    yield numeric("csv-empty", "m.csv", "# nothing\n", ())
    good = "\n".join([", ".join(["1"] * 8)] * 8) + "\n"
    for values, names in (("L=0," + VALUES[6:], ("L",)), (VALUES.replace("nu=0.3", "nu=-1"), ("nu",)),
                                 (VALUES.replace("E=2.1e11", "E=abc"), ("E",)), ("L", ("L",)),
                                 (VALUES.replace("rho=7800", "rho=nan"), ("rho",))):
        yield Case(f"verify-values-{'-'.join(names)}-{values[:5]}", ["verify", "{dir}/m.csv", "--matrix", "M", "--values", values],
                   2, ("--values", *names), {"m.csv": good})
    for rtol in ("-1", "nan", "0", "inf"):
        yield Case(f"verify-rtol-{rtol}", ["verify", "{dir}/m.csv", "--matrix", "M", "--values", VALUES, "--rtol", rtol], 2,
                   ("--rtol",), {"m.csv": good})
    yield Case("verify-values-file-missing", ["verify", "{dir}/m.csv", "--matrix", "M", "--values-file", "{dir}/p.toml"], 2,
               ("p.toml",), {"m.csv": good})
    yield Case("verify-values-file-text", ["verify", "{dir}/m.csv", "--matrix", "M", "--values-file", "{dir}/p.toml"], 2,
               ("p.toml", "L"), {"m.csv": good, "p.toml": 'L = "long"\n'})
    yield Case("verify-values-file-syntax", ["verify", "{dir}/m.csv", "--matrix", "M", "--values-file", "{dir}/p.toml"], 2,
               ("p.toml",), {"m.csv": good, "p.toml": "L = = 1\n"})


SWEEP = ["sweep", "--speeds-rpm", "3000", "--t-end", "0.01", "--workers", "1", "--no-plots", "--out", "{dir}/out"]


def sweep_cases():
    """Results folders of a sweep that cannot be resumed: refused before any point runs."""
    yield Case("sweep-folder-is-a-file", SWEEP, 2, ("sweep",), {"out/sweep": "a file"})
    yield Case("sweep-points-is-a-file", SWEEP, 2, ("points",), {"out/sweep/points": "a file"})
    yield Case("sweep-header-is-a-folder", SWEEP, 2, ("sweep.json",), {"out/sweep/sweep.json/x": "a file"})
    yield Case("sweep-index-is-a-folder", SWEEP, 2, ("index.jsonl",), {"out/sweep/index.jsonl/x": "a file"})
    yield Case("sweep-another-sweep", SWEEP, 2, ("out/sweep",),
               {"out/sweep/sweep.json": json.dumps({"format": "rotorgen-sweep 1", "runner": {"runner": "campbell"}, "n_tasks": 1})})
    for id, text in (("torn", '{"format": "rotorgen-sw'), ("empty", ""), ("null", "null"), ("list", "[1, 2]")):
        yield Case(f"sweep-header-{id}", SWEEP, 2, ("sweep.json",), {"out/sweep/sweep.json": text})


CASES = [*model_cases(), *command_cases(), *verify_cases(), *sweep_cases()]


def params(cases):
    return [pytest.param(c, id=c.id) for c in cases]


def run_case(case, folder, capsys):
    for name, content in case.files.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if content is FIFO:
            os.mkfifo(path)
        elif isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8")
    try:
        status = main([a.replace("{dir}", str(folder)) for a in case.argv])
    except SystemExit as exc:  # argparse's refusal of a value
        status = exc.code
    out, err = capsys.readouterr()
    return status, out, err


def test_the_catalogue_is_large():
    assert len(CASES) >= 150
    assert len({c.id for c in CASES}) == len(CASES)


def test_the_base_model_runs(tmp_path, capsys):
    """The control: BASE itself is a good model, so every model case fails by its one change."""
    status, _, err = run_case(model_case("base", BASE, ()), tmp_path, capsys)
    assert status == 0, err


#: Library text that names no input (LAPACK, NumPy, float(), codecs, OSError's own form).
RAW = ("geev", "array must not contain infs or NaNs", "could not convert string to float", "codec can't", "[Errno",
       "invalid literal for int()")


@pytest.mark.parametrize("case", params(CASES))
def test_bad_input(case, tmp_path, capsys):
    status, out, err = run_case(case, tmp_path, capsys)
    assert "Traceback" not in out + err
    assert not [raw for raw in RAW if raw in err], err
    assert status == case.status, err
    for name in case.names:
        assert name.replace("{dir}", str(tmp_path)) in err, (name, err)
