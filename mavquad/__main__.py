"""`python -m mavquad ...`: the same as the `mavquad` command."""
from mavquad.cli import main

main()
