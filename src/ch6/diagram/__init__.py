"""Simulink models as plain data: blocks, wires, a compiled right-hand side, a picture.

The worked solutions are built around Simulink diagrams whose figures are lost. A
:class:`Diagram` describes one of them: its blocks, with their Simulink names and
dialog parameters, and the wires between their ports. Nothing more. From that
description

* :meth:`Diagram.compile` builds the right-hand side ``f(t, x)`` the diagram stands
  for: the Integrators (and the states of Transfer Fcn and State-Space blocks) are the
  state vector, every other block is evaluated in dependency order. A problem notebook
  asserts that this ``f`` equals its sympy model's at sample states, so the picture
  cannot drift from the model that runs;
* ``display(diagram)`` draws it as SVG (text kept as text) and stores, beside it, a
  plain-text listing of the blocks and wires (which nbval compares) and, in the output
  metadata (key ``ch6.diagram``, read by the book's Simulink index), a machine-readable
  copy with the report of the layout lint.

The package is layered; a module imports only from the layers below it
(``tests/diagram/test_layers.py`` checks it):

* ``base`` (the error, wires, what a model holds) and ``glyphs`` (icon text);
* ``blocktypes``: every block type as one unit, one module per palette (parameters and
  defaults, ports, feedthrough, checks, ``output``/``derivative``, icon text, its
  Python equivalent);
* ``compile`` (the right-hand side) and ``geometry`` (the data model of a placed
  picture: :class:`~ch6.diagram.geometry.Layout`, fonts, ``measure``);
* ``icons``, ``route`` and ``labels`` (filling the geometry), then ``layout`` (where
  blocks, ports, wires and labels go: :meth:`Diagram.layout`, plain data an exporter
  can read);
* ``render`` (the picture) and ``lint`` (the layout checked: :meth:`Diagram.lint`);
* ``description``: :class:`Diagram` on top;
* ``xcos`` above all: writes a diagram as a Scilab Xcos model (``.zcos``), each block
  as its Xcos block. The diagrams of the stored problem notebooks are rebuilt from
  their output metadata (``Diagram.from_description``) by the book's own code,
  ``book/_ext/ch6_stored.py``, for the book's Xcos downloads and their test.

Example
-------
>>> d = Diagram("free decay")
>>> _ = d.add("gain", "Gain", gain=-0.25, at=(0, 0), flip=True)
>>> _ = d.add("int", "Integrator", initial_condition=20.0, state="omega", at=(1, 0))
>>> _ = d.connect("gain", "int", label=r"$\\dot\\omega$")
>>> _ = d.connect("int", "gain", label=r"$\\omega$")
>>> sim = d.compile()
>>> sim.state_names, sim.x0.tolist(), sim.rhs(0.0, [4.0]).tolist()
(['omega'], [20.0], [-1.0])
>>> d.lint().ok
True

Blocks and their dialog parameters (``ch6.blocks`` names)
----------------------------------------------------------
Sources: ``Constant(value)``, ``Clock()``, ``Step(step_time, initial_value,
final_value)``, ``Pulse Generator(amplitude, period, pulse_width, phase_delay)``,
``Sine Wave(amplitude, frequency, phase, bias)``, ``Ramp(slope, start_time,
initial_output)``.

Math: ``Gain(gain)`` (a scalar, or a matrix for a vector signal), ``Sum(signs="++")``
(one ``+``/``-`` per input; ``|`` is ignored, as in Simulink), ``Product(inputs="**")``
(``*`` multiplies, ``/`` divides: drawn as Simulink's Divide, × and ÷ by the ports),
``Fcn(expression)`` (Simulink syntax in ``u``, or ``u(1)``, ``u(2)`` when fed by a Mux;
``^`` is a power; sin cos tan exp log sqrt abs sign tanh atan), ``Math
Function(function, exponent)``, ``Saturation(upper_limit, lower_limit)``, ``Dead
Zone(start, end)``, ``Sign()``, ``Abs()``, ``Coulomb & Viscous Friction(offset,
gain)``.

Continuous: ``Integrator(initial_condition=0, state=None)`` (``state`` names its
state; a vector initial condition makes a vector integrator), ``Transfer
Fcn(numerator, denominator)``, ``State-Space(A, B, C, D, initial_conditions)``,
``Derivative()``. Simulink's Derivative block differentiates numerically (its output
is 0 at the first step); here it is exact, and therefore only accepts an input built
from sources, Gain and Sum (a known function of time), which is how the solutions use
it.

Routing: ``Manual Switch(position=1)`` (passes input 1 or 2; drawn with its lever),
``Mux(inputs=2)``, ``Demux(outputs=2)``, ``Subsystem(diagram)`` (a :class:`Diagram`
holding ``Inport(port)`` and ``Outport(port)`` blocks, whose names it shows by its
ports), ``Inport(port)``, ``Outport(port)``. Sinks: ``Scope(inputs=1)``, ``To
Workspace(variable_name)``.

Every block also takes ``display_name=`` (the name drawn under it, as Simulink shows
it; the block's id, which the code uses, by default) and the layout hints
``at=(col, row)`` (grid position; row 0 is the main path, rows below hold the feedback
paths; the hints order columns and rows, the spacing follows from their contents) and
``flip=True`` (input on the right, output on the left, as Simulink draws a block on a
feedback path). Wires are ``connect(src, dst, label)`` with ``"block"`` meaning port 1
and ``"block:k"`` port ``k`` (1-based; an output port for ``src``, an input port for
``dst``); a label names the wire's signal (one label per signal is drawn; a signal
leaving a Subsystem unlabelled takes the label it has inside).

Errors
------
:class:`DiagramError` (a ``ValueError``) names the problem: an unknown block type, a
missing, unknown or invalid parameter, a duplicate name, a port that does not exist,
an input port with no wire or with two, an algebraic loop (the blocks on it are
listed), a Derivative of a signal that depends on the state, and (on ``display``) a
picture that fails the layout lint (``ch6.diagram.lint``; ``CH6_DIAGRAM_LINT=off``
stores the report without raising, while the hints are being worked out).
"""

from .base import DiagramError
from .blocktypes import BLOCK_TYPES
from .compile import CompiledDiagram
from .description import METADATA_KEY, Diagram

__all__ = ["Diagram", "CompiledDiagram", "DiagramError", "BLOCK_TYPES", "METADATA_KEY"]
