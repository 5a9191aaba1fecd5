"""Array namespaces: one formula for one vehicle (plain floats) and for N (numpy arrays).

The equations the real-time loop runs for one vehicle, where numpy's cost per call would
dominate, and the batch simulator runs for thousands, one array element per vehicle, are
written once, as functions taking an array namespace `xp` (array-API spirit):
`xp.where(c, a, b)` for a branch, `xp.any(mask)` to skip work that would change nothing,
`xp.minimum`, `xp.maximum`, `xp.abs`, `xp.sqrt`, `xp.sin`, ..., `xp.int_zeros(like)`.
Every argument of `where` is evaluated by numpy, so a formula must be safe for the branch
not taken (divide by `xp.where(c, x, 1.0)`, clamp before asin).

- NUMPY: numpy, except asin and hypot, which call libm per element: numpy's SIMD loops
  differ from libm's in the last bit, and a batch vehicle follows its scalar twin to the bit.
- SCALAR: `math` and plain conditionals; minimum/maximum are the builtins min/max of two
  (with a NaN argument they need not return NaN, numpy's do: the formulas are bound to
  their numpy form for finite inputs, which is all the cascade gives them).
- scalar_form(fn): fn for SCALAR at hand-written speed, generated once at import from fn's
  own source with the `xp` parameter removed: `xp.where(c, a, b)` becomes `(a if c else b)`,
  minimum/maximum conditional expressions, `xp.any(m)` just `m`, `xp.int_zeros(x)` 0, any
  other `xp.name` the SCALAR function bound as the module global `_xp_name`.  No function
  call per branch in the 1 kHz loop; tracebacks point at fn's lines; scalar_source(f)
  shows the generated code (print(scalar_source(PID.update))).
"""
from __future__ import annotations

import ast
import linecache
import math
from types import SimpleNamespace

import numpy as np


def _where(c, a, b):
    return a if c else b


def _minimum(a, b):          # builtin min(a, b), NaN and all
    return b if b < a else a


def _maximum(a, b):          # builtin max(a, b)
    return b if b > a else a


SCALAR = SimpleNamespace(
    name="scalar", where=_where, minimum=_minimum, maximum=_maximum, any=bool, abs=abs,
    sqrt=math.sqrt, exp=math.exp, sin=math.sin, cos=math.cos, tan=math.tan, asin=math.asin,
    hypot=math.hypot, int_zeros=lambda like: 0)


def _libm(fn):
    """fn (a `math` function) element by element, on arrays or scalars broadcast together."""
    def elementwise(*arrays):
        n = max(np.size(a) for a in arrays)
        lists = [np.broadcast_to(a, (n,)).tolist() for a in arrays]
        return np.fromiter(map(fn, *lists), dtype=float, count=n)
    elementwise.__name__ = fn.__name__
    return elementwise


def _any(mask):
    """np.any for an array or a bool, at a fraction of its cost (no numpy dispatch)."""
    return mask.any() if isinstance(mask, np.ndarray) else bool(mask)


NUMPY = SimpleNamespace(
    name="numpy", where=np.where, minimum=np.minimum, maximum=np.maximum, any=_any,
    abs=np.abs, sqrt=np.sqrt, exp=np.exp, sin=np.sin, cos=np.cos, tan=np.tan,
    asin=_libm(math.asin), hypot=_libm(math.hypot),
    int_zeros=lambda like: np.zeros(np.shape(like), dtype=int))


_INLINED = {"where": 3, "minimum": 2, "maximum": 2, "any": 1, "int_zeros": 1}   # arity


def _located(new, old):
    """new (built here, around subtrees of the source) with old's position where it has none."""
    if "lineno" not in new._attributes or hasattr(new, "lineno"):
        return new
    ast.copy_location(new, old)
    for child in ast.iter_child_nodes(new):
        _located(child, old)
    return new


class _Inline(ast.NodeTransformer):
    """Rewrites xp.* for SCALAR (see the module docstring)."""

    def __init__(self):
        self.used: set[str] = set()
        self._n = 0

    def _once(self, expr):
        """(first use, second use) of expr, evaluated once: a walrus temporary unless simple."""
        if isinstance(expr, (ast.Name, ast.Constant)):
            return expr, expr
        name = f"_xp_t{self._n}"
        self._n += 1
        return (ast.NamedExpr(ast.Name(name, ast.Store()), expr), ast.Name(name, ast.Load()))

    def _pick(self, a, b, op):
        """b if b <op> a else a: builtin min (op <) or max (op >) of two."""
        b_first, b_again = self._once(b)
        a_first, a_again = self._once(a)
        return ast.IfExp(ast.Compare(b_first, [op], [a_first]), b_again, a_again)

    def visit_Call(self, node):
        f = node.func
        if not (isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name)
                and f.value.id == "xp" and f.attr in _INLINED and not node.keywords):
            return self.generic_visit(node)
        args = [self.visit(a) for a in node.args]
        if len(args) != _INLINED[f.attr]:
            raise TypeError(f"xp.{f.attr} takes {_INLINED[f.attr]} arguments")
        if f.attr == "where":
            new = ast.IfExp(args[0], args[1], args[2])
        elif f.attr == "minimum":
            new = self._pick(args[0], args[1], ast.Lt())
        elif f.attr == "maximum":
            new = self._pick(args[0], args[1], ast.Gt())
        elif f.attr == "any":
            return args[0]
        else:                           # int_zeros
            new = ast.Constant(0)
        return _located(new, node)

    def visit_Attribute(self, node):
        if isinstance(node.value, ast.Name) and node.value.id == "xp":
            if not hasattr(SCALAR, node.attr):
                raise AttributeError(f"the scalar namespace has no {node.attr!r}")
            self.used.add(node.attr)
            return ast.copy_location(ast.Name(f"_xp_{node.attr}", ast.Load()), node)
        return self.generic_visit(node)

    def visit_Name(self, node):
        if node.id == "xp":          # xp passed on as a value: the namespace itself
            if not isinstance(node.ctx, ast.Load):
                raise SyntaxError("xp is the namespace parameter: never assigned")
            self.used.add("")
            return ast.copy_location(ast.Name("_xp_", ast.Load()), node)
        return node


def _drop_xp(args: ast.arguments) -> None:
    names = [a.arg for a in args.args]
    if "xp" in names:
        i = names.index("xp")
        first_default = len(args.args) - len(args.defaults)
        if i >= first_default:
            del args.defaults[i - first_default]
        del args.args[i]
        return
    names = [a.arg for a in args.kwonlyargs]
    if "xp" not in names:
        raise TypeError("the function has no parameter xp")
    i = names.index("xp")
    del args.kwonlyargs[i]
    del args.kw_defaults[i]


_definitions: dict[str, dict] = {}     # file -> its top-level defs not yet rewritten


def _definition(code) -> ast.FunctionDef:
    """The def of code's function: its file is parsed once for all the file's formulas,
    and each node is rewritten once (a second request parses again)."""
    key = (code.co_name, code.co_firstlineno)
    defs = _definitions.get(code.co_filename)
    if defs is None or key not in defs:
        tree = ast.parse("".join(linecache.getlines(code.co_filename)), code.co_filename)
        defs = _definitions[code.co_filename] = {
            (node.name, min([node.lineno] + [d.lineno for d in node.decorator_list])): node
            for node in tree.body if isinstance(node, ast.FunctionDef)}
    if key not in defs:
        raise ValueError(f"no source for {code.co_name} in {code.co_filename}")
    return defs.pop(key)


def _scalar_tree(fn):
    """fn's definition, parsed from its module's source, rewritten for SCALAR."""
    if fn.__code__.co_freevars:
        raise TypeError("scalar_form needs a module-level function")
    fdef = _definition(fn.__code__)
    fdef.decorator_list = []
    _drop_xp(fdef.args)
    inline = _Inline()
    fdef.body = [inline.visit(stmt) for stmt in fdef.body]
    return fdef, inline.used


def scalar_form(fn, name: str | None = None):
    """fn(..., xp) as a function of the other parameters for one vehicle (see above).

    fn must be a module-level function; its module's globals are shared (the `_xp_*`
    names are added to them).  `name` renames the result ("PID.update" for a method)."""
    fdef, used = _scalar_tree(fn)
    glb = fn.__globals__
    for attr in used:
        value = getattr(SCALAR, attr) if attr else SCALAR
        if glb.setdefault(f"_xp_{attr}", value) is not value:
            raise NameError(f"_xp_{attr} is taken in {fn.__module__}")
    scope: dict = {}
    exec(compile(ast.Module([fdef], []), fn.__code__.co_filename, "exec"), glb, scope)
    out = scope[fdef.name]
    out.xp_formula = fn
    if name is not None:
        out.__name__, out.__qualname__ = name.rpartition(".")[2], name
    return out


def scalar_source(f) -> str:
    """The code scalar_form generates (f: the formula or its scalar form), for reading."""
    return ast.unparse(_scalar_tree(getattr(f, "xp_formula", f))[0])
