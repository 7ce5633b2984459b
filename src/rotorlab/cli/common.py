"""Shared CLI plumbing: clean error exits (code 2) and all-or-nothing output directories."""

from __future__ import annotations

import contextlib
import functools
import json
import shutil
import sys
import tempfile
from pathlib import Path

import typer

from rotorlab.core.errors import (
    ConvergenceError,
    ParameterError,
    PointsFailedError,
    ShapeError,
    SignalError,
    UnstableError,
    message,
)
from rotorlab.core.interrupt import interrupt_message
from rotorlab.core.result import jsonable

#: Errors caused by the user's input: reported in one message, exit code 2.
INPUT_ERRORS = (ParameterError, ShapeError, SignalError)
#: Numerical trouble: reported, exit code 3.
NUMERIC_ERRORS = (ConvergenceError, UnstableError)


def fail(msg: str, code: int = 2):
    """Print ``error: msg`` to stderr and exit with ``code`` (no traceback)."""
    typer.echo(f"error: {msg}", err=True)
    raise typer.Exit(code)


def _nearest_existing(path: Path) -> Path:
    p = path.absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def _probe_writable(folder: Path) -> str | None:
    """Try to create (and remove) a temporary directory in ``folder``; the OS reason if not."""
    try:
        probe = tempfile.mkdtemp(prefix=".rotorlab-probe-", dir=folder)
    except OSError as exc:
        return exc.strerror or type(exc).__name__
    with contextlib.suppress(OSError):
        Path(probe).rmdir()
    return None


def check_out_dir(out: str | Path | None, option: str = "--out") -> None:
    """Check, before any work, that the output directory ``out`` can be created or written.

    Accepts an existing directory or a new path whose nearest existing parent is a writable
    directory. Refuses an existing file, a path through a file, and an unwritable place, with
    one :class:`~rotorlab.core.errors.ParameterError` (exit code 2 through :func:`guarded`).
    Nothing is created.

    Parameters
    ----------
    out : path or None
        The output directory (``None``: nothing to check).
    option : str
        The option's name for the message.
    """
    if out is None:
        return
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ParameterError(message(
            f"The {option} path '{out}'", "a directory or a new path", "an existing file",
            f"give {option} a directory name (the outputs are several files), or remove the file."))
    base = _nearest_existing(out)
    if not base.is_dir():
        raise ParameterError(message(
            f"The {option} path '{out}'", "creatable as a directory", f"'{base}' on the way is a file",
            f"choose a {option} path that does not go through the file '{base}'."))
    why = _probe_writable(base)
    if why is not None:
        raise ParameterError(message(
            f"The {option} directory '{out}'", "writable",
            f"no directory can be created in '{base}' ({why})",
            f"choose a {option} directory you can write to, e.g. {option} results/run1."))


def check_out_file(path: str | Path | None, option: str) -> None:
    """Check, before any work, that the output *file* ``path`` can be written.

    Refuses a directory, a path through a file, an unwritable place and an existing file that
    is not UTF-8 text (files that are updated in place are read first).

    Parameters
    ----------
    path : path or None
        The output file (``None``: nothing to check).
    option : str
        The option's name for the message.
    """
    if path is None:
        return
    path = Path(path)
    if path.is_dir():
        raise ParameterError(message(
            f"The {option} path '{path}'", "a file name", "a directory",
            f"give a file, e.g. {option} {path / 'validation.md'}."))
    if path.exists():
        try:
            path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise ParameterError(message(
                f"The existing {option} file '{path}'", "a readable UTF-8 text file (it is updated)",
                type(exc).__name__, f"give {option} a new file name or remove the file.")) from None
        base = path.parent
    else:
        base = _nearest_existing(path.parent)
    if not base.is_dir():
        raise ParameterError(message(
            f"The {option} path '{path}'", "a file in a directory", f"'{base}' on the way is a file",
            f"choose a {option} path that does not go through the file '{base}'."))
    why = _probe_writable(base)
    if why is not None:
        raise ParameterError(message(
            f"The {option} file '{path}'", "writable",
            f"no file can be created in '{base}' ({why})",
            f"choose a {option} file in a directory you can write to."))


def guarded(fn):
    """Decorate a CLI command so that input errors exit with code 2 and a single message."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except INPUT_ERRORS as exc:
            fail(str(exc), 2)
        except NUMERIC_ERRORS as exc:
            fail(f"numerical trouble: {exc}", 3)
        except OverflowError as exc:  # only absurd inputs overflow the model building
            fail(message("The numbers of the input", "within floating-point range once combined",
                         f"an overflow ({exc})", "check the config for absurdly large values "
                         "(plain numbers are in SI units: metres, kilograms, pascals)."), 2)
        except PointsFailedError as exc:  # computed points failed: exit 1 with count and causes
            fail(str(exc), 1)
        except KeyboardInterrupt as exc:  # says what is kept (rotorlab.core.interrupt)
            fail(interrupt_message(exc), 130)

    return wrapper


@contextlib.contextmanager
def staged_output(outdir: str | Path):
    """Yield a temporary directory; on success move its files into ``outdir``.

    If the body raises, nothing is written to ``outdir`` (no half-done outputs).
    """
    outdir = Path(outdir)
    parent = outdir.resolve().parent
    parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=".rotorlab-stage-", dir=parent))
    try:
        yield stage
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    outdir.mkdir(parents=True, exist_ok=True)
    for item in stage.iterdir():
        target = outdir / item.name
        if target.is_dir():
            shutil.rmtree(target)
        elif target.exists():
            target.unlink()
        shutil.move(str(item), str(target))
    shutil.rmtree(stage, ignore_errors=True)


def write_summary(path: Path, summary: dict, spec=None) -> Path:
    """Write a JSON summary (numpy values converted), with the rotorlab version that wrote it
    (``rotorlab_version``, first) and, if given, the spec that produced it (``spec``).

    Parameters
    ----------
    path : Path
        The ``summary.json`` file.
    summary : dict
        The headline figures.
    spec : Spec or dict, optional
        The validated spec of the run (stored as its JSON form, SI units).
    """
    from rotorlab import __version__

    data = {"rotorlab_version": __version__, **summary}
    if spec is not None and "spec" not in data:
        if hasattr(spec, "to_dict"):
            data["spec"] = spec.to_dict()
        elif isinstance(spec, dict):
            data["spec"] = spec
    path.write_text(json.dumps(jsonable(data), indent=2, sort_keys=False), encoding="utf-8")
    return path


def echo_summary(summary: dict, keys: list[str] | None = None) -> None:
    """Print selected headline figures to stdout."""
    for k in keys or list(summary):
        if k in summary:
            typer.echo(f"{k}: {summary[k]}")


#: What a file is, by name or suffix, for :func:`echo_written`.
_WHAT = {"report.html": "the report: open it in a browser",
         "summary.json": "headline figures, rotorlab version and settings (JSON)",
         "validation.md": "the validation table (markdown)",
         "reproduce.log": "the log of the run",
         "error.log": "the traceback of a failure",
         ".nc": "result data (netCDF; rotorlab.core.result.Result.load)",
         ".json": "JSON data", ".html": "HTML page", ".png": "figure (PNG)",
         ".md": "markdown", ".log": "log", ".csv": "table (CSV)", ".npz": "arrays (numpy .npz)"}


def _size(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB"):
        if n < 1000 or unit == "GB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000.0
    return f"{n:.1f} GB"  # pragma: no cover


def _describe(p: Path) -> tuple[str, str]:
    """(size, what) of a written file or directory."""
    if p.is_dir():
        files = [f for f in p.rglob("*") if f.is_file()]
        what = ("resumable sweep store (rerun the command to resume)" if "store" in p.name
                else "chapter outputs" if p.name.startswith(("chapter", "diagnosis", "machining"))
                else "cached simulations (reused by the next run)" if p.name == "cache"
                else "directory")
        return _size(sum(f.stat().st_size for f in files)), f"{what}, {len(files)} files"
    what = _WHAT.get(p.name) or _WHAT.get(p.suffix, "file")
    return _size(p.stat().st_size), what


def written_lines(out: str | Path | None, paths=None) -> list[str]:
    """The lines :func:`echo_written` prints (see there)."""
    if out is None and not paths:
        return ["written: nothing (give --out DIR to keep the results)"]
    out = Path(out) if out is not None else None
    if paths is None:
        paths = sorted(p for p in out.iterdir() if not p.name.startswith(".")) if (
            out is not None and out.is_dir()) else []
    items = []
    for p in dict.fromkeys(Path(q) for q in paths):
        if not p.exists():
            continue
        try:
            name = p.relative_to(out).as_posix() if out is not None else str(p)
        except ValueError:
            name = str(p)
        size, what = _describe(p)
        items.append((name + ("/" if p.is_dir() else ""), size, what))
    head = f"written to {out}/:" if out is not None else "written:"
    if not items:
        return [head.rstrip(":") + ": nothing"]
    w = max(len(n) for n, _, _ in items)
    return [head] + [f"  {n:<{w}}  {s:>8}  {what}" for n, s, what in items]


def echo_written(out: str | Path | None, paths=None) -> None:
    """End a command's output the same way: what was written where (to stdout).

    Prints ``written to OUT/:`` and one line per file or directory: its name relative to
    ``OUT`` (or its full path if elsewhere), its size and what it is. Every command calls
    this last (after its headline figures), once its outputs are in place.

    Parameters
    ----------
    out : path or None
        The output directory (``None``: only ``paths``; neither: "written: nothing").
    paths : list of paths, optional
        The files and directories to list, in this order (default: everything in ``out``
        except hidden files). Missing ones are skipped.

    Examples
    --------
    ``rotorlab turning ... --out results/turning`` ends with::

        written to results/turning/:
          certificate.nc    41.2 kB  result data (netCDF; rotorlab.core.result.Result.load)
          report.html      812.0 kB  the report: open it in a browser
          summary.json       3.1 kB  headline figures, rotorlab version and settings (JSON)
    """
    for line in written_lines(out, paths):
        typer.echo(line)


def is_tty() -> bool:
    return sys.stderr.isatty()


def run_study_command(config: Path, out: Path, *, load_spec, run, write_figures, title: str,
                      headline=None) -> dict:
    """What every application command (``avc``, ``ballscrew``, ``turning``, ``boring``) does:
    parse the file into a spec, run the study on single-threaded BLAS, then write each result
    (``NAME.nc``), ``summary.json`` and ``report.html`` into ``out`` at once.

    Parameters
    ----------
    config, out : Path
        The TOML file and the output directory.
    load_spec : callable
        ``load_spec(config) -> spec`` (the chapter's parser; raises ParameterError).
    run : callable
        ``run(spec) -> study`` with ``study.summary`` (dict) and ``study.results`` (name ->
        Result).
    write_figures : callable
        ``write_figures(study, report)``: the chapter's figures.
    title : str
        The report's title.
    headline : callable, optional
        ``headline(report, summary)``: a first section (a table of the headline figures).

    Returns
    -------
    dict
        The summary written (with ``config_file``).
    """
    from rotorlab.core.threads import single_threaded
    from rotorlab.report import Report

    spec = load_spec(config)
    with single_threaded():
        study = run(spec)
    summary = dict(study.summary)
    summary["config_file"] = str(config)
    with staged_output(out) as stage:
        for name, result in study.results.items():
            result.save(stage / f"{name}.nc")
        write_summary(stage / "summary.json", summary, spec=spec)
        report = Report(title)
        if headline is not None:
            headline(report, summary)
        write_figures(study, report)
        report.write(stage / "report.html")
    return summary
