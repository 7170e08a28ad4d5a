#!/usr/bin/env bash
# Install rollbot_gym into .venv (scripts/install.sh), then run the lint and type checks of CI:
# ruff's linter and formatter (check only) over the whole tree, and mypy on the package, at the
# strictness configured in pyproject.toml. The extras are the test suite's (scripts/test.sh), so
# that mypy reads the types of what the package imports (SB3, SBX, torch) and CI installs once.
# Usage: bash scripts/lint.sh
set -euo pipefail
cd "$(dirname "$0")/.."
EXTRAS=${EXTRAS:-dev,train,sbx,docs} bash scripts/install.sh
.venv/bin/ruff check .
.venv/bin/ruff format --check .
.venv/bin/mypy
