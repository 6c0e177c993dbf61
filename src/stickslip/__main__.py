"""python -m stickslip: the stickslip command."""

from .cli import main

raise SystemExit(main())
