# The checks the test suite also runs (tests/project/test_structure.py): lint, format, types, layers.
# Install once with `pre-commit install`; the tools come with `pip install -e '.[test]'`.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff check
        entry: ruff check --fix
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format
        entry: ruff format
        language: system
        types: [python]
      - id: mypy
        name: mypy (the package)
        entry: mypy
        language: system
        pass_filenames: false
        types: [python]
      - id: import-layers
        name: import layers (lint-imports)
        entry: lint-imports
        language: system
        pass_filenames: false
        types: [python]
