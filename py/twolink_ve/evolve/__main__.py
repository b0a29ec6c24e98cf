"""``python -m twolink_ve.evolve``: see ``--help``."""

from twolink_ve.evolve import main

raise SystemExit(main())
