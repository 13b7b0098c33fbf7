"""Generated sections of the docs: the text between a ``<!-- name:begin -->`` and a
``<!-- name:end -->`` marker, rewritten by the experiment scripts beside this file."""

import os
from pathlib import Path


def link(target, page):
    """``target`` (a file or folder) as a relative link from the page ``page``."""
    return Path(os.path.relpath(Path(target).resolve(), Path(page).resolve().parent)).as_posix()


def rewrite(page, begin, end, text):
    """Put ``text`` between the markers ``begin`` and ``end`` of ``page`` (appending the
    markers at its end where it has none)."""
    page = Path(page)
    doc = page.read_text()
    if begin not in doc:
        doc = doc.rstrip("\n") + f"\n\n{begin}\n{end}\n"
    head, rest = doc.split(begin, 1)
    _, tail = rest.split(end, 1)
    page.write_text(f"{head}{begin}\n{text}\n{end}{tail}")
