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
      - The guessing game: guessing_game.md
      - Training agents: training.md
      - Design decisions: design.md
      - The robot model: robot.md
      - Servos: servo.md
      - Inverse kinematics: ik.md
      - Gestures: gestures.md
      - Body perception: perception.md
      - Mood models: mood.md
      - Synthetic person: synthetic_person.md
      - Distributed runs and RL: distributed.md
      - Body sources, BVH: body_sources_bvh.md
      - Body sources, trackers: body_sources_trackers.md
      - Body mood on real data: body_mood_real.md
      - Live perception and the view: live_and_view.md
      - Safe files: safe_files.md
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
