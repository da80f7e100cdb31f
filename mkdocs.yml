site_name: seamless-sim
site_description: MuJoCo digital twin of the Seamless social robot, its Gymnasium guessing game and mood perception
docs_dir: docs
site_dir: site
theme:
  name: readthedocs
nav:
  - Home: index.md
  - Guides:
      - Architecture: architecture.md
      - Design decisions: design.md
      - Safe files: safe_files.md
  - The robot:
      - The robot model: robot.md
      - Servos: servo.md
      - Inverse kinematics: ik.md
      - Gestures: gestures.md
  - Perception:
      - Body perception: perception.md
      - Body sources, trackers: body_sources_trackers.md
      - Body sources, BVH: body_sources_bvh.md
      - Live perception and the view: live_and_view.md
      - Mood models: mood.md
      - Body mood on real motion: body_mood_real.md
      - Synthetic person: synthetic_person.md
  - The game and learning:
      - The guessing game: guessing_game.md
      - Training agents: training.md
      - Distributed runs and RL: distributed.md
  - API reference:
      - envs: api/envs.md
      - perception: api/perception.md
      - seamless_sim: api/seamless_sim.md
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
            show_submodules: false
            members_order: source
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true
            docstring_options:
              warn_missing_types: false
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
hooks:
  - tools/mkdocs_hooks.py
