"""The papermill engine the DVC stages run their notebooks with (``papermill --engine inprocess``).

It runs the cells in the papermill process itself, in an IPython shell, instead of starting a
kernel and talking to it over sockets: a stage with nothing to compute then costs the interpreter
and its imports only (a kernel's start, connection and shutdown were about a second of each of
the 13 stages a smoothing edit re-runs). The notebook keeps what a kernel would have given it:
streams, rich displays (tables, figures through matplotlib's inline backend), results and
errors, in the executed copy, and the params sections its cells read (``params_read`` in its
metadata, checked against ``dvc.lock`` by ``params_record``). The terminal gets one line per
stage with its wall time; the executed copy carries no times, so that it is as deterministic as
the stage's other outputs. A params file that a cell refuses (``params.ParamsError``) ends the
stage with that one line instead, exit status 2, and no traceback.

A reviewer runs the same notebooks in Jupyter with the project's kernel (``granular-impact``),
and gets the same data, figures and reports. The engine does shape the executed copies, which
are stage outputs, so every stage's code manifest (``code_deps``) holds this module: an edit to
it re-runs every stage.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path
from typing import Any

import nbformat
from IPython.core.display_trap import DisplayTrap
from IPython.core.displayhook import DisplayHook
from IPython.core.displaypub import DisplayPublisher
from IPython.core.interactiveshell import InteractiveShell
from papermill.engines import Engine
from traitlets.config import Config

from granular_impact import params

#: Papermill's per-cell and per-notebook clock readings, dropped from the executed copy.
_TIMING_KEYS = ("start_time", "end_time", "duration")
#: Exit status of a stage whose params file is refused, as the command line's refusals.
REFUSED = 2


class _Outputs:
    """The outputs of the cell being run; every sink below appends here."""

    def __init__(self) -> None:
        self.cell: list[Any] = []

    def stream(self, name: str, text: str) -> None:
        last = self.cell[-1] if self.cell else None
        if last is not None and last.output_type == "stream" and last.name == name:
            last.text += text  # consecutive writes make one output, as a kernel's do
        else:
            self.cell.append(nbformat.v4.new_output("stream", name=name, text=text))


class _Stream:
    """A text file that writes into the current cell's outputs (stdout or stderr).

    One object per stream for the whole run: a logging handler made in one cell keeps writing
    into the cell that is running when it logs.
    """

    encoding = "utf-8"
    errors = "strict"

    def __init__(self, outputs: _Outputs, name: str) -> None:
        self._outputs, self.name = outputs, name

    def write(self, text: str) -> int:
        if text:
            self._outputs.stream(self.name, text)
        return len(text)

    def writelines(self, lines: list[str]) -> None:
        for line in lines:
            self.write(line)

    def flush(self) -> None:
        pass

    def isatty(self) -> bool:
        return False  # progress bars and colours meant for a terminal stay out of the notebook

    def fileno(self) -> int:
        raise OSError(f"{self.name} of a notebook cell has no file descriptor")


class _Publisher(DisplayPublisher):
    """``display(...)`` and matplotlib's inline figures: display_data outputs."""

    def publish(self, data: dict, metadata: dict | None = None, *args: Any, **kwargs: Any) -> None:
        output = nbformat.v4.new_output("display_data", data=data, metadata=metadata or {})
        self.shell.outputs.cell.append(output)

    def clear_output(self, wait: bool = False) -> None:
        self.shell.outputs.cell.clear()


class _DisplayHook(DisplayHook):
    """A cell's last expression: an execute_result output."""

    def write_output_prompt(self) -> None:
        pass

    def write_format_data(self, format_dict: dict, md_dict: dict | None = None) -> None:
        self.shell.outputs.cell.append(
            nbformat.v4.new_output(
                "execute_result",
                data=format_dict,
                metadata=md_dict or {},
                execution_count=self.shell.execution_count,
            )
        )


class _Shell(InteractiveShell):
    """An IPython shell whose displays, results and tracebacks become the cell's outputs."""

    outputs = _Outputs()

    def init_display_pub(self) -> None:
        self.display_pub = _Publisher(shell=self, parent=self)
        self.configurables.append(self.display_pub)

    def init_displayhook(self) -> None:
        self.displayhook = _DisplayHook(shell=self, parent=self, cache_size=0)
        self.configurables.append(self.displayhook)
        self.display_trap = DisplayTrap(hook=self.displayhook)

    def _showtraceback(self, etype: type, evalue: BaseException, stb: list[str]) -> None:
        self.outputs.cell.append(
            nbformat.v4.new_output("error", ename=etype.__name__, evalue=str(evalue), traceback=stb)
        )


def _shell(outputs: _Outputs) -> _Shell:
    config = Config()
    config.HistoryManager.enabled = False  # no history database under ~/.ipython
    # A figure shown in the executed copy is drawn as it stands, without a second draw to crop
    # it (the house figures have constrained layouts; their PDFs are cropped when saved).
    config.InlineBackend.print_figure_kwargs = {"bbox_inches": None}
    shell = _Shell.instance(config=config, colors="nocolor")
    shell.outputs = outputs
    return shell


class InProcessEngine(Engine):
    """Papermill engine: the notebook's cells run in this process, in an IPython shell."""

    @classmethod
    def execute_notebook(cls, nb: Any, kernel_name: str, **kwargs: Any) -> Any:
        nb = super().execute_notebook(nb, kernel_name, **kwargs)
        for node in (nb, *nb.cells):
            for key in _TIMING_KEYS:
                node.metadata.get("papermill", {}).pop(key, None)
        for cell in nb.cells:
            if "injected-parameters" in cell.metadata.get("tags", []):
                cell.id = "injected-parameters"  # papermill gives it a random one
        # The params the cells read, beside the outputs they built: DVC reads the params files
        # again when the stage ends, and records an edit made meanwhile as what was built.
        nb.metadata["granular_impact"] = {"params_read": params.record_of_reads()}
        return nb

    @classmethod
    def execute_managed_notebook(cls, nb_man: Any, kernel_name: str, **kwargs: Any) -> None:
        start = time.perf_counter()
        params.forget_reads()
        # Before any cell imports matplotlib: the backend a kernel uses, so that figures are
        # drawn into the notebook as in Jupyter (and nowhere else).
        os.environ["MPLBACKEND"] = "module://matplotlib_inline.backend_inline"
        outputs = _Outputs()
        shell = _shell(outputs)
        terminal = sys.stdout, sys.stderr
        cell_streams = _Stream(outputs, "stdout"), _Stream(outputs, "stderr")
        code_cells = 0
        failure = None
        try:
            for index, cell in enumerate(nb_man.nb.cells):
                if cell.cell_type != "code":
                    continue
                code_cells += 1
                nb_man.cell_start(cell, index)
                outputs.cell = cell.outputs = []
                sys.stdout, sys.stderr = cell_streams
                try:
                    result = shell.run_cell(cell.source, store_history=True)
                finally:
                    sys.stdout, sys.stderr = terminal
                cell.execution_count = shell.execution_count - 1
                failure = result.error_before_exec or result.error_in_exec
                if isinstance(failure, KeyboardInterrupt):
                    raise failure  # Ctrl-C stops the stage, as it would stop a kernel
                if failure is not None:
                    nb_man.cell_exception(cell, index)
                    nb_man.cell_complete(cell, index)
                    break  # papermill finds the error output and raises
                nb_man.cell_complete(cell, index)
        finally:
            shell.history_manager.end_session()
            _Shell.clear_instance()
        name = Path(kwargs.get("input_path") or "notebook").stem
        if isinstance(failure, params.ParamsError):
            # A setting to fix, not a bug: its one line, as check-params says it, without the
            # cell's traceback that papermill would print under its own.
            print(f"{name}: {' '.join(str(failure).split())}", file=sys.stderr, flush=True)
            raise SystemExit(REFUSED)
        seconds = time.perf_counter() - start
        print(f"{name}: {code_cells} cells in {seconds:.1f} s", file=sys.stderr, flush=True)
