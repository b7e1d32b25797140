# pre-commit install   (once; then these run on every commit; `pre-commit run --all-files` by hand)
# Local hooks: they use the tools pinned in pyproject.toml's dev extra, installed in your environment.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff check
        entry: ruff check
        language: system
        types: [python]
      - id: import-contracts
        name: import contracts (lint-imports)
        entry: lint-imports --no-cache
        language: system
        pass_filenames: false
        types: [python]
      - id: mypy
        name: mypy (the pure layers)
        entry: mypy
        language: system
        pass_filenames: false
        types: [python]
