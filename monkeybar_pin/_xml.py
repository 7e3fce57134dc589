"""URDF text as written for people: indented, one element per line."""

from __future__ import annotations

import xml.etree.ElementTree as ET


def indented(text: str, space: str = "  ") -> str:
    """``text`` (XML) re-indented, one element per line, with an XML declaration.

    Only whitespace between elements changes; the parsed document is the same.
    """
    root = ET.fromstring(text)
    ET.indent(root, space=space)
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
