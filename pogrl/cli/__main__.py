"""`python -m pogrl.cli`: the `pogrl` command."""

from pogrl.cli.main import main

main()
