# The documentation site: `make docs` builds it (strict: a broken link, reference or
# docstring is an error) into site/; the test run builds it too.
site_name: inspro
site_description: Differentiable error budgets and sensor-specification studies for inertial navigation systems (JAX)
docs_dir: docs
site_dir: site
exclude_docs: |
  hooks.py
  figures.json
hooks:
  - docs/hooks.py
theme:
  name: material
  font: false  # the system's fonts: the site works offline (no Google Fonts)
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
extra_css:
  - stylesheets/extra.css
extra_javascript:
  - javascripts/file-search.js
  - javascripts/mathjax.js
  - javascripts/mathjax/tex-svg.js  # vendored by docs/hooks.py: the site works offline
plugins:
  - search
  - mkdocs-jupyter:
      include: ["notebooks/*.ipynb"]
      execute: false  # docs/hooks.py executes them (or takes the test run's executed copies)
      include_source: true
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            docstring_options:
              warn_missing_types: false  # the units and shapes are in the text
              warn_unknown_params: true
            show_source: false
            show_root_heading: true
            show_signature_annotations: false
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
nav:
  - Home: index.md
  - Guides:
      - Free-inertial drift (single channel): guides/drift.md
      - The command line: guides/command-line.md
      - The full 3D model: guides/3d-model.md
      - Covariance and Monte Carlo: guides/covariance-monte-carlo.md
      - Budgets: guides/budgets.md
      - The aided INS: guides/aided.md
      - From an IMU log to a spec: guides/allan.md
      - Trade studies (sweeps, Dask): guides/sweeps.md
      - Example studies: examples.md
  - Notebooks:
      - 01 Schuler error sources: notebooks/01_schuler_error_sources.ipynb
      - 02 The full model: notebooks/02_full_model.ipynb
      - 03 Monte Carlo and covariance: notebooks/03_monte_carlo_and_covariance.ipynb
      - 04 Budget trade-offs: notebooks/04_budget_tradeoffs.ipynb
      - 05 Aided trade-offs: notebooks/05_aided_tradeoffs.ipynb
      - 06 From an Allan log to a budget: notebooks/06_allan_to_budget.ipynb
      - 07 Designing the manoeuvre: notebooks/07_designing_the_manoeuvre.ipynb
      - 08 Tuning the filter: notebooks/08_tuning_the_filter.ipynb
  - Physics: physics.md
  - API reference:
      - inspro, scenario, units, earth: api/core.md
      - schuler (single channel): api/schuler.md
      - local_level (3D model): api/local_level.md
      - sensors, sources, formats, catalog: api/sensors.md
      - allan: api/allan.md
      - covariance, montecarlo: api/stochastic.md
      - aided: api/aided.md
      - budget, sweep: api/budget.md
      - plots, report, progress, explore: api/outputs.md
  - Benchmarks: benchmarks.md
  - Architecture: architecture.md
  - Changelog: changelog.md
