"""The best verified worst case against the filter order, for the LP and the NLP: where free poles buy an order."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from ..population import NominalLike, Population
from ..results import Result
from ..systems import SystemLike
from .design import design_inverse
from .plots import plot_order_table
from .result import FixedOrderDesign

__all__ = ["OrderRow", "OrderTable", "order_table"]


@dataclass(frozen=True, eq=False)
class OrderRow(Result):
    """One design of the table: ``worst_ks`` is verified on every member (``None``: no design).

    Attributes
    ----------
    order, method, kp : int, str, int
        The design.
    worst_ks : int or None
        Verified on every member, at the samples.
    k_target, design_size, rounds, certified_lower
        The cutting planes' record.
    iterations, time_s, status
        The solver's.
    worst_ks_between : int or None
        The worst over the members for every instant, proved, where they carry continuous plants
        (:attr:`FixedOrderDesign.between`); ``None`` otherwise or when a member's tail is not proved.
    """

    order: int
    method: str
    kp: int
    worst_ks: int | None
    k_target: int | None
    design_size: int
    rounds: int
    certified_lower: int | None
    iterations: int
    time_s: float
    status: str
    worst_ks_between: int | None = None


@dataclass(frozen=True, eq=False)
class OrderTable(Result):
    """Rows per (order, method), the closed-form worst cases and the robust program's bound on the same members.

    Attributes
    ----------
    rows : tuple of OrderRow
        One per order and method.
    members : int
        The members verified on.
    d : int or tuple of int
        The trajectories.
    r_max : float or None
        The bound on ``|r|``.
    closed_form_worst : dict
        Each closed-form inverse's worst case on the same members.
    program_bound, program_design_ks : int or None
        The robust settle program's verified worst case and certified design-set minimum.
    designs : tuple
        The designs themselves.
    """

    rows: tuple[OrderRow, ...]
    members: int
    d: int | tuple[int, ...]
    r_max: float | None
    closed_form_worst: dict[str, int | None]
    program_bound: int | None
    program_design_ks: int | None = None
    designs: tuple[FixedOrderDesign, ...] = ()

    _exclude = frozenset({"designs"})

    def best(self, method: str) -> dict[int, int | None]:
        """``order -> worst_ks`` of one method."""
        return {r.order: r.worst_ks for r in self.rows if r.method == method}

    def to_pandas(self) -> Any:
        """One row per design."""
        import pandas as pd

        return pd.DataFrame([r.to_dict() for r in self.rows])

    def plot(self, ax: Any = None, **kwargs: Any) -> Any:
        """Worst ``k_s`` against order per method, with the closed-form worst cases and the program bound.

        See :func:`optseek.fixed_order.plots.plot_order_table`; returns the axes.
        """
        return plot_order_table(self, ax, **kwargs)


def order_table(
    nominal: NominalLike,
    members: Population | Sequence[SystemLike],
    orders: Sequence[int],
    *,
    methods: Sequence[str] = ("lp", "nlp"),
    d: int | Sequence[int] = 1,
    r_max: float | None = None,
    program_bound: bool = False,
    progress: Callable[[str], None] | None = None,
    **options: Any,
) -> OrderTable:
    """:func:`~.design.design_inverse` at every order and method (``options`` are its keywords).

    Parameters
    ----------
    nominal : Problem or System
        The nominal problem.
    members : Population or sequence of System
        The members.
    orders : sequence of int
        The filter orders.
    methods : sequence of str
        ``"lp"`` and/or ``"nlp"``.
    progress : callable, optional
        Called with ``"order O, METHOD (i of n)"`` before each design (the CLI prints it).
    d, r_max, program_bound, **options
        As :func:`~optseek.fixed_order.design_inverse`.

    Returns
    -------
    OrderTable
    """
    rows: list[OrderRow] = []
    designs: list[FixedOrderDesign] = []
    closed: dict[str, int | None] = {}
    bound = bound_design = None
    todo = [(o, m) for o in orders for m in methods]
    for i, (o, m) in enumerate(todo, 1):
        if progress is not None:
            progress(f"order {o}, {m} ({i} of {len(todo)})")
        t0 = time.perf_counter()
        first = program_bound and not designs
        res = design_inverse(nominal, members, order=o, method=m, d=d, r_max=r_max, program_bound=first, **options)
        closed = res.closed_form_worst
        if first:
            bound, bound_design = res.program_bound, res.program_design_ks
        s = res.solver
        row = OrderRow(
            o, m, res.kp, res.worst_ks, res.k_target, res.design_size, res.rounds,
            res.certified_lower, s.iterations, time.perf_counter() - t0, s.status,
            None if res.between is None else res.between.worst_ks,
        )  # fmt: skip
        rows.append(row)
        designs.append(res)
    n = int(designs[0].ks_by_member.size) if designs else 0
    d_out = designs[0].d if designs else (d if isinstance(d, int) else tuple(d))
    return OrderTable(tuple(rows), n, d_out, r_max, closed, bound, bound_design, tuple(designs))
