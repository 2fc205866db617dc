"""Figures: drawn from arrays, on given axes or new ones, without pyplot, nothing clipped."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.image import imread

from ssrms_compare.model.collision import SphereObstacle
from ssrms_compare.report import figures

T = np.linspace(0.0, 10.0, 101)
RNG = np.random.default_rng(4)
ERR = RNG.normal(0.0, 1e-4, (101, 3))
ROT = np.abs(RNG.normal(0.0, 1e-4, 101))


def _arm_points(robot, q):
    return np.vstack([np.zeros(3), *(f.translation for f in robot.joint_frames(q))])


def _builders(ssrms):
    q = np.array([0.23, 1.57, 0.66, -2.41, 0.18, -1.34, 0.45])
    times = np.linspace(0.0, 10.0, 7)  # 7 snapshots: a two-row legend, as in the report
    arms = [_arm_points(ssrms, q + 0.02 * t) for t in times]
    obstacles = [SphereObstacle((-1.0, 0.5, 1.0), 0.2, "b1")]
    c = np.exp(-0.4 * np.arange(16))[None, :] * RNG.uniform(0.5, 1.0, (30, 1))
    c[:, -1] = 0.0
    methods = ("ik-han", "dls", "qp (daqp)")
    return {
        "configurations": lambda: figures.configurations_figure(
            arms, times, obstacles, target_path_m=np.array([a[-1] for a in arms]), method="ik-han"
        ),
        "eo_joints": lambda: figures.eo_joints_figure(
            T, np.tile([0.0, 0.6, 0.8], (101, 1)), RNG.normal(size=(101, 7))
        ),
        "joints_only": lambda: figures.eo_joints_figure(T, None, RNG.normal(size=(101, 7))),
        "errors_time": lambda: figures.errors_time_figure(T, ERR, ROT, method="dls"),
        "histograms": lambda: figures.error_histograms_figure(ERR, ROT, method="dls"),
        "x2": lambda: figures.x2_active_figure(T, (T > 3) & (T < 6), method="ik-han"),
        "manipulability": lambda: figures.manipulability_tasks_figure(
            T, 1.0 + T, 2.0 + T, 1.0 / (1.0 + T)
        ),
        "convergence": lambda: figures.convergence_figure({"c_fm": c, "c_oa": c**0.5}),
        "distributions": lambda: figures.distributions_figure(
            {m: np.abs(RNG.normal(0, 10.0**-k, 50)) for k, m in enumerate(methods)},
            {m: np.abs(RNG.normal(0, 1e-3, 50)) for m in methods},
            {m: RNG.uniform(0.1, 3.0, 50) for m in methods},
        ),
        "errors_all": lambda: figures.errors_time_all_figure(
            {m: T for m in methods},
            {m: np.abs(ERR[:, 0]) * 10.0**k for k, m in enumerate(methods)},
            {m: ROT for m in methods},
        ),
        "clearance": lambda: figures.clearance_figure(
            {m: T for m in methods}, {m: 0.1 + 0.01 * T for m in methods}, safety_margin_m=0.05
        ),
        "swarm": lambda: figures.swarm_scaling_figure(
            np.repeat([5, 10, 20], 3),
            np.tile([5, 10, 20], 3),
            50.0 + 2.0 * np.repeat([5, 10, 20], 3) * np.tile([5, 10, 20], 3),
            slope=0.9,
            intercept=1.0,
            flops_eq59=np.repeat([5, 10, 20], 3) * np.tile([5, 10, 20], 3) + 6.3,
        ),
        "dof": lambda: figures.dof_scaling_figure(
            {"dls": np.array([7, 14, 28])},
            {"dls": np.array([70.0, 75.0, 80.0])},
            {"dls": (0.1, 4.0)},
            flop_counts={"eq. (61)": (np.array([7, 14, 28]), np.array([1582.0, 7e3, 4e4]))},
        ),
    }


@pytest.fixture(scope="module")
def built(ssrms):
    return {name: build() for name, build in _builders(ssrms).items()}


def _drawn_boxes(fig, renderer):
    """The extent of everything drawn: every axes with its ticks and labels, legends, title."""
    for ax in fig.axes:
        yield ax.get_label() or type(ax).__name__, ax.get_tightbbox(renderer)
    for legend in fig.legends:
        yield "legend", legend.get_window_extent(renderer)
    if fig._suptitle is not None:
        yield "suptitle", fig._suptitle.get_window_extent(renderer)


def test_every_figure_is_a_figure_without_pyplot(built):
    assert all(isinstance(fig, Figure) for fig in built.values())
    pyplot = sys.modules.get("matplotlib.pyplot")
    assert pyplot is None or pyplot.get_fignums() == []


@pytest.mark.parametrize(
    "name",
    [
        "configurations",
        "eo_joints",
        "joints_only",
        "errors_time",
        "histograms",
        "x2",
        "manipulability",
        "convergence",
        "distributions",
        "errors_all",
        "clearance",
        "swarm",
        "dof",
    ],
)
def test_labels_have_units_and_nothing_is_clipped(built, name, tmp_path):
    fig = built[name]
    path = figures.save_figure(fig, tmp_path / f"{name}.png")
    assert path.read_bytes().startswith(b"\x89PNG") and path.stat().st_size > 5_000
    # What is drawn fits: nothing but white background touches the border of the saved PNG
    # (a clipped label leaves ink on the edge), and every axes with its ticks and labels, the
    # legends and the title lie inside the canvas.
    image = imread(path)[:, :, :3]
    border = np.concatenate(
        [
            image[:2].reshape(-1, 3),
            image[-2:].reshape(-1, 3),
            image[:, :2].reshape(-1, 3),
            image[:, -2:].reshape(-1, 3),
        ]
    )
    assert border.min() > 0.97, f"{name}: something is drawn on the edge of the image"
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    bounds = fig.bbox
    for what, box in _drawn_boxes(fig, renderer):
        assert box.x0 >= bounds.x0 - 1 and box.x1 <= bounds.x1 + 1, (name, what, box)
        assert box.y0 >= bounds.y0 - 1 and box.y1 <= bounds.y1 + 1, (name, what, box)
    for ax in fig.axes:
        for label in (ax.xaxis.label.get_text(), ax.yaxis.label.get_text()):
            if label and "colorbar" not in ax.get_label():
                assert "[" in label and "]" in label, (name, label)


@pytest.mark.parametrize("name", ["configurations", "histograms", "x2", "clearance", "dof"])
def test_save_figure_writes_the_bytes_of_savefig(ssrms, name, tmp_path):
    """One draw (save_figure) gives the PNG of savefig's two (layout pass, then output)."""
    build = _builders(ssrms)[name]
    expected = tmp_path / "savefig.png"
    build().savefig(expected, dpi="figure", format="png", metadata={"Software": None})
    path = figures.save_figure(build(), tmp_path / "save_figure.png")
    assert path.read_bytes() == expected.read_bytes()


def test_configurations_draw_one_line_per_arm_and_one_sphere_per_obstacle(ssrms):
    q = np.array([0.23, 1.57, 0.66, -2.41, 0.18, -1.34, 0.45])
    arms = [_arm_points(ssrms, q), _arm_points(ssrms, q + 0.3)]
    obstacles = [
        SphereObstacle((-1.0, 0.5, 1.0), 0.2, "b1"),
        SphereObstacle((-1.2, 0.4, 0.8), 0.1, "b2"),
    ]
    fig = figures.new_figure()
    ax = fig.add_subplot(projection="3d")
    assert figures.plot_configurations(ax, arms, [0.0, 1.0], obstacles) is fig
    thick = [line for line in ax.get_lines() if line.get_linewidth() >= 4]
    assert len(thick) == 2
    for line, points in zip(thick, arms, strict=True):
        xs, ys, zs = line.get_data_3d()
        np.testing.assert_allclose(np.column_stack([xs, ys, zs]), points)
        assert to_rgba(line.get_color())[:3] != to_rgba(figures.OBSTACLE_COLOR)[:3]
    # joints, tools, base; per obstacle its sphere and the dot at its centre
    assert len(ax.collections) - 2 * len(arms) - 1 == 2 * len(obstacles)
    # The sphere is drawn with its radius: every vertex of the surface is at the radius from
    # the centre, and the surface spans centre +- radius from pole to pole.
    surface = [c for c in ax.collections if c.__class__.__name__ == "Poly3DCollection"]
    assert len(surface) == 2
    for mesh, ob in zip(surface, obstacles, strict=True):
        points = np.asarray(mesh._faces, dtype=float).reshape(-1, 3)  # 3D vertices (mpl 3.11)
        radii = np.linalg.norm(points - np.array(ob.center_m), axis=1)
        np.testing.assert_allclose(radii, ob.radius_m, rtol=1e-12)
        assert np.ptp(points[:, 2]) == pytest.approx(2 * ob.radius_m, rel=1e-12)
    # The view keeps equal scales on the three axes (spheres look like spheres).
    spans = [np.ptp(lim) for lim in (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())]
    np.testing.assert_allclose(spans, spans[0])


def test_a_point_obstacle_is_a_dot_with_its_collision_and_safety_spheres(ssrms):
    """Radius 0 (below a pixel): no body sphere; r + xi_0 translucent, r + xi_0 + xi wire."""
    q = np.array([0.23, 1.57, 0.66, -2.41, 0.18, -1.34, 0.45])
    fig = figures.configurations_figure(
        [_arm_points(ssrms, q)],
        [0.0],
        [SphereObstacle((-1.2, 0.13, -1.2), 0.0, "b1")],
        collision_distance_m=0.11325,
        safety_margin_m=0.05,
    )
    ax = fig.axes[0]
    surfaces = [c for c in ax.collections if c.__class__.__name__ == "Poly3DCollection"]
    assert len(surfaces) == 1  # the collision sphere only (no body sphere of radius 0)
    outer = 0.11325 + 0.05  # the view holds the whole safety sphere
    for (low, high), centre in zip(
        (ax.get_xlim(), ax.get_ylim(), ax.get_zlim()), (-1.2, 0.13, -1.2), strict=True
    ):
        assert low <= centre - outer and centre + outer <= high
    wires = [line for line in ax.collections if line.__class__.__name__ == "Line3DCollection"]
    assert wires  # the safety sphere
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "obstacle (radius 0 m)" in labels
    assert any(text.startswith("safety sphere r + xi_0 + xi (xi = 0.05 m)") for text in labels)


def test_figures_draw_on_the_axes_they_are_given():
    fig = figures.new_figure()
    axes = fig.subplots(1, 2)
    assert figures.errors_time_figure(T, ERR, ROT, axes=axes) is fig
    assert len(axes[0].get_lines()) == 3 and len(axes[1].get_lines()) == 1
    np.testing.assert_allclose(axes[0].get_lines()[0].get_ydata(), 1e3 * ERR[:, 0])
    np.testing.assert_allclose(axes[1].get_lines()[0].get_ydata(), np.degrees(ROT))
    with pytest.raises(ValueError, match="expected 2 axes"):
        figures.errors_time_figure(T, ERR, ROT, axes=[axes[0]])


def test_log_panels_floor_exact_zeros_and_say_so():
    fig = figures.distributions_figure(
        {"dls": np.array([0.0, 0.0, 1e-9])},
        {"dls": np.array([0.0, 1e-10, 1e-9])},
        {"dls": np.array([0.1, 0.2, 0.3])},
    )
    position_axes = fig.axes[0]
    assert position_axes.get_yscale() == "log"
    assert "drawn at 1e-12" in position_axes.get_ylabel()
    assert "drawn at" not in fig.axes[2].get_ylabel()


def test_convergence_bands_are_percentiles_of_the_index():
    c = np.linspace(1.0, 0.0, 6)[None, :] * np.linspace(0.5, 1.5, 21)[:, None]
    c[:, 0] = 1.0
    fig = figures.convergence_figure({"all": c}, threshold=None)
    median = fig.axes[0].get_lines()[0].get_ydata()
    np.testing.assert_allclose(median, np.median(c, axis=0))
    # 21 rows sorted by construction: the 5/25/50/75/95th percentiles are rows 1, 5, 10, 15, 19
    np.testing.assert_allclose(median, c[10])
    outer, inner = (band.get_paths()[0].vertices for band in fig.axes[0].collections[:2])
    for vertices, (low, high) in ((outer, (c[1], c[19])), (inner, (c[5], c[15]))):
        for g in range(6):
            ys = vertices[np.isclose(vertices[:, 0], g), 1]
            assert ys.min() == pytest.approx(low[g], abs=1e-12)
            assert ys.max() == pytest.approx(high[g], abs=1e-12)


def test_method_colours_are_stable_and_distinct():
    colours = figures.method_colors(["ik-han", "jpi", "qp", "dls"])
    assert colours == figures.method_colors(["ik-han", "jpi", "qp", "dls"])
    assert len(set(colours.values())) == 4


def test_twenty_methods_get_twenty_colours():
    """A run of every method and peer (14 today) must not reuse a colour within one figure."""
    names = [f"m{i}" for i in range(20)]
    colours = figures.method_colors(names)
    assert len(set(colours.values())) == 20
    assert colours["m0"] == "#1f77b4" and colours["m10"] != colours["m0"]  # tab10 first


def test_each_binary_x2_series_has_a_panel_of_its_own():
    active = ((T > 3) & (T < 6)).astype(float)
    binding = ((T > 4) & (T < 5)).astype(float)
    fig = figures.x2_active_figure(T, active, binding=binding, method="ik-han")
    axes = fig.get_axes()
    assert len(axes) == 2
    for ax, name, values in zip(axes, ("x2_active", "x2_binding"), (active, binding), strict=True):
        assert list(ax.get_yticks()) == [0.0, 1.0] and ax.get_ylim() == (-0.1, 1.1)
        assert ax.get_ylabel() == f"{name} [-]"
        (line,) = ax.get_lines()
        assert np.array_equal(line.get_ydata(), values)
        assert f"{name} = 1 in {int(values.sum())} of {T.size} steps" in ax.get_title()
    assert axes[0].get_shared_x_axes().joined(axes[0], axes[1])
    # without binding: one panel
    assert len(figures.x2_active_figure(T, active).get_axes()) == 1
