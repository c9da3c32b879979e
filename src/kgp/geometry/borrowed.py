"""Array views numba does not reference-count (an intrinsic): for the arrays a kernel call hands to its helpers.

numba counts references to every array it passes to a function it does not inline, with an atomic add and an
atomic subtract per array per call; a state's proof passes a dozen arrays to each of a few helpers, and those
atomic operations cost more than the arithmetic. A view made by :func:`borrowed` has the same data, shape and
strides and no memory-info pointer, so each count is a test of a null pointer. It does not keep its array
alive: a function makes views of its own arguments only (its caller holds them for the call), and never
returns or stores one.
"""

from __future__ import annotations

from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic


@intrinsic
def borrowed(typingctx, array):
    """``array`` (any numba array) as a view without reference counting (module docstring); any other value as it is."""
    if not isinstance(array, types.Array):
        return array(array), lambda context, builder, signature, arguments: arguments[0]

    def codegen(context, builder, signature, arguments):
        source = context.make_array(signature.args[0])(context, builder, value=arguments[0])
        view = context.make_array(signature.return_type)(context, builder)
        for name in ("parent", "nitems", "itemsize", "data", "shape", "strides"):
            setattr(view, name, getattr(source, name))
        view.meminfo = cgutils.get_null_value(view.meminfo.type)
        return view._getvalue()

    return array(array), codegen


@njit(cache=True, inline="always")
def borrowed_scene(scene):
    """A Scene's packed tuple (:meth:`kgp.collision.CollisionChecker.kernel_scene`) with every array :func:`borrowed`."""
    return (borrowed(scene[0]), borrowed(scene[1]), borrowed(scene[2]), borrowed(scene[3]), borrowed(scene[4]),
            borrowed(scene[5]), borrowed(scene[6]), borrowed(scene[7]), borrowed(scene[8]), borrowed(scene[9]),
            borrowed(scene[10]), scene[11], scene[12])
