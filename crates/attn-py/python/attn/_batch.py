"""``attn.batch``: many sessions, here or on a Dask cluster, with the outputs of ``attn batch``."""

import os
from typing import Any, Dict, List, Optional, Sequence, Union

from . import _attn

_Path = Union[str, "os.PathLike[str]"]


def _run_session(
    session: Dict[str, Any],
    out: str,
    options: List[str],
    skip_seconds: Optional[float],
    force: bool,
) -> List[Dict[str, Any]]:
    # what a worker runs: one session, from file paths, returning plain dicts (picklable)
    rows: List[Dict[str, Any]] = _attn.batch_session(session, out, options, skip_seconds, force)
    return rows


def batch(
    manifest: _Path,
    out: _Path,
    *,
    options: Sequence[str] = (),
    jobs: Optional[int] = None,
    skip_seconds: Optional[float] = None,
    force: bool = False,
    client: Any = None,
) -> List[Dict[str, Any]]:
    """Runs every session of a manifest as ``attn batch MANIFEST --out OUT -- OPTIONS`` does.

    The manifest is a CSV or JSON-lines file, one session per row: ``id``, ``poses``, ``scene``
    and, when there are, ``targets``, ``labels`` and ``options`` (that session's ``attn run``
    options). ``options`` apply to every session (``["--no-viz", "--train-seconds", "30"]``).
    Each session's outputs go to ``out/<id>/``; ``out/sessions.csv`` has one row per session,
    and the rows are returned as dicts (``pandas.DataFrame(rows)``). A session whose outputs
    are complete for the same inputs and options is not run again (``force=True`` runs it);
    one that fails is a row with ``status == "failed"`` and its ``error``.

    Without ``client`` the sessions run here, side by side on ``jobs`` threads (default: attn's
    pool). With a ``dask.distributed.Client`` each session is one task: the workers receive
    file paths, read and write the files themselves (``out`` must be a folder they all see),
    and return plain dicts; the results are the same, byte for byte.

    >>> rows = attn.batch("sessions.csv", "results", options=["--no-viz"])  # doctest: +SKIP
    >>> from dask.distributed import Client, LocalCluster  # doctest: +SKIP
    >>> rows = attn.batch("sessions.csv", "results", client=Client(LocalCluster(n_workers=4)))  # doctest: +SKIP
    """
    if isinstance(options, str):
        raise TypeError("options is a list of words, e.g. ['--train-seconds', '30'], not one string")
    options = [str(o) for o in options]
    out_s = os.fspath(out)
    if client is None:
        rows: List[Dict[str, Any]] = _attn.batch_local(
            os.fspath(manifest), out_s, options, jobs, skip_seconds, force
        )
        return rows
    if jobs is not None:
        raise ValueError("jobs is for the local pool; with a client, its workers set the parallelism")
    _attn.check_batch_options(options)
    sessions = _attn.read_manifest(os.fspath(manifest))
    os.makedirs(out_s, exist_ok=True)
    futures = client.map(
        _run_session,
        sessions,
        out=out_s,
        options=options,
        skip_seconds=skip_seconds,
        force=force,
        pure=False,
        key=[f"attn-session-{s['id']}" for s in sessions],
    )
    per_session = client.gather(futures)
    rows = [row for session_rows in per_session for row in session_rows]
    _attn.write_sessions(os.path.join(out_s, "sessions.csv"), rows)
    return rows
