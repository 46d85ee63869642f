"""The standard tracking loop, built with :func:`control.interconnect`."""

from __future__ import annotations

from collections.abc import Mapping

import control as ct

from .affine import AffineSystem
from .exceptions import ModelError

__all__ = ["closed_loop"]


def _plant_block(plant, params):
    if isinstance(plant, AffineSystem):
        return plant.to_iosys(params=params)
    if params:
        raise ModelError(
            "params overrides need an AffineSystem plant; for a ready block pass "
            "params to simulate() instead"
        )
    if not isinstance(plant, ct.InputOutputSystem):
        raise ModelError(
            f"plant must be an AffineSystem or a python-control system, got "
            f"{type(plant).__name__}"
        )
    return plant


def closed_loop(
    plant,
    controller: ct.InputOutputSystem,
    reference: ct.InputOutputSystem,
    name: str | None = None,
    disturbance: bool = False,
    noise: bool = False,
    actuator: ct.InputOutputSystem | None = None,
    params: Mapping[str, float] | None = None,
) -> ct.InterconnectedSystem:
    """Build the standard tracking loop reference -> controller -> plant.

    Every controller input is wired by name: a plant output (``y`` or a
    state such as ``x1``), a reference output (``yd[k]``), or ``e``, the
    tracking error ``y - yd[0]``. This covers the ZD/ZGD/GD controllers (which
    read the states and ``yd[0..r]``) and linear controllers acting on ``e``.

    Parameters
    ----------
    plant : AffineSystem or control.InputOutputSystem
        The plant; a block must have input ``u`` and outputs ``y`` and the
        states the controller reads.
    controller : control.InputOutputSystem
        A block with output ``u``.
    reference : control.InputOutputSystem
        A reference generator with outputs ``yd[0] ..``.
    name : str, optional
        Name of the loop (default ``"<controller>-loop"``).
    disturbance : bool, default False
        Add a loop input ``d`` that adds to ``u`` at the plant input.
    noise : bool, default False
        Add loop inputs ``n[0] ..``, one per plant signal the controller
        reads (in the order the controller reads them), each added to that
        measurement.
    actuator : control.InputOutputSystem, optional
        A single-input single-output block (for example a saturation)
        inserted between the controller (plus ``d``) and the plant.
    params : mapping of str to float, optional
        Plant parameter overrides (for an :class:`AffineSystem` plant); the
        controller keeps the values of the model it was designed on, so this
        is how a model-mismatch study is set up.

    Returns
    -------
    control.InterconnectedSystem
        Inputs ``d`` and/or ``n[i]`` if requested; outputs ``y``, ``yd``,
        ``e`` (``= y - yd``), ``u`` (the controller's command), then the plant
        states.

    Raises
    ------
    ModelError
        If a controller input cannot be matched to a signal, or block names
        clash.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> plant = zd.plants.flexible_joint()
    >>> ctrl = zd.zd_controller(plant, 10)
    >>> ref = zd.reference("pi*sin(t)/4 + pi/4", 4)
    >>> loop = zd.closed_loop(plant, ctrl, ref)
    >>> loop.output_labels[:4]
    ['y', 'yd', 'e', 'u']
    """
    pblock = _plant_block(plant, params)
    names = [pblock.name, controller.name, reference.name]
    if actuator is not None:
        names.append(actuator.name)
    if len(set(names)) != len(names):
        raise ModelError(f"block names must be distinct, got {names}")
    P, C, R = names[:3]
    yname = pblock.output_labels[0]
    plant_outputs = set(pblock.output_labels)
    ref_outputs = set(reference.output_labels)
    if "yd[0]" not in ref_outputs:
        raise ModelError(f"reference {R} has no output yd[0]")
    if "u" not in controller.output_labels:
        raise ModelError(f"controller {C} has no output u")

    connections, measured = [], []
    for sig in controller.input_labels:
        if sig in plant_outputs:
            connections.append([f"{C}.{sig}", f"{P}.{sig}"])
            measured.append(sig)
        elif sig in ref_outputs:
            connections.append([f"{C}.{sig}", f"{R}.{sig}"])
        elif sig == "e":
            connections.append([f"{C}.e", f"{P}.{yname}", f"-{R}.yd[0]"])
            measured.append("e")
        else:
            raise ModelError(
                f"controller input {sig!r} matches no plant output "
                f"{sorted(plant_outputs)}, no reference output "
                f"{sorted(ref_outputs)}, and is not 'e'"
            )
    plant_in = f"{P}.u"
    if actuator is not None:
        A = actuator.name
        connections += [
            [f"{A}.{actuator.input_labels[0]}", f"{C}.u"],
            [plant_in, f"{A}.{actuator.output_labels[0]}"],
        ]
        drive = f"{A}.{actuator.input_labels[0]}"
    else:
        connections.append([plant_in, f"{C}.u"])
        drive = plant_in

    inplist, inputs = [], []
    if disturbance:
        inplist.append([drive])
        inputs.append("d")
    if noise:
        for i, sig in enumerate(measured):
            inplist.append([f"{C}.{sig}"])
            inputs.append(f"n[{i}]")

    states = [s for s in pblock.output_labels[1:] if s in pblock.state_labels]
    outlist = [f"{P}.{yname}", f"{R}.yd[0]", [f"{P}.{yname}", f"-{R}.yd[0]"], f"{C}.u"]
    outlist += [f"{P}.{s}" for s in states]
    outputs = ["y", "yd", "e", "u", *states]
    syslist = [pblock, reference, controller]
    if actuator is not None:
        syslist.append(actuator)
    loop = ct.interconnect(
        syslist,
        connections=connections,
        inplist=inplist,
        outlist=outlist,
        inputs=inputs or None,
        outputs=outputs,
        name=name or f"{C}-loop",
        check_unused=False,
    )
    return loop
