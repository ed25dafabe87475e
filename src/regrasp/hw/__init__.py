"""Real hardware behind the simulator's interface: the WSG-50 gripper (``wsg50``), GelSight
and RGB-D cameras (``cameras``), an arm adapter and the ``Robot`` that gives the learned
policy the observation dict and the regrasp commands the simulated ``World`` gives
(``robot``), configured from one YAML file (``config``). docs/real_robot.md."""
