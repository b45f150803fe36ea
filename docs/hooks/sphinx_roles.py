"""Griffe extension of the findpath site.

* The package's docstrings use Sphinx roles (``:class:`~a.b.C```, ``:mod:`a.b```, ``:func:``,
  ``:meth:``, ``:data:``, ``:attr:``), which Markdown does not know: each becomes inline code of
  the name (the last component for ``~``).
* reST field lists (``:param name: text``) become ``name``: text.
* A paragraph ending in reST's literal-block marker ``::`` ends in one colon (the indented
  block after it is already a code block in Markdown).
* An environment class documents itself with its module's docstring (``__doc__ = __doc__`` in
  the class body), which static analysis does not follow: such a class gets that docstring.
"""

from __future__ import annotations

import re

import griffe

FIELD = re.compile(r":param (\w+):")
LITERAL = re.compile(r"(?<=\S)::$", re.MULTILINE)
ROLE = re.compile(r":(?:py:)?(?:class|mod|func|meth|data|attr|exc|obj|const):`(~?)([^`]+)`")


def _code(match: re.Match) -> str:
    name = match.group(2)
    return f"`{name.rsplit('.', 1)[-1] if match.group(1) else name}`"


class FindpathDocstrings(griffe.Extension):
    def on_class_members(self, *, cls, **kwargs) -> None:
        doc = cls.members.get("__doc__")
        if (cls.docstring is None and doc is not None and str(getattr(doc, "value", "")) == "__doc__"
                and cls.module.docstring is not None):
            cls.docstring = griffe.Docstring(cls.module.docstring.value, parent=cls)

    def on_object(self, *, obj, **kwargs) -> None:
        if obj.docstring is not None:
            text = ROLE.sub(_code, obj.docstring.value)
            obj.docstring.value = FIELD.sub(r"`\1`:", LITERAL.sub(":", text))
