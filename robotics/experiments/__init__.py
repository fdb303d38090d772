"""Experiments of the lane-keeping study: configs, train and test commands, run folders,
figures and tables (``python -m robotics --help``).

* :mod:`robotics.experiments.config`: :class:`~robotics.experiments.config.RSTDPConfig`, the
  presets of the thesis's runs, TOML;
* :mod:`robotics.experiments.dqn_config`: :class:`~robotics.experiments.dqn_config.DQNConfig`
  and the DQN presets (thesis, original);
* :mod:`robotics.experiments.run_folder`: what every run folder shares (paths, checksummed
  checkpoints, milestones, test laps, the table's train + test job);
* :mod:`robotics.experiments.rstdp_run` and :mod:`robotics.experiments.dqn_run`: training
  with checkpoints and resume, test laps, metrics;
* :mod:`robotics.experiments.figures`: the figures of a run folder;
* :mod:`robotics.experiments.table`: Table 5.1 over seeds;
* :mod:`robotics.experiments.compare`: R-STDP against DQN over seeds;
* :mod:`robotics.experiments.calibrate`: the event-count calibration of the presets.
"""
