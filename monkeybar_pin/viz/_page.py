"""The self-contained MeshCat page: the scene recorded in process, its commands in order.

:class:`SceneRecorder` keeps a scene as meshcat's server does and writes the same page;
:func:`in_order` rewrites either page so its commands are handled one after another;
:data:`SEEK_JS` freezes a page at ``#t=<seconds>``.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import meshcat

from monkeybar_pin.errors import InvalidParameter

SEEK_JS = """
<script>
(function () {
  var m = /[#?&]t=([0-9.eE+-]+)/.exec(window.location.hash + window.location.search);
  if (!m) { return; }
  var t = parseFloat(m[1]);
  var timer = setInterval(function () {
    if (typeof viewer === "undefined" || viewer.animator.actions.length === 0) { return; }
    clearInterval(timer);
    viewer.animator.pause();
    viewer.animator.seek(t);
    viewer.animator.display_progress(t);
    viewer.render();  // draw the sought frame now, not at the next animation frame
    document.title = "MeshCat t=" + t;
  }, 20);
})();
</script>
"""


# MeshCat's page handles each command in its own asynchronous fetch of a data URL, so the
# commands may be handled out of order, and an animation handled before the objects it moves
# leaves the robot frozen. The page is rewritten to decode and handle them in order.
_FETCH = re.compile(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]*)"\)'
                    r'\s*\.then\(res => res\.arrayBuffer\(\)\)'
                    r'\s*\.then\(buffer => viewer\.handle_command_bytearray'
                    r'\(new Uint8Array\(buffer\)\)\);')
_IN_ORDER_JS = """
[{blobs}
].forEach(function (b64) {{
    var raw = atob(b64), bytes = new Uint8Array(raw.length);
    for (var i = 0; i < raw.length; i++) {{ bytes[i] = raw.charCodeAt(i); }}
    viewer.handle_command_bytearray(bytes);
}});
"""


def _ordered(blobs: list[str]) -> str:
    """Script that handles the base64 command ``blobs`` one after another."""
    return _IN_ORDER_JS.format(blobs="".join(f'\n"{b}",' for b in blobs))


def in_order(html: str) -> str:
    """``html`` with its MeshCat commands handled one after another, in the page's order."""
    first = _FETCH.search(html)
    if first is None:  # an empty scene, or a page already in order
        return html
    body = _FETCH.sub("", html)
    return body[:first.start()] + _ordered(_FETCH.findall(html)) + body[first.start():]


_PAGE = """
<!DOCTYPE html>
<html>
    <head> <meta charset=utf-8> <title>MeshCat</title> </head>
    <body>
        <div id="meshcat-pane">
        </div>
        <script>
            {mainminjs}
        </script>
        <script>
            var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
            {commands}
        </script>
         <style>
            body {{margin: 0; }}
            #meshcat-pane {{
                width: 100vw;
                height: 100vh;
                overflow: hidden;
            }}
        </style>
        <script id="embedded-json"></script>
    </body>
</html>
"""


class SceneRecorder:
    """A meshcat window that keeps the scene in this process: no server, no socket.

    It stores each command as meshcat's server does (the same scene tree, the same
    msgpack bytes) and :meth:`get_scene` writes the same self-contained page, its
    commands already in order (:func:`in_order`), so a static page needs no server
    process.
    """

    server_proc = None

    def __init__(self) -> None:
        from meshcat.servers.tree import SceneTree

        self.tree = SceneTree()

    def send(self, command: Any) -> None:
        """Record one drawing command (``SetObject``, ``SetTransform``, ...)."""
        import umsgpack
        from meshcat.servers.tree import SceneTree, find_node

        data = command.lower()
        path = [p for p in str(data["path"]).split("/") if p]
        packed = umsgpack.packb(data)
        kind = data["type"]
        if kind == "delete":
            if not path:
                self.tree = SceneTree()
            else:
                parent = find_node(self.tree, path[:-1])
                parent.pop(path[-1], None)
            return
        node = find_node(self.tree, path)
        if kind == "set_transform":
            node.transform = packed
        elif kind == "set_object":
            node.object, node.properties = packed, []
        elif kind == "set_property":
            node.properties.append(packed)
        elif kind == "set_animation":
            node.animation = packed
        else:
            raise InvalidParameter(f"unknown meshcat command {kind!r}")

    def get_scene(self) -> str:
        """The recorded scene as one self-contained HTML page (meshcat's viewer inlined)."""
        import base64

        from meshcat.servers.tree import walk

        blobs = []
        for node in walk(self.tree):  # the server's order
            parts = [node.object, *node.properties, node.transform, node.animation]
            blobs += [base64.b64encode(b).decode("utf-8") for b in parts if b is not None]
        js = (Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js").read_text()
        return _PAGE.format(mainminjs=js, commands=_ordered(blobs) if blobs else "")
