"""`python -m gearmesh ...`: the same commands as `gearmesh-tools` (see gearmesh.cli)."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main(prog="python -m gearmesh"))
