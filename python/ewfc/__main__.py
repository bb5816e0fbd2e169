"""``python -m ewfc`` runs the command-line interface."""

from ewfc.cli import main

raise SystemExit(main())
