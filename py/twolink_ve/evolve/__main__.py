"""``python -m twolink_ve.evolve``: see ``--help``."""

from twolink_ve.evolve import main

if __name__ == "__main__":
    raise SystemExit(main())
