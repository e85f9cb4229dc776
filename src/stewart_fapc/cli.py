"""Command-line interface: ``stewart-fapc COMMAND``.

Each command is a thin wrapper over a library function; see ``--help``.
"""

from __future__ import annotations

import click


@click.group()
@click.version_option(package_name="stewart-fapc")
def main() -> None:
    """Simulate, identify and control a hydraulic 6-DOF Stewart platform."""


if __name__ == "__main__":  # pragma: no cover
    main()
