"""The topics page and the general index: which problem shows which idea.

Each problem notebook declares its topics in its metadata, ``"ch6": {"topics": [...]}``,
with keys of :data:`TOPICS`. At every build the book's extension ``ch6_book``

* writes ``book/generated/topics.md``: each topic with what it is about and links to the
  problems that show it, in the order of :data:`TOPICS`;
* adds an entry for each topic of a problem to the book's general index (``genindex``),
  pointing at the top of that problem's page.

A topic key that :data:`TOPICS` does not know, or a problem notebook without topics,
stops the build (:class:`TopicError`), so the page never silently leaves one out.
"""

from __future__ import annotations

import re
from pathlib import Path

from ch6_notebooks import load

#: key -> (title, what a reader learns there). The order is the page's order.
TOPICS: dict[str, tuple[str, str]] = {
    "integrator-block": ("The integrator-block method",
                         "Integrator blocks with initial conditions: needed for non-zero "
                         "initial conditions and for nonlinear models."),
    "transfer-function": ("Transfer Fcn blocks",
                          "A transfer function from rest, for a linear model with zero "
                          "initial conditions."),
    "state-space": ("State-space models",
                    "The state-space representation and Simulink's State-Space block."),
    "lsim-hold": ("MATLAB's lsim and its input hold",
                  "lsim's zero-order and first-order holds, and how far apart they are."),
    "input-edges": ("Steps and pulses on the step grid",
                    "Input edges: on the grid they add no error beyond the method's own; "
                    "between grid points they cost order h."),
    "chatter": ("Dry friction and chatter",
                "A Sign block or a friction law switching at every step near zero speed."),
    "kinks": ("Kinks: saturation and one-sided springs",
              "A break in the slope of the right-hand side costs order h² in the step "
              "that contains it."),
    "event-reference": ("Event-driven references",
                        "Switching models solved piece by piece between their switching "
                        "times, as an exact reference."),
    "frequency-response": ("Sinusoidal inputs and frequency response",
                           "Steady amplitude and phase against |G(jω)|."),
    "resonance": ("Resonance", "Inputs near a natural frequency, and what they do."),
    "linearisation": ("Equilibria and linearisation",
                      "Operating points of a nonlinear model and its linear model about "
                      "them."),
    "nonlinear-fcn": ("Nonlinear laws in a User-Defined Fcn",
                      "Damper, friction, inductor and orifice laws as Fcn blocks."),
    "energy": ("Energy balances", "Integrating a power to get the energy lost."),
    "parameter-recovery": ("Parameters recovered from printed numbers",
                           "The problem statement is lost: parameters solved back from the "
                           "matrices and results the solutions print."),
    "stiffness": ("Fast modes, stability limits and stiffness",
                  "When a fast mode, not the accuracy wanted, sets the largest step, and "
                  "the implicit solvers that remove the limit."),
    "spurious-fixed-point": ("A spurious fixed point",
                             "A run that reports success while RK4's step holds it at a "
                             "wrong value."),
    "subsystems": ("Subsystems", "Models built from Simulink subsystems."),
    "manual-switch": ("The Manual Switch", "One model, two laws, chosen by a switch."),
    "electrical": ("Electrical circuits", "RL and RLC circuits and an RC filter."),
    "thermal": ("Thermal systems", "Heat capacities, thermal resistances, cooling."),
    "fluid-power": ("Hydraulic and pneumatic systems",
                    "Orifices, chambers, compressibility and choked flow."),
}

PAGE = "topics.md"
_PROBLEM = re.compile(r"p(\d+)_(\d+)_")


class TopicError(RuntimeError):
    """A problem's topics cannot be listed truthfully (unknown key, none declared)."""


def topics_of(path: Path) -> list[str]:
    """The topics a notebook declares (its metadata ``ch6.topics``), checked."""
    meta = load(path).get("metadata", {})
    topics = (meta.get("ch6") or {}).get("topics")
    if not topics:
        raise TopicError(f"{Path(path).name} declares no topics: add its metadata "
                         f'"ch6": {{"topics": [...]}} with keys of ch6_topics.TOPICS')
    unknown = [t for t in topics if t not in TOPICS]
    if unknown:
        raise TopicError(f"{Path(path).name}: unknown topic(s) {unknown}; known: "
                         f"{', '.join(TOPICS)}")
    return list(topics)


def _number(path: Path) -> str:
    m = _PROBLEM.match(Path(path).name)
    return f"{int(m[1])}.{int(m[2])}" if m else Path(path).stem


def page(problems: list[Path]) -> str:
    """The topics page (MyST Markdown, for ``book/generated/``)."""
    shown: dict[str, list[Path]] = {t: [] for t in TOPICS}
    for p in problems:
        for t in topics_of(p):
            shown[t].append(p)
    lines = ["<!-- Generated by book/_ext/ch6_topics.py at book-build time; do not edit. -->",
             "", "(topics-page)=", "# Topics", "",
             "The ideas of the chapter and the problems that show them. Each problem page "
             "declares its topics; the book's {ref}`general index <genindex>` lists them "
             "too.", ""]
    for key, (title, what) in TOPICS.items():
        if not shown[key]:
            continue
        links = ", ".join(f"[{_number(p)}](../problems/{p.name})" for p in shown[key])
        lines += [f"({'topic-' + key})=", f"## {title}", "", what, "",
                  f"Problems: {links}.", ""]
    return "\n".join(lines)


def write_page(generated: Path, problems: list[Path]) -> Path | None:
    """Write the page into ``generated``; returns it if it changed, else None."""
    import ch6_pages

    return ch6_pages.write_if_changed(Path(generated) / PAGE, page(problems))


def index_entries(path: Path) -> list[str]:
    """The general-index entries of a problem page: "topic; Problem 6.N"."""
    return [f"{TOPICS[t][0]}; Problem {_number(path)}" for t in topics_of(path)]
