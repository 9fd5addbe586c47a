"""URDF robot files: the single adapter to yourdfpy.

A URDF describes a tree of links and joints, and no stiffness. pkmcli reads
the tree with yourdfpy and adds two things by extension:

* **loop closures**, as ``<loop_joint>`` elements (the shape read by Isaac
  Sim's URDF importer and Drake's older parser)::

    <loop_joint name="J" type="revolute|spherical|universal|prismatic|fixed">
      <link1 link="A" xyz="..." rpy="..."/>
      <link2 link="B" xyz="..." rpy="..."/>
      <axis xyz="..."/>            <!-- in the joint frame on link1 -->
      <axis2 xyz="..."/>           <!-- universal: in the frame on link2 -->
    </loop_joint>

* **structural data** -- materials, sections, which links are flexible and
  their beams, joint and actuator stiffness, actuated joints, TCP, task
  coordinates -- as YAML, either inside the URDF in the element
  ``<pkm:structure xmlns:pkm="urn:pkmcli:structure:1">`` or in a YAML
  sidecar file with the key ``urdf: FILE.urdf`` (the sidecar's keys are
  merged over the URDF's own). Its keys are those of a YAML robot file,
  except that bodies are the URDF's ``links`` and joints are named after
  the URDF's (tree and loop) joints:

  .. code-block:: yaml

    units: {length: m, force: N, angle: deg}
    materials: {steel: {E: 210e9, G: 80e9}}
    sections: {tube: {shape: circular_tube, outer_diameter: 0.06, wall: 0.004}}
    links:
      arm:                         # a URDF link
        type: flexible             # rigid by default; the root is the ground
        points: {tip: [0.5, 0, 0]} # extra points, in the link's frame
        beams: [{between: [shoulder, tip], section: tube, material: steel}]
    joints:
      elbow: {stiffness: {ry: 2e4}, reference: 0, y_axis: [0, 0, 1]}
    tcp: tool.tip
    actuated: [shoulder]
    task: [x, y, z]

The result is the document of an equivalent YAML robot file (one model, two
readers): every link is a body whose points are the origins of the joints
it takes part in (named after the joint, or the link's own point at the
same place) and its own points, all in world coordinates of the URDF's
zero configuration; every joint joins the two bodies at its point, axes in
world coordinates. Vectors of the structural data (points, ``z_axis``,
``y_axis``) are in the frame of their link (a joint's: its first link's).
Problems are located: URDF elements by ``element.sourceline``, structural
data by its own YAML line.
"""

from __future__ import annotations

import io
import re
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from pkmcli.errors import InputError, Location, Problem, did_you_mean
from pkmcli.io.yaml_source import SourceMap, parse_yaml
from pkmcli.limits import MAX_BODIES, MAX_DECIMAL_DIGITS, MAX_JOINTS

NAMESPACE = "urn:pkmcli:structure:1"
STRUCTURE_TAG = f"{{{NAMESPACE}}}structure"
#: Keys of the structural data (a robot file's, links instead of bodies).
STRUCTURE_KEYS = ("name", "description", "units", "parameters", "materials", "sections", "links", "joints",
                  "loads", "tcp", "outputs", "actuated", "task")
LINK_KEYS = ("type", "points", "beams")
JOINT_KEYS = ("stiffness", "reference", "axis", "y_axis")
_TREE_TYPES = {"revolute": "revolute", "continuous": "revolute", "prismatic": "prismatic", "fixed": "fixed"}
_LOOP_TYPES = ("revolute", "spherical", "universal", "prismatic", "fixed")


def _where(file: str, el) -> Location:
    return Location(file, int(el.sourceline or 1), 1)


_DECIMAL = re.compile(r"^[-+]?([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][-+]?[0-9]{1,3})?$")


def _number(text: str) -> Fraction | None:
    """The exact value of a decimal number of bounded size, else None."""
    t = text.strip()
    if len(t) > MAX_DECIMAL_DIGITS or not _DECIMAL.match(t):
        return None
    x = Fraction(t)
    return x if abs(x) < Fraction(10) ** 300 else None


def _element_path(el) -> str:
    """The document path an element stands for in messages."""
    while el is not None and el.get("name") is None:
        el = el.getparent()
    if el is None:
        return ""
    return ("links." if el.tag == "link" else "joints.") + el.get("name")


def _vector(file: str, el, attr: str, default=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Three finite numbers of an attribute; InputError located at ``el``."""
    return np.array([float(x) for x in _decimals(file, el, attr, default)])


def _decimals(file: str, el, attr: str, default=(0.0, 0.0, 0.0)) -> tuple:
    """The three numbers of ``attr`` as exact fractions of their decimals
    (``default`` where ``el`` or the attribute is missing)."""
    if el is None or el.get(attr) is None:
        return tuple(Fraction(d) for d in default)
    text = el.get(attr)
    parts = text.split()
    values = [_number(x) for x in parts]
    if len(values) != 3 or any(v is None for v in values):
        shown = text if len(text) <= 60 else text[:57] + "..."
        raise InputError(Problem(_element_path(el) or attr, f"<{el.tag}> {attr}={shown!r}: expected three finite "
                                 "numbers of ordinary size", _where(file, el)))
    return tuple(values)


def _float(file: str, x: Fraction, el) -> float:
    """``x`` rounded to a double; InputError where it is out of range."""
    try:
        return float(x)
    except OverflowError:
        raise InputError(Problem(_element_path(el), "coordinates beyond floating point", _where(file, el))) from None


def rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    """URDF's fixed-axis roll, pitch, yaw: ``Rz(yaw) Ry(pitch) Rx(roll)``."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_-]*$")


def _plain_name(file: str, el, what: str) -> None:
    """pkmcli's names are plain (they are joined with dots: BODY.POINT)."""
    name = el.get("name")
    if not _NAME.match(name):
        raise InputError(Problem(f"{what}s.{name}".replace("loop joints", "joints"), f"{what} name {name!r}: pkmcli "
                                 "needs names of letters, digits, _ and -, not starting with a digit (rename it)",
                                 _where(file, el)))


def _new_name(file: str, el, seen: set, what: str) -> str:
    """The plain name of a new ``<link>``, ``<joint>`` or ``<loop_joint>``
    (``what``), not among ``seen``."""
    name = el.get("name")
    if not name:
        raise InputError(Problem(el.tag, f"a <{el.tag}> without a name", _where(file, el)))
    section = "links" if el.tag == "link" else "joints"
    if name in seen:
        raise InputError(Problem(f"{section}.{name}", f"{'link' if el.tag == 'link' else 'joint'} {name!r} is "
                                 "defined twice", _where(file, el)))
    _plain_name(file, el, what)
    return name


def _check_vectors(file: str, el, tags: tuple[str, ...]) -> None:
    """The ``xyz`` and ``rpy`` of these children of ``el`` are three finite
    numbers of ordinary size (located errors otherwise)."""
    for tag in tags:
        sub = el.find(tag)
        if sub is not None:
            for attr in ("xyz", "rpy"):
                _vector(file, sub, attr)


def _link_of(file: str, el, tag: str, links, what: str) -> str:
    """The known link a joint's ``<tag link="..."/>`` names."""
    name = el.get("name")
    sub = el.find(tag)
    link = None if sub is None else sub.get("link")
    if link is None:
        raise InputError(Problem(f"joints.{name}", f"{what} {name!r} needs <{tag} link=\"...\"/>", _where(file, el)))
    if link not in links:
        kind = f"{tag} link" if what == "joint" else "link"
        raise InputError(Problem(f"joints.{name}", f"{what} {name!r}: unknown {kind} {link!r}"
                                 + did_you_mean(link, list(links)), _where(file, sub)))
    return link


#: The children pkm reads of each element it reads (a child not listed is a
#: located error: pkm would otherwise ignore it without a word).
_CHILDREN = {
    "robot": ("link", "joint", "loop_joint", STRUCTURE_TAG, "material", "transmission", "gazebo", "sensor",
              "ros2_control"),
    "link": ("visual", "collision", "inertial"),
    "joint": ("origin", "parent", "child", "axis", "limit", "mimic", "calibration", "dynamics", "safety_controller"),
    "loop_joint": ("link1", "link2", "axis", "axis2"),
}
#: Standard URDF (and ROS 2 control) elements pkm ignores on purpose, with
#: all they hold (geometry, meshes, plugins): only other namespaces' elements
#: are refused in them.
_IGNORED = ("material", "transmission", "gazebo", "sensor", "ros2_control", "visual", "collision", "inertial",
            "calibration", "dynamics", "safety_controller")
_XINCLUDE = "{http://www.w3.org/2001/XInclude}"


def _shown(el) -> str:
    """An element's tag as written (``xi:include``, not ``{uri}include``)."""
    local = el.tag.rpartition("}")[2]
    return f"{el.prefix}:{local}" if el.prefix else local


def _foreign(file: str, el, parent) -> InputError:
    """The located error of an element pkm does not read where it stands."""
    if el.tag in ("loop_joint", "joint", "link"):
        return InputError(Problem(el.tag, f"<{el.tag}> must be a child of <robot>", _where(file, el)))
    hint = ""
    if el.tag.startswith(_XINCLUDE):
        hint = " (pkm does not process XInclude: write the included elements into the file)"
    elif el.tag.endswith("structure"):
        hint = f' (pkm\'s structural data is <pkm:structure xmlns:pkm="{NAMESPACE}"> in <robot>)'
    path = _element_path(parent) if parent.getparent() is not None else ""  # the robot's name is no path
    return InputError(Problem(path, f"unknown element <{_shown(el)}> in <{_shown(parent)}>{hint}", _where(file, el)))


def _check_elements(file: str, root) -> None:
    """Every element is one pkm reads (:data:`_CHILDREN`) or ignores on
    purpose (:data:`_IGNORED`, holding no other namespace's elements)."""
    for el in root.iter():
        parent = el.getparent()
        if not isinstance(el.tag, str) or parent is None or parent.tag == STRUCTURE_TAG:
            continue  # comments, processing instructions; the structure's YAML is checked with it
        ignored = any(a.tag in _IGNORED for a in el.iterancestors()) and not el.tag.startswith("{")
        if not ignored and el.tag not in _CHILDREN.get(parent.tag, ()):
            raise _foreign(file, el, parent)


def _check_tree(file: str, root) -> tuple[str, dict[str, Any], list]:
    """Our own checks of the ``<joint>`` tree (yourdfpy's validate() does
    not make them): known elements, known links, one parent per link, no
    cycle, one root, sizes within pkm's limits. Returns the root link, the
    link elements by name and the loop joints."""
    _check_elements(file, root)
    for tag, what, limit in (("link", "links", MAX_BODIES), ("joint", "joints", MAX_JOINTS)):
        found = root.findall(tag) + (root.findall("loop_joint") if tag == "joint" else [])
        if len(found) > limit:
            raise InputError(Problem("", f"{len(found)} {what}: more than pkm's limit of {limit} (see limits in "
                                     "the README)", _where(file, found[limit])))
    links = {}
    for el in root.findall("link"):
        links[_new_name(file, el, set(links), "link")] = el
    if not links:
        raise InputError(Problem("", "a URDF needs at least one <link>", _where(file, root)))
    parent_of: dict[str, tuple[str, Any]] = {}
    names = set()
    for el in root.findall("joint"):
        name = _new_name(file, el, names, "joint")
        names.add(name)
        ends = [_link_of(file, el, tag, links, "joint") for tag in ("parent", "child")]
        _check_vectors(file, el, ("origin", "axis"))
        limit = el.find("limit")
        if limit is not None:  # read and checked; the model itself has no joint limits
            bounds = [_number(limit.get(k, "0")) for k in ("lower", "upper")]
            if any(b is None for b in bounds) or bounds[0] > bounds[1]:
                raise InputError(Problem(f"joints.{name}", f"joint {name!r}: <limit lower upper> must be two numbers, "
                                         "lower ≤ upper", _where(file, limit)))
        axis = el.find("axis")
        if axis is not None and axis.get("xyz") is not None and not np.any(_vector(file, axis, "xyz")):
            raise InputError(Problem(f"joints.{name}", f"joint {name!r}: the axis is a zero vector", _where(file, axis)))
        parent, child = ends
        if child in parent_of:
            raise InputError(Problem(f"joints.{name}", f"link {child!r} has two parents (joints "
                                     f"{parent_of[child][1].get('name')!r} and {name!r}): a URDF is a tree; "
                                     "close loops with <loop_joint>", _where(file, el)))
        parent_of[child] = (parent, el)
    rooted: set[str] = set()  # links known to reach a root
    for start in links:  # a cycle: walking up never reaches a root
        walk = [start]
        on_walk = {start}
        link = start
        while link in parent_of and link not in rooted:
            link = parent_of[link][0]
            if link in on_walk:
                cycle = walk[walk.index(link):] + [link]
                el = parent_of[start][1]
                raise InputError(Problem(f"joints.{el.get('name')}", "the <joint>s form a loop ("
                                         + " → ".join(reversed(cycle)) + "); a URDF is a tree: close loops "
                                         "with <loop_joint>", _where(file, el)))
            walk.append(link)
            on_walk.add(link)
        rooted.update(walk)
    roots = [n for n in links if n not in parent_of]
    if len(roots) != 1:
        raise InputError(Problem("", f"a URDF tree has one root link; these links have no parent: {', '.join(roots)}",
                                 _where(file, links[roots[1]])))
    loops = []
    for el in root.findall("loop_joint"):
        name = _new_name(file, el, names, "loop joint")
        names.add(name)
        kind = el.get("type")
        if kind not in _LOOP_TYPES:
            raise InputError(Problem(f"joints.{name}", f"loop joint {name!r}: unknown type {kind!r}, expected one of "
                                     + ", ".join(_LOOP_TYPES) + did_you_mean(str(kind), list(_LOOP_TYPES)), _where(file, el)))
        for tag in ("link1", "link2"):
            _link_of(file, el, tag, links, "loop joint")
        if el.find("link1").get("link") == el.find("link2").get("link"):
            raise InputError(Problem(f"joints.{name}", f"loop joint {name!r} joins link "
                                     f"{el.find('link1').get('link')!r} to itself", _where(file, el)))
        _check_vectors(file, el, ("link1", "link2", "axis", "axis2"))
        loops.append(el)
    return roots[0], links, loops


def _structure(file: str, root, sidecar: tuple[dict, SourceMap] | None) -> tuple[dict, SourceMap]:
    """The structural data: the URDF's ``<pkm:structure>`` YAML with the
    sidecar's keys merged over it."""
    from pkmcli.io.robot_file import merge

    data: dict = {}
    source = SourceMap(file)
    found = root.findall(STRUCTURE_TAG)
    if len(found) > 1:
        raise InputError(Problem("", "more than one <pkm:structure> element", _where(file, found[1])))
    if found:
        el = found[0]
        if len(el):
            raise InputError(Problem("", "<pkm:structure> holds YAML text only: no elements or XML comments "
                                         "(write comments as YAML # comments)", _where(file, el[0])))
        shift = int(el.sourceline or 1) - 1
        try:
            parsed, smap = parse_yaml(el.text or "", file)
        except InputError as exc:  # located in the text: moved to the file's lines
            raise InputError([Problem(p.path, p.message, None if p.location is None else
                                      Location(file, p.location.line + shift, p.location.column))
                              for p in exc.problems]) from None
        if parsed is None:
            parsed = {}
        if not isinstance(parsed, dict):
            raise InputError(Problem("", "<pkm:structure> must hold a YAML mapping", _where(file, el)))
        for k, loc in list(smap.values.items()):
            smap.values[k] = Location(file, loc.line + shift, loc.column)
        for k, loc in list(smap.keys.items()):
            smap.keys[k] = Location(file, loc.line + shift, loc.column)
        data, source = parsed, smap
    if sidecar is not None:
        extra, extra_source = sidecar
        data = merge(data, {k: v for k, v in extra.items() if k != "urdf"})
        source.values.update(extra_source.values)
        source.keys.update(extra_source.keys)
    for key in data:
        if key not in STRUCTURE_KEYS:
            hint = " (a URDF's bodies are its links: use links:)" if key == "bodies" else ""
            raise InputError(Problem(str(key), f"unknown key {key!r} in the structural data{hint}"
                                     + did_you_mean(str(key), list(STRUCTURE_KEYS)), source.key((key,))))
    return data, source


def _load_tree(file: str, root):
    """yourdfpy's model of the tree: handed the re-serialised safe tree,
    without our extension elements and without meshes."""
    import copy

    import yourdfpy
    from lxml import etree

    clean = copy.deepcopy(root)
    for el in list(clean):
        if not isinstance(el.tag, str) or el.tag == "loop_joint" or el.tag.startswith("{"):
            clean.remove(el)
    for link in clean.findall("link"):  # what the model never uses (and never opens: meshes)
        for sub in list(link):
            if not isinstance(sub.tag, str) or sub.tag in ("visual", "collision", "inertial"):
                link.remove(sub)
    etree.cleanup_namespaces(clean)
    try:
        return yourdfpy.URDF.load(io.BytesIO(etree.tostring(clean)), build_scene_graph=False, load_meshes=False,
                                  load_collision_meshes=False)
    except Exception as exc:  # yourdfpy's own errors on malformed elements
        raise InputError(Problem("", f"not a valid URDF: {exc}", _where(file, root))) from None


def read_urdf(path: str | Path, sidecar: tuple[dict, SourceMap] | None = None) -> tuple[dict, SourceMap]:
    """The document (and where each value came from) of the robot file
    equivalent to the URDF ``path`` (see the module's docstring)."""
    from pkmcli.io.safe_xml import read_xml
    from pkmcli.schema.units import Dim, Units

    file = str(path)
    root = read_xml(path)
    if root.tag != "robot":
        raise InputError(Problem("", f"the root element is <{root.tag}>, not <robot>", _where(file, root)))
    base, link_el, loops = _check_tree(file, root)
    joint_el = {el.get("name"): el for el in root.findall("joint")}
    data, ssrc = _structure(file, root, sidecar)
    model = _load_tree(file, root)
    robot = model.robot

    try:
        units = Units.model_validate(data.get("units") or {})
        per_length = 1.0 / units.factor(Dim.LENGTH)
    except Exception:
        per_length = 1.0  # reported by the full validation
    source = SourceMap(file)

    # link frames at the zero configuration, from the root down; along
    # unrotated frames (rpy 0) the origins are summed exactly from the
    # file's decimals and rounded once, so that a written file reads back
    # its coordinates bit for bit
    frames: dict[str, np.ndarray] = {base: np.eye(4)}
    exact: dict[str, tuple | None] = {base: (Fraction(0),) * 3}
    joints = {j.name: j for j in robot.joints}
    children: dict[str, list] = {}
    for j in robot.joints:
        children.setdefault(j.parent, []).append(j)
    stack = [base]
    while stack:
        link = stack.pop()
        for j in children.get(link, []):
            origin = np.eye(4) if j.origin is None else np.asarray(j.origin, dtype=float)
            frames[j.child] = frames[link] @ origin
            o = joint_el[j.name].find("origin")
            xyz = _decimals(file, o, "xyz")
            still = exact[link] is not None and not np.any(_vector(file, o, "rpy") if o is not None else 0.0)
            exact[j.child] = tuple(a + b for a, b in zip(exact[link], xyz)) if still else None
            if exact[j.child] is not None:
                frames[j.child][:3, 3] = [float(v) for v in exact[j.child]]
            stack.append(j.child)

    def at(link, local_decimals, local) -> np.ndarray:
        """World coordinates (SI) of a point of ``link`` given in its frame."""
        if exact[link] is not None:
            return np.array([float(a + b) for a, b in zip(exact[link], local_decimals)])
        return frames[link][:3, :3] @ local + frames[link][:3, 3]

    links_data = data.get("links") or {}
    joints_data = data.get("joints") or {}
    if not isinstance(links_data, dict) or not isinstance(joints_data, dict):
        raise InputError(Problem("links" if not isinstance(links_data, dict) else "joints", "must be a mapping",
                                 ssrc.value(("links",) if not isinstance(links_data, dict) else ("joints",))))
    for name in links_data:
        if name not in link_el:
            raise InputError(Problem(f"links.{name}", f"no link {name!r} in the URDF" + did_you_mean(str(name), list(link_el)),
                                     ssrc.key(("links", name))))
    all_joints = list(joint_el) + [el.get("name") for el in loops]
    for name in joints_data:
        if name not in all_joints:
            raise InputError(Problem(f"joints.{name}", f"no joint {name!r} in the URDF" + did_you_mean(str(name), all_joints),
                                     ssrc.key(("joints", name))))

    bodies: dict[str, dict] = {}
    for name, el in link_el.items():
        extra = links_data.get(name) or {}
        if not isinstance(extra, dict):
            raise InputError(Problem(f"links.{name}", "must be a mapping", ssrc.value(("links", name))))
        for key in extra:
            if key not in LINK_KEYS:
                raise InputError(Problem(f"links.{name}.{key}", f"unknown key {key!r}" + did_you_mean(str(key), list(LINK_KEYS)),
                                         ssrc.key(("links", name, key))))
        if name == base and "type" in extra:
            raise InputError(Problem(f"links.{name}.type", f"link {name!r} is the URDF's root: the ground, with no type",
                                     ssrc.key(("links", name, "type"))))
        kind = "ground" if name == base else extra.get("type", "rigid")
        body: dict = {"type": kind, "points": {}}
        source.values[("bodies", name)] = _where(file, el)
        bodies[name] = body
    R = {n: f[:3, :3] for n, f in frames.items()}
    size = max([float(np.abs(f[:3, 3]).max()) for f in frames.values()] + [1e-300])

    # the links' own points first (world coordinates, file length unit)
    own: dict[str, dict[str, np.ndarray]] = {n: {} for n in bodies}
    for name, extra in links_data.items():
        pts = (extra or {}).get("points") or {}
        if not isinstance(pts, dict):
            raise InputError(Problem(f"links.{name}.points", "must be a mapping", ssrc.value(("links", name, "points"))))
        for p, xyz in pts.items():
            path = ("links", name, "points", p)
            v, v_exact = _exact_vector(xyz, path, ssrc)
            scale = Fraction(1.0 / per_length)
            world = at(name, tuple(x * scale for x in v_exact), v / per_length)
            own[name][p] = world
            bodies[name]["points"][p] = list(world * per_length)
            source.values[("bodies", name, "points", p)] = ssrc.value(path)

    def add_point(link, point, world, el) -> str:
        """The name of the link's point at ``world`` (SI): one of its own
        points there, else a new one named after the joint."""
        for p, x in own[link].items():
            if np.abs(x - world).max() <= 1e-12 * size:
                return p
        pts = bodies[link]["points"]
        if point in pts:
            raise InputError(Problem(f"links.{link}.points.{point}", f"point {point!r} of link {link!r} is defined twice "
                                     "(a joint and a point of the structural data share the name)", _where(file, el)))
        pts[point] = list(np.asarray(world, dtype=float) * per_length)
        source.values[("bodies", link, "points", point)] = _where(file, el)
        return point

    out_joints: dict[str, dict] = {}
    for name, el in joint_el.items():  # (reordered below: the document's order)
        j = joints[name]
        if j.type == "floating":  # no constraint: the link is held by loop joints
            continue
        if j.type not in _TREE_TYPES:
            raise InputError(Problem(f"joints.{name}", f"joint {name!r}: type {j.type!r} is not supported "
                                     f"(use {', '.join(_TREE_TYPES)}, or floating for a link held by loop joints)",
                                     _where(file, el)))
        mimic = None
        if j.mimic is not None:
            m_el = el.find("mimic")
            k = 1.0 if j.mimic.multiplier is None else float(j.mimic.multiplier)
            c = 0.0 if j.mimic.offset is None else float(j.mimic.offset)
            if not (np.isfinite(k) and np.isfinite(c)):
                raise InputError(Problem(f"joints.{name}", "mimic multiplier and offset must be finite numbers",
                                         _where(file, m_el)))
            if c != 0.0:
                # at the URDF's zero configuration the relation would not hold
                raise InputError(Problem(f"joints.{name}", f"joint {name!r}: a mimic offset ({c:g}) is not "
                                         "supported: the URDF's zero configuration would not satisfy it",
                                         _where(file, m_el)))
            mimic = {"joint": j.mimic.joint, "multiplier": k, "offset": 0.0}
        F = frames[j.child]
        a, b = add_point(j.parent, name, F[:3, 3], el), add_point(j.child, name, F[:3, 3], el)
        out = {"type": _TREE_TYPES[j.type], "between": [f"{j.parent}.{a}", f"{j.child}.{b}"]}
        if out["type"] != "fixed":
            axis = np.array([1.0, 0.0, 0.0]) if j.axis is None else np.asarray(j.axis, dtype=float)
            out["axis"] = list(F[:3, :3] @ axis)
        if mimic is not None:
            if out["type"] == "fixed":
                raise InputError(Problem(f"joints.{name}", "a fixed joint cannot mimic", _where(file, el)))
            out["mimic"] = mimic
        out_joints[name] = out
        source.values[("joints", name)] = _where(file, el)
        _joint_extras(file, out, joints_data.get(name), R[j.parent], ("joints", name), ssrc, source)
    for el in loops:
        name = el.get("name")
        ends = [el.find("link1"), el.find("link2")]
        frame = []
        for sub in ends:
            link = sub.get("link")
            T = rpy_matrix(_vector(file, sub, "rpy"))
            frame.append((link, R[link] @ T, at(link, _decimals(file, sub, "xyz"), _vector(file, sub, "xyz"))))
        (l1, F1, x1), (l2, F2, x2) = frame
        a, b = add_point(l1, name, x1, el), add_point(l2, name, x2, el)
        out = {"type": el.get("type"), "between": [f"{l1}.{a}", f"{l2}.{b}"]}
        ax = el.find("axis")
        if out["type"] in ("revolute", "prismatic", "universal") or ax is not None:
            out["axis"] = list(F1 @ (_vector(file, ax, "xyz") if ax is not None else np.array([1.0, 0.0, 0.0])))
        if out["type"] == "universal":
            ax2 = el.find("axis2")
            if ax2 is None:
                raise InputError(Problem(f"joints.{name}", f"universal loop joint {name!r} needs <axis2 xyz=\"...\"/>",
                                         _where(file, el)))
            out["axis2"] = list(F2 @ _vector(file, ax2, "xyz"))
        out_joints[name] = out
        source.values[("joints", name)] = _where(file, el)
        _joint_extras(file, out, joints_data.get(name), R[l1], ("joints", name), ssrc, source)

    # the links' beams, z axes from their frames to the world
    for name, extra in links_data.items():
        extra = extra or {}
        if "beams" in extra:
            beams = extra["beams"]
            if isinstance(beams, list):
                beams = [dict(b, z_axis=list(R[name] @ _data_vector(b["z_axis"], ("links", name, "beams", i, "z_axis"), ssrc)))
                         if isinstance(b, dict) and "z_axis" in b else b for i, b in enumerate(beams)]
            bodies[name]["beams"] = beams
            _relocate(ssrc, source, ("links", name, "beams"), ("bodies", name, "beams"))
        if "type" in extra:
            source.values[("bodies", name, "type")] = ssrc.value(("links", name, "type"))

    doc: dict = {"name": data.get("name", robot.name)}
    for key in ("description", "units", "parameters", "materials", "sections"):
        if key in data:
            doc[key] = data[key]
            _relocate(ssrc, source, (key,), (key,))
    doc["bodies"] = bodies
    order = [el.get("name") for el in root if isinstance(el.tag, str) and el.tag in ("joint", "loop_joint")]
    doc["joints"] = {name: out_joints[name] for name in order if name in out_joints}
    for key in ("loads", "tcp", "outputs", "actuated", "task"):
        if key in data:
            doc[key] = data[key]
            _relocate(ssrc, source, (key,), (key,))
    return doc, source




def _exact_vector(v, path, ssrc) -> tuple[np.ndarray, tuple]:
    """A vector of the structural data: three numbers, or decimal strings
    (read exactly, as a written file gives them). Returns it as floats and
    as exact fractions."""
    ok = isinstance(v, list) and len(v) == 3 and all(
        (isinstance(x, (int, float)) and not isinstance(x, bool) and np.isfinite(x))
        or (isinstance(x, str) and _number(x) is not None) for x in v)
    if not ok:
        raise InputError(Problem(".".join(map(str, path)), "expected three numbers (expressions are not allowed in "
                                 "the vectors of a URDF's structural data: they are rotated to world axes)",
                                 ssrc.value(path)))
    exact = tuple(_number(x) if isinstance(x, str) else Fraction(float(x)) for x in v)
    if any(x is None or abs(x) >= Fraction(10) ** 300 for x in exact):
        raise InputError(Problem(".".join(map(str, path)), "numbers of ordinary size expected", ssrc.value(path)))
    return np.array([float(x) for x in exact]), exact


def _data_vector(v, path, ssrc) -> np.ndarray:
    return _exact_vector(v, path, ssrc)[0]


def _joint_extras(file, out: dict, extra, R_link: np.ndarray, path: tuple, ssrc: SourceMap, source: SourceMap) -> None:
    """Stiffness, reference, axis (of a fixed joint) and y_axis of a joint
    from the structural data."""
    if extra is None:
        return
    if not isinstance(extra, dict):
        raise InputError(Problem(".".join(path), "must be a mapping", ssrc.value(path)))
    for key, v in extra.items():
        if key not in JOINT_KEYS:
            raise InputError(Problem(".".join(path + (key,)), f"unknown key {key!r}" + did_you_mean(str(key), list(JOINT_KEYS)),
                                     ssrc.key(path + (key,))))
        if key == "axis" and out["type"] not in ("fixed", "spherical"):
            raise InputError(Problem(".".join(path + (key,)), f"the axis of a {out['type']} joint is the URDF's "
                                     "<axis>; the structural data gives one to fixed and spherical joints only",
                                     ssrc.key(path + (key,))))
        out[key] = list(R_link @ _data_vector(v, path + (key,), ssrc)) if key in ("axis", "y_axis") else v
        _relocate(ssrc, source, path + (key,), path + (key,))


def _relocate(src: SourceMap, dst: SourceMap, old: tuple, new: tuple) -> None:
    """Copy the locations under ``old`` in ``src`` to ``new`` in ``dst``."""
    n = len(old)
    for table_src, table_dst in ((src.values, dst.values), (src.keys, dst.keys)):
        for k, loc in table_src.items():
            if k[:n] == old:
                table_dst[new + k[n:]] = loc
