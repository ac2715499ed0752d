# Optional: `pip install pre-commit && pre-commit install` runs the same formatter and linter as
# scripts/test.sh before each commit (same pinned ruff as requirements.txt).
repos:
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.17.7
    hooks:
      - id: ruff-format
      - id: ruff
        args: [--fix]
