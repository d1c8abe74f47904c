"""Command line: ``jaxseat run CONFIG [--out FILE.nc]`` and ``jaxseat reproduce [--out DIR]``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _enable_precision(precision: str):
    import jax

    jax.config.update("jax_enable_x64", precision == "float64")


def _cmd_run(args) -> int:
    from ._api import run
    from .io._config import load_config

    spec = load_config(args.config)  # validate before any compile
    out = Path(args.out) if args.out else Path(args.config).with_suffix(".nc")
    ds = run(spec, out=out, progress=not args.quiet)
    bad = int((ds["status"] != 0).sum()) if "status" in ds else 0
    unconv = int((~ds["converged"]).sum()) if "converged" in ds else 0
    print(f"wrote {out}  ({', '.join(f'{k}={v}' for k, v in ds.sizes.items())})")
    if bad or unconv:
        print(f"warning: {bad} point(s) failed (status != 0, NaN), {unconv} not converged", file=sys.stderr)
    return 0


def _cmd_reproduce(args) -> int:
    from ._reproduce import reproduce

    reproduce(Path(args.out), progress=not args.quiet)
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="jaxseat", description=__doc__)
    parser.add_argument(
        "--precision",
        choices=("float64", "float32"),
        default="float64",
        help="floating-point precision (default float64; float32 error bounds are in the README)",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    p_run = sub.add_parser("run", help="run a TOML configuration and write a NetCDF result")
    p_run.add_argument("config", help="path to the TOML run configuration")
    p_run.add_argument("--out", help="output NetCDF file (default: CONFIG with .nc suffix)")
    p_run.add_argument("--quiet", action="store_true", help="no progress bar")
    p_run.set_defaults(func=_cmd_run)
    p_rep = sub.add_parser("reproduce", help="regenerate the paper's figures (PNG + NetCDF) into results/")
    p_rep.add_argument("--out", default="results", help="output directory (default results/)")
    p_rep.add_argument("--quiet", action="store_true", help="no progress output")
    p_rep.set_defaults(func=_cmd_reproduce)
    args = parser.parse_args(argv)
    _enable_precision(args.precision)
    from .io._config import ConfigError

    try:
        return args.func(args)
    except ConfigError as e:
        print(f"jaxseat: config error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
