"""``slung``: the command line of the workspace (docs/architecture.md, "Command line").

It parses the arguments (``parser``) and calls the package that does the work: ``slung_bringup``
runs the graph, ``slung_analysis`` reads bags, ``slung_survey`` plans and georeferences surveys,
``slung_experiments`` runs the studies.
"""

from __future__ import annotations

import sys

from slung_cli.parser import build_parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``slung`` console script; a refused command line exits 2 (argparse)."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # --help (0), or a command line refused before anything ran (2)
        return exc.code if isinstance(exc.code, int) else 2
    args.argv = list(sys.argv[1:] if argv is None else argv)
    return args.func(args)


if __name__ == "__main__":
    raise SystemExit(main())
