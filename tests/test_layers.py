"""Imports only go down the layers of docs/design.md: every ``import`` of every module of the
package is parsed (ast, so imports inside functions count too) and checked against the table
below. A new upward import fails here with the module, the line and the rule it breaks."""

from __future__ import annotations

import ast
from pathlib import Path

import ultra_lite

PACKAGE = Path(ultra_lite.__file__).parent

ORDER = ("world", "render", "perception", "envs", "agents", "runs", "algos", "viz", "experiments")
"""The layers from the bottom. ``runs`` (run directories, checkpoints, seeding) sits below the
algorithms that write runs. ``viz`` sits beside ``experiments``: both read what the algorithms
make; ``experiments`` may draw with ``viz`` (the sweep's figures), ``viz`` never imports
``experiments`` (it reads their files)."""

BASE = {"configs", "provenance", "records", "stats"}
"""Modules that import nothing of ``ultra_lite`` and that every layer may import."""

TOP = {"cli", "exercises"}
"""May import every layer; nothing of the library imports them."""

KNOWN_EXCEPTIONS: dict[tuple[str, str], str] = {}
"""(importing module, imported module) -> why it is allowed for now. A stale entry fails too."""


def layer_of(module: str) -> str | None:
    parts = module.split(".")
    if parts[0] != "ultra_lite":
        return None
    return parts[1] if len(parts) > 1 else "ultra_lite"


def module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports_of(path: Path, source: str | None = None) -> list[tuple[int, str]]:
    """``(line, module)`` of every import in the file (or in ``source``, as if it were that file),
    relative ones resolved."""
    name = module_name(path)
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    out = []
    for node in ast.walk(ast.parse(path.read_text() if source is None else source, str(path))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module
            # ``from pkg import sub`` imports the submodule pkg.sub
            for a in node.names:
                sub = f"{mod}.{a.name}"
                out.append((node.lineno, sub if (PACKAGE.parent / Path(*sub.split("."))).with_suffix(".py").exists()
                            or (PACKAGE.parent / Path(*sub.split("."))).is_dir() else mod))
    return out


def allowed(src: str, dst: str) -> bool:
    if src == dst or dst in BASE or src in TOP:
        return True
    if src == "ultra_lite":  # the package root registers the envs with Gymnasium
        return dst == "envs"
    if src in BASE or dst in TOP or dst == "ultra_lite":
        return False
    return ORDER.index(dst) < ORDER.index(src)


def test_every_layer_is_known():
    layers = {layer_of(module_name(p)) for p in PACKAGE.rglob("*.py")}
    assert layers <= set(ORDER) | BASE | TOP | {"ultra_lite"}, layers - (set(ORDER) | BASE | TOP | {"ultra_lite"})


def test_imports_only_go_down():
    bad, used = [], set()
    for path in sorted(PACKAGE.rglob("*.py")):
        src_mod = module_name(path)
        src = layer_of(src_mod)
        for line, dst_mod in imports_of(path):
            dst = layer_of(dst_mod)
            if dst is None or allowed(src, dst):
                continue
            key = next((k for k in KNOWN_EXCEPTIONS if src_mod == k[0] and dst_mod.startswith(k[1])), None)
            if key is not None:
                used.add(key)
                continue
            bad.append(f"{path.relative_to(PACKAGE.parent)}:{line}: {src} imports {dst_mod} ({dst} is not below {src})")
    assert not bad, "upward imports (docs/design.md, 'Layers'):\n" + "\n".join(bad)
    stale = set(KNOWN_EXCEPTIONS) - used
    assert not stale, f"these known exceptions no longer occur; remove them from KNOWN_EXCEPTIONS: {sorted(stale)}"


def test_the_check_sees_an_upward_import():
    """The parser resolves relative and function-level imports (else the test above could not fail)."""
    source = "from .lattice import GRID\n\ndef f():\n    from ..envs import core\n    import ultra_lite.viz.plots\n"
    found = imports_of(PACKAGE / "world" / "scene.py", source)
    assert found == [(1, "ultra_lite.world.lattice"), (4, "ultra_lite.envs.core"), (5, "ultra_lite.viz.plots")]
    assert [allowed("world", layer_of(m)) for _, m in found] == [True, False, False]
    assert not allowed("world", "envs") and not allowed("viz", "experiments") and allowed("experiments", "viz")
    assert not allowed("perception", "agents") and allowed("cli", "experiments") and not allowed("stats", "world")
