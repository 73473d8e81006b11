"""``cosim-worker``: the worker process that cosim's vectors and prefetching start for the
in-process backends (``cosim-worker worker --backend KIND``), on the package's extension alone."""

import argparse
import sys

from cosim import _native
from cosim.env import BACKENDS


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="cosim-worker", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    worker = commands.add_parser("worker", help="serve one simulation on stdin/stdout")
    worker.add_argument("--backend", choices=BACKENDS, required=True)
    args = parser.parse_args(argv)
    _native.run_worker(args.backend)
    return 0


if __name__ == "__main__":
    sys.exit(main())
