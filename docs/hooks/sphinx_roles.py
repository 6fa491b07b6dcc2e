"""MkDocs hook: Sphinx roles in the docstrings (``:func:`plan```) read as plain code.

The docstrings are Google style but cross-reference with Sphinx roles, which Python's
``help()`` shows as they are; mkdocstrings renders Markdown, where the role's name would be
left in front of the code (``:func:load_task``). This drops the role, and a leading ``~``
keeps only the last dotted name, as Sphinx does.
"""

from __future__ import annotations

import re

ROLE = re.compile(r":(?:func|class|meth|mod|attr|data|exc|obj|const|py:\w+):(<code>)(~)?([^<]*)")


def _plain(match: re.Match) -> str:
    name = match.group(3)
    return match.group(1) + (name.rsplit(".", 1)[-1] if match.group(2) else name)


def on_page_content(html: str, **kwargs) -> str:
    return ROLE.sub(_plain, html)
