"""IK-HAN, the paper's method: the elbow-orientation closed form and the search on its circle.

Compiled (numba, :mod:`._jit`): ``closed_form`` (joint angles from an elbow orientation,
eqs. 29-38 and the exact branches), ``forward`` (frames and branch of a configuration),
``limits`` (which turn of an angle a joint takes), ``tasks`` (X1-X4), ``fitness`` (eq. 41),
``pso`` (the swarm update of eq. 39), ``search`` (PSO and grid on one branch), ``solver`` (the
step and solve drivers) and ``layout`` (their array layouts). Python API: ``geometry`` (the
closed form for a Robot) and ``analytic`` (nearest configuration, reachability). The
registered methods are :mod:`ssrms_compare.methods.han`.
"""
