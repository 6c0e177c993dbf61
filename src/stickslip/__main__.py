"""python -m stickslip: the stickslip command."""

from .face.cli import main

raise SystemExit(main())
