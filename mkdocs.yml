site_name: fxtrbf
site_description: Fixed-time sliding mode control with an adaptive RBF network, for any serial arm
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Tutorial: tutorial.md
  - Model: model.md
  - Controllers:
      - FxTSMC: controllers/fxtsmc.md
      - Fixed-time bounds: controllers/bounds.md
      - FxTSMC-RBF: controllers/fxtsmc_rbf.md
      - SMC: controllers/smc.md
      - CTC: controllers/ctc.md
      - Gains: controllers/gains.md
  - Compositions: compositions.md
  - Scenarios: scenarios.md
  - Any arm: arms.md
  - Arms survey: arms_survey.md
  - Arms table: arms_table.md
  - Sensing: sensing.md
  - On a robot: hardware.md
  - Your loop: your_loop.md
  - Campaigns: campaigns.md
  - Tuning: tuning.md
  - Playback: playback.md
  - Performance: performance.md
  - Reliability: reliability.md
  - Architecture: architecture.md
  - API reference:
      - api/index.md
      - Robot: api/robot.md
      - Control: api/control.md
      - Simulation: api/sim.md
      - Analysis: api/analysis.md
      - Hardware: api/hardware.md
      - Errors: api/errors.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: google
            docstring_options:
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: false
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.arithmatex:
      generic: true
