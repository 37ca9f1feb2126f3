"""A trajbench results database as pandas DataFrames (Debian's python3-pandas).

Importable from a checkout with no install step:

    import sys; sys.path.insert(0, "scripts")
    import trajbench_results as tr
    r = tr.load("results/default.db")

    r.runs          one row per run, one column per field of the run record
                    (results/SCHEMA.md), indexed by nothing (run_key is a
                    column)
    r.iterations    one row per per-iteration history record
    r.trajectories  the knots in long form: run_key, knot, t, kind ("state"
                    or "control"), name, value
    r.dense         the method's interpolant between the knots, the same
                    long form with `sample` for `knot`
    r.trajectory_arrays  the trajectories table as stored, one row per run
                    (nx, nu, t, x, u, names, bounds, dense_*, analytic_*
                    as parsed JSON), for plots
    r.experiments   one row per `trajbench run` that wrote to the database

Column types follow the database's declared types (results/SCHEMA.md):
REAL as float (NaN for NULL, infinities kept), INTEGER as pandas' nullable
Int64, INTEGER BOOLEAN as the nullable boolean, TEXT JSON parsed into
Python objects (None for NULL), TEXT as text. The database is opened read
only; nothing is written. Run with Debian's /usr/bin/python3 (a python3
earlier on PATH, pyenv's say, may lack pandas).
"""
import json
import os
import pathlib
import sqlite3
from dataclasses import dataclass

import pandas as pd

__all__ = ["Results", "load", "successes"]


@dataclass
class Results:
    runs: pd.DataFrame
    iterations: pd.DataFrame
    trajectories: pd.DataFrame
    dense: pd.DataFrame
    experiments: pd.DataFrame
    trajectory_arrays: pd.DataFrame


def _typed(con, table):
    """The table with its columns converted by their declared types."""
    frame = pd.read_sql_query(f"SELECT * FROM {table}", con)
    for _, name, declared, *_ in con.execute(f"PRAGMA table_info({table})"):
        words = declared.upper().split()
        if "JSON" in words:
            frame[name] = [None if v is None else json.loads(v) for v in frame[name]]
        elif "BOOLEAN" in words:
            frame[name] = frame[name].astype("boolean")
        elif words[:1] == ["INTEGER"]:
            frame[name] = frame[name].astype("Int64")
        elif words[:1] == ["REAL"]:
            frame[name] = frame[name].astype(float)
    return frame


def _long(rows, prefix, index):
    """Trajectories in long form, from the knots (prefix "") or the dense
    samples (prefix "dense_")."""
    out = {"run_key": [], index: [], "t": [], "kind": [], "name": [], "value": []}
    for row in rows.itertuples(index=False):
        t = getattr(row, prefix + "t")
        x = getattr(row, prefix + "x")
        u = getattr(row, prefix + "u")
        if not t:
            continue
        nx, nu = int(row.nx), int(row.nu)
        if len(x) != len(t) * nx or len(u) != len(t) * nu:
            raise ValueError(f"the trajectory of run {row.run_key} is malformed ({prefix}x, {prefix}u)")
        names = [("state", row.state_names[i] if i < len(row.state_names) else f"x{i}") for i in range(nx)]
        names += [("control", row.control_names[j] if j < len(row.control_names) else f"u{j}") for j in range(nu)]
        for k, time in enumerate(t):
            for i, (kind, name) in enumerate(names):
                out["run_key"].append(row.run_key)
                out[index].append(k)
                out["t"].append(time)
                out["kind"].append(kind)
                out["name"].append(name)
                out["value"].append(x[k * nx + i] if i < nx else u[k * nu + i - nx])
    return pd.DataFrame(out)


def load(db):
    """Reads the results database `db` (a path) into Results. Raises
    FileNotFoundError when there is no such file and ValueError when it is
    not a trajbench database."""
    if not os.path.isfile(db):
        raise FileNotFoundError(f"no such database '{db}'")
    # A URI (read only) with the path percent-encoded: '?', '#' or '%' in
    # a file name would otherwise be read as URI syntax.
    con = sqlite3.connect(pathlib.Path(db).resolve().as_uri() + "?mode=ro", uri=True)
    try:
        try:
            tables = {r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        except sqlite3.DatabaseError as e:
            raise ValueError(f"'{db}' is not a trajbench results database ({e})") from None
        if not {"runs", "iterations", "trajectories", "experiments", "meta"} <= tables:
            raise ValueError(f"'{db}' is not a trajbench results database")
        trajectories = _typed(con, "trajectories")
        return Results(
            runs=_typed(con, "runs"),
            iterations=_typed(con, "iterations"),
            trajectories=_long(trajectories, "", "knot"),
            dense=_long(trajectories, "dense_", "sample"),
            experiments=_typed(con, "experiments"),
            trajectory_arrays=trajectories,
        )
    finally:
        con.close()


def successes(runs):
    """The runs whose recorded verdict is a success (the `success` column,
    the verdict `trajbench report` and the CI baseline read)."""
    return runs[runs["success"].fillna(False).astype(bool)]
