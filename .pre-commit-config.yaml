# The lint and type checks of CI (bash scripts/lint.sh) before each commit: pre-commit install.
# Local hooks on the venv's own ruff and mypy (the dev extra pins them), so nothing is downloaded:
# run git commit (or pre-commit run --all-files) with the venv active (source .venv/bin/activate).
# The ruff hooks fix what they can; a hook that changed a file fails, to let you look and stage it.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check --fix
        entry: ruff check --fix --force-exclude
        language: system
        types_or: [python, pyi]
        require_serial: true
      - id: ruff-format
        name: ruff format
        entry: ruff format --force-exclude
        language: system
        types_or: [python, pyi]
        require_serial: true
      - id: mypy
        name: mypy (the package, as configured in pyproject.toml)
        entry: mypy
        language: system
        types: [python]
        pass_filenames: false
