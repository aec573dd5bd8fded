# The documentation site: the prose pages of docs/ plus an API reference generated
# from the numpydoc docstrings. Build: `.venv/bin/mkdocs build --strict` (output in
# site/, open site/index.html); tests/test_docs_site.py builds it the same way.
site_name: granstress
site_description: >-
  Statics of rigid-grain packings: supported stresses, constitutive laws and stress
  transmission of periodic granular arrays
docs_dir: docs
site_dir: site
# The griffe extension below lives beside the API pages; it is not a page.
exclude_docs: |
  *.py
  __pycache__/

# Any warning fails the build: a link to a missing page or heading, a page missing
# from the nav, an API identifier that does not exist, a docstring that does not
# match its signature.
strict: true

# Pages link to theory.html rather than theory/, so site/index.html can be opened
# straight from disk (file://) without a web server.
use_directory_urls: false

theme:
  name: readthedocs
  # The built-in highlighter is loaded from a CDN; the site has to work offline.
  highlightjs: false
  navigation_depth: 3

validation:
  nav:
    # A page in docs/ that the nav below does not list is a page nobody can reach.
    omitted_files: warn
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

nav:
  - Home: index.md
  - Theory and conventions: theory.md
  - Worked examples: examples.md
  - A tour in Python: tour.md
  - Command line: cli.md
  - File format and JSON output: format.md
  - Measured forces and Bloch rigidity: forces.md
  - The contract: contract.md
  - Stress transmission: transmission.md
  - Ensembles of disordered arrays: ensembles.md
  - Real packings: packings.md
  - Jammed packings: jamming.md
  - Compliant grains and elasticity: elastic.md
  - Paper vs engine: paper-vs-engine.md
  - Benchmarks: benchmarks.md
  - Testing: testing.md
  # One page per layer, in import order. Each renders its subpackage with every
  # submodule, so renaming a module inside a layer needs no change here.
  - API reference:
      - api/index.md
      - core: api/core.md
      - model: api/model.md
      - periodic: api/periodic.md
      - transmission: api/transmission.md
      - ensembles: api/ensembles.md
      - plot: api/plot.md
      - report: api/report.md
      - cli: api/cli.md

markdown_extensions:
  - toc:
      permalink: true
  - admonition
  - tables
  - fenced_code

watch:
  - src

plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            extensions:
              # Sphinx roles (:class:`...`) become checked autorefs links; see the file.
              - docs/api/sphinx_roles.py:SphinxRoles:
                  # Broken roles in these layers do not fail the build (yet): they are
                  # being restructured now. Remove an entry once its layer is clean.
                  lenient:
                    - granstress.transmission
                    - granstress.report
                    - granstress.plot
            docstring_style: numpy
            show_submodules: true
            show_root_heading: true
            show_root_full_path: true
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            heading_level: 2
            members_order: source
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: true
            show_source: false
            filters: ["!^_"]
