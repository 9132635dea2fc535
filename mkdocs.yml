site_name: hoplib
site_description: Fuel-optimal, collision-free powered hops between surface sites of small bodies
docs_dir: docs
strict: true
exclude_docs: |
  hooks/
theme:
  name: material
  features: [navigation.sections, content.code.copy]
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Flying a hop: flying.md
  - Examples: examples.md
  - The two formulations and safety: formulations.md
  - The pipeline and partial reruns: pipeline.md
  - The SLURM profile: slurm.md
  - Tables and their units: units.md
  - API reference: api.md
markdown_extensions:
  - admonition
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
hooks:
  - docs/hooks/units.py
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
            heading_level: 2
