"""Arithmetic expressions in number fields.

Any number in a robot file may be written as an expression over the file's
``parameters``, e.g. ``R + L_arm*cos(q0*deg)``, so that exact dimensions
can be stated once and derived positions stay exact. The language is
arithmetic only: numbers, parameter names, ``+ - * / **``, parentheses,
the constants ``pi`` and ``deg`` (= π/180), and the functions below. It is
evaluated by walking a parsed syntax tree; nothing is ever executed.
"""

from __future__ import annotations

import ast
import math
import operator
import re
import tokenize
from typing import Callable, Mapping

from pkmcli.errors import did_you_mean
from pkmcli.limits import MAX_EXPRESSION_LENGTH

FUNCTIONS: dict[str, Callable[..., float]] = {
    "sqrt": math.sqrt, "sin": math.sin, "cos": math.cos, "tan": math.tan,
    "asin": math.asin, "acos": math.acos, "atan": math.atan, "atan2": math.atan2,
    "hypot": math.hypot, "abs": abs, "min": min, "max": max, "exp": math.exp, "log": math.log,
}
CONSTANTS = {"pi": math.pi, "deg": math.pi / 180.0}
_BINARY: dict[type[ast.operator], Callable[[float, float], float]] = {
    ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
    ast.Div: operator.truediv, ast.Pow: operator.pow,
}
_UNARY: dict[type[ast.unaryop], Callable[[float], float]] = {ast.UAdd: operator.pos, ast.USub: operator.neg}
# numbers are spelled as YAML 1.2's core schema spells them (YAML 1.2.2
# §10.3.2), as in the file around them: Python's own literals also take
# 1_000, 0b11, 0X1F, which the file refuses as numbers
_NUMBER = re.compile(r"^(?:(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][-+]?[0-9]+)?|0o[0-7]+|0x[0-9a-fA-F]+)$")
# Python's names and number literals (names first: a digit in a name is no number)
_TOKEN = re.compile(rf"[^\W\d]\w*|(?P<number>{tokenize.Number})")


class ExpressionError(ValueError):
    """An expression that cannot be evaluated (the message says why)."""


def evaluate(text: str, names: Mapping[str, float]) -> float:
    """The value of expression ``text`` with parameter values ``names``."""
    if len(text) > MAX_EXPRESSION_LENGTH:
        raise ExpressionError(f"expression longer than {MAX_EXPRESSION_LENGTH} characters")
    for m in _TOKEN.finditer(text):
        if m["number"] and not _NUMBER.match(m["number"]):
            raise ExpressionError(f"{m['number']!r} is not a number as YAML 1.2 writes one (digits, a point, an "
                                  "exponent; 0o octal, 0x hex; no '_')")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError:
        raise ExpressionError(f"{text!r} is neither a number nor a valid expression") from None
    except (RecursionError, MemoryError):
        raise ExpressionError("expression nested too deeply") from None

    def ev(node: ast.AST) -> float:
        return _real(_ev(node), node)

    def _real(value, node) -> float:
        # every step must be a finite real number: a complex power
        # ((-8)**0.5) or an overflow must not vanish in a later step
        # (abs((-1)**0.5), 1/(1e308*10))
        if isinstance(value, complex):
            raise ExpressionError(f"{ast.unparse(node)!r} is not a real number")
        if not math.isfinite(value):
            raise ExpressionError(f"{ast.unparse(node)!r} is not finite")
        return float(value)

    def _ev(node: ast.AST) -> float:
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
            return float(node.value)
        if isinstance(node, ast.Name):
            if node.id in names:
                return float(names[node.id])
            if node.id in CONSTANTS:
                return CONSTANTS[node.id]
            raise ExpressionError(f"unknown parameter {node.id!r}" + did_you_mean(node.id, [*names, *CONSTANTS]))
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            left, right = ev(node.left), ev(node.right)
            if isinstance(node.op, ast.Pow) and abs(right) > 64:
                raise ExpressionError("exponent too large")
            return _BINARY[type(node.op)](left, right)
        if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
            return _UNARY[type(node.op)](ev(node.operand))
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Name)
            and node.func.id in FUNCTIONS
            and not node.keywords
        ):
            return float(FUNCTIONS[node.func.id](*[ev(a) for a in node.args]))
        raise ExpressionError(f"{text!r}: only arithmetic on numbers and parameters is allowed")

    try:
        value = ev(tree)
    except ExpressionError:
        raise
    except (ArithmeticError, ValueError, TypeError) as exc:
        raise ExpressionError(f"{text!r} cannot be evaluated: {exc}") from None
    except RecursionError:
        raise ExpressionError("expression nested too deeply") from None
    return value
