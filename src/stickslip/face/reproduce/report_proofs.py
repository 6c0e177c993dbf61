"""The report's proofs section (issue 24): each claim of the paper with its proven enclosure
(midpoint +- radius) and status, from this run's ``proofs`` study (:mod:`.orbits`)."""

from __future__ import annotations

import math

from ...analysis.certify import OrbitProof, SpecialProof
from ...analysis.chaos import ChaosProof

__all__ = ["proof_section", "enclosure"]


def enclosure(b) -> str:
    """An arb ball as 'midpoint ± radius', the midpoint to 15 digits and the radius
    rounded up by that rounding too: the written interval contains the ball."""
    mid = float(b.mid())
    text = f"{mid:.15g}"
    r = math.nextafter(float(b.rad()) + abs(mid - float(text)) * (1 + 1e-12), math.inf)
    rad = f"{r:.1e}"
    if float(rad) < r:
        m, e = rad.split("e")
        rad = f"{float(m) + 0.1:.1f}e{e}"
    return f"{text} ± {rad}"


def proof_section(rep) -> list:
    """Markdown lines of the section (none when the study did not run)."""
    if "proofs" not in rep.orbits:
        return []
    claims, (t_orbits, t_chaos) = rep.orbits["proofs"]
    lines = ["## Proofs (ball arithmetic)", "",
             "Each claim proven for the exact system by `stickslip.certify` (periodic orbits: "
             "interval Newton on R = H^p - phi - 2 pi k, every event proven a simple root "
             "with no missed switch; folds: Poincare-Miranda on (R, m - 1); doublings: a "
             "parameter interval with m + 1 of opposite proven signs at its ends) and "
             "`stickslip.certify_chaos` (covering relations of H^k: an entropy lower bound). "
             "Enclosures are written midpoint ± radius (the exact balls are in "
             f"`proofs.json`). Times: periodic claims {t_orbits:.1f} s, chaos {t_chaos:.1f} s.",
             "", "| claim | status | proven enclosure | |", "|---|---|---|---|"]
    for claim, proof in claims:
        lines.append(f"| {claim} | {_status(proof)} | {_enclosure(proof)} | "
                     f"{_detail(proof)} |")
    n_ok = sum(p.ok for _, p in claims)
    return lines + ["", f"{n_ok} of {len(claims)} claims proven.", ""]


def _status(proof) -> str:
    return "proven" if proof.ok else "not proven: " + proof.reason.replace("|", "/")


def _enclosure(proof) -> str:
    if not proof.ok:
        return ""
    if isinstance(proof, SpecialProof):
        return f"{proof.parameter} = {enclosure(proof.value)}"
    if isinstance(proof, OrbitProof):
        return f"phi_0 = {enclosure(proof.phi[0])}, m = {enclosure(proof.multiplier)}"
    if isinstance(proof, ChaosProof):
        low = float(proof.entropy.lower())
        shown = math.floor(low * 1e6) / 1e6          # rounded down: still a lower bound
        return f"entropy >= {shown:.6f} (ln {float(proof.rate):.6g} / {proof.k})"
    return ""


def _detail(proof) -> str:
    if isinstance(proof, OrbitProof) and proof.ok:
        return "stable (abs(m) < 1 proven)" if proof.stable else "unstable or not proven stable"
    if isinstance(proof, ChaosProof):
        if proof.ok:
            return (f"k = {proof.k}: {len(proof.intervals)} phase intervals, "
                    f"{len(proof.covers)} proven covering relations, {proof.seconds:.1f} s")
        return f"k = {proof.k}, {proof.seconds:.1f} s"
    return ""
