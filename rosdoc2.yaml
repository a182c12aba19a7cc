## rosdoc2 (the ROS 2 package docs): the Sphinx tree is docs/, as `./run docs` builds it.
type: 'rosdoc2 config'
version: 1
---
settings:
  # docs/api.rst documents the package with autodoc; no generated module pages.
  always_run_sphinx_apidoc: false
  python_source: 'tetrabot_ros'
builders:
  - sphinx: {
      name: 'tetrabot_ros',
      sphinx_sourcedir: 'docs/',
      output_dir: ''
    }
