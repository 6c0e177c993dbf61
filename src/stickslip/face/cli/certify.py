"""`stickslip certify`: computer-assisted proofs of periodic orbits of H (issue 24), written
as JSON with every enclosure as its midpoint and radius, each written out exactly."""

from __future__ import annotations

import json
from pathlib import Path

from flint import arb

from .options import add_oscillator_options, check_output, oscillator_from, subcommand

__all__ = ["register", "ball", "proof_json", "any_proof_json"]

EXAMPLES = {
    "certify": "stickslip certify --M 1 --N 3 --eta 2.46 -o fig3b.json   # Fig. 3(b)'s four "
               "period-1 orbits proven, two of them stable\n"
               "  stickslip certify --M 3 --N 5 --eta 2.304 --chaos -o chaos.json   # entropy "
               ">= 0.0428 proven (~100 s)",
}


def exact_decimal(x) -> str:
    """The exact decimal expansion of an exact arb (a dyadic m 2^e always has one)."""
    m, e = (int(v) for v in x.man_exp())
    if e >= 0:
        return str(m * 2 ** e)
    digits = str(abs(m) * 5 ** (-e)).rjust(-e + 1, "0")
    text = (digits[:e] + "." + digits[e:]).rstrip("0").rstrip(".")
    return ("-" if m < 0 else "") + text


def ball(b) -> dict | None:
    """An arb ball as {"mid": ..., "rad": ...}, both exact decimals: the ball is
    [mid - rad, mid + rad]."""
    if b is None:
        return None
    return {"mid": exact_decimal(b.mid()), "rad": exact_decimal(b.rad())}


def proof_json(proof) -> dict:
    """An OrbitProof as plain JSON types (balls as ``ball``)."""
    return {
        "ok": proof.ok, "reason": proof.reason,
        "period": len(proof.phi) if proof.ok else int(proof.orbit.period),
        "phi": [ball(b) for b in proof.phi], "direction": list(proof.direction),
        "multiplier": ball(proof.multiplier), "stable": proof.stable,
        "derivative": [ball(b) for b in proof.derivative],
        "unique_in": ball(proof.unique_in), "forcing_periods": proof.forcing_periods,
        "events": [{"kind": e.kind, "time": ball(e.time), "mode": e.mode,
                    "slope": ball(e.slope), "x": ball(e.x)} for e in proof.events],
        "float_orbit": {"phi": [float(v) for v in proof.orbit.phi],
                        "multiplier": float(proof.orbit.multiplier)},
    }


def special_json(proof) -> dict:
    """A SpecialProof (a fold or period doubling) as plain JSON types."""
    return {"ok": proof.ok, "reason": proof.reason, "kind": proof.kind,
            "parameter": proof.parameter, "value": ball(proof.value), "phi": ball(proof.phi),
            "float_value": float(proof.point.value)}


def chaos_json(proof) -> dict:
    """A ChaosProof as plain JSON types: the cells' ends are exact floats (written as
    their exact decimals), the entropy bound is the lower end of the ball."""
    return {"ok": proof.ok, "reason": proof.reason, "k": proof.k,
            "entropy": ball(proof.entropy),
            "entropy_lower_bound": None if proof.entropy is None
            else float(proof.entropy.lower()),
            "rate": None if proof.rate is None else str(proof.rate),
            "float_rate": proof.float_rate, "seconds": proof.seconds,
            "intervals": [{"lo": exact_decimal(arb(lo)), "hi": exact_decimal(arb(hi)),
                           "direction": d} for (lo, hi), d in proof.intervals],
            "covers": [list(c) for c in proof.covers]}


def any_proof_json(proof) -> dict:
    """Any proof of ``analysis.certify`` / ``analysis.chaos`` as plain JSON types."""
    from ...analysis.certify import OrbitProof, SpecialProof
    from ...analysis.chaos import ChaosProof
    for kind, write in ((OrbitProof, proof_json), (SpecialProof, special_json),
                        (ChaosProof, chaos_json)):
        if isinstance(proof, kind):
            return {"type": kind.__name__, **write(proof)}
    raise ValueError(f"proof: not a proof of stickslip ({type(proof).__name__})")


def cmd_certify(args):
    from ...analysis.certify import certify
    from ...analysis.orbits import find_orbit, periodic_orbits
    osc = oscillator_from(args)
    if args.chaos:
        return _chaos(args, osc)
    if args.phi is None:
        orbits = periodic_orbits(osc, period=args.period)
    else:
        orbits = [find_orbit(osc, phi=args.phi, period=args.period, direction=args.direction)]
    proofs = [certify(o, radius=args.radius) for o in orbits]
    for p, o in zip(proofs, orbits):
        what = (f"proven, multiplier {p.multiplier}, {'stable' if p.stable else 'not stable'}"
                if p.ok else f"not proven: {p.reason}")
        print(f"period-{o.period} orbit at phi = {o.phi[0]:.12g} (direction "
              f"{int(o.direction[0]):+d}): {what}")
    _write(args.out, {"oscillator": osc.params(), "radius": args.radius,
                      "orbits": [proof_json(p) for p in proofs]})


def _chaos(args, osc):
    """--chaos: certify_chaos, its proof written as JSON."""
    from ...analysis.chaos import certify_chaos
    p = certify_chaos(osc, max_k=args.max_k, cells=args.cells, max_cells=args.max_cells)
    print(f"chaos: proven, topological entropy >= {float(p.entropy.lower()):.6g} (k = {p.k}, "
          f"{len(p.intervals)} intervals, {p.seconds:.1f} s)" if p.ok
          else f"chaos: not proven: {p.reason}")
    _write(args.out, {"oscillator": osc.params(), "chaos": any_proof_json(p)})


def _write(path, doc):
    out = Path(path).expanduser()
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(doc, indent=1) + "\n")
    print(f"wrote {out}")


def _check(args):
    """The options checked before any work."""
    from ...core.model import _real
    _real("--radius", args.radius, 0.0, 0.1, lo_open=True)
    if args.chaos:
        from ...core._runner import check_count
        from ...analysis.chaos import MAX_WORK
        check_count("--max-k", args.max_k, lo=1, hi=200)
        check_count("--cells", args.cells, lo=2, hi=20000)
        check_count("--max-cells", args.max_cells, lo=2, hi=100000)
        if args.cells * args.max_k > MAX_WORK:
            raise ValueError(f"--cells x --max-k must be <= {MAX_WORK}; got {args.cells} x "
                             f"{args.max_k}")
    check_output(args.out, "--out", (".json",))


def register(sub) -> None:
    p = subcommand(sub, "certify", "prove periodic orbits of the map H in ball arithmetic "
                   "(existence, uniqueness in a box, events, multiplier, stability) and "
                   "write the proofs as JSON", cmd_certify, EXAMPLES["certify"])
    add_oscillator_options(p)
    g = p.add_argument_group("the orbits (default: all of the period, periodic_orbits)")
    g.add_argument("--period", type=int, default=1, help="breakaways per cycle (default 1)")
    g.add_argument("--phi", type=float, default=None,
                   help="one orbit instead: Newton from this breakaway phase (find_orbit)")
    g.add_argument("--direction", type=int, choices=(1, -1), default=None,
                   help="slip direction after the breakaway (with --phi; default: both tried)")
    p.add_argument("--radius", type=float, default=1e-7,
                   help="half-width of the phase box of the uniqueness proof (default 1e-7)")
    c = p.add_argument_group("chaos instead (certify_chaos: covering relations of H^k)")
    c.add_argument("--chaos", action="store_true",
                   help="prove a lower bound on the topological entropy instead of orbits")
    c.add_argument("--max-k", type=int, default=12, help="largest power of H searched "
                   "(default 12)")
    c.add_argument("--cells", type=int, default=1024, help="cells per direction (default "
                   "1024)")
    c.add_argument("--max-cells", type=int, default=400, help="most cells proven, ~1-2 s "
                   "each (default 400)")
    p.add_argument("-o", "--out", default="certify.json", help="the JSON file (certify.json)")
    p.set_defaults(check=_check)
