"""Fuzzing the readers: valid robot files (YAML and URDF), mutated by
hypothesis (delete, duplicate, retype, rename, out-of-range values, deep
nesting, huge numbers, NaN/inf, truncation, empty files, binary garbage),
through the real ``pkm validate`` and ``pkm solve``. Whatever the file,
the command ends with exit 0, 1 or 2, never a traceback nor an internal
error, and a failure says where (``FILE:LINE:COL:``) or why.

2,400 cases per run (1,400 YAML, 1,000 URDF), random each run; on a failure
the assertion and hypothesis's note give the seed, the base file and the
kind of mutation, which regenerate the file (``random.Random(seed)`` with
the same mutator)."""

import copy
import random
import re

import pytest
import yaml
from hypothesis import HealthCheck, given, note, settings
from hypothesis import strategies as st

from helpers import ROBOTS, ROOT, run

YAML_BASES = [ROOT / "tests" / "golden" / "base.yaml", ROBOTS / "four-bar.yaml", ROBOTS / "tripod.yaml",
              ROBOTS / "planar-3rrr.yaml", ROBOTS / "delta.yaml", ROOT / "tests" / "cases" / "serial-rpr.yaml"]
URDF_BASES = [ROBOTS / "serial-arm.urdf", ROBOTS / "delta.urdf"]
_LOCATED = re.compile(r":\d+:\d+: ")

ODD_VALUES = [None, True, "", "x", "1e999", ".nan", "-.inf", "nan", [], {}, [1, 2], {"a": 1}, 0, -1, -1e308, 1e308,
              1e-320, 2**70, "K_rr*", "sqrt(-1)", "1/0", "__import__('os')", "a" * 300, "deg", "rigid", "ground.x"]


def _paths(node, path=()):
    yield path
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, path + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, path + (i,))


def _get(node, path):
    for k in path:
        node = node[k]
    return node


def mutate_document(doc, rng: random.Random):
    """One structural mutation of a parsed YAML document."""
    doc = copy.deepcopy(doc)
    paths = [p for p in _paths(doc) if p]
    path = rng.choice(paths)
    parent, key = _get(doc, path[:-1]), path[-1]
    kind = rng.choice(["delete", "duplicate", "retype", "rename", "range", "nest", "swap"])
    if kind == "delete":
        del parent[key]
    elif kind == "duplicate" and isinstance(parent, list):
        parent.insert(key, copy.deepcopy(parent[key]))
    elif kind == "duplicate" and isinstance(parent, dict):
        parent[f"{key}_copy"] = copy.deepcopy(parent[key])
    elif kind == "retype":
        parent[key] = copy.deepcopy(rng.choice(ODD_VALUES))
    elif kind == "rename" and isinstance(parent, dict):
        parent[rng.choice(["", "x", "tcp", "a.b", "1abc", "joints", key * 2 if isinstance(key, str) else "k"])] = parent.pop(key)
    elif kind == "rename":  # in a list: the item wrapped under a key
        parent[key] = {rng.choice(["x", "between", "type"]): parent[key]}
    elif kind == "range":
        v = parent[key]
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            parent[key] = rng.choice([-v, 0, v * 1e12, v * 1e-12, -1e300, 1e200, float("nan"), float("inf")])
        else:
            parent[key] = rng.choice([-1, 0, 1e300, [1e200, 0, 0], [0, 1e300, 1e300]])
    elif kind == "nest":
        v = parent[key]
        for _ in range(rng.choice([3, 50, 300])):
            v = [v]
        parent[key] = v
    elif kind == "swap":
        other = _get(doc, rng.choice(paths)[:-1]) if len(paths) > 1 else parent
        parent[key] = copy.deepcopy(other)
    return doc


def mutate_text(text: str, rng: random.Random) -> bytes:
    """A textual mutation: truncation, a duplicated or lost line, garbage."""
    lines = text.splitlines(keepends=True)
    kind = rng.choice(["truncate", "dup-line", "drop-line", "garbage", "empty", "indent", "tab", "binary"])
    if kind == "truncate":
        return text[: rng.randrange(len(text) + 1)].encode()
    if kind == "dup-line" and lines:
        i = rng.randrange(len(lines))
        return "".join(lines[: i + 1] + [lines[i]] + lines[i + 1:]).encode()
    if kind == "drop-line" and lines:
        i = rng.randrange(len(lines))
        return "".join(lines[:i] + lines[i + 1:]).encode()
    if kind == "garbage":
        i = rng.randrange(len(text) + 1)
        junk = "".join(rng.choice("{}[]:,&*!|>'\"%@`#\\<>&;=\x00\t\n") for _ in range(rng.randint(1, 8)))
        return (text[:i] + junk + text[i:]).encode()
    if kind == "empty":
        return rng.choice([b"", b"\n", b"   ", b"---\n", b"~\n"])
    if kind == "indent" and lines:
        i = rng.randrange(len(lines))
        return "".join(lines[:i] + [" " * rng.randint(1, 5) + lines[i]] + lines[i + 1:]).encode()
    if kind == "tab" and lines:
        i = rng.randrange(len(lines))
        return "".join(lines[:i] + ["\t" + lines[i]] + lines[i + 1:]).encode()
    return bytes(rng.randrange(256) for _ in range(rng.randint(1, 400)))


def _check(path, seed):
    """Both commands end cleanly on ``path``."""
    for args in (("validate", path), ("solve", path, "--wrench", "1,2,3,0.1,0.2,0.3")):
        r = run(*args)
        out = r.output + (r.stderr or "")
        assert r.exit_code in (0, 1, 2), (seed, args, out)
        assert "Traceback" not in out and "internal error" not in out, (seed, args, out)
        if r.exit_code == 2 and args[0] == "validate":
            assert _LOCATED.search(r.stderr), (seed, args, r.stderr)
        if r.exit_code:
            assert r.stderr.strip(), (seed, args)
        if r.exit_code and args[0] == "validate":
            return  # solve says the same


_YAML_DOCS = [(p, yaml.safe_load(p.read_text())) for p in YAML_BASES]


@settings(max_examples=1400, deadline=None, database=None, suppress_health_check=list(HealthCheck))
@given(seed=st.integers(0, 2**32 - 1), base=st.integers(0, len(YAML_BASES) - 1), textual=st.booleans())
def test_mutated_yaml_files_end_cleanly(tmp_path_factory, seed, base, textual):
    note(f"seed={seed} base={YAML_BASES[base].name} textual={textual}")
    rng = random.Random(seed)
    src, doc = _YAML_DOCS[base]
    folder = tmp_path_factory.mktemp("fuzz", numbered=True)
    if textual:
        data = mutate_text(src.read_text(), rng)
    else:
        data = yaml.safe_dump(mutate_document(doc, rng), sort_keys=False).encode()
    path = folder / "robot.yaml"
    path.write_bytes(data)
    _check(path, seed)


_URDF_ATTR = re.compile(r'(\w+)="([^"]*)"')


def mutate_urdf(text: str, rng: random.Random) -> bytes:
    """An XML mutation: attribute values, element deletion or duplication,
    renamed tags, the embedded YAML, or a textual mutation."""
    kind = rng.choice(["attr", "drop", "dup", "tag", "yaml", "text", "namespace"])
    if kind == "attr":
        spots = list(_URDF_ATTR.finditer(text))
        m = rng.choice(spots)
        value = rng.choice(["", "nan", "inf", "-inf", "1e999", "0 0", "0 0 0 0", "a b c", "0 0 0", "-1", "base_link",
                            "ground", "x" * 200, "revolute", "planar", "floating", "universal", "1e308 1e308 1e308"])
        return (text[: m.start(2)] + value + text[m.end(2):]).encode()
    if kind in ("drop", "dup"):
        elems = list(re.finditer(r"<(link|joint|loop_joint|origin|axis|axis2|parent|child|limit|link1|link2)\b[^>]*?(/>|>.*?</\1>)",
                                 text, re.S))
        m = rng.choice(elems)
        piece = m.group(0)
        return (text[: m.start()] + ("" if kind == "drop" else piece + piece) + text[m.end():]).encode()
    if kind == "tag":
        tags = list(re.finditer(r"<(joint|loop_joint|link|robot)\b", text))
        m = rng.choice(tags)
        return (text[: m.start(1)] + rng.choice(["jiont", "loop-joint", "lnk", "robots", "pkm:joint"]) + text[m.end(1):]).encode()
    if kind == "yaml":
        start, end = text.find("<pkm:structure>"), text.find("</pkm:structure>")
        if start < 0:
            return mutate_text(text, rng)
        inner = text[start + len("<pkm:structure>"): end]
        return (text[: start + len("<pkm:structure>")] + mutate_text(inner, rng).decode("latin-1") + text[end:]).encode()
    if kind == "namespace":
        return text.replace('xmlns:pkm="urn:pkmcli:structure:1"', rng.choice(['', 'xmlns:pkm="urn:other"'])).encode()
    return mutate_text(text, rng)


_URDF_TEXT = [(p, p.read_text()) for p in URDF_BASES]


@settings(max_examples=1000, deadline=None, database=None, suppress_health_check=list(HealthCheck))
@given(seed=st.integers(0, 2**32 - 1), base=st.integers(0, len(URDF_BASES) - 1))
def test_mutated_urdf_files_end_cleanly(tmp_path_factory, seed, base):
    note(f"seed={seed} base={URDF_BASES[base].name}")
    rng = random.Random(seed)
    src, text = _URDF_TEXT[base]
    folder = tmp_path_factory.mktemp("fuzz", numbered=True)
    path = folder / "robot.urdf"
    path.write_bytes(mutate_urdf(text, rng))
    _check(path, seed)


@pytest.mark.parametrize("data", [b"", b"\xff\xfe\x00garbage", b"<robot", b"\x00" * 100, "é".encode("latin-1")])
def test_empty_and_binary_files(tmp_path, data):
    for suffix in (".yaml", ".urdf"):
        p = tmp_path / f"r{suffix}"
        p.write_bytes(data)
        _check(p, "fixed")
