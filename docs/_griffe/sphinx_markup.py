"""Griffe extension: render the docstrings' reST inline markup as Markdown.

The package's numpydoc docstrings use Sphinx roles (``:class:`Scenario```,
``:func:`.kernels.adhesion_step```) and reST literal blocks (``text::`` then an
indented block). mkdocstrings renders docstrings as Markdown, where both would
show up verbatim. This extension rewrites, for the site only (the source keeps
its reST):

- ``:role:`~a.b.name``` / ``:role:`.name``` / ``:role:`name``` -> ``name`` in code;
- a paragraph ending in ``::`` -> ``:``, its indented block staying a code block.

Loaded by mkdocs.yml (``extensions: [docs/_griffe/sphinx_markup.py]``).
"""
import re

from griffe import Extension

ROLE = re.compile(r":(?:py:)?(?:mod|class|func|meth|data|attr|exc|obj|const):`~?\.?([^`]+)`")
LITERAL = re.compile(r"(\S)::[ \t]*$", re.M)
BARE_LITERAL = re.compile(r"^[ \t]*::[ \t]*$", re.M)


def to_markdown(text):
    """Docstring text with Sphinx roles as code spans and ``::`` literal markers as ``:``."""
    text = ROLE.sub(lambda m: f"`{m.group(1)}`", text)
    text = BARE_LITERAL.sub("", text)
    return LITERAL.sub(r"\1:", text)


class SphinxMarkup(Extension):
    """Rewrite every docstring once it is loaded."""

    def on_object(self, *, obj, loader, **kwargs):
        if obj.docstring is not None:
            obj.docstring.value = to_markdown(obj.docstring.value)
