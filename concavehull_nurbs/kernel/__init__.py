"""The OCCT kernel: the only modules of the package that import OCP or cadquery.

``occ`` (NURBS -> OCCT solids and their one cache, Booleans, classification, meshing),
``brep`` (:class:`BrepSurface`, a trimmed B-rep input), ``exchange`` (STEP/IGES readers and
writers, OCCT shapes -> closed surfaces, ``from_cadquery``), ``export`` (the hull as OCCT
shapes: compound, STL, cadquery assembly).

Importing this package does not import OCP; its modules do.
"""
