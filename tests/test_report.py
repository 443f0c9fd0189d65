"""Tables and figures of the report module."""

from forcelab.report.tables import markdown_table, write_table


def test_markdown_table_escapes_pipes_and_formats_floats(tmp_path):
    text = markdown_table(["RMS |f| [N]", "run"], [[1.23456, "a|b"], [2, "c"]])
    lines = text.splitlines()
    assert lines[0] == r"| RMS \|f\| [N] | run |"
    assert lines[2] == r"| 1.235 | a\|b |"
    assert all(line.replace(r"\|", "").count("|") == 3 for line in lines)
    csv_path, md_path = write_table(tmp_path / "t", ["a |x|", "b"], [[1.0, 2]])
    assert csv_path.read_text().splitlines() == ["a |x|,b", "1.0,2"]  # CSV keeps the raw text
    assert md_path.read_text() == markdown_table(["a |x|", "b"], [[1.0, 2]])


def test_one_colour_per_method_in_every_figure():
    """Each registry controller has its own colour; the papers' figure labels get the
    colour of the controller they are; an unknown name keeps one colour from call to call."""
    from forcelab.comparison.registry import CONTROLLERS
    from forcelab.sim.plot import method_colour

    colours = [method_colour(c) for c in CONTROLLERS]
    assert len(set(colours)) == len(colours)
    for label, name in (("Method 1", "hybrid-rbf"), ("Reference [15]", "hybrid-observer"),
                        ("method2-improved", "impedance-fuzzy-improved"), ("sat", "robust-hybrid"),
                        ("parallel", "parallel-force"), ("config-b-hybrid", "hinf-hybrid")):
        assert method_colour(label) == method_colour(name), label
    assert method_colour("my-estimator") == method_colour("My-Estimator ")
    assert method_colour("sign") != method_colour("sat")


def test_the_comparison_overlay_draws_each_controller_in_its_colour(tmp_path, monkeypatch):
    from matplotlib.colors import to_hex

    from forcelab.comparison import compare
    from forcelab.sim import plot

    rows = compare(["wall-slide-2dof"], ["impedance", "parallel-force"], ("model",),
                   duration=0.1)
    drawn = {}
    real = plot.save_figure

    def keep(fig, path, title=None, dpi=110):
        drawn.update({ln.get_label(): to_hex(ln.get_color()) for ln in fig.axes[0].lines})
        return real(fig, path, title, dpi)

    monkeypatch.setattr(plot, "save_figure", keep)
    from forcelab.comparison.run import overlay_figure

    overlay_figure(tmp_path / "o.png", "wall-slide-2dof", rows)
    assert drawn["impedance"] == plot.method_colour("impedance")
    assert drawn["parallel-force"] == plot.method_colour("parallel-force")


def test_draw_bound_marks_both_sides_once_in_the_legend():
    from forcelab.sim.plot import draw_bound, new_figure

    fig, ax = new_figure()
    ax.plot([0, 1], [0, 0.5], label="e")
    draw_bound(ax, 0.56, "paper's bound", symmetric=True)
    ys = sorted(ln.get_ydata()[0] for ln in ax.lines[1:])
    assert ys == [-0.56, 0.56]
    assert ax.get_legend_handles_labels()[1] == ["e", "paper's bound"]
