"""The skill report (``ultra-lite skills DIR``): what each sub-policy of each job's θ does run
alone, beside the same for the run's untrained θ_0 (the paper's Figure 4 as numbers).

``DIR`` is a sweep's results directory (``jobs/*.json`` and ``runs/<job>/``) or one job's run
directory. For every job whose policy is hierarchical and reads the frozen features:

* **θ** is the sub-policies the job keeps: ``checkpoints/pretrain_final.pt`` for a method that
  pre-trains (ULTRA, its K sweep and ablations, DIAYN, ...), and for a method that trains the
  hierarchical policy from scratch at meta-test (A3C) the sub-policies of the policy meta-testing
  ends with, the one the test episodes score (``checkpoints/transfer_best.pt``: meta-testing
  loads its best validation state at the end);
* **θ after meta-test** (``theta_tested``), for a method that pre-trains θ and then trains it again
  at meta-test (ULTRA with θ fine-tuned, DIAYN, Curiosity, the generator rows): the sub-policies of
  the policy meta-testing ends with (``checkpoints/transfer_best.pt``), measured where the
  directory keeps that checkpoint (the committed results keep it for "ULTRA, θ fine-tuned at
  meta-test": whether the object-goal tasks change what the meta-trained skills do);
* **θ_0** is the θ the run started from, rebuilt from its seed and config: Algorithm 1's
  learner as ``algos.ultra.init_meta_learner`` draws it (``seeded(seed, STREAM_INIT)``), or the
  meta-test policy as ``experiments.methods.run_method`` draws it (``seeded(seed,
  STREAM_TRANSFER)``). The other pre-trainings' θ_0 is not rebuilt (``null``).

Each is measured by ``algos.skills.SkillProbe`` (its docstring: the probe poses, the level
starts, the statistics and the classes) on the same fixed poses. A job whose checkpoint is not in
the directory (a committed results directory keeps few) is listed with the reason, not measured;
a checkpoint that is there but unreadable or corrupt is an error naming its path.

:func:`skill_report` returns the report, :func:`write_skill_report` writes it as
``DIR/skills.json`` and ``DIR/skills.md`` (the sweep does so when it ends), :func:`load_skill_report`
reads it back, :func:`skills_markdown` renders it.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

from tqdm.auto import tqdm

from ultra_lite.algos.skills import (
    CLASSES,
    LONG_STEPS,
    PROBES_PER_SCENE,
    SKILL_SCENES,
    STARTS_PER_SCENE,
    THRESHOLDS,
    SkillProbe,
)
from ultra_lite.provenance import atomic_write_json, atomic_write_text
from ultra_lite.records import CHECKPOINTS, CONFIG, JOBS, PRETRAIN_FINAL, RUNS, TRANSFER_BEST
from ultra_lite.runs import STREAM_INIT, STREAM_TRANSFER, CheckpointError, load_checkpoint, load_state, seeded

SKILLS_JSON = "skills.json"
SKILLS_MD = "skills.md"
SCHEMA = "ultra_lite.skills/1"
DIAGNOSTICS_NOTE = ("met by an untrained θ too: the entropy and the pairwise JSD are no evidence of skills "
                    "(compare the θ_0 rows)")
"""How every report labels the entropy / Jensen–Shannon diagnostics."""


# --------------------------------------------------------------------------- finding the jobs


def job_dirs(path) -> list[tuple[str, Path]]:
    """``(job key, run directory)`` of every job under ``path``: a results directory's
    ``jobs/*.json`` (their run directories ``runs/<key>/``, present or not), or ``path`` itself
    when it is one job's run directory. Raises ValueError naming ``path`` when it is neither."""
    path = Path(path)
    if not path.is_dir():
        raise ValueError(f"{path}: no such directory (expected a results directory or a job's run directory)")
    jobs = path / JOBS
    if jobs.is_dir():
        keys = sorted(p.stem for p in jobs.glob("*.json"))
        if not keys:
            raise ValueError(f"{path}: its {JOBS}/ holds no job results (*.json); nothing to report")
        return [(k, path / RUNS / k) for k in keys]
    if (path / CONFIG).is_file():
        return [(path.name, path)]
    raise ValueError(f"{path}: neither a results directory ({JOBS}/*.json) nor a job's run directory ({CONFIG})")


def _subpolicies_of(policy):
    return policy.theta["subpolicies"]


THETAS = (("theta", "θ"), ("theta_tested", "θ after meta-test"), ("theta_0", "θ_0 (untrained)"))
"""The θ a report entry may measure, in the order the tables list them, with their labels."""


def _meta_test_subpolicies(spec, prof, seed, overrides, path: Path, expect: dict):
    """The sub-policies of the meta-test policy saved at ``path`` (``transfer_best.pt``)."""
    from ultra_lite.experiments.methods import make_policy

    state, _ = load_checkpoint(path, expect)
    trained = make_policy(spec, prof, seeded(seed, STREAM_TRANSFER)[1], overrides)
    load_state(trained, state["policy"], "the meta-test policy", path)
    return _subpolicies_of(trained)


THETA_0_FIELDS = ("sub_init_gain",)
"""What draws a job's θ_0 besides its seed, K and N, read from the job's recorded pre-training
settings: the gain's default changed from 1 to 2 at commit 5f16974."""


def as_recorded(cfg, run_dir):
    """``cfg`` (a job's pre-training config under today's defaults) with the :data:`THETA_0_FIELDS`
    its run directory recorded: θ_0 as the job drew it."""
    from ultra_lite.experiments.methods import recorded_job_config

    recorded = (recorded_job_config(run_dir).get("pretrain") or {}).get("settings") or {}
    init = {f: recorded[f] for f in THETA_0_FIELDS if f in recorded and recorded[f] != getattr(cfg, f)}
    return dataclasses.replace(cfg, **init) if init else cfg


def job_thetas(run_dir: Path) -> dict:
    """What :func:`skill_report` measures of one job: ``{"method", "name", "seed", "K",
    "option_len", "theta", "theta_source", "theta_tested", "theta_tested_source", "theta_0",
    "skipped"}`` with ``theta`` / ``theta_tested`` / ``theta_0`` the ``SubPolicies`` modules (None
    where not available; ``skipped`` says why)."""
    from ultra_lite.experiments.methods import job_of, job_overrides, make_policy, pretrain_config
    from ultra_lite.runs import perception_record

    run_dir = Path(run_dir)
    if not (run_dir / CONFIG).is_file():
        return {"skipped": f"no run directory ({run_dir / CONFIG} is missing)"}
    spec, prof, seed = job_of(run_dir)
    out = {"method": spec.key, "name": spec.name, "seed": seed, "K": spec.K, "theta": None, "theta_0": None,
           "theta_source": None, "theta_tested": None, "theta_tested_source": None, "skipped": None}
    if spec.policy != "hierarchical":
        out["skipped"] = f"a {spec.policy} policy: no sub-policies"
        return out
    if prof.perception != "features" or spec.perception == "pixels":
        out["skipped"] = "learns from pixels: its sub-policies read a learned encoder's features, not the frozen ones"
        return out
    overrides = job_overrides(run_dir)
    policy = make_policy(spec, prof, seeded(seed, STREAM_TRANSFER)[1], overrides)
    out["option_len"] = policy.option_len
    expect = perception_record(prof.perception)
    ckpts = run_dir / CHECKPOINTS
    best = ckpts / f"{TRANSFER_BEST}.pt"
    if spec.pretrain == "none":
        if best.with_suffix(".json").is_file():
            out["theta"] = _meta_test_subpolicies(spec, prof, seed, overrides, best, expect)
            out["theta_source"] = str(best.relative_to(run_dir))
            out["theta_0"] = _subpolicies_of(policy)
        else:
            out["skipped"] = f"no meta-test checkpoint in {ckpts} (not kept in this directory)"
        return out
    path = ckpts / f"{PRETRAIN_FINAL}.pt"
    if not path.with_suffix(".json").is_file():
        out["skipped"] = f"no {PRETRAIN_FINAL}.pt in {ckpts} (not kept in this directory)"
        return out
    state, _ = load_checkpoint(path, {"kind": "pretrain", **expect})
    theta = state.get("theta")
    if not isinstance(theta, dict) or not any(str(k).startswith("subpolicies.") for k in theta):
        if spec.pretrain == "ultra":
            raise CheckpointError(f"{path}: its 'theta' holds no sub-policy weights "
                                  f"(keys {sorted(theta)[:6] if isinstance(theta, dict) else type(theta).__name__})")
        out["skipped"] = f"{path.name}'s θ holds no sub-policies of the meta-test policy"
        return out
    load_state(policy.theta, theta, "θ", path)
    out["theta"], out["theta_source"] = _subpolicies_of(policy), str(path.relative_to(run_dir))
    if "theta" in spec.meta_testing.trains and best.with_suffix(".json").is_file():
        out["theta_tested"] = _meta_test_subpolicies(spec, prof, seed, overrides, best, expect)
        out["theta_tested_source"] = str(best.relative_to(run_dir))
    if spec.pretrain == "ultra":
        from ultra_lite.algos.ultra import make_learner

        cfg = as_recorded(pretrain_config(spec, prof, seed, overrides), run_dir)
        out["theta_0"] = make_learner(cfg, seeded(cfg.seed, STREAM_INIT)[1]).theta["subpolicies"]
    return out


# --------------------------------------------------------------------------- the report


def skill_report(path, scenes=SKILL_SCENES, starts_per_scene: int = STARTS_PER_SCENE,
                 probes_per_scene: int = PROBES_PER_SCENE, long_steps: int = LONG_STEPS, progress: bool = True,
                 probe: SkillProbe | None = None) -> dict:
    """The skill report of every job under ``path`` (module docstring) -> a JSON-able dict:
    ``{"schema", "source", "probe", "thresholds", "diagnostics_note", "jobs": [...]}``, one entry
    a job with ``theta`` and ``theta_0`` (``algos.skills.SkillProbe.measure``'s result, or None)
    and ``skipped`` (why not measured, or None). ``probe``: an already built probe (its own
    settings then apply)."""
    path = Path(path)
    found = job_dirs(path)
    jobs = [(key, job_thetas(run_dir)) for key, run_dir in found]
    todo = sum(j.get(which) is not None for _, j in jobs for which, _ in THETAS)
    if probe is None and todo:
        probe = SkillProbe(scenes, starts_per_scene, probes_per_scene, long_steps)
    entries = []
    bar = tqdm(total=todo, desc="skills", unit="θ", disable=not progress or not todo)
    for key, j in jobs:
        entry = {"job": key, **{k: j.get(k) for k in ("method", "name", "seed", "K", "option_len", "theta_source",
                                                      "theta_tested_source", "skipped")}}
        for which, _ in THETAS:
            sub = j.get(which)
            if sub is None:
                entry[which] = None
                continue
            bar.set_postfix_str(f"{key} {which}")
            entry[which] = probe.measure(sub, j["option_len"])
            bar.update()
        entries.append(entry)
    bar.close()
    return {"schema": SCHEMA, "source": str(path), "probe": probe.settings() if probe is not None else None,
            "thresholds": dict(THRESHOLDS), "diagnostics_note": DIAGNOSTICS_NOTE, "jobs": entries}


def write_skill_report(path, report: dict | None = None, progress: bool = True, **kw) -> list[Path]:
    """Write ``path/skills.json`` and ``path/skills.md`` (``report``: an already made one, else
    :func:`skill_report` of ``path`` with ``kw``) -> the two paths."""
    path = Path(path)
    report = report if report is not None else skill_report(path, progress=progress, **kw)
    atomic_write_json(path / SKILLS_JSON, report)
    atomic_write_text(path / SKILLS_MD, "# Sub-policy skills\n\n" + skills_markdown(report, level=2))
    return [path / SKILLS_JSON, path / SKILLS_MD]


SMOKE_PROBE = {"scenes": ("train",), "starts_per_scene": 5, "probes_per_scene": 5}
"""The probe of a sweep whose jobs are all ``smoke`` (the tests' profile): the 20 scenes meta-testing
trains on, 100 starts (seconds); every other sweep gets the default probe."""


def write_sweep_skills(out_dir, progress: bool = True) -> list[Path]:
    """At a sweep's end (``ultra-lite reproduce``): :func:`write_skill_report` of ``out_dir`` when
    any job has a θ to measure (else nothing: a sweep of Random alone) -> the paths written."""
    from ultra_lite.experiments.runner import load_results

    profiles = {r.get("profile") for r in load_results(out_dir)}
    kw = SMOKE_PROBE if profiles == {"smoke"} else {}
    report = skill_report(out_dir, progress=progress, **kw)
    if not any(e.get("theta") is not None for e in report["jobs"]):
        return []
    return write_skill_report(out_dir, report)


def load_skill_report(path) -> dict:
    """``path/skills.json`` (or the file ``path``), checked -> the report."""
    path = Path(path)
    file = path / SKILLS_JSON if path.is_dir() else path
    if not file.is_file():
        raise FileNotFoundError(f"{file}: no skill report; `ultra-lite skills {path}` makes it")
    try:
        report = json.loads(file.read_text())
    except json.JSONDecodeError as e:
        raise ValueError(f"{file}: not valid JSON ({e.msg})") from None
    if not isinstance(report, dict) or report.get("schema") != SCHEMA:
        raise ValueError(f"{file}: schema {report.get('schema') if isinstance(report, dict) else None!r}, "
                         f"expected {SCHEMA!r}")
    return report


# --------------------------------------------------------------------------- rendering


def _f(v, digits: int = 2) -> str:
    return "–" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{digits}f}"


def theta_summary(measured: dict) -> dict:
    """A θ's headline figures: its class counts, the largest P(MoveAhead), the mean over its
    sub-policies of the long run's displacement, and the two diagnostics."""
    subs = measured["subpolicies"]
    long = f"steps_{measured['long_steps']}"
    return {**measured["counts"], "K": len(subs),
            "max_p_move_ahead": max(s["action_mix"]["MoveAhead"] for s in subs),
            "mean_displacement_m": sum(s[long]["displacement_m"] for s in subs) / len(subs),
            "max_displacement_m": max(s[long]["displacement_m"] for s in subs),
            "mean_never_left_share": sum(s[long]["never_left_share"] for s in subs) / len(subs),
            **measured["diagnostics"]}


SUMMARY_HEAD = ("| job | θ | movers | left turners | right turners | lookers | max P(MoveAhead) | "
                "displacement, {L} steps: mean / max (m) | never left, {L} steps (mean) | mean entropy (nats)¹ | pairwise JSD (bits)¹ |\n"
                "|---|---|---|---|---|---|---|---|---|---|---|\n")


def summary_table(report: dict, jobs=None) -> str:
    """One row a measured θ (θ, θ after meta-test and θ_0 of each job): class counts and headline figures."""
    L = (report.get("probe") or {}).get("long_steps", LONG_STEPS)
    rows = []
    for e in report["jobs"]:
        if jobs is not None and e["job"] not in jobs:
            continue
        for which, label in THETAS:
            m = e.get(which)
            if m is None:
                continue
            s = theta_summary(m)
            rows.append(f"| {e['job']} | {label} | {s['mover']} of {s['K']} | {s['left_turner']} | {s['right_turner']} | "
                        f"{s['looker']} | {_f(s['max_p_move_ahead'])} | {_f(s['mean_displacement_m'])} / "
                        f"{_f(s['max_displacement_m'])} | {_f(s['mean_never_left_share'])} | {_f(s['mean_entropy_nats'])} | {_f(s['pairwise_jsd_bits'])} |")
    return SUMMARY_HEAD.format(L=L) + "\n".join(rows) + "\n" if rows else ""


def subpolicy_table(measured: dict) -> str:
    """Figure 4 as numbers: one row a sub-policy of one θ."""
    N, L = measured["option_len"], measured["long_steps"]
    head = ("| k | MoveAhead | RotateLeft | RotateRight | LookUp | LookDown | "
            f"displacement {N} / {L} steps (m) | net rotation {N} / {L} steps (°) | blocked moves, {L} steps | "
            f"never left, {L} steps | off level, {N} steps | classes |\n|" + "---|" * 12 + "\n")
    rows = []
    for s in measured["subpolicies"]:
        a, sh, lo = s["action_mix"], s[f"steps_{N}"], s[f"steps_{L}"]
        rows.append(f"| {s['k']} | " + " | ".join(_f(a[n]) for n in ("MoveAhead", "RotateLeft", "RotateRight",
                                                                        "LookUp", "LookDown"))
                    + f" | {_f(sh['displacement_m'])} / {_f(lo['displacement_m'])} | "
                    f"{sh['net_rotation_deg']:+.0f} / {lo['net_rotation_deg']:+.0f} | {_f(lo['blocked_move_share'])} | "
                    f"{_f(lo['never_left_share'])} | {_f(sh['off_level_share'])} | "
                    f"{', '.join(c.replace('_', ' ') for c in s['classes']) or '–'} |")
    return head + "\n".join(rows) + "\n"


def definitions(report: dict) -> str:
    """The classes' and columns' definitions, with the report's thresholds and probe."""
    t, p = report["thresholds"], report.get("probe") or {}
    where = (f"{len(p['scenes'])} scenes, {p['probe_poses']} probe poses, {p['starts']} level starts "
             f"(seed {p['seed']})") if p else "no θ measured"
    return (f"Each sub-policy run alone (it sees the view's frozen features, never the goal) on fixed poses of the "
            f"scenes ({where}). *Action mix*: its mean move probabilities on the probe poses. From every level "
            f"start it runs N steps (N the option length) and {p.get('long_steps', LONG_STEPS)} steps: "
            "*displacement* is the straight-line distance from the start, *net rotation* the signed turn "
            "(+ left), *blocked moves* the share of its MoveAhead tries the walls refused, *never left* the "
            "share of starts whose position never changed, *off level* the share ending with the camera at ±30°. "
            f"**Mover**: P(MoveAhead) ≥ {t['mover_p_move']} and mean {p.get('long_steps', LONG_STEPS)}-step "
            f"displacement ≥ {t['mover_displacement_m']} m. **Left / right turner**: mean net rotation over N "
            f"steps ≥ +{t['turner_deg']:.0f}° / ≤ −{t['turner_deg']:.0f}°. **Looker**: P(LookUp) + P(LookDown) ≥ "
            f"{t['looker_p_look']} and off level after N steps on ≥ {t['looker_off_level']:.0%} of the starts. "
            "θ after meta-test is the θ that meta-testing trained further (a row that fine-tunes its "
            "pre-trained θ), θ_0 the run's untrained initial θ, rebuilt from its seed and config.")


def skills_markdown(report: dict, level: int = 2, per_subpolicy=True) -> str:
    """The report as markdown: the definitions, the summary table, then (``per_subpolicy``: True
    for every measured θ, or a list of job keys) each θ's sub-policy table, and the jobs not
    measured with their reasons."""
    h = "#" * level
    parts = [definitions(report) + "\n"]
    table = summary_table(report)
    if table:
        parts.append(f"{h} Per θ\n\n{table}\n¹ {DIAGNOSTICS_NOTE}.\n")
    for e in report["jobs"]:
        if per_subpolicy is not True and e["job"] not in (per_subpolicy or ()):
            continue
        for which, label in THETAS:
            m = e.get(which)
            if m is not None:
                src = e.get(f"{which}_source")
                src = f" (`{src}`)" if src else ""
                parts.append(f"{h}# {e['job']}: {label}{src}\n\n{subpolicy_table(m)}")
    skipped = [e for e in report["jobs"] if e.get("skipped")]
    if skipped:
        parts.append(f"{h} Not measured\n\n" + "\n".join(f"- {e['job']}: {e['skipped']}" for e in skipped) + "\n")
    return "\n".join(parts)


def console_summary(report: dict) -> str:
    """A few plain lines for the terminal: each measured θ's class counts."""
    lines = []
    for e in report["jobs"]:
        for which, label in (("theta", "θ  "), ("theta_tested", "θ meta-tested"), ("theta_0", "θ_0")):
            m = e.get(which)
            if m is not None:
                s = theta_summary(m)
                lines.append(f"{e['job']:28s} {label} " + ", ".join(f"{s[c]} {c.replace('_', ' ')}s" for c in CLASSES)
                             + f" of {s['K']}; max P(MoveAhead) {s['max_p_move_ahead']:.2f}, mean displacement "
                             f"{s['mean_displacement_m']:.2f} m, never left {s['mean_never_left_share']:.0%}")
    skipped = sum(bool(e.get("skipped")) for e in report["jobs"])
    if skipped:
        lines.append(f"{skipped} jobs not measured (skills.md lists why)")
    return "\n".join(lines)


def skills_section(out_dir, level: int = 3, example: str = "ultra__seed0") -> str | None:
    """The results report's part on ``out_dir/skills.json`` (None without one): the per-θ table
    and ``example``'s sub-policies (the paper's Figure 4 as numbers)."""
    path = Path(out_dir) / SKILLS_JSON
    if not path.is_file():
        return None
    report = load_skill_report(path)
    h = "#" * level
    table = summary_table(report)
    if not table:
        return None
    text = (f"{h} Sub-policy skills (Figure 4 as numbers)\n\nFrom `{SKILLS_JSON}` (`ultra-lite skills`). "
            + definitions(report) + f"\n\n{table}\n¹ {DIAGNOSTICS_NOTE}.\n")
    ex = next((e for e in report["jobs"] if e["job"] == example and e.get("theta")), None)
    if ex is not None:
        text += f"\n{example}'s θ, sub-policy by sub-policy:\n\n{subpolicy_table(ex['theta'])}"
    skipped = [e for e in report["jobs"] if e.get("skipped")]
    if skipped:
        text += (f"\n{len(skipped)} jobs not measured ({SKILLS_MD} lists each and why; most keep no θ in this "
                 "directory).\n")
    return text


def skills_sentences(report: dict) -> str:
    """A few sentences of the report for prose (``experiments.findings``): per method, each
    measured seed's movers, left and right turners and mean long-run displacement, θ beside θ_0."""
    by_method: dict[str, list[dict]] = {}
    for e in report["jobs"]:
        if e.get("theta") is not None:
            by_method.setdefault(e["name"] or e["method"], []).append(e)
    if not by_method:
        return "The skill report measured no θ here (no job keeps one in this directory)."
    L = (report.get("probe") or {}).get("long_steps", LONG_STEPS)
    out = []
    for name, entries in by_method.items():
        entries = sorted(entries, key=lambda e: e["seed"])
        seeds = ", ".join(str(e["seed"]) for e in entries)

        def per_seed(which, key, fmt="{}", entries=entries):
            return ", ".join(fmt.format(theta_summary(e[which])[key]) if e.get(which) else "–" for e in entries)

        text = (f"{name} (seeds {seeds}), run alone: movers {per_seed('theta', 'mover')} of "
                f"{entries[0]['K']}, left turners {per_seed('theta', 'left_turner')}, right turners "
                f"{per_seed('theta', 'right_turner')}, mean {L}-step displacement "
                f"{per_seed('theta', 'mean_displacement_m', '{:.2f}')} m")
        if any(e.get("theta_tested") for e in entries):
            text += (f"; after meta-testing fine-tuned it: movers {per_seed('theta_tested', 'mover')}, left turners "
                     f"{per_seed('theta_tested', 'left_turner')}, right turners "
                     f"{per_seed('theta_tested', 'right_turner')}")
        if any(e.get("theta_0") for e in entries):
            text += (f"; their untrained θ_0: movers {per_seed('theta_0', 'mover')}, left turners "
                     f"{per_seed('theta_0', 'left_turner')}, right turners {per_seed('theta_0', 'right_turner')}, "
                     f"displacement {per_seed('theta_0', 'mean_displacement_m', '{:.2f}')} m")
        out.append(text + ".")
    return " ".join(out)

