"""Pages and pictures: the offline meshcat window, the standalone HTML page, the legends.

* :class:`RecordingWindow`: a meshcat window without a server; it keeps the latest
  command per scene path, like meshcat's server does, and writes them into a page.
* :func:`scene_html`: a self-contained page with meshcat's viewer JavaScript embedded
  and the recorded commands, so it opens offline (``#t=SECONDS`` pauses the animation).
* :func:`legend_png` (a texture placed in the 3-D scene) and :func:`legend_html` (an HTML
  overlay) draw the colour bar of a :class:`~compliant_hand.viz.colors.GainScale`.
"""

from __future__ import annotations

import base64
import io
import json
from collections.abc import Sequence
from pathlib import Path

import meshcat
import numpy as np
import umsgpack

from compliant_hand.viz.colors import GainScale, colormap


class RecordingWindow:
    """A meshcat window without a server: keeps the scene like meshcat's server does.

    It stores the latest ``set_object`` / ``set_transform`` / ``set_property`` per path
    and the last ``set_animation``, and writes them into a self-contained HTML page
    (:meth:`get_scene`) with meshcat's JavaScript embedded, so it opens offline.
    """

    web_url = None
    server_proc = None

    def __init__(self):
        self.commands: dict[tuple, bytes] = {}
        self.animation: bytes | None = None
        self.html_extra = ""

    def send(self, command) -> None:  # noqa: D102
        data = command.lower()
        kind, path = data["type"], data.get("path", "")
        packed = umsgpack.packb(data)
        if kind == "set_object":
            for key in [k for k in self.commands if k[1] == path and k[0] == "set_property"]:
                del self.commands[key]
            self.commands.pop(("set_object", path, ""), None)
            self.commands[("set_object", path, "")] = packed
        elif kind == "set_transform":
            self.commands.pop(("set_transform", path, ""), None)
            self.commands[("set_transform", path, "")] = packed
        elif kind == "set_property":
            key = ("set_property", path, data["property"])
            self.commands.pop(key, None)
            self.commands[key] = packed
        elif kind == "set_animation":
            self.animation = packed
        elif kind == "delete":
            for key in [k for k in self.commands if k[1] == path or k[1].startswith(path + "/")]:
                del self.commands[key]

    def get_scene(self) -> str:
        """The recorded scene as a self-contained HTML page (see :func:`scene_html`)."""
        blobs = list(self.commands.values()) + ([self.animation] if self.animation else [])
        return scene_html(blobs, extra=self.html_extra)

    def close(self) -> None:  # noqa: D102
        pass


def _viewer_js() -> str:
    path = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    return path.read_text(encoding="utf-8")


def scene_html(blobs: list[bytes], *, extra: str = "", title: str = "compliant_hand") -> str:
    """A standalone page: meshcat's viewer JS, the msgpack'd commands, an optional overlay.

    The commands are decoded and applied synchronously on load. If the page's URL has
    ``#t=SECONDS`` (or ``?t=``), the animation is paused at that time (used to take
    screenshots of given frames); otherwise it plays once.
    """
    cmds = json.dumps([base64.b64encode(b).decode("ascii") for b in blobs])
    return f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{title}</title>
<style>body {{margin: 0; font-family: sans-serif; background: linear-gradient(#fafafa, #b4bccb);}}
#meshcat-pane {{width: 100vw; height: 100vh; overflow: hidden;}}</style>
</head><body>
<div id="meshcat-pane"></div>
<script>{_viewer_js()}</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var COMMANDS = {cmds};
function b64bytes(s) {{ var bin = atob(s); var a = new Uint8Array(bin.length);
  for (var i = 0; i < bin.length; i++) a[i] = bin.charCodeAt(i); return a; }}
COMMANDS.forEach(function (c) {{ viewer.handle_command_bytearray(b64bytes(c)); }});
var pin = /[#&?]t=([0-9.eE+-]+)/.exec(location.hash + location.search);
if (pin && viewer.animator.actions.length) {{
  var an = viewer.animator, tp = parseFloat(pin[1]);
  an.play(); an.pause(); an.seek(tp); an.display_progress(tp);
}}
</script>
{extra}
</body></html>
"""


def legend_png(scale: GainScale, width: int = 480, height: int = 120) -> bytes | None:
    """A PNG colour bar of ``scale`` with its title and tick labels, ``width`` x ``height`` pixels.

    None without matplotlib.
    """
    try:
        import matplotlib

        matplotlib.use("Agg")
        from matplotlib.figure import Figure
    except ImportError:  # pragma: no cover - matplotlib is part of the viz extra
        return None
    fig = Figure(figsize=(width / 100, height / 100), dpi=100)
    ax = fig.add_axes((0.05, 0.45, 0.9, 0.3))
    x = np.linspace(0, 1, 256)
    ax.imshow(colormap(x, scale.cmap)[None], aspect="auto", extent=(0, 1, 0, 1))
    ticks = scale.ticks(3)
    ax.set_xticks(scale.normalise(ticks))
    ax.set_xticklabels([f"{t:.3g}" for t in ticks])
    ax.set_yticks([])
    ax.set_title(scale.label(), fontsize=10)
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


def legend_html(scale: GainScale, extra_lines: Sequence[str] = ()) -> str:
    """An HTML overlay: colour bar of ``scale`` (CSS gradient), ticks, title; bottom-left.

    ``extra_lines`` are shown under the bar, then a clock with the animation time [s].
    """
    stops = ", ".join(
        f"rgb({int(r * 255)},{int(g * 255)},{int(b * 255)}) {100 * k / 16:.1f}%"
        for k, (r, g, b) in enumerate(colormap(np.linspace(0, 1, 17), scale.cmap))
    )
    ticks = scale.ticks(3)
    labels = "".join(
        f'<span style="position:absolute;left:{100 * x:.1f}%;transform:translateX(-50%)">{t:.3g}</span>'
        for t, x in zip(ticks, scale.normalise(ticks), strict=True)
    )
    lines = "".join(f"<div>{s}</div>" for s in extra_lines)
    return f"""<div id="legend" style="position:absolute;left:16px;bottom:16px;width:300px;
padding:8px 14px 22px;
background:rgba(255,255,255,0.85);border-radius:6px;font-size:13px;color:#222">
<div style="margin-bottom:4px"><b>{scale.label()}</b></div>
<div style="height:16px;background:linear-gradient(to right, {stops})"></div>
<div style="position:relative;height:14px;margin-top:2px">{labels}</div>{lines}
<div id="clock" style="margin-top:6px"></div></div>
<script>setInterval(function () {{ var a = viewer.animator; if (a.actions.length)
  document.getElementById("clock").textContent = "t = " + a.actions[0].time.toFixed(2) + " s";
}}, 100);</script>"""
