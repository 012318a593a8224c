"""The ``rover-cosim`` command line."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

from .static import format_static_table, static_table


def _static(args: argparse.Namespace) -> int:
    rows = static_table(tuple(args.wheels))
    print(json.dumps(rows, indent=2) if args.json else format_static_table(rows))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="rover-cosim", description="Modular co-simulation of a pressurized lunar rover.")
    sub = parser.add_subparsers(dest="command", required=True)
    static = sub.add_parser("static", help="static wheel load, sinkage, resistances and T_min per configuration (Table 5.4)")
    static.add_argument("--wheels", type=int, nargs="+", default=[4, 6, 8], help="wheel counts (even, >= 4)")
    static.add_argument("--json", action="store_true", help="print JSON instead of a table")
    static.set_defaults(handler=_static)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.handler(args)
    except ValueError as exc:
        print(f"rover-cosim {args.command}: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
