"""The architecture's rules, checked on the source: imports flow down the pipeline, files and
functions stay small, the paper's ranges and the field names have one home each."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).parents[1] / "src" / "regrasp"
# The pipeline, in order: a stage may import itself and the stages before it. ``data`` (the
# dataset's format: schema, shard writer and reader, splits) sits below ``collect``, which
# writes that format.
STAGES = (
    "sim",
    "hw",
    "data",
    "collect",
    "model",
    "train",
    "plan",
    "policy",
    "evaluate",
    "pipeline",
    "cli",
)
# Declarative tables may run longer than a function should.
DECLARATIVE = {("sim/scene.py", "build_mjcf")}  # the MJCF template
MAX_FILE_LINES, MAX_FUNCTION_LINES = 400, 60
# The same numbers with other meanings than the regrasp ranges.
OTHER_MEANINGS = {
    ("evaluate/analyses.py", 0.02),  # a probability margin of the force-sweep figure
    ("plan/search.py", 0.02),  # CEM's smallest spread, a fraction of each range
    ("sim/catalog/sets.py", 0.02),  # the test objects' sizes (m)
    ("sim/world.py", 0.02),  # an object's rest speed (rad/s); 2 cm under the table
}


def _modules():
    for path in sorted(SRC.rglob("*.py")):
        yield path, ast.parse(path.read_text(), str(path))


def _stage(module: str) -> int | None:
    """Index of the stage a dotted module name (``regrasp.X...``) belongs to; None for the
    package's root modules (fields, errors, fileio), which every stage may use."""
    parts = module.split(".")
    if parts[0] != "regrasp" or len(parts) < 2 or parts[1] not in STAGES:
        return None
    return STAGES.index(parts[1])


def _imports(tree: ast.AST) -> list[str]:
    out = []
    for node in ast.walk(tree):  # function-level imports count too
        if isinstance(node, ast.Import):
            out += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.append(node.module)
            out += [f"{node.module}.{a.name}" for a in node.names if node.module == "regrasp"]
    return [m for m in out if m.split(".")[0] == "regrasp"]


def test_imports_flow_down_the_pipeline():
    against = []
    for path, tree in _modules():
        rel = path.relative_to(SRC)
        own = STAGES.index(rel.parts[0]) if rel.parts[0] in STAGES else -1
        for module in _imports(tree):
            stage = _stage(module)
            if stage is not None and stage > own:
                against.append(f"{rel} imports {module}")
    assert not against, "\n".join(against)


def test_the_check_sees_an_import_against_the_flow():
    tree = ast.parse("def f():\n    from regrasp.policy.build import build_policy\n")
    assert [_stage(m) for m in _imports(tree)] == [STAGES.index("policy")]
    assert _stage("regrasp.fields") is None
    assert _stage("regrasp.collect.protocol") == STAGES.index("collect")


def test_files_and_functions_are_small():
    too_long = []
    for path, tree in _modules():
        rel = str(path.relative_to(SRC))
        lines = len(path.read_text().splitlines())
        if lines > MAX_FILE_LINES:
            too_long.append(f"{rel}: {lines} lines")
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                n = node.end_lineno - node.lineno + 1
                if n > MAX_FUNCTION_LINES and (rel, node.name) not in DECLARATIVE:
                    too_long.append(f"{rel}: {node.name}() {n} lines")
    assert not too_long, "\n".join(too_long)


def _string_constants(tree: ast.AST) -> list[str]:
    return [
        n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)
    ]


def _distinctive_field_names() -> list[str]:
    """The field names no other word of the code could be (those with an underscore:
    tactile_left, label_sim, trial_id, ...); "rgb" or "seed" may mean other things."""
    from regrasp import fields

    names = {v for v in vars(fields).values() if isinstance(v, str)}
    names |= {v for d in (fields.TACTILE, fields.TACTILE_BACKGROUND) for v in d.values()}
    return sorted(n for n in names if "_" in n)


@pytest.mark.parametrize("name", _distinctive_field_names())
def test_field_names_are_spelled_only_in_fields(name):
    spelled = [
        str(p.relative_to(SRC))
        for p, tree in _modules()
        if name in _string_constants(tree) and p.name != "fields.py"
    ]
    assert spelled == [], f"{name!r} spelled outside regrasp/fields.py: {spelled}"


def test_the_papers_ranges_have_one_home():
    """+-2 cm, +-17 degrees and 4-25 N are written once, in sim/config.py, and everything
    else derives them (ActionRanges.from_config)."""
    from regrasp.sim.config import ActionRanges, SimConfig

    r = ActionRanges.from_config(SimConfig())
    assert (r.max_translation_m, r.max_rotation_deg, r.force_range_n) == (0.02, 17.0, (4.0, 25.0))
    found = []
    for path, tree in _modules():
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Constant)
                and type(node.value) is float
                and node.value in (0.02, 17.0, 25.0)
            ):
                found.append((str(path.relative_to(SRC)), node.value))
    assert sorted(set(found) - OTHER_MEANINGS) == [
        ("sim/config.py", 0.02),
        ("sim/config.py", 17.0),
        ("sim/config.py", 25.0),
    ], found
    assert found.count(("sim/config.py", 0.02)) == 1


# The grasp protocol's numbers (sim/config.py: LIFT_THRESHOLD, MAX_REGRASPS, CYLINDER_FORCE_N,
# LIFT_HEIGHT_M, HOLD_S), and the places the same numbers mean something else.
PROTOCOL_FIELDS = (
    "threshold",
    "max_regrasps",
    "force_n",
    "close_force_n",
    "lift_height_m",
    "hold_s",
)
PROTOCOL_OTHER_MEANINGS = {
    ("train/setup.py", 0.9),  # SGD's momentum
    ("sim/catalog/sets.py", 0.9),  # the test objects' friction
    ("cli/record_cmd.py", 10.0),  # frames per second
    ("evaluate/record.py", 10.0),  # frames per second
    ("evaluate/min_force.py", 10.0),  # the paper's minimum-force result (N)
    ("hw/config.py", 10.0),  # the gripper's TCP timeout (s)
    ("hw/wsg50.py", 10.0),  # the gripper's TCP timeout (s)
    ("plan/bench.py", 10.0),  # the benchmark state's grasp force
    ("sim/compliance.py", 10.0),  # the force at which a contact is linearised
    ("sim/depth_sensor.py", 10.0),  # the specular lobe's width (degrees)
    ("sim/objects.py", 10.0),  # the largest mass an object file may give (kg)
}


def test_the_protocols_numbers_have_one_home():
    """0.9 (lift threshold) and 10.0 (the cylinder's force) are written once, in
    sim/config.py; no default of a threshold, regrasp limit, force, lift height or hold time
    is a bare number anywhere: each reads the constant."""
    from regrasp.sim import config

    assert (config.LIFT_THRESHOLD, config.MAX_REGRASPS, config.CYLINDER_FORCE_N) == (0.9, 10, 10.0)
    found, literal_defaults = [], []
    for path, tree in _modules():
        rel = str(path.relative_to(SRC))
        for node in ast.walk(tree):
            if isinstance(node, ast.Constant) and type(node.value) is float:
                if node.value in (0.9, 10.0):
                    found.append((rel, node.value))
            for name, value in _defaults(node):
                if name in PROTOCOL_FIELDS and isinstance(value, ast.Constant):
                    if not isinstance(value.value, bool) and value.value is not None:
                        literal_defaults.append(f"{rel}:{value.lineno} {name} = {value.value}")
    assert sorted(set(found) - PROTOCOL_OTHER_MEANINGS) == [
        ("sim/config.py", 0.9),
        ("sim/config.py", 10.0),
    ], found
    assert found.count(("sim/config.py", 0.9)) == found.count(("sim/config.py", 10.0)) == 1
    assert literal_defaults == []


def _defaults(node: ast.AST):
    """(name, default expression) of a function's parameters and a class's annotated fields."""
    if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
        args = node.args
        positional = args.posonlyargs + args.args
        yield from zip(
            [a.arg for a in positional[len(positional) - len(args.defaults) :]],
            args.defaults,
            strict=True,
        )
        yield from (
            (a.arg, d)
            for a, d in zip(args.kwonlyargs, args.kw_defaults, strict=True)
            if d is not None
        )
    elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name) and node.value:
        yield node.target.id, node.value


def test_the_protocol_check_sees_a_literal_default():
    tree = ast.parse("def f(threshold: float = 0.9, *, max_regrasps=10):\n    pass\n")
    func = tree.body[0]
    assert [(n, v.value) for n, v in _defaults(func)] == [("threshold", 0.9), ("max_regrasps", 10)]
