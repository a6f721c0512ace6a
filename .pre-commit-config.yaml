# `pre-commit install` once; then every commit runs what `make lint` runs, with the versions
# pinned in pyproject.toml's `lint` extra (local hooks: no download, the project's own .venv).
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: .venv/bin/ruff check --fix
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format
        entry: .venv/bin/ruff format
        language: system
        types: [python]
      - id: mypy
        name: mypy (houghcore, app)
        entry: .venv/bin/mypy
        language: system
        pass_filenames: false
        files: ^(houghcore|app)/
