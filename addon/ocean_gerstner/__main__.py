"""`python -m ocean_gerstner ...`: see cli.py."""

from .cli import run

run()
