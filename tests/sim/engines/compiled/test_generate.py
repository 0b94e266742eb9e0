"""The generator: it writes the committed kernel, `--check` tells an out-of-date one, and the cost it
writes out is `sim.cost`'s own definition."""

from pathlib import Path

import sim.names
from sim import cost
from sim.controllers.registry import REGISTRY
from sim.engines.compiled import _kernel, generate
from sim.engines.compiled.templates.layout import CONTROLLER_CODES, Expr, Terms


def test_generator_reproduces_the_kernel():
    assert generate.render() == Path(_kernel.__file__).read_text()


def test_check_tells_an_out_of_date_kernel(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(generate, "KERNEL_PATH", tmp_path / "_kernel.py")
    assert generate.main(["--check"]) == 1
    assert "out of date" in capsys.readouterr().err
    assert generate.main([]) == 0
    assert (tmp_path / "_kernel.py").read_text() == generate.render()
    assert generate.main(["--check"]) == 0


def test_expressions_keep_the_order_of_evaluation():
    a, b, c, d = Expr("a"), Expr("b"), Expr("c"), Expr("d")
    assert str(a + b + c) == "a + b + c"
    assert str(a + (b + c)) == "a + (b + c)"
    assert str((a + b) + (c + d)) == "(a + b) + (c + d)"
    assert str(a * b + c * d) == "a * b + c * d"
    assert str((a + b) * c) == "(a + b) * c"
    assert str(a * (b * c)) == "a * (b * c)"
    assert str(a - (b - c)) == "a - (b - c)"
    assert str(a - b + c) == "a - b + c"
    assert str((a - b) / c) == "(a - b) / c"
    assert str(a / (b * c)) == "a / (b * c)"
    assert str(a * b / c) == "a * b / c"
    assert str(1.0 - a * 2) == "1.0 - a * 2.0"
    assert str(c * (a - b) / d) == "c * (a - b) / d"
    values = {"a": 0.1, "b": 0.7, "c": 3.3, "d": 1e-3}
    for expression, expected in (
        (a - (b - c), 0.1 - (0.7 - 3.3)),
        ((a - b) / c * d, (0.1 - 0.7) / 3.3 * 1e-3),
        (a / (b / c), 0.1 / (0.7 / 3.3)),
        (2.0 / a - b * (c + d), 2.0 / 0.1 - 0.7 * (3.3 + 1e-3)),
    ):
        assert eval(str(expression), {}, values) == expected


def test_each_controller_code_is_a_branch_of_its_law():
    """One `controller == CODE` branch per controller and form in each block width's sample pass, no
    catch-all; each code's constant and key."""
    text = Path(_kernel.__file__).read_text()
    widths = 2  # `_sample` for full blocks, `_sample_4` for narrow ones
    assert len(CONTROLLER_CODES) == len(_kernel.CONTROLLER_KEYS) == len(sim.names.DEFAULT_BOXES)
    for code, (name, controller, form) in enumerate(CONTROLLER_CODES):
        assert getattr(_kernel, name) == code and _kernel.CONTROLLER_KEYS[code] == (controller, form)
        assert text.count(f"if controller == {name}:") == widths
    for sample in (
        text[text.index("def _sample(") : text.index("def _block(")],
        text[text.index("def _sample_4(") : text.index("def _block_4(")],
    ):
        assert "else:" not in sample.split("if controller ==", 1)[1].split("tau_max =", 1)[0]
    # the gain and state rows are sized from the registry
    assert _kernel.N_GAINS == max(len(d.gains) for d in REGISTRY.values())
    assert _kernel.N_STATES == max(len(d.states) for d in REGISTRY.values())


def test_the_kernel_writes_out_sim_cost(rng):
    """The Eq. 12 term in the kernel is sim.cost.sample_cost called on symbols, and means the same numbers."""
    text = str(cost.sample_cost(Terms("je"), Terms("pe")))
    assert (
        text
        == "("
        + " + ".join(f"je{i} * je{i}" for i in range(6))
        + ") + ("
        + " + ".join(f"pe{i} * pe{i}" for i in range(6))
        + ")"
    )
    assert f" + ({text})" in Path(_kernel.__file__).read_text()
    joint_error, pose_error = rng.normal(0.0, 0.01, (2, 6))
    symbols = {f"je{i}": joint_error[i] for i in range(6)} | {f"pe{i}": pose_error[i] for i in range(6)}
    assert eval(text, {}, symbols) == cost.sample_cost(joint_error[None], pose_error[None])[0]
    assert str(cost.squared_sum(Terms("jd"))) == " + ".join(f"jd{i} * jd{i}" for i in range(6))
