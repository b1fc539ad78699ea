"""``python -m nodegraph``: the ``passgraph`` command line, for when its script is not on the PATH.

Only hands the process's arguments to :func:`nodegraph.cli.main` and exits
with its status; every command lives in :mod:`nodegraph.cli`. Importing this
module runs nothing.
"""

import sys

from nodegraph.cli import main

if __name__ == "__main__":
    sys.exit(main())
