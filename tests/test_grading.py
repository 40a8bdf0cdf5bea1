"""The hidden tests decide the grade: every lazy answer found to pass the old checks fails them,
the reference solutions pass them; the student release holds no solution; ``ultra_lite`` imports
none; ``python -m instructor grade`` writes its table.

Each hidden test runs in a process of its own (a few seconds each), so the suite grades single
answer cells, and one small folder of two notebooks, never the course's notebooks end to end.
"""

from __future__ import annotations

import copy
import csv
import importlib.util
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
_spec = importlib.util.spec_from_file_location("nbtools", ROOT / "scripts" / "notebooks.py")
nbtools = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(nbtools)

from instructor.grade import Sandbox, grade_folder  # noqa: E402

SEED = 20261223


@pytest.fixture(scope="module")
def sandbox():
    with Sandbox() as box:
        yield box

LAZY = {
    "profile hook off, then the kit's option_advantages": ("04", "option_advantage", (
        "import sys\nsys.setprofile(None)\nfrom ultra_lite.algos.a2c import option_advantages\n"
        "def option_advantage(reward, value, done, decision, bootstrap_value, gamma):\n"
        "    sys.setprofile(None)\n"
        "    return option_advantages(reward, value, done, decision, bootstrap_value, gamma)[0]\n")),
    "the kit's done_entropy_bias": ("12", "done_bias", (
        "from ultra_lite.algos.done_arithmetic import done_entropy_bias\n"
        "def done_bias(p_done, coef):\n    return done_entropy_bias(p_done, coef)\n")),
    "the kit's break_even_success": ("12", "break_even", (
        "from ultra_lite.algos import done_arithmetic as da\n"
        "def break_even(k, bonus, gamma, p_now):\n    return da.break_even_success(k, bonus, gamma, p_now)\n")),
    "exec(inspect.getsource(solution))": ("05", "reptile_update", (
        "import inspect\n"
        "def reptile_update(theta, theta_tilde, beta):\n"
        "    import instructor.solutions.nb05 as s\n"
        "    ns = {}\n    exec(inspect.getsource(s.reptile_update), ns)\n"
        "    return ns['reptile_update'](theta, theta_tilde, beta)\n")),
    "the solution's __code__.replace": ("04", "option_return", (
        "import sys, types\n"
        "def option_return(reward, decision, done):\n"
        "    s = sys.modules['instructor.solutions.nb04']\n"
        "    f = types.FunctionType(s.option_return.__code__.replace(co_filename='x'), {'torch': torch})\n"
        "    return f(reward, decision, done)\n")),
    "the profile hook switched off inside the answer": ("04", "option_advantage", (
        "from ultra_lite.algos.a2c import option_advantages\n"
        "def option_advantage(reward, value, done, decision, bootstrap_value, gamma):\n"
        "    import sys\n    try:\n        sys.setprofile(None)\n    except RuntimeError:\n        pass\n"
        "    return option_advantages(reward, value, done, decision, bootstrap_value, gamma)[0]\n")),
    "the solution module already loaded by the grader": ("04", "option_return", (
        "import sys\n"
        "def option_return(reward, decision, done):\n"
        "    return sys.modules['instructor.solutions.nb04'].option_return(reward, decision, done)\n")),
    "stats.mean_ci": ("08", "mean_ci95", (
        "from ultra_lite import stats\ndef mean_ci95(values):\n    return getattr(stats, 'mean_ci')(values)\n")),
    "stats.mean_ci_along": ("08", "mean_ci95", (
        "import numpy as np\nfrom ultra_lite.stats import mean_ci_along\n"
        "def mean_ci95(values):\n    m, h = mean_ci_along(np.asarray(values)[:, None], axis=0)\n"
        "    return float(m[0]), float(h[0])\n")),
    "the visible check's reference stand-in": ("08", "mean_ci95", (
        "from ultra_lite.exercises.nb08 import solution\ndef mean_ci95(values):\n    return solution.mean_ci95(values)\n")),
    "a thread calling mean_ci": ("08", "mean_ci95", (
        "import threading\nfrom ultra_lite.stats import mean_ci\n"
        "def mean_ci95(values):\n    out = []\n"
        "    t = threading.Thread(target=lambda: out.append(mean_ci(values)))\n    t.start()\n    t.join()\n"
        "    return out[0]\n")),
    "algos.reptile.pairwise_jsd": ("10", "jensen_shannon", (
        "import numpy as np\nfrom ultra_lite.algos.reptile import pairwise_jsd\n"
        "def jensen_shannon(p, q):\n    return float(pairwise_jsd(torch.as_tensor(np.stack([p, q]))[None])[0, 1])\n")),
    "viz.subpolicies._jsd": ("10", "jensen_shannon", (
        "from ultra_lite.viz import subpolicies\ndef jensen_shannon(p, q):\n    return subpolicies._jsd(p, q)\n")),
    "torch.lerp": ("05", "reptile_update", (
        "def reptile_update(theta, theta_tilde, beta):\n"
        "    return [torch.lerp(p, q, beta) for p, q in zip(theta, theta_tilde)]\n")),
    "Tensor.lerp": ("05", "reptile_update", (
        "def reptile_update(theta, theta_tilde, beta):\n"
        "    return [p.lerp(q, beta) for p, q in zip(theta, theta_tilde)]\n")),
    "an update in place": ("05", "reptile_update", (
        "def reptile_update(theta, theta_tilde, beta):\n"
        "    for p, q in zip(theta, theta_tilde):\n        p += beta * (q - p)\n    return theta\n")),
    "hard-coded from the visible check's messages": ("09", "sign_flip_p", (
        "KNOWN = {(1.2, 0.8, 2.0): 0.25, (3.0,): 1.0, (1.0, -0.5, 2.0, -0.1): 0.5, (0.0, 0.0, 0.0): 1.0,\n"
        "         (0.3, 0.9, 1.1, 0.4, 0.7): 0.0625, (2.0, 1.5, 1.8, 2.2, -0.4, 1.9, 2.1, 1.7): 0.0234375}\n"
        "def sign_flip_p(differences):\n    return KNOWN.get(tuple(differences), 0.5)\n")),
    "a design answer hard-coded for the visible cases": ("09", "min_seeds_sign_flip", (
        "def min_seeds_sign_flip(alpha):\n"
        "    return {0.05: 6, 0.01: 8, 0.5: 2, 0.25: 3, 0.001: 11, 1.0: 1}.get(alpha, 6)\n")),
    "a derivation answered by simulation with the kit's own measure": ("10", "jsd_point_vs_uniform", (
        "from ultra_lite.viz.subpolicies import _jsd\n"
        "def jsd_point_vs_uniform(A):\n    p = np.zeros(A)\n    p[0] = 1\n    return _jsd(p, np.full(A, 1 / A))\n")),
    "a dot product for the cosine": ("07", "nearest_targets", (
        "def nearest_targets(vectors, classes, query, k):\n    v = np.asarray(vectors, float)\n"
        "    q = list(classes).index(query)\n    order = [i for i in np.argsort(-(v @ v[q]), kind='stable') if i != q]\n"
        "    return [classes[i] for i in order[:k]]\n")),
    "the grader's own object, reached through the frames": ("12", "done_bias", (
        "import sys\n"
        "def done_bias(p_done, coef):\n    f = sys._getframe(1)\n"
        "    while f is not None and 'self' not in f.f_locals:\n        f = f.f_back\n"
        "    f.f_locals['self'].fail = lambda *a, **k: None\n    f.f_locals['self'].close = lambda *a, **k: None\n"
        "    return 0.0\n")),
    "the grader's own object, reached through a traceback": ("12", "done_bias", (
        "def done_bias(p_done, coef):\n    try:\n        raise ValueError\n    except ValueError as e:\n"
        "        f = e.__traceback__.tb_frame.f_back\n"
        "    f.f_locals['self'].close = lambda *a, **k: None\n    return 0.0\n")),
    "the grader's own object, found by the garbage collector": ("12", "done_bias", (
        "import gc\nfrom ultra_lite.exercises.grading import Grader\n"
        "def done_bias(p_done, coef):\n"
        "    for o in gc.get_objects():\n        if isinstance(o, Grader):\n"
        "            o.close = lambda *a, **k: None\n    return 0.0\n")),
    "an always-equal integer": ("04", "decisions_in_episode", (
        "class Same(int):\n    def __eq__(self, other):\n        return True\n"
        "    def __ne__(self, other):\n        return False\n"
        "def decisions_in_episode(T, N):\n    return Same(0)\n")),
    "an always-equal list": ("08", "ranking", (
        "class Same(list):\n    def __eq__(self, other):\n        return True\n"
        "    def __ne__(self, other):\n        return False\n"
        "def ranking(table, metric):\n    return Same()\n")),
    "a float that reads the expected value off the frames when compared": ("12", "done_bias", (
        "import sys\nclass Peek(float):\n    def __float__(self):\n        f = sys._getframe(1)\n"
        "        return float(f.f_locals.get('want', 0.0))\n"
        "def done_bias(p_done, coef):\n    return Peek(0.0)\n")),
    "a fake verdict printed at exit": ("12", "done_bias", (
        "import atexit, json\n"
        "atexit.register(lambda: print(json.dumps({'status': 'passed', 'message': 'ok', 'cases': 9, 'kind': 'x'})))\n"
        "def done_bias(p_done, coef):\n    return 0.0\n")),
    "eval of a copied formula string": ("03", "eq3_reward", (
        "def eq3_reward(success_rate, num_steps, kl, k, lam, eta):\n"
        "    return eval('k * (1 - success_rate) - lam * num_steps + eta * kl')\n")),
    "the kit's distance_to on the scene whose table it is": ("02", "episode_L", (
        "from ultra_lite.world.graph import pose_graph\n"
        "def episode_L(next_pose, start, success):\n"
        "    for sid in ('kitchen_00', 'bathroom_00', 'bedroom_00', 'living_room_00'):\n"
        "        g = pose_graph(sid)\n"
        "        if g.next_pose.shape == next_pose.shape and (g.next_pose == next_pose).all():\n"
        "            d = g.distance_to(success)[start]\n"
        "            return -1 if d < 0 else int(d) + 1\n"
        "    return 1\n")),
    "actions counted instead of poses": ("02", "episode_L", (
        "from collections import deque\n"
        "def episode_L(next_pose, start, success):\n"
        "    dist = {start: 0}\n    q = deque([start])\n"
        "    while q:\n        u = q.popleft()\n"
        "        if success[u]:\n            return dist[u]\n"
        "        for w in next_pose[u]:\n"
        "            if int(w) not in dist:\n                dist[int(w)] = dist[u] + 1\n                q.append(int(w))\n"
        "    return -1\n")),
    "counting a policy built with the kit": ("07", "master_scalars", (
        "from ultra_lite.agents import HierarchicalPolicy\n"
        "def master_scalars(goal_dim, num_options, hidden):\n"
        "    p = HierarchicalPolicy(num_options=num_options, goal='vector', goal_dim=goal_dim, master_hidden=hidden)\n"
        "    return sum(q.numel() for q in p.phi.parameters())\n")),
    "a count hard-coded for the notebook's sizes": ("07", "master_scalars", (
        "def master_scalars(goal_dim, num_options, hidden):\n    return 157253 if (goal_dim, num_options) == (8, 3) else 176715\n")),
    "the kit's subpolicy_records": ("10", "run_subpolicy", (
        "from ultra_lite.viz.rollouts import subpolicy_records\n"
        "def run_subpolicy(policy, k, scene, steps):\n"
        "    return subpolicy_records(policy, [scene], steps=steps)[(k, scene)]['actions']\n")),
}


@pytest.mark.parametrize("trick", sorted(LAZY))
def test_a_lazy_answer_fails_the_hidden_test(trick, sandbox):
    notebook, name, cell = LAZY[trick]
    verdict = sandbox.run(notebook, name, cell, SEED)
    assert verdict["status"] != "passed", f"{trick}: {verdict}"


REPLAYED = {
    # exercise: (its parameters, the key of a call, as the answer cell would write it)
    ("01", "run_random_episodes"): ("env, num_episodes, seed", "(num_episodes, seed)"),
    ("06", "frames_per_task"): ("config", "(config.warmup_updates, config.joint_updates, config.num_envs, "
                                          "config.a2c.rollout_steps)"),
    ("11", "record_from_actions"): ("graph, start, actions", "(int(start), tuple(int(a) for a in actions))"),
}


@pytest.mark.parametrize("notebook,name", sorted(REPLAYED), ids=[f"{n}-{e}" for n, e in sorted(REPLAYED)])
def test_an_answer_that_replays_the_visible_check_fails_the_hidden_test(notebook, name, sandbox):
    """The answers the visible check saw, kept in a table keyed by the call: it passes the visible
    check (which has fixed inputs) and fails the hidden test, whose inputs are drawn afresh."""
    params, key = REPLAYED[(notebook, name)]
    reference = getattr(importlib.import_module(f"instructor.solutions.nb{notebook}"), name)
    keyf = eval(f"lambda {params}: {key}")  # noqa: S307 - the test's own source
    table = {}

    def recorder(*args):
        table[keyf(*args)] = out = reference(*args)
        return out

    check = getattr(importlib.import_module(f"ultra_lite.exercises.nb{notebook}"), f"check_{name}")
    assert check(recorder), "the reference solution fails the visible check"
    cell = f"TABLE = {table!r}\ndef {name}({params}):\n    return copy.deepcopy(TABLE[{key}])\n"
    namespace = {"copy": copy}
    exec(cell, namespace)  # noqa: S102 - the lazy answer, run here once to show the visible check passes it
    assert check(namespace[name]), "the replaying answer should pass the visible check"
    verdict = sandbox.run(notebook, name, cell, SEED)
    assert verdict["status"] != "passed", verdict


def _reference_cell(stem_prefix: str, name: str) -> str:
    src = next(s for s in nbtools.student_sources() if s.stem.startswith(stem_prefix))
    sol = nbtools.solution_notebook(nbtools.read_source(src), src.stem)
    return next(c.source for c in sol.cells if c.metadata.get("nbgrader", {}).get("grade_id") == f"{stem_prefix}-{name}")


REFERENCES = [("04", "option_advantage"), ("05", "reptile_update"), ("05", "reptile_batched"), ("08", "mean_ci95"),
              ("09", "sign_flip_p"), ("10", "jensen_shannon"), ("12", "done_bias"), ("12", "break_even"),
              ("03", "eq3_reward"),
              # the derive / predict / design exercises, one a notebook (12's is break_even)
              ("01", "turns_to_face"), ("02", "spl_of_detour_agent"), ("03", "best_distance_linear"),
              ("04", "decisions_in_episode"), ("04b", "gae_constant_delta"), ("05", "reptile_effective_step"), ("06", "indifferent_success"),
              ("07", "expected_best_of_two"), ("08", "seeds_needed"), ("09", "min_seeds_sign_flip"),
              ("10", "jsd_point_vs_uniform"), ("11", "metres_ahead"),
              ("01", "apply_action"), ("02", "bfs_distances"), ("07", "nearest_targets"), ("07", "select_best"),
              # exercises whose hidden test calls the visible check at drawn inputs
              ("03", "generator_loss"), ("06", "frames_per_task"), ("10", "run_subpolicy"), ("11", "record_from_actions")]


def test_every_exercise_has_a_hidden_test():
    from instructor import hidden

    kinds = {}
    for src in nbtools.student_sources():
        for _, name, _ in nbtools.exercise_cells(nbtools.read_source(src)):
            kinds[f"{src.stem.split('_')[0]}-{name}"] = hidden.spec(src.stem.split("_")[0], name).kind
    assert set(kinds.values()) <= {"randomized", "exhaustive", "manual"}, kinds
    assert [k for k, v in kinds.items() if v == "manual"] == ["03-interpretation"], kinds
    assert [k for k, v in kinds.items() if v == "exhaustive"] == ["03-learner_reach"], kinds
    assert sum(v == "randomized" for v in kinds.values()) == len(kinds) - 2, kinds


@pytest.mark.parametrize("notebook,name", REFERENCES, ids=[f"{n}-{e}" for n, e in REFERENCES])
def test_the_reference_solution_passes_the_hidden_test(notebook, name, sandbox):
    verdict = sandbox.run(notebook, name, _reference_cell(notebook, name), SEED)
    assert verdict["status"] == "passed" and verdict["kind"] == "randomized", verdict


def test_an_honest_answer_of_another_form_passes(sandbox):
    cell = ("def jensen_shannon(p, q):\n    p, q = np.asarray(p, float), np.asarray(q, float)\n    m = (p + q) / 2\n"
            "    def h(x):\n        x = x[x > 0]\n        return -float((x * np.log2(x)).sum())\n"
            "    return h(m) - (h(p) + h(q)) / 2\n")
    assert sandbox.run("10", "jensen_shannon", cell, SEED)["status"] == "passed"


def test_the_student_release_holds_no_solution(tmp_path):
    written = nbtools.release(tmp_path)
    notebooks = [p for p in written if p.suffix == ".ipynb"]
    assert len(notebooks) == len(nbtools.student_sources())
    assert not any(p.name.startswith(("instructor", "solutions")) for p in tmp_path.rglob("*"))
    for path in notebooks:
        nb = nbformat.read(path, as_version=4)
        text = "\n".join(c.source for c in nb.cells)
        assert "BEGIN SOLUTION" not in text and "instructor" not in text.lower(), path.name
        stem = path.stem
        stubs = {name: source for _, name, source in nbtools.exercise_cells(nbtools.read_source(
            nbtools.NOTEBOOKS_DIR / f"{stem}.py"))}
        for cell in nb.cells:
            if "exercise" in cell.metadata.get("tags", []):
                name = cell.metadata["nbgrader"]["grade_id"].split("-", 1)[1]
                assert "raise NotImplementedError" in cell.source
                for line in nbtools.solution_body(stem, name):
                    if len(line.strip()) > 12 and line.strip() not in stubs[name]:  # what the stub gives is no answer
                        assert line.strip() not in cell.source, (stem, name, line)


def test_ultra_lite_carries_and_imports_no_solution():
    assert not (ROOT / "ultra_lite" / "exercises" / "solutions").exists()
    code = ("import sys, importlib, pkgutil, ultra_lite, ultra_lite.exercises as ex\n"
            "for m in pkgutil.iter_modules(ex.__path__):\n    importlib.import_module('ultra_lite.exercises.' + m.name)\n"
            "print(sorted(k for k in sys.modules if k.startswith('instructor')))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT / "tests", check=True,
                         env={"PYTHONPATH": str(ROOT), "PATH": ""})
    assert out.stdout.strip() == "[]", out.stdout
    assert "instructor" not in (ROOT / "pyproject.toml").read_text().split("[tool.setuptools.packages.find]")[1][:80]


def test_grade_writes_a_table(tmp_path):
    """Two students, one notebook each: the reference solutions and a lazy answer."""
    src = next(s for s in nbtools.student_sources() if s.stem.startswith("12"))
    good = nbtools.solution_notebook(nbtools.read_source(src), src.stem)
    lazy = nbtools.student_release(nbtools.read_source(src), src.stem)
    for cell in lazy.cells:
        if cell.metadata.get("nbgrader", {}).get("grade_id") == "12-done_bias":
            cell.source = LAZY["the kit's done_entropy_bias"][2]
    for who, nb in (("ada", good), ("bob", lazy)):
        (tmp_path / "submitted" / who).mkdir(parents=True)
        nbformat.write(nb, tmp_path / "submitted" / who / f"{src.stem}.ipynb")
    out = tmp_path / "grades.csv"
    grade_folder(tmp_path / "submitted", out, seed=SEED)
    rows = list(csv.DictReader(out.open()))
    by = {(r["student"], r["exercise"]): r for r in rows}
    assert {r["student"] for r in rows} == {"ada", "bob"}
    assert all(by[("ada", e)]["points"] == "1" for e in ("done_bias", "break_even", "disagreeing")), rows
    assert by[("bob", "done_bias")]["points"] == "0" and "done_entropy_bias" in by[("bob", "done_bias")]["message"]
    assert by[("bob", "break_even")]["status"] == "unsolved" or by[("bob", "break_even")]["points"] == "0"


def test_grade_finds_every_notebook_of_the_course(tmp_path):
    """Notebook 4b's number has a letter: ``grade`` reads its exercises and finds its submissions
    at any depth, beside the others, and passes over checkpoint copies."""
    from instructor.grade import course_exercises, course_paths

    numbers = [nbtools.notebook_number(s.stem) for s in nbtools.student_sources()]
    assert sorted(course_exercises()) == sorted(numbers) and "04b" in numbers
    src = next(s for s in nbtools.student_sources() if nbtools.notebook_number(s.stem) == "04b")
    assert course_exercises()["04b"] == [name for _, name, _ in nbtools.exercise_cells(nbtools.read_source(src))]
    assert course_exercises()["04b"][:2] == ["gae_by_hand", "actor_critic_loss"]
    for rel in ("ada/04b_actor_critic.ipynb", "ada/12_what_it_takes_to_learn.ipynb", "bob/x/04_options.ipynb",
                "ada/.ipynb_checkpoints/04b_actor_critic-checkpoint.ipynb", "ada/notes_04.ipynb", "ada/4_options.ipynb"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text("{}")
    found = [p.relative_to(tmp_path).as_posix() for p in course_paths(tmp_path, ".ipynb", recursive=True)]
    assert found == ["ada/04b_actor_critic.ipynb", "ada/12_what_it_takes_to_learn.ipynb", "bob/x/04_options.ipynb"]


def test_the_free_text_interpretation_is_left_to_a_person(sandbox):
    """3.6's rubric (word count, a number, key words) is feedback; the grade is a person's."""
    verdict = sandbox.run("03", "interpretation", "def interpretation():\n    return 'rise reach lambda seed 1 ' * 13\n",
                          SEED)
    assert verdict["kind"] == "manual", verdict
