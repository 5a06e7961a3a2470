"""A per-configuration CasADi function evaluated for B configurations in one mapped call,
through a function buffer straight into numpy arrays (no DM conversions), optionally compiled
to C through the cache (:func:`ikopt.model.cache.compiled`)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ikopt.model import cache


class BatchFunction:
    """``fn`` (column inputs and outputs; sparse outputs are densified) mapped over ``batch``
    configurations (``threads`` worker threads), ``compiled``: compiled to C through the cache
    (:func:`ikopt.model.cache.compiled` with :data:`ikopt.model.cache.EVALUATION_FLAGS`;
    interpreted when that is not possible). Arrays are C-ordered (B, size): the column-major (size, B)
    matrices the mapped function reads and writes."""

    def __init__(self, fn: ca.Function, batch: int, threads: int = 1, compiled: bool = False):
        if not all(fn.sparsity_out(i).is_dense() for i in range(fn.n_out())):
            args = fn.sx_in()  # the buffer writes dense storage: densified outputs
            outs = [ca.densify(o) for o in fn.call(args)]
            fn = ca.Function(fn.name(), args, outs, fn.name_in(), fn.name_out())
        self.single = fn
        flags = cache.EVALUATION_FLAGS
        if batch == 1:
            self.fn = cache.compiled(fn, flags) if compiled else fn
        elif threads > 1:
            self.fn = (cache.compiled(fn, flags) if compiled else fn).map(batch, "thread", threads)
        elif compiled:  # the map itself as a C loop: a map of compiled calls costs 2.4x as much
            self.fn = cache.compiled(fn, flags, batch=batch)
        else:
            self.fn = fn.map(batch, "serial")
        self.batch = batch
        self.sizes_in = tuple(self.single.numel_in(i) for i in range(self.single.n_in()))
        self.sizes_out = tuple(self.single.numel_out(i) for i in range(self.single.n_out()))
        self.use(self.fn)

    def use(self, fn: ca.Function) -> None:
        """Evaluate through ``fn`` from now on: a function mapped over the same batch with the
        same inputs and outputs as the one built (e.g. to compare two ways of mapping it)."""
        self.fn = fn
        self._buffer, self._eval = fn.buffer()

    def __call__(self, *args: np.ndarray) -> list[np.ndarray]:
        """The outputs (B, size_out) at the inputs (B, size_in) (each a numpy array)."""
        inputs = [np.ascontiguousarray(a, dtype=float) for a in args]
        B = inputs[0].shape[0]
        if self.batch != B or any(a.shape != (B, k) for a, k in zip(inputs, self.sizes_in)):
            shapes = [a.shape for a in inputs]
            raise ValueError(f"{self.single.name()}: inputs {shapes} for a batch of {self.batch}")
        outs = [np.empty((B, size)) for size in self.sizes_out]
        for i, a in enumerate(inputs):
            self._buffer.set_arg(i, memoryview(a))
        for i, out in enumerate(outs):
            self._buffer.set_res(i, memoryview(out))
        self._eval()
        return outs

    def __getstate__(self) -> dict:
        """Pickled without the function buffer (rebuilt on unpickling)."""
        return {k: v for k, v in self.__dict__.items() if k not in ("_buffer", "_eval")}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._buffer, self._eval = self.fn.buffer()
