"""The robot layer: models of arms and the plants built from them.

:mod:`.model` (``RobotModel``: M, C, G, ABA/RNEA through Pinocchio), :mod:`.description` (what a
loader returns and the checks of a model), :mod:`.loading` (URDF), :mod:`.catalogue` (robots by
name), :mod:`.paper_arm` and :mod:`.closed_form` (the arm of Table 1 and eqs. (10)-(12)),
:mod:`.rigid_body` (Featherstone's algorithms compiled), :mod:`.perturb` (plants that differ from
the model). It imports only the top-level modules (errors, validation, the compile switch).
"""
