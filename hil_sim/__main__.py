"""python -m hil_sim: see hil_sim.cli."""

from .cli import main

raise SystemExit(main())
