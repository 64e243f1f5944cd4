"""Running the nightly alignment's tasks (:mod:`cell.nightly.tasks`) on Dask: a local cluster by
default, an existing one by its scheduler's address. Workers read the archive by path: on
several machines it must be mounted at the same path on each, with scancell installed.
"""

from __future__ import annotations

import logging
import os
import pickle
from collections.abc import Callable
from concurrent.futures import Executor
from pathlib import Path
from typing import TYPE_CHECKING, cast

import numpy as np

from alignment.station import StationAlignment, graph_pairs_of
from cell.nightly import tasks as align_tasks
from cell.nightly.inputs import StationInputs
from cell.nightly.model import model_graph

if TYPE_CHECKING:
    from distributed import Client, LocalCluster

logger = logging.getLogger("scancell.cell")
CACHE_VERSION = 4
LOCAL_WORKER_SETTINGS = {
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "1s",
}
"""Dask settings for the local cluster's workers (a cluster started elsewhere keeps its own);
decision 0019 (docs/decisions/0019-the-local-cluster-runs-quiet-workers.md).

- Dask starts its workers with MALLOC_TRIM_THRESHOLD_ set, which hands freed memory back to
  the system at once; glibc then also stops raising its threshold for serving large arrays
  from fresh pages, and every array of a task is faulted in anew. It is left unset.
- A worker's own periodic work (its statistical profiler every 10 ms, the event loop's health
  check every 20 ms, the memory and system monitors) slows a task's thread of many short
  numpy calls; with these settings a worker runs an edge nearly as fast as a plain process.
  Only the dashboard's figures get coarser. bench/align.py times it with one and two workers.
"""


class AlignmentCluster:
    """A Dask client: ``scheduler`` (an address such as tcp://10.0.0.5:8786) or, when None,
    a local cluster of ``workers`` processes, each with its share of the cores for Open3D
    (and :data:`LOCAL_WORKER_SETTINGS`).
    Nothing starts until :meth:`connect` (or ``with``)."""

    def __init__(
        self, scheduler: str | None = None, *, workers: int | None = None, timeout_s: float = 30.0
    ) -> None:
        self.scheduler, self.timeout_s = scheduler, timeout_s
        self.requested_workers = workers or min(2, os.cpu_count() or 1)
        self.client: Client | None = None
        self._cluster: LocalCluster | None = None

    def connect(self) -> AlignmentCluster:
        import dask
        from distributed import Client, LocalCluster

        logging.getLogger("distributed").setLevel(logging.WARNING)
        try:
            if self.scheduler:
                self.client = Client(self.scheduler, timeout=self.timeout_s)
            else:
                threads = str(max(1, (os.cpu_count() or 1) // self.requested_workers))
                with dask.config.set(LOCAL_WORKER_SETTINGS):
                    self._cluster = LocalCluster(
                        n_workers=self.requested_workers,
                        threads_per_worker=1,
                        processes=True,
                        dashboard_address=None,
                        silence_logs=logging.ERROR,
                        env={"OMP_NUM_THREADS": threads},
                    )
                self.client = Client(self._cluster, timeout=self.timeout_s)
        except (OSError, TimeoutError) as error:
            raise ConnectionError(
                f"no Dask scheduler answered at {self.scheduler or 'the local cluster'} "
                f"within {self.timeout_s:g} s "
                f"({error}); start it (dask scheduler), check the address, or leave --scheduler out"
            ) from error
        return self

    @property
    def workers(self) -> int:
        return len(self.client.scheduler_info()["workers"]) if self.client else 0

    def executor(self) -> Executor | None:
        """The workers as a :class:`concurrent.futures.Executor` (None before :meth:`connect`)."""
        return self.client.get_executor(pure=False) if self.client else None

    def close(self) -> None:
        for part in (self.client, self._cluster):
            if part is not None:
                part.close()
        self.client, self._cluster = None, None

    def __enter__(self) -> AlignmentCluster:
        return self.connect()

    def __exit__(self, *exc: object) -> None:
        self.close()


def _cached(path: Path) -> StationAlignment | None:
    if path.is_file():
        with open(path, "rb") as handle:
            saved = pickle.load(handle)
        if saved.get("version") == CACHE_VERSION:
            return saved["result"]
    return None


def _keep(path: Path, result: StationAlignment) -> None:
    partial = path.with_name(path.name + ".partial")
    with open(partial, "wb") as handle:
        pickle.dump({"version": CACHE_VERSION, "result": result}, handle)
    partial.replace(path)


def platform_moves(stations: list[StationInputs]) -> list[bool]:
    """Per station (in the order measured), whether the platform was moved to it: the first,
    and each at another platform position than the station before (the next lift height of
    the same position stands where it stood; a position left and returned to is entered anew)."""
    return [
        k == 0 or s.platform_position != stations[k - 1].platform_position
        for k, s in enumerate(stations)
    ]


def align_stations(
    stations: list[StationInputs],
    work: Path,
    cluster: AlignmentCluster,
    *,
    progress: Callable[[str, int, int, str], None] | None = None,
) -> tuple[list[StationAlignment], list[dict | None], dict[str, np.ndarray]]:
    """Every station's alignment, the joins of stations into the model, and (on a day of
    several stations) each joined measurement's correction in the model by its folder.

    Every station's pose-graph edges (each from where the cell put its two measurements) start
    at once, spread over the workers; each station's graph and manual measurements follow; the
    join waits for all stations, then the model's pose graph over all of them
    (:mod:`cell.nightly.model`). A finished station is kept in the work folder, so that a
    resumed job skips it. ``cluster`` is connected (:meth:`AlignmentCluster.connect`)."""
    from distributed import as_completed

    # connected by the caller; a cast, not an assert: a resumed day of one cached station never
    # uses the client
    client, say = cast("Client", cluster.client), progress or (lambda *args: None)
    work, cache = Path(work), Path(work) / "stations"
    cache.mkdir(parents=True, exist_ok=True)
    paths = {s.key: cache / f"{s.key.replace('/', '_')}.pickle" for s in stations}
    results = {s.key: _cached(paths[s.key]) for s in stations}
    todo = [s for s in stations if results[s.key] is None]
    folders = {s.key: ([str(f) for f in s.auto], [str(f) for f in s.manual]) for s in stations}
    prepared = {
        str(f): client.submit(align_tasks.prepare_task, str(f), str(work), pure=False)
        for s in todo
        for f in s.folders
    }
    for k, future in enumerate(as_completed(list(prepared.values())), start=1):
        future.result()  # a measurement that cannot be read stops the job here, with its error
        say("prepare", k, len(prepared), "texture features")
    edges = {}
    # every station's edges at once: each starts from where the cell put its two measurements
    for station in todo:
        auto = folders[station.key][0]
        pairs = graph_pairs_of([prepared[f].result() for f in auto])
        edges[station.key] = [
            client.submit(align_tasks.edge_task, auto[i], auto[j], str(work), i, j, pure=False)
            for i, j in pairs
        ]
    for done, station in enumerate(todo, start=1):
        auto, manual = folders[station.key]
        say(
            "align",
            done - 1,
            len(todo),
            f"{station.key}: {len(edges[station.key])} pose-graph pairs",
        )
        result = client.submit(
            align_tasks.finish_task, auto, manual, str(work), edges[station.key], pure=False
        ).result()
        _keep(paths[station.key], result)
        results[station.key] = result
        say(
            "align",
            done,
            len(todo),
            f"{station.key}: {len(auto)} automatic, {len(manual)} manual, "
            f"{len(result.flagged)} flagged",
        )
    # every station is aligned by now: read from the work folder or aligned above
    aligned = cast("dict[str, StationAlignment]", results)
    if len(stations) == 1:
        return [aligned[stations[0].key]], [None], {}
    joins = client.submit(
        align_tasks.join_task,
        str(work),
        [list(sum(folders[s.key], [])) for s in stations],
        [list(aligned[s.key].corrections) for s in stations],
        platform_moves(stations),
        pure=False,
    ).result()
    ordered = [aligned[s.key] for s in stations]
    return (ordered, *model_graph(client, stations, ordered, joins, work, say))
