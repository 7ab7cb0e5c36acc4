"""The papermill engine the DVC stages run their notebooks with (``papermill --engine stage``).

It is papermill's own nbclient engine except for one thing: once the last cell has finished, the
kernel is stopped at once instead of being asked to shut down and waited for. By then every
output has arrived (nbclient waits for the kernel to go idle after each cell) and the stage's
files are complete (the library renames them into place before a cell returns), so the polite
shutdown only costs time: half a second per stage, 13 stages after a smoothing edit.
"""

from __future__ import annotations

from typing import Any

from papermill.engines import NBClientEngine


class StageEngine(NBClientEngine):
    """nbclient execution that stops the kernel immediately when the notebook is done."""

    @classmethod
    def execute_managed_notebook(cls, nb_man: Any, kernel_name: str, **kwargs: Any) -> Any:
        return super().execute_managed_notebook(
            nb_man, kernel_name, **{**kwargs, "shutdown_kernel": "immediate"}
        )
