"""Execute a notebook in an IPython kernel inside a forked child of this process.

A Jupyter kernel is a new Python process: every notebook the report executes paid its start (~0.9 s) and imported
numpy, sympy, casadi, matplotlib and this package again (~1-1.5 s), about a third of the notebooks' time. Here
the process that has already imported them forks; the child starts ipykernel's in-process kernel (the shell,
display hook, comms, streams and inline matplotlib backend of a Jupyter kernel), executes the cells, and sends the
executed notebook back through a pipe. Every notebook still runs in a process of its own, so nothing it does
(globals, matplotlib settings, warnings, the working folder) reaches another notebook or this process. What the
child inherits from this process is set back to what a new kernel starts with before the first cell: the working
folder, the warning filters (and the record of warnings already shown), matplotlib's rc settings and backend.
Text written to the process's file descriptors (by C code, a subprocess, ``os.write``) becomes the cell's output,
after its other outputs, as a Jupyter kernel captures it.

One difference from a new kernel remains, by design: a module this process imported before forking is not
imported again, so what such a module does *when imported* is not repeated in the notebook: a warning it emits
is not shown, and a matplotlib setting it changes is reset with the others (the package changes none: its
figures draw inside `teleop_analysis.figures.styled`; ``tests/test_forked_kernel.py`` renders a project notebook
both ways and compares the bytes). And where the report's workers skip the RFC 3987 grammar (`skip_iri_grammar`),
jsonschema's format checker in such a notebook has no ``iri`` formats.

`available` says whether this process may fork (Linux, and a single thread: forking a process whose other threads
hold locks can deadlock the child); `execute` runs the notebook. The report's notebook pages are the
same bytes whether their notebooks ran here or in a Jupyter kernel (``tests/test_forked_kernel.py`` compares).
"""

from __future__ import annotations

import ast
import gc
import importlib
import json
import os
import signal
import sys
import tempfile
import threading
import warnings
from pathlib import Path

__all__ = ["INLINE_BACKEND", "IRI_GRAMMAR", "available", "skip_iri_grammar", "code_imports", "preload",
           "execute"]

INLINE_BACKEND = "module://matplotlib_inline.backend_inline"
"""The matplotlib backend of a Jupyter kernel: figures left open by a cell are shown as its outputs."""

_STARTUP_FILTERS = list(warnings.filters)
"""The warning filters when this module was first imported: the interpreter's own where it is imported before any
code changes them (``teleop_analysis.report.page`` imports it; the report's workers import it when they start)."""


IRI_GRAMMAR = "rfc3987_syntax"
"""The module that builds an RFC 3987 (IRI) grammar when imported; jsonschema imports it, if installed, to check
the ``iri`` formats, and nbformat imports jsonschema."""


def skip_iri_grammar() -> None:
    """Keep jsonschema, imported by nbformat, from building the RFC 3987 grammar in this process.

    Importing `IRI_GRAMMAR` builds an Earley parser of the IRI grammar (0.9 s, most of nbformat's import time), for
    jsonschema's ``iri`` format checks; a notebook's schema has no such format, so reading, validating and writing
    notebooks never uses it. Call this before nbformat is imported (the report's workers do, as they start): the
    module is then marked as not importable, jsonschema goes without the ``iri`` checks, and the forked children
    lift the mark again (`execute`), so a notebook can still import it.
    """
    sys.modules.setdefault(IRI_GRAMMAR, None)


_FORK_SAFE: list = []
"""Threads known to hold no lock a forked child could need (`fork_safe`)."""


def fork_safe(thread: threading.Thread) -> threading.Thread:
    """Let `available` ignore `thread`: one that only sleeps and makes system calls, holding no lock.

    Parameters
    ----------
    thread : threading.Thread
        E.g. a report worker's watch on its parent (`teleop_analysis.cli.tasks`): ``time.sleep`` and
        ``os.getppid`` in a loop. A forked child has only the thread that forked, so it does not run there.

    Returns
    -------
    threading.Thread
        The same thread.
    """
    _FORK_SAFE.append(thread)
    return thread


def available() -> bool:
    """Whether `execute` can run here: Linux, and this process runs one thread (besides those `fork_safe` names).

    Returns
    -------
    bool
        False in a process with other threads (an interactive Jupyter session, a threaded BLAS), since forking
        it is unsafe, and where the threads cannot be counted (no ``/proc``: macOS, whose system libraries are
        not safe to fork either, and Windows); the report then starts a Jupyter kernel.
    """
    if not hasattr(os, "fork"):
        return False
    try:
        tasks = len(os.listdir("/proc/self/task"))  # native threads too (BLAS, casadi), not only Python's
    except OSError:
        return False
    return tasks == 1 + sum(1 for t in _FORK_SAFE if t.is_alive())


def preload(nb) -> None:
    """Import in this process every module the notebook's cells import at their top level.

    The forked children then find them imported. A module that cannot be imported here is left for the
    notebook's own cell to fail on, with its own message.

    Parameters
    ----------
    nb : nbformat.NotebookNode
        The notebook.
    """
    # ipykernel imports the debugger, whose import warns on stderr that Python's frozen modules hide breakpoints
    os.environ.setdefault("PYDEVD_DISABLE_FILE_VALIDATION", "1")
    import IPython  # noqa: F401 - the kernel's own modules, for every child
    import ipykernel.inprocess.manager  # noqa: F401
    import matplotlib_inline.backend_inline  # noqa: F401

    for name in _imported_modules(nb):
        try:
            importlib.import_module(name)
        except Exception:  # noqa: BLE001 - the notebook reports it when it runs
            pass


def code_imports(sources, nested: bool = False) -> list:
    """The import statements of code cells, with IPython's magics read as the kernel runs them.

    Parameters
    ----------
    sources : iterable of str
        The code cells' sources.
    nested : bool
        Also the imports inside blocks (``if``, ``def``, ...), not only those at a cell's top level. A cell that
        is not Python once its magics are transformed has none (a cell magic's body is a string argument then).

    Returns
    -------
    list of ast.Import or ast.ImportFrom
        In the order of the cells.
    """
    from IPython.core.inputtransformer2 import TransformerManager

    transform = TransformerManager().transform_cell  # magics become Python, as the kernel runs them
    found = []
    for source in sources:
        try:
            tree = ast.parse(transform(source))
        except SyntaxError:
            continue
        found += [node for node in (ast.walk(tree) if nested else tree.body)
                  if isinstance(node, (ast.Import, ast.ImportFrom))]
    return found


def _imported_modules(nb) -> list[str]:
    names = []
    for node in code_imports(c.source for c in nb.cells if c.cell_type == "code"):
        if isinstance(node, ast.Import):
            names.extend(alias.name for alias in node.names)
        elif node.level == 0 and node.module:
            names.append(node.module)
    return list(dict.fromkeys(names))


def execute(nb, workdir: Path | str, timeout: int, preamble: str = "") -> str | None:
    """Execute every code cell of `nb` in a forked child, storing the outputs in `nb` (in place).

    Parameters
    ----------
    nb : nbformat.NotebookNode
        The notebook; its code cells get their outputs and execution counts (from 1), as Jupyter gives them.
    workdir : path-like
        The kernel's working folder.
    timeout : int
        Seconds allowed per cell (> 0): a cell still running then gets a ``TimeoutError``.
    preamble : str
        Code run before the first cell, silently (no outputs, no execution count).

    Returns
    -------
    str or None
        None when every cell ran; else one line saying which cell raised what (the cells after it do not run,
        as in Jupyter's "run all"; a cell tagged ``raises-exception`` may raise).

    Raises
    ------
    RuntimeError
        If this process cannot fork (see `available`) or the child ended without sending the notebook back.
    """
    if not available():
        raise RuntimeError("cannot fork this process (not Linux, or other threads running): execute the "
                           "notebook in a Jupyter kernel instead")
    read_end, write_end = os.pipe()
    # Objects of this process stay where they are in the child: its collector does not walk (and so copy) them
    # (the recipe of the `gc.freeze` documentation); this process gets them back right after the fork.
    gc.freeze()
    try:
        pid = os.fork()
    except OSError:
        gc.unfreeze()
        os.close(read_end)
        os.close(write_end)
        raise
    if pid != 0:
        gc.unfreeze()
    if pid == 0:  # the child: never return into the caller's code
        status = 1
        try:
            os.close(read_end)
            try:
                payload = _run_here(nb, Path(workdir), timeout, preamble)
            except BaseException as exc:  # noqa: BLE001 - said to the parent, which raises it
                payload = {"fatal": f"{type(exc).__name__}: {exc}"}
            with os.fdopen(write_end, "wb") as pipe:
                pipe.write(json.dumps(payload).encode())
            status = 0
        finally:
            os._exit(status)
    os.close(write_end)
    try:
        with os.fdopen(read_end, "rb") as pipe:
            data = pipe.read()
    except BaseException:  # interrupted (Ctrl-C): the child goes too, and is reaped
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        raise
    _, status = os.waitpid(pid, 0)
    if not data:
        how = (f"was killed by signal {os.WTERMSIG(status)}" if os.WIFSIGNALED(status)
               else f"exited with status {os.WEXITSTATUS(status)}")
        raise RuntimeError(f"the notebook's process {how} before it sent the executed notebook back")
    payload = json.loads(data)
    if "fatal" in payload:
        raise RuntimeError(f"the notebook's kernel failed: {payload['fatal']}")
    import nbformat

    for cell, done in zip(nb.cells, payload["cells"]):
        if cell.cell_type == "code":
            cell.outputs = [nbformat.from_dict(out) for out in done["outputs"]]
            cell.execution_count = done["execution_count"]
    return payload["error"]


def _run_here(nb, workdir: Path, timeout: int, preamble: str) -> dict:
    """In the child: reset what a new kernel would not have, start the kernel, run the cells."""
    os.chdir(workdir)
    os.environ["MPLBACKEND"] = INLINE_BACKEND
    if IRI_GRAMMAR in sys.modules and sys.modules[IRI_GRAMMAR] is None:  # marked by `skip_iri_grammar`
        del sys.modules[IRI_GRAMMAR]
    warnings.resetwarnings()  # also forgets which warnings were shown already
    warnings.filters[:] = _STARTUP_FILTERS
    import matplotlib

    matplotlib.rc_file_defaults()  # the rc file's settings; the backend is set by the kernel below

    from ipykernel.inprocess.manager import InProcessKernelManager

    # What C code, a subprocess or ``os.write`` writes to the file descriptors reaches the cell's outputs, as a
    # Jupyter kernel captures it (after the cell's other outputs), instead of this process's terminal.
    captured = {1: tempfile.TemporaryFile(), 2: tempfile.TemporaryFile()}
    for fd, file in captured.items():
        os.dup2(file.fileno(), fd)
    manager = InProcessKernelManager()
    manager.start_kernel()
    client = manager.client()
    client.start_channels()
    _send(client, "%matplotlib inline\n" + preamble, silent=True)
    _written(captured)  # the kernel's own start-up messages go to its log in Jupyter, not into a cell

    def on_alarm(signum, frame):
        raise TimeoutError(f"the cell ran longer than the {timeout} s allowed")

    signal.signal(signal.SIGALRM, on_alarm)
    cells, error = [], None
    for cell in nb.cells:
        if cell.cell_type != "code" or error is not None:
            cells.append({"outputs": [], "execution_count": None})
            continue
        signal.alarm(timeout)
        try:
            reply, outputs = _send(client, cell.source)
        finally:
            signal.alarm(0)
        outputs += _written(captured)
        cells.append({"outputs": outputs, "execution_count": reply.get("execution_count")})
        if reply["status"] != "ok" and "raises-exception" not in cell.metadata.get("tags", []):
            error = (f"cell [{reply.get('execution_count')}] raised {reply.get('ename', 'an error')}: "
                     f"{' '.join(str(reply.get('evalue', '')).split())[:400]}")
    return {"cells": cells, "error": error}


def _written(captured: dict) -> list:
    """The text written to the captured file descriptors since the last call, as stream outputs; then empty them."""
    for stream in (sys.__stdout__, sys.__stderr__):
        if stream is not None:
            stream.flush()
    outputs = []
    for fd, name in ((1, "stdout"), (2, "stderr")):
        file = captured[fd]
        file.seek(0)
        data = file.read()
        file.seek(0)
        file.truncate()
        if data:
            outputs.append({"output_type": "stream", "name": name, "text": data.decode("utf-8", "replace")})
    return outputs


def _send(client, code: str, silent: bool = False) -> tuple[dict, list]:
    """Execute `code` in the in-process kernel; return its reply's content and its outputs (nbformat dicts)."""
    from nbformat.v4 import output_from_msg

    client.execute(code, silent=silent, store_history=not silent)  # runs to the end before it returns
    reply = client.get_shell_msg(timeout=1)["content"]
    outputs, display_ids, clear_next = [], {}, False
    for msg in client.iopub_channel.get_msgs():
        kind, content = msg["msg_type"], msg["content"]
        if kind == "clear_output":
            if content.get("wait"):
                clear_next = True
            else:
                outputs.clear()
            continue
        if kind == "update_display_data":
            for index in display_ids.get(content.get("transient", {}).get("display_id"), []):
                outputs[index] = {**outputs[index], "data": content["data"], "metadata": content["metadata"]}
            continue
        if kind not in ("stream", "display_data", "execute_result", "error"):
            continue
        if clear_next:
            outputs.clear()
            display_ids.clear()
            clear_next = False
        out = dict(output_from_msg(msg))
        display_id = content.get("transient", {}).get("display_id")
        if display_id:
            display_ids.setdefault(display_id, []).append(len(outputs))
        outputs.append(out)
    return reply, [json.loads(json.dumps(out)) for out in outputs]

