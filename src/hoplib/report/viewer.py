"""Interactive 3-D viewer of hop trajectories on the Eros shape: one self-contained HTML file.

The page holds the plotly.js library inline (no network at view time), the shape model as a mesh, the
trajectories as lines coloured by the exact signed clearance (m) or by the fuel used so far (kg), the
named sites, and thrust vectors on demand.  A control bar above the plot selects the mission and seed
shown and toggles the thrust vectors; hovering a node shows t (h), clearance (m) and mass (kg).

Inputs are body-fixed: lengths km, times s, mass kg, thrust kN (= kg km/s^2), as stored by
``hoplib.steps.trajectory.write_trajectory``.  The page reports what it shows in ``document.body.dataset``
(``hoplibReady``; ``hoplibShown``: the number of trajectories drawn; ``hoplibThrustShown``: of
thrust-vector sets) for headless checks.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["COLOR_BY", "viewer_figure", "write_viewer", "write_viewer_files", "show_hop"]

COLOR_BY = ("clearance", "fuel")
_THRUST_ARROW_KM = 1.5  # drawn length of a full-thrust vector, km


def _mesh_trace(shape: Any) -> Any:
    import plotly.graph_objects as go

    v, f = np.asarray(shape.vertices, np.float32), np.asarray(shape.faces, np.int32)
    return go.Mesh3d(
        x=v[:, 0], y=v[:, 1], z=v[:, 2], i=f[:, 0], j=f[:, 1], k=f[:, 2], name="433 Eros",
        color="rgb(190,182,170)", opacity=1.0, flatshading=True, hoverinfo="skip", showlegend=False,
        lighting={"ambient": 0.45, "diffuse": 0.8, "specular": 0.05, "roughness": 0.9,
                  "facenormalsepsilon": 0.0, "vertexnormalsepsilon": 0.0},
        lightposition={"x": 1e5, "y": 5e4, "z": 1e5},
    )


def _sites_trace(sites_km: Mapping[str, Sequence[float]]) -> Any:
    import plotly.graph_objects as go

    names = list(sites_km)
    p = np.array([sites_km[n] for n in names], float).reshape(-1, 3)
    return go.Scatter3d(
        x=p[:, 0], y=p[:, 1], z=p[:, 2], mode="markers+text", text=names, textposition="top center",
        marker={"size": 5, "color": "black", "symbol": "diamond"}, name="sites", showlegend=False,
        hovertemplate="%{text}: (%{x:.3f}, %{y:.3f}, %{z:.3f}) km<extra></extra>",
    )


def _colour_values(tr: Any, color_by: str) -> np.ndarray:
    """Clearance in m, or the fuel used since departure in kg, per node."""
    if color_by == "clearance":
        return np.asarray(tr.clearance, float) * 1e3
    return float(tr.m[0]) - np.asarray(tr.m, float)


def _trajectory_traces(tr: Any, color_by: str, visible: bool, thrust_stride: int, t_max_kN: float) -> list:
    """The line of one trajectory (hover: t h, clearance m, mass kg) and its thrust vectors (hidden)."""
    import plotly.graph_objects as go

    mission, seed = tr.mission_id or "hop", tr.seed
    label = f"{mission} seed {seed}"
    r = np.asarray(tr.r, float)
    custom = np.column_stack([(tr.t - tr.t[0]) / 3600.0, np.asarray(tr.clearance) * 1e3, tr.m])
    line = go.Scatter3d(
        x=r[:, 0].astype(np.float32), y=r[:, 1].astype(np.float32), z=r[:, 2].astype(np.float32),
        mode="lines", name=label, visible=visible, showlegend=False,
        line={"width": 5, "color": _colour_values(tr, color_by).astype(np.float32), "coloraxis": "coloraxis"},
        customdata=custom.astype(np.float32),
        hovertemplate=(f"{label} (fuel {tr.fuel_kg:.3f} kg)<br>t %{{customdata[0]:.3f}} h<br>"
                       "clearance %{customdata[1]:.1f} m<br>mass %{customdata[2]:.3f} kg<extra></extra>"),
        meta={"kind": "traj", "mission": mission, "seed": seed},
    )
    T = np.nan_to_num(np.asarray(tr.T, float))
    idx = np.arange(0, len(r), max(1, int(thrust_stride)))
    seg = np.full((len(idx) * 3, 3), np.nan)
    seg[0::3] = r[idx]
    seg[1::3] = r[idx] + T[idx] * (_THRUST_ARROW_KM / t_max_kN)
    thrust = go.Scatter3d(
        x=seg[:, 0], y=seg[:, 1], z=seg[:, 2], mode="lines", name=f"{label} thrust", visible=False,
        showlegend=False, line={"width": 3, "color": "crimson"}, hoverinfo="skip", connectgaps=False,
        meta={"kind": "thrust", "mission": mission, "seed": seed},
    )
    return [line, thrust]


def viewer_figure(shape: Any, trajectories: Sequence[Any],
                  sites_km: Mapping[str, Sequence[float]] | None = None, color_by: str = "clearance",
                  initial_seed: int | None = None, title: str = "") -> tuple[Any, dict]:
    """(plotly Figure, control spec): the shape (km), ``trajectories`` (:class:`hoplib.studies.Trajectory`,
    drawn ordered by mission then seed), the ``sites_km`` markers.  Lines are coloured by ``color_by``
    ('clearance': m, 'fuel': kg used so far); only seed ``initial_seed`` (default: the lowest seed) is
    visible at first.  The spec {missions, seeds, seed} feeds the page's mission / seed selectors."""
    import plotly.graph_objects as go

    if color_by not in COLOR_BY:
        raise ValueError(f"color_by must be one of {COLOR_BY}, got {color_by!r}")
    if not trajectories:
        raise ValueError("viewer_figure: no trajectories to show")
    trs = sorted(trajectories, key=lambda t: (t.mission_id, t.seed))
    seeds = sorted({t.seed for t in trs})
    s0 = seeds[0] if initial_seed is None or initial_seed not in seeds else initial_seed
    tmax = max(float(np.nanmax(np.linalg.norm(np.nan_to_num(t.T), axis=1))) for t in trs) or 1.0
    data = [_mesh_trace(shape)] + ([_sites_trace(sites_km)] if sites_km else [])
    for tr in trs:
        data += _trajectory_traces(tr, color_by, tr.seed == s0, 5, tmax)
    vals = np.concatenate([_colour_values(t, color_by) for t in trs])
    if color_by == "clearance":  # near-surface detail matters: saturate at 500 m
        cax = {"cmin": 0.0, "cmax": float(min(500.0, max(1.0, np.nanmax(vals)))), "colorscale": "Turbo_r",
               "colorbar": {"title": {"text": "clearance (m)"}}}
    else:
        cax = {"cmin": 0.0, "cmax": float(max(np.nanmax(vals), 1e-6)), "colorscale": "Viridis",
               "colorbar": {"title": {"text": "fuel used (kg)"}}}
    axis = {"showbackground": False, "gridcolor": "rgb(220,220,220)"}
    fig = go.Figure(data=data)
    fig.update_layout(
        title={"text": title or "Hop trajectories on 433 Eros (body-fixed frame, km)"},
        coloraxis=cax, margin={"l": 0, "r": 0, "t": 40, "b": 0}, paper_bgcolor="white",
        scene={"aspectmode": "data", "xaxis": {**axis, "title": {"text": "x (km)"}},
               "yaxis": {**axis, "title": {"text": "y (km)"}}, "zaxis": {**axis, "title": {"text": "z (km)"}},
               "camera": {"eye": {"x": 0.0, "y": -1.6, "z": 1.1}}},
    )
    return fig, {"missions": sorted({t.mission_id or "hop" for t in trs}), "seeds": seeds, "seed": s0}


_CONTROLS_JS = """
(function () {
  var gd = document.getElementById('{plot_id}');
  var spec = __SPEC__;
  var bar = document.createElement('div');
  bar.id = 'hoplib-controls';
  bar.style.cssText = 'font: 14px sans-serif; padding: 6px 10px; display: flex; gap: 14px; ' +
    'align-items: center;';
  function select(label, id, values, current) {
    var wrap = document.createElement('label');
    wrap.textContent = label + ' ';
    var s = document.createElement('select');
    s.id = id;
    ['all'].concat(values).forEach(function (v) {
      var o = document.createElement('option');
      o.value = String(v);
      o.textContent = String(v);
      if (String(v) === String(current)) { o.selected = true; }
      s.appendChild(o);
    });
    wrap.appendChild(s);
    bar.appendChild(wrap);
    return s;
  }
  var ms = select('mission', 'hoplib-mission', spec.missions, 'all');
  var ss = select('seed', 'hoplib-seed', spec.seeds, spec.seed);
  var tl = document.createElement('label');
  var tc = document.createElement('input');
  tc.type = 'checkbox';
  tc.id = 'hoplib-thrust';
  tl.appendChild(tc);
  tl.appendChild(document.createTextNode(' thrust vectors'));
  bar.appendChild(tl);
  var status = document.createElement('span');
  status.id = 'hoplib-status';
  bar.appendChild(status);
  gd.parentNode.insertBefore(bar, gd);
  function apply() {
    var vis = [], idx = [], shown = 0, vectors = 0;
    document.body.dataset.hoplibReady = '0';
    gd.data.forEach(function (tr, i) {
      var m = tr.meta;
      if (!m || !m.kind) { return; }
      var on = (ms.value === 'all' || m.mission === ms.value) &&
               (ss.value === 'all' || String(m.seed) === ss.value);
      if (m.kind === 'traj' && on) { shown += 1; }
      if (m.kind === 'thrust' && on && tc.checked) { vectors += 1; }
      vis.push(on && (m.kind === 'traj' || tc.checked));
      idx.push(i);
    });
    return Plotly.restyle(gd, {visible: vis}, idx).then(function () {
      status.textContent = shown + ' trajectories shown';
      document.body.dataset.hoplibShown = String(shown);
      document.body.dataset.hoplibThrustShown = String(vectors);
      document.body.dataset.hoplibReady = '1';
    });
  }
  [ms, ss, tc].forEach(function (el) { el.addEventListener('change', apply); });
  apply();
})();
"""


def _atomic_write_text(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.chmod(tmp, 0o644)  # mkstemp creates 0600; a result is readable like the others
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_viewer(path: str | os.PathLike, shape: Any, trajectories: Sequence[Any],
                 sites_km: Mapping[str, Sequence[float]] | None = None, color_by: str = "clearance",
                 initial_seed: int | None = None, title: str = "") -> Path:
    """Write the self-contained viewer HTML (plotly.js inlined) of ``trajectories`` on ``shape``
    (km; see :func:`viewer_figure`) atomically to ``path``.  Returns the path."""
    import plotly.io as pio

    fig, spec = viewer_figure(shape, trajectories, sites_km, color_by, initial_seed, title)
    html = pio.to_html(fig, include_plotlyjs=True, full_html=True, default_height="88vh",
                       post_script=_CONTROLS_JS.replace("__SPEC__", json.dumps(spec)),
                       config={"displaylogo": False, "responsive": True})
    out = Path(path)
    _atomic_write_text(out, html)
    return out


def write_viewer_files(selected_files: Sequence[str | os.PathLike], shape_path: str | os.PathLike,
                       sites_km: Mapping[str, Sequence[float]], out_html: str | os.PathLike,
                       color_by: str = "clearance", initial_seed: int = 0) -> Path:
    """Workflow step: the catalog viewer of the selected trajectory files (``hoplib.studies`` tables)
    on the shape model file, with the named sites (km)."""
    from hoplib.models.body import load_shape
    from hoplib.studies import read_trajectory

    trs = [read_trajectory(f) for f in selected_files]
    title = f"Hop catalog on 433 Eros: {len({t.mission_id for t in trs})} missions, " \
            f"{len({t.seed for t in trs})} seed(s) (body-fixed frame, km)"
    return write_viewer(out_html, load_shape(shape_path), trs, sites_km, color_by, initial_seed, title)


def _hop_png(path: Path, shape: Any, tr: Any) -> None:
    """Static view of one hop: the trajectory on the mesh coloured by clearance, and its clearance,
    mass and thrust magnitude against time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    v, f = shape.vertices, shape.faces
    fig = plt.figure(figsize=(11, 5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.plot_trisurf(v[:, 0], v[:, 1], v[:, 2], triangles=f, color="0.75", alpha=0.3, linewidth=0.0)
    clr = np.asarray(tr.clearance) * 1e3
    sc = ax.scatter(tr.r[:, 0], tr.r[:, 1], tr.r[:, 2], c=clr, cmap="turbo_r", s=4, vmin=0,
                    vmax=max(1.0, min(500.0, float(np.nanmax(clr)))), depthshade=False)
    fig.colorbar(sc, ax=ax, shrink=0.6, pad=0.12, label="clearance (m)")
    ax.set_box_aspect(np.ptp(v, axis=0))
    ax.set_xlabel("x (km)")
    ax.set_ylabel("y (km)")
    ax.set_zlabel("z (km)")
    th = (tr.t - tr.t[0]) / 3600.0
    axs = [fig.add_subplot(3, 2, k) for k in (2, 4, 6)]
    axs[0].plot(th, clr)
    axs[0].set_ylabel("clearance (m)")
    axs[1].plot(th, tr.m)
    axs[1].set_ylabel("mass (kg)")
    axs[2].plot(th, np.linalg.norm(np.nan_to_num(tr.T), axis=1) * 1e3)
    axs[2].set_ylabel("|T| (N)")
    axs[2].set_xlabel("t (h)")
    name = tr.mission_id or "hop"
    fig.suptitle(f"{name} seed {tr.seed}: t_f {tr.tf_s / 3600:.2f} h, fuel {tr.fuel_kg:.3f} kg")
    fig.tight_layout()
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=".png")
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=120)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        Path(tmp).unlink(missing_ok=True)


def show_hop(traj_path: str | os.PathLike, out_path: str | os.PathLike, shape: Any,
             sites_km: Mapping[str, Sequence[float]] | None = None) -> Path:
    """View of one hop written by ``hoplib hop``: ``out_path`` ending in .html (interactive viewer) or
    .png (static figure).  ``shape`` is the mesh the hop was planned on (km).  Returns the output path."""
    from hoplib.studies import read_trajectory

    out = Path(out_path)
    kind = out.suffix.lower()
    if kind not in (".html", ".png"):
        raise ValueError(f"output {str(out)!r} must end in .html or .png")
    tr = read_trajectory(traj_path)
    if kind == ".html":
        return write_viewer(out, shape, [tr], sites_km,
                            title=f"{Path(traj_path).name}: {tr.mission_id or 'hop'} seed {tr.seed}, "
                                  f"fuel {tr.fuel_kg:.3f} kg (km)")
    out.parent.mkdir(parents=True, exist_ok=True)
    _hop_png(out, shape, tr)
    return out
