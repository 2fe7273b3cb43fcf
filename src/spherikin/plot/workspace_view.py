"""The figure of a workspace file (``spherikin workspace``): polar tilt-and-torsion maps
and a sphere view of the platform axis's directions.

* The **polar map** of a working mode, as Bonev and Gosselin draw it: the tilt theta as the
  radius, the azimuth phi as the angle (a point output: a map of azimuth and elevation),
  shaded by the dexterity 1/kappa (1: isotropic, 0: singular), with contours of the
  condition number kappa, the traced type II (det A = 0) and type I (a leg folded or
  stretched) curves, the self-motion points, the home orientation and the circle of the
  largest singularity-free tilt. Grey: not reachable.
* The **sphere view**: the directions R z' the platform's axis takes over the grid (a point
  output: the point's directions) painted on the unit sphere, in the output frame
  (x', y', z'), coloured by 1/kappa, with the same curves.

The home mode (the file's) gets the large polar map and the sphere view; every other mode
of the file a small polar map below.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from numpy.typing import NDArray

from ..errors import InputError
from ._mpl import new_figure
from .style import TYPE_COLORS

FloatArray = NDArray[np.float64]

#: Contour levels of the condition number.
KAPPA_LEVELS = (1.5, 2.0, 3.0, 5.0, 10.0, 30.0)
#: Those of the small maps.
SMALL_LEVELS = (2.0, 5.0, 20.0)
CMAP = "viridis"
#: Colours of the dexterity scale: steps of 0.05 in 1/kappa. A stepped scale keeps the
#: figure's PNG small (large areas of one colour) and reads as bands of equal dexterity.
CMAP_LEVELS = 20


def _cmap() -> Any:
    from matplotlib import colormaps

    return colormaps[CMAP].resampled(CMAP_LEVELS)
UNREACHED = "#d9d9d9"
CURVE_COLORS = {"II": TYPE_COLORS["II"], "I": TYPE_COLORS["I"]}
POINT_COLOR = TYPE_COLORS["III"]


#: Colours of the PNG's palette (:class:`PaletteCanvas`).
PALETTE = 256


class PaletteCanvas(FigureCanvasAgg):
    """An Agg canvas whose PNG has an adaptive palette of :data:`PALETTE` colours (no
    dithering) instead of RGBA: the workspace figure's many maps would otherwise make a
    PNG of about a megabyte; with the stepped dexterity scale the palette loses nothing
    visible and the file is about a quarter of the size. Other formats are Agg's."""

    def print_png(self, filename_or_obj: Any, *, metadata: dict[str, str] | None = None,
                  pil_kwargs: dict[str, Any] | None = None, **_ignored: Any) -> None:
        import io

        from PIL import Image

        raw = io.BytesIO()
        super().print_png(raw, metadata=metadata, pil_kwargs=pil_kwargs)
        raw.seek(0)
        with Image.open(raw) as img:
            rgb = img.convert("RGB")
        # the palette: the dexterity scale's and the marks' colours exactly, the rest
        # median-cut from the image (antialiased edges and blends)
        fixed = _fixed_colors()
        adaptive = rgb.quantize(PALETTE - len(fixed), method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
        rest = adaptive.getpalette()[: 3 * (PALETTE - len(fixed))]  # type: ignore[index]
        colors = np.array([*fixed, *np.reshape(rest, (-1, 3))], dtype=np.int64)
        pixels = np.asarray(rgb, dtype=np.int64)
        keys = (pixels[..., 0] << 16) | (pixels[..., 1] << 8) | pixels[..., 2]
        unique, where = np.unique(keys, return_inverse=True)
        seen = np.stack([unique >> 16, (unique >> 8) & 255, unique & 255], axis=-1)
        nearest = np.concatenate([np.argmin(((part[:, None, :] - colors[None, :, :]) ** 2).sum(axis=-1), axis=1)
                                  for part in np.array_split(seen, max(1, len(seen) // 2048))])  # exact ones kept
        quantized = Image.fromarray(nearest[where].reshape(keys.shape).astype(np.uint8), mode="P")
        quantized.putpalette([int(v) for v in colors.ravel()])
        info = None
        if metadata:
            from PIL.PngImagePlugin import PngInfo

            info = PngInfo()
            for k, v in metadata.items():
                if v is not None:
                    info.add_text(k, str(v))
        quantized.save(filename_or_obj, format="png", optimize=True, pnginfo=info)


def _fixed_colors() -> list[tuple[int, ...]]:
    """The colours the palette keeps exactly: the dexterity scale's, the marks', white and
    black, the greys of the figure."""
    from matplotlib.colors import to_rgb

    names = ["white", "black", UNREACHED, POINT_COLOR, *CURVE_COLORS.values(), *TYPE_COLORS.values(),
             "#333333", "#555555", "#b0b0b0", "#b8c4d0", "#cccccc", "#f4f4f4"]
    scale = [_cmap()(k / (CMAP_LEVELS - 1))[:3] for k in range(CMAP_LEVELS)]
    out: list[tuple[int, ...]] = []
    for c in [*scale, *(to_rgb(n) for n in names)]:
        rgb = tuple(round(255 * v) for v in c)
        if rgb not in out:
            out.append(rgb)
    return out


def is_workspace(ds: Any) -> bool:
    """Whether a Dataset is a workspace file."""
    return str(getattr(ds, "attrs", {}).get("kind", "")) == "workspace"


class _View:
    """What the panels read from the Dataset."""

    def __init__(self, ds: Any) -> None:
        self.ds = ds
        self.polar = str(ds.attrs.get("output", "orientation")) == "orientation"
        self.radial = "tilt" if self.polar else "elevation"
        self.r = np.asarray(ds[self.radial].values, dtype=float)
        self.az = np.asarray(ds["azimuth"].values, dtype=float)
        self.labels = [str(x) for x in ds["mode_label"].values] if "mode_label" in ds else \
            [str(k) for k in range(ds.sizes["mode"])]
        self.home = int(ds.attrs.get("home_mode", -1))
        n = ds.sizes.get("curve_point", 0)
        self.curve_id = np.asarray(ds["curve_id"].values) if n else np.zeros(0, int)
        self.curve_type = np.asarray(ds["curve_type"].values).astype(str) if n else np.zeros(0, str)
        self.curve_mode = np.asarray(ds["curve_mode"].values) if n else np.zeros(0, int)
        self.curve_r = np.asarray(ds[f"curve_{self.radial}"].values, float) if n else np.zeros(0)
        self.curve_az = np.asarray(ds["curve_azimuth"].values, float) if n else np.zeros(0)
        m = ds.sizes.get("singular_point", 0)
        self.point_r = np.asarray(ds[f"point_{self.radial}"].values, float) if m else np.zeros(0)
        self.point_az = np.asarray(ds["point_azimuth"].values, float) if m else np.zeros(0)
        self.free_name = "largest_free_tilt" if self.polar else "largest_free_radius"
        self.frame = np.array(json.loads(ds.attrs["frame"])) if "frame" in ds.attrs else np.eye(3)

    def dexterity(self, mode: int) -> FloatArray:
        kappa = np.asarray(self.ds["condition_number"].values[:, :, mode], dtype=float)
        reach = np.asarray(self.ds["reachable"].values[:, :, mode], dtype=bool)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = np.where(np.isfinite(kappa) & (kappa > 0), 1.0 / kappa, 0.0)
        return np.where(reach, inv, np.nan)

    def kappa(self, mode: int) -> FloatArray:
        kappa = np.asarray(self.ds["condition_number"].values[:, :, mode], dtype=float)
        return np.where(np.isfinite(kappa), kappa, 1e6)

    def curves(self, mode: int) -> list[tuple[str, FloatArray, FloatArray]]:
        out = []
        for cid in np.unique(self.curve_id):
            sel = self.curve_id == cid
            if int(self.curve_mode[sel][0]) not in (mode, -1):
                continue
            out.append((str(self.curve_type[sel][0]), self.curve_r[sel], self.curve_az[sel]))
        return out

    def number(self, name: str, mode: int) -> float | None:
        if name not in self.ds:
            return None
        x = float(self.ds[name].values[mode])
        return x if math.isfinite(x) else None

    def title(self, mode: int) -> str:
        label = self.labels[mode] + (" (home)" if mode == self.home else "")
        gci, free = self.number("gci", mode), self.number(self.free_name, mode)
        parts = [f"mode {label}"]
        if gci is not None:
            parts.append(f"GCI {gci:.3f}")
        if free is not None:
            bound = f"{self.free_name}_lower_bound"
            at_edge = bound in self.ds and bool(int(self.ds[bound].values[mode]))
            parts.append(f"free {'tilt' if self.polar else 'radius'} {'≥ ' if at_edge else ''}{free:.1f}°")
        return ", ".join(parts)


def _split(r: FloatArray, az: FloatArray, polar: bool) -> list[tuple[FloatArray, FloatArray]]:
    """A polyline cut where it jumps (the azimuth's seam of a rectangular map)."""
    if polar or len(r) < 2:
        return [(r, az)]
    jumps = np.flatnonzero(np.abs(np.diff(az)) > 180.0) + 1
    return [(a, b) for a, b in zip(np.split(r, jumps), np.split(az, jumps))]


def _map_panel(ax: Any, view: _View, mode: int, small: bool) -> Any:
    """One mode's map on `ax` (polar axes for an output link). Returns the shading's mappable."""
    dext = view.dexterity(mode)
    if view.polar:
        ax.set_facecolor(UNREACHED)
        x, y = np.radians(view.az), view.r  # polar axes: angle = azimuth, radius = tilt (degrees)
        mesh = ax.pcolormesh(x, y, dext, cmap=_cmap(), vmin=0.0, vmax=1.0, shading="nearest", rasterized=True,
                             antialiased=False, linewidth=0.0, edgecolors="none")
    else:
        ax.set_facecolor(UNREACHED)
        x, y = view.az, view.r
        mesh = ax.pcolormesh(x, y, dext, cmap=_cmap(), vmin=0.0, vmax=1.0, shading="nearest", rasterized=True,
                             antialiased=False, linewidth=0.0, edgecolors="none")
    kappa = np.where(np.isfinite(dext), view.kappa(mode), np.nan)
    if np.isfinite(kappa).sum() > 4 and len(view.r) > 2 and len(view.az) > 2:
        levels = [lv for lv in (SMALL_LEVELS if small else KAPPA_LEVELS) if np.nanmin(kappa) < lv < np.nanmax(kappa)]
        if levels:
            cs = ax.contour(x, y, kappa, levels=levels, colors="white", linewidths=0.6 if small else 0.8,
                            alpha=0.85)
            if not small:
                ax.clabel(cs, fmt=lambda v: f"κ={v:g}", fontsize=7, inline=True)
    for kind, cr, caz in view.curves(mode):
        for r, az in _split(cr, caz, view.polar):
            px = np.radians(az) if view.polar else az
            ax.plot(px, r, color=CURVE_COLORS.get(kind, "black"), lw=1.2 if small else 1.8)
    if len(view.point_r):
        px = np.radians(view.point_az) if view.polar else view.point_az
        ax.plot(px, view.point_r, ls="", marker="D", ms=4 if small else 6, color=POINT_COLOR, mec="white", mew=0.6)
    free = view.number(view.free_name, mode)
    if view.polar:
        ax.plot([0.0], [0.0], ls="", marker="+", ms=9, color="black", mew=1.5)
        if free is not None and 0 < free < view.r.max():
            t = np.linspace(0, 2 * math.pi, 361)
            ax.plot(t, np.full_like(t, free), color="white", ls="--", lw=1.0)
        ax.set_ylim(0.0, float(view.r.max()))
        ax.set_theta_zero_location("E")
        ax.tick_params(labelsize=6 if small else 8)
        if small:
            ax.set_yticklabels([])
        else:
            ax.set_rlabel_position(22.5)
    else:
        ax.plot([0.0], [0.0], ls="", marker="+", ms=9, color="black", mew=1.5)
        ax.set_xlabel("azimuth (deg)", fontsize=7 if small else 9)
        ax.set_ylabel("elevation (deg)", fontsize=7 if small else 9)
        ax.tick_params(labelsize=6 if small else 8)
        ax.set_xlim(float(view.az.min()), float(view.az.max()))
        ax.set_ylim(float(view.r.min()), float(view.r.max()))
    ax.set_title(view.title(mode), fontsize=8 if small else 10, pad=10 if view.polar else 4)
    return mesh


def _directions(view: _View, r: FloatArray, az: FloatArray) -> FloatArray:
    """The platform axis's direction (or the point's) in the output frame's coordinates."""
    rr, aa = np.radians(r), np.radians(az)
    if view.polar:
        return np.stack([np.sin(rr) * np.cos(aa), np.sin(rr) * np.sin(aa), np.cos(rr)], axis=-1)
    return np.stack([np.cos(rr) * np.cos(aa), np.cos(rr) * np.sin(aa), np.sin(rr)], axis=-1)


def _sphere_panel(ax: Any, view: _View, mode: int) -> None:
    rr, aa = np.meshgrid(view.r, view.az, indexing="ij")
    d = _directions(view, rr, aa)
    dext = view.dexterity(mode)
    if view.polar:
        elev, azim = 28.0, -55.0  # from above the tilt axis z'
    else:  # facing the reachable directions
        seen = d[np.isfinite(dext)]
        mean = seen.mean(axis=0) if len(seen) else np.array([1.0, 0.0, 0.0])
        elev = float(np.clip(np.degrees(np.arctan2(mean[2], np.hypot(mean[0], mean[1]))), -30, 40))
        azim = float(np.degrees(np.arctan2(mean[1], mean[0])))
    ax.view_init(elev=elev, azim=azim)
    eye = np.array([math.cos(math.radians(elev)) * math.cos(math.radians(azim)),
                    math.cos(math.radians(elev)) * math.sin(math.radians(azim)), math.sin(math.radians(elev))])
    ax.computed_zorder = False  # the surface first, then the marks on its visible side
    u = np.linspace(0, 2 * math.pi, 73)
    v = np.linspace(0, math.pi, 37)
    ax.plot_wireframe(np.outer(np.cos(u), np.sin(v)), np.outer(np.sin(u), np.sin(v)),
                      np.outer(np.ones_like(u), np.cos(v)), color="#b8c4d0", lw=0.3, alpha=0.6, zorder=1)
    colors = _cmap()(np.nan_to_num(dext, nan=0.0))
    colors[~np.isfinite(dext)] = (0.85, 0.85, 0.85, 0.35)
    ax.plot_surface(d[..., 0], d[..., 1], d[..., 2], facecolors=colors, rstride=1, cstride=1, linewidth=0,
                    antialiased=False, shade=False, zorder=2)

    def visible(p: FloatArray) -> FloatArray:
        return np.where((p @ eye > 0.0)[:, None], p, np.nan)

    for kind, cr, caz in view.curves(mode):
        p = visible(_directions(view, cr, caz) * 1.005)
        ax.plot(p[:, 0], p[:, 1], p[:, 2], color=CURVE_COLORS.get(kind, "black"), lw=1.8, zorder=5)
    if len(view.point_r):
        p = visible(_directions(view, view.point_r, view.point_az) * 1.01)
        ax.plot(p[:, 0], p[:, 1], p[:, 2], ls="", marker="D", ms=6, color=POINT_COLOR, mec="white", zorder=6)
    home = _directions(view, np.array([0.0]), np.array([0.0]))[0] * 1.01
    if home @ eye > 0:
        ax.plot([home[0]], [home[1]], [home[2]], ls="", marker="+", ms=10, color="black", mew=1.5, zorder=6)
    names = ("x'", "y'", "z'") if view.polar else ("p0", "y''", "z''")
    for k, name in enumerate(names):
        e = np.zeros(3)
        e[k] = 1.35
        ax.plot([0, e[0]], [0, e[1]], [0, e[2]], color="#555555", lw=0.8, zorder=4)
        ax.text(*(e * 1.06), name, fontsize=9, color="#333333", zorder=7)
    ax.set_box_aspect((1, 1, 1))
    lim = 1.2
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_zlim(-lim, lim)
    ax.set_axis_off()
    what = "the platform axis R z'" if view.polar else "the output point"
    ax.set_title(f"directions of {what}, mode {view.labels[mode]}", fontsize=10)


def workspace_figure(ds: Any, measure: str | None = None) -> Any:
    """The figure of a workspace Dataset (see the module's description).

    Raises
    ------
    InputError
        ``argument`` "measure": a workspace figure is shaded by 1/kappa only.
    """
    if measure is not None:
        raise InputError("a workspace figure is shaded by the dexterity 1/condition number; it takes no measure",
                         "measure", value=measure)
    view = _View(ds)
    n_modes = len(view.labels)
    main = view.home if 0 <= view.home < n_modes else 0
    others = [k for k in range(n_modes) if k != main]
    per_row = 4
    rows = math.ceil(len(others) / per_row)
    height = 6.2 + 3.3 * rows + (0.35 if rows else 0.0)
    fig = new_figure((13.0, height))
    PaletteCanvas(fig)  # the figure's canvas from here: its PNG has a palette
    top = 1.0 - 0.45 / height
    main_h = 5.2 / height
    proj = "polar" if view.polar else None
    ax_map = fig.add_axes((0.05, top - main_h, 0.36, main_h - 0.35 / height), projection=proj)
    mesh = _map_panel(ax_map, view, main, small=False)
    ax_sphere = fig.add_axes((0.43, top - main_h - 0.2 / height, 0.36, main_h + 0.1 / height), projection="3d")
    _sphere_panel(ax_sphere, view, main)
    cax = fig.add_axes((0.83, top - main_h + 0.3 / height, 0.018, 2.4 / height))
    cbar = fig.colorbar(mesh, cax=cax)
    cbar.set_label("dexterity 1/κ (1: isotropic, 0: singular)", fontsize=9)
    for k, mode in enumerate(others):
        row, col = divmod(k, per_row)
        y0 = top - main_h - 0.5 / height - (row + 1) * 3.3 / height
        ax = fig.add_axes((0.04 + col * 0.245, y0 + 0.25 / height, 0.19, 2.6 / height), projection=proj)
        _map_panel(ax, view, mode, small=True)
    _legend(fig, view, top)
    name = str(ds.attrs.get("mechanism", ""))
    where = f"torsion σ = {float(ds.attrs.get('torsion', 0.0)):g}°" if view.polar else "point output"
    fig.suptitle(f"orientation workspace of {name} ({where}; radius: tilt θ, angle: azimuth φ)" if view.polar
                 else f"workspace of the output point of {name} (azimuth and elevation from its file position)",
                 fontsize=12, y=1.0 - 0.12 / height)
    return fig


def _legend(fig: Any, view: _View, top: float) -> None:
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color=CURVE_COLORS["II"], lw=1.8, label="type II: det A = 0"),
               Line2D([], [], color=CURVE_COLORS["I"], lw=1.8, label="type I: a leg folded or stretched"),
               Line2D([], [], ls="", marker="D", ms=6, color=POINT_COLOR, mec="white",
                      label="self-motion (a leg's tip axis on its base axis)"),
               Line2D([], [], color="#b0b0b0", lw=0.8, label="contours of κ (white on the maps)"),
               Line2D([], [], ls="", marker="+", ms=9, color="black", mew=1.5, label="home (the file's output)"),
               Line2D([], [], color="#b0b0b0", ls="--", lw=1.0, label="largest singularity-free " +
                      ("tilt" if view.polar else "radius")),
               Line2D([], [], ls="", marker="s", ms=8, color=UNREACHED, label="not reachable")]
    fig.legend(handles=handles, loc="upper right", bbox_to_anchor=(0.995, top - 0.01),
               fontsize=7.5, frameon=True, facecolor="#f4f4f4", edgecolor="#cccccc", title="marks",
               title_fontsize=8)
