"""`stickslip export`: a sweep store as a CSV table, one row per grid point."""

from __future__ import annotations

from pathlib import Path

from ...sweeps.plan import MULTISTART, VARIABLES
from .options import CREATES_FOLDERS, check_output, subcommand

__all__ = ["register", "sweep_table"]

EXAMPLES = {
    "export": "stickslip export map.zarr --out map.csv   # a sweep as a table",
}
COLUMNS = VARIABLES + MULTISTART     # the last two only in a store made with starts=k


def sweep_table(ds, variables=None):
    """A sweep Dataset as a pandas DataFrame: one row per grid point, the grid axes first
    (in the store's order, the last varying fastest), then the variables (default: every
    one of COLUMNS the store holds).  Points not yet computed keep their marks (lyapunov
    nan, period -1, motion "", n_attractors -1)."""
    held = [v for v in COLUMNS if v in ds]
    variables = held if variables is None else variables
    missing = [v for v in variables if v not in ds]
    if missing:
        raise ValueError(f"--var must be among this store's {', '.join(held)}; got {missing}"
                         + (" (n_attractors and largest_basin need a sweep made with "
                            "--starts)" if set(missing) & set(MULTISTART) else ""))
    table = ds[list(variables)].compute().to_dataframe().reset_index()
    if "motion" in table:
        table["motion"] = table["motion"].astype(str)
    return table


def _csv_path(args) -> Path:
    return Path(args.out) if args.out else Path(args.store).with_suffix(".csv")


def cmd_export(args):
    from ...sweeps import open_sweep
    ds = open_sweep(args.store)
    table = sweep_table(ds, tuple(args.var) if args.var else None)
    out = _csv_path(args)
    out.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(out, index=False)
    print(f"wrote {out} ({len(table)} grid points, {ds.attrs['chunks_done']}/"
          f"{ds.attrs['chunks_total']} chunks computed)")


def register(sub) -> None:
    p = subcommand(sub, "export", "a sweep store as a CSV table, one row per grid point",
                   cmd_export, EXAMPLES["export"])
    p.add_argument("store", help="the sweep store (path or fsspec URL)")
    p.add_argument("--out", default=None, metavar="FILE.csv",
                   help=f"table file (default STORE with .csv; {CREATES_FOLDERS})")
    p.add_argument("--var", action="append", default=None, choices=COLUMNS,
                   help="a column, repeatable (default: every one the store holds; "
                        "n_attractors and largest_basin with a sweep made with --starts)")
    p.set_defaults(check=lambda args: check_output(_csv_path(args), "--out", (".csv",)))
