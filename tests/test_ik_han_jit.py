"""The compiled code of IK-HAN: the same bits compiled and as plain Python, a complete cache key.

References: the same search run with ``NUMBA_DISABLE_JIT`` in a subprocess and through
``.py_func`` (determinism does not depend on numba), the sources of ``ssrms_compare/ik_han``
(which modules the compiled code is built from).
"""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from ssrms_compare import make_method
from ssrms_compare.ik_han import layout, solver
from ssrms_compare.ik_han._jit import COMPILED_MODULES, source_digest

REPO = Path(__file__).resolve().parents[1]


_SCRIPT = textwrap.dedent(
    """
    import json
    import numpy as np
    import pinocchio as pin
    from ssrms_compare import SphereObstacle, load_ssrms, make_method

    robot = load_ssrms()
    q0 = np.array([0.3, 1.0, -0.5, 1.2, 0.4, -0.8, 0.2])
    obstacles = (SphereObstacle((1.0, 0.5, 1.2), 0.1, "b1"),)
    cases = [
        ("ik-han", {}),
        ("ik-han", {"tasks": ["X1", "X2", "X3", "X4"]}),
        ("ik-han", {"tasks": ["X1", "X2", "X3", "X4"], "obstacle_model": "paper"}),
        ("ik-han-grid", {"tasks": ["X1", "X2", "X3", "X4"]}),
    ]
    out = []
    for name, options in cases:
        method = make_method(name, robot, obstacles=obstacles, **options)
        method.reset(q0)
        target = robot.fk(q0)
        for _ in range(3):
            target = pin.SE3(target.rotation, target.translation + np.array([0.01, -0.005, 0.002]))
            r = method.step(target, 0.1)
            out.append([r.q.tolist(), r.extras["fitness_history"].tolist(), r.extras["fitness"]])
    print(json.dumps(out))
    """
)


def _run_script(tmp_path, disable_jit: bool) -> list:
    script = tmp_path / "ik_han_steps.py"
    script.write_text(_SCRIPT)
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    if disable_jit:
        env["NUMBA_DISABLE_JIT"] = "1"
    done = subprocess.run(
        [sys.executable, str(script)], env=env, capture_output=True, text=True, check=True
    )
    return json.loads(done.stdout)


@pytest.mark.slow
def test_compiled_and_pure_python_give_the_same_bits(tmp_path):
    """The whole search run by numba and run as plain Python (NUMBA_DISABLE_JIT): identical."""
    assert _run_script(tmp_path, False) == _run_script(tmp_path, True)


def test_kernel_py_func_equals_compiled(ssrms):
    method = make_method("ik-han", ssrms)
    q0 = np.array([0.3, 1.0, -0.5, 1.2, 0.4, -0.8, 0.2])
    H = np.ascontiguousarray(ssrms.fk(q0 + 0.05).homogeneous)
    outputs = []
    # solve_pose (Python) around the compiled step, the step's own Python, and solve_pose again
    kernels = (solver._solve_one, solver._solve_one.py_func)
    for function in (*kernels, solver.solve_pose):
        out_q, info, history = np.empty(7), np.empty(layout.INFO_COUNT), np.empty(16)
        if function is solver.solve_pose:
            function(H, q0, layout.MODE_PSO, True, *method._static, method._solve_rand, out_q,
                     info, history)  # fmt: skip
        else:
            function(H, q0, layout.MODE_PSO, True, tuple(method._static), method._solve_rand,
                     out_q, info, history)  # fmt: skip
        outputs.append((out_q, info, history))
    for other in outputs[1:]:
        for a, b in zip(outputs[0], other, strict=True):
            assert np.array_equal(a, b, equal_nan=True)


def test_cache_key_covers_every_compiled_module():
    """Every module with a compiled function, and every ik_han module one imports, is keyed."""
    package = REPO / "ssrms_compare" / "ik_han"
    compiled = {path.name for path in package.glob("*.py") if "\n@jit" in path.read_text()}
    needed = set(compiled)
    for name in compiled:
        for node in ast.walk(ast.parse((package / name).read_text())):
            if isinstance(node, ast.ImportFrom) and node.module == "ssrms_compare.ik_han":
                needed |= {f"{alias.name}.py" for alias in node.names}
            elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith(
                "ssrms_compare.ik_han."
            ):
                needed.add(node.module.rsplit(".", 1)[1] + ".py")
    assert {"closed_form.py", "fitness.py", "layout.py", "search.py", "solver.py"} <= needed
    assert needed <= set(COMPILED_MODULES)
    assert all((package / name).is_file() for name in COMPILED_MODULES)
    stamp = solver._solve_one._cache._cache_file._source_stamp
    assert stamp[1] == source_digest()


def test_ik_locked_imports_with_numba_disabled():
    """Under NUMBA_DISABLE_JIT=1 (the mutation runs of scripts/mutation.py) numba returns the
    plain function, which has no ``.py_func``: ik-locked still imports and runs it."""
    code = (
        "from ssrms_compare.ik_han.search import golden_narrow\n"
        "import ssrms_compare.methods.ik_locked as m\n"
        "print(type(golden_narrow).__name__, m._narrow is golden_narrow)"
    )
    env = {**os.environ, "PYTHONPATH": str(REPO), "NUMBA_DISABLE_JIT": "1"}
    done = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    assert done.stdout.split() == ["function", "True"]
