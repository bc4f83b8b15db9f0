"""The layout of an arm's exported arrays (:class:`fxtrbf.robot.rigid_body.BodyArrays`).

One row per joint, base first; the compiled algorithms of :mod:`fxtrbf.robot.rigid_body` (spatial)
and :mod:`fxtrbf.robot.planar` (parallel axes) read the same rows by these column numbers.
"""

#: Joint kinds (column :data:`KIND` of ``links``).
REVOLUTE, PRISMATIC = 0, 1
#: The algorithms an arm's dynamics take (column :data:`CHAIN` of ``links``, the same on every
#: row): the spatial ones, or the planar ones when every joint is revolute about an axis
#: along the first joint's, the same direction, from one root (an antiparallel axis takes the
#: spatial ones; :func:`fxtrbf.robot.rigid_body.body_arrays` decides).
SPATIAL, PLANAR = 0, 1
#: Columns of ``links``: the parent joint (-1 for the base), the kind, the chain.
PARENT, KIND, CHAIN = 0, 1, 2
LINK_COLUMNS = 3
#: Columns of ``table``: the placement at q = 0 (rotation row-major, origin [m]), the body's
#: mass [kg], first moment [kg m], inertia about the frame's origin [kg m^2] (row-major) and
#: the joint's armature [kg m^2], all in the frame with the joint's axis on z.
PLACEMENT_ROTATION, PLACEMENT_ORIGIN, MASS, FIRST_MOMENT, INERTIA, ARMATURE = 0, 9, 12, 13, 16, 25
TABLE_COLUMNS = 26
