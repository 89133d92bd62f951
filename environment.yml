# Conda equivalent of `pip install -e ".[dev,ray]"`:  conda env create -f environment.yml
name: reorient
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - numpy>=1.26
  - scipy>=1.14
  - mujoco>=3.3
  - pytransform3d>=3.6
  - trimesh>=4.0
  - networkx>=3.0  # trimesh's resting poses (reorient.geometry.stable)
  - rerun-sdk>=0.41
  - matplotlib>=3.8
  - tqdm>=4.66
  - imageio-ffmpeg>=0.5
  - ruckig>=0.12
  - scikit-learn>=1.5  # the learned critic (reorient.planning.critic)
  - threadpoolctl>=3.1
  - pytest>=8
  - nbval>=0.11
  - ruff>=0.6
  - mypy>=1.10
  - jupyterlab>=4
  - ipykernel>=6
  - nbformat>=5
  - rerun-notebook>=0.41  # the notebook viewer widget (reorient.viz.viewer)
  - pip:
      # not on conda-forge (mink, daqp, import-linter) or without Python bindings there (ompl 2)
      - mink>=1.0
      - daqp>=0.6
      - ompl>=2.0
      - import-linter>=2.1
      - frankik>=1.0.1  # the test oracle of reorient.planning.analytic_ik (PyPI wheels only)
      - ray>=2.50  # the Ray backend of evaluate and sweep (--backend ray)
      - -e .
