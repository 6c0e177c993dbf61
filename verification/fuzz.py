"""The fuzz campaign: random valid oscillators, every event checked independently.

    python -m verification.fuzz --n 100000 --seed 1          # writes docs/verification.md

Each case draws a random valid parameter set in the ranges of issue 6 (lam in [0, 5], eta in
[0.05, 20], up to 6 harmonics with random amplitudes, multiples and phases, any sign of x_v,
x_fs >= x_fk; exact special values lam = 0, 2, x_v = 0, x_fs = x_fk with some probability)
and a random start, simulates its first ``--events`` events up to ``--horizon`` time units and
checks them with :mod:`verification.checker`.  Cases run in a worker process watched by a
timer: a case that does not finish within ``--case-timeout`` seconds is a hang (the worker is
killed and restarted past it).  Case i depends only on (seed, i), so any failure is
reproducible with ``case(seed, i)``.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

import stickslip as ss

from .cases import Case, case
from .checker import VERDICTS, check_run

GAVE_UP = 1 << 10    # the engine stopped early with "step limit" (a search gave up)
VERDICTS = {**VERDICTS, GAVE_UP: "engine gave up (step limit)"}

EVENTS = 16          # first events checked per case
HORIZON = 40.0       # time units simulated per case at most
DOC = Path(__file__).resolve().parent.parent / "docs" / "verification.md"
BEGIN, END = "<!-- fuzz:begin -->", "<!-- fuzz:end -->"


def run_case(c: Case, events: int = EVENTS, horizon: float = HORIZON) -> dict:
    """Simulate and check one case; a plain dict for the parent process."""
    t = time.perf_counter()
    traj = ss.simulate(c.osc, c.t0 + horizon, x0=c.x0, v0=c.v0, t0=c.t0, max_events=events)
    t_sim = time.perf_counter() - t
    chk = check_run(c.osc, traj, c.x0, c.v0, c.t0)
    # "max_events reached" is the bound of the campaign; "step limit" means a search gave up
    gave_up = traj.stop_reason == "step limit"
    stop = traj.stop_reason
    return dict(index=c.index, flags=chk.flags | (GAVE_UP if gave_up else 0), events=chk.events,
                kinds=Counter(traj.events.kind.tolist()), stop=stop,
                time_error=chk.max_time_error, state_error=chk.max_state_error,
                margin=chk.min_margin, tangential=chk.tangential,
                evaluations=chk.evaluations, sim_s=t_sim,
                total_s=time.perf_counter() - t, notes=chk.notes[:3])


def _worker(seed, indices, conn, events, horizon, runner, make_case):
    for i in indices:
        conn.send(("start", i))
        try:
            conn.send(("done", runner(make_case(seed, i), events, horizon)))
        except Exception as exc:          # reported as a failure of the case, never hidden
            conn.send(("error", (i, f"{type(exc).__name__}: {exc}")))
    conn.send(("end", None))


def campaign(n: int, seed: int, events: int = EVENTS, horizon: float = HORIZON,
             case_timeout: float = 30.0, progress: bool = True, runner=run_case,
             make_case=case, verdicts=None) -> dict:
    """Run cases 0..n-1 in a watched worker process; returns the aggregate.

    ``runner(case, events, horizon) -> dict`` checks one case (default :func:`run_case`),
    ``make_case(seed, i)`` draws it (default :func:`case`); ``verdicts``: the names of the
    runner's flag bits (default ``VERDICTS``).
    """
    todo = list(range(n))
    results, errors, hangs = [], [], []
    t_start = time.time()
    ctx = mp.get_context("fork")
    while todo:
        parent, child = ctx.Pipe()
        proc = ctx.Process(target=_worker, args=(seed, todo, child, events, horizon, runner,
                                                 make_case), daemon=True)
        proc.start()
        current, last = None, time.time()
        finished = False
        while True:
            if parent.poll(1.0):
                kind, payload = parent.recv()
                last = time.time()
                if kind == "start":
                    current = payload
                elif kind == "done":
                    results.append(payload)
                elif kind == "error":
                    errors.append(payload)
                elif kind == "end":
                    finished = True
                    break
                if progress and kind == "done" and len(results) % 5000 == 0:
                    print(f"  {len(results)} cases, {time.time() - t_start:.0f} s",
                          file=sys.stderr, flush=True)
            elif time.time() - last > case_timeout:
                hangs.append(current)
                proc.kill()
                break
        proc.join()
        if finished:
            break
        todo = todo[todo.index(current) + 1:] if current is not None else todo[1:]
    return summarize(results, errors, hangs, n, seed, events, horizon, time.time() - t_start,
                     verdicts or VERDICTS)


def summarize(results, errors, hangs, n, seed, events, horizon, wall,
              verdicts=VERDICTS) -> dict:
    flags = Counter()
    failing = []
    for r in results:
        for bit, name in verdicts.items():
            if r["flags"] & bit:
                flags[name] += 1
        if r["flags"]:
            failing.append(r)
    kinds = Counter()
    for r in results:
        kinds.update(r["kinds"])
    stops = Counter(str(r["stop"]) for r in results)
    arr = lambda key: np.array([r[key] for r in results]) if results else np.zeros(1)
    return dict(n=n, seed=seed, events_per_case=events, horizon=horizon, wall_s=wall,
                verdicts=verdicts,
                checked=len(results), errors=errors, hangs=hangs, flags=flags,
                failing=failing[:20], n_failing=len(failing),
                events=int(arr("events").sum()), tangential=int(arr("tangential").sum()),
                kinds=kinds, stops=stops,
                max_time_error=float(arr("time_error").max()),
                worst_time_case=int(results[int(np.argmax(arr("time_error")))]["index"])
                if results else -1,
                p99_time_error=float(np.quantile(arr("time_error"), 0.99)),
                max_state_error=float(arr("state_error").max()),
                min_margin=float(arr("margin").min()),
                max_case_s=float(arr("total_s")[1:].max()) if len(results) > 1 else 0.0,
                mean_sim_s=float(arr("sim_s").mean()))


def report(s: dict, command: str = "python -m verification.fuzz") -> str:
    """The campaign's result as Markdown."""
    lines = [
        f"Command: `{command} --n {s['n']} --seed {s['seed']}` "
        f"(first {s['events_per_case']} events per case, horizon {s['horizon']:g}); "
        f"wall time {s['wall_s']:.0f} s.",
        "",
        "| quantity | value |", "|---|---|",
        f"| cases checked | {s['checked']} of {s['n']} |",
        f"| switching events checked | {s['events']} "
        f"({', '.join(f'{k}: {v}' for k, v in sorted(s['kinds'].items()))}) |",
        f"| near-tangential events (\\|g'\\| < 1e-6, time error not counted) | "
        f"{s['tangential']} |",
        f"| cases with any flag | {s['n_failing']} |",
    ]
    for name in s.get("verdicts", VERDICTS).values():
        lines.append(f"| {name} | {s['flags'].get(name, 0)} |")
    lines += [
        f"| hangs (no progress in the case timeout) | {len(s['hangs'])} |",
        f"| exceptions | {len(s['errors'])} |",
        f"| max event-time error \\|g\\|/\\|g'\\| | {s['max_time_error']:.2e} "
        f"(case {s['worst_time_case']}) |",
        f"| 99th percentile of the per-case max time error | {s['p99_time_error']:.2e} |",
        f"| max state error at events (relative) | {s['max_state_error']:.2e} |",
        f"| {s.get('margin_label', 'smallest switching-function value proved inside a segment')}"
        f" | {s['min_margin']:.2e} |",
        f"| slowest case (simulate + check, first case = compilation excluded) | "
        f"{s['max_case_s']:.3f} s |",
        f"| stop reasons | {', '.join(f'{k}: {v}' for k, v in sorted(s['stops'].items()))} |",
    ]
    if s["failing"] or s["errors"] or s["hangs"]:
        lines += ["", "Failing cases (reproduce with `verification.fuzz.case(seed, i)`):", ""]
        for r in s["failing"]:
            lines.append(f"- case {r['index']}: flags {r['flags']}: {'; '.join(r['notes'])}")
        for i, msg in s["errors"][:20]:
            lines.append(f"- case {i}: exception {msg}")
        for i in s["hangs"]:
            lines.append(f"- case {i}: hang")
    return "\n".join(lines)


def bad_inputs_table() -> str:
    """Every bad input (API and CLI) with the message it gets, as Markdown tables."""
    import tempfile

    from .bad_inputs import api_messages, cli_messages

    cell = lambda text: text.replace("|", "\\|").replace("\n", " ")
    lines = ["| # | API call | ValueError message |", "|---|---|---|"]
    api = api_messages()
    for i, (what, msg) in enumerate(api, 1):
        lines.append(f"| {i} | {cell(what)} | {cell(msg)} |")
    lines += ["", "| # | `stickslip ...` | exit code | stderr (one line) |", "|---|---|---|---|"]
    with tempfile.TemporaryDirectory() as tmp:
        for i, (cmd, code, msg) in enumerate(cli_messages(tmp), len(api) + 1):
            lines.append(f"| {i} | `{cell(cmd)}` | {code} | {cell(msg.replace(tmp, 'DIR'))} |")
    return "\n".join(lines)


def write_section(text: str, begin: str = BEGIN, end: str = END, path: Path = DOC) -> None:
    """Replace the block between the markers in docs/verification.md (append if absent)."""
    doc = path.read_text() if path.exists() else ""
    block = f"{begin}\n{text}\n{end}"
    if begin in doc and end in doc:
        head, rest = doc.split(begin, 1)
        doc = head + block + rest.split(end, 1)[1]
    else:
        doc = doc + "\n" + block + "\n"
    path.write_text(doc)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m verification.fuzz", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=100_000, help="number of cases")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--events", type=int, default=EVENTS, help="events checked per case")
    ap.add_argument("--horizon", type=float, default=HORIZON, help="time simulated per case")
    ap.add_argument("--case-timeout", type=float, default=30.0)
    ap.add_argument("--no-write", action="store_true", help="print only, leave the docs")
    ap.add_argument("--heavy", action="store_true",
                    help="also run the heavy long-run checks (tau to 1e7, 1e6 iterates)")
    a = ap.parse_args(argv)
    if a.n < 1:
        ap.error(f"--n must be >= 1; got {a.n}")
    if a.heavy:
        # first, while the kernels this process compiles match the sources it imported
        from .heavy import run_heavy
        htext = run_heavy()
        print(htext)
        if not a.no_write:
            write_section(htext, "<!-- heavy:begin -->", "<!-- heavy:end -->")
    s = campaign(a.n, a.seed, a.events, a.horizon, a.case_timeout)
    text = report(s)
    print(text)
    if not a.no_write:
        write_section(text)
        write_section(bad_inputs_table(), "<!-- bad-inputs:begin -->", "<!-- bad-inputs:end -->")
    bad = s["n_failing"] + len(s["errors"]) + len(s["hangs"])
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
