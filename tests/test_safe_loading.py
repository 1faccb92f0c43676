"""No unsafe loading: safe YAML, scene paths inside the scenario folder, no eval/exec/pickle."""

from __future__ import annotations

import ast
import shutil
from pathlib import Path

import pytest
import yaml

from compliant_hand.exceptions import CompliantHandError
from compliant_hand.scenarios import load_scenario_file
from compliant_hand.scenarios.scenario import ScenarioError

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "compliant_hand"
TASKS = ROOT / "tasks"


def _scenario_copy(tmp_path: Path, text: str | None = None) -> Path:
    (tmp_path / "scenes").mkdir(exist_ok=True)
    shutil.copy(TASKS / "scenes" / "touch_mouse.xml", tmp_path / "scenes" / "touch_mouse.xml")
    path = tmp_path / "scenario.yaml"
    path.write_text((TASKS / "touch_mouse.yaml").read_text() if text is None else text)
    return path


def test_the_copy_loads(tmp_path):
    assert load_scenario_file(_scenario_copy(tmp_path)).name == "touch_mouse"


@pytest.mark.parametrize(
    "tag",
    [
        "!!python/object/apply:os.system ['touch {marker}']",
        "!!python/object/new:os.system ['touch {marker}']",
        "!!python/name:os.system",
        "!!python/object:collections.OrderedDict {{}}",
    ],
)
def test_python_tags_are_rejected_and_never_run(tmp_path, tag):
    marker = tmp_path / "pwned"
    text = (TASKS / "touch_mouse.yaml").read_text() + f"\nexploit: {tag.format(marker=marker)}\n"
    path = _scenario_copy(tmp_path, text)
    with pytest.raises(ScenarioError, match="invalid YAML"):
        load_scenario_file(path)
    assert not marker.exists()


def test_controller_config_python_tag_is_rejected(tmp_path):
    from compliant_hand.controllers.registry import controller_config

    marker = tmp_path / "pwned"
    (tmp_path / "adaptive.yaml").write_text(f"preset: !!python/object/apply:os.system ['touch {marker}']\n")
    # rejected by yaml.safe_load (a yaml.YAMLError, not yet wrapped in a CompliantHandError)
    with pytest.raises((yaml.YAMLError, CompliantHandError)):
        controller_config("adaptive", tmp_path)
    assert not marker.exists()


@pytest.mark.parametrize(
    "scene", ["../outside.xml", "../../etc/passwd", "/etc/passwd", "scenes/../../outside.xml"]
)
def test_scene_path_escaping_the_folder_is_an_error(tmp_path, scene):
    folder = tmp_path / "scenario"
    folder.mkdir()
    (tmp_path / "outside.xml").write_text("<mujoco/>")
    text = (TASKS / "touch_mouse.yaml").read_text().replace("scenes/touch_mouse.xml", scene)
    assert scene in text
    with pytest.raises(ScenarioError, match="escapes the scenario folder"):
        load_scenario_file(_scenario_copy(folder, text))


def test_scene_symlink_pointing_outside_is_an_error(tmp_path):
    folder = tmp_path / "scenario"
    folder.mkdir()
    path = _scenario_copy(folder)
    (tmp_path / "outside.xml").write_text((TASKS / "scenes" / "touch_mouse.xml").read_text())
    (folder / "scenes" / "touch_mouse.xml").unlink()
    (folder / "scenes" / "touch_mouse.xml").symlink_to(tmp_path / "outside.xml")
    with pytest.raises(ScenarioError, match="escapes"):
        load_scenario_file(path)


# ---------------------------------------------------------------------- source scan
def _calls(tree: ast.AST):
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            yield node


def _dotted(func: ast.AST) -> str:
    parts = []
    while isinstance(func, ast.Attribute):
        parts.append(func.attr)
        func = func.value
    if isinstance(func, ast.Name):
        parts.append(func.id)
    return ".".join(reversed(parts))


FORBIDDEN = {
    "eval": "eval() runs arbitrary code",
    "exec": "exec() runs arbitrary code",
    "pickle.load": "pickle runs arbitrary code on load",
    "pickle.loads": "pickle runs arbitrary code on load",
    "cPickle.load": "pickle runs arbitrary code on load",
    "torch.load": "torch.load unpickles; checkpoints are safetensors",
    "yaml.load": "use yaml.safe_load",
    "yaml.unsafe_load": "use yaml.safe_load",
    "yaml.full_load": "use yaml.safe_load",
    "marshal.loads": "marshal loads code objects",
    "dill.load": "dill unpickles",
    "joblib.load": "joblib unpickles",
}


def _sources():
    files = sorted(PACKAGE.rglob("*.py"))
    assert len(files) > 20
    for path in files:
        yield path, ast.parse(path.read_text(), filename=str(path))


def test_package_never_calls_unsafe_loaders():
    found = []
    for path, tree in _sources():
        for call in _calls(tree):
            name = _dotted(call.func)
            if name in FORBIDDEN:
                found.append(f"{path.relative_to(ROOT)}:{call.lineno}: {name}: {FORBIDDEN[name]}")
        for node in ast.walk(tree):  # `from pickle import load` and friends
            if isinstance(node, ast.ImportFrom) and node.module in ("pickle", "cPickle", "dill", "marshal"):
                found.append(f"{path.relative_to(ROOT)}:{node.lineno}: imports from {node.module}")
    assert not found, "\n".join(found)


def test_np_load_always_without_pickle():
    found = []
    for path, tree in _sources():
        for call in _calls(tree):
            if _dotted(call.func) in ("np.load", "numpy.load"):
                ok = any(
                    kw.arg == "allow_pickle"
                    and isinstance(kw.value, ast.Constant)
                    and kw.value.value is False
                    for kw in call.keywords
                )
                if not ok:
                    found.append(f"{path.relative_to(ROOT)}:{call.lineno}")
    assert not found, "np.load without allow_pickle=False at: " + ", ".join(found)


def test_the_scan_catches_what_it_should():
    tree = ast.parse("import torch, numpy as np\neval('1')\ntorch.load('x')\nnp.load('y')\nnet.eval()\n")
    names = [_dotted(c.func) for c in _calls(tree)]
    assert "eval" in names and "torch.load" in names and "np.load" in names
    assert "net.eval" in names and "net.eval" not in FORBIDDEN  # a module's .eval() method is fine


def test_meshcat_binds_to_localhost():
    """The meshcat viewer must bind to localhost; there is no meshcat server in the package yet."""
    users = [p for p, tree in _sources() if "meshcat" in p.read_text() and "Visualizer" in p.read_text()]
    if not users:
        pytest.skip("no meshcat viewer in compliant_hand yet (viz/__init__.py: 'meshcat viewer to come')")
    for path in users:
        text = path.read_text()
        assert "0.0.0.0" not in text, f"{path} binds meshcat to every interface"
        assert "127.0.0.1" in text or "localhost" in text, f"{path} does not pin meshcat to localhost"
