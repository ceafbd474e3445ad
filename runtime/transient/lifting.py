"""The numbers of an SX function moved out of its code into an input: :func:`lift`.

A compiled step is cached under a hash of its serialised CasADi function (:mod:`rotorgen.runtime.compile`).  Built
from a model, the function holds the model's numbers (a disc's mass, a bearing's Hertz constant, the seal's
coefficients, the step size) as constants in its instructions, so that changing any of them changes the hash and
compiles again.  :func:`lift` rebuilds the function with every constant read from one more input instead: the same
instructions in the same order (the results are bit-identical), and a serialisation that depends on the model's
structure only (which numbers go where), not on their values.  docs/transient.md, "Compiled once per structure".

Two numbers of equal value are one constant to CasADi (it keeps one node a value), hence one entry of the input: a
model whose numbers coincide where another's differ (a step size equal to a clearance) has another structure and
compiles once more.  It never computes with another model's numbers: equal keys mean equal sharing.
"""

import casadi as ca
import numpy as np

_SPECIAL = {ca.OP_CONST, ca.OP_INPUT, ca.OP_OUTPUT}


def lift(f: ca.Function, name="constants"):
    """``(g, values)``: ``g(*inputs, values)`` equals ``f(*inputs)`` with every constant of ``f`` an entry of the input
    ``name`` (the last of ``g``).

    Parameters
    ----------
    f : casadi.Function
        an SX function whose instructions are scalar operations (no calls of other functions: SX inlines them).
    name : str
        the new input's name.

    Returns
    -------
    g : casadi.Function
        same name, inputs and outputs (and their sparsity) as ``f``, plus ``name`` last.
    values : ndarray
        the constants, in the order ``g`` reads them.

    Raises
    ------
    ValueError
        where ``f`` is not an SX function of scalar operations.
    """
    if not f.is_a("SXFunction"):
        raise ValueError(f"{f.name()}: only SX functions can be lifted")
    inputs = [ca.SX.sym(f.name_in(i), f.sparsity_in(i)) for i in range(f.n_in())]
    nz_in = [x.nonzeros() for x in inputs]
    outputs = [[ca.SX(0)] * f.nnz_out(i) for i in range(f.n_out())]
    count = sum(1 for k in range(f.n_instructions()) if f.instruction_id(k) == ca.OP_CONST)
    c = ca.SX.sym(name, count)
    values, work = np.empty(count), {}
    j = 0
    for k in range(f.n_instructions()):
        op, args, res = f.instruction_id(k), f.instruction_input(k), f.instruction_output(k)
        if op == ca.OP_CONST:
            values[j] = f.instruction_constant(k)
            work[res[0]] = c[j]
            j += 1
        elif op == ca.OP_INPUT:
            work[res[0]] = nz_in[args[0]][args[1]]
        elif op == ca.OP_OUTPUT:
            outputs[res[0]][res[1]] = work[args[0]]
        elif len(args) == 1:
            work[res[0]] = ca.SX.unary(op, work[args[0]])
        elif len(args) == 2:
            work[res[0]] = ca.SX.binary(op, work[args[0]], work[args[1]])
        else:
            raise ValueError(f"{f.name()}: instruction {k} (operation {op}) is not a scalar operation")
    outs = [ca.SX(f.sparsity_out(i), ca.vertcat(*o) if o else ca.SX(0, 1)) for i, o in enumerate(outputs)]
    g = ca.Function(f.name(), [*inputs, c], outs, [*f.name_in(), name], f.name_out(), {"cse": True})
    return g, values
