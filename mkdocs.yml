site_name: rotorlab
site_description: Dynamics, fault diagnosis and active vibration control of rotating machinery and machine tools
docs_dir: docs
site_dir: site
use_directory_urls: false   # the built site reads from file:// (search needs http: mkdocs serve)
exclude_docs: |
  hooks/
  gen_config_reference.py
hooks:
  - docs/hooks/generate.py
theme:
  name: material
  font: false            # no web fonts: the site is built and read without network
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.suggest
  palette:
    primary: blue grey
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            extensions:
              - docs/hooks/griffe_rst.py:RstDocstrings
            docstring_style: numpy
            docstring_options:
              warn_unknown_params: false   # spec fields are documented as class Parameters
              warn_missing_types: false
            show_source: false
            members_order: source
            show_signature_annotations: false
            separate_signature: true
            merge_init_into_class: true
            filters: ["!^_"]
markdown_extensions:
  - admonition
  - tables
  - attr_list
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: [src/rotorlab/data, .]
      check_paths: true
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Tutorials:
      - Modal analysis and Campbell diagram: tutorials/modal.md
      - Steady unbalance response: tutorials/unbalance.md
      - Run-up simulation: tutorials/runup.md
      - Parameter sweeps: tutorials/sweep.md
      - Stability lobes: tutorials/lobes.md
      - Rotor-stator rub: tutorials/rub.md
      - Crack diagnosis of a recorded run-up: tutorials/diagnose.md
      - Active vibration control (chapter 5): tutorials/avc.md
      - Ball screw drive control (chapter 6): tutorials/ballscrew.md
      - Active chatter control of turning (chapter 7): tutorials/turning.md
      - Active boring bar (chapter 8): tutorials/boring.md
      - Milling chatter (chapter 9): tutorials/chatter.md
      - Reproducing the thesis: tutorials/reproduce.md
      - From Python: tutorials/python-api.md
  - Reference:
      - Configuration: reference/config.md
      - Command line: reference/cli.md
      - API:
          - core: reference/api/core.md
          - rotor: reference/api/rotor.md
          - signal: reference/api/signal.md
          - diagnosis: reference/api/diagnosis.md
          - stability: reference/api/stability.md
          - machining: reference/api/machining.md
          - control: reference/api/control.md
          - avc: reference/api/avc.md
          - sweep: reference/api/sweep.md
          - ml: reference/api/ml.md
          - report: reference/api/report.md
          - cases: reference/api/cases.md
  - Validation: validation.md
  - Performance: performance.md
