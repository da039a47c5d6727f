"""`peisplan execute` on the command line: JSON output, exit statuses, located input errors."""

import json
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENARIOS = os.path.join(ROOT, "scenarios")


def copy_scenario(name, directory, *, replace=(), append=""):
    """A scenario rewritten into ``directory`` with absolute paths (and edits)."""
    text = open(os.path.join(SCENARIOS, name + ".toml"), encoding="utf-8").read()
    text = text.replace('"../domains/', f'"{ROOT}/domains/')
    text = re.sub(r'"([a-z0-9.-]+\.state)"', lambda m: f'"{SCENARIOS}/{m.group(1)}"', text)
    for old, new in replace:
        assert old in text, old
        text = text.replace(old, new)
    path = os.path.join(directory, name + ".toml")
    with open(path, "w", encoding="utf-8") as handle:
        handle.write(text + append)
    return path


def peisplan(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "peisplan.cli", *args], capture_output=True, text=True, cwd=cwd, timeout=300
    )


def test_json_outcome_and_default_trace_location(tmp_path):
    proc = peisplan("execute", os.path.join(SCENARIOS, "exp5-reconfigure.toml"), "--json", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert list(out) == ["outcome", "reason", "makespan", "actions", "reconfigurations", "replans", "trace"]
    assert out["outcome"] == "success" and out["makespan"] > 10
    assert [a["action"] for a in out["actions"]][0] == "(goto pippi kitchen)"
    assert set(out["actions"][0]) == {"action", "start", "end", "status"}
    assert out["reconfigurations"][0]["by"] == ["astrid/id41", "astrid/id45"]
    assert re.fullmatch(r"traces/exp5-reconfigure-\d{8}-\d{6}\.mcap", out["trace"])
    assert (tmp_path / out["trace"]).stat().st_size > 1000
    assert "re-configure (goto pippi kitchen)" in proc.stderr and "[" in proc.stderr  # progress on stderr


def test_a_task_that_cannot_be_completed_exits_1(tmp_path):
    path = copy_scenario(
        "exp6-replan",
        tmp_path,
        append="""
[[events]]
label = "Lamp broken"
kind = "fail"
device = "lamp"
id = "id51"
at = 0.0
""",
    )
    proc = peisplan("execute", path, "--json", "--trace", str(tmp_path / "t.mcap"))
    assert proc.returncode == 1, proc.stderr
    out = json.loads(proc.stdout)
    assert out["outcome"] == "failure" and "no configuration plan" in out["reason"]
    assert ("(dock-to pippi fridge)", "failed") in [(a["action"], a["status"]) for a in out["actions"]]
    assert proc.stderr.strip().splitlines()[-1].startswith("peisplan: execution failed:")


def error_line(proc):
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    lines = [ln for ln in proc.stderr.splitlines() if ln.startswith("peisplan:")]
    assert len(lines) == 1 and "Traceback" not in proc.stderr
    return lines[0]


def test_bad_event_is_located(tmp_path):
    path = copy_scenario("exp5-reconfigure", tmp_path, replace=[('kind = "fail"', 'kind = "explode"')])
    line = error_line(peisplan("execute", path))
    lineno = open(path).read().splitlines().index('kind = "explode"') + 1
    assert line.startswith(f"peisplan: error: {path}:{lineno}:1: event 1: 'kind' must be one of")


def test_event_naming_a_missing_lamp_is_located(tmp_path):
    path = copy_scenario("exp6-replan", tmp_path, replace=[('lamp = "lamp"\nwhen', 'lamp = "lamp9"\nwhen')])
    line = error_line(peisplan("execute", path))
    assert "event 1: the world has no lamp named 'lamp9'" in line
    lineno = open(path).read().splitlines().index('lamp = "lamp9"') + 1
    assert f"{path}:{lineno}:" in line


def test_bad_world_is_located_at_its_key(tmp_path):
    path = copy_scenario("exp8-get-milk", tmp_path, replace=[("pose = [1.8, 2.6, 0.0]", "pose = [9.8, 2.6, 0.0]")])
    line = error_line(peisplan("execute", path))
    lineno = next(i for i, ln in enumerate(open(path).read().splitlines(), 1) if ln.startswith("pose = [9.8"))
    assert f"{path}:{lineno}:1: world.robots.astrid.pose" in line


def test_bad_simulation_key_is_located(tmp_path):
    path = copy_scenario("exp3-smell-fridge", tmp_path, replace=[("step = 0.1", "step = 5")])
    line = error_line(peisplan("execute", path))
    lineno = open(path).read().splitlines().index("step = 5") + 1
    assert f"{path}:{lineno}:1: simulation.step" in line


def test_scenario_without_world_is_refused():
    line = error_line(peisplan("execute", os.path.join(SCENARIOS, "sec4.7-cross-door.toml")))
    assert "sec4.7-cross-door.toml:1:1: this scenario has no [world] table" in line


def test_domain_type_without_implementation_is_refused_before_execution(tmp_path):
    domain = tmp_path / "peis-home-plus.dom"
    domain.write_text(
        open(os.path.join(ROOT, "domains", "peis-home.dom")).read()
        + """
(functionality
  :name     (teleporter ?r ?id)
  :cost     1
  :term     t)
"""
    )
    path = copy_scenario("exp3-smell-fridge", tmp_path, replace=[(f'"{ROOT}/domains/peis-home.dom"', f'"{domain}"')])
    trace = tmp_path / "never.mcap"
    line = error_line(peisplan("execute", path, "--trace", str(trace)))
    assert "no implementation for functionality type(s) teleporter" in line
    assert re.search(rf"{re.escape(str(domain))}:\d+:\d+:", line)
    assert not trace.exists()
