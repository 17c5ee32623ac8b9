"""Sphinx configuration of the stylekit docs site.

Build it with ``python -m sphinx -W --keep-going -n -b html docs docs/_build/html`` (after
``pip install -e ".[docs]"``); tests/test_docs_site.py runs the same build and checks every
internal link.  Sphinx + MyST: the pages stay Markdown that reads well on GitHub too, and
autodoc reads the docstrings the library already has (reST roles such as :func:).
"""
import stylekit

project = "stylekit"
author = "the stylekit developers"
copyright = "2026, the stylekit developers"
release = version = stylekit.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
]
source_suffix = {".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "styles", "Thumbs.db", ".DS_Store"]

# Every warning fails the build (-W): a broken cross-reference (-n), a missing page, a
# docstring that does not parse.
nitpicky = True
# Other libraries' names (no intersphinx: the build runs offline); ours must resolve.
nitpick_ignore_regex = [
    (r"py:.*", r"(numpy|np|pathlib|os|typing|collections\.abc|trimesh|shapely|svgwrite|"
               r"concurrent\.futures|dask|distributed|pluggy|vpype|vpype_cli)\..*"),
    (r"py:class", r"(optional|callable|iterable|sequence|mapping|ndarray|array_like)"),
]

myst_enable_extensions = ["colon_fence", "deflist"]
# "#some-heading" links and {ref} targets for every heading down to ###.
myst_heading_anchors = 3

autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True, "undoc-members": False}

html_theme = "furo"
html_title = f"stylekit {release}"
html_static_path = []
html_show_sourcelink = False


def _resolve_by_name(app, env, node, contnode):
    """A docstring's short reference (``:func:`interpolate``` inside another module) goes to
    the one documented object of that name; a name documented nowhere, or twice, still
    warns (and fails the build)."""
    if node.get("refdomain") != "py":
        return None
    from sphinx.util.nodes import make_refnode
    short = node["reftarget"].lstrip("~.").rsplit(".", 1)[-1]
    domain = env.get_domain("py")
    types = domain.objtypes_for_role(node["reftype"]) or ()
    hits = [(name, obj) for name, obj in domain.objects.items()
            if name.rsplit(".", 1)[-1] == short and not obj.aliased and obj.objtype in types]
    if len(hits) != 1:
        return None
    name, obj = hits[0]
    return make_refnode(app.builder, node["refdoc"], obj.docname, obj.node_id, contnode, name)


def setup(app):
    app.connect("missing-reference", _resolve_by_name)
