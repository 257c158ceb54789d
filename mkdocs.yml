site_name: Air hockey league
site_description: Self-play league for robotic air hockey — MuJoCo, ATACOM, TSAC, Ray, tournaments
repo_name: airhockey-league
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  hooks/
hooks:
  - docs/hooks/build.py

validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    unrecognized_links: warn

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - navigation.indexes
    - toc.follow
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo
      toggle:
        icon: material/brightness-7
        name: Dark mode
    - scheme: slate
      primary: indigo
      toggle:
        icon: material/brightness-4
        name: Light mode

extra_css:
  - stylesheets/extra.css

markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight:
      anchor_linenums: false
  - pymdownx.inlinehilite

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            members_order: source
            filters: ["!^_"]
            heading_level: 2
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true
            show_labels: false

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Concepts:
      - Design: concepts/design.md
      - Architecture: concepts/architecture.md
      - The table: concepts/table.md
      - Options and low levels: concepts/low-levels.md
      - The scripted baseline: concepts/baseline.md
      - TSAC on OCAD: concepts/tsac.md
      - The league: concepts/league.md
      - Tournaments and ratings: concepts/tournament.md
  - How-to guides:
      - Train by self-play: how-to/train-league.md
      - Resume a run: how-to/resume.md
      - Watch a run: how-to/dashboard.md
      - Watch a run in TensorBoard: how-to/tensorboard.md
      - Play and record matches: how-to/play.md
      - Run a tournament: how-to/tournament.md
      - Judge under a perturbed table: how-to/robustness.md
      - "Pick a run's agent: league select": how-to/select.md
      - Reproduce the thesis's experiments: how-to/experiments.md
      - Run on a Ray cluster: how-to/cluster.md
      - Train on one task: how-to/train-single.md
      - Train the CNP-B planner: how-to/cnpb.md
      - RLlib and Stable-Baselines3: how-to/rllib-sb3.md
      - The 2023 challenge's framework: how-to/challenge.md
      - Add an algorithm: how-to/add-algorithm.md
      - Add an opponent-sampling rule: how-to/add-sampling-rule.md
      - Change the table's size: how-to/table-size.md
  - The zoo: zoo.md
  - Reference:
      - Command line: reference/cli.md
      - "API: envs": reference/api/envs.md
      - "API: controllers": reference/api/controllers.md
      - "API: agents": reference/api/agents.md
      - "API: league": reference/api/league.md
  - Benchmarks: benchmarks.md
  - Experiments:
      - experiments/index.md
      - The recipe (--preset fast): experiments/recipe.md
      - Levers beyond the thesis: experiments/levers.md
      - Acting modes: experiments/acting-modes.md
      - "Termination: literal vs code": experiments/termination-form.md
      - "Termination: a state value for V": experiments/termination-value.md
      - CNP-B against ATACOM: experiments/cnpb-vs-atacom.md
      - The baseline's attack: experiments/baseline-attack.md
      - "One motor system: the skills": experiments/skills.md
      - "Improving on the start: prior and guard": experiments/beat-the-teacher.md
      - Robustness to the table: experiments/robustness.md
      - The thesis's experiments:
          - experiments/thesis/index.md
          - HRL against flat SAC: experiments/thesis/hrl-vs-flat.md
          - Fixed and learned beta: experiments/thesis/beta.md
          - Curriculum learning: experiments/thesis/curriculum.md
          - Self-learning: experiments/thesis/self-learning.md
          - Play games: experiments/thesis/play-games.md
          - The low levels: experiments/thesis/low-levels.md
  - Project history: history.md
