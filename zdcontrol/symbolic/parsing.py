"""Whitelist parsing of user strings and checks of sympy expressions.

No user string is handed to :func:`sympy.sympify` (which calls ``eval``).
:func:`parse_expression` reads a string with Python's :mod:`ast` parser,
accepts only

- numbers (integers and finite floats),
- names from a given table of symbols (states, parameters, ``t``) and the
  constants ``pi`` and ``E``,
- the operators ``+ - * / **`` and unary ``-``/``+``,
- calls, without keywords, of the functions in :data:`FUNCTIONS`,

and builds the sympy expression itself from the syntax tree. Anything else
(attributes, subscripts, lambdas, comprehensions, strings, keyword arguments,
comparisons, unknown names) raises :class:`~zdcontrol.exceptions.ExpressionError`
naming the offending piece and what is allowed.

:func:`check_expression` (from :mod:`zdcontrol.symbolic.checks`) applies the
same trust rules to sympy expressions given directly: real, finite, with
constants in double range, and made only of constructs the code printers
(``lambdify``, the compiled backends) can evaluate.
"""

from __future__ import annotations

import ast
import unicodedata
import warnings
from collections.abc import Iterable, Mapping

import sympy as sp

from ..exceptions import ExpressionError
from .checks import check_expression

__all__ = [
    "CONSTANTS",
    "FUNCTIONS",
    "REFUSED_NAMES",
    "RESERVED_NAMES",
    "check_expression",
    "parse_expression",
    "symbol_table",
    "to_expression",
]

#: Functions a user string may call, by name, with their accepted arities.
FUNCTIONS: dict[str, tuple[object, tuple[int, ...]]] = {
    "sin": (sp.sin, (1,)),
    "cos": (sp.cos, (1,)),
    "tan": (sp.tan, (1,)),
    "cot": (sp.cot, (1,)),
    "sec": (sp.sec, (1,)),
    "csc": (sp.csc, (1,)),
    "asin": (sp.asin, (1,)),
    "acos": (sp.acos, (1,)),
    "atan": (sp.atan, (1,)),
    "atan2": (sp.atan2, (2,)),
    "sinh": (sp.sinh, (1,)),
    "cosh": (sp.cosh, (1,)),
    "tanh": (sp.tanh, (1,)),
    "asinh": (sp.asinh, (1,)),
    "acosh": (sp.acosh, (1,)),
    "atanh": (sp.atanh, (1,)),
    "exp": (sp.exp, (1,)),
    "log": (sp.log, (1, 2)),
    "sqrt": (sp.sqrt, (1,)),
    "Abs": (sp.Abs, (1,)),
    "abs": (sp.Abs, (1,)),
    "sign": (sp.sign, (1,)),
    "Heaviside": (sp.Heaviside, (1,)),
    "floor": (sp.floor, (1,)),
    "ceiling": (sp.ceiling, (1,)),
    "Min": (sp.Min, (2, 3, 4, 5, 6, 7, 8)),
    "Max": (sp.Max, (2, 3, 4, 5, 6, 7, 8)),
}


#: Named constants a user string may use.
CONSTANTS: dict[str, sp.Expr] = {"pi": sp.pi, "E": sp.E}


#: Names sympify knows that the whitelist refuses, unless they are declared
#: symbols, with the reason.
REFUSED_NAMES = {
    "I": "complex values are not allowed (the imaginary unit I)",
    "j": "complex values are not allowed",
    "oo": "infinite values are not allowed (oo)",
    "zoo": "infinite values are not allowed (zoo)",
    "nan": "NaN is not allowed",
    "inf": "infinite values are not allowed",
}


#: Names a state, parameter or input symbol may not take: the time symbol
#: and the functions and constants of the whitelist. (``I``, ``oo``... are
#: free for models: a parameter ``I`` is an inertia, not the imaginary unit.)
RESERVED_NAMES: frozenset[str] = frozenset({"t", *FUNCTIONS, *CONSTANTS})


#: Longest string accepted, in characters.
MAX_LENGTH = 20_000


#: Most syntax-tree nodes accepted.
MAX_NODES = 5_000


#: Deepest nesting accepted.
MAX_DEPTH = 100


#: Highest derivative order the symbolic layer computes (Lie derivatives,
#: reference derivatives); higher orders would run for hours.
MAX_ORDER = 50


#: Largest magnitude of a numeric exponent (``x**n``); larger powers would
#: make the symbolic expansions explode.
MAX_EXPONENT = 100


_BINARY = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b,
}


_HINT = (
    "an expression may use numbers, the names {names}, the constants pi and E, "
    "the operators + - * / ** and calls of {functions}"
)


def _hint(symbols: Mapping[str, sp.Symbol]) -> str:
    names = ", ".join(sorted(symbols)) or "(none)"
    return _HINT.format(names=names, functions=", ".join(sorted(FUNCTIONS)))


def _describe(node: ast.AST) -> str:
    kinds = {
        ast.Attribute: "an attribute access",
        ast.Subscript: "a subscript",
        ast.Lambda: "a lambda",
        ast.ListComp: "a comprehension",
        ast.SetComp: "a comprehension",
        ast.DictComp: "a comprehension",
        ast.GeneratorExp: "a comprehension",
        ast.Compare: "a comparison",
        ast.BoolOp: "a boolean operator",
        ast.IfExp: "a conditional expression",
        ast.JoinedStr: "an f-string",
        ast.Starred: "a starred argument",
        ast.NamedExpr: "an assignment expression",
        ast.Tuple: "a tuple",
        ast.List: "a list",
        ast.Dict: "a dict",
        ast.Set: "a set",
        ast.Await: "an await",
        ast.Yield: "a yield",
    }
    return kinds.get(type(node), f"a {type(node).__name__} construct")


def _aliases(symbols: Mapping[str, sp.Symbol], what: str) -> dict[str, str]:
    """Declared names in another Unicode form, keyed by the form ast reads.

    Python's parser reads identifiers in NFKC form (``ℓ`` as ``l``), so a
    declared ``ℓ`` is reached as ``l``; two declared names with one form
    cannot both be reached and are refused.
    """
    seen: dict[str, str] = {}
    for key in symbols:
        normal = unicodedata.normalize("NFKC", key)
        if normal in seen:
            raise ExpressionError(
                f"cannot read {what}: the names {seen[normal]!r} and {key!r} are one "
                f"name to Python's parser ({normal!r}, Unicode NFKC); rename one"
            )
        seen[normal] = key
    return {normal: key for normal, key in seen.items() if normal != key}


class _Builder:
    """Build a sympy expression from a whitelisted syntax tree."""

    def __init__(self, text: str, symbols: Mapping[str, sp.Symbol], what: str):
        self.text = text
        self.symbols = symbols
        self.what = what
        self.aliases = _aliases(symbols, what)

    def fail(self, problem: str, node: ast.AST | None = None) -> ExpressionError:
        piece = ""
        if node is not None:
            segment = ast.get_source_segment(self.text, node)
            if segment:
                piece = f" ({segment[:60]!r})"
        return ExpressionError(
            f"cannot use {self.what} {self.text[:200]!r}: {problem}{piece}; "
            f"{_hint(self.symbols)}"
        )

    def build(self, node: ast.AST, depth: int = 0) -> sp.Expr:
        if depth > MAX_DEPTH:
            raise self.fail(f"it is nested deeper than {MAX_DEPTH} levels")
        if isinstance(node, ast.Constant):
            return self.constant(node)
        if isinstance(node, ast.Name):
            return self.name(node)
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
            operand = self.build(node.operand, depth + 1)
            return -operand if isinstance(node.op, ast.USub) else operand
        if isinstance(node, ast.BinOp):
            return self.binop(node, depth)
        if isinstance(node, ast.Call):
            return self.call(node, depth)
        if isinstance(node, ast.UnaryOp):
            raise self.fail(
                f"the operator {type(node.op).__name__} is not allowed", node
            )
        raise self.fail(f"{_describe(node)} is not allowed", node)

    def constant(self, node: ast.Constant) -> sp.Expr:
        value = node.value
        if isinstance(value, bool) or value is None:
            raise self.fail(f"the constant {value!r} is not a number", node)
        if isinstance(value, int):
            return sp.Integer(value)
        if isinstance(value, float):
            if value != value or value in (float("inf"), float("-inf")):
                raise self.fail("the number is not finite", node)
            return sp.Float(value)
        if isinstance(value, complex):
            raise self.fail("complex values are not allowed", node)
        raise self.fail(f"a {type(value).__name__} constant is not allowed", node)

    def name(self, node: ast.Name) -> sp.Expr:
        ident = node.id  # NFKC-normalised by ast
        if ident in self.aliases:
            return self.symbols[self.aliases[ident]]
        if ident in self.symbols:
            return self.symbols[ident]
        if ident in CONSTANTS:
            return CONSTANTS[ident]
        if ident in FUNCTIONS:
            raise self.fail(f"{ident} is a function; call it as {ident}(...)", node)
        if ident in REFUSED_NAMES:
            raise self.fail(REFUSED_NAMES[ident], node)
        raise self.fail(f"unknown name {ident!r}", node)

    def binop(self, node: ast.BinOp, depth: int) -> sp.Expr:
        if isinstance(node.op, ast.BitXor):
            raise self.fail("^ is not a power here; write ** for powers", node)
        if type(node.op) in _BINARY:
            return self.chain(node, depth)
        left = self.build(node.left, depth + 1)
        right = self.build(node.right, depth + 1)
        if isinstance(node.op, ast.Pow):
            if right.is_number and not (abs(right) <= MAX_EXPONENT):
                raise self.fail(
                    f"the exponent {right} is larger than {MAX_EXPONENT} in magnitude",
                    node,
                )
            if left.is_number and right.is_number and abs(left) > 1 and right > 64:
                # exact powers of numbers are evaluated at once: bound their size
                if sp.log(abs(left), 2) * right > 4096:
                    raise self.fail("the number is too large", node)
            return left**right
        raise self.fail(f"the operator {type(node.op).__name__} is not allowed", node)

    def chain(self, node: ast.BinOp, depth: int) -> sp.Expr:
        # a + b - c * d ... is nested on the left: walk it without recursion
        links = []
        current: ast.expr = node
        while isinstance(current, ast.BinOp) and type(current.op) in _BINARY:
            links.append(current)
            current = current.left
        result = self.build(current, depth + 1)
        for link in reversed(links):
            right = self.build(link.right, depth + 1)
            if isinstance(link.op, ast.Div) and right == 0:
                raise self.fail("division by zero", link)
            result = _BINARY[type(link.op)](result, right)
        return result

    def call(self, node: ast.Call, depth: int) -> sp.Expr:
        if not isinstance(node.func, ast.Name):
            raise self.fail(f"{_describe(node.func)} cannot be called", node)
        ident = node.func.id
        if ident not in FUNCTIONS:
            known = ident in self.symbols or ident in CONSTANTS
            problem = (
                f"{ident} is not a function" if known else f"unknown function {ident!r}"
            )
            raise self.fail(problem, node)
        if node.keywords:
            raise self.fail("keyword arguments are not allowed", node)
        function, arities = FUNCTIONS[ident]
        if any(isinstance(a, ast.Starred) for a in node.args):
            raise self.fail("a starred argument is not allowed", node)
        if len(node.args) not in arities:
            raise self.fail(
                f"{ident} takes {' or '.join(map(str, arities[:2]))}"
                f"{' or more' if len(arities) > 2 else ''} argument(s), "
                f"got {len(node.args)}",
                node,
            )
        args = [self.build(a, depth + 1) for a in node.args]
        if ident == "log" and len(args) == 2:
            base = args[1]
            if not (base.is_number and base.is_positive and base != 1):
                raise self.fail(
                    f"the base of log must be a positive number other than 1, got "
                    f"{base} (log(x, b) is log(x)/log(b)); give such a base, or "
                    "write log(x)/log(b) for a base that varies",
                    node,
                )
        return function(*args)  # type: ignore[operator]


def parse_expression(
    text: str, symbols: Mapping[str, sp.Symbol], what: str = "the expression"
) -> sp.Expr:
    """Parse a user string into a sympy expression, through a whitelist.

    Parameters
    ----------
    text : str
        The expression, in Python syntax (``**`` for powers).
    symbols : mapping of str to sympy.Symbol
        The names the expression may use (states, parameters, ``t``...).
    what : str, default "the expression"
        What the string is, for the messages (``"f[1]"``).

    Returns
    -------
    sympy.Expr
        Real and finite, checked by :func:`check_expression`.

    Raises
    ------
    ExpressionError
        For a syntax error, anything outside the whitelist, an unknown name
        (the message lists the known ones), a complex or non-finite value, or
        an input longer than :data:`MAX_LENGTH` characters, with more than
        :data:`MAX_NODES` nodes or nested deeper than :data:`MAX_DEPTH`.

    Examples
    --------
    >>> import sympy as sp
    >>> x = sp.Symbol("x", real=True)
    >>> parse_expression("-k*sin(x)**2 + pi", {"x": x, "k": sp.Symbol("k")})
    -k*sin(x)**2 + pi
    >>> parse_expression("__import__('os').system('echo hi')", {"x": x})
    ... # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ExpressionError: cannot use the expression ...: an ...
    """
    if not isinstance(text, str):
        raise ExpressionError(
            f"{what} must be a string or a sympy expression, got {type(text).__name__}"
        )
    if len(text) > MAX_LENGTH:
        raise ExpressionError(
            f"{what} is {len(text)} characters long, more than the {MAX_LENGTH} "
            "accepted; build very large expressions with sympy directly"
        )
    if not text.strip():
        raise ExpressionError(f"{what} is an empty string; give an expression")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # e.g. invalid escapes in literals
            tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise ExpressionError(
            f"cannot parse {what} {text[:200]!r}: {exc.msg}; write it in Python "
            "syntax, e.g. 'x1**2 - sin(x2)'"
        ) from None
    except (ValueError, RecursionError, MemoryError) as exc:
        raise ExpressionError(
            f"cannot parse {what} {text[:200]!r}: {type(exc).__name__}; it is too "
            "deeply nested or contains null bytes"
        ) from None
    count = 0
    for _ in ast.walk(tree):
        count += 1
        if count > MAX_NODES:
            raise ExpressionError(
                f"{what} has more than {MAX_NODES} syntax nodes; build very large "
                "expressions with sympy directly"
            )
    builder = _Builder(text.strip(), symbols, what)
    try:
        expr = builder.build(tree.body)
    except RecursionError:
        raise builder.fail("it is too deeply nested") from None
    return check_expression(expr, what)


def to_expression(item, symbols: Mapping[str, sp.Symbol], what: str) -> sp.Expr:
    """Turn one user item (string, number or sympy expression) into an expression.

    Strings go through :func:`parse_expression`; numbers and sympy
    expressions through :func:`check_expression`. Containers (lists, arrays,
    matrices) are refused: convert them element by element.

    Parameters
    ----------
    item : str, int, float or sympy.Expr
        What the user gave.
    symbols : mapping of str to sympy.Symbol
        The names a string may use.
    what : str
        What the item is, for the messages.

    Returns
    -------
    sympy.Expr
        The item as a checked expression in those symbols.

    Raises
    ------
    ExpressionError
        As :func:`parse_expression` and :func:`check_expression`.

    Examples
    --------
    >>> import sympy as sp
    >>> x = sp.Symbol("x", real=True)
    >>> to_expression("x + 1", {"x": x}, "h"), to_expression(2, {}, "h")
    (x + 1, 2)
    """
    if isinstance(item, str):
        return parse_expression(item, symbols, what)
    return check_expression(item, what)


def symbol_table(symbols: Iterable[sp.Symbol]) -> dict[str, sp.Symbol]:
    """The names of ``symbols`` mapped to the symbols, for the parser.

    Parameters
    ----------
    symbols : iterable of sympy.Symbol

    Returns
    -------
    dict of str to sympy.Symbol

    Examples
    --------
    >>> import sympy as sp
    >>> symbol_table(sp.symbols("a b"))
    {'a': a, 'b': b}
    """
    return {s.name: s for s in symbols}
