"""The method registry: every row of the paper's Tables 1 and 2 and every point of Figures 3 and 5.

One :class:`MethodSpec` per method, keyed by a CLI-safe name (``ultra``, ``a3c``, ...); ``name``
is the paper's row label exactly as in ``data/reference/paper_tables.json`` (what the tables
match on). A method is three choices, and nothing else differs between methods:

* ``pretrain`` — what happens on the 60 meta-training scenes (no object labels), with the same
  budget in frames for every method that pre-trains (``Profile.pretrain_frames``):

  ================  ==========================================================================
  ``none``          nothing (Random; A3C learns from scratch in meta-testing)
  ``ultra``         Algorithm 1 (``algos.ultra.meta_train``): adversarial generator, master φ
                    re-initialised per task, Reptile on θ. Its ablations are its own settings:
                    ``policy="flat"`` (− hierarchical policy), ``generator="random"``
                    (− adversarial training)
  ``no_meta``       the adversarial generator's tasks as episodes of one task: one persistent
                    hierarchical policy, φ and θ trained directly by A2C, no Reptile
                    (``algos.baselines.pretrain_no_meta``; − meta-RL update)
  ``random_gen``    image-goal A2C on uniformly random targets (``algos.baselines``)
  ``handcrafted``   image-goal A2C, start sampled near the target, the distance growing over
                    training (``algos.baselines``)
  ``diayn``         the K sub-policies as DIAYN skills (``algos.diayn``)
  ``icm``           the hierarchical policy trained on ICM's curiosity reward (``algos.icm``)
  ================  ==========================================================================

* ``policy`` — ``hierarchical`` (K sub-policies + master, the paper's) or ``flat`` (an LSTM
  actor-critic of about the same size), or ``random`` (uniform actions), or ``handwritten`` (the
  master over seven hand-written skills that read the env's true state: "Hand-written skills
  (frozen)", the ceiling of the frozen-option design, beyond the paper; ``agents.skills``).
* ``transfer`` — how meta-testing trains on the 20 training scenes (word-vector goals; the same
  budget in frames, validation selection and test episodes for every method):

  ==============  ============================================================================
  ``frozen``      θ (sub-policies; with pixels also the conv encoder) frozen, a new master φ
                  trained (Section 3.6: ULTRA and its ablations)
  ``finetune``    a new goal module, then every parameter trained, θ at the same learning rate
                  as A3C's θ (``TransferConfig.shared_lr``): the pre-training baselines ("fine-
                  tuning the parameters"), DIAYN and Curiosity ("fine-tuned on training scenes
                  for meta-testing", Section 4.1)
  ``scratch``     the same as ``finetune`` from a random initialisation (A3C from scratch)
  ``none``        no training (Random)
  ==============  ============================================================================

  :func:`meta_test_trains` names what each mode trains; every job's config records it
  (``config["fairness"]["meta_test_trains"]``).
* ``perception`` — ``None`` (the profile's: the frozen pretrained features unless a profile says
  otherwise), or ``"pixels"`` for the perception ablation rows (``TABLES["pixels"]``: "A3C from
  pixels", "ULTRA from pixels"; beyond the paper), which learn a conv encoder from RGB.
"""

from __future__ import annotations

import importlib
from dataclasses import asdict, dataclass

from ultra_lite.agents.hierarchical import NUM_OPTIONS

FIRST_WRITTEN = (("done_init", "prior"), ("generator_looks", True), ("generator_stop_at_start", True),
                 ("generator_stop_prior", 1 / 6),
                 ("lam", 0.02), ("generator_max_steps", 30), ("success_over", "task"), ("meta_batch", 1),
                 ("reptile_beta", 0.5), ("warmup_updates", 4), ("joint_updates", 12),
                 ("sub_init_gain", 1.0), ("master_lr", 3e-3), ("generator_turn_at_start", False),
                 ("generator_turn_share", 1.0))
"""Algorithm 1's settings as the kit first ran them (``algos.ultra.MetaTrainConfig``'s docstrings
say what each did): the "ULTRA (Algorithm 1 as first written)" row. Its W and J apply where the
profile keeps Algorithm 1's defaults (every profile but ``smoke``, whose W = J = 1 stay:
``experiments.methods._settings_for``)."""

DEFAULT_K = NUM_OPTIONS
"""The hierarchical rows' K (``agents.hierarchical.NUM_OPTIONS``; the K sweep's rows set their own)."""


def _resolve(ref: str):
    module, _, name = ref.partition(":")
    return getattr(importlib.import_module(module), name)


@dataclass(frozen=True)
class Pretraining:
    """How a method pre-trains (``MethodSpec.pretrain`` names one of :data:`PRETRAININGS`): the
    config class and the function, one signature for every method::

        theta, summary = pretrain(config, run_dir, log)

    ``run_dir`` is the job's run directory (the function keeps its checkpoints there and resumes
    from them), ``log(record)`` appends one record to its ``pretrain.jsonl``; ``theta`` is the
    state dict of the policy's θ (``policy.theta``), ``summary`` a JSON-able dict. Both are named
    as ``"module:attribute"``, imported when used (the CLI reads the registry without torch)."""

    kind: str
    section: str
    """The ``--set`` section of its config (``ultra-lite train METHOD --set SECTION.FIELD=VALUE``)."""
    config: str
    run: str

    def config_class(self):
        return _resolve(self.config)

    def function(self):
        return _resolve(self.run)


PRETRAININGS: dict[str, Pretraining] = {p.kind: p for p in (
    Pretraining("ultra", "ultra", "ultra_lite.algos.ultra:MetaTrainConfig", "ultra_lite.algos.ultra:pretrain"),
    Pretraining("no_meta", "no_meta", "ultra_lite.algos.baselines:NoMetaConfig",
                "ultra_lite.algos.baselines:pretrain_no_meta"),
    Pretraining("random_gen", "random_gen", "ultra_lite.algos.baselines:ImageGoalConfig",
                "ultra_lite.algos.baselines:pretrain_random_gen"),
    Pretraining("handcrafted", "handcrafted", "ultra_lite.algos.baselines:CurriculumConfig",
                "ultra_lite.algos.baselines:pretrain_handcrafted"),
    Pretraining("diayn", "diayn", "ultra_lite.algos.diayn:DIAYNConfig", "ultra_lite.algos.diayn:pretrain_diayn"),
    Pretraining("icm", "icm", "ultra_lite.algos.icm:ICMConfig", "ultra_lite.algos.icm:pretrain_icm"),
)}
"""Every pre-training but ``none`` (the method then starts meta-testing from a random θ)."""


@dataclass(frozen=True)
class MetaTesting:
    """How a method meta-tests (``MethodSpec.transfer`` names one of :data:`META_TESTINGS`):
    ``algos.transfer.train_master`` with ``TransferConfig.freeze_shared = freeze_shared``, or no
    training at all (``trains_at_all=False``: Random)."""

    mode: str
    trains: tuple[str, ...]
    """What it trains: ``"master"`` (φ, or a flat policy's goal embedding), ``"theta"`` (the rest)."""
    freeze_shared: bool
    trains_at_all: bool = True


META_TESTINGS: dict[str, MetaTesting] = {m.mode: m for m in (
    MetaTesting("none", (), freeze_shared=False, trains_at_all=False),
    MetaTesting("frozen", ("master",), freeze_shared=True),
    MetaTesting("finetune", ("master", "theta"), freeze_shared=False),
    MetaTesting("scratch", ("master", "theta"), freeze_shared=False),
)}


@dataclass(frozen=True)
class MethodSpec:
    key: str
    """CLI-safe key; the runner's job files are ``<key>__seed<k>.json``."""
    name: str
    """The paper's row label (Tables 1 and 2), or ``ULTRA (K=k)`` for Figure 5."""
    pretrain: str
    """``none``, ``ultra``, ``no_meta``, ``random_gen``, ``handcrafted``, ``diayn``, ``icm``."""
    transfer: str
    """``frozen``, ``finetune``, ``scratch``, ``none``."""
    policy: str = "hierarchical"
    """``hierarchical``, ``flat``, ``random``, ``handwritten`` (the kit's master over the
    hand-written skills of ``agents.skills``, which read the env's true state) or
    ``handwritten_blind`` (the same skills, MoveAhead never read as blocked)."""
    K: int | None = DEFAULT_K
    """Sub-policies (None for the flat and random policies)."""
    ultra_policy: str = "hierarchical"
    """Algorithm 1's learner (``pretrain="ultra"`` only): ``hierarchical`` or ``flat``."""
    ultra_generator: str = "adversarial"
    """Algorithm 1's tasks (``pretrain="ultra"`` only): ``adversarial`` or ``random``."""
    perception: str | None = None
    """None: the profile's perception; ``"pixels"``: this row learns from RGB whatever the profile."""
    settings: tuple = ()
    """``(field, value)`` pairs of the pre-training config this row sets over the profile's (e.g.
    Algorithm 1 as first written: its Done prior, generator and Reptile settings)."""
    description: str = ""

    def __post_init__(self):
        if self.pretrain != "none" and self.pretrain not in PRETRAININGS:
            raise ValueError(f"{self.key}: pretrain={self.pretrain!r}; expected none or {', '.join(PRETRAININGS)}")
        if self.transfer not in META_TESTINGS:
            raise ValueError(f"{self.key}: transfer={self.transfer!r}; expected {', '.join(META_TESTINGS)}")

    @property
    def pretraining(self) -> Pretraining | None:
        """How it pre-trains (:class:`Pretraining`), None for ``pretrain="none"``."""
        return PRETRAININGS.get(self.pretrain)

    @property
    def meta_testing(self) -> MetaTesting:
        return META_TESTINGS[self.transfer]

    def as_dict(self) -> dict:
        """The spec as JSON writes and reads it back (``settings`` as lists: a config.json compares equal)."""
        d = asdict(self)
        d["settings"] = [list(pair) for pair in self.settings]
        return d


def _ultra_k(k: int) -> MethodSpec:
    return MethodSpec(f"ultra_k{k}", f"ULTRA (K={k})", "ultra", "frozen", K=k,
                      description=f"ULTRA with K = {k} sub-policies (Figure 5)")


_SPECS = (
    MethodSpec("random", "Random", "none", "none", policy="random", K=None,
               description="uniformly random action at every step (Done included)"),
    MethodSpec("a3c", "A3C (learn from scratch)", "none", "scratch",
               description="the hierarchical policy (K = 7) trained whole, from scratch, in meta-testing only"),
    MethodSpec("diayn", "DIAYN", "diayn", "finetune",
               description="the K sub-policies learned as DIAYN skills (reward log q(z|s) − log p(z)) on the "
                           "meta-training scenes, then the whole policy meta-learned over the skills' tasks by "
                           "first-order MAML (Gupta et al. 2018); at meta-test a new master and θ fine-tuned"),
    MethodSpec("curiosity", "Curiosity", "icm", "finetune",
               description="the hierarchical policy trained on ICM's curiosity reward (forward-model error in "
                           "an inverse-model feature space) on the meta-training scenes; at meta-test a new "
                           "master and θ fine-tuned"),
    MethodSpec("ultra", "ULTRA", "ultra", "frozen",
               description="Algorithm 1 (adversarial generator, fresh master per task, Reptile on θ), "
                           "then θ frozen under a new master"),
    MethodSpec("a3c_random_gen", "A3C + random generator", "random_gen", "finetune",
               description="image-goal A2C pre-training on random targets (all targets episodes of one task), "
                           "then fine-tuned whole"),
    MethodSpec("a3c_handcrafted_gen", "A3C + hand-crafted generator", "handcrafted", "finetune",
               description="image-goal A2C pre-training with starts sampled near the target, the distance "
                           "growing linearly over training, then fine-tuned whole"),
    MethodSpec("ultra_no_hier", "ULTRA - hierarchical policy", "ultra", "finetune", policy="flat", K=None,
               ultra_policy="flat",
               description="Algorithm 1 with a flat LSTM actor-critic (Reptile on all but the goal embedding), "
                           "then fine-tuned whole (a flat policy has no skills to freeze)"),
    MethodSpec("ultra_no_meta", "ULTRA - meta-RL update", "no_meta", "frozen",
               description="the adversarial generator's targets as episodes of one task: one persistent "
                           "hierarchical policy trained directly by A2C, no fresh master, no Reptile; then θ "
                           "frozen under a new master"),
    MethodSpec("ultra_no_adv", "ULTRA - adversarial training", "ultra", "frozen", ultra_generator="random",
               description="Algorithm 1 with uniformly random targets as the meta-training tasks"),
    # Beyond the paper: what each change to Algorithm 1 bought, and θ fine-tuned.
    MethodSpec("ultra_first", "ULTRA (Algorithm 1 as first written)", "ultra", "frozen",
               settings=FIRST_WRITTEN,
               description="Algorithm 1 with the kit's first settings: masters' Done at the prior 1/6 a step, a "
                           "generator that may look up/down and stop at the start's position, lambda = 0.02 and a "
                           "30-step cap, r over the warm-up and joint periods, one task per Reptile step at beta = 0.5, "
                           "W = 4 and J = 12, sub-policies at gain 1, each task's master at 3e-3 and no tasks of "
                           "turning in place; "
                           "then θ frozen"),
    MethodSpec("ultra_finetune", "ULTRA, θ fine-tuned at meta-test", "ultra", "finetune",
               description="Algorithm 1, then at meta-test a new master and θ fine-tuned at A3C's learning rate "
                           "(as the pre-training baselines)"),
    *(_ultra_k(k) for k in (4, 5, 6, 7, 8, 9, 10)),
    # Beyond the paper: the ceiling of the frozen-option design.
    MethodSpec("handwritten", "Hand-written skills (frozen)", "none", "frozen", policy="handwritten",
               description="seven hand-written sub-policies (forward unless blocked, then RotateLeft; the same "
                           "turning right; RotateLeft; RotateRight; a glance down and a glance up that return to "
                           "level; a random wander), frozen under a new master trained as ULTRA's is (θ frozen), "
                           "no pre-training (agents.skills). The skills read the env's true state (whether "
                           "MoveAhead is blocked, the camera's horizon), which no learner does: the ceiling of the "
                           "frozen-option design, beyond the paper"),
    MethodSpec("handwritten_blind", "Hand-written skills, blind (frozen)", "none", "frozen",
               policy="handwritten_blind",
               description="the hand-written skills' row with MoveAhead never read as blocked: the two forward "
                           "skills are MoveAhead alone and the wander may walk into a wall, as a sub-policy that "
                           "sees only its view's features may; the horizon read stays (agents.skills, reads_walls="
                           "False). Against the sighted row: what the read of the walls buys, beyond the paper"),
    # The perception ablation (beyond the paper): the same rows learning a conv encoder from RGB.
    MethodSpec("a3c_pixels", "A3C from pixels", "none", "scratch", perception="pixels",
               description="A3C (learn from scratch) with a conv encoder learned from RGB instead of the frozen "
                           "pretrained features (perception ablation, beyond the paper)"),
    MethodSpec("ultra_pixels", "ULTRA from pixels", "ultra", "frozen", perception="pixels",
               description="ULTRA with a conv encoder learned from RGB (part of θ: trained by Algorithm 1, "
                           "frozen at meta-test) instead of the frozen pretrained features (perception "
                           "ablation, beyond the paper)"),
)

METHODS: dict[str, MethodSpec] = {s.key: s for s in _SPECS}

# Figure 5's K = 7 point is the main ULTRA run (the same settings), not a second job.
TABLES: dict[str, list[str]] = {
    "table1": ["random", "a3c", "diayn", "curiosity", "ultra"],
    "table2": ["a3c", "a3c_random_gen", "a3c_handcrafted_gen", "ultra", "ultra_no_hier", "ultra_no_meta",
               "ultra_no_adv"],
    "fig3": ["random", "a3c", "diayn", "curiosity", "ultra"],
    "fig5": ["ultra_k4", "ultra_k5", "ultra_k6", "ultra", "ultra_k8", "ultra_k9", "ultra_k10"],
}
# Beyond the paper (ours only, no paper number): what Algorithm 1's changes bought, θ fine-tuned
# at meta-test, and the ceiling of the frozen-option design, beside the rows they bound (ULTRA's
# frozen θ) and A3C.
BEYOND_PAPER: tuple[str, ...] = ("ultra_first", "ultra_finetune", "handwritten", "handwritten_blind")
"""Keys of the rows beyond the paper: the report shows them in a table of their own (ours only),
beside the A3C and ULTRA rows when those ran too."""
TABLES["beyond"] = ["a3c", "ultra", *BEYOND_PAPER]
TABLES["ceiling"] = ["a3c", "ultra", "handwritten", "handwritten_blind"]
TABLES["all"] = list(dict.fromkeys(TABLES["table1"] + TABLES["table2"] + TABLES["fig5"] + TABLES["beyond"]))
# Its own sweep (``ultra-lite reproduce pixels``), not part of "all": the perception ablation.
TABLES["pixels"] = ["a3c_pixels", "ultra_pixels"]
PIXEL_ROWS: dict[str, str] = {"A3C from pixels": "A3C (learn from scratch)", "ULTRA from pixels": "ULTRA"}
"""The perception ablation's rows -> the row on features they are compared with."""


def meta_test_trains(spec: MethodSpec) -> list[str]:
    """What meta-testing trains for ``spec``: ``[]`` (Random), ``["master"]`` (θ frozen: ULTRA and
    its kin), ``["master", "theta"]`` (θ fine-tuned or learned from scratch at the same learning
    rate as A3C's). A flat policy's "master" is its goal embedding, its θ the rest of the network."""
    return list(spec.meta_testing.trains)


def get_method(key: str) -> MethodSpec:
    """The spec of ``key``; an unknown key is a ``ValueError`` listing the valid ones."""
    try:
        return METHODS[key]
    except KeyError:
        raise ValueError(f"method {key!r} is not registered; valid methods: {', '.join(METHODS)}") from None


def methods_for(table: str) -> list[str]:
    """The method keys a table or figure needs (``table1``, ``table2``, ``fig3``, ``fig5``, ``ceiling``,
    ``all``, ``pixels``)."""
    try:
        return list(TABLES[table])
    except KeyError:
        raise ValueError(f"table {table!r} is not known; valid tables: {', '.join(TABLES)}") from None


def method_by_name(name: str) -> MethodSpec:
    """The spec whose paper row label is ``name``."""
    for s in _SPECS:
        if s.name == name:
            return s
    raise ValueError(f"no method is labelled {name!r}; labels: {', '.join(s.name for s in _SPECS)}")
