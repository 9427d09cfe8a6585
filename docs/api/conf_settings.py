"""Sphinx settings the API reference needs; ``docs/conf.py`` runs this file (plain assignments).

Signatures show names and defaults only (``tool_pose(q, params=AKB86, tool=None)``): each
argument's type, shape and unit is in the docstring's Parameters section, where numpydoc renders
it, so the annotations (``ArrayLike``, ``NDArray[np.float64]``, expanded by autodoc into numpy's
private unions) are not repeated in the signature.
"""

autodoc_typehints = "none"
autodoc_member_order = "bysource"
autodoc_default_options = {
    # a controller's plumbing for the batched engine (which attributes stack per arm), not API
    "exclude-members": "__init__, __new__, transient, per_arm, models, shared, private_models",
}
