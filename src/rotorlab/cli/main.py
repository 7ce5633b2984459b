"""Entry point of the ``rotorlab`` command.

Each capability registers its command from its own module in this package; this module only
assembles them.
"""

from __future__ import annotations

import importlib

import typer
from typer.core import TyperGroup

try:  # recent typer carries its own copy of click
    from typer._click import exceptions as click_exc
except ImportError:  # pragma: no cover - older typer on the real click
    from click import exceptions as click_exc


class _UsageErrorLine(click_exc.ClickException):
    """A command-line usage error printed as rotorlab's single ``error:`` line (exit 2)."""

    exit_code = 2

    def show(self, file=None) -> None:
        typer.echo(f"error: {self.format_message()}", err=True)


def _as_line(exc: click_exc.UsageError) -> _UsageErrorLine:
    path = exc.ctx.command_path if exc.ctx is not None else "rotorlab"
    text = " ".join(exc.format_message().split())
    text = text if text.endswith((".", "?")) else text + "."
    return _UsageErrorLine(f"{text} Fix: see `{path} --help` for the arguments and options.")


class _Group(TyperGroup):
    """Usage errors (a missing argument, an option's wrong type, a misspelt option or command)
    are reported like every other input error: one ``error:`` line with a fix, exit code 2."""

    def make_context(self, info_name, args, parent=None, **extra):
        try:
            return super().make_context(info_name, args, parent=parent, **extra)
        except click_exc.NoArgsIsHelpError:
            raise
        except click_exc.UsageError as exc:
            raise _as_line(exc) from None

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except click_exc.NoArgsIsHelpError:
            raise
        except click_exc.UsageError as exc:
            raise _as_line(exc) from None


app = typer.Typer(
    cls=_Group,
    name="rotorlab",
    help="Dynamics, fault diagnosis and active vibration control of rotating machinery.\n\n"
    "Example: rotorlab reproduce --only chapter3 --out results/\n\n"
    "Config files are TOML; their tables ([rotor], [lobes], [lobes.sweep], [sweep.grid]...) "
    "are described in each command's --help. The CNN of `rotorlab chatter` needs the optional "
    "extra: pip install -c constraints.txt -e \".[ml]\"",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    # plain help: rich markup would swallow the [table] names of the help texts
    rich_markup_mode=None,
)

#: Modules that define commands; each exposes ``register(app)``.
COMMAND_MODULES = [
    "rotorlab.cli.modal",
    "rotorlab.cli.runup",
    "rotorlab.cli.unbalance",
    "rotorlab.cli.sweep",
    "rotorlab.cli.lobes",
    "rotorlab.cli.rub",
    "rotorlab.cli.avc",
    "rotorlab.cli.diagnose",
    "rotorlab.cli.ballscrew",
    "rotorlab.cli.turning",
    "rotorlab.cli.chatter",
    "rotorlab.cli.boring",
    "rotorlab.cli.reproduce",
]


def _print_version(value: bool) -> None:
    if value:
        from rotorlab import __version__

        typer.echo(f"rotorlab {__version__}")
        raise typer.Exit(0)


@app.callback()
def _root(version: bool = typer.Option(False, "--version", is_eager=True, callback=_print_version,
                                       help="Print the version and exit.")):
    """Dynamics, fault diagnosis and active vibration control of rotating machinery."""


def _register_all() -> None:
    for name in COMMAND_MODULES:
        try:
            mod = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:
                continue  # capability not installed in this build
            raise
        mod.register(app)


def _plain_brackets() -> None:
    """Help written for rich markup escapes brackets (``\\[rotor]``): show them as ``[rotor]``."""
    import inspect

    from typer.models import ParameterInfo

    for info in app.registered_commands:
        if info.help:
            info.help = info.help.replace("\\[", "[")
        if info.callback is None:
            continue
        for param in inspect.signature(info.callback).parameters.values():
            if isinstance(param.default, ParameterInfo) and param.default.help:
                param.default.help = param.default.help.replace("\\[", "[")


def _check_outputs_first() -> None:
    """Every command with an ``--out`` directory (or ``--validation-md`` file) checks it before
    any work: an existing file, a path through a file or an unwritable place is one error
    (exit 2) at once, not a failure after the computation."""
    import functools
    import inspect

    from rotorlab.cli.common import INPUT_ERRORS, check_out_dir, check_out_file, fail

    for info in app.registered_commands:
        cb = info.callback
        if cb is None or getattr(cb, "_outputs_checked", False):
            continue
        sig = inspect.signature(cb)
        if not {"out", "validation_md"} & set(sig.parameters):
            continue

        def make(cb, sig):
            @functools.wraps(cb)
            def wrapper(*args, **kwargs):
                given = sig.bind_partial(*args, **kwargs).arguments
                try:
                    check_out_dir(given.get("out"))
                    check_out_file(given.get("validation_md"), "--validation-md")
                except INPUT_ERRORS as exc:
                    fail(str(exc), 2)
                return cb(*args, **kwargs)

            wrapper._outputs_checked = True
            return wrapper

        info.callback = make(cb, sig)


_register_all()
_plain_brackets()
_check_outputs_first()


def main() -> None:  # pragma: no cover - thin wrapper
    """Run the command line."""
    app()


if __name__ == "__main__":  # pragma: no cover
    main()
