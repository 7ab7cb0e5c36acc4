"""A warm start for the notebook stages: a server that has imported the libraries once forks a
ready interpreter for each stage.

Each notebook stage is a new process that spends about a second importing numpy, pandas,
scipy, matplotlib, IPython and papermill before its first cell; a width edit re-runs 15 stages.
A stage's command is ``python -m granular_impact.pipeline.warm_start papermill ARGS``. With
``GI_WARM_START`` naming a folder, it hands its arguments, folder, environment and terminal
(stdin, stdout, stderr) to the server of its interpreter and environment listening there (one
socket per both), and a child forked from the server runs papermill as the command line would,
in the state a fresh interpreter has after those imports. The first stage starts the server
(and runs by itself); the server exits after ``IDLE_S`` without a stage. Without
``GI_WARM_START``, or when the server cannot vouch for a fresh interpreter's state (a module of
this package it imported edited since), the command runs papermill itself: the same bytes
either way.

Ctrl-C or a kill of the command reaches the stage: the command forwards SIGINT and SIGTERM to
the child, and the child interrupts itself when the command's end of the socket closes.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import signal
import socket
import subprocess
import sys
import threading
from pathlib import Path

#: This module, as ``python -m`` runs it (where its ``__name__`` is ``__main__``).
MODULE = "granular_impact.pipeline.warm_start"
#: The variable naming the servers' folder; unset, every stage runs by itself.
SOCKET_VARIABLE = "GI_WARM_START"
#: Seconds the server waits for the next stage before it exits.
IDLE_S = 60.0
#: Environment variables that may differ between the server and a stage (set per stage by the
#: shell or DVC); any other difference means modules may have been imported differently.
VOLATILE = ("_", "PWD", "OLDPWD", "SHLVL")
VOLATILE_PREFIXES = ("DVC_",)
#: What a notebook stage imports before its first cell. Neither pyplot nor the inline backend:
#: the first fixes the backend, which the engine chooses (MPLBACKEND) before any cell runs, and
#: the second ties itself to the IPython shell of the process that imports it, at that import.
WARM_MODULES = (
    "numpy",
    "pandas",
    "scipy.integrate",
    "scipy.ndimage",
    "scipy.optimize",
    "scipy.signal",
    "scipy.special",
    "scipy.stats",
    "matplotlib",
    "matplotlib.figure",
    "matplotlib.backends.backend_agg",
    "matplotlib.backends.backend_pdf",
    "IPython",
    "nbformat",
    "papermill.cli",
)
_MAX_REQUEST = 1 << 20


def main(argv: list[str]) -> None:
    """Run ``argv`` (papermill and its arguments) on the warm server, or else by itself."""
    folder = os.environ.get(SOCKET_VARIABLE)
    if folder:
        status = _on_server(socket_path(Path(folder)), argv)
        if status is not None:
            sys.exit(status)
    os.execvp(argv[0], argv)


def socket_path(folder: Path) -> Path:
    """The socket in ``folder`` of the server for this interpreter and environment."""
    key = json.dumps([sys.executable, sorted(_environment().items())]).encode()
    return folder / f"{hashlib.sha256(key).hexdigest()[:16]}.sock"


def _environment() -> dict[str, str]:
    """This process's environment without the variables that may differ from stage to stage."""
    return {
        key: value
        for key, value in os.environ.items()
        if key not in VOLATILE and not key.startswith(VOLATILE_PREFIXES)
    }


def _on_server(path: Path, argv: list[str]) -> int | None:
    """The exit status of ``argv`` run by the server's child; None if no server takes it (one
    is then started for the next stage)."""
    client = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        client.connect(str(path))
    except OSError:
        client.close()
        _start_server(path)
        return None
    request = {
        "argv": argv,
        "cwd": os.getcwd(),
        "env": dict(os.environ),
        "executable": sys.executable,
    }
    with client, client.makefile("rb") as replies:
        try:
            socket.send_fds(client, [json.dumps(request).encode() + b"\n"], [0, 1, 2])
            first = replies.readline().decode().split()
        except OSError:
            first = []
        if len(first) != 2 or first[0] != "pid":
            return None  # refused, or the server went away: the stage runs by itself
        child = int(first[1])
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, lambda number, _frame: os.kill(child, number))
        try:
            last = replies.readline().decode().split()
        except OSError:
            last = []
    if len(last) == 2 and last[0] == "exit":
        return int(last[1])
    print(f"warm start: the stage's process {child} ended without a status", file=sys.stderr)
    return 1


def _start_server(path: Path) -> None:
    """Start a server on ``path`` in the background, detached from this stage."""
    path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
    subprocess.Popen(
        [sys.executable, "-m", MODULE, "serve", str(path)],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )


def serve(path: Path, idle_s: float = IDLE_S) -> None:
    """Import ``WARM_MODULES``, then fork a child for each stage that connects to ``path``,
    until ``idle_s`` pass without one (or a module of this package is edited)."""
    environment = _environment()
    # The notebook engine sets this before any cell imports matplotlib, which reads it once.
    os.environ["MPLBACKEND"] = "module://matplotlib_inline.backend_inline"
    for name in WARM_MODULES:
        __import__(name)
    modules = _package_modules()
    listener = _listen(path)
    if listener is None:
        return
    signal.signal(signal.SIGCHLD, signal.SIG_IGN)  # children are reaped by the system
    listener.settimeout(idle_s)
    try:
        while True:
            try:
                connection, _ = listener.accept()
            except TimeoutError:
                return
            with connection:
                try:
                    request, fds = _receive(connection)
                except OSError:
                    continue  # the stage went away before it asked
                reason = _refusal(request, environment, modules)
                if reason is None and os.fork() == 0:
                    listener.close()
                    _run_child(connection, request, fds)
                for fd in fds:
                    os.close(fd)
                if reason is not None:
                    with contextlib.suppress(OSError):
                        connection.sendall(f"refused {reason}\n".encode())
                    if reason == "edited":
                        return
    finally:
        listener.close()
        path.unlink(missing_ok=True)


def _listen(path: Path) -> socket.socket | None:
    """A socket listening on ``path``; None if another server already listens there."""
    probe = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        probe.connect(str(path))
        return None
    except OSError:
        path.unlink(missing_ok=True)  # a dead server's socket
    finally:
        probe.close()
    listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        listener.bind(str(path))
    except OSError:  # another server bound it meanwhile
        listener.close()
        return None
    listener.listen(8)
    return listener


def _package_modules() -> dict[str, tuple[int, int]]:
    """Modification time and size of each module of this package imported so far."""
    package = MODULE.split(".")[0] + "."
    files = (
        getattr(m, "__file__", None) for n, m in list(sys.modules.items()) if n.startswith(package)
    )
    return {f: _stamp(f) for f in files if f}


def _stamp(file: str) -> tuple[int, int]:
    try:
        info = os.stat(file)
    except OSError:
        return (-1, -1)
    return info.st_mtime_ns, info.st_size


def _receive(connection: socket.socket) -> tuple[dict, list[int]]:
    """A stage's request and its three file descriptors (stdin, stdout, stderr)."""
    data, fds, _, _ = socket.recv_fds(connection, _MAX_REQUEST, 3)
    while not data.endswith(b"\n") and len(data) < _MAX_REQUEST:
        more = connection.recv(_MAX_REQUEST)
        if not more:
            break
        data += more
    try:
        return json.loads(data), list(fds)
    except ValueError:
        return {}, list(fds)


def _refusal(request: dict, environment: dict, modules: dict) -> str | None:
    """Why a child of this server would not start as a fresh interpreter would; None if it
    would."""
    if len(request.get("argv", ())) < 1 or request.get("executable") != sys.executable:
        return "interpreter"
    env = {
        k: v
        for k, v in request.get("env", {}).items()
        if k not in VOLATILE and not k.startswith(VOLATILE_PREFIXES)
    }
    if env != environment:
        return "environment"
    if any(_stamp(file) != stamp for file, stamp in modules.items()):
        return "edited"
    return None


def _run_child(connection: socket.socket, request: dict, fds: list[int]) -> None:
    """In the forked child: take the stage's terminal, folder and environment, run papermill,
    report its exit status and exit."""
    signal.signal(signal.SIGCHLD, signal.SIG_DFL)  # the stage waits for its own subprocesses
    for fd, target in zip(fds, (0, 1, 2), strict=True):
        os.dup2(fd, target)
        os.close(fd)
    sys.stdout.reconfigure(line_buffering=os.isatty(1))  # as a fresh interpreter sets it
    os.chdir(request["cwd"])
    os.environ.clear()
    os.environ.update(request["env"])
    os.environ["MPLBACKEND"] = "module://matplotlib_inline.backend_inline"
    sys.argv = list(request["argv"])
    connection.sendall(f"pid {os.getpid()}\n".encode())
    threading.Thread(target=_interrupt_when_closed, args=(connection,), daemon=True).start()
    status = _papermill(sys.argv[1:])
    for stream in (sys.stdout, sys.stderr):
        stream.flush()
    try:
        connection.sendall(f"exit {status}\n".encode())
    finally:
        os._exit(status)


def _interrupt_when_closed(connection: socket.socket) -> None:
    """Interrupt the stage (as Ctrl-C would) once the command that asked for it is gone."""
    while connection.recv(1):
        pass
    os.kill(os.getpid(), signal.SIGINT)


def _papermill(args: list[str]) -> int:
    """papermill's command line on ``args``, its exit status as the interpreter would give it."""
    from papermill.cli import papermill

    try:
        papermill.main(args=args, prog_name="papermill")
    except SystemExit as done:
        if done.code is None or isinstance(done.code, int):
            return done.code or 0
        print(done.code, file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        import traceback

        traceback.print_exc()
        return 128 + signal.SIGINT
    except BaseException:
        import traceback

        traceback.print_exc()
        return 1
    return 0


if __name__ == "__main__":
    if sys.argv[1:2] == ["serve"] and len(sys.argv) == 3:
        serve(Path(sys.argv[2]))
    elif len(sys.argv) > 1:
        main(sys.argv[1:])
    else:
        sys.exit(
            "usage: python -m granular_impact.pipeline.warm_start papermill ARGS | serve SOCKET"
        )
