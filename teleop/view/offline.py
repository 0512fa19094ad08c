"""A meshcat window without a server: it keeps the commands a `meshcat.Visualizer` sends, in
order, and `static_html()` packs them with meshcat's viewer into one self-contained page.

meshcat's own `static_html()` asks its zmq server for the scene tree, whose walk puts the
animation (kept at the root) before the objects it animates and replays every command through
an unordered `fetch`; here the commands run in the order they were sent, synchronously, so an
animation can target the meshes themselves (material colours, morph targets).

    vis = meshcat.Visualizer(window=OfflineWindow())
    vis["box"].set_object(meshcat.geometry.Box([0.1, 0.1, 0.1]))
    html = vis.static_html()   # opens in a browser without a server
"""

from __future__ import annotations

import base64
from pathlib import Path

__all__ = ["OfflineWindow", "meshcat_js"]

PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>MeshCat</title></head>
<body>
<div id="meshcat-pane"></div>
<script>
{mainminjs}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {{
  const commands = [
{commands}
  ];
  for (const s of commands) {{
    const b = atob(s), u = new Uint8Array(b.length);
    for (let i = 0; i < b.length; i++) u[i] = b.charCodeAt(i);
    viewer.handle_command_bytearray(u);
  }}
}})();
</script>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
</style>
</body>
</html>
"""


def meshcat_js() -> str:
    """meshcat's packed viewer (three.js included), from the installed meshcat."""
    import meshcat

    return (Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js").read_text()


class OfflineWindow:
    """Stands in for meshcat's ViewerWindow: `send` records, `get_scene` builds the page."""

    def __init__(self) -> None:
        self.commands: list[bytes] = []

    def send(self, command: object) -> None:
        import umsgpack

        self.commands.append(umsgpack.packb(command.lower()))  # type: ignore[attr-defined]

    def get_scene(self) -> str:
        lines = ",\n".join(f'    "{base64.b64encode(c).decode("ascii")}"' for c in self.commands)
        return PAGE.format(mainminjs=meshcat_js(), commands=lines)

    @property
    def web_url(self) -> str:
        return ""

    def close(self) -> None:
        self.commands.clear()
