"""`python -m app.cli`: the `hexarot-tune` command line, as the console script runs it."""

from . import main

main()
