"""help() for the result classes' fields.

The fields of Estimate, PushResult, BatchFit and the detection results are documented
where they are declared, by `#:` comments above them (the form Sphinx reads). help()
and IDEs show a class's docstring only, so @documented appends an "Attributes" section
made from those comments, once, at import: the comments stay the one place the fields
are described.
"""
from __future__ import annotations

import dataclasses
import inspect
import re
import textwrap
from typing import Dict, List, Tuple, TypeVar

T = TypeVar("T", bound=type)

_FIELD = re.compile(r"(\w+)\s*:\s*(.+?)\s*(?:=.*)?$")


def _comments(source: str) -> Dict[str, Tuple[str, str]]:
    """name -> (annotation, its `#:` comment) of the annotated names of a class body."""
    out: Dict[str, Tuple[str, str]] = {}
    comment: List[str] = []
    for line in textwrap.dedent(source).splitlines()[1:]:
        if not line.startswith("    ") or line.startswith("     "):
            comment = []  # not a statement of the class body itself
            continue
        text = line.strip()
        if text.startswith("#:"):
            comment.append(text[2:].strip())
            continue
        m = _FIELD.fullmatch(text)
        if m and m.group(1) not in out:
            out[m.group(1)] = (m.group(2), " ".join(comment))
        comment = []
    return out


def documented(cls: T) -> T:
    """cls (a dataclass or a NamedTuple), its docstring followed by its fields and their
    `#:` comments."""
    names = [f.name for f in dataclasses.fields(cls)] if dataclasses.is_dataclass(cls) \
        else list(getattr(cls, "_fields", ()))
    try:
        comments = _comments(inspect.getsource(cls))
    except (OSError, TypeError):  # no source (a frozen build): the docstring as it is
        return cls
    doc = [inspect.cleandoc(cls.__doc__ or ""), "", "Attributes", "----------"]
    for name in names:
        annotation, comment = comments.get(name, ("", ""))
        doc.append(f"{name} : {annotation}" if annotation else name)
        if comment:
            doc.extend(textwrap.wrap(comment, 84, initial_indent="    ",
                                     subsequent_indent="    "))
    cls.__doc__ = "\n".join(doc) + "\n"
    return cls
