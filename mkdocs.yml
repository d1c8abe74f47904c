site_name: jaxseat
site_description: Differentiable, batched seat-occupant whole-body vibration with a nonlinear viscoelastic foam model, in JAX
docs_dir: docs
site_dir: build/site
strict: true
exclude_docs: |
  *.py

theme:
  name: material
  font: false  # system fonts: the site needs no network
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      toggle:
        icon: material/brightness-7
        name: Dark mode
    - scheme: slate
      toggle:
        icon: material/brightness-4
        name: Light mode

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            show_source: false
            docstring_style: google
            show_root_heading: true
            members_order: source
            docstring_options:
              warn_missing_types: false
            extensions:
              - docs/griffe_redundant_aliases.py

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite

extra_javascript:
  - javascripts/mathjax.js
  - javascripts/tex-svg.js

validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

nav:
  - Home: index.md
  - The model:
      - model/index.md
      - Foam law: model/foam.md
      - Foam block: model/foam_block.md
      - Seat occupant: model/seat.md
      - Head, seat back, body size: model/seat_extensions.md
      - Reading seat results: model/seat_results.md
      - Seated human (ISO 5982): model/human.md
  - Configuration:
      - configuration.md
      - Reference: reference/config.md
  - Analyses: analyses.md
  - Periodic orbits: periodic_orbits.md
  - Gradients: gradients.md
  - Harmonic balance: harmonic_balance.md
  - Ride comfort:
      - Weightings and metrics: comfort.md
      - Ride analysis: ride.md
  - Identification: identification.md
  - Reproducing the paper: reproducing.md
  - Posture and occupant study: posture_study.md
  - Performance: performance.md
  - Command line: cli.md
  - Extending jaxseat: extending.md
  - API reference:
      - api/index.md
      - jaxseat.foam: api/foam.md
      - jaxseat.engine: api/engine.md
      - jaxseat.models: api/models.md
      - jaxseat.io: api/io.md
      - jaxseat.setups: api/setups.md
      - jaxseat.analyses: api/analyses.md
      - jaxseat.identification: api/identification.md
      - jaxseat.comfort: api/comfort.md
      - jaxseat.plots: api/plots.md
      - jaxseat.foam_block: api/foam_block.md
      - jaxseat.seat: api/seat.md
      - jaxseat.reproduce: api/reproduce.md
