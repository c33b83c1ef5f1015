# pre-commit hooks, as Gymnasium has them: `pip install pre-commit && pre-commit install`.
# The same ruff rules as .ci/run (pyproject.toml: line length 120, McCabe complexity 15).
repos:
  - repo: https://github.com/pre-commit/pre-commit-hooks
    rev: v5.0.0
    hooks:
      - id: check-yaml
        args: ["--unsafe"]  # the zoo hyperparameter files use !!float
      - id: end-of-file-fixer
      - id: trailing-whitespace
      - id: check-added-large-files
        args: ["--maxkb=2000"]
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.8.4
    hooks:
      - id: ruff
        args: ["--fix"]
