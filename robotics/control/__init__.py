"""Controllers that turn an observation into wheel speeds (rad/s).

* :mod:`robotics.control.steering`: the steering-wheel model (motor-neuron spike counts →
  wheel speeds);
* :mod:`robotics.control.rstdp`: the R-STDP spiking controller on spikesim;
* :mod:`robotics.control.dqn`: the DQN baseline's agents on stable-baselines3 (the thesis's
  ε schedule, and the original code's Double-DQN variant);
* :mod:`robotics.control.scripted`: a geometric controller that reads the true lane state
  (a reference and a test driver).
"""
