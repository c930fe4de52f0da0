"""``python -m psph``: see :mod:`psph.cli`."""
from .cli import main

raise SystemExit(main())
