# The docs site: `mkdocs build --strict` (the tests build it, so a broken link or anchor fails).
site_name: drill_env
site_description: Drill-string stick-slip as a reinforcement-learning workbench
repo_url: https://github.com/drill-env/drill_env
docs_dir: docs
strict: true
exclude_docs: |
  gen_reference.py
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    scheme: default
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: null
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
nav:
  - Home: index.md
  - Tutorials:
      - Your first environment: tutorials/first_env.md
      - Your first training: tutorials/first_training.md
      - Calibrating your own rig record: tutorials/calibrate_a_record.md
  - How-to guides:
      - Train, evaluate and compare agents: agents.md
      - Calibrate and validate a rig: calibration.md
      - Fit the rig run free: free_run.md
      - Draw a stability map: stability_map.md
  - Reference:
      - Environments and their keywords: environments.md
      - "Command line: the simulator": reference/cli.md
      - "Command line: the agents": reference/cli_agents.md
      - Python API: reference/api.md
  - Explanation:
      - The model and the simulator: model.md
      - Continuation: continuation.md
      - The wave tier: wave.md
      - How the code is divided: layers.md
      - Benchmarks and their method: benchmarks.md
  - Results:
      - Results at a glance: results.md
      - The field string's benchmark: agents_benchmark.md
      - "The benchmark: surface sensors, recurrent and off-policy learners": agents_surface.md
      - Control on the calibrated rig: rig.md
      - Control on the free-running rig: rig_free_run_control.md
      - Control on the wave tier: wave_control.md
      - The rig fitted on the 36 s record: calibration_results.md
      - The rig with friction with memory: calibration_memory.md
      - The rig fitted on 16 s: calibration_16s.md
      - The free-running rig's structures: free_run_results.md
      - "The free-running rig: toward the stall": free_run_stall.md
      - "The free-running rig: a power-law memory": free_run_power.md
      - Training benchmarks: benchmarks_training.md
      - Tier benchmarks: benchmarks_tiers.md
  - Changelog: changelog.md
