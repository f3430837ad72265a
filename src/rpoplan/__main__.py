"""``python -m rpoplan`` — same as the ``rpoplan`` command."""

from rpoplan.cli import main

raise SystemExit(main())
