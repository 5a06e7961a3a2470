site_name: ikopt
site_description: Energy-optimal motion planning for redundant robot arms
docs_dir: docs
site_dir: site
strict: true
# The hooks render pages from the code itself (CLI, YAML keys), include the repository's root
# Markdown files (REPRODUCTION.md, BENCHMARKS.md, ERRATA.md) and run the examples for the gallery.
hooks:
  - docs/_hooks/include.py
  - docs/_hooks/cli_reference.py
  - docs/_hooks/yaml_reference.py
  - docs/_hooks/gallery.py
exclude_docs: |
  _hooks/
validation:
  omitted_files: info
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - navigation.top
    - content.code.copy
    - search.suggest
  palette:
    - scheme: default
      primary: indigo
markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - footnotes
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: [.]
      check_paths: true
extra_css:
  - stylesheets/extra.css
extra_javascript:
  - https://unpkg.com/mathjax@3/es5/tex-mml-chtml.js
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            extensions:
              - docs/_hooks/rst_roles.py
            docstring_style: google
            docstring_options:
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            heading_level: 2
            members_order: source
            filters: ["!^_"]
            show_signature_annotations: true
            separate_signature: true
nav:
  - Home: index.md
  - Getting started:
      - getting-started/index.md
      - Installation: installation.md
  - Concepts:
      - concepts/index.md
      - Robot: concepts/robot.md
      - Task space: concepts/task-space.md
      - Path and time law: concepts/path-and-time-law.md
      - Cost: concepts/cost.md
      - Constraint: concepts/constraint.md
      - Problem: concepts/problem.md
      - Planner: concepts/planner.md
      - Result: concepts/result.md
      - Study: concepts/study.md
      - Conventions: concepts/conventions.md
  - Planners:
      - planners/index.md
      - IBGKP (global): planners/ibgkp.md
      - Local methods (LSV, LMKE, LSE): planners/local.md
      - Predictive (PMKE, PMCI, pmke_global): planners/predictive.md
      - Variational: planners/variational.md
      - Replay: planners/replay.md
      - NLP from a start: planners/nlp.md
      - Pareto front: planners/pareto.md
  - How-to guides:
      - how-to/index.md
      - Your own URDF and tool frame: how-to/urdf-tool-frame.md
      - A torch axis task: how-to/torch-axis.md
      - Waypoint files: how-to/waypoints.md
      - Obstacles: how-to/obstacles.md
      - Electrical energy: how-to/electrical-energy.md
      - A Dask cluster: how-to/dask-cluster.md
      - Export to ROS 2: how-to/ros2-export.md
      - Export for a controller: export.md
      - Free timing along the path: timing.md
      - Replay a plan in MuJoCo: simulate.md
      - Audit a recorded program: improve.md
      - Space manipulators (free-floating base): space.md
      - Add a cost: how-to/add-cost.md
      - Add a constraint: how-to/add-constraint.md
      - Extend ikopt (task space, planner, local method, checkers): extending.md
  - Examples: gallery/index.md   # the gallery hook lists every examples/*.py page under it
  - Reference:
      - reference/index.md
      - Python API:
          - reference/api/index.md
          - Robots and actuators: reference/api/robots.md
          - Tasks and paths: reference/api/tasks.md
          - Costs and constraints: reference/api/costs-constraints.md
          - Obstacles: reference/api/scene.md
          - Problem: reference/api/problem.md
          - Planners and results: reference/api/planners.md
          - Files and errors: reference/api/files-errors.md
      - Command line: reference/cli.md
      - YAML files: reference/yaml.md
      - Output folders and your files: output-safety.md
      - Bad input: bad-input.md
      - Mutation testing (contributors): mutation-testing.md
  - Thesis reproduction: reproduction.md
  - Benchmarks: benchmarks.md
  - Errata: errata.md
