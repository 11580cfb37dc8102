"""The hull pipeline's stages, in order: ``classify`` (containment and intersection graph),
``union`` (Boolean union of intersecting inputs, shells, genus, voids), ``drsp`` (degenerate
ruled surface patches over the handles of genus > 0 components), ``mst`` (the spanning tree of
minimum antipodal lines). ``components`` holds the component model they share and
``sampling`` the surface samplers they probe with.
"""
