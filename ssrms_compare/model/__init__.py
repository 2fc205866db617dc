"""The arm model: what the SSRMS-type arm and any other robot are, independent of a method.

``dh`` (Table 1 and the URDF generator), ``robot`` (the Pinocchio model with its coal
geometry), ``poses`` (the paper's pose format and the errors of eqs. 53-54), ``collision``
(sphere obstacles and clearances), ``paper`` (theta_ini and x_ini of Section V) and
``analytic`` (the closed-form questions other parts may ask of the SSRMS geometry: all-branch
solutions, nearest configuration, reachability).
"""
