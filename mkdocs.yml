site_name: infantsim
site_description: The Bayesian model of imitation of Shon, Storz, Meltzoff & Rao (2007) as developmental experiments
docs_dir: docs
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Paradigms:
      - Maze world: paradigms/maze_world.md
      - Body babbling: paradigms/body_babbling.md
      - Object lift: paradigms/object_lift.md
      - Facial imitation: paradigms/facial_imitation.md
      - Gaze following: paradigms/gaze_following.md
      - Failed intent: paradigms/failed_intent.md
  - Development: development.md
  - Statistics: statistics.md
  - Codebook: codebook.md
  - Your own study: study.md
  - Real data: real-data.md
  - Learners: learners.md
  - Teaching: teaching.md
  - Scaling out: scaling.md
  - Reliability: reliability.md
  - Speed: speed.md
  - The model as built: model.md
  - Claims: claims.md
  - Python API: api.md
  - Working on infantsim: contributing.md
