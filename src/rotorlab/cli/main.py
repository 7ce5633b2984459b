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
    "Example: rotorlab reproduce --only chapter3 --out results/",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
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
    "rotorlab.cli.reproduce",
]


@app.callback()
def _root(version: bool = typer.Option(False, "--version", help="Print the version and exit.")):
    if version:
        from rotorlab import __version__

        typer.echo(__version__)
        raise typer.Exit(0)


def _register_all() -> None:
    for name in COMMAND_MODULES:
        try:
            mod = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:
                continue  # capability not installed in this build
            raise
        mod.register(app)


_register_all()


def main() -> None:  # pragma: no cover - thin wrapper
    """Run the command line."""
    app()


if __name__ == "__main__":  # pragma: no cover
    main()
