"""``python -m daedalus`` runs the ``daedalus`` command."""

from daedalus.cli.main import run

run()
