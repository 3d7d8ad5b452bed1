"""What one update between seeks costs: each adaptation law's arithmetic and memory, counted.

Each law reports its own (:meth:`optseek.adapt.laws.AdaptLaw.update_cost`), from the sizes it
works with (the seek's ``N`` samples, the ``M`` learned inputs, the taps).  Two counts: the
multiply-adds of the dense linear algebra as optseek computes an update, and those of a firmware
update with the law's gain (or hyperparameters) frozen, with the words that update keeps between
seeks.  A count is ``None`` where the work depends on the data (a nonlinear fit, an active-set QP);
:attr:`UpdateCost.not_counted` says what is left out.  With the feedforward's own cost per sample
(:func:`optseek.embedded.implementation_cost`) this is the paper's argument for an adaptive method
"amenable to on-line adaptation on low-cost DSPs", made quantitative.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..results import Result

__all__ = ["UpdateCost"]


@dataclass(frozen=True, eq=False)
class UpdateCost(Result):
    """Arithmetic and memory of one adaptation update between two seeks.

    Attributes
    ----------
    law : str
        The law's registry name.
    multiply_adds : int or None
        One update as optseek computes it (dense, as written).
    multiply_adds_fixed : int or None
        A firmware update with the gain (or the hyperparameters) frozen.
    memory_words : int or None
        The words that firmware update keeps between seeks (its gain or statistics, the taps or
        inputs it updates, one seek's samples).
    not_counted : str
        What the counts leave out (empty when nothing).
    """

    law: str
    multiply_adds: int | None
    multiply_adds_fixed: int | None
    memory_words: int | None
    not_counted: str = ""
