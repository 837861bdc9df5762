"""``python -m inskit``: the same as the ``inskit`` console script."""

from .cli import main

raise SystemExit(main())
