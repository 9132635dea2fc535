# Software of every rule (used with --software-deployment-method conda): the pinned environment of the repo.
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - -r ../../environment.lock
      - -e ../..
