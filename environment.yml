# conda env create -f environment.yml && conda activate teachmover
# (The same environment as `make lab` builds with pip; conda-forge for the
# scientific stack, pip for what conda-forge lacks and for tmlib itself.)
name: teachmover
channels:
  - conda-forge
dependencies:
  - python=3.11
  - numpy
  - sympy
  - matplotlib
  - pyserial
  - scikit-fuzzy
  - networkx
  - scipy
  - ipywidgets
  - jupyterlab
  - pip
  - pip:
      - meshcat
      - -e .[dev]
