# The reference site: docs/*.md, the API reference generated from the docstrings (mkdocstrings),
# and README.md as the home page (tools/mkdocs_hooks.py). tools/test.sh builds it with --strict.
site_name: slim-fg
site_description: Semantic Linking Maps for active object search, in Python
docs_dir: docs
theme:
  name: readthedocs
  navigation_depth: 2
exclude_docs: |
  results/
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Walkthrough - your own home: walkthrough_own_home.md
  - Design notes:
      - Knowledge base: knowledge_base.md
      - Relations: relations.md
      - Loopy BP engine: bp_engine.md
      - Exact inference: exact_inference.md
      - World model: world.md
      - Belief: belief.md
      - Planner: planner.md
      - Search: search.md
      - Benchmark: benchmark.md
      - Results: results.md
      - Search service: service.md
  # "API reference" is appended by tools/mkdocs_hooks.py: one page per subpackage
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            extensions:
              - tools/griffe_sphinx_roles.py:SphinxRoles
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true
            show_if_no_docstring: true
hooks:
  - tools/mkdocs_hooks.py
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - admonition
