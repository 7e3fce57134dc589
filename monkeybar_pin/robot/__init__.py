"""Robot stage: URDF -> validated planar brachiator -> symbolic dynamics.

``urdf`` parses and checks the file, ``identify`` finds the grip, the hands and the
plane of motion, ``model`` builds the numeric Pinocchio model (:class:`Robot`),
``editing`` changes link parameters through yourdfpy, ``rerooting`` derives the
robot rooted at its other hand, ``bridge`` runs the compiled Pinocchio-on-CasADi
generator and ``dynamics`` turns its output into named CasADi functions.
"""
