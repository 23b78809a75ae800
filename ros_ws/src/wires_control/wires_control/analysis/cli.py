"""`./scripts/analyze <what>`: one sub-command per analysis module.

Each module listed in SUBCOMMANDS exposes ``register(subparsers)``, which adds its sub-parser and
sets ``func`` (taking the parsed args, returning a JSON-ready dict). ``--json`` prints that dict;
``--plot DIR`` asks the module for PNG figures.
"""
import argparse
import importlib
import json
import sys

SUBCOMMANDS = (
    "wires_plant.trim_cli",
    "wires_control.analysis.atf_cli",
    "wires_control.analysis.hdi_longitudinal",
    "wires_control.analysis.linearize",
    "wires_control.analysis.tm600",
    "wires_control.analysis.preflight",
    "wires_guidance.reach_cli",
)


def build_parser():
    parser = argparse.ArgumentParser(prog="analyze", description=__doc__.splitlines()[0])
    subparsers = parser.add_subparsers(dest="what", required=True)
    for module_name in SUBCOMMANDS:
        importlib.import_module(module_name).register(subparsers)
    return parser


def add_common_options(subparser):
    """--json and --plot, shared by every sub-command."""
    subparser.add_argument("--json", action="store_true", help="print machine-readable JSON")
    subparser.add_argument("--plot", metavar="DIR", help="write PNG figures into DIR")


def print_result(result: dict, as_json: bool):
    """A command's result: JSON (machine-readable) or one `key: value` line per entry."""
    if as_json:
        json.dump(result, sys.stdout, indent=2, sort_keys=False)
        sys.stdout.write("\n")
    else:
        for key, value in result.items():
            print(f"{key}: {value}")


def main(argv=None):
    args = build_parser().parse_args(argv)
    print_result(args.func(args), args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
