"""Inputs nested too deep, and YAML's Unicode line breaks, through the CLI.

Every reader refuses a value nested deeper than ``MAX_NESTING`` levels as
``FILE:LINE:COL: nesting deeper than N levels`` (exit 2), located at the
bracket, node or tag that opens the first level too many, however deep the
file goes (100,000 levels was a ``RecursionError``, "internal error").

NEL, LS and PS (U+0085, U+2028, U+2029) are line breaks to YAML 1.1 and to
PyYAML's reader and scanner (``yaml/reader.py`` counts a line at
``'\\n\\x85\\u2028\\u2029'``, ``yaml/scanner.py`` ends a comment there) but
"non-break characters" to YAML 1.2 (§5.4, "Line Break Characters") and
to text editors, which count lines at LF and CR only.
"""

import json

import pytest

from pkmcli.limits import MAX_NESTING

from helpers import ROBOTS, run

TOO_DEEP = f"nesting deeper than {MAX_NESTING} levels"
DEEP = 100_000


def refused(r, where: str) -> None:
    """``r`` is the located nesting error at ``where`` (FILE:LINE:COL), exit 2."""
    assert r.exit_code == 2, r.output
    assert r.stderr.strip() == f"{where}: {TOO_DEEP}"
    assert "Traceback" not in r.output and "internal error" not in r.output


# --- JSON: pkm check's baseline, pkm plot's JSON lines, map --resume --------

def test_a_baseline_nested_100000_deep_is_located(tmp_path):
    base = tmp_path / "deep.json"
    base.write_text("[" * DEEP + "]" * DEEP)
    # the 65th bracket opens level 65
    refused(run("check", ROBOTS / "delta.yaml", "--baseline", base), f"{base}:1:{MAX_NESTING + 1}")


def test_a_baseline_nested_on_a_later_line_is_located_there(tmp_path):
    doc = json.loads((ROBOTS / "baselines" / "delta.json").read_text())
    text = json.dumps(doc, indent=1)
    # brackets inside strings do not nest
    text = text.replace('"format"', '"note": "' + "[{" * 100 + '",\n "deep": ' + "[" * 80 + "]" * 80 + ',\n "format"', 1)
    base = tmp_path / "base.json"
    base.write_text(text)
    head = ' "deep": '
    line = next(k for k, li in enumerate(text.split("\n"), 1) if li.startswith(head))
    # level 1 is the document's object: the 64th '[' after the key opens level 65
    refused(run("check", ROBOTS / "delta.yaml", "--baseline", base), f"{base}:{line}:{len(head) + MAX_NESTING}")


def test_a_baseline_at_the_limit_is_not_refused_for_nesting(tmp_path):
    base = tmp_path / "base.json"
    base.write_text("[" * MAX_NESTING + "]" * MAX_NESTING)
    r = run("check", ROBOTS / "delta.yaml", "--baseline", base)
    assert r.exit_code == 2 and "not a pkm check baseline" in r.stderr and TOO_DEEP not in r.stderr


def test_a_map_json_line_nested_too_deep_is_located(tmp_path):
    rows = tmp_path / "map.jsonl"
    head = '{"x": '
    rows.write_text('{"x": 0.0, "y": 0.0, "z": -1.0, "status": "ok"}\n' + head + "[" * DEEP + "]" * DEEP + "}\n")
    refused(run("plot", rows, "-o", tmp_path / "p.png"), f"{rows}:2:{len(head) + MAX_NESTING}")


def test_a_resumed_json_lines_map_nested_too_deep_is_refused_where_it_is(tmp_path):
    # a map of this very run whose first row was replaced by JSON nested
    # deeper than any parser should recurse, with well-formed rows after
    # it: damage, not an interrupted write (docs/analyses.md, maps)
    out = tmp_path / "map.jsonl"
    args = ("map", ROBOTS / "delta.yaml", "--line", "0,0,-1", "0.1,0.1,-1.1", "--count", "3", "-o", out)
    assert run(*args).exit_code == 0
    lines = out.read_text().splitlines(keepends=True)
    out.write_text("[" * DEEP + "]" * DEEP + "\n" + "".join(lines[1:]))
    r = run(*args, "--resume")
    assert r.exit_code == 2 and f"{out}:1: a damaged row amid well-formed ones" in r.stderr
    assert "internal error" not in r.stderr and "Traceback" not in r.stderr


# --- YAML robot files ---------------------------------------------------------

def _validate(tmp_path, text: str):
    p = tmp_path / "robot.yaml"
    p.write_text(text, encoding="utf-8")
    return p, run("validate", p)


def test_deep_flow_yaml_is_located(tmp_path):
    p, r = _validate(tmp_path, "name: x\nbodies: " + "[" * DEEP + "]" * DEEP + "\n")
    # level 1 is the document's mapping, level 2 the first '[' (column 9)
    refused(r, f"{p}:2:{9 + MAX_NESTING - 1}")


def test_deep_block_sequences_are_located(tmp_path):
    p, r = _validate(tmp_path, "name: x\nbodies:\n  " + "- " * DEEP + "1\n")
    refused(r, f"{p}:3:{3 + 2 * (MAX_NESTING - 1)}")


def test_deep_block_mappings_are_located(tmp_path):
    # key k<i> on line 3 + i opens level i + 2
    text = "name: x\nbodies:\n" + "".join(" " * (i + 1) + f"k{i}:\n" for i in range(100)) + " " * 101 + "1\n"
    p, r = _validate(tmp_path, text)
    i = MAX_NESTING - 1
    refused(r, f"{p}:{3 + i}:{i + 2}")


def test_aliases_of_aliases_nest_and_are_located_at_the_alias(tmp_path):
    # each line nests the previous one a level deeper: a<i> has i + 1 levels
    lines = ["name: x", "a0: &a0 [1]"] + [f"a{i}: &a{i} [*a{i - 1}]" for i in range(1, 5000)]
    p, r = _validate(tmp_path, "\n".join(lines) + "\n")
    i = MAX_NESTING - 1  # under the document's mapping, a<i> reaches level i + 2
    refused(r, f"{p}:{2 + i}:{len(f'a{i}: &a{i} [') + 1}")


def test_an_alias_inside_its_own_anchor_is_located_at_the_alias(tmp_path):
    p, r = _validate(tmp_path, "name: x\na: &a [1, *a]\n")
    refused(r, f"{p}:2:11")


def test_yaml_at_the_limit_is_not_refused_for_nesting(tmp_path):
    # the document's mapping and 63 lists: 64 levels
    p, r = _validate(tmp_path, "name: x\nbodies: " + "[" * (MAX_NESTING - 1) + "]" * (MAX_NESTING - 1) + "\n")
    assert r.exit_code == 2 and TOO_DEEP not in r.stderr and "bodies" in r.stderr


# --- URDF XML -----------------------------------------------------------------

def test_deep_urdf_elements_are_located(tmp_path):
    p = tmp_path / "deep.urdf"
    # a '<' and '>' in a comment and an attribute value are no tags
    p.write_text('<?xml version="1.0"?>\n<!-- <not a tag> -->\n<robot name="r">\n'
                 '  <link name="a" note="a &lt; b > c">\n' + "<g>" * DEEP + "</g>" * DEEP + "\n  </link>\n</robot>\n")
    # robot is level 1, link 2, the first <g> 3: the 63rd <g> opens level 65
    refused(run("validate", p), f"{p}:5:{1 + 3 * (MAX_NESTING - 2)}")


def test_a_urdf_at_the_limit_is_not_refused_for_nesting(tmp_path):
    p = tmp_path / "deep.urdf"
    # robot, link and visual are 3 levels; what a <visual> holds is not pkm's
    p.write_text('<robot name="r"><link name="a"><visual>' + "<g>" * (MAX_NESTING - 3) + "</g>" * (MAX_NESTING - 3)
                 + "</visual></link></robot>\n")
    r = run("validate", p)
    assert r.exit_code == 0, r.stderr


def test_deep_yaml_in_a_urdf_is_located_at_the_files_line(tmp_path):
    text = (ROBOTS / "delta.urdf").read_text()
    start = text.index("<![CDATA[", text.index("<pkm:structure")) + len("<![CDATA[")
    text = text[:start] + "\nextra: " + "[" * DEEP + "]" * DEEP + text[start:]
    p = tmp_path / "deep.urdf"
    p.write_text(text)
    line = text[:start].count("\n") + 2
    refused(run("validate", p), f"{p}:{line}:{len('extra: ') + MAX_NESTING}")


# --- Unicode line breaks in YAML comments ---------------------------------------

BREAKS = pytest.mark.parametrize("char", ["\u2028", "\u2029", "\x85"], ids=["LS", "PS", "NEL"])


def _with_comment(char: str, extra: str = "") -> tuple[str, int]:
    """robots/delta.yaml with a comment holding ``char`` on its ``name:``
    line (and what follows it looks like YAML: a break would make it a
    bad line), and ``extra`` two lines below; and that line's number."""
    lines = (ROBOTS / "delta.yaml").read_text(encoding="utf-8").split("\n")
    i = next(k for k, li in enumerate(lines) if li.startswith("name:"))
    lines[i] += f"  # a note{char}  bodies: [ still the comment"
    if extra:
        lines.insert(i + 2, extra)
    return "\n".join(lines), i + 3


@BREAKS
def test_a_comment_with_a_unicode_line_break_is_a_comment(tmp_path, char):
    text, _ = _with_comment(char)
    p = tmp_path / "delta.yaml"
    p.write_text(text, encoding="utf-8")
    assert run("validate", p).exit_code == 0
    args = ("--tcp", "0.1,-0.05,-1.05", "--wrench", "0,0,-200,0,0,0", "--format", "json")
    with_it = run("solve", p, *args)
    without = run("solve", ROBOTS / "delta.yaml", *args)
    assert with_it.exit_code == 0, with_it.stderr
    assert json.loads(with_it.stdout) == json.loads(without.stdout)


@BREAKS
def test_an_error_after_such_a_comment_is_on_the_editors_line(tmp_path, char):
    text, line = _with_comment(char, "bogus_key: 1")
    p = tmp_path / "delta.yaml"
    p.write_text(text, encoding="utf-8")
    r = run("validate", p)
    assert r.exit_code == 2
    assert r.stderr.strip() == f"{p}:{line}:1: bogus_key: unknown key 'bogus_key'"


@BREAKS
def test_a_unicode_line_break_in_a_value_is_a_character(tmp_path, char):
    # YAML 1.2 §5.4: a non-break character, part of the scalar; the error
    # two lines below is on its editor's line
    text = f'name: "the{char}Delta"\nbogus: 1\n'
    p, r = _validate(tmp_path, text)
    assert f"{p}:2:1: bogus: unknown key 'bogus'" in r.stderr
    from pkmcli.io.yaml_source import parse_yaml

    assert parse_yaml(text, "t")[0]["name"] == f"the{char}Delta"


# --- size: every worst case just under the file cap is refused, located, fast --
#
# A resource guard, not a benchmark: each file of nearly MAX_FILE_BYTES is
# refused (exit 2, located, naming the limit) in a fresh interpreter within
# a generous 10 s of wall time and 500 MB of peak memory (it was 40 s and
# more -- 113 s for a flow list -- and up to 2.5 GB before).

import subprocess  # noqa: E402
import sys  # noqa: E402

from pkmcli import limits  # noqa: E402

CAP = limits.MAX_FILE_BYTES - 4096
_GROUND = "bodies:\n  g: {type: ground, points: {o: [0, 0, 0]}}\n"


def _fill(head: str, unit: str, tail: str = "") -> str:
    """``head``, then ``unit`` repeated to nearly the file cap, then ``tail``."""
    return head + unit * ((CAP - len(head) - len(tail)) // len(unit)) + tail


def _numbered(head: str, unit: str) -> str:
    """``head`` and ``unit.format(i)`` for i = 0, 1, ... to nearly the cap."""
    n = (CAP - len(head)) // len(unit.format(10**6))
    return head + "".join(unit.format(10**6 + i) for i in range(n))


WORST = {
    "flow list": (lambda: _fill("name: x\nbodies: [", "1, ", "1]\n"), limits.MAX_NODES),
    "block list": (lambda: _fill("name: x\nbodies:\n", "- 1\n"), limits.MAX_NODES),
    "small mappings": (lambda: _fill("name: x\nbodies:\n", "- {a: 1}\n"), limits.MAX_NODES),
    "bodies": (lambda: _numbered(_GROUND, "  b{}: {{type: rigid, points: {{p: [0, 0, 0]}}}}\n"), limits.MAX_NODES),
    "instances": (lambda: _numbered("templates: {t: {bodies: {l: {type: rigid, points: {p: [0, 0, 0]}}}}}\n"
                                    + _GROUND + "instances:\n", "  i{}: {{template: t}}\n"), limits.MAX_NODES),
    "joints": (lambda: _numbered(_GROUND + "joints:\n", "  j{}: {{type: fixed, between: [g.o, g.o]}}\n"),
               limits.MAX_NODES),
    "long string": (lambda: _fill("name: ", "x", "\nbodies: {}\n"), limits.MAX_TEXT),
    "many strings": (lambda: _fill("name: x\nbodies:\n", "- " + "x" * 100 + "\n"), limits.MAX_TEXT),
    "aliases": (lambda: _fill("name: x\na: &a [1, 2, 3, 4, 5, 6, 7, 8]\nbodies:\n", "- *a\n"), limits.MAX_NODES),
    "deep but allowed": (lambda: _fill("name: x\nbodies: [", "[" * 62 + "1" + "]" * 62 + ", ", "1]\n"),
                         limits.MAX_NODES),
    "expressions": (lambda: _numbered("bodies: {g: {type: ground}}\nparameters:\n",
                                      "  p{}: " + "+".join(["1"] * 499) + "\n"), limits.MAX_TEXT),
}

# a fresh interpreter runs `pkm validate FILE` as its only child and prints
# the child's wall time and peak memory (ru_maxrss of its children: KB)
_MEASURED = """
import resource, subprocess, sys, time
start = time.perf_counter()
pkm = "from pkmcli.cli.main import main; main()"
r = subprocess.run([sys.executable, "-c", pkm, "validate", sys.argv[1]], capture_output=True, text=True)
print(r.returncode, time.perf_counter() - start, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
print(r.stderr, end="")
"""


def _validate_measured(path) -> tuple[int, str, float, float]:
    """``pkm validate PATH`` in a fresh interpreter: exit code, its first
    message, wall seconds and peak memory (MB)."""
    r = subprocess.run([sys.executable, "-c", _MEASURED, str(path)], capture_output=True, text=True, timeout=120)
    head, message = (r.stdout.splitlines() + [""])[:2]
    code, seconds, kb = head.split()
    return int(code), message, float(seconds), int(kb) / 1024


@pytest.mark.parametrize("case", WORST)
def test_a_worst_case_under_the_cap_is_refused_quickly(tmp_path, case):
    make, limit = WORST[case]
    p = tmp_path / "worst.yaml"
    p.write_text(make())
    assert p.stat().st_size <= limits.MAX_FILE_BYTES
    code, message, seconds, mb = _validate_measured(p)
    assert code == 2 and message.startswith(f"{p}:") and f"more than {limit} " in message, message
    assert seconds < 10 and mb < 500, (seconds, mb)


def test_too_many_elements_in_a_beam_are_refused_before_the_solve(tmp_path):
    # 50 beams of 10,000 elements took 2.3 GB and ended in a MemoryError
    text = (ROBOTS.parent / "tests" / "golden" / "base.yaml").read_text()
    assert "z_axis: [0, 0, 1]}" in text
    p = tmp_path / "r.yaml"
    p.write_text(text.replace("z_axis: [0, 0, 1]}", "z_axis: [0, 0, 1], elements: 10000}"))
    r = run("solve", p, "--wrench", "100,0,0,0,0,0")
    assert r.exit_code == 2
    assert f"10000 elements in one beam: more than pkm's limit of {limits.MAX_ELEMENTS_PER_BEAM}" in r.stderr
    assert all(line.startswith(f"{p}:") for line in r.stderr.strip().splitlines()), r.stderr


@pytest.mark.parametrize("what, limit, make", [
    ("instances", limits.MAX_INSTANCES, lambda n: "templates: {t: {bodies: {}}}\n" + _GROUND + "instances:\n"
     + "".join(f"  i{i}: {{template: t}}\n" for i in range(n))),
    ("bodies", limits.MAX_BODIES, lambda n: _GROUND + "".join(f"  b{i}: {{type: rigid, points: {{p: [0, 0, 0]}}}}\n"
                                                              for i in range(n - 1))),
    ("joints", limits.MAX_JOINTS, lambda n: _GROUND + "joints:\n"
     + "".join(f"  j{i}: {{type: fixed, between: [g.o, g.o]}}\n" for i in range(n))),
    ("bodies", limits.MAX_BODIES, lambda n: "templates: {t: {bodies: {a: {type: rigid, points: {p: [0, 0, 0]}},"
     " b: {type: rigid, points: {p: [0, 0, 0]}}}}}\n" + _GROUND + "instances:\n"
     + "".join(f"  i{i}: {{template: t}}\n" for i in range(n // 2))),
])
def test_a_model_beyond_its_size_limits_is_a_located_usage_error(tmp_path, what, limit, make):
    p = tmp_path / "r.yaml"
    p.write_text(make(limit + 1))
    r = run("validate", p)
    assert r.exit_code == 2
    assert f": {what}: {limit + 1} {what}" in r.stderr and f"more than pkm's limit of {limit}" in r.stderr, r.stderr
    key_line = next(k for k, li in enumerate(p.read_text().splitlines(), 1) if li.startswith(f"{what}:"))
    assert f"{p}:{key_line}:1: {what}:" in r.stderr


# --- URDF elements -------------------------------------------------------------

def _urdf_with(tmp_path, old: str, new: str):
    text = (ROBOTS / "serial-arm.urdf").read_text()
    assert old in text
    p = tmp_path / "arm.urdf"
    p.write_text(text.replace(old, new, 1))
    return p, text[: text.index(old)].count("\n") + 1


@pytest.mark.parametrize("child, message", [
    ('<xi:include xmlns:xi="http://www.w3.org/2001/XInclude" href="other.urdf"/>',
     "unknown element <xi:include> in <link> (pkm does not process XInclude"),
    ('<ext:thing xmlns:ext="urn:other"/>', "unknown element <ext:thing> in <link>"),
    ("<stiffness k='1'/>", "unknown element <stiffness> in <link>"),
    ('<visual><xi:include xmlns:xi="http://www.w3.org/2001/XInclude" href="m.urdf"/></visual>',
     "unknown element <xi:include> in <visual>"),
])
def test_a_foreign_element_in_a_link_is_a_located_error(tmp_path, child, message):
    link = '<link name="upper_arm"/>'
    p, line = _urdf_with(tmp_path, link, '<link name="upper_arm">\n    ' + child + "</link>")
    r = run("validate", p)
    assert r.exit_code == 2 and r.stderr.startswith(f"{p}:{line + 1}:1: links.") and message in r.stderr, r.stderr


@pytest.mark.parametrize("tag", ["joint", "loop_joint"])
def test_a_foreign_element_in_a_joint_is_a_located_error(tmp_path, tag):
    text = (ROBOTS / "delta.urdf").read_text()
    start = text.index(f"<{tag} ")
    head = text[start:text.index(">", start) + 1]
    p = tmp_path / "delta.urdf"
    p.write_text(text.replace(head, head + '<xi:include xmlns:xi="http://www.w3.org/2001/XInclude" href="x"/>', 1))
    line = text[:start].count("\n") + 1
    r = run("validate", p)
    assert r.exit_code == 2 and r.stderr.startswith(f"{p}:{line}:1: joints.") and f"in <{tag}>" in r.stderr, r.stderr


def test_ignored_standard_elements_stay_accepted(tmp_path):
    p, _ = _urdf_with(tmp_path, '<link name="upper_arm"/>', '<link name="upper_arm"><visual><geometry>'
                      "<box size='1 1 1'/></geometry></visual><inertial><mass value='1'/></inertial></link>")
    p.write_text(p.read_text().replace("</robot>", "<gazebo><plugin name='p'><any/></plugin></gazebo>"
                                                   "<material name='m'/></robot>"))
    assert run("validate", p).exit_code == 0


def test_a_urdf_of_too_many_elements_is_refused_before_lxml_builds_them(tmp_path):
    p = tmp_path / "many.urdf"
    p.write_text('<robot name="r"><link name="a"><visual>' + "<g/>" * (limits.MAX_XML_ELEMENTS + 10)
                 + "</visual></link></robot>\n")
    r = run("validate", p)
    col = len('<robot name="r"><link name="a"><visual>') + 4 * (limits.MAX_XML_ELEMENTS - 3) + 1
    assert r.exit_code == 2 and r.stderr.strip() == (f"{p}:1:{col}: more than {limits.MAX_XML_ELEMENTS} elements "
                                                    "in the file (pkm's limit)"), r.stderr
