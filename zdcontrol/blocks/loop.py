"""The standard tracking loop, built with :func:`control.interconnect`.

One builder for any number of outputs ``p`` and inputs ``m``. Signals are
wired by name, and named once for every loop:

- one output: ``y``, ``yd``, ``e = y - yd``; several: the plant's output
  names, ``yd1 .. ydp``, ``e1 .. ep`` (``e_i = y_i - yd_i``);
- the commands under the plant's input names (``u`` when the plant's input
  is ``u``): a controller's outputs are named like the plant's inputs;
- then the plant states.

The errors are the plant model's
(:meth:`~zdcontrol.model.base.Model.output_error`): for an output that wraps
modulo ``2 pi`` (a continuous joint's angle) a block ``errors`` computes the
wrapped difference, which the loop outputs and a controller input ``e``
receive; for every other output the error is the plain difference.

Sign convention: the loop's tracking error is the paper's ``e = y - yd``
(output ``e``, and the signal a controller input named ``e`` receives by
default). python-control's examples write linear controllers for ``e = r -
y``; pass ``error_sign=-1`` to :func:`closed_loop` for those (see there).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Literal

import control as ct
import numpy as np

from ..base.validation import (
    check_choice,
    override_values,
)
from ..exceptions import (
    ArgumentError,
    ArgumentTypeError,
    DesignError,
    ModelError,
    ZDControlError,
)
from ..model.base import is_model
from ..symbolic.iosys import SymbolicIOSystem
from ..symbolic.signals import signal_index
from .loop_signals import ERRORS, LoopSignals, error_block, loop_signals
from .ranges import check_path_range

__all__ = ["closed_loop", "plant_block"]


def plant_block(
    system,
    *,
    outputs: Literal["output", "states"] = "output",
    params: Mapping[str, float] | None = None,
    name: str | None = None,
) -> SymbolicIOSystem:
    """The plant as a python-control block, with a choice of outputs.

    Parameters
    ----------
    system : Model
        The model (an :class:`~zdcontrol.AffineSystem` or a numeric model).
    outputs : {"output", "states"}, default "output"
        ``"output"``: the output ``y`` (its name) then the states, as
        :meth:`AffineSystem.to_iosys`; ``"states"``: exactly the states, in
        order, as :func:`control.create_statefbk_iosystem` expects of a
        plant.
    params : mapping of str to float, optional
        Parameter overrides, by name.
    name : str, optional
        Block name (default: the system name).

    Returns
    -------
    SymbolicIOSystem

    Raises
    ------
    ArgumentTypeError
        If ``system`` is not a model or an argument has the wrong type.
    ArgumentError
        For an unknown ``outputs`` option or parameter name, or a NaN value.

    Examples
    --------
    A state feedback from python-control's own factory:

    >>> import control as ct, numpy as np, zdcontrol as zd
    >>> plant = plant_block(zd.plants.flexible_joint(), outputs="states")
    >>> plant.output_labels
    ['x1', 'x2', 'x3', 'x4']
    >>> ctrl, loop = ct.create_statefbk_iosystem(plant, np.ones((1, 4)))
    >>> loop.nstates
    4
    """
    if not is_model(system):
        raise ArgumentTypeError(
            f"system must be an AffineSystem, got {type(system).__name__}"
        )
    check_choice(outputs, "outputs", ["output", "states"])
    if name is not None and not isinstance(name, str):
        raise ArgumentTypeError(f"name must be a string, got {name!r}")
    if params is not None:
        override_values(
            system.param_values, params, f"the parameters of plant {system.name}"
        )
    block = system.to_iosys(params=params, name=name)
    if outputs == "output":
        return block
    if not isinstance(block, SymbolicIOSystem):
        return ct.nlsys(
            block.updfcn,
            None,
            states=block.state_labels,
            inputs=block.input_labels,
            outputs=block.state_labels,
            params=block.params,
            name=block.name,
        )
    states = SymbolicIOSystem(
        states=block.sym_states,
        inputs=block.sym_inputs,
        dynamics=block.sym_dynamics,
        outputs=block.sym_states,
        params=block.sym_params,
        state_names=block.state_labels,
        input_names=block.input_labels,
        output_names=block.state_labels,
        name=block.name,
    )
    # python-control's own mark of "the output is the state", which
    # create_statefbk_iosystem checks; the symbolic outputs say the same.
    states.outfcn = None
    return states


def _plant(plant, params) -> tuple[ct.InputOutputSystem, LoopSignals]:
    if is_model(plant):
        block = plant_block(plant, params=params)
        return block, loop_signals(plant.output_names, plant.inputs)
    if not isinstance(plant, ct.InputOutputSystem):
        raise ArgumentTypeError(
            f"plant must be an AffineSystem or a python-control system, got "
            f"{type(plant).__name__}"
        )
    if params:
        raise ArgumentError(
            "params overrides need an AffineSystem plant; for a ready block pass "
            "params to simulate() instead"
        )
    return plant, loop_signals(plant.output_labels[:1], plant.input_labels)


def _orders(labels, prefix: str) -> list[int]:
    return [k for k in (signal_index(n, prefix) for n in labels) if k is not None]


def _check_names(
    pblock, sig: LoopSignals, controller, reference, actuator, errors
) -> None:
    signals = {*sig.loop_outputs, *sig.references, *sig.errors, *sig.inputs}
    signals |= {*sig.outputs, "y", "yd", "e"}
    clash = sorted({*pblock.state_labels} & signals)
    if clash:
        raise ModelError(
            f"plant state(s) {clash} of {pblock.name} clash with the loop signals "
            f"{sorted(signals)}: rename the state(s) in the model (the loop reports "
            "the outputs, the references, the errors, the commands and every state "
            "by name)"
        )
    if len(set(pblock.output_labels)) != pblock.noutputs:
        raise ModelError(
            f"plant {pblock.name} has repeated output names {pblock.output_labels}"
        )
    names = [pblock.name, controller.name, reference.name]
    names += [b.name for b in (actuator, errors) if b is not None]
    if len(set(names)) != len(names):
        raise ModelError(f"block names must be distinct, got {names}")
    missing = [s for s in sig.first if s not in reference.output_labels]
    if missing and len(sig.first) == 1:
        raise ModelError(f"reference {reference.name} has no output yd[0]")
    if missing:
        p = len(sig.first)
        raise ModelError(
            f"reference {reference.name} has no output(s) {missing}; for {p} "
            f"outputs build it with zd.reference([path1, ..., path{p}], orders) "
            "(signals yd<i>[k], i from 1)"
        )
    absent = [u for u in sig.inputs if u not in controller.output_labels]
    if absent:
        raise ModelError(
            f"controller {controller.name} has no output {absent[0]}: it has "
            f"outputs {controller.output_labels} but the plant inputs are "
            f"{list(sig.inputs)}, and every plant input must be a controller "
            f"output of the same name (missing {absent})"
        )
    for prefix in sig.prefixes:
        need = _orders(controller.input_labels, prefix)
        have = _orders(reference.output_labels, prefix)
        if need and max(need) > max(have):
            raise ModelError(
                f"controller {controller.name} reads {prefix}[{max(need)}] but "
                f"reference {reference.name} stops at {prefix}[{max(have)}]: build "
                f"the reference with order {max(need)} (zd.reference(path, "
                f"{max(need)}))"
            )


#: The name of the loop's error block (:func:`error_block`).
def _wire(pblock, sig, controller, reference, actuator, options, sign, name, errors):
    disturbance, noise = options
    P, C, R = pblock.name, controller.name, reference.name
    plant_outputs = set(pblock.output_labels)
    ref_outputs = set(reference.output_labels)
    ys = [f"{P}.{y}" for y in sig.outputs]
    yd0 = [f"{R}.{s}" for s in sig.first]
    connections, measured = [], []
    if errors is None:
        es = [[y, f"-{r}"] for y, r in zip(ys, yd0, strict=True)]
    else:
        es = [[f"{ERRORS}.{e}"] for e in sig.errors]
        for names, signals in ((sig.loop_outputs, ys), (sig.references, yd0)):
            connections += [
                [f"{ERRORS}.{n}", s] for n, s in zip(names, signals, strict=True)
            ]
    for label in controller.input_labels:
        if label in plant_outputs:
            connections.append([f"{C}.{label}", f"{P}.{label}"])
            measured.append(label)
        elif label in sig.loop_outputs:
            i = sig.loop_outputs.index(label)
            connections.append([f"{C}.{label}", ys[i]])
            measured.append(label)
        elif label in ref_outputs:
            connections.append([f"{C}.{label}", f"{R}.{label}"])
        elif label in sig.errors:
            i = sig.errors.index(label)
            terms = es[i] if sign > 0 else [_negated(t) for t in es[i]]
            connections.append([f"{C}.{label}", *terms])
            measured.append(label)
        else:
            raise ModelError(
                f"controller input {label!r} matches no plant output "
                f"{sorted(plant_outputs)}, no reference output "
                f"{sorted(ref_outputs)}, and is no error {list(sig.errors)}"
            )
    drives = [f"{P}.{u}" for u in sig.inputs]
    if actuator is not None:
        A = actuator.name
        for j, u in enumerate(sig.inputs):
            connections += [
                [f"{A}.{actuator.input_labels[j]}", f"{C}.{u}"],
                [drives[j], f"{A}.{actuator.output_labels[j]}"],
            ]
        drives = [f"{A}.{label}" for label in actuator.input_labels]
    else:
        connections += [
            [d, f"{C}.{u}"] for d, u in zip(drives, sig.inputs, strict=True)
        ]
    inplist, inputs = [], []
    if disturbance:
        inplist += [[d] for d in drives]
        inputs += list(sig.disturbances)
    if noise:
        for i, label in enumerate(measured):
            inplist.append([f"{C}.{label}"])
            inputs.append(f"n[{i}]")
    states = [s for s in pblock.output_labels if s in pblock.state_labels]
    outlist = [
        *ys,
        *yd0,
        *es,
        *(f"{C}.{u}" for u in sig.inputs),
        *(f"{P}.{s}" for s in states),
    ]
    syslist = [pblock, reference, controller]
    if actuator is not None:
        syslist.append(actuator)
    if errors is not None:
        syslist.append(errors)
    return ct.interconnect(
        syslist,
        connections=connections,
        inplist=inplist,
        outlist=outlist,
        inputs=inputs or None,
        outputs=[
            *sig.loop_outputs,
            *sig.references,
            *sig.errors,
            *sig.inputs,
            *states,
        ],
        name=name or f"{C}-loop",
        check_unused=False,
    )


def _negated(signal: str) -> str:
    return signal[1:] if signal.startswith("-") else f"-{signal}"


def _unstable(loop) -> bool | None:
    """Whether the loop's Jacobian at the zero state has an unstable pole."""
    try:
        lin = ct.linearize(loop, np.zeros(loop.nstates), np.zeros(loop.ninputs))
        poles = np.linalg.eigvals(np.asarray(lin.A, dtype=float))
    except (ZDControlError, ValueError, ArithmeticError, np.linalg.LinAlgError):
        return None
    if not np.all(np.isfinite(poles)):
        return None
    return bool(np.max(poles.real, initial=-np.inf) > 1e-9)


def _check_options(controller, reference, actuator, flags, name, error_sign):
    for label, value in (("controller", controller), ("reference", reference)):
        if not isinstance(value, ct.InputOutputSystem):
            raise ArgumentTypeError(
                f"{label} must be a python-control system, got {type(value).__name__}"
            )
    if actuator is not None and (
        not isinstance(actuator, ct.InputOutputSystem)
        or actuator.ninputs != actuator.noutputs
    ):
        raise ArgumentTypeError(
            "actuator must be a python-control system with as many inputs as "
            "outputs (one per plant input; a single-input single-output block for "
            "one input)"
        )
    for label, value in flags:
        if not isinstance(value, bool | np.bool_):
            raise ArgumentTypeError(
                f"{label} must be True or False, got {type(value).__name__} {value!r}"
            )
    if name is not None and not isinstance(name, str):
        raise ArgumentTypeError(f"name must be a string, got {name!r}")
    if error_sign is not None and (
        isinstance(error_sign, bool) or error_sign not in (1, -1)
    ):
        raise ArgumentError(
            f"error_sign must be 1 (e = y - yd) or -1 (e = yd - y), got {error_sign!r}"
        )


def closed_loop(
    plant,
    controller: ct.InputOutputSystem,
    reference: ct.InputOutputSystem,
    name: str | None = None,
    disturbance: bool = False,
    noise: bool = False,
    actuator: ct.InputOutputSystem | None = None,
    params: Mapping[str, float] | None = None,
    *,
    error_sign: Literal[1, -1] | None = None,
) -> ct.InterconnectedSystem:
    """Build the standard tracking loop reference -> controller -> plant.

    Every controller input is wired by name: a plant output (``y`` or a
    state such as ``x1``), a reference output (``yd[k]``, ``yd<i>[k]``), or
    a tracking error (``e``, ``e<i>``); every plant input is driven by the
    controller output of the same name. This covers the ZD/ZGD/GD
    controllers (which read the states and the references) and linear
    controllers acting on the errors, for any number of outputs and inputs
    (see the module docstring for the names).

    Parameters
    ----------
    plant : Model or control.InputOutputSystem
        The plant; a block has its output first, then the states the
        controller reads. No plant state may be named like a loop signal.
    controller : control.InputOutputSystem
        A block whose outputs are named like the plant's inputs.
    reference : control.InputOutputSystem
        A reference generator with outputs ``yd[0] ..`` (one path per output:
        ``yd1[0] ..``, ``yd2[0] ..``).
    name : str, optional
        Name of the loop (default ``"<controller>-loop"``).
    disturbance : bool, default False
        Add loop inputs ``d`` (``d[0] .. d[m-1]``) that add to the commands
        at the plant inputs.
    noise : bool, default False
        Add loop inputs ``n[0] ..``, one per plant signal the controller
        reads (in the order the controller reads them), each added to that
        measurement.
    actuator : control.InputOutputSystem, optional
        A block with one input and one output per plant input (for example a
        saturation) inserted between the controller (plus ``d``) and the
        plant.
    params : mapping of str to float, optional
        Plant parameter overrides (for a model plant); the controller keeps
        the values of the model it was designed on, so this is how a
        model-mismatch study is set up.
    error_sign : {1, -1}, optional
        What a controller input ``e`` receives: ``1`` the paper's ``e = y -
        yd[0]``, ``-1`` python-control's ``e = r - y = yd[0] - y`` (for a
        linear controller written the python-control way, e.g.
        ``ct.tf(...)`` of a PID with positive gains). Default ``None``:
        ``1``, and for a linear (LTI) controller reading ``e`` a check: if
        the loop linearized at the zero state is unstable while the other
        sign makes it stable, a :class:`~zdcontrol.DesignError` asks for the
        sign. The loop output ``e`` is always ``y - yd``.

    Returns
    -------
    control.InterconnectedSystem
        Inputs ``d`` and/or ``n[i]`` if requested; outputs ``y``, ``yd``,
        ``e`` (``= y - yd``), the commands (named like the plant's inputs:
        ``u``), then the plant states; for several outputs ``y1 ..`` (the
        output names), ``yd1 ..``, ``e1 ..``, the commands, the states.

    Raises
    ------
    ArgumentTypeError
        For arguments of the wrong type.
    ArgumentError
        For unknown or NaN ``params``, or ``params`` with a block plant.
    ModelError
        If a controller input cannot be matched to a signal, a plant input
        has no controller output, block names clash, or a plant state is
        named like a loop signal.
    DesignError
        If a linear controller stabilizes the loop only with the other
        ``error_sign`` (see there).

    Warns
    -----
    PathRangeWarning
        If a reference path leaves the range of its output on the whole
        state space (see :func:`~zdcontrol.blocks.ranges.output_bounds`), as
        ``0.5 sin(t)`` for ``y2 = x1^2 + x3^2 >= 0``.

    See Also
    --------
    plant_block : The plant alone as a python-control block.
    simulate : Run the loop.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> plant = zd.plants.flexible_joint()
    >>> ctrl = zd.zd_controller(plant, 10)
    >>> ref = zd.reference("pi*sin(t)/4 + pi/4", 4)
    >>> loop = zd.closed_loop(plant, ctrl, ref)
    >>> loop.output_labels[:4]
    ['y', 'yd', 'e', 'u']

    A PID written for python-control's ``e = r - y`` needs ``error_sign=-1``:

    >>> import control as ct
    >>> s = ct.tf("s")
    >>> pid = ct.ss(5 + 20 / s, inputs="e", outputs="u", name="pid")
    >>> try:
    ...     zd.closed_loop(plant, pid, zd.reference("sin(t)", 0))
    ... except zd.DesignError as err:
    ...     print(str(err).split(";")[0])
    controller pid stabilizes the linearized loop only with error_sign=-1
    >>> loop = zd.closed_loop(plant, pid, zd.reference("sin(t)", 0), error_sign=-1)
    """
    flags = (("disturbance", disturbance), ("noise", noise))
    _check_options(controller, reference, actuator, flags, name, error_sign)
    pblock, sig = _plant(plant, params)
    if actuator is not None and actuator.ninputs != len(sig.inputs):
        raise ArgumentTypeError(
            f"actuator must have one input and one output per plant input "
            f"({len(sig.inputs)}: a single-input single-output block for a "
            f"single-input plant), got {actuator.ninputs}"
        )
    errors = error_block(plant, sig) if is_model(plant) else None
    _check_names(pblock, sig, controller, reference, actuator, errors)
    if is_model(plant):
        check_path_range(plant, reference)
    args = (pblock, sig, controller, reference, actuator, (disturbance, noise))
    loop = _wire(*args, error_sign or 1, name, errors)
    reads = any(e in controller.input_labels for e in sig.errors)
    linear = isinstance(controller, ct.LTI) and reads
    if error_sign is None and linear and _unstable(loop):
        if _unstable(_wire(*args, -1, name, errors)) is False:
            raise DesignError(
                f"controller {controller.name} stabilizes the linearized loop only "
                "with error_sign=-1; it reads e as python-control's r - y, while "
                "closed_loop feeds it e = y - yd by default. Pass error_sign=-1 "
                "(or error_sign=1 to keep this sign anyway)"
            )
    return loop
