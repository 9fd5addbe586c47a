"""Reports for CI systems: the outcome of ``pkm validate`` and ``pkm check``
as JUnit XML and as GitHub Actions workflow commands (``--format junit``,
``--format github``; docs/ci.md shows both in a pipeline).

The data is plain: a :class:`Suite` of :class:`TestCase` for JUnit, and a
list of :class:`Annotation` for GitHub. The commands build them
(:func:`validate_suite`, :func:`problem_annotations` here, the check's in
:mod:`pkmcli.studies.check_report`) and the functions below render them:

* JUnit, the dialect that Jenkins, GitLab and GitHub's test reporters read:
  ``<testsuites><testsuite><testcase><failure/><system-out/>``, written by
  :mod:`xml.etree.ElementTree`, so that a message with ``<``, ``&`` or quotes
  stays text; characters XML 1.0 cannot carry at all (control characters,
  lone surrogates) are written as ``\\x`` and their code in hex, so the
  document is always well formed.
* GitHub: ``::error file=F,line=L,col=C,title=T::message``, escaped as the
  Actions toolkit does (``%``, CR and LF in the message; also ``:`` and
  ``,`` in a property), one command a line.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Iterable, Sequence

from pkmcli.errors import Problem

# -- the data ---------------------------------------------------------------------


@dataclass(frozen=True)
class TestCase:
    """One JUnit test case: passed when ``failure`` is None, else failed
    with that one-line message and the ``details`` text."""

    __test__ = False  # not a pytest test class

    name: str
    classname: str
    failure: str | None = None
    details: str = ""
    output: str = ""  # <system-out>


@dataclass(frozen=True)
class Suite:
    """One JUnit test suite, with its ``properties`` (name, value)."""

    name: str
    cases: tuple[TestCase, ...]
    properties: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True)
class Annotation:
    """One GitHub workflow command: ``level`` "error" or "warning"; the
    place (file, 1-based line and column) as far as it is known."""

    level: str
    message: str
    file: str | None = None
    line: int | None = None
    column: int | None = None


# -- JUnit XML --------------------------------------------------------------------

#: what XML 1.0 cannot hold, even as a character reference
_NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]")


def xml_text(s: str) -> str:
    """``s`` with the characters XML cannot carry written as ``\\x`` + hex code."""
    return _NOT_XML.sub(lambda m: f"\\x{ord(m.group()):02x}", s)


def _element(parent: ET.Element, tag: str, text: str = "", **attrs: str) -> ET.Element:
    e = ET.SubElement(parent, tag, {k: xml_text(v) for k, v in attrs.items()})
    if text:
        e.text = xml_text(text)
    return e


def junit_xml(suites: Sequence[Suite], name: str) -> str:
    """The JUnit XML document of ``suites`` (a ``<testsuites>`` named ``name``)."""
    failures = sum(c.failure is not None for s in suites for c in s.cases)
    tests = sum(len(s.cases) for s in suites)
    root = ET.Element("testsuites", {"name": xml_text(name), "tests": str(tests), "failures": str(failures),
                                     "errors": "0"})
    for s in suites:
        suite = _element(root, "testsuite", name=s.name, tests=str(len(s.cases)),
                         failures=str(sum(c.failure is not None for c in s.cases)), errors="0", skipped="0")
        if s.properties:
            props = _element(suite, "properties")
            for k, v in s.properties:
                _element(props, "property", name=k, value=v)
        for c in s.cases:
            case = _element(suite, "testcase", name=c.name, classname=c.classname)
            if c.failure is not None:
                _element(case, "failure", c.details, message=c.failure, type="failure")
            if c.output:
                _element(case, "system-out", c.output)
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


# -- GitHub workflow commands -----------------------------------------------------


def escape_data(s: str) -> str:
    """A workflow command's message: ``%``, CR, LF escaped."""
    return s.replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A")


def escape_property(s: str) -> str:
    """A workflow command's property value: as a message, and ``:`` and ``,``."""
    return escape_data(s).replace(":", "%3A").replace(",", "%2C")


def github_commands(annotations: Iterable[Annotation], title: str) -> str:
    """One ``::error`` / ``::warning`` line per annotation (empty if none)."""
    lines = []
    for a in annotations:
        props = [("file", a.file), ("line", a.line), ("col", a.column), ("title", title)]
        head = ",".join(f"{k}={escape_property(str(v))}" for k, v in props if v is not None)
        lines.append(f"::{a.level} {head}::{escape_data(a.message)}")
    return "\n".join(lines)


# -- pkm validate -----------------------------------------------------------------


def problem_text(problem: Problem) -> str:
    """``dotted.path: message``: a problem without its place."""
    return f"{problem.path}: {problem.message}" if problem.path else problem.message


def problem_line(file: str, problem: Problem) -> str:
    """A problem as ``pkm validate`` prints it: ``FILE:LINE:COL: path: message``
    (``FILE: path: message`` when it has no place in the file)."""
    return str(problem) if problem.location else f"{file}: {problem}"


def problem_annotations(results: Sequence[tuple[str, Sequence[Problem]]]) -> list[Annotation]:
    """An ``error`` annotation for every problem of every file."""
    out = []
    for file, problems in results:
        for p in problems:
            at = p.location
            out.append(Annotation("error", problem_text(p), at.file if at else file,
                                  at.line if at else None, at.column if at else None))
    return out


def validate_suite(results: Sequence[tuple[str, Sequence[Problem]]]) -> Suite:
    """One test case per file, failed with its problems."""
    cases = []
    for file, problems in results:
        if problems:
            n = len(problems)
            cases.append(TestCase(file, "pkm validate", f"{n} problem{'' if n == 1 else 's'}: "
                                  + problem_line(file, problems[0]),
                                  "\n".join(problem_line(file, p) for p in problems)))
        else:
            cases.append(TestCase(file, "pkm validate", output=f"{file}: ok"))
    return Suite("pkm validate", tuple(cases))


def validate_json(results: Sequence[tuple[str, Sequence[Problem]]]) -> dict:
    """``{"valid": bool, "files": [{"file", "valid", "problems": [{"file",
    "line", "column", "path", "message"}]}]}`` (line and column null where
    a problem has no place in the file)."""
    files = []
    for file, problems in results:
        files.append({"file": file, "valid": not problems, "problems": [
            {"file": p.location.file if p.location else file,
             "line": p.location.line if p.location else None,
             "column": p.location.column if p.location else None,
             "path": p.path, "message": p.message} for p in problems]})
    return {"valid": all(f["valid"] for f in files), "files": files}
