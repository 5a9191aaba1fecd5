#!/usr/bin/env python3
"""Rerun the paper's step experiment: figures (Fig. 3.7 / 3.8 layouts, eq. 36 vs eq. 39)
and the Markdown tables, into --out DIR.  Same as `mavquad paper --out DIR`.

    python tools/reproduce_paper.py --out docs/figures
"""
import sys

from mavquad.cli.paper import paper

if __name__ == "__main__":
    sys.exit(paper.main(args=sys.argv[1:], prog_name="reproduce_paper.py", standalone_mode=True))
