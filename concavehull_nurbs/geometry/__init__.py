"""Closed NURBS surfaces and their evaluation: numpy and geomdl only, never OCCT.

``bspline`` (basis functions, derivatives, knot insertion), ``bernstein`` (Bernstein arithmetic
on rational Bezier nets), ``bezier`` (Bezier decomposition), ``trim`` (exact trimming regions
and edge curves of B-rep faces), ``surface`` (:class:`ClosedSurface`: validation, orientation,
evaluation, measures), ``closest`` (Newton steps to the closest points on a patch or an edge
curve), ``shapes`` (exact rational primitives and freeform constructors).
"""
