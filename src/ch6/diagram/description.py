"""The top of ``ch6.diagram``: :class:`Diagram`, its blocks and wires, and its listings.

A :class:`Diagram` is built with :meth:`~Diagram.add` and :meth:`~Diagram.connect`
(each block checked by its block type, :mod:`ch6.diagram.blocktypes`) and hands itself
to the stages below it: ``compile`` (the right-hand side), ``layout`` (block and wire
geometry), ``lint`` (the geometry checked) and ``render`` (the picture). No stage
imports this module.
"""

from __future__ import annotations

import math
import re
import textwrap
from typing import Any, Callable, Sequence

import numpy as np

from . import render
from .base import REQUIRED, DiagramError, Model, Wire, parse_end
from .blocktypes import BLOCK_TYPES, Block, validate
from .compile import CompiledDiagram
from .layout import layout as _layout
from .lint import check_strict, lint as _lint
from .units import WireUnits, propagate

#: The output-metadata key under which ``display(diagram)`` stores the description.
METADATA_KEY = "ch6.diagram"


class Diagram(Model):
    """A Simulink model (or subsystem): named blocks and the wires between their ports.

    Parameters
    ----------
    title : str
        What the model is (shown in the text listing; a Subsystem block shows it).
    """

    def __init__(self, title: str = "") -> None:
        super().__init__(title)
        #: The page's parameters ``{name: value}`` (set by :meth:`check_units`, or
        #: restored from a description): Xcos's context, in which the blocks' dialog
        #: expressions (``-b/J``) are evaluated.
        self.context: dict[str, float] = {}
        self._wire_units: WireUnits | None = None
        self._wire_records: list[dict] = []      # its records, also from a description
        #: The unit of time of :meth:`check_units` ("1": a dimensionless system).
        self.time_unit = "s"

    # -- building ----------------------------------------------------------------------
    def add(self, name: str, block_type: str, *, at: tuple[float, float] | None = None,
            flip: bool = False, display_name: str | None = None,
            **params: Any) -> "Diagram":
        """Add a block ``name`` of the Simulink type ``block_type`` with its dialog
        parameters. ``name`` is the id the code uses; ``display_name`` is the name
        drawn under the block, as Simulink shows it (``name`` by default)."""
        if block_type not in BLOCK_TYPES:
            raise DiagramError(f"unknown block type {block_type!r}; known: "
                               f"{', '.join(sorted(BLOCK_TYPES))}")
        if not isinstance(name, str) or not name or ":" in name or "/" in name:
            raise DiagramError(f"block name must be a non-empty string without ':' or "
                               f"'/', got {name!r}")
        if display_name is not None and not isinstance(display_name, str):
            raise DiagramError(f"block {name!r}: display_name must be a string, got "
                               f"{display_name!r}")
        if name in self._blocks:
            raise DiagramError(f"a block named {name!r} is already in the diagram")
        spec = BLOCK_TYPES[block_type]
        unknown = set(params) - set(spec.params)
        if unknown:
            raise DiagramError(f"{block_type} block {name!r}: unknown parameter(s) "
                               f"{sorted(unknown)}; its parameters are "
                               f"{sorted(spec.params) or 'none'}")
        full = {}
        for key, default in spec.params.items():
            if key in params:
                full[key] = params[key]
            elif default is REQUIRED:
                raise DiagramError(f"{block_type} block {name!r}: parameter {key!r} is "
                                   f"required")
            else:
                full[key] = default
        b = Block(name, block_type, full, tuple(at) if at is not None else None,
                  bool(flip), display_name)
        validate(b)
        self._blocks[name] = b
        return self

    def connect(self, src: str, dst: str, label: str | None = None) -> "Diagram":
        """Wire output port ``src`` (``"block"`` or ``"block:k"``) to input port
        ``dst``; ``label`` names the signal in the picture."""
        s, sp_ = parse_end(src, "source")
        d, dp = parse_end(dst, "destination")
        for name in (s, d):
            if name not in self._blocks:
                raise DiagramError(f"wire {src} -> {dst}: no block named {name!r}")
        if sp_ > self._blocks[s].n_out:
            raise DiagramError(f"wire {src} -> {dst}: {self._blocks[s].type} {s!r} has "
                               f"{self._blocks[s].n_out} output port(s)")
        if dp > self._blocks[d].n_in:
            raise DiagramError(f"wire {src} -> {dst}: {self._blocks[d].type} {d!r} has "
                               f"{self._blocks[d].n_in} input port(s)")
        self._wires.append(Wire(s, sp_, d, dp, label))
        return self

    @property
    def block_types(self) -> set[str]:
        """The Simulink block types used, subsystems included."""
        out = set()
        for b in self._blocks.values():
            out.add(b.type)
            if b.type == "Subsystem":
                out |= b.params["diagram"].block_types
        return out

    # -- the other stages --------------------------------------------------------------
    def compile(self, states: Sequence[str] | None = None):
        """The right-hand side this diagram stands for (see
        :class:`~ch6.diagram.CompiledDiagram`).

        ``states`` orders the state vector by state name (a permutation of all of them);
        by default the states come in the order the blocks were added.
        """
        flat, wires = self._flatten("")
        return CompiledDiagram(flat, wires, states)

    def check_units(self, params: Any, units: dict | None = None,
                    time: str = "s") -> WireUnits:
        """The unit of every wire, propagated from the parameters' units (see
        :mod:`ch6.diagram.units`); ``params`` is the page's
        :class:`~ch6.params.Parameters` (their units, and the context of the
        description), ``units`` declares ``{block or state: unit}`` of outputs the
        parameters do not give, ``time`` the unit of time ("1" for a dimensionless
        system). Raises :class:`DiagramError` (a Sum of unlike units
        names the block and the units). Displayed, the result is one line."""
        from ..params import Value
        known = set(getattr(params, "_p", {}))

        def value_unit(v: Any) -> Any:
            if isinstance(v, Value):
                return params.unit_of(v)
            if isinstance(v, (list, tuple, np.ndarray)) and np.size(v) > 0 and all(
                    isinstance(x, Value) for x in np.ravel(np.asarray(v, dtype=object))):
                return tuple(params.unit_of(x)
                             for x in np.ravel(np.asarray(v, dtype=object)))
            return None
        flat, wires = self._flatten("")
        sim = CompiledDiagram(flat, wires, None)
        units = {k: v for k, v in (units or {}).items()}
        wu = propagate(flat, sim._inputs, wires, value_unit, units, time)
        self.context = params.context() if known else {}
        self._wire_units = wu
        self._wire_records = wu.records()
        self.time_unit = time
        return wu

    def wire_unit(self, end: str, key: str = "from") -> str | None:
        """The unit of the wire from output ``end`` (``key="to"``: into input
        ``end``), ``"block:port"`` (a block inside a subsystem ``"sub/block:port"``),
        as :meth:`check_units` found it (kept in the description), else None."""
        return next((r["unit"] for r in self._wire_records if r[key] == end), None)

    def with_context(self, changes: dict) -> "Diagram":
        """The same diagram with some parameters of its context changed (``{"b": 1}``):
        every block parameter written as an expression (``-b/J``) is evaluated again in
        the changed context, as Xcos does for ``scicos_simulate(scs_m, list(),
        struct("b", 1))``; plain numbers stay."""
        from ..params import evaluate
        unknown = sorted(set(changes) - set(self.context))
        if unknown:
            raise DiagramError(f"with_context: {', '.join(unknown)} not in the diagram's "
                               f"context {sorted(self.context)}")
        ctx = {**self.context, **changes}

        def redo(desc: dict) -> dict:
            out = dict(desc, blocks=[], context=ctx)
            for b in desc["blocks"]:
                b = dict(b, params=dict(b["params"]))
                for k, ex in (b.get("exprs") or {}).items():
                    b["params"][k] = _nested(lambda _, e: evaluate(e, ctx),
                                             b["params"][k], ex)
                out["blocks"].append(b)
            out["subsystems"] = {k: redo(v) for k, v in (desc.get("subsystems")
                                                         or {}).items()}
            return out
        return from_description(redo(self.describe()))

    def layout(self):
        """Where every block, port, wire and label goes (a
        :class:`~ch6.diagram.layout.Layout`, plain data)."""
        return _layout(self)

    def lint(self):
        """The layout checked (a :class:`~ch6.diagram.lint.LintReport`)."""
        return _lint(self.layout())

    def draw(self):
        """The picture as a matplotlib Figure."""
        return render.draw(self.layout())

    def svg(self) -> str:
        """The picture as SVG text (text kept as text; the same bytes on every run)."""
        return render.svg(self.layout())

    def png(self, dpi: int = 110) -> bytes:
        """The picture as PNG bytes (white background)."""
        return render.png(self.layout(), dpi=dpi)

    def _repr_mimebundle_(self, include: Any = None,
                          exclude: Any = None) -> tuple[dict, dict]:
        """The SVG and the text listing; the description and its lint report in the
        output metadata (a failed lint raises, unless ``CH6_DIAGRAM_LINT=off``)."""
        lay = self.layout()
        report = _lint(lay)
        check_strict(report, self.title)
        meta = self.describe()
        meta["lint"] = report.summary()
        data = {"image/svg+xml": render.svg(lay), "text/plain": str(self)}
        return data, {METADATA_KEY: meta}

    def _flatten(self, prefix: str) -> tuple[dict[str, Block], list[Wire]]:
        flat: dict[str, Block] = {}
        wires: list[Wire] = []
        sub_in: dict[tuple[str, int], str] = {}
        sub_out: dict[tuple[str, int], str] = {}
        for b in self._blocks.values():
            if b.type != "Subsystem":
                flat[prefix + b.name] = b
                continue
            inner = b.params["diagram"]
            f2, w2 = inner._flatten(prefix + b.name + "/")
            flat.update(f2)
            wires.extend(w2)
            for ib in inner._blocks.values():
                path = prefix + b.name + "/" + ib.name
                if ib.type == "Inport":
                    sub_in[(b.name, ib.params["port"])] = path
                elif ib.type == "Outport":
                    sub_out[(b.name, ib.params["port"])] = path
        for w in self._wires:
            s, d = (w.src, w.src_port), (w.dst, w.dst_port)
            src, sport = (sub_out[s], 1) if s in sub_out else (prefix + s[0], s[1])
            dst, dport = (sub_in[d], 1) if d in sub_in else (prefix + d[0], d[1])
            wires.append(Wire(src, sport, dst, dport, w.label))
        return flat, wires

    # -- describing --------------------------------------------------------------------
    def words(self, path: str) -> str:
        """What the book calls the block ``path`` in a caption or the prose (Markdown):
        its block type by Simulink's library name (``library_name``) and the name
        it is shown under, ``"Gain $1/m$"``, ``"Gain viscous"``, ``"Constant ambient"``,
        or ``"Divide block"`` where that name is the library name. ``path`` is a block
        of this diagram or, with ``/``, of a subsystem (``"Chamber1/Divide"``).

        Glue it into a figure caption (``ch6.prose.glue_markdown``), so the caption
        names the diagram's blocks as the diagram has them."""
        head, _, rest = path.partition("/")
        if head not in self._blocks:
            raise DiagramError(f"no block {head!r} in {self.title or 'the diagram'!r}; its "
                               f"blocks are {', '.join(self._blocks)}")
        b = self._blocks[head]
        if rest:
            if b.type != "Subsystem":
                raise DiagramError(f"block {head!r} is a {b.type}, not a Subsystem: "
                                   f"{path!r} names no block")
            return b.params["diagram"].words(rest)
        kind, shown = library_name(b), b.shown_name
        if re.fullmatch(re.escape(kind) + r"\d*", shown):
            return f"{shown} block"
        return f"{kind} {shown}"

    def describe(self) -> dict:
        """A JSON-ready description: title, blocks (name, type, params), wires,
        subsystems."""
        out = {"title": self.title, "blocks": [], "wires": [], "subsystems": {}}
        for b in self._blocks.values():
            params = {k: _jsonable(v) for k, v in b.params.items() if k != "diagram"}
            entry = {"name": b.name, "type": b.type, "params": params}
            if b.display_name is not None:
                entry["display_name"] = b.display_name
            exprs = _exprs(b.params)
            if exprs:
                entry["exprs"] = exprs
            out["blocks"].append(entry)
            if b.type == "Subsystem":
                out["subsystems"][b.name] = b.params["diagram"].describe()
        for w in self._wires:
            out["wires"].append({"from": f"{w.src}:{w.src_port}",
                                 "to": f"{w.dst}:{w.dst_port}", "label": w.label})
        if self.context:
            out["context"] = dict(self.context)
        if self._wire_records:
            out["wire_units"] = [dict(r) for r in self._wire_records]
        if self.time_unit != "s":
            out["time_unit"] = self.time_unit
        return out

    def __str__(self) -> str:
        """The text listing: blocks with their parameters, then the wires (88
        columns)."""
        return "\n".join(self._listing(""))

    def _listing(self, indent: str) -> list[str]:
        lines = [f"{indent}{self.title or 'Diagram'}: {len(self._blocks)} blocks, "
                 f"{len(self._wires)} wires"]
        for b in self._blocks.values():
            params = ", ".join(f"{k}={_fmt(v)}" for k, v in b.params.items()
                               if k != "diagram" and v is not None)
            shown = f" {b.display_name!r}" if b.display_name is not None else ""
            entry = f"{b.name}{shown} [{b.type}] {params}".rstrip()
            lines.extend(textwrap.wrap(entry, 88,
                                       initial_indent=indent + "  ",
                                       subsequent_indent=indent + "      ",
                                       break_long_words=True, break_on_hyphens=False))
            if b.type == "Subsystem":
                lines.extend(b.params["diagram"]._listing(indent + "    "))
        for w in self._wires:
            lab = f"  ({plain(w.label)})" if w.label else ""
            lines.append(f"{indent}  {w.src}:{w.src_port} -> {w.dst}:{w.dst_port}{lab}")
        return lines

    def __repr__(self) -> str:
        return str(self)


def library_name(block: Block) -> str:
    """The name of ``block``'s type in Simulink's library: its type, but ``"Divide"``
    for a Product that divides (inputs such as ``"*/"``: Simulink's Divide block is a
    Product block with that setting, and is shown so)."""
    if block.type == "Product" and "/" in str(block.params.get("inputs", "")):
        return "Divide"
    return block.type


def _jsonable(v: Any) -> Any:
    """A parameter value for JSON: lists for arrays, and "inf"/"-inf"/"nan" as strings
    (JSON has no infinite numbers; a Saturation's open limit is ``inf``)."""
    if isinstance(v, np.ndarray):
        return [_jsonable(x) for x in v.tolist()]
    if isinstance(v, (np.floating, np.integer)):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return str(v)
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    return v


def _exprs(params: dict) -> dict[str, Any]:
    """``{param: expression}`` of the parameters that are :class:`ch6.params.Value`
    (a page's parameter, or arithmetic on them: ``-b/J``); a vector or matrix with a
    Value among its entries (:func:`ch6.params.matrix_of`) as the same nesting of
    expressions (a plain entry as its number: ``[["0", "1"], ["-k/m1", "-b/m1"]]``)."""
    from ..params import Value
    out: dict[str, Any] = {}
    for k, v in params.items():
        if isinstance(v, Value):
            out[k] = v.expr
        elif isinstance(v, (list, tuple, np.ndarray)) and any(
                isinstance(x, Value) for x in np.ravel(np.asarray(v, dtype=object))):
            out[k] = _nested_exprs(v)
    return out


def _nested_exprs(v: Any) -> Any:
    from ..params import Value
    if isinstance(v, (list, tuple, np.ndarray)):
        return [_nested_exprs(x) for x in v]
    return v.expr if isinstance(v, Value) else Value(float(v)).expr


def _nested(f: Callable[[float, str], Any], values: Any, exprs: Any) -> Any:
    """``f(value, expression)`` over a parameter and its expressions, as nested."""
    if isinstance(exprs, list):
        return [_nested(f, v, e) for v, e in zip(values, exprs)]
    return f(values, exprs)


def _fmt(v: Any) -> str:
    if isinstance(v, str):
        return repr(v)
    a = np.asarray(v, dtype=float) if not isinstance(v, bool) else None
    if a is None:
        return str(v)
    if a.ndim == 0:
        return f"{float(a):.6g}"
    if a.ndim == 1:
        return "[" + " ".join(f"{x:.6g}" for x in a) + "]"
    return "[" + "; ".join(" ".join(f"{x:.6g}" for x in row) for row in a) + "]"


def plain(label: str) -> str:
    """A wire label without TeX markup, for the text listing."""
    s = label.replace("$", "")
    s = re.sub(r"\\(mathrm|text|mathit)\{([^}]*)\}", r"\2", s)
    s = re.sub(r"\\dot\{?\\?(\w+)\}?", r"\1_dot", s)
    s = re.sub(r"\\ddot\{?\\?(\w+)\}?", r"\1_ddot", s)
    return s.replace("\\", "").replace("{", "").replace("}", "")


def _from_json(v: Any) -> Any:
    """Inverse of :func:`_jsonable` for parameter values: "inf"/"-inf"/"nan" back to
    floats (lists stay lists: every block accepts them)."""
    if isinstance(v, str) and v in ("inf", "-inf", "nan"):
        return float(v)
    if isinstance(v, list):
        return [_from_json(x) for x in v]
    return v


def from_description(desc: dict, hints: dict | None = None) -> Diagram:
    """Rebuild a :class:`Diagram` from :meth:`Diagram.describe` (e.g. a stored
    notebook's ``ch6.diagram`` output metadata).

    ``describe()`` holds no layout hints; ``hints`` maps a block name to ``(at, flip)``
    (for blocks inside a subsystem, ``"subsystem/block"``), and a block entry may carry
    ``"at"`` and ``"flip"`` itself. Without hints a block goes where
    :meth:`Diagram.layout` puts an unplaced one.
    """
    return _rebuild(desc, hints or {}, "")


def _rebuild(desc: dict, hints: dict, prefix: str) -> Diagram:
    from ..params import Value
    d = Diagram(desc.get("title", ""))
    d.context = dict(desc.get("context") or {})
    d._wire_records = [dict(r) for r in desc.get("wire_units") or []]
    d.time_unit = desc.get("time_unit", "s")
    subs = desc.get("subsystems") or {}
    for b in desc["blocks"]:
        params = {k: _from_json(v) for k, v in (b.get("params") or {}).items()}
        for k, ex in (b.get("exprs") or {}).items():     # lowest precedence: parenthesised
            params[k] = _nested(lambda v, e: Value(float(v), e, 0), params[k], ex)
        if b["type"] == "Subsystem":
            params["diagram"] = _rebuild(subs[b["name"]], hints,
                                         prefix + b["name"] + "/")
        at, flip = hints.get(prefix + b["name"], (b.get("at"), b.get("flip", False)))
        d.add(b["name"], b["type"], at=tuple(at) if at is not None else None,
              flip=bool(flip), display_name=b.get("display_name"), **params)
    for w in desc["wires"]:
        d.connect(w["from"], w["to"], label=w.get("label"))
    return d


Diagram.from_description = staticmethod(from_description)
