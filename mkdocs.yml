# The documentation site: python3 scripts/quickstart.py docs (mkdocs build --strict into site/).
site_name: cooparm
site_description: MuJoCo testbed for two arms carrying a flexible beam under sliding-mode control
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  font: false            # no web fonts: the site works offline
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - admonition
  - attr_list
  - md_in_html
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            filters: public
            show_submodules: false
            members_order: source
            show_root_heading: false
            show_source: false
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
nav:
  - Home: index.md
  - API reference:
      - controllers: api/controllers.md
      - controllers.laws: api/controllers.laws.md
      - controllers.model: api/controllers.model.md
      - cooparm_mj.plant: api/cooparm_mj.plant.md
      - cooparm_mj.closedloop: api/cooparm_mj.closedloop.md
      - cooparm_mj.suite: api/cooparm_mj.suite.md
      - cooparm_mj.experiments: api/cooparm_mj.experiments.md
