site_name: findpath
site_description: The Liapunov solution of the two-dimensional findpath problem (Vanualailai, Ha & Nakagiri 1998) as a reinforcement-learning benchmark
docs_dir: docs
strict: true
exclude_docs: |
  hooks/
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
  font: false  # no web fonts: the site works offline
extra_css:
  - stylesheets/extra.css
hooks:
  - docs/hooks/site_files.py
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_symbol_type_heading: true
            members_order: source
            heading_level: 2
            show_if_no_docstring: false
            filters: ["!^_"]
            extensions:
              - docs/hooks/sphinx_roles.py
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - attr_list
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Environments:
      - Overview and tiers: environments.md
      - The environments' reference: reference/environments.md
  - Systems and maths:
      - The two models: models.md
      - N point masses: npoint.md
      - N point masses in space: npoint3d.md
      - Corrections and interpretation: corrections.md
      - What the reproduction finds: findings.md
      - Guarantees and limits: guarantees.md
  - Training and evaluation:
      - Learning from the expert: imitation.md
      - Tools around findpath: tools.md
      - SBX (JAX) learners: sbx.md
      - The CLI: cli.md
  - Benchmark:
      - Protocol: benchmark.md
      - Leaderboard: leaderboard.md
      - Speed: speed.md
  - Research notes:
      - Baselines on the default tiers: research/default-tiers.md
      - The point hard tier: research/point-hard-tier.md
      - What we tried on the arm hard tier: research/arm-hard-tier.md
      - Four objects: research/four-objects.md
      - Residual SAC and TD3 without a cost: research/residual-cost.md
      - Time to a good policy: research/time-to-a-good-policy.md
      - Better than the expert: research/better-than-the-expert.md
  - Adding a system: adding-a-system.md
  - API reference: reference/api.md
