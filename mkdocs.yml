site_name: mrverify
site_description: >-
  Certify multi-rate safety controllers: a tube MPC planner and a CLF-CBF QP low level.
docs_dir: docs
strict: true
# the tables the figure scripts write next to their figures: included by pages, not pages
exclude_docs: |
  figures/*.md
use_directory_urls: false
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
  font: false
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
      restrict_base_path: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Reference:
      - Command line: cli.md
      - Design files: design-files.md
      - Certificate format: certificate-format.md
      - Assumption 2 evidence: assumption-2-evidence.md
      - Python API: python-api.md
  - Methods:
      - Sets, tube and terminal set: methods/sets.md
      - Assumption 2: methods/assumption-2.md
      - Sampled data: methods/sampled-data.md
      - Falsification: methods/falsification.md
      - Rate sweep: methods/rate-sweep.md
  - Deployment: deployment.md
  - Findings on the paper: findings.md
  - Gallery: gallery.md
  - Performance: performance.md
  - Dependencies and layout: development.md
