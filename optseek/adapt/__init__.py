"""Per-drive adaptation from repeated seeks (the paper's future work, Sections I and VIII, Fig. 3)."""

from __future__ import annotations

from . import ident, ilc, inverse_law, kernel_law
from .budget import DEFAULT_MAX_SEEKS
from .drive import DEFAULT_WINDOW, Drive, Runout, drives_of, measured_ks
from .estimation import Estimate, estimate
from .feedforward import Feedforward, FilterInput, InputSequence, true_ks
from .laws import ADAPT_BAND_MARGIN, LAWS, AdaptContext, AdaptLaw, SeekRecord, make_law, register_law, start_design
from .plots import plot_convergence, plot_drive, plot_laws, plot_measured, plot_measured_by_td
from .report import AdaptReport, adapt_population, ks_statistic
from .run import DriveAdaptation, adapt_drive, own_optimum

__all__ = [
    "ADAPT_BAND_MARGIN",
    "DEFAULT_MAX_SEEKS",
    "DEFAULT_WINDOW",
    "LAWS",
    "AdaptContext",
    "AdaptLaw",
    "AdaptReport",
    "Drive",
    "DriveAdaptation",
    "Estimate",
    "Feedforward",
    "FilterInput",
    "InputSequence",
    "Runout",
    "SeekRecord",
    "adapt_drive",
    "adapt_population",
    "drives_of",
    "estimate",
    "ident",
    "ilc",
    "inverse_law",
    "kernel_law",
    "ks_statistic",
    "make_law",
    "measured_ks",
    "own_optimum",
    "plot_convergence",
    "plot_drive",
    "plot_laws",
    "plot_measured",
    "plot_measured_by_td",
    "register_law",
    "start_design",
    "true_ks",
]
