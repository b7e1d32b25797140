# The documentation site: `mkdocs build --strict` (a test builds it, every warning an error), then open
# site/index.html; the pages are docs/*.md, the API reference comes from the docstrings (mkdocstrings).
site_name: irb-drake
site_description: Singularity-robust damped least-squares inverse kinematics (Chiaverini, Siciliano, Egeland 1994) in Drake
docs_dir: docs
site_dir: site
use_directory_urls: false
theme:
  name: mkdocs
nav:
  - Home: index.md
  - The method: method.md
  - Results: results.md
  - In your own diagram: drop_in.md
  - Any robot: any_robot.md
  - Schemes compared: comparison.md
  - A study: study.md
  - On a cluster: cluster.md
  - The command line: cli.md
  - API reference: api.md
  - Benchmarks: benchmarks.md
  - Robustness: robustness.md
  - Study at scale: study_scale.md
  - The reconstruction: reconstruction_fit.md
  - Architecture: architecture.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            docstring_style: sphinx
            show_source: false
            members_order: source
            show_root_heading: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
