"""The package's shape: light imports, no import cycle, imports at module top, one source of
truth for the robot's dimensions and limits, the pivot's screw as the notebooks teach it."""

import ast
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

import reorient
from reorient.geometry.edges import GRIPPER_MAX_OPENING
from reorient.geometry.objects import ObjectSpec, upright_axes
from reorient.geometry.screw import (
    dual_quaternion_from_screw,
    pose_to_dual_quaternion,
    sclerp,
)
from reorient.planning.ik import PandaIK
from reorient.planning.pivot import plan_pivot
from reorient.sim.panda import FINGER_JOINTS, FINGER_OPEN, HOME_Q, arm_joint_limits, panda_spec
from reorient.sim.sampling import lying_pose
from reorient.sim.scene import TABLE_Z

PACKAGE = Path(__file__).resolve().parents[1] / "reorient"
HEAVY = ("mujoco", "ompl", "mink", "rerun", "matplotlib", "ruckig")


def _loaded_after(statement: str) -> list[str]:
    code = f"import sys; {statement}; print(sorted(m for m in {HEAVY!r} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return eval(out.stdout.strip())  # a printed list of names


@pytest.mark.parametrize("statement", ["import reorient", "import reorient.geometry"])
def test_light_imports_load_no_simulator_planner_or_plotting(statement):
    assert _loaded_after(statement) == []


def _modules() -> dict[str, ast.Module]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        rel = path.relative_to(PACKAGE.parent).with_suffix("")
        name = ".".join(rel.parts[:-1] if rel.name == "__init__" else rel.parts)
        out[name] = ast.parse(path.read_text())
    return out


def test_no_module_level_import_cycle():
    modules = _modules()
    graph: dict[str, set[str]] = defaultdict(set)
    for name, tree in modules.items():
        for node in tree.body:  # module level only
            if isinstance(node, ast.ImportFrom) and node.module:
                targets = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                continue
            graph[name] |= {t for t in targets if t in modules and t != name}
    # A package's __init__ importing its own submodules is not a cycle of concepts.
    for name in modules:
        graph[name] = {t for t in graph[name] if not name.startswith(t + ".")}
    state: dict[str, int] = {}

    def visit(n: str, stack: list[str]) -> None:
        state[n] = 1
        for m in graph[n]:
            if state.get(m) == 1:
                pytest.fail("import cycle: " + " -> ".join([*stack[stack.index(m) :], m]))
            if m not in state:
                visit(m, [*stack, m])
        state[n] = 2

    for n in sorted(modules):
        if n not in state:
            visit(n, [n])


def test_imports_are_at_module_top():
    inner = []
    for name, tree in _modules().items():
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                inner += [
                    f"{name}:{sub.lineno}"
                    for sub in ast.walk(node)
                    if isinstance(sub, (ast.Import, ast.ImportFrom))
                ]
    assert inner == []


#: The longest function (signature and docstring included) the package may have [lines].
MAX_FUNCTION_LINES = 80


def test_no_function_in_the_package_is_longer_than_80_lines():
    package = Path(reorient.__file__).parent
    long = [
        f"{path.relative_to(package.parent)}:{node.lineno} {node.name} ({n} lines)"
        for path in sorted(package.rglob("*.py"))
        for node in ast.walk(ast.parse(path.read_text()))
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
        and (n := node.end_lineno - node.lineno + 1) > MAX_FUNCTION_LINES  # type: ignore[operator]
    ]
    assert long == [], "split these: " + "; ".join(long)


def test_finger_opening_and_joint_limits_come_from_the_model():
    model = panda_spec().compile()
    for name in FINGER_JOINTS:
        lo, hi = model.joint(name).range
        assert lo == 0.0 and hi == pytest.approx(FINGER_OPEN)
    assert pytest.approx(GRIPPER_MAX_OPENING) == 2 * FINGER_OPEN
    lower, upper = arm_joint_limits(model)
    np.testing.assert_array_equal(lower, model.jnt_range[:7, 0])
    np.testing.assert_array_equal(upper, model.jnt_range[:7, 1])
    ik = PandaIK()
    np.testing.assert_array_equal(ik.lower, lower)
    np.testing.assert_array_equal(ik.upper, upper)


def test_object_up_axes_are_one_rule():
    R = np.linalg.qr(np.random.default_rng(0).normal(size=(3, 3)))[0]
    R *= np.sign(np.linalg.det(R))
    for spec in (ObjectSpec.cuboid(0.05, 0.06, 0.16), ObjectSpec.cylinder(0.03, 0.12)):
        X = np.eye(4)
        X[:3, :3] = R
        np.testing.assert_allclose(
            spec.upright_axes_W(X), upright_axes(spec.kind, spec.extents, R), atol=1e-12
        )
    cube = upright_axes("cuboid", [0.05, 0.0505, 0.05])  # sides within 5%: any axis is up
    assert len(cube) == 6
    assert len(upright_axes("cuboid", [0.05, 0.06, 0.16])) == 2
    with pytest.raises(ValueError, match="valid kinds"):
        upright_axes("cube", [0.05, 0.05, 0.05])


def test_pivot_screw_is_the_dual_quaternion_screw_of_notebook_01():
    obj = ObjectSpec.cuboid(0.05, 0.06, 0.16)
    plan = plan_pivot(obj, lying_pose(obj, 30, [0.5, 0.1]), 0, PandaIK(), HOME_Q, TABLE_Z)
    screw = plan.screw
    params = screw.screw_parameters
    assert params.d == 0.0 and params.pitch == 0.0
    dq = dual_quaternion_from_screw(params)
    ref = pose_to_dual_quaternion(screw.displacement(1.0))
    assert np.allclose(dq, ref, atol=1e-12) or np.allclose(dq, -ref, atol=1e-12)
    # ScLERP from the identity to that dual quaternion is the partial pivot D(s).
    identity = pose_to_dual_quaternion(np.eye(4))
    for s in (0.25, 0.5, 0.9):
        mid = sclerp(identity, dq, s)
        part = pose_to_dual_quaternion(screw.displacement(s))
        assert np.allclose(mid, part, atol=1e-9) or np.allclose(mid, -part, atol=1e-9)
    q, s_axis, h, theta = screw.pytransform3d_parameters()
    assert h == 0.0 and theta == pytest.approx(screw.theta)
    np.testing.assert_allclose(np.cross(q, s_axis), screw.m, atol=1e-12)


def test_every_subpackage_is_reachable_from_the_top_level():
    """``reorient.<layer>`` works for every layer, perception included, without importing it
    by name first; the list is the package's folders that hold an ``__init__.py``."""
    layers = sorted(p.parent.name for p in PACKAGE.glob("*/__init__.py"))
    code = (
        "import reorient; "
        f"print(all(getattr(reorient, n).__name__ == 'reorient.' + n for n in {layers!r}))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "True"
    assert sorted(reorient.SUBPACKAGES) == layers


#: The modules that say what an object kind is: the registry and the object model.
KIND_REGISTRY = ("geometry/objects.py", "geometry/mesh_object.py")
#: Subsets of the kinds whose membership would be a branch by name (checking a name against all of
#: them, ``ALL_KINDS`` or ``KINDS``, validates input and is allowed).
_KIND_SETS = {"OBJECT_KINDS", "YCB_KINDS", "MESH_KINDS", "PERCEIVED_KINDS"}


def _kind_branches(tree: ast.AST) -> list[int]:
    """Lines of the comparisons that ask for an object kind by name: ``x.kind == ...``, a
    comparison with a registered kind's name (not of a ``shape``: a shape may be called
    ``cylinder`` too), or a membership test in a subset of the kinds."""
    from reorient.geometry.objects import ALL_KINDS

    lines = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Compare):
            continue
        operands = [node.left, *node.comparators]
        shape = any(
            (isinstance(o, ast.Attribute) and o.attr == "shape")
            or (isinstance(o, ast.Name) and o.id == "shape")
            for o in operands
        )
        named = not shape and any(
            isinstance(o, ast.Constant) and o.value in ALL_KINDS for o in operands
        )
        by_attr = any(isinstance(o, ast.Attribute) and o.attr == "kind" for o in operands)
        member = any(
            isinstance(op, (ast.In, ast.NotIn))
            and isinstance(o, (ast.Name, ast.Attribute))
            and (o.id if isinstance(o, ast.Name) else o.attr) in _KIND_SETS
            for op, o in zip(node.ops, node.comparators, strict=True)
        )
        if named or by_attr or member:
            lines.append(node.lineno)
    return lines


def test_no_code_outside_the_registry_branches_on_a_kind_name():
    # What an object is lives in its model (reorient.geometry.objects.KINDS and
    # reorient.geometry.mesh_object.ObjectModel); everything else asks the model (its shape, its
    # estimator, its symmetry), never the kind's name. Figures' styles keyed by name are data,
    # not branches, and are not comparisons.
    found = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE).as_posix()
        if rel in KIND_REGISTRY:
            continue
        lines = _kind_branches(ast.parse(path.read_text()))
        if lines:
            found[rel] = lines
    assert found == {}, f"kind-name branches outside the registry: {found}"


def test_the_kind_branch_check_finds_a_branch():
    code = (
        'if obj.kind == "bottle":\n    pass\nif k in YCB_KINDS:\n    pass\n'
        'if s == "cuboid":\n    pass\nif spec.shape == "cylinder":\n    pass\n'
    )
    assert _kind_branches(ast.parse(code)) == [1, 3, 5]


def test_every_script_imports_names_the_package_has():
    # The scripts are not imported by the tests; a name moved between modules (the episode split
    # moved TIMING_SPANS to reorient.rollout.results) broke scripts/benchmark.py unseen.
    import importlib

    missing = []
    for path in sorted((PACKAGE.parent / "scripts").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("reorient"):
                module = importlib.import_module(node.module)
                missing += [
                    f"{path.name}: {node.module}.{a.name}"
                    for a in node.names
                    if not hasattr(module, a.name)
                    and importlib.util.find_spec(f"{node.module}.{a.name}") is None
                ]
    assert missing == []
