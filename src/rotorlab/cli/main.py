"""Entry point of the ``rotorlab`` command.

Each capability registers its command from its own module in this package; this module only
assembles them.
"""

from __future__ import annotations

import importlib

import typer

app = typer.Typer(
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
    "rotorlab.cli.sweep",
    "rotorlab.cli.lobes",
    "rotorlab.cli.rub",
    "rotorlab.cli.avc",
    "rotorlab.cli.diagnose",
    "rotorlab.cli.ballscrew",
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


_register_all()
_plain_brackets()


def main() -> None:  # pragma: no cover - thin wrapper
    """Run the command line."""
    app()


if __name__ == "__main__":  # pragma: no cover
    main()
