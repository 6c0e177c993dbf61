"""Every bad input the API refuses, with the parameter its message must name.

One table serves the test (tests/test_bad_inputs.py: each raises ValueError naming the
parameter) and the documentation (docs/verification.md lists each with its message).
"""

from __future__ import annotations

import math

import stickslip as ss

NAN, INF = math.nan, math.inf


def _osc(**kw):
    return lambda: ss.Oscillator(**kw)


def _general(**kw):
    base = dict(omega=1.0, amplitudes=[1.0], multiples=[1])
    base.update(kw)
    return lambda: ss.Oscillator.general(**base)


def _paper():
    return ss.Oscillator(eta=2.304, M=3, N=5)


# (what, call, names that must appear in the message)
API_CASES = [
    ("negative damping lam=-1", _osc(lam=-1.0), ["lam", ">= 0"]),
    ("static below kinetic friction xfs=1 < xfk=2", _osc(xfs=1.0, xfk=2.0), ["xfs", "xfk"]),
    ("non-integer M=1.5", _osc(M=1.5), ["M", "positive integer"]),
    ("M=0", _osc(M=0), ["M", "positive integer"]),
    ("negative N=-2", _osc(N=-2), ["N", "positive integer"]),
    ("M, N not coprime (2, 4): refused, with the reduced pair", _osc(M=2, N=4),
     ["M", "N", "coprime", "M=1, N=2"]),
    ("boolean M=True", _osc(M=True), ["M"]),
    ("eta=0", _osc(eta=0.0), ["eta", "> 0"]),
    ("eta=-1", _osc(eta=-1.0), ["eta"]),
    ("eta=NaN", _osc(eta=NAN), ["eta", "finite"]),
    ("eta=inf", _osc(eta=INF), ["eta", "finite"]),
    ("u0=inf", _osc(u0=INF), ["u0", "finite"]),
    ("negative amplitude u0=-0.1", _osc(u0=-0.1), ["u0", ">= 0"]),
    ("xv=NaN", _osc(xv=NAN), ["xv", "finite"]),
    ("xfk=-1", _osc(xfk=-1.0), ["xfk", ">= 0"]),
    ("xfs=inf", _osc(xfs=INF), ["xfs", "finite"]),
    ("eta given as a string '2'", _osc(eta="2"), ["eta", "real number"]),
    ("lam=None", _osc(lam=None), ["lam", "real number"]),
    ("complex xv=1j", _osc(xv=1j), ["xv", "real number"]),
    ("general: amplitudes and multiples of different lengths",
     _general(multiples=[1, 2]), ["amplitudes", "multiples", "same length"]),
    ("general: no harmonic", _general(amplitudes=[], multiples=[]), ["amplitudes"]),
    ("general: multiple 0", _general(multiples=[0]), ["multiples[0]", "positive integer"]),
    ("general: negative amplitude", _general(amplitudes=[-1.0]), ["amplitudes[0]", ">= 0"]),
    ("general: NaN phase", _general(phases=[NAN]), ["phases[0]", "finite"]),
    ("general: omega=0", _general(omega=0.0), ["omega", "> 0"]),
    ("general: unknown friction keyword", _general(mu=1.0), ["mu", "allowed"]),
    ("replace with an unknown field", lambda: _paper().replace(gamma=1.0), ["gamma", "allowed"]),
    ("replace breaking a constraint", lambda: _paper().replace(xfs=1.0), ["xfs", "xfk"]),
    ("simulate: not an Oscillator", lambda: ss.simulate("osc", 10.0), ["osc", "Oscillator"]),
    ("simulate: t_end < t0", lambda: ss.simulate(_paper(), 1.0, t0=5.0), ["t_end", "t0"]),
    ("simulate: t_end=NaN", lambda: ss.simulate(_paper(), NAN), ["t_end", "finite"]),
    ("simulate: dt=0", lambda: ss.simulate(_paper(), 10.0, dt=0.0), ["dt", "> 0"]),
    ("simulate: dt=-1", lambda: ss.simulate(_paper(), 10.0, dt=-1.0), ["dt"]),
    ("simulate: dt giving > 5e7 samples", lambda: ss.simulate(_paper(), 1e3, dt=1e-6),
     ["dt", "samples"]),
    ("simulate: x0=inf", lambda: ss.simulate(_paper(), 10.0, x0=INF), ["x0", "finite"]),
    ("simulate: v0=NaN", lambda: ss.simulate(_paper(), 10.0, v0=NAN), ["v0", "finite"]),
    ("simulate: t0=inf", lambda: ss.simulate(_paper(), 10.0, t0=INF), ["t0", "finite"]),
    ("simulate: max_events=0", lambda: ss.simulate(_paper(), 10.0, max_events=0),
     ["max_events"]),
    ("stick_slip_map: n=0", lambda: ss.stick_slip_map(_paper(), 0), ["n", "[1,"]),
    ("stick_slip_map: n=2.5", lambda: ss.stick_slip_map(_paper(), 2.5), ["n", "integer"]),
    ("stick_slip_map: huge n=10**12", lambda: ss.stick_slip_map(_paper(), 10**12), ["n"]),
    ("stick_slip_map: transient=-1", lambda: ss.stick_slip_map(_paper(), 5, transient=-1),
     ["transient"]),
    ("stick_slip_map: n given as a string", lambda: ss.stick_slip_map(_paper(), "10"), ["n"]),
    ("lyapunov: n=0", lambda: ss.lyapunov(_paper(), n=0), ["n"]),
    ("lyapunov: x0=NaN", lambda: ss.lyapunov(_paper(), n=5, x0=NAN), ["x0"]),
    ("poincare_section: phase=7 (outside [0, 2 pi))",
     lambda: ss.poincare_section(_paper(), 5, phase=7.0), ["phase", "2*pi"]),
    ("poincare_section: phase=NaN", lambda: ss.poincare_section(_paper(), 5, phase=NAN),
     ["phase"]),
    ("poincare_section: n=-3", lambda: ss.poincare_section(_paper(), -3), ["n"]),
]


def api_messages() -> list[tuple[str, str]]:
    """(case, message) for every API case (the message of the ValueError it raises)."""
    out = []
    for what, call, _ in API_CASES:
        try:
            call()
        except ValueError as exc:
            out.append((what, str(exc)))
        else:
            out.append((what, "(NO ERROR RAISED)"))
    return out


# (command line after `stickslip`, what the one-line message must contain); exit code 2
CLI_CASES = [
    ("lyapunov --eta -1", ["eta", "> 0"]),
    ("lyapunov --eta nan", ["eta", "finite"]),
    ("lyapunov --eta abc", ["--eta", "invalid float"]),
    ("lyapunov --lam inf", ["lam", "finite"]),
    ("lyapunov --M 2 --N 4", ["coprime", "M=1, N=2"]),
    ("lyapunov --M 1.5", ["--M", "invalid int"]),
    ("lyapunov --xfs 1", ["xfs", "xfk"]),
    ("lyapunov --n 0", ["n must be an integer"]),
    ("lyapunov --n 1000000000000", ["n must be an integer"]),
    ("lyapunov --v0 inf", ["v0", "finite"]),
    ("lyapunov --harmonic 1,x", ["--harmonic"]),
    ("lyapunov --harmonic 1,0", ["multiples[0]"]),
    ("simulate --t-end -5", ["t_end", "t0"]),
    ("simulate --dt 0", ["dt", "> 0"]),
    ("simulate --x0 nan", ["x0", "finite"]),
    ("map --transient -1", ["transient"]),
    ("poincare --phase 9", ["phase", "2*pi"]),
    ("bifurcation --parameter foo --range 1 2", ["parameter", "foo"]),
    ("bifurcation --parameter eta --range 2 1 --num 0", ["--num"]),
    ("frobnicate", ["invalid choice", "frobnicate"]),
    ("sweep --grid eta=1:2:0 --grid u0=0.1:1:3", ["--grid", "eta"]),
    ("sweep --grid foo=1:2:3", ["foo", "parameter"]),
    ("plot-map {tmp}/missing.zarr", ["store", "cannot be read"]),
    ("plot-map {tmp}/foreign.zarr", ["store", "cannot be read"]),
]


def cli_message(argv: list[str]) -> tuple[object, str]:
    """(exit code, stderr) of ``stickslip argv`` run in this process."""
    import contextlib
    import io

    from stickslip.face.cli import main

    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(argv)
        except SystemExit as exc:
            code = exc.code
    return code, err.getvalue()


def cli_messages(tmp) -> list[tuple[str, object, str]]:
    """(command, exit code, message) for every CLI case; ``tmp`` holds the foreign store."""
    import shlex
    from pathlib import Path

    (Path(tmp) / "foreign.zarr").write_text("not a zarr store\n")
    out = []
    for cmd, _ in CLI_CASES:
        code, err = cli_message(shlex.split(cmd.format(tmp=tmp)))
        out.append((cmd, code, err.strip()))
    return out
