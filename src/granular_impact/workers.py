"""Spreading independent per-run work over processes, or over an existing Dask cluster."""

from __future__ import annotations

import multiprocessing
import os
import sys
import threading
import time
from collections.abc import Callable, Sequence
from functools import partial
from typing import Any

import dask
from dask.callbacks import Callback
from tqdm import tqdm


def _in_jupyter_kernel() -> bool:
    """True inside a Jupyter kernel (a reviewer's hand run), where a bar is a widget."""
    shell = sys.modules.get("IPython") and sys.modules["IPython"].get_ipython()
    return shell is not None and "IPKernelApp" in shell.config


class _FinalLine:
    """The progress bar of a log: nothing while it runs, its one final line when it closes."""

    def __init__(self, total: int, desc: str, stream: Any) -> None:
        self.total, self.desc, self.stream, self.n = total, desc, stream, 0
        self.start = time.monotonic()

    def update(self, n: int = 1) -> None:
        self.n += n

    def __enter__(self) -> _FinalLine:
        return self

    def __exit__(self, *exc: object) -> None:
        elapsed = time.monotonic() - self.start
        line = tqdm.format_meter(self.n, self.total, elapsed, prefix=self.desc, unit="run")
        print(line, file=self.stream, flush=True)


def progress(total: int, desc: str) -> tqdm | _FinalLine:
    """A progress bar over ``total`` runs: a widget in Jupyter; else on the process's stderr,
    redrawn in place on a terminal and one final line in a log (stderr not a terminal).

    Outside Jupyter it writes to the process's own stderr, never to a notebook cell's: the
    executed notebook must not carry timings.
    """
    if _in_jupyter_kernel():
        from tqdm.notebook import tqdm as widget

        return widget(total=total, desc=desc, unit="run")
    stream = sys.__stderr__
    if stream is not None and stream.isatty():
        return tqdm(total=total, desc=desc, unit="run", file=stream)
    return _FinalLine(total, desc, stream)


class _TqdmCallback(Callback):
    """Advance a progress bar each time one of the mapped tasks finishes."""

    def __init__(self, bar: tqdm | _FinalLine, keys: set) -> None:
        super().__init__()
        self._bar = bar
        self._keys = keys

    def _posttask(self, key: Any, result: Any, dsk: Any, state: Any, worker_id: Any) -> None:
        if key in self._keys:
            self._bar.update(1)


class SchedulerError(ValueError):
    """The Dask scheduler named for the work cannot be reached (a setting to fix, not a bug)."""


def map_runs(
    func: Callable[[Any], Any],
    items: Sequence[Any],
    *,
    workers: int,
    desc: str,
    scheduler_address: str | None = None,
) -> list[Any]:
    """``[func(item) for item in items]`` in parallel, in order, with a progress bar.

    Locally the work goes to ``workers`` processes (Dask's multiprocessing scheduler, nothing to
    start), started the platform's way (fork on Linux): Dask's own default, spawn, re-imports
    numpy, scipy and pandas in every worker (1.5-3 s, a third of what tracking the whole paper
    campaign takes on one core). Workers exit when their parent is killed. With
    ``scheduler_address`` the work goes to that running Dask cluster; one that does not answer
    within Dask's connect timeout raises ``SchedulerError``.
    """
    tasks = [dask.delayed(func, pure=False)(item) for item in items]
    with progress(len(tasks), desc) as bar:
        if scheduler_address:
            from distributed import Client, as_completed

            try:
                client = Client(scheduler_address)
            except OSError as err:  # refused, timed out (distributed.comm.timeouts.connect)
                raise SchedulerError(
                    f"no Dask scheduler answers at {scheduler_address!r} ({err})"
                ) from None
            with client:
                futures = client.compute(tasks)
                for _ in as_completed(futures):
                    bar.update(1)
                return client.gather(futures)
        keys = {task.key for task in tasks}
        with _TqdmCallback(bar, keys):
            if workers == 1 or len(tasks) < 2:
                return list(dask.compute(*tasks, scheduler="sync"))
            start_method = {"multiprocessing.context": multiprocessing.get_start_method()}
            with dask.config.set(start_method):
                # One run per message: Dask's default batches of 6 leave the last batch's runs
                # to one worker while the other waits (16 equal tasks on 2 workers: 1.5x, not 2x).
                return list(
                    dask.compute(
                        *tasks,
                        scheduler="processes",
                        num_workers=workers,
                        chunksize=1,
                        initializer=partial(_exit_with_parent, os.getpid()),
                    )
                )


def _exit_with_parent(parent: int) -> None:
    """Worker initializer: exit once the process that started this worker is gone.

    A pool worker waits on its task queue, whose other end it holds itself, so after its
    parent's kill -9 it would wait forever; the parent's death shows as a change of parent.
    """

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()
