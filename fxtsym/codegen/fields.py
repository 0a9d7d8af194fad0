"""Field-wise kernels: a controller Function with one argument per struct member, for the C API.

The controller's Functions take and return whole vectors in ``LAYOUT`` order (``params``,
``state``, ...), which is what the simulator and the ``.casadi`` files use.  The C API's structs
hold the same numbers as named members; passing a struct to a vector kernel would need either a
copy into an array (the packing the wrapper used to do on every step) or treating the struct as an
array, which C does not allow.  :func:`field_kernel` builds the same expressions with one argument
per member instead, so that the wrapper passes ``&params->mass``, ``params->inertia``,
``&next.t``, ... straight to the kernel: no copies, no assumption about struct layout.

Arguments that no output depends on are left out (the wrapper then does not pass them), and an
argument that is not a struct (``dt``, the step's ``constants``) stays one vector.  The result
is the same expression graph (the vector Function is called on the concatenated member
symbols), so the field-wise kernel computes exactly what the vector Function computes.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from ..core.errors import InputError

__all__ = ["FieldKernel", "field_kernel"]


@dataclass(frozen=True)
class FieldKernel:
    """A field-wise kernel and where each of its arguments comes from.

    ``inputs``/``outputs``: one ``(kind, field)`` per argument, ``kind`` a struct kind of the layout
    (``"params"``, ``"state"``, ...) and ``field`` a member name, or ``(name, None)`` for a vector
    argument that is not a struct (``"dt"``, ``"constants"``)."""

    function: ca.Function
    inputs: tuple
    outputs: tuple

    @property
    def name(self) -> str:
        return self.function.name()


def field_kernel(f: ca.Function, name: str, in_kinds, out_kinds, structs: dict) -> FieldKernel:
    """The field-wise form of ``f`` named ``name``.

    ``in_kinds``/``out_kinds`` give, per input/output of ``f``, the struct kind whose members it is
    (a key of ``structs``, :func:`fxtsym.codegen.capi.check_layout`), or None to keep it one vector.
    """
    if len(in_kinds) != f.n_in() or len(out_kinds) != f.n_out():
        raise InputError(f"field kernel {name!r}: {f.n_in()} inputs and {f.n_out()} outputs; rule: one kind each")
    syms, names, args, sources = [], [], [], []
    for i, kind in enumerate(in_kinds):
        if kind is None:
            s = ca.SX.sym(f.name_in(i), f.size1_in(i))
            syms.append(s)
            names.append(f.name_in(i))
            args.append(s)
            sources.append((f.name_in(i), None))
            continue
        parts = []
        for field, n in structs[kind].fields:
            s = ca.SX.sym(f"{kind}_{field}", n)
            parts.append(s)
            syms.append(s)
            names.append(f"{kind}_{field}")
            sources.append((kind, field))
        args.append(ca.vertcat(*parts))
    outs = f.call(args)
    res, res_names, targets = [], [], []
    for j, kind in enumerate(out_kinds):
        if kind is None:
            res.append(outs[j])
            res_names.append(f.name_out(j))
            targets.append((f.name_out(j), None))
            continue
        k = 0
        for field, n in structs[kind].fields:
            res.append(outs[j][k:k + n])
            res_names.append(f"{f.name_out(j)}_{field}")
            targets.append((kind, field))
            k += n
        if k != outs[j].numel():
            raise InputError(f"output {f.name_out(j)!r} of {f.name()!r} has {outs[j].numel()} values; "
                             f"rule: the {k} of LAYOUT[{kind!r}]")
    everything = ca.vertcat(*res)
    keep = [i for i, s in enumerate(syms) if ca.depends_on(everything, s)]
    fn = ca.Function(name, [syms[i] for i in keep], res, [names[i] for i in keep], res_names, {"cse": True})
    return FieldKernel(fn, tuple(sources[i] for i in keep), tuple(targets))
