site_name: couette_dem
site_description: A sheared granular Couette cell in LIGGGHTS, its torque statistics and fiber bundle models, after Dalton et al.
docs_dir: docs
theme:
  name: mkdocs
# docs/hooks.py writes docs/scene_reference.md from the scene's fields before every build, docs/results.md
# and docs/performance.md (from docs/templates/performance.md) from the JSON under docs/data/
hooks:
  - docs/hooks.py
exclude_docs: |
  hooks.py
  gen_scene_reference.py
  gen_results.py
  gen_performance.py
  templates/
  data/**/*.json
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Overview: index.md
  - Scene files: scenes.md
  - Scene reference: scene_reference.md
  - How the cell is modelled: model.md
  - Torque statistics: statistics.md
  - Fiber bundle models: fbm.md
  - Sweeps and studies: studies.md
  - Results: results.md
  - Commands and run folders: runs.md
  - Using it from Python: python.md
  - Performance: performance.md
  - Development: development.md
